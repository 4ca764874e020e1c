"""The disk arena of every 2D scene: its wall ring and the velocities its controls sustain.

The 2D walker (:class:`~cilia_envs.envs.walker2d.Walker2DCore`), swarm_v0 and CiliaSwarm-v0
(:class:`~cilia_envs.envs.swarm_core.SwarmCore`) are arena cores with the :class:`DiskScene`:
they build their arena and their observation bounds here, so a walker sees the same wall and
the same clipping alone or in a swarm.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.envs.arguments import scene_argument
from cilia_envs.physics.boundaries import DiskArena, si_pinned_count
from cilia_envs.physics.designs import Design
from cilia_envs.rendering import BODY_MARGIN


def disk_arena(arena_radius_cm: float, length_unit_cm: float, design: Design) -> DiskArena:
    """The pinned ring whose wall a walker's body meets at ``arena_radius_cm``.

    A unit stops about ``sigma`` (0.9 ``l0``) from the pinned particles while the body reaches
    ``BODY_MARGIN`` beyond its units, so the ring's radius is
    ``R_cm / l0 + sigma - BODY_MARGIN`` (``l0``), with the SI's spacing of pinned particles
    (:func:`~cilia_envs.physics.boundaries.si_pinned_count`: 200 up to a radius of 30
    ``l0``, more beyond, so that no unit slips between two of them).

    Raises:
        ValueError: the ring is too small for the design, naming ``arena_radius_cm``.
    """
    radius = arena_radius_cm / length_unit_cm + DiskArena().sigma - BODY_MARGIN
    with scene_argument("arena_radius_cm", arena_radius_cm, design):
        arena = DiskArena(radius, n_pinned=si_pinned_count(radius))
        arena.check_fits(design.radius)
    return arena


def velocity_bounds(
    max_drive: float, max_force: float, max_torque: float, design: Design
) -> tuple[float, float]:
    """``(v_b, w_b)``: the bounds an observation clips ``|V|`` and ``|omega|`` at.

    Twice the largest the controls sustain: ``v_b = 2 (a_max + F_max)`` (``V_ref``) and
    ``w_b = 2 (a_max omega_max + T_max)`` (rad per ``t0``), with ``a_max`` the drive at
    ``gamma_max``, ``F_max`` the largest nudge force's norm, ``T_max`` the largest nudge
    torque over the moment of inertia (0 without nudges) and ``omega_max`` the design's
    rotation rate at unit drive.
    """
    return 2.0 * (max_drive + max_force), 2.0 * (max_drive * design.max_rotation_rate + max_torque)


class DiskScene:
    """The disk scene of an arena core (:class:`~cilia_envs.envs.arena_core.ArenaCore`).

    The scene hooks of the 2D walker's and the swarm's cores: the ring of :func:`disk_arena` at
    the config's ``arena_radius_cm`` (in the first map's length unit), positions observed as
    ``(X, Y) / R`` with ``R`` the ring's radius, and the pose entries' bounds. It reads the
    core's ``config``, ``maps``, ``design``, ``boundary`` and velocity bounds.
    """

    #: The config field a scene too small for the design is reported as.
    scene_size: ClassVar[str] = "arena_radius_cm"
    config: Any
    maps: Any
    design: Design
    boundary: DiskArena
    speed_bound: float
    rate_bound: float

    def make_boundary(self) -> DiskArena:
        """The pinned ring of :func:`disk_arena` whose wall the body meets at ``R_cm``."""
        return disk_arena(self.config.arena_radius_cm, self.maps[0].length_unit_cm, self.design)

    @property
    def position_limit(self) -> float:
        """The ring's radius: positions are normalised by it (l0)."""
        return self.boundary.radius

    @property
    def position_scale(self) -> float:
        """``obs[0:2] = (x, y) / R`` (the ring's radius, l0)."""
        return self.boundary.radius

    def pose_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(low, high)`` of ``(x, y) / R``, ``cos phi``, ``sin phi``, ``V_x, V_y``, ``omega``."""
        v, w = self.speed_bound, self.rate_bound
        return np.array([-1.0] * 4 + [-v, -v, -w]), np.array([1.0] * 4 + [v, v, w])
