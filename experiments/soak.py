"""Soak: every env for many steps at random and extreme actions, with resets; memory watched.

For each env (``gym.make`` of the three ids, their native vector envs, ``swarm_v0``) the soak
steps ``--steps`` env-steps (a vector env's step of B sub-envs counts B; a swarm step counts
one) with actions drawn in blocks: half uniform in [-1, 1], half extremes (-1, 0, 1 and
out-of-range values -10 and 10, which the envs clip). Episodes end at the registered
truncation, and each step also resets with probability ``1 / --reset-every``. It reports,
per env:

* ``steps``, ``resets`` (every episode start after the first: truncations, autoresets and the
  random resets) and ``divergences`` (``info["diverged"]``; expected 0 for a configuration
  the constructors accept);
* ``non_finite``: steps with a non-finite observation or reward (expected 0);
* ``rss_start_mb`` / ``rss_end_mb``: resident memory of the process after the first 1% of the
  steps (compilation and first allocations done) and at the end, and ``rss_growth`` (their
  relative change; the bound is 5%);
* ``seconds`` and ``steps_per_s`` (wall clock: noisy on a shared machine).

Writes ``soak.json`` to ``--out`` and prints one line per env.

    PYTHONPATH=. python experiments/soak.py --steps 1000000 --out /tmp/soak
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import cilia_envs

#: Extreme actions (the envs clip to [-1, 1]).
EXTREMES = np.array([-10.0, -1.0, 0.0, 1.0, 10.0])
#: Largest resident-memory growth the soak accepts (relative).
RSS_GROWTH_BOUND = 0.05
#: Actions drawn per block (one NumPy call per block, not per step).
BLOCK = 4096
SOAK_KWARGS = {
    "CiliaWalker1D-v0": {"nudges": True},
    "CiliaWalker2D-v0": {"nudges": True},
    "CiliaSingleCilium-v0": {},
    "CiliaSwarm-v0": {"nudges": True},
}


#: The forms of a Gymnasium env a soak can run.
FORMS = ("single", "vector")


def rss_mb() -> float:
    """Resident set size of this process now (MiB; Linux ``/proc/self/statm``)."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:  # not Linux: the peak is the best there is (KiB on Linux, bytes on macOS)
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def action_blocks(rng: np.random.Generator, shape: tuple[int, ...]) -> Iterator[np.ndarray]:
    """Endless float32 actions of ``shape``: per step, uniform in [-1, 1] or an extreme."""
    while True:
        uniform = rng.uniform(-1.0, 1.0, (BLOCK, *shape))
        extreme = EXTREMES[rng.integers(len(EXTREMES), size=(BLOCK, *shape))]
        pick = rng.random(BLOCK) < 0.5
        yield from np.where(pick.reshape(-1, *[1] * len(shape)), uniform, extreme).astype(
            np.float32
        )


class Tally:
    """Counts of one soak and the memory at the start and the end."""

    def __init__(self, name: str, total: int) -> None:
        self.name, self.total = name, total
        self.steps = self.resets = self.divergences = self.non_finite = 0
        self.rss_start = math.nan
        self.t0 = time.perf_counter()
        self.warm_at = max(1, total // 100)

    def count(self, steps: int, obs: Any, reward: Any, diverged: Any, resets: int) -> None:
        """Add one step's outcome (``steps`` env-steps of it)."""
        before = self.steps
        self.steps += steps
        self.resets += resets
        self.divergences += int(np.count_nonzero(diverged))
        finite = np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))
        self.non_finite += 0 if finite else 1
        if before < self.warm_at <= self.steps:
            self.rss_start = rss_mb()
            self.t0 = time.perf_counter()
            self.warm_steps = self.steps

    def report(self) -> dict[str, Any]:
        """The figures of the soak (see the module docstring); the end memory is read now."""
        end = rss_mb()
        seconds = time.perf_counter() - self.t0
        timed = self.steps - getattr(self, "warm_steps", 0)
        return {
            "env": self.name,
            "steps": self.steps,
            "resets": self.resets,
            "divergences": self.divergences,
            "non_finite": self.non_finite,
            "rss_start_mb": round(self.rss_start, 1),
            "rss_end_mb": round(end, 1),
            "rss_growth": round(end / self.rss_start - 1.0, 4),
            "seconds": round(seconds, 1),
            "steps_per_s": round(timed / seconds) if seconds > 0 else None,
        }


def soak_single(env_id: str, steps: int, reset_every: int, seed: int) -> dict[str, Any]:
    """``gym.make(env_id)`` for ``steps`` steps."""
    env = gym.make(env_id, **SOAK_KWARGS[env_id])
    rng = np.random.default_rng(seed)
    acts = action_blocks(rng, env.action_space.shape)
    env.reset(seed=seed)
    tally = Tally(env_id, steps)
    while tally.steps < steps:
        obs, reward, terminated, truncated, info = env.step(next(acts))
        again = terminated or truncated or rng.random() < 1.0 / reset_every
        tally.count(1, obs, reward, info["diverged"], int(again))
        if again:
            env.reset()
    return tally.report()


