"""CiliaSwarm-v0's task: hold the fraction of walkers spinning at a commanded level.

:class:`SpinFractionTask` is a :class:`~cilia_envs.envs.tasks.Task` of the walker envs' task
system, with a NumPy rule (``code = PYTHON_TASK``): the plate core
(:class:`~cilia_envs.envs.plate.PlateCore`) calls :meth:`~SpinFractionTask.reset` for each
arena it resets and :meth:`~SpinFractionTask.step` once per control interval, charges the
Gamma and nudge costs (``charged``) as every walker env does, and appends
:meth:`~SpinFractionTask.observe` to its observation. The command is drawn by the one
:class:`~cilia_envs.envs.commands.CommandSchedule` of every commanding task.

Reward per interval of an arena, ``f`` its credited spinning fraction (walkers spinning while
driven, :func:`~cilia_envs.envs.task_rules.credited_modes`) and ``c`` the command in force
during the interval: ``1[|f - c| <= band]`` (``reward="band"``) or ``-|f - c|``
(``reward="distance"``). A command due at the end of an interval changes after it is rewarded,
so the next observation shows the new one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import NDArray

from cilia_envs.envs.commands import CommandSchedule
from cilia_envs.envs.task_rules import PYTHON_TASK
from cilia_envs.envs.tasks import Task, TaskCore
from cilia_envs.validation import check_positive

#: Rewards of the spin_fraction task: 1 per interval in the band (default), or ``-|f - c|``.
PLATE_REWARDS = ("band", "distance")
#: The band test's tolerance on ``|f - c| <= band`` (fractions of n walkers are not exact).
BAND_TOLERANCE = 1e-12


def check_command_levels(levels: object) -> tuple[float, ...]:
    """``levels`` as a tuple of floats after checking it is a non-empty sequence in [0, 1]."""
    if not isinstance(levels, (tuple, list)) or len(levels) == 0:
        raise ValueError(f"command_levels must be a non-empty tuple of fractions, got {levels!r}")
    for level in levels:
        real = isinstance(level, (int, float)) and not isinstance(level, bool)
        if not real or not math.isfinite(level) or not 0.0 <= level <= 1.0:
            raise ValueError(f"command_levels must lie in [0, 1], got {levels!r}")
    return tuple(float(x) for x in levels)


class PlateTaskCore(TaskCore, Protocol):
    """What :class:`SpinFractionTask` reads of the plate core besides :class:`.TaskCore`."""

    @property
    def spin_fraction(self) -> NDArray[np.float64]:
        """``(B,)`` the last interval's credited spinning fraction ``f``."""


@dataclass
class SpinFractionTask(Task):
    """Keep the credited spinning fraction within ``band`` of the commanded level (2D plate).

    The command is one of ``command_levels``, drawn at reset and changed to another level
    after a hold drawn uniformly in ``[hold_min_s, hold_max_s)`` s
    (:class:`~cilia_envs.envs.commands.CommandSchedule`). Observation: the commanded level
    ``c`` and the time since it changed over ``hold_max_s`` (capped at 1). State columns: the
    command's index, the time (s) its change is due, the time since the last change (s) and
    whether the last interval was in the band (0 or 1).

    Attributes:
        command_levels: the commanded fractions (each in [0, 1], at least one).
        hold_min_s / hold_max_s: the hold range (s, ``0 < hold_min_s <= hold_max_s``).
        band: the tolerance of "at the command" (in [0, 1)).
        reward: ``"band"`` or ``"distance"`` (:data:`PLATE_REWARDS`; the module docstring).
    """

    name: ClassVar[str] = "spin_fraction"
    dims: ClassVar[tuple[int, ...]] = (2,)
    n_obs: ClassVar[int] = 2
    charged: ClassVar[bool] = True
    code: ClassVar[int] = PYTHON_TASK

    command_levels: tuple[float, ...] = (0.1, 0.3, 0.5)
    hold_min_s: float = 50.0
    hold_max_s: float = 100.0
    band: float = 0.1
    reward: str = "band"

    def __post_init__(self) -> None:
        self.command_levels = check_command_levels(self.command_levels)
        _ = self.schedule  # building the schedule checks the hold range
        check_positive("band", self.band, allow_zero=True)
        if self.band >= 1.0:
            raise ValueError(f"band must be in [0, 1), got {self.band!r}")
        if self.reward not in PLATE_REWARDS:
            raise ValueError(f"reward must be one of {PLATE_REWARDS}, got {self.reward!r}")

    @property
    def schedule(self) -> CommandSchedule:
        """The schedule of its levels and holds."""
        return CommandSchedule(len(self.command_levels), (self.hold_min_s, self.hold_max_s))

    def allocate(self, n_envs: int) -> None:
        """Command index, due time, time since the change, in-band flag."""
        self.state = np.zeros((n_envs, 4))

    @property
    def command(self) -> NDArray[np.float64]:
        """``(B,)`` commanded fraction ``c`` of each arena (a new array)."""
        return np.array(self.command_levels)[self.state[:, 0].astype(np.int64)]

    @property
    def in_band(self) -> NDArray[np.bool_]:
        """``(B,)`` whether the last interval ended within the band (a new array)."""
        return self.state[:, 3] > 0.0

    def obs_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Both entries lie in ``[0, 1]``."""
        return np.zeros(2), np.ones(2)

    def reset(self, b: int, rng: np.random.Generator, core: TaskCore) -> None:
        """Draw arena ``b``'s first level and the time of its change; not in the band yet."""
        command, due_s = self.schedule.first(rng)
        self.state[b] = command, due_s, 0.0, 0.0

    def step(
        self, core: PlateTaskCore, active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Rewards ``(B,)`` of the interval just simulated (0 where not ``active``), no ends.

        Updates the band flag and the clock of the ``active`` arenas, then changes the command
        of those whose change is due (``time_s >= due``), drawing from their generators.
        """
        error = np.abs(core.spin_fraction - self.command)
        in_band = np.where(active, error <= self.band + BAND_TOLERANCE, self.in_band)
        self.state[:, 3] = in_band
        self.state[:, 2] += np.where(active, core.control_dt, 0.0)
        gain = in_band.astype(np.float64) if self.reward == "band" else -error
        for b in np.flatnonzero(active & (core.time_s >= self.state[:, 1])):
            command, due_s = int(self.state[b, 0]), float(self.state[b, 1])
            self.state[b, :2] = self.schedule.following(command, due_s, core.rngs[b])
            self.state[b, 2] = 0.0
        return np.where(active, gain, 0.0), np.zeros(active.shape, dtype=bool)

    def observe(self, n_envs: int) -> NDArray[np.float64]:
        """``(B, 2)``: ``c`` and ``min(time since the change / hold_max_s, 1)``."""
        since = np.minimum(self.state[:, 2] / self.hold_max_s, 1.0)
        return np.stack([self.command, since], axis=1)

    def info(self) -> dict[str, NDArray[Any]]:
        """``commanded_fraction`` (float) and ``in_band`` (bool), ``(B,)`` each."""
        return {"commanded_fraction": self.command, "in_band": self.in_band}
