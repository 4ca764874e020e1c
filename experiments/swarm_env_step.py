"""What the swarm's engine step costs in Fig 6 observables: Euler at 1 ms, symplectic at 5 ms.

For each Gamma and each engine (``--engines SCHEME:PHYSICS_DT ...``; default the swarm's
engine before 0.2, ``euler:0.001``, and now, ``symplectic:0.005``), ``--arenas`` arenas of
``--walkers`` walkers on one plate (:class:`~cilia_envs.envs.swarm_core.SwarmCore`, passive,
constant Gamma, the env's own mode classifier) run ``--duration`` seconds from the same seeds.
Per arena:

* the **spinning fraction**, the share of walker-intervals in a rotation mode (Fig 6's
  statistic);
* the **switching rate**, switches between locomotion modes per walker per 100 s
  (:func:`~cilia_envs.analysis.switching.switching_events` on each walker's labels);
* diverged arenas (each stops at its divergence and is counted, not averaged).

Each value is the mean over arenas with its standard error; each engine after the first gets
its difference from the first in units of the combined standard error. The wall seconds are
the engine calls' and the classifier's, compilation excluded (one warm-up interval first).

    PYTHONPATH=. python experiments/swarm_env_step.py [--gammas 1.5 4 6] [--walkers 8] \
        [--arenas 16] [--duration 300] [--engines euler:0.001 symplectic:0.005] [--json out]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cilia_envs.accuracy.estimates import standard_error
from cilia_envs.analysis.modes import Mode
from cilia_envs.analysis.switching import switching_events
from cilia_envs.envs.swarm_config import SwarmConfig
from cilia_envs.envs.swarm_core import SwarmCore
from cilia_envs.run_info import write_record
from cilia_envs.validation import check_positive

#: The swarm's engine before version 0.2 and its default now (scheme, physics_dt in s).
ENGINES: tuple[tuple[str, float], ...] = (("euler", 0.001), ("symplectic", 0.005))
SPINNING = (Mode.ROTATION_CW, Mode.ROTATION_CCW)


def parse_engine(text: str) -> tuple[str, float]:
    """``"SCHEME:PHYSICS_DT"`` -> ``(scheme, physics_dt)``; ``ValueError`` naming the form."""
    scheme, sep, dt = text.partition(":")
    if not sep:
        raise ValueError(
            f"an engine must be SCHEME:PHYSICS_DT (e.g. symplectic:0.005), got {text!r}"
        )
    return scheme, check_positive("physics_dt", float(dt))


def run_engine(
    gamma: float,
    scheme: str,
    physics_dt: float,
    walkers: int,
    arenas: int,
    duration: float,
    seed: int,
) -> dict:
    """One engine at one Gamma: per-arena spinning fractions and switching rates, wall seconds."""
    config = SwarmConfig(
        n_walkers=walkers,
        shared_plate=True,
        task="none",
        scheme=scheme,
        physics_dt=physics_dt,
        trail_length=0,
        max_cycles=10**9,
    )
    core = SwarmCore(config, n_arenas=arenas)
    core.reset_arenas(
        np.arange(arenas), [np.random.default_rng([seed, b]) for b in range(arenas)], None
    )
    # the action whose Gamma (gamma_of_action: gamma_max (a + 1) / 2) is ``gamma``
    action = np.full((arenas, walkers, 1), 2.0 * gamma / config.gamma_max - 1.0)
    core.step(action)  # compiles the kernel for this scheme outside the timing
    n_steps = round(duration / config.control_dt)
    labels = np.empty((n_steps, arenas, walkers), dtype=np.int8)
    alive = np.ones(arenas, dtype=bool)
    start = time.perf_counter()
    for k in range(n_steps):
        core.step(action)
        labels[k] = core.modes
        alive &= ~core.diverged
    wall = time.perf_counter() - start
    t = config.control_dt * np.arange(n_steps)
    spinning = np.isin(labels, SPINNING).mean(axis=(0, 2))
    rates = np.array(
        [
            np.mean([len(switching_events(labels[:, b, w], t)) for w in range(walkers)])
            * 100.0
            / duration
            for b in range(arenas)
        ]
    )
    return {
        "gamma": float(gamma),
        "scheme": scheme,
        "physics_dt": float(physics_dt),
        "wall_seconds": wall,
        "diverged": int(np.sum(~alive)),
        "spinning_fraction": _mean_and_error(spinning[alive]),
        "switching_rate": _mean_and_error(rates[alive]),
    }


def _mean_and_error(values: np.ndarray) -> tuple[float, float]:
    """Mean over the arenas and its standard error (0 for a single arena)."""
    return float(np.mean(values)), standard_error(values) or 0.0


def measure(
    gammas: Sequence[float],
    engines: Sequence[tuple[str, float]] = ENGINES,
    walkers: int = 8,
    arenas: int = 16,
    duration: float = 300.0,
    seed: int = 0,
) -> list[dict]:
    """One row per (Gamma, engine), engines in the given order (the first is the reference)."""
    return [
        run_engine(g, scheme, dt, walkers, arenas, duration, seed)
        for g in tqdm(gammas, desc="Gamma", leave=False)
        for scheme, dt in engines
    ]


def differences(rows: list[dict]) -> list[dict]:
    """Each row against the first row of its Gamma: difference / combined standard error."""
    first: dict[float, dict] = {}
    out = []
    for row in rows:
        ref = first.setdefault(row["gamma"], row)
        entry = {"gamma": row["gamma"], "scheme": row["scheme"], "physics_dt": row["physics_dt"]}
        for name in ("spinning_fraction", "switching_rate"):
            (value, error), (ref_value, ref_error) = row[name], ref[name]
            combined = float(np.hypot(error, ref_error))
            delta = value - ref_value
            entry[name] = {"difference": delta, "sigmas": delta / combined if combined else 0.0}
        entry["speedup"] = ref["wall_seconds"] / row["wall_seconds"]
        out.append(entry)
    return out


def markdown(rows: list[dict]) -> list[str]:
    """The table of ``docs/swarm.md``: one line per (Gamma, engine)."""
    lines = [
        "| Gamma | scheme, physics_dt | wall s | speed-up | diverged | spinning fraction "
        "| switches / walker / 100 s |",
        "|---|---|---|---|---|---|---|",
    ]
    for row, diff in zip(rows, differences(rows), strict=True):
        cells = []
        for name in ("spinning_fraction", "switching_rate"):
            value, error = row[name]
            sig = diff[name]["sigmas"]
            cells.append(f"{value:.3f} ± {error:.3f} ({sig:+.1f} sigma)")
        lines.append(
            f"| {row['gamma']:g} | {row['scheme']}, {row['physics_dt'] * 1e3:g} ms "
            f"| {row['wall_seconds']:.1f} | {diff['speedup']:.2f}x | {row['diverged']} | "
            + " | ".join(cells)
            + " |"
        )
    return lines


def main(argv: Sequence[str] | None = None) -> None:
    """Command-line entry point (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gammas", type=float, nargs="+", default=[1.5, 4.0, 6.0])
    parser.add_argument(
        "--engines",
        type=parse_engine,
        nargs="+",
        default=list(ENGINES),
        help="SCHEME:PHYSICS_DT, the first is the reference",
    )
    parser.add_argument("--walkers", type=int, default=8)
    parser.add_argument("--arenas", type=int, default=16)
    parser.add_argument("--duration", type=float, default=300.0, help="seconds per arena")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    rows = measure(args.gammas, args.engines, args.walkers, args.arenas, args.duration, args.seed)
    print("\n".join(markdown(rows)))
    if args.json is not None:
        args_record = {k: v for k, v in vars(args).items() if k != "json"}
        write_record(args.json, args=args_record, rows=rows, differences=differences(rows))


if __name__ == "__main__":
    main()
