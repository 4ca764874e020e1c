"""Slow, obviously-correct NumPy implementations of the active-solid equations.

Written from the SI's equations independently of the compiled kernels (vectorised over units,
one Python iteration per step, brute-force ring interaction), to check the kernels against.
Noise is drawn with the same per-system generator so trajectories can be compared exactly.
"""

from __future__ import annotations

import numpy as np

from cilia_envs.physics.rng import fill_standard_normal


def reference_1d(
    y0, rng, polar, axis_x, M, tau, D, dt, n_steps, limit, drive=1.0, force=0.0, scheme="euler"
):
    """1D polar / bidirectional track with elastic walls at +-limit (centre coordinate)."""
    y = np.array(y0, dtype=float)
    rng = rng.copy()
    n = len(polar)
    xi = np.zeros(n)
    amp = np.sqrt(2 * D * dt / tau)

    def rhs(state):
        x, v, u = state[0], state[1], state[2:]
        push = np.where(polar, np.cos(u), u * axis_x).mean()
        total = drive * push + force
        if M > 0:
            dv, vel = (total - v) / M, v
        else:
            dv, vel = 0.0, total
            if (x >= limit and vel > 0) or (x <= -limit and vel < 0):
                vel = 0.0
        du = np.where(polar, -vel * np.sin(u) / tau, vel * axis_x * (1 - u**2) / tau)
        return np.concatenate([[vel, dv], du]), vel

    out = []
    for _ in range(n_steps):
        if amp > 0:
            fill_standard_normal(rng, xi)
        f0, v0 = rhs(y)
        if scheme == "euler":
            new, vel = y + dt * f0, v0
        elif scheme == "symplectic":  # the velocity first, the position with the new one
            new, vel = y + dt * f0, v0
            if M > 0:
                new[0] = y[0] + dt * new[1]
        else:
            pred = y + dt * f0
            pred[2:] += amp * xi
            pred[2:] = np.where(polar, pred[2:], _fold(pred[2:]))
            f1, v1 = rhs(pred)
            new, vel = y + 0.5 * dt * (f0 + f1), 0.5 * (v0 + v1)
        if M == 0:
            new[1] = vel
        new[2:] += amp * xi
        new[2:] = np.where(polar, new[2:], _fold(new[2:]))
        if abs(new[0]) > limit:
            side = np.sign(new[0])
            if M > 0:
                new[0] = 2 * side * limit - new[0]
                new[1] = -side * abs(new[1])
            else:
                new[0] = side * limit
        y = new
        out.append(y.copy())
    return np.array(out)


def _fold(m):
    m = np.where(m > 1, 2 - m, np.where(m < -1, -2 - m, m))
    return np.clip(m, -1, 1)


def wca_ring_forces(points, pinned, eps, sigma, gradient=False):
    """Brute-force WCA force of every pinned particle on every point: ``(N, 2)``."""
    d = points[:, None, :] - pinned[None, :, :]
    r = np.linalg.norm(d, axis=2)
    rc = 2 ** (1 / 6) * sigma
    mag = np.where(r < rc, 24 * eps * (2 * (sigma / r) ** 12 - (sigma / r) ** 6), 0.0)
    if gradient:
        mag = mag / r
    return np.sum((mag / r)[..., None] * d, axis=1)


def reference_2d(
    y0,
    rng,
    design,
    M,
    tau,
    D,
    dt,
    n_steps,
    arena=None,
    drive=1.0,
    force=(0.0, 0.0),
    torque=0.0,
    scheme="euler",
):
    """2D rigid solid (Eqs. rigid_2D), optional pinned WCA ring with brute-force forces."""
    y = np.array(y0, dtype=float)
    rng = rng.copy()
    body = design.positions
    polar = design.kinds == 0
    axes = design.axis_vectors
    n = design.n_units
    inertia = design.inertia
    xi = np.zeros(n)
    amp = np.sqrt(2 * D * dt / tau)
    if arena is not None:
        pinned = arena.pinned_positions()
        scale = 1 / n if arena.wall_force == "mean" else 1.0

    def rot(phi, v):
        c, s = np.cos(phi), np.sin(phi)
        return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], axis=1)

    def rhs(state):
        pos, phi, vel, w, u = state[0:2], state[2], state[3:5], state[5], state[6:]
        r = rot(phi, body)
        e = rot(phi, axes)
        ndir = np.where(polar[:, None], np.stack([np.cos(u), np.sin(u)], 1), e)
        f = np.where(polar[:, None], ndir, u[:, None] * e)
        rperp = np.stack([-r[:, 1], r[:, 0]], axis=1)
        lin = drive * f.mean(axis=0) + np.asarray(force)
        ang = drive * np.sum(rperp * f) + torque
        if arena is not None:
            fw = wca_ring_forces(
                pos + r, pinned, arena.epsilon, arena.sigma, arena.wca_form == "gradient"
            )
            lin = lin + scale * fw.sum(axis=0)
            ang = ang + np.sum(rperp * fw)
        ang = ang / inertia
        if M > 0:
            v_use, w_use = vel, w
            dv, dw = (lin - vel) / M, (ang - w) / M
        else:
            v_use, w_use = lin, ang
            dv, dw = np.zeros(2), 0.0
        vi = v_use[None, :] + w_use * rperp
        nperp = np.stack([-ndir[:, 1], ndir[:, 0]], axis=1)
        du = np.where(polar, np.sum(nperp * vi, 1) / tau, np.sum(ndir * vi, 1) * (1 - u**2) / tau)
        return np.concatenate([v_use, [w_use], dv, [dw], du]), (v_use, w_use)

    out = []
    for _ in range(n_steps):
        if amp > 0:
            fill_standard_normal(rng, xi)
        f0, (v0, w0) = rhs(y)
        if scheme == "euler":
            new, vel, w = y + dt * f0, v0, w0
        elif scheme == "symplectic":  # the velocities first, the pose with the new ones
            new, vel, w = y + dt * f0, v0, w0
            if M > 0:
                new[:3] = y[:3] + dt * new[3:6]
        else:
            pred = y + dt * f0
            pred[6:] += amp * xi
            pred[6:] = np.where(polar, pred[6:], _fold(pred[6:]))
            f1, (v1, w1) = rhs(pred)
            new, vel, w = y + 0.5 * dt * (f0 + f1), 0.5 * (v0 + v1), 0.5 * (w0 + w1)
        if M == 0:
            new[3:5], new[5] = vel, w
        new[6:] += amp * xi
        new[6:] = np.where(polar, new[6:], _fold(new[6:]))
        y = new
        out.append(y.copy())
    return np.array(out)
