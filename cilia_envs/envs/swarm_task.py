"""swarm_v0's tasks: what each rewards and observes, and how its command is drawn.

A swarm task is what the arena core reads of every task
(:class:`~cilia_envs.envs.arena_core.ArenaTask`, the walker tasks' protocol too): it is
spawned for B arenas with its per-arena :attr:`~SwarmNoTask.state`, draws an arena's command
at reset (:meth:`~SwarmNoTask.reset`), gives the compiled finish its parameters
(:meth:`~SwarmNoTask.kernel_params`) and names the classes of the observed mode. swarm_v0
pays each walker of an arena its own reward inside the compiled interval (the swarm's copy of
the walker envs' finish, whose rule is
:func:`~cilia_envs.envs.task_rules.arena_motion_interval`, pooled per arena), so unlike a
:class:`~cilia_envs.envs.tasks.Task` it has no NumPy ``step``. Its pieces are the walker
tasks': the one command scheduler (:class:`~cilia_envs.envs.commands.CommandSchedule`), the
credited mode (:func:`~cilia_envs.envs.task_rules.credited_mode`, rotation in either sense
meeting "rotation") and the cost rule (:mod:`~cilia_envs.envs.controls`).

* :class:`SwarmNoTask` (``task="none"``): zero reward, no task entries.
* :class:`SwarmModeTask` (``task="mode"``): every walker is paid, each interval, the fraction
  of its arena's walkers credited in the commanded mode (:data:`TARGET_MODES`), less its own
  costs; the command is drawn at reset and held for the episode.

The agents' meters are chosen by these types (``agents.protocol.TASK_METERS``).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.envs.commands import CommandSchedule
from cilia_envs.envs.motions import motion_of
from cilia_envs.envs.task_rules import SWARM_TASK, task_params

#: Commanded modes of the "mode" task, in the order of the observation's one-hot.
TARGET_MODES = ("translation", "rotation")
#: What the compiled finish keeps of a task per arena (``task.state``): the commanded mode
#: (an index into :data:`TARGET_MODES`) and the last interval's fraction of the arena's walkers
#: credited in it (:func:`~cilia_envs.envs.task_rules.arena_motion_interval`, pooled).
ARENA_STATE = np.dtype([("target", np.int64), ("fraction", np.float64)])
#: Classes of the observed mode (``observe_mode``): class 0 is any mode the task never
#: commands (static, erratic), then :data:`TARGET_MODES` (rotation in either sense).
MODE_CLASSES = ("other", *TARGET_MODES)


def mode_class_of(modes: NDArray[np.integer]) -> NDArray[np.int64]:
    """Index in :data:`MODE_CLASSES` of each classified :class:`~cilia_envs.analysis.modes.Mode`.

    Elementwise: 1 translation, 2 rotation (either sense), 0 any other mode
    (:func:`~cilia_envs.envs.motions.motion_of` + 1).
    """
    return motion_of(modes) + 1


@dataclass
class SwarmNoTask:
    """Passive runs: no reward, no task entries in the observation.

    Class attributes (every swarm task's):
        name: the ``task=`` string that selects it.
        rewarded: whether the compiled interval pays the commanded-mode reward.
        n_obs: task entries at the end of each agent's observation (the one-hot command).
        mode_classes: classes of the observed mode (``observe_mode``; empty: no mode block).
        schedule: the command's draws. Every task draws the command at reset (so that the
            draws after it are the same whatever the task); :class:`SwarmModeTask` uses it.

    Attributes:
        state: ``(B,)`` :data:`ARENA_STATE` records, one per arena (set by :meth:`spawn`):
            the commanded mode and the last interval's credited fraction, which the compiled
            finish writes.
    """

    name: ClassVar[str] = "none"
    rewarded: ClassVar[bool] = False
    n_obs: ClassVar[int] = 0
    mode_classes: ClassVar[tuple[str, ...]] = ()
    schedule: ClassVar[CommandSchedule] = CommandSchedule(len(TARGET_MODES), hold_s=None)
    #: What a saved env state holds of the task (:mod:`~cilia_envs.envs.state`).
    STATE_FIELDS: ClassVar[tuple[str, ...]] = ("state",)

    state: np.ndarray = field(
        default_factory=lambda: np.zeros(0, dtype=ARENA_STATE), repr=False, compare=False
    )

    def spawn(self, n_arenas: int) -> SwarmNoTask:
        """A copy of this task with a fresh state for ``n_arenas`` arenas."""
        task = copy.copy(self)
        task.state = np.zeros(n_arenas, dtype=ARENA_STATE)
        return task

    def reset(self, b: int, rng: np.random.Generator, core: Any = None) -> None:
        """Arena ``b``'s new episode: the command drawn from the schedule, no fraction yet."""
        target, _ = self.schedule.first(rng)
        self.state[b] = (target, 0.0)

    def mode_class(self, modes: NDArray[np.integer]) -> NDArray[np.int64]:
        """Index in :attr:`mode_classes` of each classified mode (no classes: 0)."""
        return np.zeros(np.shape(modes), dtype=np.int64)

    def kernel_params(self, core: Any = None) -> np.ndarray:
        """The compiled finish's :data:`~cilia_envs.envs.task_rules.TASK_PARAMS` record.

        ``code`` :data:`~cilia_envs.envs.task_rules.SWARM_TASK`; ``charged`` is
        :attr:`rewarded` (a rewarded task pays the pooled fraction less the walker's costs,
        the others nothing).
        """
        return task_params(code=SWARM_TASK, charged=self.rewarded)


@dataclass
class SwarmModeTask(SwarmNoTask):
    """Be in the commanded mode together: translation, or rotation in either sense.

    The command (an index into :data:`TARGET_MODES`, one per arena) is drawn uniformly at
    reset and held for the episode (``reset(options={"target_mode": ...})`` fixes it). The
    env docstring (:class:`~cilia_envs.envs.swarm_env.SwarmParallelEnv`) has the reward.
    """

    name: ClassVar[str] = "mode"
    rewarded: ClassVar[bool] = True
    n_obs: ClassVar[int] = len(TARGET_MODES)
    mode_classes: ClassVar[tuple[str, ...]] = MODE_CLASSES

    def mode_class(self, modes: NDArray[np.integer]) -> NDArray[np.int64]:
        """:func:`mode_class_of`: 1 translation, 2 rotation (either sense), 0 any other."""
        return mode_class_of(modes)


#: swarm_v0's tasks by their ``task=`` names.
SWARM_TASKS: dict[str, type[SwarmNoTask]] = {t.name: t for t in (SwarmNoTask, SwarmModeTask)}
