"""What a mode task's reward reads, as observation entries: the classifier's state and its clock.

The built-in mode tasks (``task="modes"``, ``"modes_handed"``) reward the classified locomotion
mode, the output of a Schmitt trigger with memory
(:func:`~cilia_envs.analysis.modes.next_mode_2d`): the velocity of one interval does not tell it
(a rule on the bare observation of one interval scores 0.54 where the same rule on the mode
scores 0.73, ``docs/agents.md``). :class:`ModeObserver` keeps, per sub-env and per control
interval, what a memoryless policy needs of that state and appends it to the observation:

====================  ==========================================================  ==========
entries               meaning                                                     range
====================  ==========================================================  ==========
``n_classes``         the classified mode, one-hot over the classes the task      0, 1
                      distinguishes (:attr:`~cilia_envs.envs.tasks.Task.mode_classes`)
1                     how long that class has held, ``min(t_c, 30 s) / 30 s``      [0, 1]
``n_actions``         the last interval's action as applied: ``Gamma / gamma_max``  [0, 1] /
                      then the nudge components (clipped)                          [-1, 1]
4                     ``<|V|>_1s``, ``<|V|>_5s`` (``V_ref``), ``<omega>_1s``,      bounds of
                      ``<omega>_5s`` (rad per ``t0``; 1D: ``<V_x>``): exponential  the pose
                      averages over the last 1 s and 5 s                          entries
====================  ==========================================================  ==========

The averages stand for "the last few decisions' speed and rotation": an exponential average
``m <- m + alpha (x - m)``, ``alpha = 1 - exp(-control_dt / tau)``, ``tau`` = 1 s and 5 s, needs
no ring buffer and does not depend on how many intervals a decision holds, so an env with
``decision_steps=k`` observes, at its decisions, exactly what the same env with
``decision_steps=1`` observes every k-th interval. After a reset the one-hot is class 0 (the
walker starts at rest) and every other entry is 0.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

#: Cap of the class clock (s): longer holds read 1.
CLOCK_CAP_S = 30.0
#: Time constants of the speed and rotation averages (s).
AVERAGE_TAUS_S = (1.0, 5.0)


class ModeObserver:
    """Per-sub-env classifier state and averages, updated once per control interval.

    Args:
        n_envs: sub-envs B.
        n_classes: classes of the task's one-hot (:attr:`~cilia_envs.envs.tasks.Task.mode_classes`).
        n_actions: components of one action (Gamma, then nudges).
        control_dt: control interval (s).
        speed_bound: bound of the speed averages (``V_ref``; the pose entries' bound).
        rate_bound: bound of the rotation averages (rad per ``t0``; 1D: the speed's).

    Attributes:
        mode_class: ``(B,)`` class index of the last interval.
        held_s: ``(B,)`` time that class has held (s).
        last_action: ``(B, n_actions)`` the last interval's action, Gamma as ``Gamma / gamma_max``.
        averages: ``(B, 4)`` ``<|V|>_1s, <|V|>_5s, <omega>_1s, <omega>_5s``.
    """

    def __init__(
        self,
        n_envs: int,
        n_classes: int,
        n_actions: int,
        control_dt: float,
        speed_bound: float,
        rate_bound: float,
    ) -> None:
        self.n_classes = n_classes
        self.n_actions = n_actions
        self.control_dt = control_dt
        self._alpha = np.array([1.0 - math.exp(-control_dt / tau) for tau in AVERAGE_TAUS_S] * 2)
        self._bounds = (speed_bound, rate_bound)
        self.mode_class = np.zeros(n_envs, dtype=np.int64)
        self.held_s = np.zeros(n_envs)
        self.last_action = np.zeros((n_envs, n_actions))
        self.averages = np.zeros((n_envs, 2 * len(AVERAGE_TAUS_S)))

    @property
    def n_obs(self) -> int:
        """Entries appended to the observation."""
        return self.n_classes + 1 + self.n_actions + self.averages.shape[1]

    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(low, high)`` of the appended entries."""
        speed, rate = self._bounds
        n_taus = len(AVERAGE_TAUS_S)
        low = np.concatenate(
            [
                np.zeros(self.n_classes + 1),
                [0.0] + [-1.0] * (self.n_actions - 1),
                [0.0] * n_taus + [-rate] * n_taus,
            ]
        )
        high = np.concatenate(
            [np.ones(self.n_classes + 2 + (self.n_actions - 1)), [speed] * n_taus, [rate] * n_taus]
        )
        return low, high

    def reset(self, indices: NDArray[np.intp]) -> None:
        """Sub-envs ``indices`` as at the start of an episode (class 0, nothing held)."""
        self.mode_class[indices] = 0
        self.held_s[indices] = 0.0
        self.last_action[indices] = 0.0
        self.averages[indices] = 0.0

    def update(
        self,
        mode_class: NDArray[np.int64],
        action: NDArray[np.float64],
        speed: NDArray[np.float64],
        rotation: NDArray[np.float64],
    ) -> None:
        """Add one control interval of every sub-env.

        Args:
            mode_class: ``(B,)`` class of the interval's classified mode.
            action: ``(B, n_actions)`` the interval's action as applied (``Gamma / gamma_max``,
                then the clipped nudges).
            speed: ``(B,)`` ``|V|`` over the interval (``V_ref``).
            rotation: ``(B,)`` ``omega`` over the interval (rad per ``t0``; 1D: ``V_x``).
        """
        same = mode_class == self.mode_class
        self.held_s = np.where(same, self.held_s + self.control_dt, self.control_dt)
        self.mode_class[:] = mode_class
        self.last_action[:] = action
        n_taus = len(AVERAGE_TAUS_S)
        sample = np.repeat(np.stack([speed, rotation], axis=1), n_taus, axis=1)
        self.averages += self._alpha * (np.nan_to_num(sample) - self.averages)

    def observation(self) -> NDArray[np.float64]:
        """``(B, n_obs)`` the appended entries (unclipped; the core clips to :meth:`bounds`)."""
        n = self.mode_class.shape[0]
        one_hot = np.zeros((n, self.n_classes))
        one_hot[np.arange(n), self.mode_class] = 1.0
        clock = np.minimum(self.held_s, CLOCK_CAP_S)[:, None] / CLOCK_CAP_S
        return np.concatenate([one_hot, clock, self.last_action, self.averages], axis=1)
