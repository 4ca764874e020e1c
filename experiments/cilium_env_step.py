"""What the single-cilium env's chain step costs in observables, across the Gamma ladder.

For each Gamma, ``--cilia`` cilia are simulated for ``--duration`` seconds at each step of
``--steps`` from the same initial bows (the env's semi-implicit scheme, regularised friction)
and classified by :func:`cilia_envs.physics.cilium.regimes.analyse`: regime counts, cruise
speed and <V_x^2> with their standard errors over the cilia. The first step is the reference;
each other gets its difference from it in units of the combined standard error. This is the
measurement behind the env's default step (``CiliaSingleCilium-v0``, ``docs/cilium.md``).

    PYTHONPATH=. python experiments/cilium_env_step.py [--gammas 1 1.5 2 2.4 3 4 6] \
        [--steps 1.25e-5 5e-5] [--cilia 8] [--duration 12] [--json out.json]
"""

from __future__ import annotations

import argparse
import collections
import json
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cilia_envs.physics.cilium import CiliumParams, simulate
from cilia_envs.physics.cilium.regimes import analyse
from cilia_envs.run_info import git_commit, machine, package_versions


def measure(
    gammas: Sequence[float], steps: Sequence[float], cilia: int, duration: float, seed: int = 7
) -> list[dict]:
    """One row per (Gamma, step): regimes, cruise speed and <V_x^2> (cm/s, cm^2/s^2), wall s."""
    p = CiliumParams()
    rows = []
    for gamma in tqdm(gammas, desc="Gamma", leave=False):
        for dt in steps:
            start = time.perf_counter()
            tr = simulate(
                p, np.full(cilia, gamma), duration, dt=dt, rng=np.random.default_rng(seed)
            )
            wall = time.perf_counter() - start
            runs = [
                analyse(tr.t, tr.top[b, :, 0], p.frequency, 0.5 * p.track_length)
                for b in range(cilia)
            ]
            cruise = 100.0 * np.array([r.cruise_speed for r in runs])
            vx2 = 1e4 * np.array([r.vx2 for r in runs])
            rows.append(
                {
                    "gamma": float(gamma),
                    "dt": float(dt),
                    "wall_seconds": wall,
                    "regimes": dict(collections.Counter(r.regime for r in runs)),
                    "cruise_speed": _mean_and_error(cruise),
                    "vx2": _mean_and_error(vx2),
                }
            )
    return rows


def _mean_and_error(values: np.ndarray) -> tuple[float, float]:
    error = float(values.std(ddof=1) / np.sqrt(values.size)) if values.size > 1 else 0.0
    return float(values.mean()), error


def differences(rows: list[dict]) -> list[dict]:
    """Each row's observables against the first step's at its Gamma (difference, sigmas)."""
    reference = {}
    out = []
    for row in rows:
        ref = reference.setdefault(row["gamma"], row)
        entry = {"gamma": row["gamma"], "dt": row["dt"]}
        for name in ("cruise_speed", "vx2"):
            (value, error), (ref_value, ref_error) = row[name], ref[name]
            combined = float(np.hypot(error, ref_error))
            entry[name] = {
                "relative": (value - ref_value) / ref_value if ref_value else 0.0,
                "sigmas": (value - ref_value) / combined if combined else 0.0,
            }
        entry["same_regimes"] = row["regimes"] == ref["regimes"]
        out.append(entry)
    return out


def markdown(rows: list[dict]) -> list[str]:
    """A Markdown table of the rows and their differences from the reference step."""
    lines = [
        "| Gamma | dt (s) | regimes | cruise (cm/s) | <V_x^2> (cm^2/s^2) | wall s |",
        "|---|---|---|---|---|---|",
    ]
    for row, diff in zip(rows, differences(rows), strict=True):
        cells = []
        for name in ("cruise_speed", "vx2"):
            value, error = row[name]
            d = diff[name]
            # a deterministic observable (seed error ~0) is "resolved" at any difference
            sigmas = f"{d['sigmas']:+.1f}" if abs(d["sigmas"]) < 100 else ">100"
            change = f" ({100 * d['relative']:+.2f} %, {sigmas} sigma)"
            change = "" if row["dt"] == rows[0]["dt"] else change
            cells.append(f"{value:.3f} ± {error:.3f}{change}")
        regimes = ", ".join(f"{k} {v}" for k, v in sorted(row["regimes"].items()))
        lines.append(
            f"| {row['gamma']:g} | {row['dt']:g} | {regimes} | {cells[0]} | {cells[1]} "
            f"| {row['wall_seconds']:.1f} |"
        )
    return lines


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gammas", type=float, nargs="+", default=[1, 1.5, 2, 2.4, 3, 4, 6])
    parser.add_argument("--steps", type=float, nargs="+", default=[1.25e-5, 5e-5])
    parser.add_argument("--cilia", type=int, default=8)
    parser.add_argument("--duration", type=float, default=12.0, help="seconds per run")
    parser.add_argument("--json", type=Path, help="write the rows here")
    args = parser.parse_args(argv)
    rows = measure(args.gammas, args.steps, args.cilia, args.duration)
    print("\n".join(markdown(rows)))
    if args.json:
        record = {
            "rows": rows,
            "differences": differences(rows),
            "machine": machine(),
            "versions": package_versions(),
            "commit": git_commit(short=True),
        }
        args.json.write_text(json.dumps(record, indent=1))


if __name__ == "__main__":
    main()
