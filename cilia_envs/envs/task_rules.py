"""The compiled rules of the built-in tasks: reward, observation and info, one function each.

The walker envs' compiled step (:mod:`~cilia_envs.envs.walker_interval`) and the single
cilium's (:mod:`~cilia_envs.envs.cilium_interval`) run a task's reward rule inside the same
compiled call as the observation, through :func:`task_interval` (and :func:`task_observation`,
:func:`task_info_value`); the Python :meth:`~cilia_envs.envs.tasks.Task.step` of a built-in
task calls the same functions: one implementation per rule. A task's rules are chosen by its
:attr:`~cilia_envs.envs.tasks.Task.code` (:data:`TASK_KERNELS`), so code compiled for one task
inlines only that task's (:func:`~cilia_envs.physics.specialise.named_copy`). The rules read
the task's parameters (:meth:`~cilia_envs.envs.tasks.Task.kernel_params`) and update its
``(B, n)`` state array (:attr:`~cilia_envs.envs.tasks.Task.state`) in place. Random draws
(the mode-switching task's next command) stay in Python, with the task classes
(:mod:`~cilia_envs.envs.tasks`): :meth:`~cilia_envs.envs.tasks.Task.on_due`, called only for
the sub-envs whose rule says ``due``. :func:`task_interval_batch` and
:func:`task_observation_batch` run the rules over a batch (the tasks' Python
:meth:`~cilia_envs.envs.tasks.Task.step` and :meth:`~cilia_envs.envs.tasks.Task.observe`).

The rule of what a mode task credits (:func:`credited_mode`: only a driven walker's mode
counts) lives here too, compiled into the walker and swarm steps and counted the same way by
the evaluation (:func:`credited_modes`).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from cilia_envs.analysis.modes import Mode

#: :attr:`~cilia_envs.envs.tasks.Task.code` of a task stepped in Python (a user's subclass).
PYTHON_TASK = -1
NO_TASK, SHUTTLE_TASK, MODES_TASK, MOTION_TASK = 0, 1, 2, 3
#: The code of swarm_v0's tasks: their rule (:func:`arena_motion_interval`) is compiled into the
#: swarm's finish only, so it is not in :data:`TASK_KERNELS` (no walker env runs it).
SWARM_TASK = 4

_TRANSLATION, _CW, _CCW = int(Mode.TRANSLATION), int(Mode.ROTATION_CW), int(Mode.ROTATION_CCW)
_STATIC = int(Mode.STATIC)


@njit(cache=True, inline="always")
def credited_mode(mode, drive):  # pragma: no cover (compiled; tests/envs/test_tasks.py)
    """The mode a mode task credits for an interval: ``mode`` if the plate drove it, else STATIC.

    Below the vibration map's onset (``drive = a(Gamma) = 0``, Gamma <= 1 for the presets)
    nothing drives the walker: it coasts to rest on its inertia for seconds (``M_e = 4 t0`` =
    2 s) and the classifier, a Schmitt trigger, keeps the label of the motion it had. A parked
    walker neither translates nor spins, so the built-in mode tasks reward, and the evaluation
    counts (:func:`credited_modes`), a mode only over intervals with ``drive > 0``.
    """
    return mode if drive > 0.0 else _STATIC


@njit(cache=True, inline="always")
def motion_of_mode(mode):  # pragma: no cover (compiled; tests/envs/test_tasks.py)
    """The motion a classified ``mode`` does: 0 translating, 1 spinning, -1 neither.

    Spinning is either rotation sense (ROTATION_CW or ROTATION_CCW): the one rule of every
    task that commands "translate" or "spin" (the walker's motion task, swarm_v0's mode task,
    CiliaSwarm-v0's spinning fraction, the agents' meters), compiled and, as
    :data:`MOTION_OF_MODE`, for NumPy.
    """
    if mode == _TRANSLATION:
        return 0
    if mode in (_CW, _CCW):
        return 1
    return -1


@njit(cache=True, inline="always")
def in_commanded_motion(mode, target):  # pragma: no cover (compiled; tests/envs/test_tasks.py)
    """Whether ``mode`` does the commanded motion ``target`` (:func:`motion_of_mode`'s index)."""
    return motion_of_mode(mode) == target


#: :func:`motion_of_mode` of each :class:`~cilia_envs.analysis.modes.Mode` value, a lookup
#: table (``MOTION_OF_MODE[modes]``) from the same rule's Python function.
MOTION_OF_MODE = np.array([motion_of_mode.py_func(int(m)) for m in Mode], dtype=np.int64)


def credited_modes(modes: NDArray[Any], driven: NDArray[Any]) -> NDArray[np.int64]:
    """:func:`credited_mode` elementwise, from ``info["mode"]`` and ``info["driven"]``."""
    return np.where(np.asarray(driven, dtype=bool), np.asarray(modes), _STATIC).astype(np.int64)


#: Modes a :class:`~cilia_envs.envs.tasks.ModeSwitchTask` can command, in its one-hot order.
COMMANDABLE_MODES = (Mode.TRANSLATION, Mode.ROTATION_CW, Mode.ROTATION_CCW)
_FIRST_COMMANDABLE = int(COMMANDABLE_MODES[0])
# COMMANDABLE_MODES are consecutive Mode values: index k is Mode k + first (no array lookup in
# compiled code, where a global array's indexing costs more than the whole rest of a step)
assert tuple(Mode(_FIRST_COMMANDABLE + k) for k in range(3)) == COMMANDABLE_MODES


#: The parameters a task's compiled rules read, by name: one record (``params[0].reach``); a
#: task sets the fields its rules read (:func:`task_params`), the others stay 0.
TASK_PARAMS = np.dtype(
    [
        ("code", np.int64),  # the rule (Task.code)
        ("charged", np.bool_),  # the env subtracts the Gamma and nudge costs
        ("reach", np.float64),  # shuttle: |position| / x_max that counts as at the end
        ("arrival_bonus", np.float64),  # shuttle: reward of a completed dwell
        ("dwell_s", np.float64),  # shuttle: time to stay at the end (s)
        ("x_max", np.float64),  # shuttle: the half track (scene units)
        ("control_dt", np.float64),  # shuttle, modes: control interval (s)
        ("missing_cap_s", np.float64),  # modes: cap of the observed missing clock (s)
    ]
)


def task_params(**values: float) -> np.ndarray:
    """One :data:`TASK_PARAMS` record with the given fields (``code`` at least; others 0).

    An unknown field is a ``TypeError`` naming the known ones.
    """
    unknown = sorted(set(values) - set(TASK_PARAMS.names))
    if unknown or "code" not in values:
        raise TypeError(f"task_params takes code and {TASK_PARAMS.names[1:]}, got {sorted(values)}")
    params = np.zeros(1, dtype=TASK_PARAMS)
    for name, value in values.items():
        params[name] = value
    return params


@njit(cache=True, inline="always")
def shuttle_interval(params, state, b, x, dx, mode, time_s, active):  # pragma: no cover
    """:func:`task_interval` of the shuttle task (``code == SHUTTLE_TASK``)."""
    p = params[0]
    x_max, control_dt = p.x_max, p.control_dt
    target = state[b, 0]
    reward = target * dx / x_max
    if not active:
        return 0.0, False
    there = target * x >= p.reach * x_max
    state[b, 1] = state[b, 1] + control_dt if there else 0.0
    # An interval spent there counts in full, so a dwell of k intervals needs k of them.
    if there and state[b, 1] >= p.dwell_s - 1e-9 * control_dt:
        reward += p.arrival_bonus
        state[b, 0] = -target
        state[b, 1] = 0.0
    return reward, False


@njit(cache=True, inline="always")
def modes_interval(params, state, b, x, dx, mode, time_s, active):  # pragma: no cover
    """:func:`task_interval` of the handed mode-switching task (``MODES_TASK``)."""
    if not active:
        return 0.0, False
    commanded = _FIRST_COMMANDABLE + int(state[b, 0])
    return (1.0 if mode == commanded else 0.0), time_s >= state[b, 1]


@njit(cache=True, inline="always")
def motion_interval(params, state, b, x, dx, mode, time_s, active):  # pragma: no cover
    """:func:`task_interval` of the motion-switching task (``MOTION_TASK``)."""
    if not active:
        return 0.0, False
    hit = motion_of_mode(mode) == int(state[b, 0])
    state[b, 2] = 0.0 if hit else state[b, 2] + params[0].control_dt
    return (1.0 if hit else 0.0), time_s >= state[b, 1]


@njit(cache=True, inline="always")
def arena_motion_interval(params, state, b, x, dx, mode, time_s, active):  # pragma: no cover
    """The swarm's rule per walker of arena ``b``: 1 in its arena's commanded motion, never due.

    ``state[b].target`` is the arena's command, an index into swarm_v0's ``TARGET_MODES``
    (0 translation, 1 rotation in either sense, :func:`motion_of_mode`); the swarm's finish
    pools the values of an arena's walkers into its credited fraction
    (:func:`~cilia_envs.envs.walker_interval.swarm_finish_function`).
    """
    return (1.0 if in_commanded_motion(mode, state[b].target) else 0.0), False


@njit(cache=True, inline="always")
def no_interval(params, state, b, x, dx, mode, time_s, active):  # pragma: no cover
    """:func:`task_interval` of no task and of a task stepped in Python: 0, never due."""
    return 0.0, False


@njit(cache=True, inline="always")
def task_interval(params, state, b, x, dx, mode, time_s, active):  # pragma: no cover (compiled)
    """Reward of sub-env ``b`` for the interval just simulated; updates ``state[b]`` in place.

    ``params`` is :meth:`~cilia_envs.envs.tasks.Task.kernel_params`, a :data:`TASK_PARAMS`
    record.
    Returns ``(reward, due)``; ``due`` asks Python for
    :meth:`~cilia_envs.envs.tasks.Task.on_due` (a random draw). One function per rule
    (:data:`TASK_KERNELS` names them by code, for code compiled for one task):

    * shuttle (``reach, arrival_bonus, dwell_s, x_max, control_dt``; state ``[s, dwelt_s]``):
      ``s dx / x_max``, plus the bonus and ``s -> -s`` once ``s x >= reach x_max`` has held
      for ``dwell_s``;
    * modes_handed (no fields; state ``[command, next_change_s]``): 1 in the commanded mode;
      due once ``time_s >= next_change_s``;
    * modes (``control_dt, missing_cap_s``; state ``[motion, next_change_s, missing_s]``): 1
      while translating (``motion = 0``) or rotating in either
      sense (``motion = 1``), as commanded, and ``missing_s`` back to 0, else ``missing_s``
      grows by ``control_dt``; due likewise.
    """
    code = params[0].code
    if code == SHUTTLE_TASK:
        return shuttle_interval(params, state, b, x, dx, mode, time_s, active)
    if code == MODES_TASK:
        return modes_interval(params, state, b, x, dx, mode, time_s, active)
    if code == MOTION_TASK:
        return motion_interval(params, state, b, x, dx, mode, time_s, active)
    return no_interval(params, state, b, x, dx, mode, time_s, active)


@njit(cache=True, inline="always")
def shuttle_observation(params, state, b, k):  # pragma: no cover (compiled)
    """:func:`task_observation` of the shuttle task: ``s``."""
    return state[b, 0]


@njit(cache=True, inline="always")
def modes_observation(params, state, b, k):  # pragma: no cover (compiled)
    """:func:`task_observation` of the handed mode-switching task: the one-hot command."""
    return 1.0 if k == int(state[b, 0]) else 0.0


@njit(cache=True, inline="always")
def motion_observation(params, state, b, k):  # pragma: no cover (compiled)
    """:func:`task_observation` of the motion task: the one-hot command, then the capped miss."""
    if k == 2:
        cap = params[0].missing_cap_s
        return min(state[b, 2], cap) / cap
    return 1.0 if k == int(state[b, 0]) else 0.0


@njit(cache=True, inline="always")
def no_observation(params, state, b, k):  # pragma: no cover (compiled)
    """:func:`task_observation` of no task (it has no entries): 0."""
    return 0.0


@njit(cache=True, inline="always")
def task_observation(params, state, b, k):  # pragma: no cover (compiled)
    """Entry ``k`` of sub-env ``b``'s task inputs.

    Shuttle: ``s``; modes_handed: the one-hot command; modes: the one-hot command, then
    ``min(missing_s, missing_cap_s) / missing_cap_s``.
    """
    code = params[0].code
    if code == SHUTTLE_TASK:
        return shuttle_observation(params, state, b, k)
    if code == MOTION_TASK:
        return motion_observation(params, state, b, k)
    if code == MODES_TASK:
        return modes_observation(params, state, b, k)
    return no_observation(params, state, b, k)


@njit(cache=True, inline="always")
def command_info(params, state, b):  # pragma: no cover (compiled)
    """:func:`task_info_value` of the shuttle and motion tasks: ``state[b, 0]`` (s, Motion)."""
    return state[b, 0]


@njit(cache=True, inline="always")
def modes_info(params, state, b):  # pragma: no cover (compiled)
    """:func:`task_info_value` of the handed mode-switching task: the commanded Mode."""
    return float(_FIRST_COMMANDABLE + int(state[b, 0]))


@njit(cache=True, inline="always")
def no_info(params, state, b):  # pragma: no cover (compiled)
    """:func:`task_info_value` of no task: 0."""
    return 0.0


@njit(cache=True, inline="always")
def task_info_value(params, state, b):  # pragma: no cover (compiled)
    """Sub-env ``b``'s :attr:`~cilia_envs.envs.tasks.Task.info_key` entry.

    Shuttle: ``s``; modes_handed: the commanded :class:`Mode`; modes: the commanded
    :class:`~cilia_envs.envs.motions.Motion`.
    """
    code = params[0].code
    if code in (SHUTTLE_TASK, MOTION_TASK):
        return command_info(params, state, b)
    if code == MODES_TASK:
        return modes_info(params, state, b)
    return no_info(params, state, b)


class TaskKernels(NamedTuple):
    """The compiled rules of one task code, for code compiled for that task only.

    ``name`` is the task's ``task=`` spelling; the others are what :func:`task_interval`,
    :func:`task_observation` and :func:`task_info_value` call for the code (same arguments and
    results).
    """

    name: str
    interval: Any
    observation: Any
    info: Any


#: :class:`TaskKernels` by :attr:`~cilia_envs.envs.tasks.Task.code` (``PYTHON_TASK`` and
#: ``NO_TASK``: the zero rules).
TASK_KERNELS = {
    PYTHON_TASK: TaskKernels("python", no_interval, no_observation, no_info),
    NO_TASK: TaskKernels("none", no_interval, no_observation, no_info),
    SHUTTLE_TASK: TaskKernels("shuttle", shuttle_interval, shuttle_observation, command_info),
    MODES_TASK: TaskKernels("modes_handed", modes_interval, modes_observation, modes_info),
    MOTION_TASK: TaskKernels("modes", motion_interval, motion_observation, command_info),
}


def task_kernels(task_code: int) -> TaskKernels:
    """The compiled rules of ``task_code`` (:data:`TASK_KERNELS`); ``ValueError`` if unknown."""
    try:
        return TASK_KERNELS[task_code]
    except (KeyError, TypeError):
        raise ValueError(
            f"task_code must be one of {sorted(TASK_KERNELS)}, got {task_code!r}"
        ) from None


@njit(cache=True)
def task_interval_batch(
    params, state, x, dx, modes, time_s, active, reward, due
):  # pragma: no cover
    """:func:`task_interval` of every sub-env: ``reward[b], due[b]`` for each row ``b``."""
    for b in range(state.shape[0]):
        reward[b], due[b] = task_interval(
            params, state, b, x[b], dx[b], modes[b], time_s[b], active[b]
        )


@njit(cache=True)
def task_observation_batch(params, state, out):  # pragma: no cover (compiled)
    """``out[b, k]`` = :func:`task_observation` of every sub-env ``b`` and entry ``k``."""
    for b in range(state.shape[0]):
        for k in range(out.shape[1]):
            out[b, k] = task_observation(params, state, b, k)
