"""Tasks of the walker envs: reward, termination and the task's own observation inputs.

A task works on a batch of B sub-envs at once (the single env is B = 1). The env's core calls
:meth:`Task.reset` for each sub-env it resets, then :meth:`Task.step` once per control interval
with the mask of sub-envs that actually stepped. Tasks draw random numbers only from the
sub-env's generator passed to them (``env.np_random`` for the single env), so a seeded episode
replays exactly and sub-env ``b`` of a vector env replays the single env with seed ``seed + b``.

* :class:`NoTask` (``task="none"``): zero reward, never terminates; for statistics.
* :class:`ShuttleTask` (1D default, ``task="shuttle"``): go to the commanded end of the track
  (and, with ``dwell_s``, stay there a while: the single-cilium env's default).
* :class:`ModeSwitchTask` (2D default, ``task="modes"``): be in the commanded locomotion mode.

The costs on Gamma and nudges (``gamma_cost``, ``nudge_cost``) are charged by the env for every
task whose :attr:`Task.charged` is true.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import Mode

if TYPE_CHECKING:
    from cilia_envs.envs.base import EnvCore


@dataclass
class Task:
    """Base class. Subclasses set the class attributes and implement the hooks.

    Class attributes:
        name: the ``task=`` string that selects it.
        dims: the scene dimensions (1: track, 2: arena) it applies to.
        n_obs: number of observation entries it appends.
        charged: whether the env subtracts the Gamma and nudge costs.
    """

    name: ClassVar[str] = "none"
    dims: ClassVar[tuple[int, ...]] = (1, 2)
    n_obs: ClassVar[int] = 0
    charged: ClassVar[bool] = False

    def spawn(self, n_envs: int) -> Task:
        """A copy of this task with fresh per-sub-env state for ``n_envs`` sub-envs."""
        task = copy.copy(self)
        task.allocate(n_envs)
        return task

    def allocate(self, n_envs: int) -> None:
        """Create the per-sub-env state arrays (override when there is state)."""

    def obs_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(low, high)`` of the appended observation entries, shape ``(n_obs,)`` each."""
        return np.zeros(0), np.zeros(0)

    def reset(self, b: int, rng: np.random.Generator, core: EnvCore) -> None:
        """Start a new episode of sub-env ``b`` (override when there is state)."""

    def step(
        self, core: EnvCore, active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Rewards and terminations ``(B,)`` of the interval just simulated."""
        n = active.shape[0]
        return np.zeros(n), np.zeros(n, dtype=bool)

    def observe(self, n_envs: int) -> NDArray[np.float64]:
        """The appended observation entries, ``(B, n_obs)``."""
        return np.zeros((n_envs, 0))

    def info(self) -> dict[str, NDArray[Any]]:
        """Task entries of ``info``, one ``(B,)`` array each."""
        return {}


@dataclass
class NoTask(Task):
    """Passive observation: zero reward, no task inputs, only truncation ends an episode."""


@dataclass
class ShuttleTask(Task):
    """Reach the commanded end of the track (and stay ``dwell_s``); then the command flips (1D).

    Reward per interval: the progress towards the commanded end, ``s dX / X_max`` (``s`` = +1
    for the right end, -1 for the left; ``X_max`` the largest position before the walker
    touches a wall), plus ``arrival_bonus`` once ``s X >= reach X_max`` has held for
    ``dwell_s`` seconds without a break, at which point ``s`` flips. With ``dwell_s = 0``
    (default) that is on arrival. A full crossing is worth about ``2 + arrival_bonus``.
    Observation: ``s``.

    Attributes:
        reach: fraction of ``X_max`` that counts as arrived (0 < reach <= 1).
        arrival_bonus: reward when the command is met (>= 0).
        dwell_s: time to stay at the commanded end before it counts (s, >= 0).
    """

    name: ClassVar[str] = "shuttle"
    dims: ClassVar[tuple[int, ...]] = (1,)
    n_obs: ClassVar[int] = 1
    charged: ClassVar[bool] = True

    reach: float = 0.9
    arrival_bonus: float = 1.0
    dwell_s: float = 0.0
    target: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), repr=False)
    dwelt_s: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), repr=False)

    def __post_init__(self) -> None:
        if not (0.0 < self.reach <= 1.0):
            raise ValueError(f"reach must be in (0, 1], got {self.reach!r}")
        if not (math.isfinite(self.arrival_bonus) and self.arrival_bonus >= 0):
            raise ValueError(f"arrival_bonus must be finite and >= 0, got {self.arrival_bonus!r}")
        if not (math.isfinite(self.dwell_s) and self.dwell_s >= 0):
            raise ValueError(f"dwell_s must be finite and >= 0, got {self.dwell_s!r}")

    def allocate(self, n_envs: int) -> None:  # noqa: D102
        self.target = np.ones(n_envs)
        self.dwelt_s = np.zeros(n_envs)

    def obs_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # noqa: D102
        return np.array([-1.0]), np.array([1.0])

    def reset(self, b: int, rng: np.random.Generator, core: EnvCore) -> None:  # noqa: D102
        self.target[b] = 1.0 if rng.random() < 0.5 else -1.0
        self.dwelt_s[b] = 0.0

    def step(
        self, core: EnvCore, active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Progress reward, arrival bonus, and the command flip once the dwell is over."""
        x_max = core.position_limit
        reward = self.target * core.displacement[:, 0] / x_max
        there = self.target * core.position[:, 0] >= self.reach * x_max
        dwelt = np.where(there, self.dwelt_s + core.config.control_dt, 0.0)
        self.dwelt_s = np.where(active, dwelt, self.dwelt_s)
        # An interval spent there counts in full, so a dwell of k intervals needs k of them.
        met = active & there & (self.dwelt_s >= self.dwell_s - 1e-9 * core.config.control_dt)
        reward = np.where(met, reward + self.arrival_bonus, reward)
        self.target = np.where(met, -self.target, self.target)
        self.dwelt_s = np.where(met, 0.0, self.dwelt_s)
        return np.where(active, reward, 0.0), np.zeros(active.shape[0], dtype=bool)

    def observe(self, n_envs: int) -> NDArray[np.float64]:  # noqa: D102
        return self.target[:, None].copy()

    def info(self) -> dict[str, NDArray[Any]]:  # noqa: D102
        return {"target_end": self.target.astype(np.int64)}


#: Modes a :class:`ModeSwitchTask` can command, in its one-hot order.
COMMANDABLE_MODES = (Mode.TRANSLATION, Mode.ROTATION_CW, Mode.ROTATION_CCW)


@dataclass
class ModeSwitchTask(Task):
    """Be in the commanded locomotion mode; the command changes at random times (2D).

    The command is translation, clockwise or counter-clockwise rotation, drawn uniformly at
    reset and then changed to one of the two other modes after a hold time drawn uniformly in
    ``[hold_min_s, hold_max_s]`` seconds. Reward per interval: 1 while ``info["mode"]`` equals
    the command, else 0. Observation: the command, one-hot in :data:`COMMANDABLE_MODES` order.

    Attributes:
        hold_min_s: shortest hold time (s, > 0).
        hold_max_s: longest hold time (s, >= hold_min_s).
    """

    name: ClassVar[str] = "modes"
    dims: ClassVar[tuple[int, ...]] = (2,)
    n_obs: ClassVar[int] = len(COMMANDABLE_MODES)
    charged: ClassVar[bool] = True

    hold_min_s: float = 20.0
    hold_max_s: float = 40.0
    command: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64), repr=False)
    next_change_s: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), repr=False)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.hold_min_s) and self.hold_min_s > 0):
            raise ValueError(f"hold_min_s must be finite and > 0, got {self.hold_min_s!r}")
        if not (math.isfinite(self.hold_max_s) and self.hold_max_s >= self.hold_min_s):
            raise ValueError(
                f"hold_max_s must be finite and >= hold_min_s, got {self.hold_max_s!r}"
            )

    def allocate(self, n_envs: int) -> None:  # noqa: D102
        self.command = np.zeros(n_envs, dtype=np.int64)
        self.next_change_s = np.zeros(n_envs)

    def obs_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # noqa: D102
        return np.zeros(self.n_obs), np.ones(self.n_obs)

    def _hold(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.hold_min_s, self.hold_max_s))

    def reset(self, b: int, rng: np.random.Generator, core: EnvCore) -> None:  # noqa: D102
        self.command[b] = int(rng.integers(len(COMMANDABLE_MODES)))
        self.next_change_s[b] = self._hold(rng)

    def step(
        self, core: EnvCore, active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Reward 1 in the commanded mode; change the command when its hold time is over."""
        commanded = np.asarray(COMMANDABLE_MODES, dtype=np.int64)[self.command]
        reward = np.where(active & (core.modes == commanded), 1.0, 0.0)
        for b in np.flatnonzero(active & (core.time_s >= self.next_change_s)):
            rng = core.rngs[b]
            self.command[b] = (self.command[b] + 1 + int(rng.integers(2))) % 3
            self.next_change_s[b] += self._hold(rng)
        return reward, np.zeros(active.shape[0], dtype=bool)

    def observe(self, n_envs: int) -> NDArray[np.float64]:  # noqa: D102
        return np.eye(self.n_obs)[self.command]

    def info(self) -> dict[str, NDArray[Any]]:  # noqa: D102
        return {"commanded_mode": np.asarray(COMMANDABLE_MODES, dtype=np.int64)[self.command]}


TASKS: dict[str, type[Task]] = {t.name: t for t in (NoTask, ShuttleTask, ModeSwitchTask)}


def make_task(spec: str | Task, dim: int, default: str | Task) -> Task:
    """The task for ``task=spec`` in a scene of dimension ``dim`` (``"default"``: ``default``)."""
    if spec == "default" and isinstance(default, Task):
        spec = default
    if isinstance(spec, Task):
        task = spec
    elif isinstance(spec, str):
        name = default if spec == "default" else spec
        allowed = sorted(n for n, t in TASKS.items() if dim in t.dims)
        if name not in allowed:
            raise ValueError(f"task must be one of {allowed}, 'default' or a Task, got {spec!r}")
        task = TASKS[name]()
    else:
        raise ValueError(f"task must be a string or a Task instance, got {type(spec).__name__}")
    if dim not in task.dims:
        raise ValueError(f"task {task.name!r} needs a {task.dims}-D scene, not {dim}-D")
    return task
