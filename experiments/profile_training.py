"""Where a training run's time goes: the env, the SB3 adapter, rollouts' policy calls, updates.

Usage::

    PYTHONPATH=. python experiments/profile_training.py --algo ppo --env CiliaWalker2D-v0 \
        --n-timesteps 32768 --out /tmp/profile

Trains with the entry of ``agents/hyperparams/<algo>.yml`` (budget overridden) under
``cProfile`` and reports the cumulative time of the functions that make up a step of training,
as fractions of the ``learn`` call. Writes ``profile.json`` (and the raw ``profile.pstats``).
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
from pathlib import Path

from agents.run_spec import load_hyperparams, parse_env_kwargs
from agents.train import train

#: Reported parts: label -> (file suffix, function name) as pstats names them.
PARTS = {
    "learn (PPO)": ("stable_baselines3/common/on_policy_algorithm.py", "learn"),
    "learn (SAC)": ("stable_baselines3/common/off_policy_algorithm.py", "learn"),
    "env: native vector env step": ("cilia_envs/envs/adapters.py", "step"),
    # the walker cores call the engine kernel directly (ActiveSolid.bound_kernel); the profiler
    # names a compiled copy (kernels.compiled_kernel) by its template's code object
    "env: physics kernel (2D)": ("cilia_envs/physics/kernels.py", "_advance_2d_impl"),
    "env: physics kernel (1D)": ("cilia_envs/physics/kernels.py", "_advance_1d_impl"),
    "SB3 adapter step_wait": ("cilia_envs/envs/sb3.py", "step_wait"),
    "rollout collection (PPO)": (
        "stable_baselines3/common/on_policy_algorithm.py",
        "collect_rollouts",
    ),
    "rollout collection (SAC)": (
        "stable_baselines3/common/off_policy_algorithm.py",
        "collect_rollouts",
    ),
    "gradient updates (PPO)": ("stable_baselines3/ppo/ppo.py", "train"),
    "gradient updates (SAC)": ("stable_baselines3/sac/sac.py", "train"),
}


def cumulative(stats: pstats.Stats, suffix: str, name: str) -> float:
    """Cumulative seconds of the function ``name`` defined in a file ending with ``suffix``.

    For methods of the same name in one file (``CoreEnv.step`` and
    ``CoreVectorEnv.step``), the largest is taken: the one the run used.
    """
    times = [
        v[3] for (file, _, func), v in stats.stats.items() if func == name and file.endswith(suffix)
    ]
    return max(times, default=0.0)


def summarize(stats: pstats.Stats) -> dict[str, dict[str, float]]:
    """Seconds of each of :data:`PARTS` and their fractions of the ``learn`` call."""
    seconds = {label: cumulative(stats, *where) for label, where in PARTS.items()}
    total = max(seconds["learn (PPO)"], seconds["learn (SAC)"])
    fractions = {k: v / total for k, v in seconds.items() if v > 0}
    return {"seconds": seconds, "fraction_of_learn": fractions}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--algo", default="ppo")
    p.add_argument("--env", default="CiliaWalker2D-v0")
    p.add_argument("--env-kwargs", nargs="*", metavar="KEY:VALUE")
    p.add_argument("--n-timesteps", type=int, default=32768)
    p.add_argument("--out", type=Path, default=Path("/tmp/profile"))
    args = p.parse_args()
    spec = load_hyperparams(
        args.algo,
        args.env,
        env_kwargs=parse_env_kwargs(args.env_kwargs),
        n_timesteps=args.n_timesteps,
    )
    args.out.mkdir(parents=True, exist_ok=True)
    profiler = cProfile.Profile()
    profiler.enable()
    folder = train(spec, seed=0, log_folder=args.out / "runs", verbose=0)
    profiler.disable()
    profiler.dump_stats(args.out / "profile.pstats")
    report = summarize(pstats.Stats(profiler))
    report.update(run=str(folder), timesteps=spec.n_timesteps)
    (args.out / "profile.json").write_text(json.dumps(report, indent=2) + "\n")
    for label, frac in report["fraction_of_learn"].items():
        print(f"{label:>32}: {report['seconds'][label]:8.2f} s  {frac:6.1%}")


if __name__ == "__main__":
    main()