def soak_vector(env_id: str, steps: int, n_envs: int, reset_every: int, seed: int) -> dict:
    """The native vector env of ``n_envs`` sub-envs for ``steps`` env-steps (same-step resets)."""
    env = gym.make_vec(
        env_id,
        num_envs=n_envs,
        vectorization_mode="vector_entry_point",
        autoreset_mode="SameStep",
        **SOAK_KWARGS[env_id],
    )
    rng = np.random.default_rng(seed)
    acts = action_blocks(rng, env.action_space.shape)
    env.reset(seed=seed)
    tally = Tally(f"{env_id} vector B={n_envs}", steps)
    while tally.steps < steps:
        obs, reward, terminated, truncated, info = env.step(next(acts))
        mask = rng.random(n_envs) < 1.0 / reset_every
        done = terminated | truncated
        tally.count(n_envs, obs, reward, info["diverged"], int(np.count_nonzero(done | mask)))
        mask &= ~done  # the finished ones were reset in this step already
        if mask.any():
            env.unwrapped.reset(options={"reset_mask": mask})
    return tally.report()


def soak_swarm(steps: int, n_walkers: int, reset_every: int, seed: int) -> dict[str, Any]:
    """``swarm_v0.parallel_env(n_walkers=...)`` for ``steps`` parallel steps."""
    from cilia_envs import swarm_v0

    env = swarm_v0.parallel_env(n_walkers=n_walkers, nudges=True)
    rng = np.random.default_rng(seed)
    acts = action_blocks(rng, (n_walkers, *env.action_space("walker_0").shape))
    env.reset(seed=seed)
    tally = Tally(f"swarm_v0 n_walkers={n_walkers}", steps)
    while tally.steps < steps:
        block = next(acts)
        obs, rewards, _, _, infos = env.step(dict(zip(env.possible_agents, block, strict=True)))
        again = not env.agents or rng.random() < 1.0 / reset_every
        diverged = [i["diverged"] for i in infos.values()][:1]  # one flag per arena
        tally.count(1, list(obs.values()), list(rewards.values()), diverged, int(again))
        if again:
            env.reset()
    return tally.report()


def run(
    steps: int,
    n_envs: int,
    swarm_steps: int,
    n_walkers: int = 4,
    reset_every: int = 500,
    seed: int = 0,
    cilium_steps: int | None = None,
    log: Callable[[str], None] = print,
    only: tuple[str, ...] = (),
    forms: tuple[str, ...] = FORMS,
) -> list[dict[str, Any]]:
    """Soak every env (or those ``only`` names) in each of ``forms``.

    ``cilium_steps`` is the env-steps of the single cilium's envs; ``forms`` picks the
    Gymnasium envs' single and/or vector form (the swarm has one).
    """
    rows = []
    for env_id in cilia_envs.ENV_IDS:
        if only and env_id not in only:
            continue
        n = cilium_steps if env_id == "CiliaSingleCilium-v0" and cilium_steps else steps
        for form in forms:
            row = (
                soak_single(env_id, n, reset_every, seed)
                if form == "single"
                else soak_vector(env_id, n, n_envs, reset_every, seed)
            )
            log(line(row))
            rows.append(row)
    if not only or "swarm_v0" in only:
        row = soak_swarm(swarm_steps, n_walkers, reset_every, seed)
        log(line(row))
        rows.append(row)
    return rows


def line(row: dict[str, Any]) -> str:
    """One printed line of a soak's figures."""
    ok = row["divergences"] == 0 and row["non_finite"] == 0
    ok = ok and row["rss_growth"] <= RSS_GROWTH_BOUND
    return (
        f"{row['env']:<36} steps {row['steps']:>9} resets {row['resets']:>7} "
        f"divergences {row['divergences']} non-finite {row['non_finite']} "
        f"RSS {row['rss_start_mb']:.1f} -> {row['rss_end_mb']:.1f} MiB "
        f"({100 * row['rss_growth']:+.2f}%) {row['steps_per_s']} steps/s "
        f"{'ok' if ok else 'FAIL'}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000, help="env-steps per env")
    parser.add_argument(
        "--cilium-steps",
        type=int,
        default=None,
        help="env-steps of the single cilium's envs (default: --steps)",
    )
    parser.add_argument("--swarm-steps", type=int, default=None, help="default: --steps")
    parser.add_argument("--num-envs", type=int, default=64, help="sub-envs of the vector envs")
    parser.add_argument("--walkers", type=int, default=4)
    parser.add_argument(
        "--reset-every", type=int, default=500, help="mean steps between random resets"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--only", nargs="*", default=(), help="env ids (or swarm_v0) to soak")
    parser.add_argument(
        "--forms", nargs="+", choices=FORMS, default=FORMS, help="single and/or vector envs"
    )
    parser.add_argument("--out", type=Path, default=Path("."))
    args = parser.parse_args()
    rows = run(
        args.steps,
        args.num_envs,
        args.swarm_steps or args.steps,
        args.walkers,
        args.reset_every,
        args.seed,
        args.cilium_steps,
        only=tuple(args.only),
        forms=tuple(args.forms),
    )
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "soak.json").write_text(
        json.dumps({"rows": rows, "args": vars(args)}, indent=2, default=str)
    )


if __name__ == "__main__":
    main()
