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
3. the finish, the swarm's copy of the walker envs' one finish
   (:func:`~cilia_envs.envs.walker_interval.swarm_finish_function`): a diverged walker freezes
   its arena (its status spreads to the arena's other rows, as
   :meth:`~cilia_envs.physics.active_solid.ActiveSolid.advance` does), the healthy clocks
   advance, then per walker the position (kept where diverged), the mean velocity
   ``(y_end - y_start) / span`` (0 where diverged), the contact flag, the step count, the trail
   (:mod:`cilia_envs.envs.trails`' layout), the mode (the walker envs' scores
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

from cilia_envs.envs.interval_controls import prepare_function
from cilia_envs.envs.task_rules import credited_mode, in_commanded_motion
from cilia_envs.envs.walker_interval import CONSTANTS as WALKER_CONSTANTS
from cilia_envs.envs.walker_interval import swarm_finish_function
from cilia_envs.physics.kernels import compiled_kernel
from cilia_envs.physics.specialise import named_copy

#: Fields of the ``consts`` record of the compiled calls (one row of this dtype, made by
#: :func:`cilia_envs.envs.walker_interval.make_constants`): the walker envs' record
#: (:data:`cilia_envs.envs.walker_interval.CONSTANTS`; ``position_scale`` is the arena's ring
#: radius R, positions are observed / R) and the swarm's own fields.
CONSTANTS = np.dtype(
    [
        *WALKER_CONSTANTS.descr,
        ("n_walkers", np.int64),  # walkers W of an arena: engine rows b W .. b W + W - 1
        ("shared_plate", np.bool_),  # one Gamma per arena: the mean of its walkers' requests
        ("n_mode_obs", np.int64),  # entries of the mode block (written by the core) before them
        ("neighbors", np.int64),  # nearest walkers each observation lists
    ]
)


@njit(cache=True)
def in_target_rows(modes, drive, target, out):  # pragma: no cover (compiled)
    """``out[b, w]``: walker ``w`` of arena ``b`` is credited in its arena's commanded mode.

    ``modes``, ``drive`` and ``out`` are ``(B, W)``, ``target`` ``(B,)``; the reward's rule
    (:func:`~cilia_envs.envs.task_rules.in_commanded_motion` of the credited mode).
    """
    for b in range(modes.shape[0]):
        for w in range(modes.shape[1]):
            out[b, w] = in_commanded_motion(credited_mode(modes[b, w], drive[b, w]), target[b])


def _swarm_interval(
    time,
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
    """The prepare, the serial 2D kernel and the finish in one call.

    The arguments: :class:`FusedInputs`, the engine kernel's own (the fields of
    ``kernels.Advance2DArgs``, in order, as ``ActiveSolid.bound_args`` builds them), then the
    ``(B W, A)`` actions and the arenas that step. Returns the prepare's bad index (nothing is
    advanced when >= 0) or -1.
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
    FINISH(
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
    )
    return -1


class FusedInputs(NamedTuple):
    """What :func:`swarm_interval`'s copy takes first, by name: the finish's own arrays.

    These are the fields of :class:`~cilia_envs.envs.walker_interval.FinishArgs`, in its
    order, that the kernel does not take; then come the engine kernel's record
    (``kernels.Advance2DArgs``) and the call's ``(actions, active)``.
    """

    time: NDArray[np.float64]
    before: NDArray[np.float64]
    modes: NDArray[np.int8]
    per_env: NDArray[np.float64]
    consts: np.ndarray
    obs: NDArray[np.float32]
    bounds: NDArray[np.float32]
    trail: NDArray[np.float64]
    task_params: np.ndarray
    task_state: np.ndarray
    terminated: NDArray[np.bool_]
    all_rows: NDArray[np.intp]
    out: np.ndarray


#: The serial engine kernel :func:`_swarm_interval` runs (each compiled copy sets its scheme's).
KERNEL = None
#: The controls and the finish :func:`_swarm_interval` runs (the compiled copies set the swarm's).
PREPARE = None
FINISH = None


@functools.cache
def swarm_interval(scheme: str, units: int) -> Any:
    """The one-call interval for an engine stepping ``scheme`` with the design's ``units``.

    A copy of :func:`_swarm_interval` with :data:`KERNEL` fixed to that serial 2D kernel
    (:func:`~cilia_envs.physics.kernels.compiled_kernel`), :data:`PREPARE` and :data:`FINISH`
    to the swarm's prepare and finish, named after the kernel (its own numba cache entries);
    compiled on first use.
    """
    kernel = compiled_kernel(2, scheme, units, False)
    name = f"swarm_interval_{kernel.py_func.__name__}"
    copy = named_copy(
        _swarm_interval,
        name,
        KERNEL=kernel,
        PREPARE=prepare_function(2, swarm=True),
        FINISH=swarm_finish_function(),
    )
    return njit(cache=True)(copy)
