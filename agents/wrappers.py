"""Agent-side wrappers: an action held for several control intervals, in training and in use.

:class:`ActionRepeat` is an SB3 ``VecEnvWrapper`` named in a hyperparameter entry the zoo's way
(``vec_env_wrapper: {agents.wrappers.ActionRepeat: {repeat: 10}}``), so that ``agents/train.py``
and ``rl_zoo3.train``/``enjoy`` build the same env; :class:`RepeatedActions` applies a trained
model the same way in the evaluation protocol (:mod:`agents.evaluate`).

Why: a Gamma protocol acts on the scale of seconds (a re-draw shakes the cilia for 1–3 s), the
env's control interval is 0.1 s, and an exploring policy that draws a new Gamma every interval
averages its own noise away: it never shakes. Holding each action for ``repeat`` intervals makes
the exploration noise last that long and shortens the horizon of the decisions by ``repeat``.
The env itself is unchanged (its control interval, reward and classifier are the task's).

``observe_mode`` appends the classified motion of the last interval (one-hot: neither,
translate, spin; from ``info["mode"]``, the env's own classifier, which keeps a hysteresis a
single interval's velocity does not show). Why: the best feedback rule reads that mode; the
same rule written on the observation alone (thresholds on the interval's speed and rotation
rate) scores 0.54 instead of 0.73 at one decision per second (``docs/agents.md``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from cilia_envs.envs.tasks import motion_of

#: Entries :func:`motion_one_hot` appends: neither, translate, spin.
N_MOTION_OBS = 3


def motion_one_hot(modes: NDArray[Any]) -> NDArray[np.float32]:
    """``(n, 3)`` one-hot of each classified mode's motion: neither, translate, spin."""
    out = np.zeros((len(modes), N_MOTION_OBS), dtype=np.float32)
    out[np.arange(len(modes)), motion_of(np.asarray(modes)) + 1] = 1.0
    return out


def decision_input(
    obs: NDArray[Any], *, action: NDArray[Any] | None = None, motion: NDArray[Any] | None = None
) -> NDArray[np.float32]:
    """``obs`` with the held ``action`` and the one-hot ``motion`` appended (each if given)."""
    parts = [obs] + [extra for extra in (action, motion) if extra is not None]
    return np.concatenate(parts, axis=-1).astype(np.float32)


def _check_repeat(repeat: int) -> int:
    if isinstance(repeat, bool) or not isinstance(repeat, (int, np.integer)) or repeat < 1:
        raise ValueError(f"repeat must be an integer >= 1, got {repeat!r}")
    return int(repeat)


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
        self.repeat = _check_repeat(repeat)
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


class RepeatedActions:
    """A batched policy that decides every ``repeat`` intervals and holds its actions between.

    The evaluation protocol runs its episodes in lockstep (they start together and all last
    the registered length), so one counter serves every sub-env. With ``observe_action`` and
    ``observe_mode`` the decision's input gets the held action and the classified motion of
    ``info["mode"]`` appended, as :class:`ActionRepeat` trained it.

    Args:
        act: ``act(obs, info) -> actions`` (a trained model's deterministic prediction).
        repeat: control intervals per decision (>= 1).
        observe_action: append the held action (clipped to [-1, 1]; zeros at first) to ``obs``.
        observe_mode: append :func:`motion_one_hot` of ``info["mode"]``.
    """

    def __init__(
        self,
        act: Callable[[NDArray[Any], Mapping[str, Any]], NDArray[Any]],
        repeat: int,
        observe_action: bool = False,
        observe_mode: bool = False,
    ) -> None:
        self.act = act
        self.repeat = _check_repeat(repeat)
        self.observe_action = bool(observe_action)
        self.observe_mode = bool(observe_mode)
        self.step = 0
        self.held: NDArray[Any] | None = None

    def reset(self, seeds: Sequence[int]) -> None:
        """Start new episodes: the next call decides."""
        self.step = 0
        self.held = None

    def __call__(self, obs: NDArray[Any], info: Mapping[str, Any]) -> NDArray[Any]:
        """The held actions, renewed every ``repeat`` calls."""
        if self.held is None or self.step % self.repeat == 0:
            last = np.zeros((len(obs), 1), np.float32) if self.held is None else self.held
            obs = decision_input(
                obs,
                action=np.clip(last, -1.0, 1.0) if self.observe_action else None,
                motion=motion_one_hot(np.asarray(info["mode"])) if self.observe_mode else None,
            )
            self.held = np.asarray(self.act(obs, info))  # (B, A) Box or (B,) level indices
        self.step += 1
        return self.held


def action_repeat_of(hyperparams: Mapping[str, Any]) -> tuple[int, bool, bool]:
    """``(repeat, observe_action, observe_mode)`` of an entry's :class:`ActionRepeat`.

    ``(1, False, False)`` for an entry without it.
    """
    wrapper = hyperparams.get("vec_env_wrapper")
    if wrapper is None:
        return 1, False, False
    name, kwargs = (wrapper, {}) if isinstance(wrapper, str) else next(iter(wrapper.items()))
    if name.rsplit(".", 1)[-1] != ActionRepeat.__name__:
        return 1, False, False
    kwargs = kwargs or {}
    return (
        _check_repeat(kwargs.get("repeat", 10)),
        bool(kwargs.get("observe_action", False)),
        bool(kwargs.get("observe_mode", False)),
    )
