"""Quasi-static compression test of the (scaled-up) cilium, the simulated Instron test of Fig S3B.

SI 2.E.2: the bottom (tip) node is fixed on the plate, the top is driven straight down, and the
horizontal motion of both ends is blocked. The paper drives the top at 0.072 cm/s for 5 s
("60 % compression"); that is 60 % of the 6 mm cilium, not of the 30 mm sample the figure shows.
Here the test is the quasi-static limit of that protocol: for each imposed displacement delta
of the top, the chain is the local minimum of its potential energy (axial + bending + gravity +
ground penalty, frictionless elsewhere on the plate) reached from the previous shape, which
follows the stable branch like a slow drive with damping does. The reaction on the clamp is

    F(delta) = sum over the top body (nodes 0, 1) of the z-components of the axial and bending
               forces (positive when the cilium pushes the clamp up), minus its value at
               delta = 0 (a tared load cell: the sample's own weight is not counted).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.optimize

from cilia_envs.physics.cilium import reference as ref
from cilia_envs.physics.cilium.params import CiliumParams


@dataclasses.dataclass(frozen=True)
class CompressionTest:
    """Protocol of the compression test.

    Attributes:
        scale: length factor of the sample relative to the walker's cilium (paper: 5, the
            30 mm Instron sample; its mass scales as scale^3).
        compression: final displacement of the top as a fraction of the sample length
            (paper: 60 %).
        n_points: number of equilibrium states along the displacement.
        bow: initial imperfection, a bow of ``bow`` L sin(pi s / L) in x (picks the side).
        k_N: N/m, ground stiffness during the test. The plate is aluminium; the vibration
            model's 200 N/m would let the sample, pushed with about 1 N, sink millimetres into
            it, so the test uses a stiff penalty (not given in the paper).
    """

    scale: float = 5.0
    compression: float = 0.6
    n_points: int = 121
    bow: float = 1e-3
    k_N: float = 1.0e5  # noqa: N815 (the paper's symbol)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"scale={self.scale!r} is invalid: must be finite and > 0")
        if not (0 < self.compression < 1):
            raise ValueError(f"compression={self.compression!r} is invalid: must be in (0, 1)")
        if not (isinstance(self.n_points, int) and self.n_points >= 2):
            raise ValueError(f"n_points={self.n_points!r} is invalid: must be an int >= 2")
        if not (np.isfinite(self.bow) and 0 < abs(self.bow) < 0.1):
            raise ValueError(f"bow={self.bow!r} is invalid: must satisfy 0 < |bow| < 0.1")
        if not (np.isfinite(self.k_N) and self.k_N > 0):
            raise ValueError(f"k_N={self.k_N!r} is invalid: must be finite and > 0")


@dataclasses.dataclass(frozen=True)
class CompressionResult:
    """Force-displacement curve: ``displacement`` (n,) m, ``force`` (n,) N, ``shapes`` (n, N, 2)."""

    displacement: np.ndarray
    force: np.ndarray
    shapes: np.ndarray

    @property
    def peak(self) -> tuple[float, float]:
        """(force, displacement) at the first local maximum of the force, N and m."""
        f = self.force
        k = next((i for i in range(1, f.size - 1) if f[i - 1] < f[i] >= f[i + 1]), int(f.argmax()))
        return float(f[k]), float(self.displacement[k])


def run_compression(p: CiliumParams, test: CompressionTest | None = None) -> CompressionResult:
    """Compress ``p.scaled(test.scale)`` quasi-statically; return its force-displacement curve."""
    test = CompressionTest() if test is None else test
    q = dataclasses.replace(p.scaled(test.scale), walls=False, z0=0.0, k_N=test.k_N)
    n, seg, L = q.n_nodes, q.segment_length, q.length
    s = np.arange(n) * seg
    X = np.stack([test.bow * L * np.sin(np.pi * s / L), L - s], axis=1)
    X[0, 0] = X[1, 0] = X[-1, 0] = 0.0
    free = slice(2, n - 1)
    deltas = np.linspace(0.0, test.compression * L, test.n_points)
    forces = np.empty(deltas.size)
    shapes = np.empty((deltas.size, n, 2))
    for k, delta in enumerate(deltas):
        X[1] = [0.0, L - seg - delta]
        X[0] = [0.0, L - delta]
        X = _relax(q, X, free)
        F = ref.axial_forces(X, q.k_s, seg) + ref.bending_forces(X, q.k_b)
        forces[k] = F[0, 1] + F[1, 1]
        shapes[k] = X
    return CompressionResult(deltas, forces - forces[0], shapes)


def _relax(q: CiliumParams, X: np.ndarray, free: slice) -> np.ndarray:
    """Minimise the potential energy over the free nodes (lengths scaled by L_seg)."""
    seg = q.segment_length
    scale = q.k_b[1:-1].max()  # J, so the scaled energy is of order one

    def fun(u: np.ndarray) -> tuple[float, np.ndarray]:
        Y = X.copy()
        Y[free] = u.reshape(-1, 2) * seg
        F_ext, _ = ref.external_forces(q, 0.0, 0.0, Y)
        F = ref.axial_forces(Y, q.k_s, seg) + ref.bending_forces(Y, q.k_b) + F_ext
        return ref.potential_energy(q, 0.0, 0.0, Y) / scale, -F[free].ravel() * seg / scale

    res = scipy.optimize.minimize(
        fun,
        X[free].ravel() / seg,
        jac=True,
        method="BFGS",
        options={"gtol": 1e-10, "maxiter": 5000},
    )
    Y = X.copy()
    Y[free] = res.x.reshape(-1, 2) * seg
    return Y
