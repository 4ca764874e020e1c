"""The threaded kernels' policy (``cilia_envs.physics.threads``) and its benchmark (issue 27 §3).

What the policy sets is checked in fresh interpreters (numba's thread pool starts once per
process): GNU OpenMP prints the settings it read when ``OMP_DISPLAY_ENV`` is set. Results are
checked bit for bit: serial, one thread and numba's threads give the same trajectories. No
test here times anything (the benchmark's smoke run checks only what it reports).
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from cilia_envs.physics import active_solid, threads
from cilia_envs.physics.active_solid import ActiveSolid, ActiveSolidParams
from cilia_envs.physics.boundaries import DiskArena, Track

ROOT = Path(__file__).resolve().parents[2]
_OMP_VARIABLES = (*threads.WAIT_VARIABLES, threads.ENV, "NUMBA_THREADING_LAYER")


def fresh(code: str, **env: str) -> subprocess.CompletedProcess:
    """``code`` in a fresh interpreter at the repository root, with ``env`` over a clean one.

    The wait-policy variables are removed from the inherited environment first;
    ``OMP_DISPLAY_ENV=VERBOSE`` makes GNU OpenMP print what it read (to stderr).
    """
    base = {k: v for k, v in os.environ.items() if k not in _OMP_VARIABLES}
    result = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**base, "OMP_DISPLAY_ENV": "VERBOSE", **env},
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    return result


_APPLY = """
import json, os
from cilia_envs.physics import threads
state = threads.apply()
print(json.dumps({"state": state, "environ": "OMP_WAIT_POLICY" in os.environ}))
"""


def spin_count(stderr: str) -> str | None:
    """The ``GOMP_SPINCOUNT`` GNU OpenMP printed (None: no GNU OpenMP report)."""
    for line in stderr.splitlines():
        if line.strip().startswith("GOMP_SPINCOUNT"):
            return line.split("=", 1)[1].strip().strip("'")
    return None


def gnu_openmp() -> bool:
    threads.apply()
    if numba.threading_layer() != "omp":
        return False
    from numba.np.ufunc import omppool

    return omppool.openmp_vendor == "GNU"


needs_gnu_openmp = pytest.mark.skipif(
    not gnu_openmp(), reason="numba's threading layer here is not GNU OpenMP"
)


def test_the_policy_module_does_not_import_numba():
    code = "import sys, cilia_envs.physics.threads\nprint('numba' in sys.modules)"
    assert fresh(code).stdout.strip() == "False"


@needs_gnu_openmp
def test_apply_starts_the_pool_passive_and_restores_the_environment():
    result = fresh(_APPLY)
    out = json.loads(result.stdout)
    assert out["state"]["applied"] is True
    assert out["state"]["wait_policy"] == {"OMP_WAIT_POLICY": "PASSIVE"}
    assert out["state"]["layer"] == "omp"
    assert out["environ"] is False  # set only while numba loaded its threading layer
    assert spin_count(result.stderr) == "0"  # passive: no spinning at all


@needs_gnu_openmp
def test_numbas_defaults_spin_before_sleeping():
    # the behaviour the policy replaces, and the opt-out that keeps it
    result = fresh(_APPLY, CILIA_ENVS_THREADS="numba")
    state = json.loads(result.stdout)["state"]
    assert state["applied"] is False
    assert "CILIA_ENVS_THREADS" in state["reason"]
    assert int(spin_count(result.stderr)) > 1000


@needs_gnu_openmp
def test_a_wait_policy_of_the_user_is_kept():
    result = fresh(_APPLY, GOMP_SPINCOUNT="1234")
    state = json.loads(result.stdout)["state"]
    assert state["applied"] is False
    assert state["wait_policy"] == {"GOMP_SPINCOUNT": "1234"}
    assert spin_count(result.stderr) == "1234"


def test_a_pool_started_before_is_reported_not_changed():
    code = "import numba\nnumba.get_num_threads()\n" + _APPLY
    state = json.loads(fresh(code).stdout)["state"]
    assert state["applied"] is False
    assert "started before" in state["reason"]


def test_the_first_threaded_kernel_applies_the_policy():
    # building the dispatcher (no compilation) is enough: it comes before any threaded call
    code = """
