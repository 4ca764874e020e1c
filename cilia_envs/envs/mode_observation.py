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
from typing import Any, ClassVar, Protocol

import numpy as np
from numba import njit
from numpy.typing import NDArray

from cilia_envs.analysis.modes import Mode

#: Cap of the class clock (s): longer holds read 1.
CLOCK_CAP_S = 30.0
#: Time constants of the speed and rotation averages (s).
AVERAGE_TAUS_S = (1.0, 5.0)


class ModeTask(Protocol):
    """What :func:`observer_for` reads of a task.

    A walker :class:`~cilia_envs.envs.tasks.Task` or a swarm task of
    :mod:`~cilia_envs.envs.swarm_task`.
    """

    mode_classes: tuple[str, ...]

    def mode_class(self, modes: NDArray[Any]) -> NDArray[np.int64]:
        """The index in :attr:`mode_classes` of each classified mode."""


def observer_for(
    task: ModeTask,
    rows: int,
    n_actions: int,
    control_dt: float,
    speed_bound: float,
    rate_bound: float,
) -> ModeObserver | None:
    """The observer of ``task``'s mode classes over ``rows`` rows (None: it reads no mode).

    Its class table is the task's :meth:`~ModeTask.mode_class` of every
    :class:`~cilia_envs.analysis.modes.Mode`; the bounds are the pose entries' (the core's
    :func:`~cilia_envs.envs.arena.velocity_bounds`).
    """
    if not task.mode_classes:
        return None
    table = task.mode_class(np.arange(len(Mode)))
    return ModeObserver(
        rows,
        len(task.mode_classes),
        n_actions,
        control_dt,
        speed_bound,
        rate_bound,
        class_table=table,
    )


class ModeObserver:
    """Per-sub-env classifier state and averages, updated once per control interval.

    Args:
        n_envs: rows B (sub-envs, or walkers of every arena).
        n_classes: classes of the task's one-hot (:attr:`~cilia_envs.envs.tasks.Task.mode_classes`).
        n_actions: components of one action (Gamma, then nudges).
        control_dt: control interval (s).
        speed_bound: bound of the speed averages (``V_ref``; the pose entries' bound).
        rate_bound: bound of the rotation averages (rad per ``t0``; 1D: the speed's).
        class_table: ``class_table[mode]`` is the class of each
            :class:`~cilia_envs.analysis.modes.Mode` value (the task's
            :meth:`~cilia_envs.envs.tasks.Task.mode_class` of every mode); needed by
            :meth:`record`, the compiled update.

    Attributes:
        mode_class: ``(B,)`` class index of the last interval.
        held_s: ``(B,)`` time that class has held (s).
        last_action: ``(B, n_actions)`` the last interval's action, Gamma as ``Gamma / gamma_max``.
        averages: ``(B, 4)`` ``<|V|>_1s, <|V|>_5s, <omega>_1s, <omega>_5s``.
    """

    #: What a saved state holds (:mod:`~cilia_envs.envs.state`): the attributes above; not
    #: the class table, the averages' weights or the constant row masks.
    STATE_FIELDS: ClassVar[tuple[str, ...]] = ("mode_class", "held_s", "last_action", "averages")

    def __init__(
        self,
        n_envs: int,
        n_classes: int,
        n_actions: int,
        control_dt: float,
        speed_bound: float,
        rate_bound: float,
        class_table: NDArray[np.int64] | None = None,
    ) -> None:
        self.n_classes = n_classes
        self.class_table = None if class_table is None else np.asarray(class_table, np.int64)
        self.n_actions = n_actions
        self.control_dt = control_dt
        self._alpha = np.array([1.0 - math.exp(-control_dt / tau) for tau in AVERAGE_TAUS_S] * 2)
        self._bounds = (speed_bound, rate_bound)
        self._no_nudges = np.zeros((n_envs, 0))
        self._every_row = np.ones(n_envs, dtype=bool)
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

    def record(
        self,
        modes: NDArray[np.int8],
        gamma: NDArray[np.float64],
        gamma_max: float,
        actions: NDArray[np.floating],
        velocity: NDArray[np.float64],
        active: NDArray[np.bool_] | None = None,
    ) -> None:
        """Add one control interval of every row (or of the ``active`` ones), in one compiled call.

        The class of ``modes`` and its clock, the action as applied (``Gamma / gamma_max``, then
        the clipped nudges), and the exponential averages of the module docstring.

        Args:
            modes: ``(B,)`` classified modes (:class:`~cilia_envs.analysis.modes.Mode`).
            gamma: ``(B,)`` the interval's Gamma.
            gamma_max: the Gamma of action 1 (the observed action is ``Gamma / gamma_max``).
            actions: ``(B, n_actions)`` the actions as given (the nudges are clipped here).
            velocity: ``(B, 3)`` ``V_x, V_y, omega`` (2D) or ``(B, 1)`` ``V_x`` (1D): the speed
                is ``hypot(V_x, V_y)`` or ``|V_x|``, the rotation ``omega`` or ``V_x``.
            active: ``(B,)`` bool, the rows that stepped (a held row keeps its entries);
                None: every row.
        """
        if self.class_table is None:
            raise ValueError("record needs the class_table of the task's classes")
        nudges = self._no_nudges
        if self.n_actions > 1:
            nudges = np.asarray(actions[:, 1:], dtype=np.float64)
        _record_rows(
            modes,
            self.class_table,
            gamma,
            gamma_max,
            nudges,
            velocity,
            self.held_s,
            self.mode_class,
            self.last_action,
            self.averages,
            self._alpha,
            self.control_dt,
            self._every_row if active is None else active,
        )

    def write(self, obs: NDArray[np.float32], start: int, bounds: NDArray[np.float32]) -> None:
        """Write :meth:`observation` clipped to ``bounds[:, start:]`` into ``obs[:, start:]``."""
        _write_rows(
            self.mode_class,
            self.held_s,
            self.last_action,
            self.averages,
            self.n_classes,
            obs,
            start,
            bounds,
        )

    def observation(self) -> NDArray[np.float64]:
        """``(B, n_obs)`` the appended entries (unclipped; the core clips to :meth:`bounds`)."""
        n = self.mode_class.shape[0]
        one_hot = np.zeros((n, self.n_classes))
        one_hot[np.arange(n), self.mode_class] = 1.0
        clock = np.minimum(self.held_s, CLOCK_CAP_S)[:, None] / CLOCK_CAP_S
        return np.concatenate([one_hot, clock, self.last_action, self.averages], axis=1)


