"""The controls of one control interval, compiled once for every 2D and 1D walker scene.

Every walker scene, the 1D track, the 2D arena and the swarm's arenas of W walkers, starts its
interval with the same step, :func:`_prepare_controls` (compiled per scene by
:func:`prepare_function`):

1. check the actions (finite); the flat index of the first entry that is not is returned and
   nothing is written;
2. hold the sub-envs that do not step (their healthy engine rows get
   :data:`~cilia_envs.physics.status.HELD`, so the kernel skips them; the finish puts 0 back);
3. clip each action to [-1, 1] and map its first entry to ``Gamma = gamma_max (a_0 + 1) / 2``
   (:mod:`cilia_envs.envs.controls`); on a swarm's shared plate, every walker of the arena gets
   the arena's mean request (NumPy's pairwise sum, :func:`~cilia_envs.envs.pairwise_sum.numpy_sum`,
   so the bits are NumPy's);
4. map Gamma to the engine's drive ``a`` and noise ``a D`` through the row's
   :class:`~cilia_envs.physics.vibration.VibrationMap` table
   (:func:`~cilia_envs.physics.vibration.power_law`), when every map is one (else the core maps
   it in Python);
5. scale the nudges to the body force ``F = force_max (a_1[, a_2])`` (``gamma V_ref``) and the
   torque ``T = torque_max I a_3``, and charge the costs ``gamma_cost Gamma / gamma_max`` and
   ``nudge_cost mean(a_nudge^2)``;
6. keep the pose before the interval (the finish's displacement and velocity).

Rows: a sub-env (``B`` of them) is an arena of ``W`` walkers in engine rows ``b W .. b W + W -
1`` (``W = 1`` for the walker envs). What is written per row goes into its
:func:`~cilia_envs.envs.walker_interval.outputs_dtype` record (``gamma``, ``drive``,
``gamma_cost``, ``nudge_cost``), the engine's control buffers, ``status`` and ``before``.
"""

from __future__ import annotations

import functools
import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from cilia_envs.envs import controls
from cilia_envs.envs.pairwise_sum import numpy_sum
from cilia_envs.physics.specialise import named_copy
from cilia_envs.physics.status import HELD
from cilia_envs.physics.vibration import power_law

#: The scene dimension a compiled copy is for (1 or 2; :func:`prepare_function` sets it).
DIM = 0
#: A copy for the swarm's arenas (``consts`` has ``n_walkers`` and ``shared_plate``); the walker
#: envs' copies have one walker per sub-env, and numba drops the shared plate's branch.
SWARM = False

# the controls' mapping and costs (envs/controls.py), compiled for the per-interval step
_gamma_of_action = njit(cache=True, inline="always")(controls.gamma_of_action)
_gamma_cost = njit(cache=True, inline="always")(controls.gamma_cost)
_nudge_cost = njit(cache=True, inline="always")(controls.nudge_cost)


