"""The construction-time check of the arena contacts: the bound, and the largest values allowed.

:func:`default_physics_dt` is the walker envs' step when ``physics_dt`` is not given: the
fewest steps per control interval within :data:`ENV_PHYSICS_DT` and the contact limit.
:func:`check_contact_stability` is what every walker core and the swarm's run after building
their engine (through :meth:`ControlLimits.check`): if the step breaks the contact limit of
:meth:`~cilia_envs.physics.active_solid.ActiveSolid.contact_step_limit` at the largest speed the
actions can sustain, the env is rejected with the bound, the largest ``physics_dt`` allowed at
this ``gamma_max`` and the largest ``gamma_max`` allowed at this ``physics_dt``, instead of
diverging mid-episode (``docs/envs/``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cilia_envs.envs.arena import velocity_bounds
from cilia_envs.physics.active_solid import ActiveSolid
from cilia_envs.physics.designs import Design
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


@dataclass(frozen=True)
class ControlLimits:
    """The largest controls a walker core's actions apply, and what they bound and check.

    One per core (the walker cores' and the swarm's, :meth:`of`): the step-stability and
    contact checks of the engine at construction (:meth:`check`), the observed velocity
    bounds (:meth:`velocity_bounds`) and the check of a NumPy map's controls during a run
    (:meth:`checked_map_controls`) all read it.

    Attributes:
        maps: the Gamma map of each engine row group (a sub-env's, or the swarm's one map).
        gamma_max: the largest Gamma.
        max_drive: the largest drive ``a(gamma_max)`` over the maps (``V_ref``).
        max_force: the largest nudge force ``|F| = force_max sqrt(dim)`` (0 without nudges).
        max_torque: ``torque_max`` with nudges, else 0 (per ``I``).
    """

    maps: tuple[GammaMap, ...]
    gamma_max: float
    max_drive: float
    max_force: float
    max_torque: float

    @classmethod
    def of(cls, maps: Sequence[GammaMap], config: Any, dim: int) -> ControlLimits:
        """The limits of ``maps`` under a walker or swarm ``config`` in a ``dim``-D scene.

        ``config`` is read for ``gamma_max``, ``nudges``, ``force_max`` and ``torque_max``.
        """
        gamma_max = config.gamma_max
        max_drive = max(float(np.max(m.controls(gamma_max)[0])) for m in maps)
        nudges = bool(config.nudges)
        return cls(
            maps=tuple(maps),
            gamma_max=gamma_max,
            max_drive=max_drive,
            max_force=config.force_max * math.sqrt(dim) if nudges else 0.0,
            max_torque=config.torque_max if nudges else 0.0,
        )

    def speed_at(self, gamma: float) -> list[float]:
        """The largest speed (``V0``, drive plus nudge) each map sustains at ``gamma``."""
        return [float(np.max(m.controls(gamma)[0])) + self.max_force for m in self.maps]

    def velocity_bounds(self, design: Design) -> tuple[float, float]:
        """The observed speed and rotation-rate bounds (:func:`~.arena.velocity_bounds`)."""
        return velocity_bounds(self.max_drive, self.max_force, self.max_torque, design)

    def check(self, solid: ActiveSolid, time_unit_s: float) -> None:
        """Raise ``ValueError`` if ``solid``'s step is unstable at the largest controls.

        The bound kernels check nothing per call, so this is the construction's check: the
        step-stability bound at ``max_drive + max_force``
        (:meth:`~cilia_envs.physics.active_solid.ActiveSolid.check_stability`), then the
        contact limit at every Gamma up to ``gamma_max`` (:func:`check_contact_stability`).
        """
        solid.check_stability(self.max_drive + self.max_force)
        check_contact_stability(solid, time_unit_s, self.gamma_max, self.speed_at)

    def checked_map_controls(
        self, gamma_map: GammaMap, gamma: NDArray[np.float64], solid: ActiveSolid
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """A map's ``(drive, noise)`` at ``gamma``, checked as the engine checks its controls.

        For maps that are not a :class:`~cilia_envs.physics.vibration.VibrationMap` (whose
        controls the compiled steps compute and the construction bounds): ``ValueError``
        unless both are finite and ``>= 0``; a drive beyond :attr:`max_drive` (what the
        construction checked) is checked against the step's stability bound
        (:meth:`~cilia_envs.physics.active_solid.ActiveSolid.check_stability`) with the nudge
        force :attr:`max_force`.
        """
        drive, noise = (np.asarray(c, dtype=np.float64) for c in gamma_map.controls(gamma))
        if not (np.all(np.isfinite(drive)) and np.all(drive >= 0) and np.all(noise >= 0)):
            raise ValueError(
                f"the vibration map {gamma_map!r} gave drive {drive} and noise {noise} at "
                f"Gamma {gamma}; both must be finite and >= 0"
            )
        if np.max(drive) > self.max_drive:
            solid.check_stability(float(np.max(drive)) + self.max_force)
        return drive, noise
