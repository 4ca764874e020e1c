"""The single-cilium env's control interval, compiled: action -> Gamma -> chain -> outputs.

Three compiled calls do for B cilia what :class:`~cilia_envs.envs.cilium_core.CiliumCore` documents
for a step: :func:`cilium_prepare` (step 1), the chain's kernel (step 2) and the outputs
(steps 3-6, ``_cilium_finish``, compiled per task by :func:`cilium_functions`):

1. ``Gamma = gamma_max (a + 1) / 2`` from the clipped action (:mod:`cilia_envs.envs.controls`)
   and the plate amplitude ``A = Gamma g / (2 pi f)^2``;
2. the chain's semi-implicit kernel (:func:`cilia_envs.physics.cilium.kernels.advance`) for
   ``control_dt / physics_dt`` steps, the top body recorded every ``wall_stride`` steps; a chain
   that diverges is put back to its state before the interval and flagged;
3. the top body's position, displacement and mean velocity over the interval, wall contact
   (any recorded ``|x|`` beyond the half track), the step clock;
4. the mode: the window of the last ``MODE_WINDOW_S`` positions gives the mean speed, the 1D
   rule of :func:`~cilia_envs.analysis.modes.next_mode_1d` (the statistics' Schmitt trigger, a
   resting cilium near a wall of a shaken plate is TRAPPED) turns it into a mode;
5. the rendered trail, a compiled task's reward (its rule in
   :data:`~cilia_envs.envs.task_rules.TASK_KERNELS`;
   a task written in NumPy is applied by the core after the call) minus the Gamma cost;
6. the float32 observation (``_observe_rows``, also what a reset shows).

The arrays are the core's own, updated in place, so these calls are all the env costs beyond
the chain. They stay three calls: linking the chain kernel into one call costs more cold-start
compilation than the two extra calls cost per step (``docs/benchmarks.md``).
"""

from __future__ import annotations

import functools
import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from cilia_envs.analysis.modes import MODE_ENTER, MODE_LEAVE, next_mode_1d
from cilia_envs.envs import controls
from cilia_envs.envs.entries import clip_entry
from cilia_envs.envs.task_rules import PYTHON_TASK, task_interval, task_kernels, task_observation
from cilia_envs.physics.specialise import named_copy
from cilia_envs.physics.status import HELD

# one call site each: inlined, no compiled entry points of their own
_gamma_of_action = njit(cache=True, inline="always")(controls.gamma_of_action)
_gamma_cost = njit(cache=True, inline="always")(controls.gamma_cost)

#: Fields of the ``consts`` record of the compiled interval (one row of this dtype).
CONSTANTS = np.dtype(
    [
        ("gamma_max", np.float64),  # Gamma at action 1
        ("gamma_cost", np.float64),  # reward cost of Gamma = gamma_max, per interval
        ("g", np.float64),  # gravity (m/s^2), for A = Gamma g / (2 pi f)^2
        ("omega_squared", np.float64),  # (2 pi f)^2 (1/s^2)
        ("two_pi_f", np.float64),  # 2 pi f (rad/s), the observed plate phase
        ("control_dt", np.float64),  # control interval (s)
        ("position_limit", np.float64),  # half track (m)
        ("wall_zone", np.float64),  # a resting top body this close to a wall is TRAPPED (m)
        ("walls", np.bool_),  # the track has walls
        ("mode_speed", np.float64),  # reference speed of the mode scores (m/s)
        ("speed_scale", np.float64),  # observed velocities in units of this (m/s)
        ("z0", np.float64),  # plate height at rest (m)
        ("length", np.float64),  # cilium length L (m)
    ]
)


@njit(cache=True)
def cilium_prepare(
    consts, X, V, t, saved_X, saved_V, saved_t, gamma, amplitude, status, actions, active
):  # pragma: no cover (compiled; the env's tests check it against a NumPy step)
    """Steps 1 of the module docstring; returns the flat index of a non-finite action, or -1.

    Nothing is changed when an action is not finite. Otherwise ``gamma`` and ``amplitude``
    (``(B,)``) are set from the clipped actions (``(B, 1)`` float64), the state ``X, V, t`` is
    saved into ``saved_X, saved_V, saved_t`` (to undo a divergence) and ``status`` is cleared,
    for the ``active`` rows (``(B,)`` bool); the others are held (``status`` is
    :data:`~cilia_envs.physics.status.HELD`: the chain kernel skips them, the finish puts 0
    back, nothing of theirs changes). ``consts`` is one row of :data:`CONSTANTS`. The chain
    kernel runs next, then :func:`cilium_functions`' ``finish``.
    """
    n_sys = X.shape[0]
    for b in range(n_sys):
        if not math.isfinite(actions[b, 0]):
            return b * actions.shape[1]
    c = consts[0]
    for b in range(n_sys):
        if not active[b]:
            status[b] = HELD
            continue
        a = min(max(actions[b, 0], -1.0), 1.0)
        gamma[b] = _gamma_of_action(a, c.gamma_max)
        amplitude[b] = gamma[b] * c.g / c.omega_squared
        for i in range(X.shape[1]):
            for k in range(2):
                saved_X[b, i, k] = X[b, i, k]
                saved_V[b, i, k] = V[b, i, k]
        saved_t[b] = t[b]
        status[b] = 0
    return -1


