"""Specialised copies: fixed globals, pruned branches, own names and cache entries."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError

from cilia_envs.physics.specialise import named_copy

DIM = 0
SCALE = 1.0


def _template(x):
    if DIM == 2:
        return x + "a string"  # a typing error, unless numba drops this branch for DIM != 2
    return SCALE * x


def test_copy_reads_the_given_globals_and_keeps_the_module_ones():
    """The copy sees the replaced constants; the template and the module are untouched."""
    copy = named_copy(_template, "template_doubled", SCALE=2.0)
    assert copy(3.0) == 6.0
    assert _template(3.0) == 3.0
    assert SCALE == 1.0
    assert copy.__name__ == copy.__qualname__ == "template_doubled"
    assert copy.__module__ == _template.__module__
    assert copy.__doc__ == _template.__doc__


def test_numba_prunes_the_branch_a_fixed_global_decides():
    """DIM = 1 compiles (the ill-typed 2D branch is dropped); DIM = 2 fails to type."""
    one = njit(named_copy(_template, "template_1d", DIM=1, SCALE=3.0))
    assert one(2.0) == 6.0
    two = njit(named_copy(_template, "template_2d", DIM=2))
    with pytest.raises(TypingError):
        two(2.0)


def test_cached_copies_of_one_template_do_not_share_entries(tmp_path, monkeypatch):
    """Copies with their own names get their own cache entries: each reloads its own code."""
    import numba

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))

    def compiled(name, scale):
        return njit(cache=True)(named_copy(_template, name, SCALE=scale))

    x = np.float64(1.5)
    assert (compiled("template_scale_a", 2.0)(x), compiled("template_scale_b", 5.0)(x)) == (
        3.0,
        7.5,
    )
    again_a, again_b = compiled("template_scale_a", 2.0), compiled("template_scale_b", 5.0)
    assert (again_a(x), again_b(x)) == (3.0, 7.5)
    assert sum(again_a.stats.cache_hits.values()) == 1
    assert sum(again_b.stats.cache_hits.values()) == 1


def test_rejects_what_it_cannot_copy():
    with pytest.raises(TypeError, match="plain Python function"):
        named_copy(njit(_template), "x")
    with pytest.raises(ValueError, match="identifier"):
        named_copy(_template, "not an identifier")
    with pytest.raises(ValueError, match=r"no globals \['DIMS'\]"):
        named_copy(_template, "x", DIMS=1)
