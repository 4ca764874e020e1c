"""What a classified locomotion mode does: translate, spin (either sense), or neither.

The walker's motion task commands a :class:`Motion`, swarm_v0's and CiliaSwarm-v0's tasks and
the agents' meters count it; the compiled rule is :func:`~cilia_envs.envs.task_rules.motion_of_mode`
and its NumPy table :data:`~cilia_envs.envs.task_rules.MOTION_OF_MODE`, which these read.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cilia_envs.envs.task_rules import MOTION_OF_MODE


class Motion(IntEnum):
    """What :class:`~cilia_envs.envs.tasks.MotionSwitchTask` commands (one-hot order).

    ``info["commanded_motion"]`` of the 2D walker's default task.
    """

    TRANSLATE = 0
    SPIN = 1


def motion_of(mode: NDArray[Any] | int) -> NDArray[np.int64]:
    """The :class:`Motion` a classified ``mode`` does, elementwise: -1 for neither.

    ``Mode.TRANSLATION`` is TRANSLATE (0), either rotation sense SPIN (1), the rest -1.
    """
    return MOTION_OF_MODE[np.asarray(mode)]


def motion_matches(mode: NDArray[Any] | int, motion: NDArray[Any] | int) -> NDArray[np.bool_]:
    """Whether classified ``mode`` (:class:`Mode`) does the commanded ``motion``, elementwise.

    TRANSLATE is met by ``Mode.TRANSLATION``, SPIN by either rotation sense.
    """
    return motion_of(mode) == np.asarray(motion)