@njit(cache=True)
def _record_rows(
    modes,
    table,
    gamma,
    gamma_max,
    nudges,
    velocity,
    held_s,
    mode_class,
    last,
    averages,
    alpha,
    dt,
    active,
):  # pragma: no cover (compiled; tests/envs/test_mode_observation.py checks it against update)
    """:meth:`ModeObserver.record`'s loop: the class, its clock, the action and the averages.

    ``tests/envs/test_mode_observation.py`` checks it against a NumPy statement of the same rules.
    """
    n_taus = alpha.shape[0] // 2
    for b in range(modes.shape[0]):
        if not active[b]:
            continue
        c = table[modes[b]]
        held_s[b] = held_s[b] + dt if c == mode_class[b] else dt
        mode_class[b] = c
        last[b, 0] = gamma[b] / gamma_max
        for j in range(nudges.shape[1]):
            last[b, 1 + j] = min(max(nudges[b, j], -1.0), 1.0)
        if velocity.shape[1] == 3:
            speed, rotation = math.hypot(velocity[b, 0], velocity[b, 1]), velocity[b, 2]
        else:
            speed, rotation = abs(velocity[b, 0]), velocity[b, 0]
        speed = 0.0 if math.isnan(speed) else speed
        rotation = 0.0 if math.isnan(rotation) else rotation
        for j in range(n_taus):
            averages[b, j] += alpha[j] * (speed - averages[b, j])
            averages[b, n_taus + j] += alpha[n_taus + j] * (rotation - averages[b, n_taus + j])


@njit(cache=True)
def _write_rows(
    mode_class, held_s, last, averages, n_classes, obs, start, bounds
):  # pragma: no cover (compiled; tests/envs/test_mode_observation.py checks it)
    """:meth:`ModeObserver.write`'s loop: every entry with NaN as 0, clipped, as float32."""
    for b in range(mode_class.shape[0]):
        j = start
        for c in range(n_classes):
            obs[b, j] = 1.0 if c == mode_class[b] else 0.0
            j += 1
        for k in range(1 + last.shape[1] + averages.shape[1]):
            if k == 0:
                value = min(held_s[b], CLOCK_CAP_S) / CLOCK_CAP_S
            elif k <= last.shape[1]:
                value = last[b, k - 1]
            else:
                value = averages[b, k - 1 - last.shape[1]]
            value = 0.0 if math.isnan(value) else value
            low, high = np.float64(bounds[0, j]), np.float64(bounds[1, j])
            obs[b, j] = np.float32(min(max(value, low), high))
            j += 1
