"""The swarm's control interval, compiled: actions -> controls -> engine -> outputs.

One control interval of :class:`~cilia_envs.envs.swarm_core.SwarmCore` (B arenas of W walkers,
walker ``w`` of arena ``b`` in engine row ``r = b W + w``) is three compiled steps, fused into
one call (:func:`swarm_interval`) when the engine runs its serial kernel and the Gamma map is a
:class:`~cilia_envs.physics.vibration.VibrationMap`:

1. :func:`prepare_swarm`: check the ``(B, W, A)`` actions (finite), clip them to [-1, 1], map
   ``a_0`` to ``Gamma_i = gamma_max (a_0 + 1) / 2`` (:mod:`cilia_envs.envs.controls`), average
   it over the arena for a shared plate, map Gamma to the engine's drive ``a`` and noise
   ``a D`` (:func:`~cilia_envs.physics.vibration.power_law`), scale the nudges to the body force
   ``F = force_max (a_1, a_2)`` and torque ``T = torque_max I a_3``, and keep the costs
   ``gamma_cost Gamma / gamma_max`` and ``nudge_cost mean(a_nudge^2)`` and the pose;
2. the engine's 2D kernel (:mod:`cilia_envs.physics.kernels`), bound to the core's arrays by
   :meth:`~cilia_envs.physics.active_solid.ActiveSolid.bound_args`;
3. :func:`finish_swarm`: a diverged walker freezes its arena (its status spreads to the
   arena's other rows, as :meth:`~cilia_envs.physics.active_solid.ActiveSolid.advance` does),
   the healthy clocks advance, then per walker the position (kept where diverged), the mean
   velocity ``(y_end - y_start) / span`` (0 where diverged), the contact flag, the step count,
   the trail (:mod:`cilia_envs.envs.trails`' layout), the mode (the walker envs' scores
   :func:`~cilia_envs.analysis.modes.motion_scores` into the statistics' Schmitt trigger,
   :func:`~cilia_envs.analysis.modes.next_mode_2d`), the arena's fraction of walkers credited
   in the commanded mode and the cooperative reward (that fraction minus the walker's own
   costs). A walker's mode is credited only over an interval its plate drove (``a(Gamma) >
   0``: :func:`~cilia_envs.envs.task_rules.credited_mode`, the walker envs' rule, not a copy);
   below the map's onset the walker coasts and the classifier keeps its old label.

:func:`~cilia_envs.envs.swarm_observation.observe_swarm` writes the float32 observations from
these outputs (the core calls it when an env asks, after a step or a reset), except the mode
block of ``observe_mode``, which the core writes from its
:class:`~cilia_envs.envs.mode_observation.ModeObserver`.

The arithmetic is NumPy's, operation for operation (the shared plate's mean is NumPy's pairwise
sum, :func:`~cilia_envs.envs.pairwise_sum.numpy_sum`; the k nearest walkers are a stable
sort's), so the outputs are the same bits as the NumPy post-processing this replaced (the
recorded scenarios of ``tests/envs`` replay bit for bit, and
``tests/envs/test_swarm_interval.py`` compares it with a NumPy step).
"""

from __future__ import annotations

import functools
import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from cilia_envs.analysis.modes import motion_scores, next_mode_2d
from cilia_envs.envs import controls
from cilia_envs.envs.pairwise_sum import numpy_sum
from cilia_envs.envs.task_rules import credited_mode, motion_of_mode
from cilia_envs.physics.kernels import compiled_kernel
from cilia_envs.physics.specialise import named_copy
from cilia_envs.physics.status import HELD
from cilia_envs.physics.vibration import power_law

_gamma_of_action = njit(cache=True, inline="always")(controls.gamma_of_action)
_gamma_cost = njit(cache=True, inline="always")(controls.gamma_cost)
_nudge_cost = njit(cache=True, inline="always")(controls.nudge_cost)