import json
from cilia_envs.physics import threads
from cilia_envs.physics.active_solid import ActiveSolid, ActiveSolidParams
from cilia_envs.physics.boundaries import DiskArena
serial = ActiveSolid("square5", ActiveSolidParams(), DiskArena(8.0), n_systems=1).kernel
before = threads.state()
threaded = ActiveSolid("square5", ActiveSolidParams(), DiskArena(8.0), n_systems=8).kernel
print(json.dumps([before, threads.state()]))
"""
    before, after = json.loads(fresh(code).stdout)
    assert before is None  # a serial kernel leaves numba's pool alone
    assert after["applied"] is True or after["layer"] != "omp"


def test_the_threads_are_the_cores_this_process_may_use():
    state = threads.apply()
    if "NUMBA_NUM_THREADS" not in os.environ and hasattr(os, "sched_getaffinity"):
        assert state["max_threads"] == len(os.sched_getaffinity(0))
    assert 1 <= state["threads"] <= state["max_threads"]


# --- the same bits serial, with one thread and with numba's threads ---------------------------
def _trajectory(solid: ActiveSolid, seed: int, n_threads: int | None) -> np.ndarray:
    state = solid.initial_state(seed)
    previous = numba.get_num_threads()
    try:
        if n_threads is not None:
            numba.set_num_threads(n_threads)
        rec = solid.advance(state, 300, record_every=30)
    finally:
        numba.set_num_threads(previous)
    return np.concatenate([state.y.ravel(), rec.x.ravel(), rec.vx.ravel()])


@pytest.mark.parametrize(
    ("boundary", "params"),
    [
        (DiskArena(8.0), ActiveSolidParams(noise=0.3)),  # 2D, Heun (the walker envs' engine)
        (DiskArena(8.0), ActiveSolidParams(noise=0.2, scheme="euler")),
        (Track(12.0), ActiveSolidParams(inertia=6.0, noise=0.2)),  # 1D
    ],
)
def test_serial_one_thread_and_all_threads_give_the_same_bits(monkeypatch, boundary, params):
    batch = ActiveSolid("square5", params, boundary, n_systems=9)  # odd: uneven thread split
    assert batch.kernel_spec.factory_args[-1] is True  # the threaded kernel
    all_threads = _trajectory(batch, 7, None)
    one_thread = _trajectory(batch, 7, 1)
    np.testing.assert_array_equal(all_threads, one_thread)
    monkeypatch.setattr(active_solid, "PARALLEL_MIN_SYSTEMS", 10**9)
    assert batch.kernel_spec.factory_args[-1] is False  # the serial kernel, same batch
    np.testing.assert_array_equal(all_threads, _trajectory(batch, 7, None))


def test_a_vector_env_gives_the_same_bits_with_one_thread_and_all():
    import gymnasium as gym

    import cilia_envs  # noqa: F401  (registers the envs)

    def observations(n_threads: int | None) -> np.ndarray:
        vec = gym.make_vec("CiliaWalker2D-v0", num_envs=16, vectorization_mode="vector_entry_point")
        obs, _ = vec.reset(seed=3)
        rng = np.random.default_rng(0)
        out = [obs]
        previous = numba.get_num_threads()
        try:
            if n_threads is not None:
                numba.set_num_threads(n_threads)
            for _ in range(30):
                actions = rng.uniform(-1, 1, vec.action_space.shape).astype(np.float32)
                out.append(vec.step(actions)[0])
        finally:
            numba.set_num_threads(previous)
        return np.stack(out)

    np.testing.assert_array_equal(observations(None), observations(1))


# --- the benchmark's threads comparison --------------------------------------------------------
def _bench():
    spec = importlib.util.spec_from_file_location(
        "bench_envs_threads", ROOT / "experiments" / "bench_envs.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("kind", ["numpy", "python"])
def test_busy_cores_run_for_the_block_only(kind):
    bench = _bench()
    with bench.busy_cores(2, nice=5, kind=kind) as procs:
        assert len(procs) == 2
        assert all(proc.poll() is None for proc in procs)
    assert all(proc.poll() is not None for proc in procs)


def test_the_threads_comparison_reports_each_variant_and_size():
    bench = _bench()
    res = bench.run_threads(40, 2, sizes=(1, 4), numba_default=True, busy=1, busy_kind="python")
    kinds = {(r["what"], r["B"]) for r in res["rows"]}
    for what in ("default threads", "one thread", "numba default"):
        assert {(what, 1), (what, 4)} <= kinds
    assert all(len(r["seconds"]) == 2 and r["rate"] > 0 for r in res["rows"])
    variants = res["variants"]
    assert variants["one thread"]["threads"] == 1
    assert variants["numba default"]["policy"]["applied"] is False  # numba's own, as before
    assert len({info["pid"] for info in variants.values()}) == 3  # a process each
    assert res["busy"] == 1
    assert len(res["load_before"]) == 3
    lines = bench.threads_summary(res)
    assert any(line.split()[:1] == ["4"] for line in lines)
