"""Tasks of the walker envs: reward, termination and the task's own observation inputs.

A task works on a batch of B sub-envs at once (the single env is B = 1). The env's core calls
:meth:`Task.reset` for each sub-env it resets, then :meth:`Task.step` once per control interval
with the mask of sub-envs that actually stepped. Tasks draw random numbers only from the
sub-env's generator passed to them (``env.np_random`` for the single env), so a seeded episode
replays exactly and sub-env ``b`` of a vector env replays the single env with seed ``seed + b``.

* :class:`NoTask` (``task="none"``): zero reward, never terminates; for statistics.
* :class:`ShuttleTask` (1D default, ``task="shuttle"``): go to the commanded end of the track
  (and, with ``dwell_s``, stay there a while: the single-cilium env's default).
* :class:`MotionSwitchTask` (2D default, ``task="modes"``): translate or spin (either sense), as
  commanded; a Gamma protocol alone can solve it (``docs/envs/control.md``).
* :class:`ModeSwitchTask` (``task="modes_handed"``): be in the commanded locomotion mode,
  translation, clockwise or counter-clockwise rotation. Gamma is a scalar that does not break
  mirror symmetry, so choosing the handedness needs ``nudges=True`` (a torque) or at least
  ``observe_cilia=True``.

The costs on Gamma and nudges (``gamma_cost``, ``nudge_cost``) are charged by the env for every
task whose :attr:`Task.charged` is true.

## Compiled tasks
The built-in tasks have a :attr:`Task.code`: their reward, observation and info rules are
compiled functions, :mod:`~cilia_envs.envs.task_rules`. A user's subclass keeps ``code = -1``
and implements :meth:`Task.step` (and :meth:`Task.observe`, :meth:`Task.info`) in NumPy; the
envs call it after the compiled step.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.commands import CommandSchedule
from cilia_envs.envs.motions import Motion, motion_matches, motion_of
from cilia_envs.envs.task_rules import (
    _FIRST_COMMANDABLE,
    COMMANDABLE_MODES,
    MODES_TASK,
    MOTION_TASK,
    NO_TASK,
    PYTHON_TASK,
    SHUTTLE_TASK,
    task_interval_batch,
    task_observation_batch,
    task_params,
)
from cilia_envs.validation import check_positive

_COMMANDABLE = np.array(COMMANDABLE_MODES, dtype=np.int64)


class TaskCore(Protocol):
    """What a task reads of the batched core it belongs to (every env core satisfies it)."""

    @property
    def position(self) -> NDArray[np.float64]:
        """``(B, dim)`` position after the last interval (scene units)."""

    @property
    def displacement(self) -> NDArray[np.float64]:
        """``(B, dim)`` change of :attr:`position` over the last interval."""

    @property
    def modes(self) -> NDArray[np.int8]:
        """``(B,)`` locomotion modes (:class:`~cilia_envs.analysis.modes.Mode`)."""

    @property
    def time_s(self) -> NDArray[np.float64]:
        """``(B,)`` episode time (s)."""

    @property
    def rngs(self) -> Sequence[np.random.Generator]:
        """One generator per sub-env (the one its last reset drew from)."""

    @property
    def position_limit(self) -> float:
        """Largest ``|position|`` a task normalises by (scene units)."""

    @property
    def control_dt(self) -> float:
        """Control interval (s)."""


@dataclass
class Task:
    """Base class. Subclasses set the class attributes and implement the hooks.

    Class attributes:
        name: the ``task=`` string that selects it.
        dims: the scene dimensions (1: track, 2: arena) it applies to.
        n_obs: number of observation entries it appends.
        charged: whether the env subtracts the Gamma and nudge costs.
        code: the compiled rule of :func:`.task_rules.task_interval`, or ``PYTHON_TASK`` for a
            task whose :meth:`step`, :meth:`observe` and :meth:`info` are NumPy code (a user's
            task).
        info_key: the ``info`` entry of a compiled task (an int,
            :func:`.task_rules.task_info_value`).
        mode_classes: names of the classes of the classified mode the reward distinguishes
            (empty for a task whose reward reads no mode); the env observes the class
            (:mod:`~cilia_envs.envs.mode_observation`) and :meth:`mode_class` computes it.

    Attributes:
        state: ``(B, 2)`` per-sub-env state of a compiled task (set by :meth:`allocate`).

    A saved env state (:mod:`~cilia_envs.envs.state`) holds the attributes named in
    :attr:`STATE_FIELDS`, ``("state",)`` here and in every built-in task; the parameters (the
    other dataclass fields) are configuration, compared when a state is restored. A subclass
    that keeps per-episode state in other attributes (a counter, a list of draws) extends it,
    ``STATE_FIELDS: ClassVar[tuple[str, ...]] = (*Task.STATE_FIELDS, "calls")``; an attribute
    it does not list is not saved, and a restored env then continues from the attribute's
    current value, not the saved one. Arrays are restored in place, other values deep-copied.
    """

    #: The attributes a saved env state holds (see above).
    STATE_FIELDS: ClassVar[tuple[str, ...]] = ("state",)

    name: ClassVar[str] = "none"
    dims: ClassVar[tuple[int, ...]] = (1, 2)
    n_obs: ClassVar[int] = 0
    charged: ClassVar[bool] = False
    code: ClassVar[int] = PYTHON_TASK
    info_key: ClassVar[str | None] = None
    mode_classes: ClassVar[tuple[str, ...]] = ()

    state: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)), repr=False)

    def spawn(self, n_envs: int) -> Task:
        """A copy of this task with fresh per-sub-env state for ``n_envs`` sub-envs."""
        task = copy.copy(self)
        task.allocate(n_envs)
        return task

    def allocate(self, n_envs: int) -> None:
        """Create the per-sub-env state (override to add more)."""
        self.state = np.zeros((n_envs, 2))

    def kernel_params(self, core: TaskCore) -> np.ndarray:
        """The :data:`.task_rules.TASK_PARAMS` record its rules read (tasks add fields)."""
        return task_params(code=self.code, charged=self.charged)

    def obs_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(low, high)`` of the appended observation entries, shape ``(n_obs,)`` each."""
        return np.zeros(0), np.zeros(0)

    def reset(self, b: int, rng: np.random.Generator, core: TaskCore) -> None:
        """Start a new episode of sub-env ``b`` (override when there is state)."""

    def on_due(self, b: int, rng: np.random.Generator) -> None:
        """Random part of sub-env ``b``'s update, when :func:`.task_rules.task_interval` is due."""

    def step(
        self, core: TaskCore, active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Rewards and terminations ``(B,)`` of the interval just simulated (compiled rule)."""
        n = active.shape[0]
        reward, due = np.zeros(n), np.zeros(n, dtype=bool)
        task_interval_batch(
            self.kernel_params(core),
            self.state,
            np.ascontiguousarray(core.position[:, 0]),
            np.ascontiguousarray(core.displacement[:, 0]),
            core.modes.astype(np.int64),
            np.asarray(core.time_s, dtype=np.float64),
            active,
            reward,
            due,
        )
        for b in np.flatnonzero(due):
            self.on_due(int(b), core.rngs[b])
        return reward, np.zeros(n, dtype=bool)

    def observation_params(self) -> np.ndarray:
        """The fields of :meth:`kernel_params` :func:`.task_rules.task_observation` reads."""
        return task_params(code=self.code)

    def observe(self, n_envs: int) -> NDArray[np.float64]:
        """The appended observation entries, ``(B, n_obs)``."""
        out = np.zeros((n_envs, self.n_obs))
        task_observation_batch(self.observation_params(), self.state, out)
        return out

    def info(self) -> dict[str, NDArray[Any]]:
        """Task entries of ``info``, one ``(B,)`` array each."""
        return {}

    def info_of(self, b: int) -> dict[str, Any]:
        """Task entries of sub-env ``b``'s ``info``, as Python scalars."""
        return {k: v[b].item() for k, v in self.info().items()}

    def mode_class(self, modes: NDArray[Any]) -> NDArray[np.int64]:
        """``(B,)`` index in :attr:`mode_classes` of each classified :class:`Mode` (0: none)."""
        return np.zeros(np.shape(modes), dtype=np.int64)

    def met(self, modes: NDArray[Any], driven: NDArray[np.bool_]) -> NDArray[np.bool_] | None:
        """``(B,)`` whether each walker did what is commanded (None: the task does not say).

        The mode tasks' rule without its costs, on the credited mode
        (:func:`.task_rules.credited_mode`): called before a due command changes, it is what the
        interval was rewarded for.
        """
        return None


@dataclass
class NoTask(Task):
    """Passive observation: zero reward, no task inputs, only truncation ends an episode."""

    code: ClassVar[int] = NO_TASK


@dataclass
class ShuttleTask(Task):
    """Reach the commanded end of the track (and stay ``dwell_s``); then the command flips (1D).

    Reward per interval: the progress towards the commanded end, ``s dX / X_max`` (``s`` = +1
    for the right end, -1 for the left; ``X_max`` the largest position before the walker
    touches a wall), plus ``arrival_bonus`` once ``s X >= reach X_max`` has held for
    ``dwell_s`` seconds without a break, at which point ``s`` flips. With ``dwell_s = 0``
    (default) that is on arrival. A full crossing is worth about ``2 + arrival_bonus``.
    Observation: ``s``. State columns: ``s`` (:attr:`target`) and the time spent there.

    Attributes:
        reach: fraction of ``X_max`` that counts as arrived (0 < reach <= 1).
        arrival_bonus: reward when the command is met (>= 0).
        dwell_s: time to stay at the commanded end before it counts (s, >= 0).
    """

    name: ClassVar[str] = "shuttle"
    dims: ClassVar[tuple[int, ...]] = (1,)
    n_obs: ClassVar[int] = 1
    charged: ClassVar[bool] = True
    code: ClassVar[int] = SHUTTLE_TASK
    info_key: ClassVar[str | None] = "target_end"

    reach: float = 0.9
    arrival_bonus: float = 1.0
    dwell_s: float = 0.0

    def __post_init__(self) -> None:
        if not (0.0 < self.reach <= 1.0):
            raise ValueError(f"reach must be in (0, 1], got {self.reach!r}")
        check_positive("arrival_bonus", self.arrival_bonus, allow_zero=True)
        check_positive("dwell_s", self.dwell_s, allow_zero=True)

    @property
    def target(self) -> NDArray[np.float64]:
        """``(B,)`` commanded end ``s`` (+1 right, -1 left); a view of :attr:`state`."""
        return self.state[:, 0]

    def kernel_params(self, core: TaskCore) -> np.ndarray:
        """Its rule's record: the reach, bonus and dwell, the half track and the interval."""
        return task_params(
            code=self.code,
            charged=self.charged,
            reach=self.reach,
            arrival_bonus=self.arrival_bonus,
            dwell_s=self.dwell_s,
            x_max=core.position_limit,
            control_dt=core.control_dt,
        )

    def obs_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``s`` lies in ``[-1, 1]``."""
        return np.array([-1.0]), np.array([1.0])

    def reset(self, b: int, rng: np.random.Generator, core: TaskCore) -> None:
        """Draw the commanded end ``s`` (+1 or -1 with equal odds); nothing dwelt yet."""
        self.state[b] = (1.0 if rng.random() < 0.5 else -1.0), 0.0

    def info(self) -> dict[str, NDArray[Any]]:
        """``target_end``: ``(B,)`` int commanded end."""
        return {"target_end": self.target.astype(np.int64)}

    def info_of(self, b: int) -> dict[str, Any]:
        """``target_end`` of sub-env ``b`` as an int."""
        return {"target_end": int(self.state[b, 0])}


@dataclass
class CommandTask(Task):
    """Base of the mode-commanding tasks: a command drawn at reset, changed at random times.

    The command is drawn uniformly at reset among :attr:`n_commands` and then changed to another
    one after a hold time drawn uniformly in ``[hold_min_s, hold_max_s]`` seconds (the draws of
    :class:`~cilia_envs.envs.commands.CommandSchedule`, every commanding task's). Reward per
    interval: 1 while the walker does what is commanded, else 0. Observation: the command,
    one-hot. State columns: the command's index (:attr:`command`) and the time of its next
    change.

    Attributes:
        hold_min_s: shortest hold time (s, > 0).
        hold_max_s: longest hold time (s, >= hold_min_s).
    """

    dims: ClassVar[tuple[int, ...]] = (2,)
    charged: ClassVar[bool] = True
    n_commands: ClassVar[int] = 0

    hold_min_s: float = 20.0
    hold_max_s: float = 40.0

    def __post_init__(self) -> None:
        _ = self.schedule  # building the schedule checks the hold range

    @property
    def schedule(self) -> CommandSchedule:
        """The :class:`~cilia_envs.envs.commands.CommandSchedule` of its commands and holds."""
        return CommandSchedule(self.n_commands, (self.hold_min_s, self.hold_max_s))

    @property
    def command(self) -> NDArray[np.int64]:
        """``(B,)`` index of the command in the one-hot order (a copy)."""
        return self.state[:, 0].astype(np.int64)

    def obs_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Every entry (one-hot command, clock) lies in ``[0, 1]``."""
        return np.zeros(self.n_obs), np.ones(self.n_obs)

    def reset(self, b: int, rng: np.random.Generator, core: TaskCore) -> None:
        """Draw sub-env ``b``'s first command and the time of its first change."""
        self.state[b, :2] = self.schedule.first(rng)

    def on_due(self, b: int, rng: np.random.Generator) -> None:
        """Change the command to one of the others and schedule the next change."""
        self.state[b, :2] = self.schedule.following(int(self.state[b, 0]), self.state[b, 1], rng)


@dataclass
class ModeSwitchTask(CommandTask):
    """Be in the commanded locomotion mode: translation, clockwise or counter-clockwise (2D).

    :class:`CommandTask` with the three :data:`COMMANDABLE_MODES`; ``info["commanded_mode"]``
    is the commanded :class:`~cilia_envs.analysis.modes.Mode`. A command change goes to one of
    the two other modes. Gamma alone cannot choose the handedness of a rotation (it does not
    break mirror symmetry: ``docs/envs/control.md``), so this task needs ``nudges=True`` (the
    torque) or, for a chance of timing, ``observe_cilia=True``.
    """

    name: ClassVar[str] = "modes_handed"
    n_obs: ClassVar[int] = len(COMMANDABLE_MODES)
    n_commands: ClassVar[int] = len(COMMANDABLE_MODES)
    code: ClassVar[int] = MODES_TASK
    info_key: ClassVar[str | None] = "commanded_mode"
    mode_classes: ClassVar[tuple[str, ...]] = ("other", "translation", "cw", "ccw")

    def mode_class(self, modes: NDArray[Any]) -> NDArray[np.int64]:
        """1 translation, 2 clockwise, 3 counter-clockwise rotation, 0 any other mode."""
        modes = np.asarray(modes, dtype=np.int64)
        commandable = (modes >= _FIRST_COMMANDABLE) & (modes < _FIRST_COMMANDABLE + 3)
        return np.where(commandable, modes - _FIRST_COMMANDABLE + 1, 0)

    def met(self, modes: NDArray[Any], driven: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """The credited mode is the commanded one (a table lookup: called every interval)."""
        return _HANDED_MET[self.state[:, 0].astype(np.int64), modes] & driven

    def info(self) -> dict[str, NDArray[Any]]:
        """``commanded_mode``: the commanded :class:`Mode` of each sub-env."""
        return {"commanded_mode": _COMMANDABLE[self.command]}

    def info_of(self, b: int) -> dict[str, Any]:
        """``commanded_mode`` of sub-env ``b``."""
        return {"commanded_mode": int(COMMANDABLE_MODES[int(self.state[b, 0])])}


@dataclass
class MotionSwitchTask(CommandTask):
    """Translate or spin (either sense), as commanded (2D default, ``task="modes"``).

    :class:`CommandTask` with the two :class:`Motion` commands; a change always goes to the
    other one. ``info["commanded_motion"]`` is the commanded :class:`Motion`; a rotation of
    either sense meets SPIN (:func:`motion_matches`). Observation: the one-hot command, then
    the *missing clock* ``min(t_m, missing_cap_s) / missing_cap_s``, with ``t_m`` the time (s)
    since the walker last did what the command asks or since the command changed, whichever
    is later: what a controller with a stopwatch sees, and what a memoryless policy needs to
    time a re-draw (stop, shake, settle; the feedback baseline runs on the same clock). State
    columns: the command, the time of its next change, ``t_m``.

    The hold times default to 150–300 s: a Gamma-only protocol turns a translation into a
    vortex only by re-drawing the mode (stop, shake, settle) until one comes up, a median of
    about 30 s with a tail beyond 100 s (``docs/envs/control.md``), and the hold must be long
    against that for the task to reward closed-loop control.
    """

    name: ClassVar[str] = "modes"
    n_obs: ClassVar[int] = len(Motion) + 1
    n_commands: ClassVar[int] = len(Motion)
    code: ClassVar[int] = MOTION_TASK
    info_key: ClassVar[str | None] = "commanded_motion"
    mode_classes: ClassVar[tuple[str, ...]] = ("neither", "translate", "spin")

    hold_min_s: float = 150.0
    hold_max_s: float = 300.0
    missing_cap_s: float = 30.0

    def __post_init__(self) -> None:
        super().__post_init__()
        check_positive("missing_cap_s", self.missing_cap_s)

    def allocate(self, n_envs: int) -> None:
        """Command, time of the next change, missing clock ``t_m``."""
        self.state = np.zeros((n_envs, 3))

    def kernel_params(self, core: TaskCore) -> np.ndarray:
        """Its rule's record: the interval (the missing clock's step) and the clock's cap."""
        return task_params(
            code=self.code,
            charged=self.charged,
            control_dt=core.control_dt,
            missing_cap_s=self.missing_cap_s,
        )

    def observation_params(self) -> np.ndarray:
        """The clock's cap (the observation needs no ``control_dt``)."""
        return task_params(code=self.code, missing_cap_s=self.missing_cap_s)

    def reset(self, b: int, rng: np.random.Generator, core: TaskCore) -> None:
        """Draw the first command; the missing clock starts at 0."""
        super().reset(b, rng, core)
        self.state[b, 2] = 0.0

    def on_due(self, b: int, rng: np.random.Generator) -> None:
        """Switch to the other motion; the missing clock restarts."""
        super().on_due(b, rng)
        self.state[b, 2] = 0.0

    def mode_class(self, modes: NDArray[Any]) -> NDArray[np.int64]:
        """1 translating, 2 spinning in either sense, 0 neither (:func:`motion_of` + 1)."""
        return motion_of(modes) + 1

    def met(self, modes: NDArray[Any], driven: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """The credited mode does the commanded motion (:func:`motion_matches`; a lookup)."""
        return _MOTION_MET[self.state[:, 0].astype(np.int64), modes] & driven

    @property
    def missing_s(self) -> NDArray[np.float64]:
        """``(B,)`` missing clock ``t_m`` (s; a copy)."""
        return self.state[:, 2].copy()

    def info(self) -> dict[str, NDArray[Any]]:
        """``commanded_motion``: the commanded :class:`Motion` of each sub-env."""
        return {"commanded_motion": self.command}

    def info_of(self, b: int) -> dict[str, Any]:
        """``commanded_motion`` of sub-env ``b``."""
        return {"commanded_motion": int(self.state[b, 0])}


#: ``[command, mode]``: whether a driven walker in ``mode`` meets the command (the tasks' ``met``).
_ALL_MODES = np.arange(len(Mode))
_HANDED_MET = _ALL_MODES[None, :] == _COMMANDABLE[:, None]
_MOTION_MET = np.stack([motion_matches(_ALL_MODES, motion) for motion in Motion])

TASKS: dict[str, type[Task]] = {
    t.name: t for t in (NoTask, ShuttleTask, ModeSwitchTask, MotionSwitchTask)
}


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
