"""Score plate controllers of CiliaSwarm-v0: open-loop Gamma, a feedback rule, trained models.

Usage (from the repository root)::

    PYTHONPATH=. python agents/plate_eval.py [--gammas 1.5 2.5 4 6] \
        [--runs runs/ppo/CiliaSwarm-v0_seed0] [--episodes 100] [--seed 1000000] [--batch 10] \
        [--max-steps 2000] [--out scores.json] [--plot protocol.png] [--skip-baselines]

The episodes follow :class:`agents.protocol.EvalProtocol`: episode ``i`` is reset with seed
``seed + i`` and runs the env's registered length (or ``--max-steps``). Episodes run ``batch`` at
a time on the native vector env with autoreset disabled. The same policy interface is used:
``policy(obs, info) -> actions``, built per batch from the vector env. Per episode
(:data:`PLATE_MEASURES`):

* ``time_in_band``: the fraction of control intervals with ``|f - c| <= band``
  (``info["in_band"]``, ``f`` the fraction of walkers spinning, ``c`` the command);
* ``mean_error``: the time average of ``|f - c|`` (the reward without the Gamma cost);
* ``return``: the sum of the env's rewards;
* ``mean_gamma`` and ``gamma_energy`` (``sum_t Gamma_t^2 control_dt``, s), as in the walker
  protocol.

:func:`~agents.protocol.summarize` gives the mean, the standard deviation and the 95% CI.
``--plot`` draws, for each policy, its Gamma and the commanded and actual spinning fraction
over the first protocol episode (:func:`trace_plate_episode`, :func:`agents.plots.plot_protocols`).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from agents.baselines import GammaFeedback, schedule_baseline
from agents.protocol import EvalProtocol, PolicyFactory, summarize
from agents.run_spec import parse_env_kwargs
from cilia_envs.schedules import Constant

ENV_ID = "CiliaSwarm-v0"
#: Per-episode measures, in the order tables list them.
PLATE_MEASURES = ("time_in_band", "mean_error", "return", "mean_gamma", "gamma_energy")


@dataclass
class ShakeWhileOffBand(GammaFeedback):
    """Gamma-only feedback: shake while the spinning fraction is off the command, else hold.

    ``Gamma = shake`` while the last interval was outside the band (``info["in_band"]`` False:
    too few or too many walkers spin), which re-draws the walkers' modes. ``Gamma = hold`` while
    it was inside, where the modes persist.
    """

    hold: float = 1.5
    shake: float = 6.0

    def __call__(self, obs: NDArray[np.float32], info: Mapping[str, Any]) -> NDArray[np.float32]:
        """The next interval's actions."""
        off = ~np.asarray(info["in_band"], dtype=bool)
        return self.actions(np.where(off, self.shake, self.hold))


def make_plate_env(n: int, env_kwargs: Mapping[str, Any], max_steps: int | None) -> Any:
    """The native vector env of ``n`` episodes, autoreset disabled."""
    steps = max_steps if max_steps is not None else gym.spec(ENV_ID).max_episode_steps
    return gym.make_vec(
        ENV_ID,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode="Disabled",
        max_episode_steps=steps,
        **dict(env_kwargs),
    )


def run_plate_episodes(
    make_policy: PolicyFactory,
    env_kwargs: Mapping[str, Any] | None = None,
    protocol: EvalProtocol | None = None,
    max_steps: int | None = None,
) -> dict[str, NDArray[np.float64]]:
    """Run the protocol's episodes of CiliaSwarm-v0; return the :data:`PLATE_MEASURES` of each."""
    protocol = protocol or EvalProtocol()
    parts: list[dict[str, NDArray[np.float64]]] = []
    for start in range(0, protocol.n_episodes, protocol.batch):
        n = min(protocol.batch, protocol.n_episodes - start)
        venv = make_plate_env(n, dict(env_kwargs or {}), max_steps)
        policy = make_policy(venv)
        seeds = [protocol.seed + start + b for b in range(n)]
        if hasattr(policy, "reset"):
            policy.reset(seeds)
        parts.append(_run_batch(venv, policy, seeds))
        venv.close()
    return {k: np.concatenate([p[k] for p in parts]) for k in PLATE_MEASURES}


def trace_plate_episode(
    make_policy: PolicyFactory,
    env_kwargs: Mapping[str, Any] | None = None,
    seed: int = EvalProtocol().seed,
    max_steps: int | None = None,
) -> dict[str, Any]:
    """One episode's Gamma, actions, command and spinning fraction per interval (for plots).

    The trace :func:`agents.plots.plot_protocols` draws (``command_name`` is
    ``"commanded_fraction"``, ``mode`` the fraction spinning); the episode is the protocol's
    episode seeded ``seed``, run as :func:`run_plate_episodes` runs it.
    """
    venv = make_plate_env(1, dict(env_kwargs or {}), max_steps)
    policy = make_policy(venv)
    if hasattr(policy, "reset"):
        policy.reset([seed])
    trace: dict[str, list] = {"time": [], "gamma": [], "actions": [], "command": [], "mode": []}
    _run_batch(venv, policy, [seed], trace)
    band = float(venv.unwrapped.config.band)
    venv.close()
    return {**trace, "command_name": "commanded_fraction", "band": band}


