"""Measure where the single cilium's scheme stays bounded, beside the construction-time bound.

Usage (from the repository root)::

    PYTHONPATH=. python experiments/cilium_stability.py [--seconds 5] [--out cilium_stability.json]

For each (reading, Gamma) of ``CASES``, the steps ``control_dt / n`` (``n`` from ``DIVISORS``,
largest step first) are tried in a stress run until one stays bounded: 8 sub-envs of
CiliaSingleCilium-v0 for ``--seconds``, half at ``gamma_max``, half at random Gamma. The
construction check is bypassed here (the point is to find where the scheme fails), and each
row prints the bound of :func:`cilia_envs.physics.cilium.stability.step_limit` beside the
largest stable step and the smallest diverged one: the bound must lie below the first.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from unittest import mock

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import cilia_envs  # noqa: F401 (registers the envs)
from cilia_envs.physics.cilium import CiliumParams
from cilia_envs.physics.cilium.stability import step_limit

CONTROL_DT = 0.025
#: Steps tried, as control_dt / n.
DIVISORS = (250, 300, 400, 500, 625, 800, 1000, 1250, 2000)
#: (reading, Gamma) pairs of the map in the stability module's docstring.
CASES = (
    ("paper", 6.0),
    ("paper", 20.0),
    ("paper", 30.0),
    ("paper", 38.0),
    ("load-as-mass", 2.4),
    ("load-as-mass", 6.0),
    ("load-as-mass", 20.0),
)


def stays_bounded(
    params: CiliumParams, gamma_max: float, physics_dt: float, seconds: float, seed: int = 0
) -> bool:
    """Whether 8 sub-envs at extreme and random Gamma run ``seconds`` without divergence."""
    n = 8
    with mock.patch("cilia_envs.envs.cilium_config.check_stability"):
        env = gym.make_vec(
            "CiliaSingleCilium-v0",
            num_envs=n,
            vectorization_mode="vector_entry_point",
            params=params,
            gamma_max=gamma_max,
            physics_dt=physics_dt,
        )
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    try:
        for _ in range(round(seconds / CONTROL_DT)):
            actions = np.ones((n, 1), np.float32)
            actions[n // 2 :, 0] = rng.uniform(-1.0, 1.0, n - n // 2)
            if env.step(actions)[4]["diverged"].any():
                return False
        return True
    finally:
        env.close()


def measure(reading: str, gamma: float, seconds: float) -> dict[str, float | str | None]:
    """The largest stable step of ``DIVISORS``, the next larger (diverged) one, and the bound."""
    params = CiliumParams.readings()[reading]
    stable, diverged = None, None
    for n in DIVISORS:
        dt = CONTROL_DT / n
        if stays_bounded(params, gamma, dt, seconds):
            stable = dt
            break
        diverged = dt
    return {
        "reading": reading,
        "gamma": gamma,
        "bound_s": step_limit(params, gamma),
        "stable_s": stable,
        "diverged_s": diverged,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="stress run length, s")
    parser.add_argument("--out", type=Path, default=Path("cilium_stability.json"))
    args = parser.parse_args()
    rows = [measure(reading, gamma, args.seconds) for reading, gamma in tqdm(CASES)]
    print("| reading | Gamma | bound | stable at | diverged at |\n|---|---|---|---|---|")
    for row in rows:
        cells = [f"{row[k]:.2e}" if row[k] else "-" for k in ("bound_s", "stable_s", "diverged_s")]
        print(f"| {row['reading']} | {row['gamma']:g} | " + " | ".join(cells) + " |")
    args.out.write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
