"""Agent-side wrappers: an action held for several control intervals in SB3 training.

:class:`ActionRepeat` is an SB3 ``VecEnvWrapper`` named in a hyperparameter entry the zoo's way
(``vec_env_wrapper: {agents.wrappers.ActionRepeat: {repeat: 10}}``), so that ``agents/train.py``
and ``rl_zoo3.train``/``enjoy`` build the same env; :class:`agents.held_actions.RepeatedActions`
applies a trained model the same way in the evaluation protocol. This module imports
Stable-Baselines3 (the ``rl`` extra); :mod:`agents.held_actions` does not.

``observe_mode`` appends the classified motion of the last interval (one-hot: neither,
translate, spin; from ``info["mode"]``, the env's own classifier, which keeps a hysteresis a
single interval's velocity does not show). Since 0.3 the envs hold an action themselves
(``decision_steps``) and observe their mode (``observe_mode=True``); the wrapper is kept for the
0.2 run configurations that name it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from agents.held_actions import N_MOTION_OBS, check_repeat, decision_input, motion_one_hot


class ActionRepeat(VecEnvWrapper):
    """Each action acts for ``repeat`` control intervals; the rewards are summed.

    A decision ends early when any sub-env's episode ends (all sub-envs then see the same,
    shorter decision), so no reward of a new episode is added to the old one. The observation
    and infos are those of the last interval. With ``observe_action`` the observation gets the
    decision's action appended (clipped to the action space; zeros after a reset): the state a
    memoryless policy needs to tell "shaking" from "holding". With ``observe_mode`` it gets the
    one-hot motion of the last interval's classified mode (:func:`motion_one_hot`; "neither"
    after a reset, where the walker starts at rest), after the action if both.

    Args:
        venv: the SB3 vector env.
        repeat: control intervals per decision (>= 1).
        observe_action: append the held action to the observation.
        observe_mode: append the classified motion (the infos must carry ``"mode"``).
    """

    def __init__(
        self,
        venv: VecEnv,
        repeat: int = 10,
        observe_action: bool = False,
        observe_mode: bool = False,
    ) -> None:
        self.observe_action = bool(observe_action)
        self.observe_mode = bool(observe_mode)
        space = venv.observation_space
        low, high = [space.low], [space.high]
        if self.observe_action:
            low.append(venv.action_space.low)
            high.append(venv.action_space.high)
        if self.observe_mode:
            low.append(np.zeros(N_MOTION_OBS))
            high.append(np.ones(N_MOTION_OBS))
        space = spaces.Box(
            np.concatenate(low).astype(np.float32),
            np.concatenate(high).astype(np.float32),
            dtype=np.float32,
        )
        super().__init__(venv, observation_space=space)
        self.repeat = check_repeat(repeat)
        self._actions: NDArray[Any] | None = None
        self._last = np.zeros((self.num_envs, *venv.action_space.shape), dtype=np.float32)
        self._rest = motion_one_hot(np.full(self.num_envs, -1))

    def _augment(self, obs: NDArray[Any], action: NDArray[Any], motion: NDArray[Any]) -> NDArray:
        return decision_input(
            obs,
            action=action if self.observe_action else None,
            motion=motion if self.observe_mode else None,
        )

    def reset(self) -> NDArray[Any]:
        """Reset every sub-env."""
        self._last[:] = 0.0
        return self._augment(self.venv.reset(), self._last, self._rest)

    def step_async(self, actions: NDArray[Any]) -> None:
        """Hold ``actions`` for the next decision."""
        self._actions = actions

    def step_wait(self) -> tuple[NDArray[Any], NDArray[Any], NDArray[np.bool_], list[dict]]:
        """Step ``repeat`` intervals (fewer if an episode ends) with the held actions."""
        total = np.zeros(self.num_envs, dtype=np.float32)
        for _ in range(self.repeat):
            self.venv.step_async(self._actions)
            obs, reward, dones, infos = self.venv.step_wait()
            total += reward
            if np.any(dones):
                break
        held = self._last
        if self.observe_action:  # a Box action space (the observation holds the action)
            held = np.asarray(self._actions, dtype=np.float32).reshape(self._last.shape)
            held = np.clip(held, self.action_space.low, self.action_space.high)
        motion = (
            motion_one_hot(np.array([info["mode"] for info in infos]))
            if self.observe_mode
            else self._rest
        )
        for b in np.flatnonzero(dones):
            if "terminal_observation" in infos[b]:
                infos[b]["terminal_observation"] = self._augment(
                    infos[b]["terminal_observation"][None], held[b : b + 1], motion[b : b + 1]
                )[0]
        self._last = np.where(dones[:, None], 0.0, held).astype(np.float32)
        motion = np.where(dones[:, None], self._rest, motion)
        return self._augment(obs, self._last, motion), total, dones, infos
