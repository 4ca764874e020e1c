"""Reference (NumPy) forces, energies and right-hand side of the single-cilium chain.

This is the paper's method: the 4 (N-1) first-order equations of SI Eq. (motion) in reduced
coordinates (node 0 slaved to node 1) integrated by an adaptive Runge-Kutta scheme of
:mod:`scipy.integrate` (the paper: RK45, rtol 1e-8, atol 1e-10). It is written with whole-array
NumPy operations, independently of the loop-based kernels of :mod:`.kernels`, which the tests
check against it. Shapes: positions ``X`` (N, 2) in m, columns (x, z), node 0 at the base.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from cilia_envs.physics.cilium.params import CiliumParams


def _perp(d: np.ndarray) -> np.ndarray:
    """(-z, x) of each row of ``d``."""
    return np.stack([-d[..., 1], d[..., 0]], axis=-1)


def turning_angles(X: np.ndarray) -> np.ndarray:
    """(N-2,) rad: phi_i = atan2(a x b, a . b), a = r_i - r_{i-1}, b = r_{i+1} - r_i.

    phi_i is 0 for a straight chain and equals the SI's theta_i - pi wrapped into (-pi, pi], so
    the bending energy below has no jump at the straight shape (where atan2 for theta_i itself
    has its branch cut).
    """
    d = np.diff(X, axis=0)
    a, b = d[:-1], d[1:]
    return np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], np.sum(a * b, axis=1))


def bending_energy(X: np.ndarray, k_b: np.ndarray) -> float:
    """E_b = sum_i k_b^(i) phi_i^2 / 2, J, over the interior nodes i = 1..N-2."""
    return float(0.5 * np.sum(k_b[1:-1] * turning_angles(X) ** 2))


def bending_forces(X: np.ndarray, k_b: np.ndarray) -> np.ndarray:
    """(N, 2) N: the exact bending forces -dE_b/dr.

    d phi_i / d r_{i-1} = perp(a) / |a|^2, d phi_i / d r_{i+1} = perp(b) / |b|^2 and
    d phi_i / d r_i = minus their sum, with perp(d) = (-d_z, d_x).
    """
    d = np.diff(X, axis=0)
    g = _perp(d) / np.sum(d * d, axis=1, keepdims=True)
    ga, gb = g[:-1], g[1:]
    s = (-k_b[1:-1] * turning_angles(X))[:, None]
    F = np.zeros_like(X)
    F[:-2] += s * ga
    F[2:] += s * gb
    F[1:-1] -= s * (ga + gb)
    return F


def axial_forces(X: np.ndarray, k_s: np.ndarray, seg: float) -> np.ndarray:
    """(N, 2) N: f_ij = -k_s (|d_ij| - L_seg) d_ij / |d_ij| on node i, opposite on node j."""
    d = np.diff(X, axis=0)
    length = np.linalg.norm(d, axis=1, keepdims=True)
    f = k_s[:, None] * (length - seg) * d / length
    F = np.zeros_like(X)
    F[:-1] += f
    F[1:] -= f
    return F


def plate_height(p: CiliumParams, gamma: float, t: float) -> float:
    """z_ground(t) = A sin(2 pi f t) + z0, m, with A = Gamma g / (2 pi f)^2."""
    return float(p.amplitude(gamma) * math.sin(2.0 * math.pi * p.frequency * t) + p.z0)


def external_forces(
    p: CiliumParams, gamma: float, t: float, X: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Gravity, load, ground penalty and walls on each node; returns (F (N, 2) N, F_N (N,) N)."""
    F = np.zeros_like(X)
    F[:, 1] = -p.node_masses * p.g
    F[0, 1] -= p.load_mass * p.g + p.load_force
    FN = p.k_N * np.maximum(plate_height(p, gamma, t) - X[:, 1], 0.0)
    F[:, 1] += FN
    if p.walls:
        h = 0.5 * p.track_length
        F[1, 0] += p.k_W * (np.maximum(-h - X[1, 0], 0.0) - np.maximum(X[1, 0] - h, 0.0))
    return F, FN


def potential_energy(p: CiliumParams, gamma: float, t: float, X: np.ndarray) -> float:
    """J: axial + bending + gravity (with load) + ground and wall penalties at time ``t``."""
    d = np.linalg.norm(np.diff(X, axis=0), axis=1)
    e = 0.5 * np.sum(p.k_s * (d - p.segment_length) ** 2) + bending_energy(X, p.k_b)
    e += p.g * np.sum(p.node_masses * X[:, 1]) + (p.load_mass * p.g + p.load_force) * X[0, 1]
    e += 0.5 * p.k_N * np.sum(np.maximum(plate_height(p, gamma, t) - X[:, 1], 0.0) ** 2)
    if p.walls:
        h = 0.5 * p.track_length
        e += 0.5 * p.k_W * (max(abs(X[1, 0]) - h, 0.0)) ** 2
    return float(e)


def kinetic_energy(p: CiliumParams, V: np.ndarray) -> float:
    """J: sum_i m_i |v_i|^2 / 2 plus the load's m_load |v_0|^2 / 2."""
    m = p.node_masses.copy()
    m[0] += p.load_mass
    return float(0.5 * np.sum(m[:, None] * V**2))


def full_positions(p: CiliumParams, q: np.ndarray) -> np.ndarray:
    """(N, 2): the free nodes' positions ``q`` (N-1, 2) with node 0 = node 1 + L_seg e_z."""
    return np.vstack([q[0] + [0.0, p.segment_length], q])


def make_rhs(p: CiliumParams, gamma: float) -> Callable[[float, np.ndarray], np.ndarray]:
    """Return ``fun(t, y)`` for :func:`scipy.integrate.solve_ivp` (NumPy, the paper's RHS).

    ``y`` holds x, z of nodes 1..N-1 then their velocities (4 (N-1) values). Friction
    -mu_g F_N (1 - exp(-beta |v_x|)) sgn(v_x) and damping -c_damp v act on every node; the top
    body (nodes 0 and 1) has mass m_0 + m_1 + m_load and sums the forces of both nodes.
    """
    n = p.n_nodes
    m = p.node_masses.copy()
    m_free = m[1:].copy()
    m_free[0] = p.top_mass
    damp = np.full(n - 1, p.c_damp)
    damp[0] *= 2.0
    k_s, k_b, seg = p.k_s, p.k_b, p.segment_length

    def fun(t: float, y: np.ndarray) -> np.ndarray:
        q = y[: 2 * (n - 1)].reshape(n - 1, 2)
        v = y[2 * (n - 1) :].reshape(n - 1, 2)
        X = full_positions(p, q)
        F_ext, FN = external_forces(p, gamma, t, X)
        F = axial_forces(X, k_s, seg) + bending_forces(X, k_b) + F_ext
        Ff = F[1:].copy()
        Ff[0] += F[0]
        fn = FN[1:].copy()
        fn[0] += FN[0]
        Ff[:, 0] -= (
            p.mu_g * fn * (1.0 - np.exp(-p.friction_reg * np.abs(v[:, 0]))) * np.sign(v[:, 0])
        )
        Ff -= damp[:, None] * v
        return np.concatenate([v.ravel(), (Ff / m_free[:, None]).ravel()])

    return fun
