"""Work-precision benchmark of the single-cilium integrators (docs/cilium.md, "Benchmark").

Part 1, short window: every method restarts from the same pre-buckled state (after ``settle``
seconds of the fast scheme at Gamma) and runs ``window`` seconds; the error is the largest
deviation of the top body's (x, z) from a very tight reference (DOP853, rtol 1e-12, compiled
right-hand side). Methods: RK45 at several rtol on the NumPy right-hand side (the paper's method
at rtol 1e-8) and on the compiled one, and the fast semi-implicit scheme at several dt.

Part 2, observables: ``long`` seconds from the straight start at each Gamma with the fast scheme
and with the paper's RK45 (rtol 1e-8, atol 1e-10) on the compiled right-hand side, which is the
paper's method to round-off (tests/physics/test_cilium.py) and about 30x cheaper than NumPy;
compared are the regime, cruise speed and <V_x^2>.

The speed-up over the paper's method is measured side by side in this run: wall time per
simulated second of the NumPy RK45 (part 1, rtol 1e-8) over that of the fast scheme at the
default dt over ``long`` seconds. Wall times are medians of ``repeats`` after a warm-up call;
the first call's time (numba compilation into an empty cache, in a fresh process) is reported
apart. Writes ``bench_cilium.json`` and ``bench_cilium.csv`` under ``--out``.

Usage: ``python experiments/bench_cilium.py [--smoke] [--out results/]``.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from cilia_envs.errors import SimulationDiverged
from cilia_envs.physics.cilium import (
    DEFAULT_DT,
    CiliumParams,
    advance,
    initial_state,
    simulate,
    simulate_ivp,
)
from cilia_envs.physics.cilium.regimes import analyse
from cilia_envs.run_info import git_commit, machine, package_versions


@dataclasses.dataclass(frozen=True)
class BenchConfig:
    """What to run (times in s)."""

    reading: str = "paper"
    gamma: float = 2.4
    settle: float = 0.5
    window: float = 0.05
    numpy_rtols: tuple[float, ...] = (1e-6, 1e-8)
    numba_rtols: tuple[float, ...] = (1e-6, 1e-8, 1e-10)
    dts: tuple[float, ...] = (5e-5, 2.5e-5, 2e-5, 1e-5, 5e-6, 2.5e-6)
    long: float = 20.0
    long_gammas: tuple[float, ...] = (1.8, 2.4)
    long_dts: tuple[float, ...] = (DEFAULT_DT, 1e-5)
    repeats: int = 5
    seed: int = 0
    stress_dts: tuple[float, ...] = (1e-5, 2e-5, 4e-5, 6e-5, 8e-5, 1.2e-4)
    stress_gammas: tuple[float, ...] = (2.4, 4.0, 6.0)
    stress_k_N: tuple[float, ...] = (200.0, 1e3, 1e4, 1e5)  # noqa: N815 (the paper's symbol)
    stress_loads: tuple[str, ...] = ("paper", "load-as-weight", "load-as-mass")
    stress_duration: float = 1.0

    @classmethod
    def smoke(cls) -> BenchConfig:
        """A few seconds in all."""
        return cls(
            settle=0.05,
            window=0.005,
            numpy_rtols=(1e-6,),
            numba_rtols=(1e-6,),
            dts=(2e-5, 1e-5),
            long=0.2,
            long_gammas=(2.4,),
            long_dts=(DEFAULT_DT,),
            repeats=2,
        )


def _median_time(fn, repeats: int) -> tuple[float, object]:
    out = fn()  # warm-up (and the result)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), out


def cold_compile_seconds() -> float:
    """Wall time of a first tiny simulation in a fresh process with an empty numba cache."""
    code = (
        "import time; t = time.perf_counter();"
        "from cilia_envs.physics.cilium import CiliumParams, simulate;"
        "simulate(CiliumParams(), 1.0, 0.0025); print(time.perf_counter() - t)"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [os.getcwd(), env.get("PYTHONPATH")]))
        res = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
    return float(res.stdout.strip())


def stress(cfg: BenchConfig) -> list[dict]:
    """Run every (load, k_N, Gamma, dt) from the straight start: bounded, or a clear error."""
    rows = []
    for load in cfg.stress_loads:
        for k_N in cfg.stress_k_N:
            p = dataclasses.replace(CiliumParams.readings()[load], k_N=k_N)
            for gamma in cfg.stress_gammas:
                for dt in cfg.stress_dts:
                    st = initial_state(p, 1, rng=np.random.default_rng(cfg.seed))
                    n = round(cfg.stress_duration / dt)
                    row = {
                        "part": "stress",
                        "reading": load,
                        "k_N": k_N,
                        "gamma": gamma,
                        "dt": dt,
                        "outcome": "bounded",
                        "step": n,
                    }
                    try:
                        top, _ = advance(p, st, gamma, n, dt, stride=max(1, n // 100))
                        row["max_speed_m_s"] = float(np.abs(top[0, :, 2:]).max())
                    except SimulationDiverged as exc:
                        row.update(outcome="diverged", step=exc.step, message=exc.details)
                    rows.append(row)
    return rows


def run(cfg: BenchConfig) -> dict:
    """Run both parts; return rows and the headline ratios."""
    p = CiliumParams.readings()[cfg.reading]
    rng = np.random.default_rng(cfg.seed)
    state = simulate(p, cfg.gamma, cfg.settle, rng=rng).final
    kw = {"state": state, "record_dt": 0.1 / p.frequency}
    exact = simulate_ivp(
        p, cfg.gamma, cfg.window, solver="DOP853", rtol=1e-12, atol=1e-14, rhs="numba", **kw
    )
    rows = []

    def add(method: str, setting: float, fn, repeats: int) -> None:
        wall, tr = _median_time(fn, repeats)
        err = float(np.abs(tr.top[0, :, :2] - exact.top[0, :, :2]).max())
        rows.append(
            {
                "part": "window",
                "method": method,
                "setting": setting,
                "wall_s_per_sim_s": wall / cfg.window,
                "error_m": err,
                "steps": int(tr.steps[0]),
            }
        )

    for rtol in cfg.numpy_rtols:
        add(
            "rk45-numpy",
            rtol,
            lambda r=rtol: simulate_ivp(p, cfg.gamma, cfg.window, rtol=r, atol=r * 1e-2, **kw),
            1,
        )
    for rtol in cfg.numba_rtols:
        add(
            "rk45-numba",
            rtol,
            lambda r=rtol: simulate_ivp(
                p, cfg.gamma, cfg.window, rtol=r, atol=r * 1e-2, rhs="numba", **kw
            ),
            1,
        )
    for dt in cfg.dts:
        add(
            "semi-implicit",
            dt,
            lambda d=dt: simulate(p, cfg.gamma, cfg.window, dt=d, **kw),
            cfg.repeats,
        )

    long_rows = []
    for gamma in cfg.long_gammas:
        runs = {
            f"semi-implicit dt={dt:g}": lambda d=dt, g=gamma: simulate(
                p, g, cfg.long, dt=d, rng=np.random.default_rng(cfg.seed)
            )
            for dt in cfg.long_dts
        }
        runs["rk45-paper (compiled rhs)"] = lambda g=gamma: simulate_ivp(
            p, g, cfg.long, rhs="numba", rng=np.random.default_rng(cfg.seed)
        )
        for name, fn in runs.items():
            reps = cfg.repeats if name.startswith("semi") else 0
            wall, tr = _median_time(fn, reps) if reps else (None, fn())
            wall = tr.wall_seconds if wall is None else wall
            res = analyse(tr.t, tr.top[0, :, 0], p.frequency, 0.5 * p.track_length)
            long_rows.append(
                {
                    "part": "long",
                    "gamma": gamma,
                    "method": name,
                    "wall_s": wall,
                    "regime": res.regime,
                    "cruise_speed_cm_s": 100 * res.cruise_speed,
                    "vx2_cm2_s2": 1e4 * res.vx2,
                    "wall_contacts": res.wall_contacts,
                    "steps": int(tr.steps[0]),
                }
            )

    paper = (
        next(r for r in rows if r["method"] == "rk45-numpy" and r["setting"] == 1e-8)
        if 1e-8 in cfg.numpy_rtols
        else rows[0]
    )
    fast = [r for r in long_rows if r["method"] == f"semi-implicit dt={DEFAULT_DT:g}"]
    fast_rate = statistics.median(r["wall_s"] for r in fast) / cfg.long
    return {
        "config": dataclasses.asdict(cfg),
        "machine": machine(),
        "versions": package_versions(),
        "commit": git_commit(short=True),
        "cold_compile_s": cold_compile_seconds(),
        "window": rows,
        "long": long_rows,
        "stress": stress(cfg),
        "paper_wall_s_per_sim_s": paper["wall_s_per_sim_s"],
        "fast_wall_s_per_sim_s": fast_rate,
        "speedup_vs_paper": paper["wall_s_per_sim_s"] / fast_rate,
    }


def write(results: dict, out_dir: Path) -> None:
    """Write the JSON and a CSV of all rows; print a summary."""
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "bench_cilium.json").write_text(json.dumps(results, indent=2))
    rows = results["window"] + results["long"] + results["stress"]
    keys = sorted({k for r in rows for k in r})
    with open(out_dir / "bench_cilium.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    print(f"cold compile (empty cache): {results['cold_compile_s']:.2f} s")
    for r in results["window"]:
        print(
            f"{r['method']:14s} {r['setting']:8.1e}  {r['wall_s_per_sim_s']:9.3f} s/s  "
            f"err {r['error_m']:.2e} m  steps {r['steps']}"
        )
    for r in results["long"]:
        print(
            f"Gamma={r['gamma']:<4g} {r['method']:26s} {r['wall_s']:8.2f} s  {r['regime']:9s} "
            f"v0={r['cruise_speed_cm_s']:.3f} cm/s  <V^2>={r['vx2_cm2_s2']:.3f} cm^2/s^2  "
            f"walls={r['wall_contacts']}"
        )
    print(
        f"paper method {results['paper_wall_s_per_sim_s']:.2f} s/s, fast "
        f"{results['fast_wall_s_per_sim_s']:.4f} s/s: speed-up {results['speedup_vs_paper']:.0f}x"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="tiny sizes, a few seconds")
    parser.add_argument("--reading", default="paper", choices=tuple(CiliumParams.readings()))
    parser.add_argument("--out", type=Path, default=Path("results"))
    args = parser.parse_args(argv)
    cfg = BenchConfig.smoke() if args.smoke else BenchConfig()
    write(run(dataclasses.replace(cfg, reading=args.reading)), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
