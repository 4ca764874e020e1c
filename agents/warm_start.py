"""Behaviour cloning of a feedback baseline into a PPO policy: a warm start before PPO training.

Why: on CiliaWalker2D-v0's translate-or-spin task, PPO and SAC from scratch stay near the
open-loop level (``docs/agents.md``) although the best feedback rule
(:class:`~agents.baselines.ShakeWhileWrong`) is a six-entry table of the command and the
classified motion. A policy that starts as a copy of that rule and is then trained with PPO is
the standard imitation-then-reinforcement recipe; the docs report it as such, beside the
policies learned from scratch.

How: :func:`collect` runs the teacher on a Gymnasium vector env for one registered episode and
records, at each decision (every ``repeat`` control intervals), the input the trained policy
will see (:func:`~agents.held_actions.decision_input`, the same as
:class:`~agents.wrappers.ActionRepeat` builds), the teacher's action and the discounted return
of the decisions that follow. :func:`clone` fits the PPO actor's mean action to the teacher's
(mean squared error) and its critic to those returns, and sets the exploration noise.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from agents.baselines import ShakeWhileOffBand, ShakeWhileWrong, TrapAtTarget
from agents.held_actions import decision_input, motion_one_hot
from agents.protocol import PolicyFactory


def _trap_at_target(venv: gym.vector.VectorEnv) -> TrapAtTarget:
    """The cilium's best feedback rule (Gamma 3 away, 1 at the end, ``docs/agents.md``)."""
    reach = float(venv.unwrapped.core.task.reach)
    return TrapAtTarget.factory(travel=3.0, hold=1.0, reach=reach)(venv)


#: Teachers a run can be warm-started from, by the name ``agents/train.py --warm-start`` takes:
#: the best feedback rule of each Gamma-only task (the parameters the evaluation picked).
TEACHERS: dict[str, Callable[[], PolicyFactory]] = {
    "shake-while-wrong": lambda: ShakeWhileWrong.factory(),
    "trap-at-target": lambda: _trap_at_target,
    "shake-while-off-band": lambda: ShakeWhileOffBand.factory(),  # CiliaSwarm-v0's rule
}


@dataclass(frozen=True)
class Demonstrations:
    """What a teacher did, decision by decision.

    Attributes:
        observations: ``(n, d)`` decision inputs (float32).
        actions: ``(n, a)`` the teacher's actions.
        returns: ``(n,)`` discounted sums of the decision rewards from each decision on.
        mean_reward_per_step: the teacher's mean reward per control interval.
    """

    observations: NDArray[np.float32]
    actions: NDArray[np.float32]
    returns: NDArray[np.float32]
    mean_reward_per_step: float


