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
from cilia_envs.validation import check_int, check_positive, check_real, fail


@dataclasses.dataclass(frozen=True)
class CompressionTest:
    """Protocol of the compression test.

    Attributes:
        scale: length factor of the sample relative to the walker's cilium (paper: 5, the
            30 mm Instron sample; its mass scales as scale^3).
        compression: final displacement of the top as a fraction of the sample length
            (paper: 60 %).
        n_points: number of equilibrium states along the displacement.
        refine: the grid step in which the sample leaves the straight branch (buckles) is
            re-walked in this many sub-steps, to resolve the knee.
        bow: initial imperfection, a bow of ``bow`` L sin(pi s / L) in x (picks the side).
        k_N: N/m, ground stiffness during the test. The plate is aluminium; the vibration
            model's 200 N/m would let the sample, pushed with about 1 N, sink millimetres into
            it, so the test uses a stiff penalty (not given in the paper).
    """

    scale: float = 5.0
    compression: float = 0.6
    n_points: int = 61
    refine: int = 20
    bow: float = 1e-3
    k_N: float = 1.0e5  # noqa: N815 (the paper's symbol)

    def __post_init__(self) -> None:
        check_positive("scale", self.scale)
        check_real("compression", self.compression, above=0.0, below=1.0)
        check_int("n_points", self.n_points, at_least=2)
        check_int("refine", self.refine, at_least=1)
        if check_real("bow", self.bow, above=-0.1, below=0.1) == 0.0:
            fail("bow", "non-zero with |bow| < 0.1", self.bow)
        check_positive("k_N", self.k_N)


@dataclasses.dataclass(frozen=True)
class CompressionResult:
    """Force-displacement curve: ``displacement`` (n,) m, ``force`` (n,) N, ``shapes`` (n, N, 2)."""

    displacement: np.ndarray
    force: np.ndarray
    shapes: np.ndarray

    @property
    def peak(self) -> tuple[float, float]:
        """(force, displacement), N and m, where the stiff pre-buckling branch ends.

        That is the first local maximum of the force if there is one, else the knee: the last
        state before the tangent stiffness first falls below a tenth of the initial stiffness
        (the quasi-static curve of this model rises monotonically, see docs/cilium.md).
        """
        f, d = self.force, self.displacement
        slope = np.diff(f) / np.diff(d)
        drop = np.flatnonzero((slope[1:] < 0) | (slope[1:] < 0.1 * slope[0]))
        k = int(drop[0]) + 1 if drop.size else f.size - 1
        return float(f[k]), float(d[k])


def run_compression(p: CiliumParams, test: CompressionTest | None = None) -> CompressionResult:
    """Compress ``p.scaled(test.scale)`` quasi-statically; return its force-displacement curve."""
    test = CompressionTest() if test is None else test
    q = dataclasses.replace(p.scaled(test.scale), walls=False, z0=0.0, k_N=test.k_N)
    n, seg, L = q.n_nodes, q.segment_length, q.length
    s = np.arange(n) * seg
    X = np.stack([test.bow * L * np.sin(np.pi * s / L), L - s], axis=1)
    X[0, 0] = X[1, 0] = X[-1, 0] = 0.0
    free = slice(2, n - 1)
    grid = np.linspace(0.0, test.compression * L, test.n_points)
    deltas: list[float] = []
    forces: list[float] = []
    shapes: list[np.ndarray] = []
    k0 = 1.0 / np.sum(1.0 / q.k_s[1:])  # N/m, the straight branch: the springs in series
    for k, delta in enumerate(grid):
        Y, f = _equilibrium(q, X, delta, free)
        if k >= 1 and len(deltas) == k and f < 0.9 * k0 * delta:
            # the first state off the straight branch (force 10 % short of it): buckling
            # happened in the step that led to it, so re-walk that step finely
            for d in np.linspace(grid[k - 1], delta, test.refine + 1)[1:-1]:
                X, fd = _equilibrium(q, X, d, free)
                deltas.append(float(d))
                forces.append(fd)
                shapes.append(X)
            Y, f = _equilibrium(q, X, delta, free)
        X = Y
        deltas.append(float(delta))
        forces.append(f)
        shapes.append(X)
    force = np.asarray(forces)
    return CompressionResult(np.asarray(deltas), force - force[0], np.asarray(shapes))


