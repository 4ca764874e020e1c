"""The walker envs' per-interval work, compiled: action -> controls, engine state -> outputs.

One control interval of :class:`~cilia_envs.envs.walker_core.WalkerCore` is three compiled calls:

1. the controls, :func:`~cilia_envs.envs.interval_controls.prepare_function`'s copy (check
   and clip the actions, Gamma, the map's drive and noise, nudges, costs, the pose before the
   interval), the one prepare every walker scene and the swarm share;
2. the engine's kernel, bound once to the state and control arrays
   (:meth:`~cilia_envs.physics.active_solid.ActiveSolid.bound_kernel`);
3. ``_finish_interval``: pose, displacement and velocity over the interval, divergence, wall
   contact, the locomotion mode (the statistics' Schmitt trigger,
   :func:`~cilia_envs.analysis.modes.next_mode_2d` / ``next_mode_1d``), the trail, the task's
   reward (:data:`~cilia_envs.envs.task_rules.TASK_KERNELS`) on the credited mode (the mode while
   driven, :func:`~cilia_envs.envs.task_rules.credited_mode`) and the float32 observation
   (``_observe_rows``), clipped.

The last is a template (with ``_observe_rows``): :func:`interval_functions` compiles, per
scene dimension and task, a copy of it with the dimension (:data:`DIM`) and the
task's rules fixed (:func:`~cilia_envs.physics.specialise.named_copy`), so a scene compiles only
the code it runs. The three stay separate calls for every batch size: fusing them saves less
per step than its compilation costs a cold start (``docs/benchmarks.md``).

What a sub-env's interval produces is one record per sub-env (:func:`outputs_dtype`:
``position``, ``gamma``, ``reward``...; the compiled code writes ``out[b].gamma``), which the
core shows as named views (``core.gamma``). A map
that is not a :class:`VibrationMap` or a task written in NumPy is applied by the core in Python
around these calls (slower, same results).
"""

from __future__ import annotations

import functools
import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from cilia_envs.analysis.modes import motion_scores, next_mode_1d, next_mode_2d
from cilia_envs.envs.entries import clip_entry, nan_to_num_value
from cilia_envs.envs.interval_controls import prepare_function
from cilia_envs.envs.task_rules import (
    PYTHON_TASK,
    arena_motion_interval,
    credited_mode,
    task_info_value,
    task_interval,
    task_kernels,
    task_observation,
)
from cilia_envs.physics.specialise import named_copy
from cilia_envs.physics.status import HELD

#: The core's constants for the compiled calls, by name: ``consts`` is a NumPy structured array
#: of one row of this dtype (numba reads ``consts[0].enter`` as fast as a float array's entry,
#: where a named tuple argument would be typed again on every call).
CONSTANTS = np.dtype(
    [
        ("gamma_max", np.float64),  # Gamma at action 1
        ("force_max", np.float64),  # nudge force at action 1 (gamma V_ref)
        ("torque_scale", np.float64),  # nudge torque at action 1: torque_max I
        ("gamma_cost", np.float64),  # reward cost of Gamma = gamma_max, per interval
        ("nudge_cost", np.float64),  # reward cost of a mean squared nudge action of 1
        ("n_nudges", np.int64),  # nudge components of an action (0, 1 or 3)
        ("use_table", np.bool_),  # every map is a VibrationMap: the controls are computed here
        ("span", np.float64),  # model time of one interval, n_substeps dt (t0)
        ("n_task_obs", np.int64),  # observation entries of a compiled task
        ("control_dt", np.float64),  # control interval (s)
        ("score_floor", np.float64),  # smallest reference speed of the mode scores (V_ref)
        ("enter", np.float64),  # mode classifier's enter threshold
        ("leave", np.float64),  # mode classifier's leave threshold
        ("position_scale", np.float64),  # obs[0] (and obs[1]) = position / this (l0)
        ("near_wall", np.float64),  # |X| from which a resting 1D walker is TRAPPED (l0)
        ("dim", np.int64),  # scene dimension, 1 or 2
    ]
)


def make_constants(dtype: np.dtype = CONSTANTS, /, **values: float) -> np.ndarray:
    """``consts`` for compiled calls: one row of ``dtype`` (:data:`CONSTANTS` by default).

    Every field of ``dtype`` must be given, by name; a missing or unknown one is a
    ``TypeError`` naming it. The swarm's interval has its own record
    (:data:`cilia_envs.envs.swarm_interval.CONSTANTS`).
    """
    missing = sorted(set(dtype.names) - set(values))
    unknown = sorted(set(values) - set(dtype.names))
    if missing or unknown:
        raise TypeError(
            f"constants need exactly {dtype.names}; missing {missing}, unknown {unknown}"
        )
    consts = np.zeros(1, dtype=dtype)
    for name, value in values.items():
        consts[name] = value
    return consts