def collect(
    env_id: str,
    teacher: PolicyFactory,
    *,
    env_kwargs: dict[str, Any] | None = None,
    n_envs: int = 64,
    repeat: int = 1,
    observe_action: bool = False,
    observe_mode: bool = False,
    gamma: float = 0.99,
    seed: int = 3_000_000,
) -> Demonstrations:
    """Run ``teacher`` for one registered episode of ``n_envs`` sub-envs (seeds ``seed + b``).

    Args:
        env_id: a registered walker id.
        teacher: a policy factory (:mod:`agents.baselines`); it sees the env's ``obs, info``.
        env_kwargs: env arguments.
        n_envs: sub-envs.
        repeat: control intervals per decision, as the policy will be trained.
        observe_action: append the held action to the decision input (as
            :class:`~agents.wrappers.ActionRepeat` does).
        observe_mode: append the classified motion to it.
        gamma: discount per decision of the recorded returns.
        seed: seed of sub-env 0.
    """
    if not (isinstance(n_envs, int) and n_envs >= 1):
        raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
    if not 0.0 <= gamma < 1.0:
        raise ValueError(f"gamma must lie in [0, 1), got {gamma!r}")
    venv = gym.make_vec(
        env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **(env_kwargs or {})
    )
    policy = teacher(venv)
    if hasattr(policy, "reset"):
        policy.reset([seed + b for b in range(n_envs)])
    obs, info = venv.reset(seed=seed)
    held = np.zeros((n_envs, venv.single_action_space.shape[0]), np.float32)
    steps = venv.spec.max_episode_steps if venv.spec is not None else None
    if steps is None:
        raise ValueError(f"{env_id} has no registered episode length to collect over")
    inputs, actions, rewards = [], [], []
    for _ in range(steps // repeat):
        inputs.append(
            decision_input(
                obs,
                action=np.clip(held, -1.0, 1.0) if observe_action else None,
                motion=motion_one_hot(np.asarray(info["mode"])) if observe_mode else None,
            )
        )
        held = np.asarray(policy(obs, info), dtype=np.float32)
        actions.append(held)
        total = np.zeros(n_envs)
        for _ in range(repeat):
            obs, reward, _, _, info = venv.step(held)
            total += reward
        rewards.append(total)
    venv.close()
    returns = np.zeros_like(np.asarray(rewards))
    following = np.zeros(n_envs)
    for k in range(len(rewards) - 1, -1, -1):
        following = rewards[k] + gamma * following
        returns[k] = following
    return Demonstrations(
        observations=np.concatenate(inputs).astype(np.float32),
        actions=np.concatenate(actions).astype(np.float32),
        returns=returns.reshape(-1).astype(np.float32),
        mean_reward_per_step=float(np.sum(rewards) / (n_envs * (steps // repeat) * repeat)),
    )


def clone(
    model: Any,
    demos: Demonstrations,
    *,
    epochs: int = 5,
    batch_size: int = 512,
    learning_rate: float = 1e-3,
    log_std: float | None = None,
    seed: int = 0,
) -> dict[str, float]:
    """Fit a PPO model's actor mean to ``demos.actions`` and its critic to ``demos.returns``.

    The critic's loss is divided by the returns' variance, so the two losses have the same
    scale. The exploration noise is left alone (``log_std_init`` of the hyperparameters; a
    clone that explores with the default 0 shakes the cilia at random), or set to ``log_std``.
    Returns the last epoch's mean losses, ``{"actor_mse": .., "critic_mse_normalized": ..}``.
    """
    import torch
    from stable_baselines3.common.policies import ActorCriticPolicy

    policy = model.policy
    if not isinstance(policy, ActorCriticPolicy) or not hasattr(policy, "log_std"):
        raise ValueError("clone warm-starts PPO's Gaussian actor-critic policies only")
    if not (isinstance(epochs, int) and epochs >= 1):
        raise ValueError(f"epochs must be an integer >= 1, got {epochs!r}")
    obs = torch.as_tensor(demos.observations)
    target = torch.as_tensor(demos.actions)
    returns = torch.as_tensor(demos.returns)
    scale = float(returns.var()) or 1.0
    optimizer = torch.optim.Adam(policy.parameters(), lr=learning_rate)
    generator = torch.Generator().manual_seed(seed)
    losses = {"actor_mse": float("nan"), "critic_mse_normalized": float("nan")}
    for _ in range(epochs):
        order = torch.randperm(len(obs), generator=generator)
        actor_sum = critic_sum = 0.0
        for start in range(0, len(order), batch_size):
            idx = order[start : start + batch_size]
            latent_pi, latent_vf = policy.mlp_extractor(policy.extract_features(obs[idx]))
            actor = ((policy.action_net(latent_pi) - target[idx]) ** 2).mean()
            critic = ((policy.value_net(latent_vf).squeeze(-1) - returns[idx]) ** 2).mean()
            optimizer.zero_grad()
            (actor + critic / scale).backward()
            optimizer.step()
            actor_sum += actor.item() * len(idx)
            critic_sum += critic.item() / scale * len(idx)
        losses = {"actor_mse": actor_sum / len(obs), "critic_mse_normalized": critic_sum / len(obs)}
    if log_std is not None:
        with torch.no_grad():
            policy.log_std.fill_(log_std)
    return losses