#: Fields of the ``consts`` record of the compiled calls (one row of this dtype, made by
#: :func:`cilia_envs.envs.walker_interval.make_constants`).
CONSTANTS = np.dtype(
    [
        ("gamma_max", np.float64),  # Gamma at action 1
        ("force_max", np.float64),  # nudge force at action 1 (gamma V_ref)
        ("torque_scale", np.float64),  # nudge torque at action 1: torque_max I
        ("gamma_cost", np.float64),  # reward cost of Gamma = gamma_max, per interval
        ("nudge_cost", np.float64),  # reward cost of a mean squared nudge action of 1
        ("n_nudges", np.int64),  # nudge entries of an action (0 or 3)
        ("shared_plate", np.bool_),  # one Gamma per arena: the mean of its walkers' requests
        ("use_table", np.bool_),  # the map is a VibrationMap: drive and noise computed here
        ("span", np.float64),  # model time of one interval, n_substeps dt (t0)
        ("rotation_rate", np.float64),  # the design's vortex rotation rate omega_v
        ("score_floor", np.float64),  # smallest reference speed of the mode scores (V_ref)
        ("enter", np.float64),  # mode classifier's enter threshold
        ("leave", np.float64),  # mode classifier's leave threshold
        ("radius", np.float64),  # arena (ring) radius R: positions are observed / R (l0)
        ("rewarded", np.bool_),  # the "mode" task: rewards are computed (else 0)
        ("n_mode_obs", np.int64),  # entries of the mode block (written by the core) before them
        ("n_task_obs", np.int64),  # one-hot entries of the commanded mode in the observation
        ("neighbors", np.int64),  # nearest walkers each observation lists
    ]
)


@njit(cache=True, inline="always")
def in_target_mode(mode, target):  # pragma: no cover (compiled)
    """Whether ``mode`` is the commanded one: target 0 translation, 1 rotation (either sense)."""
    return motion_of_mode(mode) == target


@njit(cache=True, inline="always")
def credited_in_target(mode, drive, target):  # pragma: no cover (compiled)
    """Whether the mode credited at ``drive`` (:func:`credited_mode`) is the commanded one."""
    return in_target_mode(credited_mode(mode, drive), target)


@njit(cache=True)
def in_target_rows(modes, drive, target, out):  # pragma: no cover (compiled)
    """``out[b, w]``: walker ``w`` of arena ``b`` is credited in its arena's commanded mode.

    ``modes``, ``drive`` and ``out`` are ``(B, W)``, ``target`` ``(B,)``; the rule of the
    reward (:func:`credited_in_target`).
    """
    for b in range(modes.shape[0]):
        for w in range(modes.shape[1]):
            out[b, w] = credited_in_target(modes[b, w], drive[b, w], target[b])


@njit(cache=True)
def prepare_swarm(  # noqa: D417 (numba kernel: the arguments are described in groups)
    consts,
    map_params,
    y,
    before,
    gamma,
    costs,
    drive,
    noise,
    force,
    torque,
    status,
    actions,
    active,
):  # pragma: no cover (compiled; tests/envs/test_swarm_interval.py checks it against NumPy)
    """Controls of one interval (step 1 of the module docstring); returns -1 or a bad index.

    Args:
        actions: ``(B, W, A)`` float64 actions as given; the flat index of the first
            non-finite entry is returned and nothing is written.
        consts: one row of :data:`CONSTANTS`; map_params: the map's
            :meth:`~cilia_envs.physics.vibration.VibrationMap.kernel_params` (read when
            ``use_table``).
        y: ``(B W, S)`` engine state; before: ``(B W, 3)`` receives its pose columns.
        gamma: ``(B, W)`` Gamma per walker; costs: ``(B, W, 2)`` Gamma and nudge costs.
        drive, noise, force, torque: the kernel's ``(B W, 1)``, ``(B W,)``, ``(B W, 2)``,
            ``(B W,)`` controls (drive and noise written only when ``use_table``).
        status: ``(B W,)`` the engine's; active: ``(B,)`` bool, the arenas that step. The
            walkers of another arena are held (``status`` :data:`~cilia_envs.physics.status.HELD`
            where 0: the kernel skips the arena, :func:`finish_swarm` puts 0 back).
    """
    B, W, A = actions.shape
    for b in range(B):
        for w in range(W):
            for j in range(A):
                if not math.isfinite(actions[b, w, j]):
                    return (b * W + w) * A + j
    c = consts[0]
    for b in range(B):
        if not active[b]:
            for w in range(W):
                if status[b * W + w] == 0:
                    status[b * W + w] = HELD
            continue
        for w in range(W):
            a0 = min(max(actions[b, w, 0], -1.0), 1.0)
            gamma[b, w] = _gamma_of_action(a0, c.gamma_max)
        if c.shared_plate:
            mean = numpy_sum(gamma[b], 0, W) / W
            for w in range(W):
                gamma[b, w] = mean
        for w in range(W):
            r = b * W + w
            g = gamma[b, w]
            if c.use_table:
                a, d = power_law(g, map_params)
                drive[r, 0] = a
                noise[r] = a * d
            costs[b, w, 0] = _gamma_cost(g, c.gamma_max, c.gamma_cost)
            costs[b, w, 1] = 0.0
            if c.n_nudges:
                squares = 0.0
                for j in range(c.n_nudges):
                    aj = min(max(actions[b, w, 1 + j], -1.0), 1.0)
                    squares += aj * aj
                    if j < 2:
                        force[r, j] = c.force_max * aj
                    else:
                        torque[r] = c.torque_scale * aj
                costs[b, w, 1] = _nudge_cost(squares, c.n_nudges, c.nudge_cost)
            for j in range(3):
                before[r, j] = y[r, j]
    return -1


