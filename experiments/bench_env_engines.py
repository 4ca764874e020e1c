"""The walker envs' engines side by side: env steps per second of the default and the old one.

Since issue 15 the walker envs step Heun at 10 ms (``dt = 0.02 t0``, the default
``physics_dt`` of :func:`~cilia_envs.envs.stability.default_physics_dt`); until then they
stepped Euler–Maruyama at 5 ms (``scheme="euler", physics_dt=0.005``). Heun evaluates the
drift twice per step and takes half the steps. For each env and batch size B this times the
native vector env (:func:`bench_envs.vector_runner`, zero actions: Gamma at half its range)
with each engine in interleaved rounds (:func:`bench_envs.interleaved`) and prints env
steps/s and the cost ratio ``seconds(engine) / seconds(old)``, a median over rounds.

    PYTHONPATH=. NUMBA_NUM_THREADS=1 python experiments/bench_env_engines.py [--smoke] \
        [--sizes 1 16 256] [--repeats 5] [--out DIR]

Writes ``bench_env_engines.json`` (machine, versions, commit) to ``--out`` when given.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from cilia_envs.envs.walker_config import SI_ENGINE
from cilia_envs.run_info import git_commit, machine, package_versions
from experiments.bench_envs import interleaved, vector_runner

#: The engines compared: name -> walker-env kwargs (the default first: no kwargs).
ENGINES = {"heun 10 ms (default)": {}, "euler 5 ms (old)": SI_ENGINE}
#: The old engine, the ratios' denominator.
OLD = "euler 5 ms (old)"
ENVS = ("CiliaWalker1D-v0", "CiliaWalker2D-v0")


def measure(env_id: str, num_envs: int, steps: int, repeats: int) -> dict[str, dict[str, float]]:
    """Per engine: env steps/s and the cost ratio against the old engine (medians of rounds)."""
    runners = {name: vector_runner(env_id, num_envs, **kw) for name, kw in ENGINES.items()}
    calls = dict.fromkeys(runners, steps)
    seconds = {name: np.asarray(v) for name, v in interleaved(runners, calls, repeats).items()}
    return {
        name: {
            "env_steps_per_s": float(num_envs / np.median(s)),
            "cost_ratio": float(np.median(s / seconds[OLD])),
        }
        for name, s in seconds.items()
    }


def table(results: dict[str, dict[int, dict[str, dict[str, float]]]]) -> list[str]:
    """Markdown rows: env, B, each engine's env steps/s, the default's cost ratio."""
    names = list(ENGINES)
    lines = [
        "| env | B | " + " | ".join(f"{n} env-steps/s" for n in names) + " | cost ratio |",
        "|---|---|" + "---|" * len(names) + "---|",
    ]
    for env_id, by_size in results.items():
        for size, cells in by_size.items():
            rates = " | ".join(f"{cells[n]['env_steps_per_s']:.0f}" for n in names)
            lines.append(f"| {env_id} | {size} | {rates} | {cells[names[0]]['cost_ratio']:.2f}x |")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Time the engines, print the table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 16, 256])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--steps", type=int, default=4000, help="env steps per round (all B)")
    parser.add_argument("--smoke", action="store_true", help="a seconds-long run (tests)")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    if any(b < 1 for b in args.sizes) or args.repeats < 1 or args.steps < 1:
        parser.error("sizes, repeats and steps must be positive")
    sizes, repeats, steps = ((2,), 1, 4) if args.smoke else (args.sizes, args.repeats, args.steps)
    results = {
        env_id: {b: measure(env_id, b, max(steps // b, 4), repeats) for b in sizes}
        for env_id in ENVS
    }
    print("\n".join(table(results)))
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        record = {
            "machine": machine(),
            "versions": package_versions(),
            "commit": git_commit(),
            "engines": ENGINES,
            "results": results,
        }
        (args.out / "bench_env_engines.json").write_text(json.dumps(record, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
