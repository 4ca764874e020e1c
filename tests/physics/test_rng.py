import numpy as np
import pytest
from scipy import stats

from cilia_envs.physics.rng import fill_standard_normal, next_uint64, seed_states


def test_normals_are_standard_normal():
    state = seed_states(123, 1)[0]
    out = np.empty(200_001)
    fill_standard_normal(state, out)
    n = out.size
    assert abs(out.mean()) < 5 / np.sqrt(n)
    assert abs(out.var() - 1) < 5 * np.sqrt(2 / n)
    assert stats.kstest(out, "norm").pvalue > 1e-4
    # consecutive draws are uncorrelated
    assert abs(np.corrcoef(out[:-1], out[1:])[0, 1]) < 5 / np.sqrt(n)


def test_tails_beyond_the_ziggurat_base_have_the_normal_weight():
    """|z| > 3.44 comes only from the tail algorithm, 2.5 < |z| < 3.44 from the wedges."""
    state = seed_states(77, 1)[0]
    out = np.empty(3_000_000)
    fill_standard_normal(state, out)
    for lo, hi in ((3.5, np.inf), (2.5, 3.4)):
        expected = out.size * 2 * (stats.norm.sf(lo) - stats.norm.sf(hi))
        observed = np.count_nonzero((np.abs(out) > lo) & (np.abs(out) < hi))
        assert abs(observed - expected) < 5 * np.sqrt(expected)


def test_uniform_bits_are_uniform():
    state = seed_states(9, 1)[0]
    top = np.array([next_uint64(state) >> np.uint64(56) for _ in range(50_000)])
    counts = np.bincount(top.astype(np.int64), minlength=256)
    assert stats.chisquare(counts).pvalue > 1e-4


def test_streams_depend_only_on_seed_and_system_index():
    a = seed_states(5, 3)
    b = seed_states(5, 10)
    np.testing.assert_array_equal(a, b[:3])
    assert not np.array_equal(a[0], a[1])
    assert not np.array_equal(seed_states(6, 1)[0], a[0])


def test_independent_systems_are_uncorrelated():
    states = seed_states(0, 2)
    x, y = np.empty(50_000), np.empty(50_000)
    fill_standard_normal(states[0], x)
    fill_standard_normal(states[1], y)
    assert abs(np.corrcoef(x, y)[0, 1]) < 5 / np.sqrt(x.size)


@pytest.mark.parametrize("seed", [-1, 1.5, "3", True])
def test_bad_seeds_are_rejected(seed):
    with pytest.raises(ValueError, match="seed"):
        seed_states(seed, 1)