@njit(cache=True)
def finish_swarm(  # noqa: D417 (numba kernel: the arguments are described in groups)
    y,
    status,
    time,
    records,
    before,
    consts,
    drive,
    costs,
    position,
    velocity,
    modes,
    contact,
    diverged,
    steps,
    target,
    trail,
    reward,
    target_fraction,
    active,
):  # pragma: no cover (compiled; tests/envs/test_swarm_interval.py checks it against NumPy)
    """Outputs after the engine's interval (step 3 of the module docstring).

    Args:
        y, status, time, records: the engine state and its one end-of-interval record
            ``(B W, 1, 7)`` (column 6: contact).
        before: ``(B W, 3)`` pose at the start; consts: :data:`CONSTANTS`.
        drive: ``(B W, 1)`` the interval's drive (the mode scores' reference speed).
        costs: ``(B, W, 2)`` from :func:`prepare_swarm`.
        position, velocity, modes, contact, diverged, steps: updated, ``(B, W, 2)``,
            ``(B, W, 3)``, ``(B, W)`` int8, ``(B, W)`` bool, ``(B,)`` bool, ``(B,)`` int64.
        target: ``(B,)`` commanded mode index; trail: ``(B, W, L, 2)``.
        reward: ``(B, W)``; target_fraction: ``(B,)`` the arena's fraction of walkers
            credited in the commanded mode (:func:`credited_in_target`), the reward's shared
            term (written for every task).
        active: ``(B,)`` bool, the arenas that stepped; a held one (see :func:`prepare_swarm`)
            gets its status back and 0 rewards, and nothing else of it changes.
    """
    B, W = position.shape[0], position.shape[1]
    c = consts[0]
    span = c.span
    scores = np.zeros(3)
    length = trail.shape[2]
    for b in range(B):
        if not active[b]:
            for w in range(W):
                if status[b * W + w] == HELD:
                    status[b * W + w] = 0
                reward[b, w] = 0.0
            continue
        worst = 0
        for w in range(W):
            worst = max(worst, status[b * W + w])
        diverged[b] = worst != 0
        steps[b] += 1
        slot = steps[b] % length if length else 0
        hits = 0
        for w in range(W):
            r = b * W + w
            status[r] = worst
            frozen = worst != 0
            if not frozen:
                time[r] += span
                position[b, w, 0] = y[r, 0]
                position[b, w, 1] = y[r, 1]
            for j in range(3):
                change = 0.0 if frozen else y[r, j] - before[r, j]
                velocity[b, w, j] = change / span
            contact[b, w] = records[r, 0, 6] > 0.5 and not frozen
            if length:
                trail[b, w, slot, 0] = position[b, w, 0]
                trail[b, w, slot, 1] = position[b, w, 1]
            speed_score, omega_score = motion_scores(
                velocity[b, w, 0],
                velocity[b, w, 1],
                velocity[b, w, 2],
                drive[r, 0],
                c.rotation_rate,
                c.score_floor,
            )
            modes[b, w] = next_mode_2d(
                modes[b, w], speed_score, omega_score, c.enter, c.leave, scores
            )
            hits += 1 if credited_in_target(modes[b, w], drive[r, 0], target[b]) else 0
        shared = hits / W
        target_fraction[b] = shared
        for w in range(W):
            if c.rewarded:
                reward[b, w] = shared - costs[b, w, 0] - costs[b, w, 1]
            else:
                reward[b, w] = 0.0