def _run_batch(
    venv: Any, policy: Any, seeds: Sequence[int], trace: dict[str, list] | None = None
) -> dict[str, NDArray[np.float64]]:
    """Step the batch to its episodes' ends; sums per episode; sub-env 0 into ``trace``."""
    base = venv.unwrapped
    dt = float(base.control_dt)
    obs, info = venv.reset(seed=list(seeds))
    n = len(seeds)
    sums = {k: np.zeros(n) for k in ("in_band", "error", "return", "gamma", "gamma2")}
    steps = np.zeros(n)
    active = np.ones(n, dtype=bool)
    for _ in range(int(base.max_episode_steps)):
        actions = np.asarray(policy(obs, info), dtype=np.float32)
        command = np.asarray(info["commanded_fraction"])  # the one in force during the step
        obs, reward, terminated, truncated, info = venv.step(actions)
        gamma = np.asarray(info["gamma"])
        error = np.abs(np.asarray(info["spin_fraction"]) - command)
        if trace is not None and active[0]:
            for key, value in (
                ("time", np.asarray(info["time"])[0]),
                ("gamma", gamma[0]),
                ("actions", actions[0].tolist()),
                ("command", command[0]),
                ("mode", np.asarray(info["spin_fraction"])[0]),
            ):
                trace[key].append(value)
        for key, value in (
            ("in_band", np.asarray(info["in_band"], dtype=float)),
            ("error", error),
            ("return", np.asarray(reward)),
            ("gamma", gamma),
            ("gamma2", gamma**2 * dt),
        ):
            sums[key] += np.where(active, value, 0.0)
        steps += active
        active &= ~(terminated | truncated)
        if not active.any():
            break
    return {
        "time_in_band": sums["in_band"] / steps,
        "mean_error": sums["error"] / steps,
        "return": sums["return"],
        "mean_gamma": sums["gamma"] / steps,
        "gamma_energy": sums["gamma2"],
    }


def baselines(gammas: Sequence[float]) -> dict[str, PolicyFactory]:
    """Constant Gamma for each of ``gammas`` (open-loop) and :class:`ShakeWhileOffBand`."""
    out: dict[str, PolicyFactory] = {
        f"constant Gamma = {g:g}": schedule_baseline(Constant(float(g))) for g in gammas
    }
    out["shake while off the band (hold 1.5, shake 6)"] = ShakeWhileOffBand.factory()
    return out


def evaluate_all(
    policies: Mapping[str, PolicyFactory],
    env_kwargs: Mapping[str, Any],
    protocol: EvalProtocol,
    max_steps: int | None = None,
) -> dict[str, Any]:
    """Per-episode measures and their summary for each named policy."""
    scores = {}
    for name, make in policies.items():
        episodes = run_plate_episodes(make, env_kwargs, protocol, max_steps)
        scores[name] = {
            "episodes": {k: v.tolist() for k, v in episodes.items()},
            "summary": summarize(episodes),
        }
    return scores


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line (see the module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--gammas", type=float, nargs="*", default=[1.5, 2.5, 4.0, 6.0])
    p.add_argument("--runs", type=Path, nargs="*", default=[], help="agents/train.py run folders")
    p.add_argument(
        "--skip-baselines", action="store_true", help="score the runs only (no constants, no rule)"
    )
    p.add_argument("--env-kwargs", nargs="*", default=[], help="CiliaSwarm-v0 arguments")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=1_000_000)
    p.add_argument("--batch", type=int, default=10, help="episodes side by side")
    p.add_argument("--max-steps", type=int, default=None, help="steps per episode [2000]")
    p.add_argument("--out", type=Path, default=None, help="write the scores as JSON here")
    p.add_argument(
        "--plot", type=Path, default=None, help="draw each policy's first protocol episode here"
    )
    args = p.parse_args(argv)
    for name in ("episodes", "batch", "max_steps"):
        value = getattr(args, name)
        if value is not None and value < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    """Score the baselines and any run folders; print a table, optionally write JSON."""
    args = parse_args(argv)
    env_kwargs = parse_env_kwargs(args.env_kwargs)
    policies = {} if args.skip_baselines else baselines(args.gammas)
    if not policies and not args.runs:
        raise SystemExit("plate_eval: --skip-baselines needs --runs")
    if args.runs:
        from agents.evaluate import model_policy

        for run in args.runs:
            label = f"PPO {run.as_posix()}"  # the whole path: two runs may share a name
            if label in policies:
                raise SystemExit(f"plate_eval: --runs names {run} twice")
            policies[label] = model_policy(run, ENV_ID, env_kwargs)
    protocol = EvalProtocol(n_episodes=args.episodes, seed=args.seed, batch=args.batch)
    scores = evaluate_all(policies, env_kwargs, protocol, args.max_steps)
    for name, score in scores.items():
        s, e = score["summary"]["time_in_band"], score["summary"]["mean_error"]
        print(
            f"{name:48s} time in band {s['mean']:.3f} +- {s['ci95']:.3f}"
            f"   |f - c| {e['mean']:.3f} +- {e['ci95']:.3f}   (n = {s['n']})"
        )
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        record = {"env_kwargs": env_kwargs, "max_steps": args.max_steps, "scores": scores}
        args.out.write_text(json.dumps(record, indent=1))
    if args.plot is not None:
        from agents.plots import plot_protocols

        traces = {
            f"{name} (episode seed {args.seed})": trace_plate_episode(
                make, env_kwargs, args.seed, args.max_steps
            )
            for name, make in policies.items()
        }
        args.plot.parent.mkdir(parents=True, exist_ok=True)
        plot_protocols(traces, args.plot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
