"""Per-walker agents on ``swarm_v0``: one PPO policy shared by every walker (SuperSuit + SB3).

Usage (from the repository root; needs the ``rl`` extra, which includes SuperSuit)::

    # train: every walker of every arena is one sub-env of one SB3 VecEnv
    PYTHONPATH=. python agents/train_swarm.py train [--n-timesteps 200000] [--arenas 4] \
        [--env-kwargs n_walkers:6 force_max:0.2] [--seed 0] [--out runs/swarm/ppo_seed0]
    # score trained policies (--model is repeatable) beside the two baselines (no nudges; the
    # local rule), or alone with --skip-baselines: agents/evaluate.py --env swarm_v0 with this
    # script's env arguments (a thin wrapper)
    PYTHONPATH=. python agents/train_swarm.py evaluate --model runs/swarm/ppo_seed0/model.zip \
        [--skip-baselines] [--episodes 100] [--seed 1000000] [--batch 10] [--out scores.json] \
        [--plot docs/figures/swarm_v0_protocol.png]

This is the usual PettingZoo route into SB3. SuperSuit's ``pettingzoo_env_to_vec_env_v1``
turns one ``swarm_v0.parallel_env`` (n walkers) into a vector env of n sub-envs, one per
agent. ``concat_vec_envs_v1`` stacks ``--arenas`` copies of it into one SB3 ``VecEnv`` of
``n x arenas`` sub-envs. PPO's one network then acts for, and learns from, every walker
(parameter sharing). The env (:data:`DEFAULT_ENV_KWARGS`) is swarm_v0 on one shared plate, with
nudges: each walker's action is its own body force and torque (the paper's "imposed twist").
Its Gamma action enters the one plate's Gamma as the mean over the walkers. The reward is
swarm_v0's cooperative ``"mode"`` reward: every walker gets the fraction of walkers in the
commanded mode (translation or rotation, drawn per episode), minus its own Gamma and nudge
costs.

Two fixes sit between SuperSuit 3.11 and SB3 2.x (:class:`SeededSuperSuitVecEnv`). SuperSuit's
SB3 wrapper has no working ``seed`` (SB3 calls it when a model is given a seed), so the seed is
passed to the first reset instead: arena i gets ``seed + i``. SuperSuit also reports a time
limit as a plain ``done``; swarm_v0 ends an episode early only on a divergence
(``info["diverged"]``), so any other end is marked ``TimeLimit.truncated`` and PPO bootstraps it.

The run folder holds ``model.zip``, ``args.json``, ``versions.json`` and ``timing.json``
(wall time and agent steps per second).

Errors in the arguments (env arguments swarm_v0 does not take, a ``--model`` that is no run
folder or whose model was trained on another env, an ``--out`` or ``--plot`` that cannot be
written) are found before anything
runs and end the script with one line and status 2 (``--debug``: the traceback;
:mod:`agents.script_errors`).

``evaluate`` scores through the one evaluation loop (:func:`agents.evaluation.run` on
``swarm_v0``, :class:`agents.protocol.SwarmModeMeter`): episode ``i`` seeded ``seed + i``,
commanding translation when ``i`` is even and rotation when odd; per episode the time average
of the fraction of walkers in the commanded mode (overall and per commanded mode) and the mean
over walkers of the summed rewards. ``--plot`` draws each policy's first translation and
rotation episodes (protocol episodes 0 and 1, :func:`agents.protocol.trace_episodes`).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np
from numpy.typing import NDArray

from agents.baselines import BASELINE_GAMMA, local_rule, no_nudges
from agents.run_spec import parse_env_kwargs
from agents.script_errors import (
    add_debug_option,
    check_env_kwargs,
    check_output_file,
    check_output_folder,
    check_run_folder,
    run_main,
)
from cilia_envs.errors import DependencyNotInstalled

__all__ = [
    "BASELINE_GAMMA",
    "DEFAULT_ENV_KWARGS",
    "PPO_KWARGS",
    "local_rule",
    "main",
    "make_vec_env",
    "no_nudges",
    "parse_args",
    "seeded_vec_env_class",
    "train",
]

#: swarm_v0's arguments for the per-walker problem (each overridable by ``--env-kwargs``).
DEFAULT_ENV_KWARGS: dict[str, Any] = {"n_walkers": 4, "shared_plate": True, "nudges": True}
#: PPO's settings (SB3 names); ``n_steps`` is per sub-env, i.e. per walker.
PPO_KWARGS: dict[str, Any] = {
    "n_steps": 256,
    "batch_size": 256,
    "n_epochs": 5,
    "learning_rate": 3e-4,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "ent_coef": 0.0,
}
#: Packages whose versions a run folder records.
VERSIONED = ("numpy", "numba", "gymnasium", "pettingzoo", "supersuit", "torch", "stable-baselines3")


def _sb3_and_supersuit() -> tuple[Any, Any]:
    try:
        import stable_baselines3
        import supersuit
    except ImportError as err:
        raise DependencyNotInstalled(err.name or "supersuit", "rl") from err
    return stable_baselines3, supersuit


def seeded_vec_env_class() -> type:
    """:class:`SeededSuperSuitVecEnv`, built on SB3's ``VecEnvWrapper`` (imported on demand)."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class SeededSuperSuitVecEnv(VecEnvWrapper):
        """SuperSuit's SB3 vector env with seeding and time-limit truncation (module docstring)."""

        def __init__(self, venv: Any) -> None:
            super().__init__(venv)
            self._next_seed: int | None = None

        def seed(self, seed: int | None = None) -> list[int | None]:
            """Seed the next reset: arena i gets ``seed + i``."""
            self._next_seed = seed
            return [seed] * self.num_envs

        def reset(self) -> NDArray[np.float32]:
            """Reset every arena (seeded once, if :meth:`seed` was called)."""
            obs, infos = self.venv.venv.reset(seed=self._next_seed)  # SuperSuit's ConcatVecEnv
            self._next_seed = None
            self.reset_infos = infos
            return obs

        def step_wait(self) -> tuple[Any, ...]:
            """Step; a done without a divergence is a time limit (``TimeLimit.truncated``)."""
            obs, rewards, dones, infos = self.venv.step_wait()
            for b in np.flatnonzero(dones):
                infos[b]["TimeLimit.truncated"] = not infos[b].get("diverged", False)
            return obs, rewards, dones, infos

    return SeededSuperSuitVecEnv