def _prepare_controls(  # noqa: D417 (numba template: the arguments are described in groups)
    y,
    before,
    per_env,
    consts,
    out,
    kernel_drive,
    kernel_noise,
    kernel_force,
    kernel_torque,
    status,
    actions,
    active,
):  # pragma: no cover (compiled; the envs' tests check it against NumPy)
    """The controls of one interval (the module docstring's steps); -1 or a bad entry's index.

    Args:
        y: ``(R, S)`` engine state of the ``R = B W`` rows.
        before: ``(R, 1)`` (1D) or ``(R, 3)`` (2D): receives ``y``'s pose columns.
        per_env: ``(R, >= 6)`` per-row table; columns 0-5 the row's map
            (:meth:`~cilia_envs.physics.vibration.VibrationMap.kernel_params`).
        consts: one record with ``gamma_max``, ``force_max``, ``torque_scale``,
            ``gamma_cost``, ``nudge_cost``, ``n_nudges``, ``use_table`` (and for a swarm copy
            ``n_walkers``, ``shared_plate``).
        out: ``(R,)`` output records; ``gamma``, ``gamma_cost``, ``nudge_cost`` and (when
            ``use_table``) ``drive`` are written.
        kernel_drive, kernel_noise: the engine's ``(R, 1)`` drive and ``(R,)`` noise, written
            when ``use_table``.
        kernel_force, kernel_torque: ``(R, dim)`` nudge force and ``(R,)`` torque.
        status: ``(R,)`` the engine's status.
        actions: ``(R, k)`` float64 actions as given (``k = 1 + n_nudges``).
        active: ``(B,)`` bool, the sub-envs that step.
    """
    n_rows, k = actions.shape
    for r in range(n_rows):
        for j in range(k):
            if not math.isfinite(actions[r, j]):
                return r * k + j
    c = consts[0]
    dim = DIM
    n_walkers = c.n_walkers if SWARM else 1
    n_nudges = c.n_nudges
    gamma_max = c.gamma_max
    for b in range(active.shape[0]):
        first = b * n_walkers
        if not active[b]:
            for r in range(first, first + n_walkers):
                if status[r] == 0:
                    status[r] = HELD
            continue
        for r in range(first, first + n_walkers):
            out[r].gamma = _gamma_of_action(min(max(actions[r, 0], -1.0), 1.0), gamma_max)
        if SWARM and c.shared_plate:
            mean = numpy_sum(out.gamma, first, n_walkers) / n_walkers
            for r in range(first, first + n_walkers):
                out[r].gamma = mean
        for r in range(first, first + n_walkers):
            g = out[r].gamma
            if c.use_table:
                a, d = power_law(g, per_env[r, 0:6])
                kernel_drive[r, 0] = a
                kernel_noise[r] = a * d
                out[r].drive = a
            out[r].gamma_cost = _gamma_cost(g, gamma_max, c.gamma_cost)
            squares = 0.0
            for j in range(n_nudges):
                aj = min(max(actions[r, 1 + j], -1.0), 1.0)
                squares += aj * aj
                if j < dim:
                    kernel_force[r, j] = c.force_max * aj
                else:
                    kernel_torque[r] = c.torque_scale * aj
            out[r].nudge_cost = _nudge_cost(squares, n_nudges, c.nudge_cost) if n_nudges else 0.0
            for j in range(before.shape[1]):
                before[r, j] = y[r, j]
    return -1


class PrepareArgs(NamedTuple):
    """The prepare's arrays, by name: its parameters in order, before ``(actions, active)``.

    A core binds one to its own arrays and calls ``prepare(*bundle, actions, active)``;
    ``tests/envs/test_interval_controls.py`` pins the fields to the template's parameters, so
    none is passed out of place.
    """

    y: NDArray[np.float64]
    before: NDArray[np.float64]
    per_env: NDArray[np.float64]
    consts: np.ndarray
    out: np.ndarray
    kernel_drive: NDArray[np.float64]
    kernel_noise: NDArray[np.float64]
    kernel_force: NDArray[np.float64]
    kernel_torque: NDArray[np.float64]
    status: NDArray[np.int64]


@functools.cache
def prepare_function(dim: int, swarm: bool = False) -> Any:
    """The compiled prepare of ``dim``-D scenes (``swarm``: arenas of several walkers).

    A copy of :func:`_prepare_controls` with :data:`DIM` and :data:`SWARM` fixed
    (:func:`~cilia_envs.physics.specialise.named_copy`), so a walker env compiles neither the
    other dimension's nor the shared plate's code; compiled on first use and cached on disk.
    """
    if dim not in (1, 2):
        raise ValueError(f"dim must be 1 or 2, got {dim!r}")
    name = f"prepare_interval_{dim}d" + ("_swarm" if swarm else "")
    return njit(cache=True)(named_copy(_prepare_controls, name, DIM=dim, SWARM=bool(swarm)))
