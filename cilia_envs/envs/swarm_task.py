"""swarm_v0's tasks: what each rewards and observes, and how its command is drawn.

swarm_v0 pays each walker of an arena its own reward, computed inside the compiled interval
(the swarm's copy of the walker envs' finish, whose rule is
:func:`~cilia_envs.envs.task_rules.arena_motion_interval`, pooled per arena), so a swarm task
is the description its core reads (:class:`~cilia_envs.envs.swarm_core.SwarmCore`:
``core.task``, its :meth:`~SwarmNoTask.kernel_params`) rather than a per-sub-env
:class:`~cilia_envs.envs.tasks.Task` with a ``step``. Its pieces are the walker tasks': the
one command scheduler (:class:`~cilia_envs.envs.commands.CommandSchedule`), the credited
mode (:func:`~cilia_envs.envs.task_rules.credited_mode`, rotation in either sense meeting
"rotation") and the cost rule (:mod:`~cilia_envs.envs.controls`).

* :class:`SwarmNoTask` (``task="none"``): zero reward, no task entries.
* :class:`SwarmModeTask` (``task="mode"``): every walker is paid, each interval, the fraction
  of its arena's walkers credited in the commanded mode (:data:`TARGET_MODES`), less its own
  costs; the command is drawn at reset and held for the episode.

The agents' meters are chosen by these types (``agents.protocol.TASK_METERS``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.envs.commands import CommandSchedule
from cilia_envs.envs.task_rules import SWARM_TASK, task_params
from cilia_envs.envs.tasks import motion_of

#: Commanded modes of the "mode" task, in the order of the observation's one-hot.
TARGET_MODES = ("translation", "rotation")
#: What the compiled finish keeps of a task per arena (``core.task_state``): the commanded mode
#: (an index into :data:`TARGET_MODES`) and the last interval's fraction of the arena's walkers
#: credited in it (:func:`~cilia_envs.envs.task_rules.arena_motion_interval`, pooled).
ARENA_STATE = np.dtype([("target", np.int64), ("fraction", np.float64)])
#: Classes of the observed mode (``observe_mode``): class 0 is any mode the task never
#: commands (static, erratic), then :data:`TARGET_MODES` (rotation in either sense).
MODE_CLASSES = ("other", *TARGET_MODES)


def mode_class_of(modes: NDArray[np.integer]) -> NDArray[np.int64]:
    """Index in :data:`MODE_CLASSES` of each classified :class:`~cilia_envs.analysis.modes.Mode`.

    Elementwise: 1 translation, 2 rotation (either sense), 0 any other mode
    (:func:`~cilia_envs.envs.tasks.motion_of` + 1).
    """
    return motion_of(modes) + 1


@dataclass(frozen=True)
class SwarmNoTask:
    """Passive runs: no reward, no task entries in the observation.

    Class attributes (every swarm task's):
        name: the ``task=`` string that selects it.
        rewarded: whether the compiled interval pays the commanded-mode reward.
        n_obs: task entries at the end of each agent's observation (the one-hot command).
        mode_classes: classes of the observed mode (``observe_mode``; empty: no mode block).
        schedule: the command's draws. Every task draws the command at reset (so that the
            draws after it are the same whatever the task); :class:`SwarmModeTask` uses it.
    """

    name: ClassVar[str] = "none"
    rewarded: ClassVar[bool] = False
    n_obs: ClassVar[int] = 0
    mode_classes: ClassVar[tuple[str, ...]] = ()
    schedule: ClassVar[CommandSchedule] = CommandSchedule(len(TARGET_MODES), hold_s=None)

    def mode_class(self, modes: NDArray[np.integer]) -> NDArray[np.int64]:
        """Index in :attr:`mode_classes` of each classified mode (no classes: 0)."""
        return np.zeros(np.shape(modes), dtype=np.int64)

    def kernel_params(self) -> np.ndarray:
        """The compiled finish's :data:`~cilia_envs.envs.task_rules.TASK_PARAMS` record.

        ``code`` :data:`~cilia_envs.envs.task_rules.SWARM_TASK`; ``charged`` is
        :attr:`rewarded` (a rewarded task pays the pooled fraction less the walker's costs,
        the others nothing).
        """
        return task_params(code=SWARM_TASK, charged=self.rewarded)


@dataclass(frozen=True)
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
