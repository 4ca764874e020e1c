"""Train one PPO policy shared by all of ``swarm_v0``'s walkers with RLlib, locally or on Ray.

Usage (from the repository root; needs the extra ``pip install -e ".[distributed-rl]"``)::

    PYTHONPATH=. python agents/rllib_swarm.py [--iterations 20] [--n-walkers 4] \
        [--env-kwargs shared_plate:True nudges:True] [--num-env-runners 2] [--seed 0] \
        [--address auto | --address ray://HEAD:10001] [--out results/rllib_swarm]

Without ``--address`` a local Ray instance is started (``--num-cpus`` caps it) and shut down at
the end; ``--address`` joins a running cluster instead (``ray.init(address=...)``: ``auto`` for
the cluster this machine is a node of, ``ray://HEAD:10001`` through Ray Client), and the same
command then spreads ``--num-env-runners`` sampling workers over the cluster's nodes
(``docs/agents.md``, "RLlib on a Ray cluster").

The env is ``swarm_v0.parallel_env(**env_kwargs)`` wrapped in RLlib's
``ParallelPettingZooEnv``; every agent ``walker_i`` maps to the one module ``"shared"``
(parameter sharing: one network, trained on every walker's experience). RLlib's new API stack
(RLModule, Learner, EnvRunner) is used, as RLlib 2.60 defaults to.

The run folder gets ``args.json`` (the arguments), ``versions.json`` (packages, git commit),
``progress.json`` (strict JSON, per iteration: env and agent steps sampled, episodes finished,
mean episode return or ``null`` in an iteration where none ended, wall time) and ``checkpoint/``
(``Algorithm.save_to_path``; ``Algorithm.from_checkpoint`` restores it,
``agents.rllib_common.restore_module(path, "shared")`` its module alone). The loop and the
writers are :mod:`agents.rllib_common`'s, shared with :mod:`agents.rllib_train` (any of the
package's Gymnasium envs).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from agents.rllib_common import (
    deterministic_action_batch,
    require_ray,
    train_iterations,
    write_run_files,
)
from agents.run_spec import parse_env_kwargs

#: The name the env creator is registered under with Ray Tune's registry.
ENV_NAME = "cilia_swarm_v0"
#: The one RLModule every walker maps to.
SHARED_MODULE = "shared"
#: Packages whose versions a run folder records.
VERSIONED = ("numpy", "numba", "gymnasium", "pettingzoo", "torch", "ray")


__all__ = [  # require_ray is agents.rllib_common's, kept importable from here
    "ENV_NAME",
    "SHARED_MODULE",
    "VERSIONED",
    "build_config",
    "deterministic_actions",
    "main",
    "make_env",
    "parse_args",
    "require_ray",
    "run",
    "shared_policy",
    "train_from_args",
]


def make_env(env_config: Mapping[str, Any]) -> Any:
    """``swarm_v0.parallel_env(**env_config)`` in RLlib's ``ParallelPettingZooEnv``.

    RLlib calls this on every EnvRunner with an ``EnvContext`` (a dict with extra attributes);
    only its items are passed on, so a misspelt env argument raises ``TypeError`` there.
    """
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    from cilia_envs import swarm_v0

    return ParallelPettingZooEnv(swarm_v0.parallel_env(**dict(env_config)))


def shared_policy(agent_id: Any, *args: Any, **kwargs: Any) -> str:
    """Policy mapping: every walker acts with (and trains) the one shared module."""
    return SHARED_MODULE


def build_config(
    env_kwargs: Mapping[str, Any],
    seed: int = 0,
    num_env_runners: int = 0,
    train_batch_size: int = 4000,
    minibatch_size: int = 500,
    num_epochs: int = 10,
    lr: float = 3e-4,
    hidden: Sequence[int] = (64, 64),
) -> Any:
    """The PPO ``AlgorithmConfig``: swarm_v0 with ``env_kwargs``, one module for every walker.

    Args:
        env_kwargs: swarm_v0's arguments
            (:class:`~cilia_envs.envs.swarm_config.SwarmConfig` fields).
        seed: seed of RLlib's workers and of the envs' resets.
        num_env_runners: remote sampling workers (0: sample in the driver process).
        train_batch_size: env steps per training iteration (per learner).
        minibatch_size: SGD minibatch (agent steps).
        num_epochs: passes over each batch.
        lr: Adam learning rate.
        hidden: sizes of the policy's and the value function's hidden layers.
    """
    require_ray()
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec
    from ray.tune.registry import register_env

    register_env(ENV_NAME, make_env)
    fragment = max(1, train_batch_size // max(1, num_env_runners))
    return (
        PPOConfig()
        .environment(ENV_NAME, env_config=dict(env_kwargs))
        .env_runners(
            num_env_runners=num_env_runners,
            num_envs_per_env_runner=1,
            rollout_fragment_length=fragment,
        )
        .multi_agent(policies={SHARED_MODULE}, policy_mapping_fn=shared_policy)
        .rl_module(
            rl_module_spec=MultiRLModuleSpec(
                rl_module_specs={
                    SHARED_MODULE: RLModuleSpec(
                        model_config=DefaultModelConfig(fcnet_hiddens=list(hidden))
                    )
                }
            )
        )
        .training(
            train_batch_size_per_learner=train_batch_size,
            minibatch_size=minibatch_size,
            num_epochs=num_epochs,
            lr=lr,
        )
        .learners(num_learners=0)
        .debugging(seed=seed)
    )


def deterministic_actions(module: Any, observations: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """The shared module's deterministic actions (the Gaussian's mean) for a dict of agents.

    Args:
        module: the trained RLModule (``algo.get_module("shared")``).
        observations: ``agent -> observation`` as swarm_v0 returns them.

    Returns:
        ``agent -> float32 action`` in the env's Box (a policy's raw mean may leave [-1, 1];
        swarm_v0 clips).
    """
    agents = list(observations)
    actions = deterministic_action_batch(module, np.stack([observations[a] for a in agents]))
    actions = actions.astype(np.float32)
    return {a: actions[i] for i, a in enumerate(agents)}


def run(
    env_kwargs: Mapping[str, Any],
    iterations: int,
    out: Path | None,
    address: str | None = None,
    num_cpus: int | None = None,
    **config_kwargs: Any,
) -> dict[str, Any]:
    """Train for ``iterations`` PPO iterations and return the per-iteration progress.

    Starts a local Ray instance (``num_cpus`` of them) unless ``address`` names a cluster; the
    local instance is shut down at the end, a cluster is left running. With ``out`` the run
    folder is written (see the module docstring). ``agent_steps`` counts the shared module's
    steps (every walker's), ``episode_return_mean`` is the sum over the walkers of an episode's
    return, averaged over episodes (None in an iteration where no episode ended).

    Returns:
        :func:`agents.rllib_common.train_iterations`' summary: ``progress``, ``algo`` and,
        with ``out``, ``checkpoint``.
    """
    config = build_config(env_kwargs, **config_kwargs)
    return train_iterations(config, iterations, out, SHARED_MODULE, address, num_cpus)


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line (see the module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--iterations", type=int, default=20, help="PPO iterations")
    p.add_argument("--n-walkers", type=int, default=4, help="walkers (agents) per arena")
    p.add_argument("--env-kwargs", nargs="*", default=[], help="swarm_v0 arguments, name:value")
    p.add_argument("--num-env-runners", type=int, default=0, help="remote sampling workers")
    p.add_argument("--train-batch-size", type=int, default=4000, help="env steps per iteration")
    p.add_argument("--minibatch-size", type=int, default=500)
    p.add_argument("--num-epochs", type=int, default=10)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--address", default=None, help="a Ray cluster (auto, ray://HEAD:10001)")
    p.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local Ray instance")
    p.add_argument("--out", type=Path, default=Path("results/rllib_swarm"))
    args = p.parse_args(argv)
    for name in ("iterations", "n_walkers", "train_batch_size", "minibatch_size", "num_epochs"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    if args.num_env_runners < 0:
        p.error("--num-env-runners must be >= 0")
    return args


def train_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """Write ``args.json`` and ``versions.json`` into ``args.out``, then :func:`run`."""
    env_kwargs = {"n_walkers": args.n_walkers, **parse_env_kwargs(args.env_kwargs)}
    write_run_files(args.out, vars(args), env_kwargs, VERSIONED)
    return run(
        env_kwargs,
        args.iterations,
        args.out,
        address=args.address,
        num_cpus=args.num_cpus,
        seed=args.seed,
        num_env_runners=args.num_env_runners,
        train_batch_size=args.train_batch_size,
        minibatch_size=args.minibatch_size,
        num_epochs=args.num_epochs,
        lr=args.lr,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Train and write the run folder (see the module docstring)."""
    args = parse_args(argv)
    train_from_args(args)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