#: Columns of ``per_env`` (one row per sub-env): the map's kernel_params, then the vortex rate.
MAP_PARAMS, ROTATION_RATE = slice(0, 6), 6
N_PER_ENV = 7


#: The scalar fields of a sub-env's :func:`outputs` record, after its vectors.
OUTPUT_SCALARS = (
    ("gamma", np.float64),  # Gamma of the interval
    ("drive", np.float64),  # engine drive a(Gamma) (V_ref)
    ("time_s", np.float64),  # episode time (s)
    ("steps", np.int64),  # control steps since the reset
    ("wall_contact", np.bool_),  # a wall force acted at the end of the interval
    ("diverged", np.bool_),  # the engine flagged a numerical divergence
    ("gamma_cost", np.float64),  # the interval's Gamma cost
    ("nudge_cost", np.float64),  # the interval's nudge cost
    ("reward", np.float64),  # the interval's reward
    ("due", np.bool_),  # the task asks for a random draw (Task.on_due)
    ("task_info", np.float64),  # what the task shows in info
)


def outputs_dtype(dim: int) -> np.dtype:
    """The record of what one interval leaves per sub-env of a ``dim``-D scene, by name.

    ``position`` and its ``displacement`` over the interval (``dim`` each, l0), the mean
    ``velocity`` (``V_x`` in 1D; ``V_x, V_y, omega`` in 2D, per ``t0``), then
    :data:`OUTPUT_SCALARS`. The compiled calls read and write ``out[b].gamma``,
    ``out[b].position[j]``...; the core shows each field as a ``(B, ...)`` view.
    """
    vectors = [("position", np.float64, (dim,)), ("displacement", np.float64, (dim,))]
    vectors.append(("velocity", np.float64, (1 if dim == 1 else 3,)))
    return np.dtype([*vectors, *OUTPUT_SCALARS])


def outputs(n_envs: int, dim: int) -> np.ndarray:
    """Zeroed ``(n_envs,)`` records of :func:`outputs_dtype`."""
    return np.zeros(n_envs, dtype=outputs_dtype(dim))


#: The scene dimension the templates below are compiled for: each compiled copy
#: (:func:`interval_functions`) sets it, 1 or 2, and numba drops the other dimension's branches.
DIM = 0
#: The swarm's copy (:func:`swarm_finish_function`): arenas of ``consts[0].n_walkers`` walkers
#: whose rewards are pooled; the walker envs' copies have one walker per sub-env, and numba
#: drops the swarm's branches from them.
SWARM = False
# The imported task_interval, task_observation and task_info_value are the templates'
# placeholders: every compiled copy replaces them with its task's rules (interval_functions).


