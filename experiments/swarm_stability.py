"""Where the swarm's engine diverges: a stress sweep over schemes, steps and Gamma.

Each cell drives ``swarm_v0`` for ``--intervals`` control intervals at extreme actions (every
walker's Gamma at full with probability 0.8, else off; seeded) and counts the walker-intervals
flagged diverged (an arena that diverges is reset and goes on). "refused" marks a cell where
the engine's own alignment check, ``dt |V| / tau_n < 2``, rejects the step at that Gamma. Two
scenes: ``crowd``, 8 walkers in a 9 cm disk, and ``aligned``, the default 10 walkers in the
18 cm disk started with aligned cilia, so they cross the arena at full speed and collide. The
envs' construction check is bypassed (:func:`unchecked`) to find the onset; each row also gives
the largest Gamma that check admits at its scheme and step. ``docs/physics.md`` quotes a run.

    PYTHONPATH=. python experiments/swarm_stability.py [--engines euler:0.001 ...] \
        [--gammas 6 10 20 40 100] [--intervals 300] [--json out.json]
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from tqdm import tqdm

import cilia_envs.envs.stability
from cilia_envs.envs.swarm_env import SwarmParallelEnv
from cilia_envs.run_info import write_record
from experiments.swarm_env_step import parse_engine

SCENES: dict[str, dict] = {
    "crowd": {"n_walkers": 8, "arena_radius_cm": 9.0},
    "aligned": {"n_walkers": 10, "init": "aligned"},
}
ENGINES = (
    ("euler", 0.001),
    ("euler", 0.005),
    ("symplectic", 0.005),
    ("symplectic", 0.01),
    ("symplectic", 0.02),
    ("symplectic", 0.05),
)


def divergences(intervals: int = 200, seed: int = 0, **kwargs: object) -> int:
    """Diverged walker-intervals of swarm_v0 at extreme actions (80% full Gamma, else off)."""
    env = SwarmParallelEnv(**kwargs)
    env.reset(seed=seed)
    rng, diverged = np.random.default_rng(seed), 0
    for t in range(intervals):
        actions = {
            a: np.where(rng.random(env.action_space(a).shape) < 0.8, 1.0, -1.0).astype(np.float32)
            for a in env.agents
        }
        infos = env.step(actions)[4]
        diverged += sum(bool(info["diverged"]) for info in infos.values())
        if not env.agents:
            env.reset(seed=seed + t + 1)
    return diverged


def _cell(intervals: int, **kwargs: object) -> int | None:
    """:func:`divergences`, or None where the engine refuses the step outright.

    ``ActiveSolid.advance`` checks the alignment limit ``dt |V| / tau_n < 2`` at every call
    (no bypass): a coarse step at a large Gamma is refused, not run.
    """
    try:
        return divergences(intervals, **kwargs)
    except ValueError as error:
        if "alignment" not in str(error):
            raise
        return None


@contextmanager
def unchecked() -> Iterator[None]:
    """Construct swarms without the construction-time contact check (to find the onset)."""
    check = cilia_envs.envs.stability.check_contact_stability
    cilia_envs.envs.stability.check_contact_stability = lambda *args: None
    try:
        yield
    finally:
        cilia_envs.envs.stability.check_contact_stability = check


def admitted_gamma(scheme: str, physics_dt: float, scene: dict) -> float:
    """The largest ``gamma_max`` the construction check admits (its rejection of 1000 says)."""
    try:
        SwarmParallelEnv(gamma_max=1000.0, scheme=scheme, physics_dt=physics_dt, **scene)
    except ValueError as error:
        found = re.search(r"gamma_max <= ([0-9.e+-]+)", str(error))
        return float(found.group(1)) if found else 0.0
    return 1000.0


def sweep(
    engines: Sequence[tuple[str, float]],
    gammas: Sequence[float],
    intervals: int,
    scenes: Sequence[str] = tuple(SCENES),
) -> list[dict]:
    """One row per (engine, scene): divergences per Gamma and the Gamma the check admits."""
    rows = []
    for scheme, dt in tqdm(engines, desc="engine", leave=False):
        for name in scenes:
            scene = dict(SCENES[name], scheme=scheme, physics_dt=dt, control_dt=max(0.1, dt))
            with unchecked():
                counts = {g: _cell(intervals, gamma_max=g, **scene) for g in gammas}
            rows.append(
                {
                    "scheme": scheme,
                    "physics_dt": dt,
                    "scene": name,
                    "diverged": counts,
                    "admitted_gamma": admitted_gamma(scheme, dt, SCENES[name]),
                }
            )
    return rows


def markdown(rows: list[dict]) -> list[str]:
    """Table: one line per engine; cells "crowd / aligned" (the admitted Gamma once if equal)."""
    gammas = list(rows[0]["diverged"])
    lines = [
        "| scheme, physics_dt | "
        + " | ".join(f"Gamma {g:g}" for g in gammas)
        + " | admitted gamma_max |",
        "|---|" + "---|" * (len(gammas) + 1),
    ]
    engines = dict.fromkeys((r["scheme"], r["physics_dt"]) for r in rows)
    for scheme, dt in engines:
        mine = [r for r in rows if (r["scheme"], r["physics_dt"]) == (scheme, dt)]
        cells = [" / ".join(_count(r["diverged"][g]) for r in mine) for g in gammas]
        admitted = " / ".join(dict.fromkeys(f"{r['admitted_gamma']:g}" for r in mine))
        lines.append(f"| {scheme}, {dt * 1e3:g} ms | " + " | ".join(cells) + f" | <= {admitted} |")
    return lines


def _count(diverged: int | None) -> str:
    return "refused" if diverged is None else str(diverged)


def main(argv: Sequence[str] | None = None) -> None:
    """Command-line entry point (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engines", type=parse_engine, nargs="+", default=list(ENGINES))
    parser.add_argument("--gammas", type=float, nargs="+", default=[6.0, 10.0, 20.0, 40.0, 100.0])
    parser.add_argument("--intervals", type=int, default=300)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    rows = sweep(args.engines, args.gammas, args.intervals)
    print("\n".join(markdown(rows)))
    if args.json is not None:
        args_record = {k: v for k, v in vars(args).items() if k != "json"}
        write_record(args.json, args=args_record, rows=rows)


if __name__ == "__main__":
    main()