def _cilium_finish(  # noqa: D417 (numba kernel: the arguments are described in groups)
    consts,
    X,
    V,
    t,
    records,
    status,
    saved_X,
    saved_V,
    saved_t,
    position,
    displacement,
    velocity,
    gamma,
    steps,
    time_s,
    modes,
    wall_contact,
    diverged,
    window,
    trail,
    task_params,
    task_state,
    obs_params,
    reward,
    due,
    obs,
    bounds,
    all_rows,
    active,
):  # pragma: no cover (compiled; the env's tests check it against a NumPy step)
    """Steps 3-6 of the module docstring, after the chain kernel; returns ``n_due``.

    ``n_due`` is the number of sub-envs whose task asks for
    :meth:`~cilia_envs.envs.tasks.Task.on_due`.

    Args:
        consts: one row of :data:`CONSTANTS`.
        X, V, t: the chains' state after the kernel; ``records`` its ``(B, n_steps // stride,
            4)`` top-body records, ``status`` its ``(B,)`` int64 divergence codes.
        saved_X, saved_V, saved_t: the state before the interval (to undo a divergence).
        position, displacement: ``(B, 1)``; velocity, gamma, time_s: ``(B,)``;
            steps: ``(B,)`` int64; modes: ``(B,)`` int8; wall_contact, diverged: ``(B,)`` bool.
        window: ``(B, W + 1)`` last positions, oldest first (the mode's window).
        trail: ``(B, L, 1)`` rendered trail (:mod:`cilia_envs.envs.trails`), L may be 0.
        task_params, task_state: the task's :meth:`~cilia_envs.envs.tasks.Task.kernel_params`
            and state; ``task_params[0].code == PYTHON_TASK`` leaves reward and due to the core;
            ``obs_params`` its :meth:`~cilia_envs.envs.tasks.Task.observation_params`.
        active: ``(B,)`` bool, the sub-envs that stepped; the others were held (status
            ``HELD``, put back to 0 here; nothing else of theirs changes, reward 0, not due).
        reward: ``(B,)`` output rewards; due: ``(B,)`` bool, the task asks for ``on_due``.
        obs, bounds: ``(B, n_obs)`` float32 observations and their ``(2, n_obs)`` bounds.
        all_rows: ``np.arange(B)`` (the core's: made here it would compile NumPy's arange).
    """
    n_sys = X.shape[0]
    c = consts[0]
    compiled_task = task_params[0].code != PYTHON_TASK
    charged = task_params[0].charged
    scores = np.empty(1)  # scratch of the mode trigger, written before read
    n_due = 0
    last = window.shape[1] - 1
    for b in range(n_sys):
        if not active[b]:
            status[b] = 0
            reward[b] = 0.0
            due[b] = False
            continue
        diverged[b] = status[b] != 0
        if diverged[b]:
            for i in range(X.shape[1]):
                for k in range(2):
                    X[b, i, k] = saved_X[b, i, k]
                    V[b, i, k] = saved_V[b, i, k]
            t[b] = saved_t[b]
        x = X[b, 1, 0]
        displacement[b, 0] = x - position[b, 0]
        position[b, 0] = x
        velocity[b] = displacement[b, 0] / c.control_dt
        beyond = 0.0
        for r in range(records.shape[1]):
            beyond = max(beyond, abs(records[b, r, 0]))
        hit = beyond > c.position_limit or abs(x) > c.position_limit
        wall_contact[b] = c.walls and not diverged[b] and hit
        steps[b] += 1
        time_s[b] = steps[b] * c.control_dt
        for j in range(last):
            window[b, j] = window[b, j + 1]
        window[b, last] = x
        lag = min(steps[b], last)
        speed = abs(window[b, last] - window[b, last - lag]) / (lag * c.control_dt)
        near_wall = abs(x) >= c.position_limit - c.wall_zone
        modes[b] = next_mode_1d(
            modes[b],
            speed / c.mode_speed,
            near_wall,
            gamma[b] > 0.0,
            MODE_ENTER,
            MODE_LEAVE,
            scores,
        )
        if trail.shape[1] > 0:
            trail[b, steps[b] % trail.shape[1], 0] = x
        r, d = 0.0, False
        if compiled_task:
            r, d = task_interval(
                task_params, task_state, b, x, displacement[b, 0], modes[b], time_s[b], active[b]
            )
            if charged:
                r = r - _gamma_cost(gamma[b], c.gamma_max, c.gamma_cost)
        reward[b] = r
        due[b] = d
        n_due += 1 if d else 0
    _observe_rows(
        consts, X, V, t, position, velocity, obs_params, task_state, obs, bounds, all_rows
    )
    return n_due