def _finish_interval(
    y,
    status,
    time,
    records,
    before,
    modes,
    per_env,
    consts,
    obs,
    bounds,
    trail,
    task_params,
    task_state,
    terminated,
    all_rows,
    out,
    active,
):  # pragma: no cover (compiled; the envs' tests check it against NumPy)
    """Outputs, mode, trail, task reward and observation after the engine's interval.

    Rows as the prepare's: sub-env ``b`` is the arena of engine rows ``b W .. b W + W - 1``
    (``W = 1`` but in the swarm's copy, :data:`SWARM`). Per row: the position (kept where
    diverged), displacement and mean velocity over the interval (0 where diverged),
    divergence, wall contact, step count and episode time, the mode (the statistics' Schmitt
    trigger on the scores of :func:`~cilia_envs.analysis.modes.motion_scores`), the trail and
    the task's rule (:func:`~cilia_envs.envs.task_rules.task_interval`) on the credited mode,
    less the costs for a ``charged`` task. In the swarm's copy a diverged walker freezes its
    arena (its status spreads to the arena's rows, as
    :meth:`~cilia_envs.physics.active_solid.ActiveSolid.advance` does) and the rule's values
    are pooled: every walker of the arena is paid their mean, the arena's credited fraction
    (``task_state[b].fraction``), less its own costs (nothing for a task not ``charged``).

    Returns the number of sub-envs whose task asks for :meth:`~cilia_envs.envs.tasks.Task.on_due`
    (marked in ``due``); ``terminated`` (bool) is set where a system diverged (the compiled
    tasks never end an episode). A sub-env not ``active`` was held (see the prepare): its
    status goes back from ``HELD`` to 0 and nothing else of it changes (reward 0, not due).
    ``obs`` gets the pose entries and, for a compiled task, the task's (``_observe_rows``; the
    swarm observes on demand, its copy writes nothing here); entries past those (the cilia)
    are the core's. ``all_rows`` is ``np.arange(B)``, the core's (made here, it would compile
    NumPy's ``arange`` on a cold start). ``out``: the :func:`outputs_dtype` records.
    """
    c = consts[0]
    dim = DIM
    nv = 1 if dim == 1 else 3
    n_walkers = c.n_walkers if SWARM else 1
    span = c.span
    charged = task_params[0].charged
    scores = np.empty(3 if dim == 2 else 1)  # scratch of the mode trigger, written before read
    length = trail.shape[1]
    n_due = 0
    for b in range(active.shape[0]):
        first = b * n_walkers
        if not active[b]:
            for r in range(first, first + n_walkers):
                if status[r] == HELD:
                    status[r] = 0
                out[r].reward = 0.0
                out[r].due = False
            terminated[b] = False
            continue
        worst = status[first]
        if SWARM:
            worst = 0
            for r in range(first, first + n_walkers):
                worst = max(worst, status[r])
        frozen = worst != 0
        pooled = 0.0
        for r in range(first, first + n_walkers):
            o = out[r]
            if SWARM:
                status[r] = worst
            if not frozen:
                time[r] += span
            for j in range(nv):
                change = 0.0 if frozen else y[r, j] - before[r, j]
                if j < dim:
                    if not frozen:
                        o.position[j] = y[r, j]
                    o.displacement[j] = change
                o.velocity[j] = change / span
            o.diverged = frozen
            contact = records[r, 0, records.shape[2] - 1] > 0.5
            o.wall_contact = contact and not frozen
            o.steps += 1
            o.time_s = o.steps * c.control_dt
            a = o.drive
            if dim == 2:
                speed_score, omega_score = motion_scores(
                    o.velocity[0],
                    o.velocity[1],
                    o.velocity[2],
                    a,
                    per_env[r, ROTATION_RATE],
                    c.score_floor,
                )
                modes[r] = next_mode_2d(
                    modes[r], speed_score, omega_score, c.enter, c.leave, scores
                )
            else:
                speed_score = o.velocity[0] / max(a, c.score_floor)
                near_wall = abs(o.position[0]) >= c.near_wall
                modes[r] = next_mode_1d(
                    modes[r], speed_score, near_wall, a > 0.0, c.enter, c.leave, scores
                )
            if length > 0:
                slot = o.steps % length
                for j in range(dim):
                    trail[r, slot, j] = o.position[j]
            value, is_due = task_interval(
                task_params,
                task_state,
                b,
                o.position[0],
                o.displacement[0],
                credited_mode(modes[r], a),
                o.time_s,
                active[b],
            )
            if SWARM:
                pooled += value
                continue
            if charged:
                value = value - o.gamma_cost - o.nudge_cost
            o.reward = value
            o.due = is_due
            n_due += 1 if is_due else 0
        terminated[b] = frozen
        if SWARM:
            shared = pooled / n_walkers
            task_state[b].fraction = shared
            for r in range(first, first + n_walkers):
                o = out[r]
                o.reward = shared - o.gamma_cost - o.nudge_cost if charged else 0.0
    _observe_rows(y, consts, obs, bounds, task_params, task_state, out, all_rows)
    return n_due


def _observe_rows(
    y, consts, obs, bounds, task_params, task_state, out, rows
):  # pragma: no cover (compiled; the envs' tests check it against NumPy)
    """Pose entries and, for a compiled task, the task's inputs of the observation of ``rows``.

    2D: ``(x, y) / R``, ``cos phi``, ``sin phi``, ``V_x, V_y, omega``; 1D: ``x / (L / 2)``,
    ``V_x``; every entry through :func:`~cilia_envs.envs.entries.clip_entry`. Also
    ``task_info`` (what the task shows in ``info``). One call for all rows: a helper called
    per sub-env with these arrays cost six times the work itself (reference counting).
    """
    c = consts[0]
    dim = DIM
    scale = c.position_scale
    n_pose = 7 if dim == 2 else 2
    compiled_task = task_params[0].code != PYTHON_TASK
    n_entries = n_pose + (c.n_task_obs if compiled_task else 0)
    for b in rows:
        out[b].task_info = task_info_value(task_params, task_state, b)
        phi = nan_to_num_value(y[b, 2]) if dim == 2 else 0.0
        # one loop, one clip_entry: each inlined call site is typed anew (compile time)
        for j in range(n_entries):
            if j >= n_pose:
                value = task_observation(task_params, task_state, b, j - n_pose)
            elif dim == 1:
                value = out[b].position[0] / scale if j == 0 else out[b].velocity[0]
            elif j < 2:
                value = out[b].position[j] / scale
            elif j == 2:
                value = math.cos(phi)
            elif j == 3:
                value = math.sin(phi)
            else:
                value = out[b].velocity[j - 4]
            obs[b, j] = clip_entry(value, bounds, j)


