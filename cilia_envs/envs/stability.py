"""The construction-time check of the arena contacts: the bound, and the largest values allowed.

:func:`default_physics_dt` is the walker envs' step when ``physics_dt`` is not given: the
fewest steps per control interval within :data:`ENV_PHYSICS_DT` and the contact limit.
:func:`check_contact_stability` is what :class:`~cilia_envs.envs.walker_core.WalkerCore` runs after
building its engine: if the step breaks the contact limit of
:meth:`~cilia_envs.physics.active_solid.ActiveSolid.contact_step_limit` at the largest speed the
actions can sustain, the env is rejected with the bound, the largest ``physics_dt`` allowed at
this ``gamma_max`` and the largest ``gamma_max`` allowed at this ``physics_dt``, instead of
diverging mid-episode (``docs/envs/``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from cilia_envs.physics.active_solid import ActiveSolid
from cilia_envs.physics.schemes import round_down
from cilia_envs.physics.vibration import GammaMap

#: The walker envs' largest default engine step (s): Heun at 10 ms (``dt = 0.02 t0``) counts the
#: arena's switching rates -4.0 ± 7.4 % (D = 0.3) and -2.7 ± 3.4 % (D = 0.4) off the converged
#: ones (``docs/accuracy.md``, "Arena, switching rates converged"; its cost against the SI's
#: Euler-Maruyama at 5 ms: ``docs/benchmarks.md``).
ENV_PHYSICS_DT = 0.01


def default_physics_dt(
    solid: ActiveSolid,
    time_unit_s: float,
    control_dt: float,
    gamma_max: float,
    speed_at: Callable[[float], Sequence[float]],
) -> float:
    """``control_dt / k`` (s) for the fewest whole ``k`` within ``ENV_PHYSICS_DT`` and the limit.

    The limit is :meth:`~cilia_envs.physics.active_solid.ActiveSolid.contact_step_limit` at
    ``speed_at(gamma_max)`` for ``solid``'s scheme (it does not depend on ``solid.dt``): 10 ms
    on the track and in the arena without nudges, ``0.1 / 13`` s in the arena with the
    default nudges at ``gamma_max`` 6 (the impact at ``V0`` plus the nudge force).

    Args:
        solid: an engine of the env's design, scheme, momenta and boundary (any ``dt``).
        time_unit_s: seconds per model time unit.
        control_dt: the control interval (s).
        gamma_max: the env's largest Gamma.
        speed_at: as for :func:`check_contact_stability`.
    """
    limit_s = min(ENV_PHYSICS_DT, solid.contact_step_limit(speed_at(gamma_max))[0] * time_unit_s)
    return control_dt / math.ceil(control_dt / limit_s * (1.0 - 1e-12))


def check_contact_stability(
    solid: ActiveSolid,
    time_unit_s: float,
    gamma_max: float,
    speed_at: Callable[[float], Sequence[float]],
) -> None:
    """Raise ``ValueError`` if ``solid.dt`` breaks the contact limit at ``speed_at(gamma_max)``.

    Args:
        solid: the engine (its ``dt`` in model time units, its arena and momenta).
        time_unit_s: seconds per model time unit (``physics_dt = dt * time_unit_s``).
        gamma_max: the env's largest Gamma.
        speed_at: largest speed (``V0``) the controls sustain at a Gamma, one per row of the
            engine (per sub-env's map), increasing in Gamma.
    """
    limit, what = solid.contact_step_limit(speed_at(gamma_max))
    if solid.dt <= limit:
        return
    lo, hi = 0.0, gamma_max  # largest Gamma whose limit still admits dt, by bisection
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if solid.contact_step_limit(speed_at(mid))[0] >= solid.dt else (lo, mid)
    largest_dt = round_down(limit * time_unit_s)
    gamma_hint = (
        f"gamma_max <= {round_down(lo):g} at this physics_dt"
        if lo > 0
        else "no gamma_max at this physics_dt (the nudges alone exceed it)"
    )
    raise ValueError(
        f"physics_dt = {solid.dt * time_unit_s:g} s with gamma_max = {gamma_max:g} would "
        f"diverge: {what} needs dt <= {limit:.4g} model time units; allowed: physics_dt <= "
        f"{largest_dt:g} s at this gamma_max, or {gamma_hint}"
    )


def checked_map_controls(
    gamma_map: GammaMap,
    gamma: NDArray[np.float64],
    solid: ActiveSolid,
    checked_drive: float,
    max_force: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A map's ``(drive, noise)`` at ``gamma``, checked as the engine checks its controls.

    For maps that are not a :class:`~cilia_envs.physics.vibration.VibrationMap` (whose
    controls the compiled steps compute and the construction bounds): ``ValueError`` unless
    both are finite and ``>= 0``; a drive beyond ``checked_drive`` (what the constructor
    checked) is checked against the step's stability bound
    (:meth:`~cilia_envs.physics.active_solid.ActiveSolid.check_stability`) with the nudge
    force ``max_force``.
    """
    drive, noise = (np.asarray(c, dtype=np.float64) for c in gamma_map.controls(gamma))
    if not (np.all(np.isfinite(drive)) and np.all(drive >= 0) and np.all(noise >= 0)):
        raise ValueError(
            f"the vibration map {gamma_map!r} gave drive {drive} and noise {noise} at Gamma "
            f"{gamma}; both must be finite and >= 0"
        )
    if np.max(drive) > checked_drive:
        solid.check_stability(float(np.max(drive)) + max_force)
    return drive, noise