def _swarm_interval(
    consts,
    map_params,
    before,
    gamma,
    costs,
    time,
    position,
    velocity,
    modes,
    contact,
    diverged,
    steps,
    target,
    trail,
    reward,
    target_fraction,
    y,
    rng,
    status,
    n_walkers,
    design,
    inertia,
    tau_n,
    noise,
    drive,
    force,
    torque,
    ring,
    pair,
    flags,
    escape_radius,
    dt,
    n_steps,
    record_every,
    records,
    actions,
    active,
):  # pragma: no cover (compiled; equal to the three-call path, see the tests)
    """:func:`prepare_swarm`, the serial 2D kernel and :func:`finish_swarm` in one call.

    The arguments: the core's arrays, the engine kernel's own (the fields of
    ``kernels.Advance2DArgs``, in order, as ``ActiveSolid.bound_args`` builds them), then the
    arenas that step and the actions. Returns :func:`prepare_swarm`'s bad index (nothing is
    advanced when >= 0) or -1.
    """
    bad = prepare_swarm(
        consts,
        map_params,
        y,
        before,
        gamma,
        costs,
        drive,
        noise,
        force,
        torque,
        status,
        actions,
        active,
    )
    if bad >= 0:
        return bad
    KERNEL(
        y,
        rng,
        status,
        n_walkers,
        design,
        inertia,
        tau_n,
        noise,
        drive,
        force,
        torque,
        ring,
        pair,
        flags,
        escape_radius,
        dt,
        n_steps,
        record_every,
        records,
    )
    finish_swarm(
        y,
        status,
        time,
        records,
        before,
        consts,
        drive,
        costs,
        position,
        velocity,
        modes,
        contact,
        diverged,
        steps,
        target,
        trail,
        reward,
        target_fraction,
        active,
    )
    return -1


class PrepareArgs(NamedTuple):
    """:func:`prepare_swarm`'s arrays by name: its parameters before ``(actions, active)``.

    The core binds these bundles to its arrays once (``SwarmCore._bind``) and calls
    ``f(*bundles, *call_args)``; a test pins each bundle to its function's parameters.
    """

    consts: np.ndarray
    map_params: NDArray[np.float64]
    y: NDArray[np.float64]
    before: NDArray[np.float64]
    gamma: NDArray[np.float64]
    costs: NDArray[np.float64]
    drive: NDArray[np.float64]
    noise: NDArray[np.float64]
    force: NDArray[np.float64]
    torque: NDArray[np.float64]
    status: NDArray[np.int64]


class Outputs(NamedTuple):
    """The per-walker and per-arena outputs :func:`finish_swarm` writes, in its order."""

    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    modes: NDArray[np.int8]
    contact: NDArray[np.bool_]
    diverged: NDArray[np.bool_]
    steps: NDArray[np.int64]
    target: NDArray[np.int64]
    trail: NDArray[np.float64]
    reward: NDArray[np.float64]
    target_fraction: NDArray[np.float64]


class FinishInputs(NamedTuple):
    """What :func:`finish_swarm` reads before its :class:`Outputs` (then ``active``)."""

    y: NDArray[np.float64]
    status: NDArray[np.int64]
    time: NDArray[np.float64]
    records: NDArray[np.float64]
    before: NDArray[np.float64]
    consts: np.ndarray
    drive: NDArray[np.float64]
    costs: NDArray[np.float64]


class FusedInputs(NamedTuple):
    """What :func:`swarm_interval`'s copy takes first, by name.

    Then :class:`Outputs`, the engine kernel's record (``kernels.Advance2DArgs``) and the
    call's ``(actions, active)``.
    """

    consts: np.ndarray
    map_params: NDArray[np.float64]
    before: NDArray[np.float64]
    gamma: NDArray[np.float64]
    costs: NDArray[np.float64]
    time: NDArray[np.float64]


#: The serial engine kernel :func:`_swarm_interval` runs (each compiled copy sets its scheme's).
KERNEL = None


@functools.cache
def swarm_interval(scheme: str, units: int) -> Any:
    """The one-call interval for an engine stepping ``scheme`` with the design's ``units``.

    A copy of :func:`_swarm_interval` with :data:`KERNEL` fixed to that serial 2D kernel
    (:func:`~cilia_envs.physics.kernels.compiled_kernel`), named after it (its own numba cache
    entries); compiled on first use.
    """
    kernel = compiled_kernel(2, scheme, units, False)
    name = f"swarm_interval_{kernel.py_func.__name__}"
    return njit(cache=True)(named_copy(_swarm_interval, name, KERNEL=kernel))
