"""The helper process compiles a function into the cache that this process then loads."""

from __future__ import annotations

import pickle
import sys
import textwrap

import pytest

from cilia_envs.physics import compile_ahead
from cilia_envs.physics.compile_ahead import KernelSpec, Pending


@pytest.fixture
def probe_module(tmp_path, monkeypatch):
    """A fresh cached function in a module of its own, importable here and in a helper."""
    name = f"compile_ahead_probe_{tmp_path.name.replace('-', '_')}"
    (tmp_path / f"{name}.py").write_text(
        textwrap.dedent(
            """
            from numba import njit

            @njit(cache=True)
            def twice_plus_one(x):
                return 2.0 * x + 1.0

            def factory(offset):
                return twice_plus_one
            """
        )
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    monkeypatch.setenv(compile_ahead.ENABLE_VARIABLE, "1")
    monkeypatch.setattr(compile_ahead, "_STARTED", {})
    yield name
    sys.modules.pop(name, None)


def test_the_helper_compiles_what_this_process_then_loads_from_the_cache(probe_module):
    if not compile_ahead.enabled():
        pytest.skip("one core: no helper is started")
    spec = KernelSpec(probe_module, "factory", (0,))
    pending = compile_ahead.start([(spec, (1.5,))])
    assert isinstance(pending, Pending)
    assert compile_ahead.start([(spec, (1.5,))]) is pending  # one helper per function and types
    assert pending.wait(timeout=120)
    fn = spec.dispatcher()
    (types,) = [compile_ahead.argument_types(fn, (1.5,))]
    compile_ahead.compile_now(fn, (1.5,))
    assert fn.stats.cache_hits[types] == 1  # loaded, not compiled here
    assert fn.stats.cache_misses[types] == 0
    assert fn(1.5) == 4.0
    # compiled here now, and cached: nothing more to start
    assert compile_ahead.start([(KernelSpec(probe_module, "twice_plus_one"), (2.5,))]) is None


def test_a_helper_spawned_early_gets_its_jobs_later(probe_module):
    if not compile_ahead.enabled():
        pytest.skip("one core: no helper is started")
    spec = KernelSpec(probe_module, "twice_plus_one")
    fn = spec.dispatcher()
    assert compile_ahead.likely_cold(fn)  # no cache index yet
    process = compile_ahead.spawn_if_cold(fn, (probe_module,))  # imports the module, warms up
    assert process is not None
    pending = compile_ahead.start([(spec, (1.5,))], process)
    assert pending.process is process
    assert pending.wait(timeout=120)
    assert not compile_ahead.likely_cold(fn)  # the helper wrote the index
    compile_ahead.compile_now(fn, (1.5,))
    (types,) = fn.overloads
    assert fn.stats.cache_hits[types] == 1
    # a spawned helper with nothing to do is dismissed: it exits cleanly, unused
    idle = compile_ahead.spawn()
    assert compile_ahead.start([(spec, (1.5,))], idle) is None
    assert idle.wait(timeout=120) == 0


def test_a_compiled_function_is_not_likely_cold(probe_module):
    fn = KernelSpec(probe_module, "twice_plus_one").dispatcher()
    fn(1.0)
    assert not compile_ahead.likely_cold(fn)
    assert compile_ahead.spawn_if_cold(fn) is None  # nothing to start for a warm start


def test_nothing_starts_when_turned_off_or_for_a_compiled_function(probe_module, monkeypatch):
    spec = KernelSpec(probe_module, "twice_plus_one")
    monkeypatch.setenv(compile_ahead.ENABLE_VARIABLE, "0")
    assert not compile_ahead.enabled()
    assert compile_ahead.start([(spec, (1.0,))]) is None
    assert compile_ahead.spawn() is None
    monkeypatch.setenv(compile_ahead.ENABLE_VARIABLE, "1")
    fn = spec.dispatcher()
    fn(1.0)  # compiled in this process
    assert compile_ahead.start([(spec, (1.0,))]) is None


def test_a_pending_helper_pickles_as_finished():
    copy = pickle.loads(pickle.dumps(Pending(process=None)))
    assert copy.process is None
    assert copy.wait() is False  # nothing to wait for: the copy compiles on first call


def test_the_spec_names_a_dispatcher_or_its_factory():
    from cilia_envs.physics import kernels

    direct = KernelSpec("cilia_envs.physics.active_solid", "_advance_clocks")
    assert direct.dispatcher().py_func.__name__ == "_advance_clocks"
    made = KernelSpec(kernels.__name__, "compiled_kernel", (1, "euler", kernels.POLAR, False))
    assert made.dispatcher() is kernels.compiled_kernel(1, "euler", kernels.POLAR, False)
