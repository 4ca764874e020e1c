"""Compiled kernels of the rigid active solid (SI Eqs. rigid_1D, rigid_1D_bidirectional, rigid_2D).

Each kernel advances a batch of B independent systems by ``n_steps`` in one call. The state of
system ``b`` is the row ``y[b]``:

* 1D: ``[X, V, u_0 .. u_{N-1}]``
* 2D: ``[X, Y, phi, V_x, V_y, omega, u_0 .. u_{N-1}]``

where ``u_i`` is the angle ``theta_i`` of a polar unit or the polarization ``m_i`` of a bistable
unit. The drift functions implement (dimensionless units: lengths ``l0``, times ``l0/V0``)::

    M V' + V       = a (1/N) sum_i f_i + s_w sum_i F_i + F_ext          (translation)
    I (M w' + w)   = a sum_i r_i^perp . f_i + sum_i r_i^perp . F_i + T_ext  (rotation, 2D)
    theta_i'       = (1/tau_n) n_i^perp . v_i + sqrt(2 D / tau_n) xi_i    (polar unit)
    m_i'           = (1/tau_n) (e_i . v_i)(1 - m_i^2) + sqrt(2 D / tau_n) xi_i  (bistable unit)

with ``f_i = n_i`` (polar) or ``m_i e_i`` (bistable), ``v_i = V + w r_i^perp`` the unit's
velocity, ``r_i`` its lab-frame offset from the centre, ``a`` the drive amplitude, ``F_i`` the
wall force on unit ``i`` and ``s_w`` its scale (``1/N`` or 1, see
:mod:`cilia_envs.physics.boundaries`). For ``M = 0`` the velocities are algebraic (``V`` equals
the right-hand side) and are stored as the velocity used over the last step. Bistable
polarizations are kept in [-1, 1] by reflection at the bounds after every stage.

A system whose body state becomes non-finite, whose speed exceeds ``SPEED_LIMIT``, or that
leaves its arena stops advancing and gets ``status[b] = k`` (the 1-based step of the call at
which it was detected); the Python layer turns that into :class:`SimulationDiverged`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from cilia_envs.physics.boundaries import ring_force
from cilia_envs.physics.rng import fill_standard_normal

POLAR = 0
BISTABLE = 1
EULER = 0
HEUN = 1
#: Speeds above this (in units of V0) are taken as a numerical blow-up.
SPEED_LIMIT = 1.0e4


@njit(cache=True, inline="always")
def _reflect_unit_interval(m):
    """Fold a polarization back into [-1, 1] (reflecting bounds); idempotent inside."""
    if m > 1.0:
        m = 2.0 - m
    elif m < -1.0:
        m = -2.0 - m
    return min(1.0, max(-1.0, m))


@njit(cache=True)
def _reflect_bistable(y, offset, kinds):
    for i in range(kinds.shape[0]):
        if kinds[i] == BISTABLE:
            y[offset + i] = _reflect_unit_interval(y[offset + i])


# ----------------------------------------------------------------------------------------------
# 1D track
# ----------------------------------------------------------------------------------------------


@njit(cache=True)
def _drift_1d(y, f, kinds, axis_x, inv_n, inertia, inv_tau, drive, force, limit):
    """Right-hand side of the 1D models into ``f``; returns the velocity used by the units."""
    n = kinds.shape[0]
    push = 0.0
    for i in range(n):
        u = y[2 + i]
        if kinds[i] == POLAR:
            push += math.cos(u)
        else:
            push += u * axis_x[i]
    total = drive * push * inv_n + force
    if inertia > 0.0:
        v = y[1]
        f[1] = (total - v) / inertia
    else:
        v = total
        if (y[0] >= limit and v > 0.0) or (y[0] <= -limit and v < 0.0):
            v = 0.0  # hard wall in the overdamped limit
        f[1] = 0.0
    f[0] = v
    for i in range(n):
        u = y[2 + i]
        if kinds[i] == POLAR:
            f[2 + i] = -inv_tau * v * math.sin(u)
        else:
            f[2 + i] = inv_tau * v * axis_x[i] * (1.0 - u * u)
    return v


@njit(cache=True, inline="always")
def _walls_1d(y, limit, inertia):
    """Elastic walls at +-limit for the centre; returns True on contact."""
    x = y[0]
    if -limit <= x <= limit:
        return False
    side = 1.0 if x > limit else -1.0
    if inertia > 0.0:
        x = 2.0 * side * limit - x
        y[1] = -side * abs(y[1])
    if x * side > limit or inertia == 0.0:
        x = side * limit
    y[0] = x
    return True


def _advance_1d_impl(
    y, rng, status, kinds, axis_x, inertia, tau_n, noise, drive, force,
    limit, dt, scheme, n_steps, record_every, records,
):  # fmt: skip
    n_sys = y.shape[0]
    size = y.shape[1]
    n = kinds.shape[0]
    inv_n = 1.0 / n
    for b in prange(n_sys):
        if status[b] != 0:
            continue
        yb = y[b]
        f0 = np.empty(size)
        f1 = np.empty(size)
        ystar = np.empty(size)
        xi = np.zeros(n)
        inv_tau = 1.0 / tau_n[b]
        amp = math.sqrt(2.0 * noise[b] * dt / tau_n[b])
        m = inertia[b]
        contact = False
        for k in range(n_steps):
            if amp > 0.0:
                fill_standard_normal(rng[b], xi)
            a = drive[b, k]
            v0 = _drift_1d(yb, f0, kinds, axis_x, inv_n, m, inv_tau, a, force[b, 0], limit)
            if scheme == EULER:
                for j in range(size):
                    yb[j] += dt * f0[j]
                if m == 0.0:
                    yb[1] = v0
            else:
                for j in range(size):
                    ystar[j] = yb[j] + dt * f0[j]
                for i in range(n):
                    ystar[2 + i] += amp * xi[i]
                _reflect_bistable(ystar, 2, kinds)
                v1 = _drift_1d(ystar, f1, kinds, axis_x, inv_n, m, inv_tau, a, force[b, 0], limit)
                for j in range(size):
                    yb[j] += 0.5 * dt * (f0[j] + f1[j])
                if m == 0.0:
                    yb[1] = 0.5 * (v0 + v1)
            if amp > 0.0:
                for i in range(n):
                    yb[2 + i] += amp * xi[i]
            _reflect_bistable(yb, 2, kinds)
            if _walls_1d(yb, limit, m):
                contact = True
            if not (math.isfinite(yb[0]) and math.isfinite(yb[1])) or abs(yb[1]) > SPEED_LIMIT:
                status[b] = k + 1
                break
            if record_every > 0 and (k + 1) % record_every == 0:
                r = (k + 1) // record_every - 1
                records[b, r, 0] = yb[0]
                records[b, r, 1] = yb[1]
                records[b, r, 2] = 1.0 if contact else 0.0
                contact = False


advance_1d_serial = njit(cache=True)(_advance_1d_impl)
advance_1d_parallel = njit(cache=True, parallel=True)(_advance_1d_impl)


# ----------------------------------------------------------------------------------------------
# 2D arena
# ----------------------------------------------------------------------------------------------


@njit(cache=True)
def _drift_2d(
    y, f, rx, ry, dirx, diry, bx, by, kinds, ax, ay, inv_n, inv_inertia, body_radius,
    inertia, inv_tau, drive, force, torque,
    has_arena, qx, qy, radius, epsilon, sigma, r_cut, gradient, cull, wall_scale,
):  # fmt: skip
    """Right-hand side of Eqs. (rigid_2D) into ``f``; returns (v_x, v_y, omega, contact)."""
    n = kinds.shape[0]
    c = math.cos(y[2])
    s = math.sin(y[2])
    px = 0.0
    py = 0.0
    tq = 0.0
    wx = 0.0
    wy = 0.0
    wt = 0.0
    near = has_arena and (
        (not cull) or math.sqrt(y[0] * y[0] + y[1] * y[1]) + body_radius >= radius - r_cut
    )
    contact = False
    for i in range(n):
        xi = c * bx[i] - s * by[i]
        yi = s * bx[i] + c * by[i]
        rx[i] = xi
        ry[i] = yi
        u = y[6 + i]
        if kinds[i] == POLAR:
            ex = math.cos(u)
            ey = math.sin(u)
            nx = ex
            ny = ey
        else:
            ex = c * ax[i] - s * ay[i]
            ey = s * ax[i] + c * ay[i]
            nx = u * ex
            ny = u * ey
        dirx[i] = ex
        diry[i] = ey
        px += nx
        py += ny
        tq += xi * ny - yi * nx
        if near:
            gx, gy = ring_force(
                y[0] + xi, y[1] + yi, qx, qy, radius, epsilon, sigma, r_cut, gradient, cull
            )
            if gx != 0.0 or gy != 0.0:
                contact = True
            wx += gx
            wy += gy
            wt += xi * gy - yi * gx
    fx = drive * px * inv_n + wall_scale * wx + force[0]
    fy = drive * py * inv_n + wall_scale * wy + force[1]
    w_rhs = (drive * tq + wt + torque) * inv_inertia
    if inertia > 0.0:
        vx = y[3]
        vy = y[4]
        w = y[5]
        f[3] = (fx - vx) / inertia
        f[4] = (fy - vy) / inertia
        f[5] = (w_rhs - w) / inertia
    else:
        vx = fx
        vy = fy
        w = w_rhs
        f[3] = 0.0
        f[4] = 0.0
        f[5] = 0.0
    f[0] = vx
    f[1] = vy
    f[2] = w
    for i in range(n):
        uvx = vx - w * ry[i]
        uvy = vy + w * rx[i]
        if kinds[i] == POLAR:
            f[6 + i] = inv_tau * (dirx[i] * uvy - diry[i] * uvx)
        else:
            u = y[6 + i]
            f[6 + i] = inv_tau * (dirx[i] * uvx + diry[i] * uvy) * (1.0 - u * u)
    return vx, vy, w, contact


def _advance_2d_impl(
    y, rng, status, bx, by, kinds, ax, ay, inertia_units, body_radius,
    inertia, tau_n, noise, drive, force, torque,
    has_arena, qx, qy, radius, epsilon, sigma, r_cut, gradient, cull, wall_scale,
    escape_radius, dt, scheme, n_steps, record_every, records,
):  # fmt: skip
    n_sys = y.shape[0]
    size = y.shape[1]
    n = kinds.shape[0]
    inv_n = 1.0 / n
    inv_i = 1.0 / inertia_units
    for b in prange(n_sys):
        if status[b] != 0:
            continue
        yb = y[b]
        f0 = np.empty(size)
        f1 = np.empty(size)
        ystar = np.empty(size)
        rx = np.empty(n)
        ry = np.empty(n)
        dirx = np.empty(n)
        diry = np.empty(n)
        xi = np.zeros(n)
        inv_tau = 1.0 / tau_n[b]
        amp = math.sqrt(2.0 * noise[b] * dt / tau_n[b])
        m = inertia[b]
        contact = False
        for k in range(n_steps):
            if amp > 0.0:
                fill_standard_normal(rng[b], xi)
            a = drive[b, k]
            vx0, vy0, w0, c0 = _drift_2d(
                yb, f0, rx, ry, dirx, diry, bx, by, kinds, ax, ay, inv_n, inv_i, body_radius,
                m, inv_tau, a, force[b], torque[b],
                has_arena, qx, qy, radius, epsilon, sigma, r_cut, gradient, cull, wall_scale,
            )  # fmt: skip
            contact = contact or c0
            if scheme == EULER:
                for j in range(size):
                    yb[j] += dt * f0[j]
                if m == 0.0:
                    yb[3] = vx0
                    yb[4] = vy0
                    yb[5] = w0
            else:
                for j in range(size):
                    ystar[j] = yb[j] + dt * f0[j]
                for i in range(n):
                    ystar[6 + i] += amp * xi[i]
                _reflect_bistable(ystar, 6, kinds)
                vx1, vy1, w1, c1 = _drift_2d(
                    ystar, f1, rx, ry, dirx, diry, bx, by, kinds, ax, ay, inv_n, inv_i,
                    body_radius, m, inv_tau, a, force[b], torque[b],
                    has_arena, qx, qy, radius, epsilon, sigma, r_cut, gradient, cull, wall_scale,
                )  # fmt: skip
                contact = contact or c1
                for j in range(size):
                    yb[j] += 0.5 * dt * (f0[j] + f1[j])
                if m == 0.0:
                    yb[3] = 0.5 * (vx0 + vx1)
                    yb[4] = 0.5 * (vy0 + vy1)
                    yb[5] = 0.5 * (w0 + w1)
            if amp > 0.0:
                for i in range(n):
                    yb[6 + i] += amp * xi[i]
            _reflect_bistable(yb, 6, kinds)
            finite = True
            for j in range(6):
                if not math.isfinite(yb[j]):
                    finite = False
            if (
                not finite
                or yb[3] * yb[3] + yb[4] * yb[4] > SPEED_LIMIT * SPEED_LIMIT
                or yb[0] * yb[0] + yb[1] * yb[1] > escape_radius * escape_radius
            ):
                status[b] = k + 1
                break
            if record_every > 0 and (k + 1) % record_every == 0:
                r = (k + 1) // record_every - 1
                for j in range(6):
                    records[b, r, j] = yb[j]
                records[b, r, 6] = 1.0 if contact else 0.0
                contact = False


advance_2d_serial = njit(cache=True)(_advance_2d_impl)
advance_2d_parallel = njit(cache=True, parallel=True)(_advance_2d_impl)
