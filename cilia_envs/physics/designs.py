"""Cilia layouts: where the active units sit in the walker's body frame and how they push.

A :class:`Design` lists N active units by their body-frame position ``r_i`` (lengths in units of
the inter-cilia spacing ``l0``, the model's length unit), their kind and, for bistable units,
their buckling axis ``e_i`` (an angle in the body frame):

* ``POLAR`` units model cylindrical cilia that can buckle in any direction: the state is the
  lab-frame angle ``theta_i`` of the polarity ``n_i = (cos theta_i, sin theta_i)``.
* ``BISTABLE`` units model rectangular-section cilia that buckle along ``+e_i`` or ``-e_i``: the
  state is the polarization ``m_i`` in [-1, 1] and the unit pushes with ``m_i e_i(phi)``.

Positions are stored relative to the centre of the units (the centre of mass of the rigid
solid); :attr:`Design.inertia` is the paper's ``I = sum_i |r_i|^2``.

The paper's walkers: :func:`square` (isotropic n x n, the 5x5 walker of Figs 3–4 and the 10x10
walker of Figs 5C–6 and of every SI simulation), :func:`bidirectional` (5x5 bistable units along
``e_par``, Figs 1–2 and 5A) and :func:`birotational_ring` (16 bistable units on a ring with
azimuthal axes, Fig 5B). The paper simulates only polar units in 2D and bistable units in 1D;
bistable units in 2D are this package's extension (see ``docs/physics.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np


class UnitKind(IntEnum):
    """How an active unit's force direction is described."""

    POLAR = 0
    BISTABLE = 1