def make_vec_env(env_kwargs: Mapping[str, Any], arenas: int = 1, seed: int | None = None) -> Any:
    """SB3 ``VecEnv`` of ``n_walkers x arenas`` sub-envs, one per walker, in SB3's ``VecMonitor``.

    Sub-env ``a n + i`` is walker ``i`` of arena ``a``; arena ``a`` is reset with ``seed + a``.
    Episode returns in the monitor are per walker.
    """
    _, ss = _sb3_and_supersuit()
    from stable_baselines3.common.vec_env import VecMonitor

    from cilia_envs import swarm_v0

    if arenas < 1:
        raise ValueError(f"arenas must be >= 1, got {arenas!r}")
    per_walker = ss.pettingzoo_env_to_vec_env_v1(swarm_v0.parallel_env(**env_kwargs))
    stacked = ss.concat_vec_envs_v1(per_walker, arenas, num_cpus=0, base_class="stable_baselines3")
    venv = seeded_vec_env_class()(stacked)
    venv.seed(seed)
    return VecMonitor(venv)


# -- training --------------------------------------------------------------------------------
def train(
    env_kwargs: Mapping[str, Any],
    n_timesteps: int,
    arenas: int,
    seed: int,
    out: Path,
    ppo_kwargs: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Train the shared PPO policy for ``n_timesteps`` agent steps and write the run folder."""
    sb3, _ = _sb3_and_supersuit()
    from cilia_envs.run_info import git_commit, package_versions

    out.mkdir(parents=True, exist_ok=True)
    settings = {**PPO_KWARGS, **(ppo_kwargs or {})}
    venv = make_vec_env(env_kwargs, arenas, seed)
    model = sb3.PPO("MlpPolicy", venv, seed=seed, verbose=0, **settings)
    started = time.perf_counter()
    model.learn(n_timesteps)
    wall = time.perf_counter() - started
    model.save(out / "model.zip")
    timing = {
        "wall_s": wall,
        "agent_steps": int(model.num_timesteps),
        "agent_steps_per_s": model.num_timesteps / wall,
        "sub_envs": int(venv.num_envs),
    }
    (out / "timing.json").write_text(json.dumps(timing, indent=1))
    record = {"env_kwargs": dict(env_kwargs), "ppo": settings, "arenas": arenas, "seed": seed}
    (out / "args.json").write_text(json.dumps({**record, "n_timesteps": n_timesteps}, indent=1))
    versions = {**package_versions(VERSIONED), "git_commit": git_commit()}
    (out / "versions.json").write_text(json.dumps(versions, indent=1))
    venv.close()
    return {"model": model, "timing": timing}


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line (see the module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train the shared PPO policy")
    t.add_argument("-n", "--n-timesteps", type=int, default=200_000, help="agent steps")
    t.add_argument("--arenas", type=int, default=4, help="arenas stacked into the VecEnv")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--out", type=Path, default=None, help="run folder (runs/swarm/ppo_seed<s>)")
    e = sub.add_parser("evaluate", help="score a policy beside the baselines")
    e.add_argument(
        "--model", type=Path, action="append", default=[], help="a model.zip (repeatable)"
    )
    e.add_argument("--skip-baselines", action="store_true", help="score the models only")
    e.add_argument("--episodes", type=int, default=100)
    e.add_argument("--max-cycles", type=int, default=None, help="steps per episode [1000]")
    e.add_argument("--seed", type=int, default=1_000_000)
    e.add_argument("--batch", type=int, default=10, help="arenas side by side [10]")
    e.add_argument("--out", type=Path, default=None, help="write the results as JSON here")
    e.add_argument(
        "--plot",
        type=Path,
        default=None,
        help="draw each policy's first translation and rotation episodes into this PNG",
    )
    for q in (t, e):
        q.add_argument("--env-kwargs", nargs="*", default=[], help="swarm_v0 arguments, name:value")
        add_debug_option(q)
    args = p.parse_args(argv)
    for name in ("n_timesteps", "arenas", "episodes", "batch", "max_cycles"):
        value = getattr(args, name, None)
        if value is not None and value < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    """Train or evaluate (see the module docstring); return the exit status (0).

    Raises:
        ValueError: bad ``--env-kwargs``, ``--out``, ``--plot`` or ``--model`` (an
            :class:`~agents.script_errors.ScriptError`, before anything runs; the script
            prints it as one line, status 2).
        ValueError: a model trained on another env or task (:func:`agents.evaluation.run`).
    """
    args = parse_args(argv)
    env_kwargs = {**DEFAULT_ENV_KWARGS, **parse_env_kwargs(args.env_kwargs)}
    check_env_kwargs("swarm_v0", env_kwargs)
    if args.command == "train":
        out = args.out or Path("runs/swarm") / f"ppo_seed{args.seed}"
        check_output_folder(out, "--out")
        done = train(env_kwargs, args.n_timesteps, args.arenas, args.seed, out)
        print(json.dumps(done["timing"]))
        print(f"wrote {out}")
        return 0
    return evaluate_command(args, env_kwargs)


def evaluate_command(args: argparse.Namespace, env_kwargs: Mapping[str, Any]) -> int:
    """``evaluate``: :func:`agents.evaluation.run` on swarm_v0 (every baseline and model scored).

    ``--model`` names a run's ``model.zip`` (or its folder); the folder's ``args.json`` says how
    it was trained. Prints the table, writes the JSON (``--out``) and the plot (``--plot``).
    """
    from agents.evaluation import EvalConfig, model_policy, run, swarm_groups, write_results
    from agents.protocol import EvalProtocol, trace_episodes

    folders = [check_run_folder(path, "--model") for path in args.model]
    for option, path in (("--out", args.out), ("--plot", args.plot)):
        if path is not None:
            check_output_file(path, option)
    _sb3_and_supersuit()
    protocol = EvalProtocol(args.episodes, args.seed, args.batch, max_steps=args.max_cycles)
    gamma_max = float(env_kwargs.get("gamma_max", 6.0))
    nudges = bool(env_kwargs.get("nudges", False))
    groups = {} if args.skip_baselines else swarm_groups(gamma_max, nudges)
    config = EvalConfig(
        env_id="swarm_v0",
        env_kwargs=dict(env_kwargs),
        runs=folders,
        protocol=protocol,
        baselines=bool(groups),
        baseline_groups=groups,
        select=False,
    )
    results = run(config, log=lambda line: None)
    write_results(results, args.out)
    if args.plot is not None:
        from agents.plots import plot_walker_protocols

        policies = {name: make for group in groups.values() for name, make in group.items()}
        names = [r["name"] for r in results["results"]]
        for name, folder in zip(names[len(policies) :], folders, strict=True):
            policies[name] = model_policy(folder, "swarm_v0", env_kwargs)
        traces = {}
        for name, make in policies.items():
            for trace in trace_episodes(make, "swarm_v0", env_kwargs, protocol, (0, 1)):
                traces[(name, trace.target)] = asdict(trace)
        args.plot.parent.mkdir(parents=True, exist_ok=True)
        plot_walker_protocols(traces, args.plot)
        print(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "agents/train_swarm.py"))