@njit(cache=True, inline="always")
def _observe_nothing(
    y, consts, obs, bounds, task_params, task_state, out, rows
):  # pragma: no cover (compiled)
    """``_observe_rows`` of the swarm's finish: the swarm observes on demand (``observe_swarm``)."""


class FinishArgs(NamedTuple):
    """The finish's arrays, by name, before ``active``.

    As :class:`~cilia_envs.envs.interval_controls.PrepareArgs`: a core binds one to its own
    arrays; ``tests/envs/test_walker_interval.py`` pins the fields to the template's parameters.
    """

    y: NDArray[np.float64]
    status: NDArray[np.int64]
    time: NDArray[np.float64]
    records: NDArray[np.float64]
    before: NDArray[np.float64]
    modes: NDArray[np.int8]
    per_env: NDArray[np.float64]
    consts: np.ndarray
    obs: NDArray[np.float32]
    bounds: NDArray[np.float32]
    trail: NDArray[np.float64]
    task_params: np.ndarray
    task_state: NDArray[np.float64]
    terminated: NDArray[np.bool_]
    all_rows: NDArray[np.intp]
    out: np.ndarray


class ObserveArgs(NamedTuple):
    """The observation's arrays, by name, before ``rows`` (see :class:`FinishArgs`)."""

    y: NDArray[np.float64]
    consts: np.ndarray
    obs: NDArray[np.float32]
    bounds: NDArray[np.float32]
    task_params: np.ndarray
    task_state: NDArray[np.float64]
    out: np.ndarray


class IntervalFunctions(NamedTuple):
    """The compiled calls of one scene's interval (:func:`interval_functions`).

    Attributes:
        prepare: the controls (:func:`~cilia_envs.envs.interval_controls.prepare_function`).
        finish: the outputs after the kernel (``_finish_interval``).
        observe: the observation of some rows (``_observe_rows``), also after a reset.
    """

    prepare: Any
    finish: Any
    observe: Any


@functools.cache
def interval_functions(dim: int, task_code: int) -> IntervalFunctions:
    """The interval's compiled calls for ``dim``-D scenes with the task ``task_code``.

    Each is a copy of this module's template (:func:`~cilia_envs.physics.specialise.named_copy`)
    with :data:`DIM` and the task's rules (:data:`~cilia_envs.envs.task_rules.TASK_KERNELS`) fixed,
    so numba compiles only the code of that scene (``docs/benchmarks.md``, cold start).
    Compiled on first use and cached on disk like every kernel; one set per process and key.

    Args:
        dim: 1 (the track) or 2 (the arena).
        task_code: a :attr:`~cilia_envs.envs.tasks.Task.code` (``PYTHON_TASK`` for a task
            stepped in Python).
    """
    if dim not in (1, 2):
        raise ValueError(f"dim must be 1 or 2, got {dim!r}")
    rules = task_kernels(task_code)
    scene = f"{dim}d_{rules.name}"
    task = {
        "task_interval": rules.interval,
        "task_observation": rules.observation,
        "task_info_value": rules.info,
    }
    prepare = prepare_function(dim)
    observe = njit(cache=True)(named_copy(_observe_rows, f"observe_rows_{scene}", DIM=dim, **task))
    finish = njit(cache=True)(
        named_copy(
            _finish_interval, f"finish_interval_{scene}", DIM=dim, _observe_rows=observe, **task
        )
    )
    return IntervalFunctions(prepare, finish, observe)


@functools.cache
def swarm_finish_function() -> Any:
    """The swarm's finish: the copy of :func:`_finish_interval` for its 2D arenas of W walkers.

    :data:`SWARM` is set, the task rule is the swarm's
    (:func:`~cilia_envs.envs.task_rules.arena_motion_interval`, pooled per arena) and the
    observation is left to the swarm (it observes on demand). ``consts`` is the swarm's record
    (:data:`cilia_envs.envs.swarm_interval.CONSTANTS`), ``task_state`` its per-arena
    ``(target, fraction)`` records (:data:`cilia_envs.envs.swarm_task.ARENA_STATE`).
    """
    return njit(cache=True)(
        named_copy(
            _finish_interval,
            "finish_interval_2d_swarm",
            DIM=2,
            SWARM=True,
            task_interval=arena_motion_interval,
            _observe_rows=_observe_nothing,
        )
    )