@dataclass(frozen=True, eq=False)
class Design:
    """An immutable layout of active units in the body frame.

    Attributes:
        name: short identifier (``"square10"``, ``"ring16"``, ...).
        positions: ``(N, 2)`` body-frame positions ``r_i`` in units of ``l0``; centred on
            construction so that ``sum_i r_i = 0``.
        kinds: ``(N,)`` :class:`UnitKind` codes (int8).
        axes: ``(N,)`` body-frame angle (rad) of each bistable unit's axis ``e_i``; ignored
            (and stored as 0) for polar units.
    """

    name: str
    positions: np.ndarray
    kinds: np.ndarray
    axes: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        pos = np.array(self.positions, dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] != 2 or pos.shape[0] == 0:
            raise ValueError(f"positions must be a non-empty (N, 2) array, got shape {pos.shape}")
        if not np.all(np.isfinite(pos)):
            raise ValueError("positions must be finite")
        n = pos.shape[0]
        kinds = np.array(self.kinds, dtype=np.int8).reshape(-1)
        if kinds.shape != (n,):
            raise ValueError(f"kinds must have one entry per unit ({n}), got {kinds.shape}")
        allowed = {int(k) for k in UnitKind}
        if not set(np.unique(kinds).tolist()) <= allowed:
            raise ValueError(f"kinds must be UnitKind codes {sorted(allowed)}, got {kinds}")
        axes = np.zeros(n) if self.axes is None else np.array(self.axes, dtype=np.float64)
        axes = axes.reshape(-1)
        if axes.shape != (n,) or not np.all(np.isfinite(axes)):
            raise ValueError(f"axes must be {n} finite angles, got shape {axes.shape}")
        axes = np.where(kinds == UnitKind.BISTABLE, axes, 0.0)
        pos = pos - pos.mean(axis=0)
        if n > 1 and np.min(_pair_distances(pos)) < 1e-9:
            raise ValueError("two units of the design sit at the same position")
        for name, value in (("positions", pos), ("kinds", kinds), ("axes", axes)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def n_units(self) -> int:
        """Number of active units N."""
        return int(self.positions.shape[0])

    @property
    def inertia(self) -> float:
        """Moment of inertia ``I = sum_i |r_i|^2`` (units of ``l0^2``; unit mass per unit)."""
        return float(np.sum(self.positions**2))

    @property
    def radius(self) -> float:
        """Bounding-circle radius ``max_i |r_i|`` about the centre (``l0``)."""
        return float(np.max(np.hypot(self.positions[:, 0], self.positions[:, 1])))

    @property
    def half_length_x(self) -> float:
        """Largest ``|x_i|`` of a unit: how far the solid reaches along a 1D track (``l0``)."""
        return float(np.max(np.abs(self.positions[:, 0])))

    @property
    def is_polar(self) -> bool:
        """True when every unit is polar."""
        return bool(np.all(self.kinds == UnitKind.POLAR))

    @property
    def axis_vectors(self) -> np.ndarray:
        """``(N, 2)`` body-frame unit vectors of the bistable axes (zeros for polar units)."""
        vec = np.stack([np.cos(self.axes), np.sin(self.axes)], axis=1)
        return np.where((self.kinds == UnitKind.BISTABLE)[:, None], vec, 0.0)

    @property
    def max_rotation_rate(self) -> float:
        """Rotation rate of the fully azimuthal (vortex) state, ``sum_i |r_i| / I``.

        With every force along ``r_i^perp / |r_i|`` the torque is ``sum_i |r_i|`` and the
        steady rate is ``omega_v = sum_i |r_i| / I``. By Cauchy–Schwarz this is at most the
        paper's ``sqrt(N / I)``, with equality only if every unit is at the same distance.
        """
        return float(np.sum(np.hypot(self.positions[:, 0], self.positions[:, 1])) / self.inertia)


def _pair_distances(pos: np.ndarray) -> np.ndarray:
    diff = pos[:, None, :] - pos[None, :, :]
    dist = np.hypot(diff[..., 0], diff[..., 1])
    return dist[np.triu_indices(pos.shape[0], k=1)]


def _grid(n: int, spacing: float) -> np.ndarray:
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    if not (spacing > 0 and math.isfinite(spacing)):
        raise ValueError(f"spacing must be positive and finite, got {spacing!r}")
    ticks = spacing * np.arange(n, dtype=np.float64)
    gx, gy = np.meshgrid(ticks, ticks, indexing="xy")
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


def square(n: int, spacing: float = 1.0) -> Design:
    """Isotropic ``n x n`` square array of polar units (cylindrical cilia), lattice ``spacing``."""
    pos = _grid(n, spacing)
    return Design(f"square{n}", pos, np.full(len(pos), UnitKind.POLAR, dtype=np.int8))


def bidirectional(n: int = 5, spacing: float = 1.0) -> Design:
    """``n x n`` array of bistable units, all along the body axis ``e_par`` (angle 0)."""
    pos = _grid(n, spacing)
    kinds = np.full(len(pos), UnitKind.BISTABLE, dtype=np.int8)
    return Design(f"bidirectional{n}", pos, kinds, np.zeros(len(pos)))


def birotational_ring(n_units: int = 16, spacing: float = 1.0) -> Design:
    """``n_units`` bistable units on a ring, axes azimuthal (along ``e_theta``), Fig 5B.

    The ring radius is chosen so neighbouring units are ``spacing`` apart along the chord:
    ``R = spacing / (2 sin(pi / n_units))`` (2.56 l0 for 16 units). The paper gives no radius.
    """
    if not isinstance(n_units, (int, np.integer)) or n_units < 2:
        raise ValueError(f"n_units must be an integer >= 2, got {n_units!r}")
    if not (spacing > 0 and math.isfinite(spacing)):
        raise ValueError(f"spacing must be positive and finite, got {spacing!r}")
    ring_radius = spacing / (2.0 * math.sin(math.pi / n_units))
    angles = 2.0 * math.pi * np.arange(n_units) / n_units
    pos = ring_radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    kinds = np.full(n_units, UnitKind.BISTABLE, dtype=np.int8)
    return Design(f"ring{n_units}", pos, kinds, angles + math.pi / 2.0)


def custom(
    positions: np.ndarray,
    kinds: np.ndarray | None = None,
    axes: np.ndarray | None = None,
    name: str = "custom",
) -> Design:
    """A user layout: positions ``(N, 2)``, optional kinds (default all polar) and axes (rad)."""
    pos = np.asarray(positions, dtype=np.float64)
    if kinds is None:
        kinds = np.full(pos.shape[0] if pos.ndim else 0, UnitKind.POLAR, dtype=np.int8)
    return Design(name, pos, np.asarray(kinds), axes)


#: The named designs the command line and the environments accept.
NAMED_DESIGNS = {
    "square5": lambda: square(5),
    "square10": lambda: square(10),
    "bidirectional5": lambda: bidirectional(5),
    "ring16": lambda: birotational_ring(16),
}


def get_design(name: str | Design) -> Design:
    """Return the named design (see :data:`NAMED_DESIGNS`), or ``name`` itself if a Design."""
    if isinstance(name, Design):
        return name
    try:
        return NAMED_DESIGNS[name]()
    except KeyError:
        raise ValueError(
            f"unknown design {name!r}; allowed: {sorted(NAMED_DESIGNS)} or a Design instance"
        ) from None
