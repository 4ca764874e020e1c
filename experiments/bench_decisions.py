"""A 1 s decision of CiliaWalker2D-v0 three ways, side by side: what the env options cost and save.

For each batch size B this times one decision (10 control intervals, the 2D recipe's) of the
native vector env in interleaved rounds (:func:`bench_envs.interleaved`):

* ``decision_steps=10``: one env call (the core loops its compiled interval);
* ``python loop``: ``decision_steps=1`` and ten env calls from Python, what a
  ``VecEnvWrapper`` that repeats the action (``agents.wrappers.ActionRepeat``) does;
* ``observe_mode=False``: the python loop without the mode block of the observation (0.2's
  observation), the price of showing the policy what its reward reads;
* ``SB3 decision_steps=10`` and ``SB3 ActionRepeat``: the same decision through the SB3
  ``VecEnv`` adapter (:func:`~cilia_envs.envs.sb3.make_sb3_vec_env`, what a PPO run steps),
  one call with the env option against ``agents.wrappers.ActionRepeat(repeat=10)`` (0.2's
  recipe: ten adapter steps, each converting the infos to SB3's list of dicts).

It prints decisions/s (sub-env decisions per second) and each way's cost against the python
loop, medians of the rounds' ratios. Zero actions (Gamma at half its range).

    PYTHONPATH=. NUMBA_NUM_THREADS=1 python experiments/bench_decisions.py [--smoke] \
        [--sizes 1 32 256] [--repeats 5]
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym
import numpy as np

from experiments.bench_envs import interleaved

ENV_ID = "CiliaWalker2D-v0"
#: Control intervals per decision (the 2D recipe's 1 s).
K = 10
#: The ways compared: name -> (env kwargs, env calls per decision). The last is the baseline.
WAYS = {
    "decision_steps=10": ({"decision_steps": K}, 1),
    "observe_mode=False": ({"observe_mode": False}, K),
    "SB3 decision_steps=10": ({"decision_steps": K, "sb3": True}, 1),
    "SB3 ActionRepeat": ({"sb3": True}, K),
    "python loop": ({}, K),
}
BASELINE = "python loop"


def decision_runner(num_envs: int, env_kwargs: dict, calls: int) -> Callable[[int], None]:
    """``run(n)``: n decisions, each ``calls`` steps of the native vector env (or the SB3 one).

    With ``sb3`` in ``env_kwargs`` the SB3 adapter is stepped, wrapped in ``ActionRepeat`` when
    a decision takes several calls.
    """
    kwargs = dict(env_kwargs)
    actions = np.zeros((num_envs, 1), np.float32)
    if kwargs.pop("sb3", False):
        from agents.wrappers import ActionRepeat
        from cilia_envs.envs.sb3 import make_sb3_vec_env

        venv = make_sb3_vec_env(ENV_ID, num_envs=num_envs, seed=0, monitor=False, **kwargs)
        if calls > 1:
            venv = ActionRepeat(venv, repeat=calls)
        venv.reset()

        def run_sb3(n: int) -> None:
            for _ in range(n):
                venv.step(actions)

        return run_sb3
    vec = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    vec.reset(seed=0)

    def run(n: int) -> None:
        for _ in range(n * calls):
            vec.step(actions)

    return run


def measure(num_envs: int, decisions: int, repeats: int) -> dict[str, dict[str, float]]:
    """Per way: sub-env decisions/s and the cost ratio against the python loop (medians)."""
    runners = {name: decision_runner(num_envs, kw, c) for name, (kw, c) in WAYS.items()}
    seconds = interleaved(runners, dict.fromkeys(runners, decisions), repeats)
    base = np.asarray(seconds[BASELINE])
    return {
        name: {
            "decisions_per_s": float(num_envs / np.median(s)),
            "cost_ratio": float(np.median(np.asarray(s) / base)),
        }
        for name, s in seconds.items()
    }


def main(argv: Sequence[str] | None = None) -> dict[int, dict[str, dict[str, float]]]:
    """Parse ``argv``, measure, print the markdown table."""
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[1, 32, 256])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--smoke", action="store_true", help="a few decisions, to check it runs")
    args = p.parse_args(argv)
    results = {}
    print("| B | " + " | ".join(f"{n}: decisions/s (cost)" for n in WAYS) + " |")
    print("|---|" + "---|" * len(WAYS))
    for b in args.sizes:
        decisions = 2 if args.smoke else max(4, 2000 // b)
        results[b] = row = measure(b, decisions, 1 if args.smoke else args.repeats)
        cells = [f"{row[n]['decisions_per_s']:.0f} ({row[n]['cost_ratio']:.2f}x)" for n in WAYS]
        print(f"| {b} | " + " | ".join(cells) + " |")
    return results


if __name__ == "__main__":
    main()