def _equilibrium(
    q: CiliumParams, X: np.ndarray, delta: float, free: slice
) -> tuple[np.ndarray, float]:
    """Equilibrium with the top lowered by ``delta`` (m), from ``X``; and the clamp force, N."""
    seg, L = q.segment_length, q.length
    X = X.copy()
    X[1] = [0.0, L - seg - delta]
    X[0] = [0.0, L - delta]
    X = _relax(q, X, free)
    F = ref.axial_forces(X, q.k_s, seg) + ref.bending_forces(X, q.k_b)
    return X, float(F[0, 1] + F[1, 1])


def _relax(q: CiliumParams, X: np.ndarray, free: slice) -> np.ndarray:
    """Minimise the potential energy over the free nodes (lengths scaled by L_seg).

    A trust-region Newton method on the exact gradient and its finite-difference Hessian: past
    the buckling load the straight shape is a saddle whose gradient is tiny for a small
    imperfection, where a gradient-only method stops; the trust region follows the negative
    curvature off it.
    """
    seg = q.segment_length
    scale = q.k_b[1:-1].max()  # J, so the scaled energy is of order one

    def shape(u: np.ndarray) -> np.ndarray:
        Y = X.copy()
        Y[free] = u.reshape(-1, 2) * seg
        return Y

    def energy(u: np.ndarray) -> float:
        return ref.potential_energy(q, 0.0, 0.0, shape(u)) / scale

    def gradient(u: np.ndarray) -> np.ndarray:
        Y = shape(u)
        F_ext, _ = ref.external_forces(q, 0.0, 0.0, Y)
        F = ref.axial_forces(Y, q.k_s, seg) + ref.bending_forces(Y, q.k_b) + F_ext
        return -F[free].ravel() * seg / scale

    def hessian(u: np.ndarray, h: float = 1e-7) -> np.ndarray:
        e = np.eye(u.size) * h
        H = np.stack([gradient(u + d) - gradient(u - d) for d in e], axis=1) / (2 * h)
        return 0.5 * (H + H.T)

    res = scipy.optimize.minimize(
        energy,
        X[free].ravel() / seg,
        jac=gradient,
        hess=hessian,
        method="trust-exact",
        options={"gtol": 1e-9, "maxiter": 2000},
    )
    return shape(res.x)


def critical_displacement(p: CiliumParams, test: CompressionTest | None = None) -> float:
    """Displacement (m) at which the straight compressed sample loses stability.

    The straight shape under end shortening delta carries P = k delta, k the series stiffness
    of the axial springs below the rigid top segment; it is stable while the Hessian of the
    elastic energy is positive definite. Found by bisection on the sign of the smallest
    eigenvalue. The sample's own weight is left out (the paper's 2e-4 kg cilium scales to
    25 g, whose weight adds to the compression), so with gravity and the initial bow the
    sample buckles somewhat earlier.
    """
    test = CompressionTest() if test is None else test
    q = dataclasses.replace(p.scaled(test.scale), walls=False, z0=0.0, k_N=test.k_N)
    n, seg, L = q.n_nodes, q.segment_length, q.length
    k_s = q.k_s[1:]
    free = slice(2, n - 1)

    def smallest_eigenvalue(delta: float) -> float:
        force = delta / np.sum(1.0 / k_s)
        z = L - delta - seg - np.concatenate([[0.0], np.cumsum(seg - force / k_s)])
        X = np.stack([np.zeros(n), np.concatenate([[L - delta], z])], axis=1)
        X[:, 1] += 1e-3 * L - z[-1]  # lift it off the plate

        def gradient(u: np.ndarray) -> np.ndarray:
            Y = X.copy()
            Y[free] = u.reshape(-1, 2)
            F = ref.axial_forces(Y, q.k_s, seg) + ref.bending_forces(Y, q.k_b)
            return -F[free].ravel()

        u = X[free].ravel()
        h = 1e-9 * L
        H = np.stack([gradient(u + d) - gradient(u - d) for d in np.eye(u.size) * h], axis=1)
        return float(np.linalg.eigvalsh(0.5 * (H + H.T) / (2 * h)).min())

    lo, hi = 0.0, test.compression * L
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if smallest_eigenvalue(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)
