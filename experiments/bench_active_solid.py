"""Benchmark of the rigid active-solid engine, everything measured side by side in one run.

Measures (medians of repeats, after warm-up):

* the compiled engine vs a straightforward per-step NumPy script of the same equations with the
  full 200 x N ring interaction every step (2D, 10x10, B = 1), and the error between the two;
* system-steps per second of the 1D and 2D scenes (10x10) at B = 1 and B = 256;
* the cost of the arena boundary with and without culling;
* the share of time spent drawing random numbers (D = 0.2 vs D = 0);
* the first-call compile time (fresh numba cache, in a subprocess) beside the cached start-up.

Usage::

    python experiments/bench_active_solid.py [--quick] [--out results]

Writes ``bench_active_solid.json`` and ``.csv`` into ``--out`` with the machine, versions and
commit. ``docs/benchmarks.md`` quotes a run of it.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numba
import numpy as np

from cilia_envs.physics.active_solid import ActiveSolid, ActiveSolidParams
from cilia_envs.physics.boundaries import DiskArena, Track
from cilia_envs.physics.designs import square
from cilia_envs.physics.rng import fill_standard_normal
from cilia_envs.run_info import git_commit, machine, package_versions

ARENA = DiskArena(radius=30.0)


def numpy_baseline(y0: np.ndarray, rng: np.ndarray, n_steps: int, noise: float) -> np.ndarray:
    """What a research script does: one vectorised NumPy evaluation of Eqs. (rigid_2D) per step.

    Euler–Maruyama, M = 1, tau_n = 0.5, 10x10 polar units, the full 200 x N WCA interaction
    each step (no culling), wall force divided by N. Uses the engine's noise stream so the
    trajectories can be compared.
    """
    design = square(10)
    body, inertia, n = design.positions, design.inertia, design.n_units
    pinned = ARENA.pinned_positions()
    sigma, rc, dt, tau = ARENA.sigma, ARENA.r_cut, 0.01, 0.5
    y = y0.copy()
    rng = rng.copy()
    xi = np.zeros(n)
    amp = math.sqrt(2 * noise * dt / tau)
    for _ in range(n_steps):
        if amp:
            fill_standard_normal(rng, xi)
        c, s = math.cos(y[2]), math.sin(y[2])
        r = body @ np.array([[c, s], [-s, c]])
        theta = y[6:]
        nvec = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        d = (y[:2] + r)[:, None, :] - pinned[None, :, :]
        dist = np.sqrt(np.sum(d**2, axis=2))
        mag = np.where(dist < rc, 24 * (2 * (sigma / dist) ** 12 - (sigma / dist) ** 6), 0.0)
        wall = np.sum((mag / dist)[..., None] * d, axis=1)
        rperp = np.stack([-r[:, 1], r[:, 0]], axis=1)
        force = nvec.mean(axis=0) + wall.sum(axis=0) / n
        torque = (np.sum(rperp * nvec) + np.sum(rperp * wall)) / inertia
        vel = y[3:5] + y[5] * rperp
        dtheta = (nvec[:, 0] * vel[:, 1] - nvec[:, 1] * vel[:, 0]) / tau
        new = y.copy()
        new[:2] += dt * y[3:5]
        new[2] += dt * y[5]
        new[3:5] += dt * (force - y[3:5])
        new[5] += dt * (torque - y[5])
        new[6:] += dt * dtheta + amp * xi
        y = new
    return y


#: CPU-time rates of the last :func:`median_rate` call (work per CPU-second, all threads).
CPU_RATES: dict[str, float] = {}


def median_rate(fn, work: float, repeats: int, label: str = "") -> float:
    """Median of ``work / seconds`` over ``repeats`` calls of ``fn`` (after one warm-up call).

    The wall-clock rate is returned; the rate per CPU-second of this process (summed over its
    threads) is stored in :data:`CPU_RATES` under ``label``. On a machine shared with other
    jobs the wall rate falls with the load while the CPU rate does not: it is what the engine
    reaches per core it actually gets.
    """
    fn()
    rates, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        rates.append(work / (time.perf_counter() - t0))
        cpu.append(work / max(time.process_time() - c0, 1e-9))
    if label:
        CPU_RATES[label] = float(np.median(cpu))
    return float(np.median(rates))


def engine_rate(
    dim: int,
    n_systems: int,
    n_steps: int,
    repeats: int,
    *,
    noise: float = 0.2,
    cull: bool = True,
    init: str = "random",
) -> float:
    """System-steps per second of the engine (10x10, paper parameters)."""
    params = ActiveSolidParams(inertia=1.0 if dim == 2 else 6.0, noise=noise)
    boundary = ARENA if dim == 2 else Track(40.0)
    solid = ActiveSolid("square10", params, boundary, n_systems=n_systems, cull=cull)
    state = solid.initial_state(0, init=init)
    solid.advance(state, 2000)  # leave the start-up transient
    label = f"{dim}d_B{n_systems}_noise{noise}_cull{cull}_{init}"
    return median_rate(lambda: solid.advance(state, n_steps), n_steps * n_systems, repeats, label)


def compile_times() -> dict[str, float]:
    """First call with an empty numba cache vs with a warm cache, each in a fresh interpreter."""
    code = (
        "import time; t=time.perf_counter();"
        "from cilia_envs.physics.active_solid import ActiveSolid, ActiveSolidParams;"
        "from cilia_envs.physics.boundaries import DiskArena, Track;"
        "s=ActiveSolid('square10', ActiveSolidParams(), DiskArena(30.0)); st=s.initial_state(0);"
        "s.advance(st, 10); t2=time.perf_counter();"
        "s=ActiveSolid('square10', ActiveSolidParams(), Track(40.0)); st=s.initial_state(0);"
        "s.advance(st, 10); print(t2-t, time.perf_counter()-t2)"
    )
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold", "warm"):
            res = subprocess.run(
                [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
            )
            t2d, t1d = (float(v) for v in res.stdout.split())
            out[f"first_call_2d_{label}_s"] = t2d
            out[f"first_call_1d_{label}_s"] = t1d
    return out


def run(quick: bool = False) -> dict:
    """Run every measurement; return a flat dict of results."""
    reps = 3 if quick else 5
    big = 200 if quick else 1000
    res: dict[str, float] = {}
    # engine vs NumPy baseline, B = 1 (same equations, same noise)
    solid = ActiveSolid("square10", ActiveSolidParams(inertia=1.0, noise=0.2), ARENA)
    state = solid.initial_state(0, init="aligned")
    solid.advance(state, 2000)  # now translating along the wall: the ring matters
    y0, rng0 = state.y[0].copy(), state.rng[0].copy()
    n_base = 100 if quick else 300
    res["numpy_baseline_steps_per_s"] = median_rate(
        lambda: numpy_baseline(y0, rng0, n_base, 0.2), n_base, reps, "numpy_baseline"
    )
    check = state.copy()
    solid.advance(check, n_base)
    res["engine_vs_baseline_max_abs_diff"] = float(
        np.max(np.abs(check.y[0, :6] - numpy_baseline(y0, rng0, n_base, 0.2)[:6]))
    )
    res["engine_2d_B1_wall_steps_per_s"] = median_rate(
        lambda: solid.advance(state.copy(), 20 * n_base), 20 * n_base, reps, "2d_B1_wall"
    )
    res["speedup_2d_B1_vs_numpy"] = (
        res["engine_2d_B1_wall_steps_per_s"] / res["numpy_baseline_steps_per_s"]
    )
    for dim in (1, 2):
        res[f"engine_{dim}d_B1_steps_per_s"] = engine_rate(dim, 1, 20 * big, reps)
        res[f"engine_{dim}d_B256_steps_per_s"] = engine_rate(dim, 256, big // 4, reps)
    res["engine_2d_B256_unit_updates_per_s"] = 100 * res["engine_2d_B256_steps_per_s"]
    # boundary cost: solids translating along the wall, culled vs brute force
    for cull in (True, False):
        steps = big // 4 if cull else big // 40
        res[f"engine_2d_B256_wall_cull_{cull}_steps_per_s"] = engine_rate(
            2, 256, steps, reps, cull=cull, init="aligned"
        )
    res["ring_culling_speedup"] = (
        res["engine_2d_B256_wall_cull_True_steps_per_s"]
        / res["engine_2d_B256_wall_cull_False_steps_per_s"]
    )
    # share of the time spent on random numbers
    quiet = engine_rate(2, 256, big // 4, reps, noise=0.0)
    res["engine_2d_B256_noise0_steps_per_s"] = quiet
    res["rng_time_share_2d"] = 1.0 - res["engine_2d_B256_steps_per_s"] / quiet
    # threads: the same seed on 1 and 2 threads gives the same trajectories
    res["same_trajectories_1_vs_2_threads"] = float(_thread_independent())
    res.update(compile_times())
    res.update({f"cpu_rate_{k}_per_cpu_s": v for k, v in CPU_RATES.items()})
    res["load_average_1min"] = os.getloadavg()[0]
    return res


def _thread_independent() -> bool:
    solid = ActiveSolid("square10", ActiveSolidParams(), ARENA, n_systems=8)
    finals = []
    for threads in (1, numba.config.NUMBA_NUM_THREADS):
        numba.set_num_threads(threads)
        state = solid.initial_state(3)
        solid.advance(state, 3000)
        finals.append(state.y.copy())
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return bool(np.array_equal(*finals))


def metadata() -> dict[str, Any]:
    """Machine, versions and commit of this run (:mod:`cilia_envs.run_info`)."""
    return {**package_versions(), "machine": machine(), "commit": git_commit(short=True)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer, shorter repeats")
    parser.add_argument("--out", type=Path, default=Path("results"))
    args = parser.parse_args(argv)
    results = run(quick=args.quick)
    meta = metadata()
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_active_solid.json").write_text(
        json.dumps({"meta": meta, "results": results}, indent=2)
    )
    with open(args.out / "bench_active_solid.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["quantity", "value"])
        writer.writerows(sorted(results.items()))
    width = max(map(len, results))
    print(" | ".join(f"{k}={v}" for k, v in meta.items()))
    for key, value in results.items():
        print(f"{key:<{width}}  {value:.4g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
