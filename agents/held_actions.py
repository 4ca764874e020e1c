"""An action held for several control intervals, as a trained policy expects it (no SB3 import).

0.2's policies were trained with :class:`agents.wrappers.ActionRepeat` (an SB3 wrapper named
in the hyperparameter entry); this module holds what applying them needs without
Stable-Baselines3, so the evaluation protocol imports it for baseline-only work too:

* :class:`RepeatedActions`: a batched policy that decides every ``repeat`` intervals and
  holds its actions between (the evaluation protocol's side of ``ActionRepeat``);
* :func:`action_repeat_of`: an entry's ``(repeat, observe_action, observe_mode)``;
* :func:`decision_input`, :func:`motion_one_hot`: the observation a decision sees (the held
  action and the one-hot classified motion appended).

Why hold an action: a Gamma protocol acts on the scale of seconds (a re-draw shakes the cilia
for 1-3 s), the env's control interval is 0.1 s, and an exploring policy that draws a new Gamma
every interval averages its own noise away. Since 0.3 the envs do it themselves
(``decision_steps``, :mod:`cilia_envs.envs.decisions`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cilia_envs.envs.motions import motion_of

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


def check_repeat(repeat: int) -> int:
    """``repeat`` as an int; ``ValueError`` unless it is an integer >= 1."""
    if isinstance(repeat, bool) or not isinstance(repeat, (int, np.integer)) or repeat < 1:
        raise ValueError(f"repeat must be an integer >= 1, got {repeat!r}")
    return int(repeat)


class RepeatedActions:
    """A batched policy that decides every ``repeat`` intervals and holds its actions between.

    The evaluation protocol runs its episodes in lockstep (they start together and all last
    the registered length), so one counter serves every sub-env. With ``observe_action`` and
    ``observe_mode`` the decision's input gets the held action and the classified motion of
    ``info["mode"]`` appended, as :class:`~agents.wrappers.ActionRepeat` trained it.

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
        self.repeat = check_repeat(repeat)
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
    """``(repeat, observe_action, observe_mode)`` of an entry's ``vec_env_wrapper``.

    The wrapper is :class:`~agents.wrappers.ActionRepeat` (by its class name, so reading an
    entry needs no SB3); ``(1, False, False)`` for an entry without it.
    """
    wrapper = hyperparams.get("vec_env_wrapper")
    if wrapper is None:
        return 1, False, False
    name, kwargs = (wrapper, {}) if isinstance(wrapper, str) else next(iter(wrapper.items()))
    if name.rsplit(".", 1)[-1] != "ActionRepeat":
        return 1, False, False
    kwargs = kwargs or {}
    return (
        check_repeat(kwargs.get("repeat", 10)),
        bool(kwargs.get("observe_action", False)),
        bool(kwargs.get("observe_mode", False)),
    )