def _observe_rows(
    consts, X, V, t, position, velocity, obs_params, task_state, obs, bounds, rows
):  # pragma: no cover (compiled)
    """The observation of ``rows`` (see the env's Observation Space), clipped, as float32.

    ``x / (L_track / 2)``, ``(z - z0) / L``, mean ``V_x`` and the top body's ``v_x, v_z`` over
    ``SPEED_SCALE``, ``cos`` and ``sin`` of the plate phase ``2 pi f t``, then a compiled
    task's entries (a NumPy task's are the core's).
    """
    c = consts[0]
    compiled_task = obs_params[0].code != PYTHON_TASK
    for b in rows:
        phase = c.two_pi_f * t[b]
        pose = (
            position[b, 0] / c.position_limit,
            (X[b, 1, 1] - c.z0) / c.length,
            velocity[b] / c.speed_scale,
            V[b, 1, 0] / c.speed_scale,
            V[b, 1, 1] / c.speed_scale,
            math.cos(phase),
            math.sin(phase),
        )
        for j in range(7):
            obs[b, j] = clip_entry(pose[j], bounds, j)
        if compiled_task:
            for k in range(obs.shape[1] - 7):
                value = task_observation(obs_params, task_state, b, k)
                obs[b, 7 + k] = clip_entry(value, bounds, 7 + k)


class PrepareArgs(NamedTuple):
    """:func:`cilium_prepare`'s arrays by name: its parameters before ``(actions, active)``.

    The core binds one to its arrays (``CiliumCore._bind``); a test pins the fields to the
    parameters, which keep the chain's names (``X``, ``V``: positions, velocities).
    """

    consts: np.ndarray
    X: NDArray[np.float64]
    V: NDArray[np.float64]
    t: NDArray[np.float64]
    saved_X: NDArray[np.float64]  # noqa: N815 (the template's parameter)
    saved_V: NDArray[np.float64]  # noqa: N815 (the template's parameter)
    saved_t: NDArray[np.float64]
    gamma: NDArray[np.float64]
    amplitude: NDArray[np.float64]
    status: NDArray[np.int64]


class ChainArgs(NamedTuple):
    """The chain kernel's arguments (:func:`cilia_envs.physics.cilium.kernels.advance`), by name."""

    X: NDArray[np.float64]
    V: NDArray[np.float64]
    t: NDArray[np.float64]
    amp: NDArray[np.float64]
    c: Any
    dt: float
    n_steps: int
    stride: int
    rec_top: NDArray[np.float64]
    rec_chain: NDArray[np.float64]
    status: NDArray[np.int64]
    steps_done: NDArray[np.int64]


class FinishArgs(NamedTuple):
    """The finish's arrays (``_cilium_finish``), by name, before the call's ``active``."""

    consts: np.ndarray
    X: NDArray[np.float64]
    V: NDArray[np.float64]
    t: NDArray[np.float64]
    records: NDArray[np.float64]
    status: NDArray[np.int64]
    saved_X: NDArray[np.float64]  # noqa: N815 (the template's parameter)
    saved_V: NDArray[np.float64]  # noqa: N815 (the template's parameter)
    saved_t: NDArray[np.float64]
    position: NDArray[np.float64]
    displacement: NDArray[np.float64]
    velocity: NDArray[np.float64]
    gamma: NDArray[np.float64]
    steps: NDArray[np.int64]
    time_s: NDArray[np.float64]
    modes: NDArray[np.int8]
    wall_contact: NDArray[np.bool_]
    diverged: NDArray[np.bool_]
    window: NDArray[np.float64]
    trail: NDArray[np.float64]
    task_params: np.ndarray
    task_state: NDArray[np.float64]
    obs_params: np.ndarray
    reward: NDArray[np.float64]
    due: NDArray[np.bool_]
    obs: NDArray[np.float32]
    bounds: NDArray[np.float32]
    all_rows: NDArray[np.intp]


class ObserveArgs(NamedTuple):
    """The observation's arrays (``_observe_rows``), by name, before the call's ``rows``."""

    consts: np.ndarray
    X: NDArray[np.float64]
    V: NDArray[np.float64]
    t: NDArray[np.float64]
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    obs_params: np.ndarray
    task_state: NDArray[np.float64]
    obs: NDArray[np.float32]
    bounds: NDArray[np.float32]


@functools.cache
def cilium_functions(task_code: int) -> tuple[Any, Any]:
    """``(finish, observe)``: the compiled ``_cilium_finish`` and ``_observe_rows`` of a task.

    Copies of the templates with the task's rules fixed
    (:data:`~cilia_envs.envs.task_rules.TASK_KERNELS`,
    :func:`~cilia_envs.physics.specialise.named_copy`), so numba compiles that task's rules
    only; compiled on first use, cached on disk.
    """
    rules = task_kernels(task_code)
    task = {"task_interval": rules.interval, "task_observation": rules.observation}
    observe = njit(cache=True)(
        named_copy(_observe_rows, f"cilium_observe_rows_{rules.name}", **task)
    )
    finish = njit(cache=True)(
        named_copy(_cilium_finish, f"cilium_finish_{rules.name}", _observe_rows=observe, **task)
    )
    return finish, observe
