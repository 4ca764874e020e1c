"""The swarm's control interval, compiled: actions -> controls -> engine -> outputs.

One control interval of :class:`~cilia_envs.envs.swarm_core.SwarmCore` (B arenas of W walkers,
walker ``w`` of arena ``b`` in engine row ``r = b W + w``) is three compiled steps, fused into
one call (:func:`swarm_interval`) when the engine runs its serial kernel and the Gamma map is a
:class:`~cilia_envs.physics.vibration.VibrationMap`:

1. the controls, the swarm's copy of the walker scenes' one prepare
   (:func:`~cilia_envs.envs.interval_controls.prepare_function`): check the ``(B W, A)``
   actions (finite), clip them to [-1, 1], ``Gamma_i = gamma_max (a_0 + 1) / 2``, averaged over
   the arena for a shared plate, the map's drive ``a`` and noise ``a D``, the nudges
   ``F = force_max (a_1, a_2)`` and ``T = torque_max I a_3``, the costs and the pose;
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
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from cilia_envs.analysis.modes import motion_scores, next_mode_2d
from cilia_envs.envs.interval_controls import prepare_function
from cilia_envs.envs.task_rules import credited_mode, motion_of_mode
from cilia_envs.physics.kernels import compiled_kernel
from cilia_envs.physics.specialise import named_copy
from cilia_envs.physics.status import HELD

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
        ("n_walkers", np.int64),  # walkers W of an arena: engine rows b W .. b W + W - 1
        ("shared_plate", np.bool_),  # one Gamma per arena: the mean of its walkers' requests
        ("use_table", np.bool_),  # the map is a VibrationMap: drive and noise computed here
        ("span", np.float64),  # model time of one interval, n_substeps dt (t0)
        ("control_dt", np.float64),  # control interval (s)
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
def finish_swarm(  # noqa: D417 (numba kernel: the arguments are described in groups)
    y,
    status,
    time,
    records,
    before,
    consts,
    modes,
    target,
    trail,
    target_fraction,
    out,
    active,
):  # pragma: no cover (compiled; tests/envs/test_swarm_interval.py checks it against NumPy)
    """Outputs after the engine's interval (step 3 of the module docstring).

    Args:
        y, status, time, records: the engine state and its one end-of-interval record
            ``(B W, 1, 7)`` (column 6: contact).
        before: ``(B W, 3)`` pose at the start; consts: :data:`CONSTANTS`.
        modes: ``(B, W)`` int8, updated; target: ``(B,)`` commanded mode index; trail:
            ``(B, W, L, 2)``.
        target_fraction: ``(B,)`` the arena's fraction of walkers credited in the commanded
            mode (:func:`credited_in_target`), the reward's shared term (written for every
            task).
        out: ``(B W,)`` :func:`~cilia_envs.envs.walker_interval.outputs_dtype` records of
            the rows: the prepare's ``gamma``, ``drive`` and costs are read; ``position``
            (kept where diverged), ``displacement``, ``velocity``, ``wall_contact``,
            ``diverged`` and ``steps`` (the arena's, on each of its rows), ``time_s`` and
            ``reward`` are written.
        active: ``(B,)`` bool, the arenas that stepped; a held one (see the prepare) gets its
            status back and 0 rewards, and nothing else of it changes.
    """
    B, W = modes.shape[0], modes.shape[1]
    c = consts[0]
    span = c.span
    scores = np.zeros(3)
    length = trail.shape[2]
    for b in range(B):
        first = b * W
        if not active[b]:
            for r in range(first, first + W):
                if status[r] == HELD:
                    status[r] = 0
                out[r].reward = 0.0
            continue
        worst = 0
        for r in range(first, first + W):
            worst = max(worst, status[r])
        frozen = worst != 0
        steps = out[first].steps + 1
        slot = steps % length if length else 0
        hits = 0
        for w in range(W):
            r = first + w
            status[r] = worst
            o = out[r]
            o.diverged = frozen
            o.steps = steps
            o.time_s = steps * c.control_dt
            if not frozen:
                time[r] += span
                o.position[0] = y[r, 0]
                o.position[1] = y[r, 1]
            for j in range(3):
                change = 0.0 if frozen else y[r, j] - before[r, j]
                if j < 2:
                    o.displacement[j] = change
                o.velocity[j] = change / span
            o.wall_contact = records[r, 0, 6] > 0.5 and not frozen
            if length:
                trail[b, w, slot, 0] = o.position[0]
                trail[b, w, slot, 1] = o.position[1]
            speed_score, omega_score = motion_scores(
                o.velocity[0], o.velocity[1], o.velocity[2], o.drive, c.rotation_rate, c.score_floor
            )
            modes[b, w] = next_mode_2d(
                modes[b, w], speed_score, omega_score, c.enter, c.leave, scores
            )
            hits += 1 if credited_in_target(modes[b, w], o.drive, target[b]) else 0
        shared = hits / W
        target_fraction[b] = shared
        for r in range(first, first + W):
            if c.rewarded:
                out[r].reward = shared - out[r].gamma_cost - out[r].nudge_cost
            else:
                out[r].reward = 0.0


def _swarm_interval(
    consts,
    per_env,
    before,
    time,
    modes,
    target,
    trail,
    target_fraction,
    out,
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
    """The prepare, the serial 2D kernel and :func:`finish_swarm` in one call.

    The arguments: :class:`FusedInputs`, :class:`Outputs`, the engine kernel's own (the fields
    of ``kernels.Advance2DArgs``, in order, as ``ActiveSolid.bound_args`` builds them), then
    the ``(B W, A)`` actions and the arenas that step. Returns the prepare's bad index
    (nothing is advanced when >= 0) or -1.
    """
    bad = PREPARE(
        y, before, per_env, consts, out, drive, noise, force, torque, status, actions, active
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
        y, status, time, records, before, consts, modes, target, trail, target_fraction, out, active
    )
    return -1


class Outputs(NamedTuple):
    """What :func:`finish_swarm` writes, in its order: the modes, the arenas' and the rows'.

    ``out`` holds the ``(B W,)`` rows' records (the walker envs' record,
    :func:`~cilia_envs.envs.walker_interval.outputs_dtype`); the core shows its fields as
    ``(B, W, ...)`` views.
    """

    modes: NDArray[np.int8]
    target: NDArray[np.int64]
    trail: NDArray[np.float64]
    target_fraction: NDArray[np.float64]
    out: np.ndarray


class FinishInputs(NamedTuple):
    """What :func:`finish_swarm` reads before its :class:`Outputs` (then ``active``)."""

    y: NDArray[np.float64]
    status: NDArray[np.int64]
    time: NDArray[np.float64]
    records: NDArray[np.float64]
    before: NDArray[np.float64]
    consts: np.ndarray


class FusedInputs(NamedTuple):
    """What :func:`swarm_interval`'s copy takes first, by name.

    Then :class:`Outputs`, the engine kernel's record (``kernels.Advance2DArgs``) and the
    call's ``(actions, active)``.
    """

    consts: np.ndarray
    per_env: NDArray[np.float64]
    before: NDArray[np.float64]
    time: NDArray[np.float64]


#: The serial engine kernel :func:`_swarm_interval` runs (each compiled copy sets its scheme's).
KERNEL = None
#: The controls :func:`_swarm_interval` prepares with (the compiled copies set the swarm's prepare).
PREPARE = None


@functools.cache
def swarm_interval(scheme: str, units: int) -> Any:
    """The one-call interval for an engine stepping ``scheme`` with the design's ``units``.

    A copy of :func:`_swarm_interval` with :data:`KERNEL` fixed to that serial 2D kernel
    (:func:`~cilia_envs.physics.kernels.compiled_kernel`) and :data:`PREPARE` to the swarm's
    prepare, named after the kernel (its own numba cache entries); compiled on first use.
    """
    kernel = compiled_kernel(2, scheme, units, False)
    name = f"swarm_interval_{kernel.py_func.__name__}"
    prepare = prepare_function(2, swarm=True)
    return njit(cache=True)(named_copy(_swarm_interval, name, KERNEL=kernel, PREPARE=prepare))
