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
which it was detected); the Python layer turns that into :class:`SimulationDiverged`. The
kernels advance only systems whose status is 0 (an arena only if every walker's is), so a
caller holds a system for one call by giving it the status
:data:`~cilia_envs.physics.status.HELD` and puts 0 back after it.

The kernels write every array operation as an explicit loop: an array expression or a slice
assignment (``v0[:] = veff``) makes numba compile its broadcast checks and their error
messages, which took 4.5 of the 12 s of the 2D kernel's first compilation. The helpers that
only compiled code calls are ``register_jitable`` rather than ``njit``: numba then compiles no
Python entry point for them (unboxing code for each array argument, ~10 ms of compilation per
array), which cut the 2D env's cold first step by 0.7 s; their code is the same.
"""

from __future__ import annotations

import functools
import inspect
import math
from collections import namedtuple
from collections.abc import Callable

import numpy as np
from numba import njit, prange
from numba.extending import register_jitable

from cilia_envs.physics import threads
from cilia_envs.physics.boundaries import ring_force, wca_pair
from cilia_envs.physics.fastmath import sincos
from cilia_envs.physics.rng import fill_standard_normal
from cilia_envs.physics.schemes import SCHEMES, scheme_code
from cilia_envs.physics.specialise import named_copy

POLAR = 0
BISTABLE = 1
EULER, HEUN, SYMPLECTIC = SCHEMES["euler"], SCHEMES["heun"], SCHEMES["symplectic"]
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


@register_jitable
def _reflect_bistable(y, row, offset, kinds):
    """Reflect the bistable polarizations of ``y[row]`` (units from ``offset``) into [-1, 1]."""
    if UNITS == POLAR:  # nothing to reflect (and nothing compiled)
        return
    for i in range(kinds.shape[0]):
        bistable = kinds[i] == BISTABLE if UNITS == MIXED else True
        if bistable:
            y[row, offset + i] = _reflect_unit_interval(y[row, offset + i])


# ----------------------------------------------------------------------------------------------
# 1D track
# ----------------------------------------------------------------------------------------------


@register_jitable
def _drift_1d(y, f, sines, kinds, axis_x, inv_n, inertia, inv_tau, drive, force, limit):
    """Right-hand side of the 1D models into ``f``; returns the velocity used by the units.

    ``sines``: scratch of length N for ``sin theta_i``, computed with the cosines.
    """
    n = kinds.shape[0]
    push = 0.0
    for i in range(n):
        u = y[2 + i]
        polar = kinds[i] == POLAR if UNITS == MIXED else UNITS == POLAR
        if polar:
            sn, cs = sincos(u)
            sines[i] = sn
            push += cs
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
        polar = kinds[i] == POLAR if UNITS == MIXED else UNITS == POLAR
        if polar:
            f[2 + i] = -inv_tau * v * sines[i]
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
    y,
    rng,
    status,
    kinds,
    axis_x,
    inertia,
    tau_n,
    noise,
    drive,
    force,
    limit,
    dt,
    n_steps,
    record_every,
    records,
):
    n_sys = y.shape[0]
    size = y.shape[1]
    n = kinds.shape[0]
    inv_n = 1.0 / n
    per_step = drive.shape[1] > 1
    for b in prange(n_sys):
        if status[b] != 0:
            continue
        yb = y[b]
        f0 = np.empty(size)
        f1 = np.empty(size)
        ystar = np.empty((1, size))
        xi = np.empty(n)  # zeroed by hand: np.zeros would compile its own code (cold start)
        for i in range(n):
            xi[i] = 0.0
        sines = np.empty(n)
        inv_tau = 1.0 / tau_n[b]
        amp = math.sqrt(2.0 * noise[b] * dt / tau_n[b])
        m = inertia[b]
        contact = False
        for k in range(n_steps):
            if amp > 0.0:
                fill_standard_normal(rng[b], xi)
            a = drive[b, k if per_step else 0]
            v0 = _drift_1d(yb, f0, sines, kinds, axis_x, inv_n, m, inv_tau, a, force[b, 0], limit)
            if SCHEME == EULER:
                for j in range(size):
                    yb[j] += dt * f0[j]
                if m == 0.0:
                    yb[1] = v0
            elif SCHEME == SYMPLECTIC:
                yb[1] += dt * f0[1]
                yb[0] += dt * (yb[1] if m > 0.0 else f0[0])  # moves with the new velocity
                for j in range(2, size):
                    yb[j] += dt * f0[j]
                if m == 0.0:
                    yb[1] = v0
            else:
                for j in range(size):
                    ystar[0, j] = yb[j] + dt * f0[j]
                for i in range(n):
                    ystar[0, 2 + i] += amp * xi[i]
                _reflect_bistable(ystar, 0, 2, kinds)
                v1 = _drift_1d(
                    ystar[0], f1, sines, kinds, axis_x, inv_n, m, inv_tau, a, force[b, 0], limit
                )
                for j in range(size):
                    yb[j] += 0.5 * dt * (f0[j] + f1[j])
                if m == 0.0:
                    yb[1] = 0.5 * (v0 + v1)
            if amp > 0.0:
                for i in range(n):
                    yb[2 + i] += amp * xi[i]
            _reflect_bistable(y, b, 2, kinds)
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


# ----------------------------------------------------------------------------------------------
# 2D arena: W walkers per arena (W = 1 for a single walker), arenas batched
# ----------------------------------------------------------------------------------------------


@register_jitable
def _frame_2d(ys, w, rx, ry, dirx, diry, bx, by, kinds, ax, ay):
    """Lab offsets ``r_i`` and force directions of walker ``w``; returns sum f_i and its torque.

    (Helpers take the walker's index into 2D arrays rather than row views: a view per helper
    call and step cost as much as the arithmetic for small walkers.)
    """
    s, c = sincos(ys[w, 2])
    px = 0.0
    py = 0.0
    tq = 0.0
    for i in range(kinds.shape[0]):
        xi = c * bx[i] - s * by[i]
        yi = s * bx[i] + c * by[i]
        rx[w, i] = xi
        ry[w, i] = yi
        u = ys[w, 6 + i]
        polar = kinds[i] == POLAR if UNITS == MIXED else UNITS == POLAR
        if polar:
            ey, ex = sincos(u)
            nx = ex
            ny = ey
        else:
            ex = c * ax[i] - s * ay[i]
            ey = s * ax[i] + c * ay[i]
            nx = u * ex
            ny = u * ey
        dirx[w, i] = ex
        diry[w, i] = ey
        px += nx
        py += ny
        tq += xi * ny - yi * nx
    return px, py, tq


@register_jitable
def _ring_on_walker(ys, w, rx, ry, body_radius, ring, cull, ext):
    """Add the pinned ring's force and torque on walker ``w`` to ``ext[w]``; True on contact."""
    qx, qy, radius, epsilon, sigma, r_cut, gradient = ring
    x0 = ys[w, 0]
    y0 = ys[w, 1]
    if cull and math.sqrt(x0 * x0 + y0 * y0) + body_radius < radius - r_cut:
        return False
    contact = False
    for i in range(rx.shape[1]):
        gx, gy = ring_force(
            x0 + rx[w, i], y0 + ry[w, i], qx, qy, radius, epsilon, sigma, r_cut, gradient, cull
        )
        if gx != 0.0 or gy != 0.0:
            contact = True
        ext[w, 0] += gx
        ext[w, 1] += gy
        ext[w, 2] += rx[w, i] * gy - ry[w, i] * gx
    return contact


@register_jitable
def _walker_contacts(ys, rxs, rys, body_radius, pair, cull, ext, contact):
    """Add the WCA forces between units of different walkers of one arena to ``ext``.

    Broad phase: walkers whose bounding circles are farther apart than ``r_cut`` are skipped,
    and so are units of one walker farther than ``body_radius + r_cut`` from the other's
    centre. Contributions are added in the order of the brute-force loop, so culling changes
    no bit of the result. Each pair force acts on both walkers with opposite signs.
    """
    epsilon, sigma, r_cut, gradient = pair
    n_walkers = ys.shape[0]
    n = rxs.shape[1]
    rc2 = r_cut * r_cut
    reach = body_radius + r_cut
    for w1 in range(n_walkers):
        for w2 in range(w1 + 1, n_walkers):
            cx = ys[w2, 0] - ys[w1, 0]
            cy = ys[w2, 1] - ys[w1, 1]
            if cull and cx * cx + cy * cy >= (body_radius + reach) ** 2:
                continue
            for i in range(n):
                # unit i of w1, relative to the centre of w2
                ox = rxs[w1, i] - cx
                oy = rys[w1, i] - cy
                if cull and ox * ox + oy * oy >= reach * reach:
                    continue
                for j in range(n):
                    dx = ox - rxs[w2, j]
                    dy = oy - rys[w2, j]
                    r2 = dx * dx + dy * dy
                    if r2 < rc2:
                        gx, gy = wca_pair(dx, dy, r2, epsilon, sigma, gradient)
                        ext[w1, 0] += gx
                        ext[w1, 1] += gy
                        ext[w1, 2] += rxs[w1, i] * gy - rys[w1, i] * gx
                        ext[w2, 0] -= gx
                        ext[w2, 1] -= gy
                        ext[w2, 2] -= rxs[w2, j] * gy - rys[w2, j] * gx
                        contact[w1] = True
                        contact[w2] = True


@register_jitable
def _rates_2d(ys, fs, w, rx, ry, dirx, diry, kinds, inertia, inv_tau, fx, fy, w_rhs):
    """Body and unit rates of walker ``w`` into ``fs[w]``; returns the velocities it uses."""
    if inertia > 0.0:
        vx = ys[w, 3]
        vy = ys[w, 4]
        om = ys[w, 5]
        fs[w, 3] = (fx - vx) / inertia
        fs[w, 4] = (fy - vy) / inertia
        fs[w, 5] = (w_rhs - om) / inertia
    else:
        vx = fx
        vy = fy
        om = w_rhs
        fs[w, 3] = 0.0
        fs[w, 4] = 0.0
        fs[w, 5] = 0.0
    fs[w, 0] = vx
    fs[w, 1] = vy
    fs[w, 2] = om
    for i in range(kinds.shape[0]):
        uvx = vx - om * ry[w, i]
        uvy = vy + om * rx[w, i]
        polar = kinds[i] == POLAR if UNITS == MIXED else UNITS == POLAR
        if polar:
            fs[w, 6 + i] = inv_tau * (dirx[w, i] * uvy - diry[w, i] * uvx)
        else:
            u = ys[w, 6 + i]
            fs[w, 6 + i] = inv_tau * (dirx[w, i] * uvx + diry[w, i] * uvy) * (1.0 - u * u)
    return vx, vy, om


@register_jitable
def _drift_arena(ys, fs, scratch, design, first, ctrl, k, ring, pair, flags):
    """Right-hand side of Eqs. (rigid_2D) for every walker of one arena, into ``fs``.

    ``scratch`` = (rx, ry, dirx, diry, ext, active, contact, veff) per walker; ``first`` the
    arena's first row in the batch (walker ``w``'s parameters and controls are row
    ``first + w``); ``pair`` the walker
    contact's ``(epsilon, sigma, r_cut, gradient)``, or None for one walker per arena (numba
    then compiles no pair loop); ``flags`` = (has_arena, cull, wall_scale).
    """
    bx, by, kinds, ax, ay, inertia_units, body_radius = design
    inertia, inv_tau, drive, force, torque = ctrl
    rxs, rys, dxs, dys, ext, active, contact, veff = scratch
    has_arena, cull, wall_scale = flags
    n_walkers = ys.shape[0]
    inv_n = 1.0 / kinds.shape[0]
    for w in range(n_walkers):
        px, py, tq = _frame_2d(ys, w, rxs, rys, dxs, dys, bx, by, kinds, ax, ay)
        active[w, 0] = px
        active[w, 1] = py
        active[w, 2] = tq
        ext[w, 0] = 0.0
        ext[w, 1] = 0.0
        ext[w, 2] = 0.0
        if has_arena and _ring_on_walker(ys, w, rxs, rys, body_radius, ring, cull, ext):
            contact[w] = True
    if pair is not None:  # None for one walker per arena: numba then compiles no pair loop
        _walker_contacts(ys, rxs, rys, body_radius, pair, cull, ext, contact)
    for w in range(n_walkers):
        r = first + w
        a = drive[r, k]
        fx = a * active[w, 0] * inv_n + wall_scale * ext[w, 0] + force[r, 0]
        fy = a * active[w, 1] * inv_n + wall_scale * ext[w, 1] + force[r, 1]
        w_rhs = (a * active[w, 2] + ext[w, 2] + torque[r]) / inertia_units
        vx, vy, om = _rates_2d(
            ys, fs, w, rxs, rys, dxs, dys, kinds, inertia[r], inv_tau[r], fx, fy, w_rhs
        )
        veff[w, 0] = vx
        veff[w, 1] = vy
        veff[w, 2] = om


def _advance_2d_impl(
    y,
    rng,
    status,
    n_walkers,
    design,
    inertia,
    tau_n,
    noise,
    drive,
    force,
    torque,
    ring,
    pair,
    flags,
    escape_radius,
    dt,
    n_steps,
    record_every,
    records,
):
    n_rows = y.shape[0]
    size = y.shape[1]
    n = design[2].shape[0]
    n_arenas = n_rows // n_walkers
    inv_tau = np.empty(n_rows)
    for r in range(n_rows):
        inv_tau[r] = 1.0 / tau_n[r]
    per_step = drive.shape[1] > 1
    for a in prange(n_arenas):
        first = a * n_walkers
        frozen = False
        for w in range(n_walkers):
            if status[first + w] != 0:
                frozen = True
        if frozen:
            continue
        ys = y[first : first + n_walkers]
        f0 = np.empty((n_walkers, size))
        f1 = np.empty((n_walkers, size))
        ystar = np.empty((n_walkers, size))
        # np.empty and hand-zeroing only: each np.zeros signature compiles its own code
        xi = np.empty((n_walkers, n))
        for w in range(n_walkers):
            for i in range(n):
                xi[w, i] = 0.0
        amp = np.empty(n_walkers)
        for w in range(n_walkers):
            amp[w] = math.sqrt(2.0 * noise[first + w] * dt / tau_n[first + w])
        scratch = (
            np.empty((n_walkers, n)),
            np.empty((n_walkers, n)),
            np.empty((n_walkers, n)),
            np.empty((n_walkers, n)),
            np.empty((n_walkers, 3)),  # ext, active, veff: written by _drift_arena before read
            np.empty((n_walkers, 3)),
            np.empty(n_walkers, dtype=np.bool_),
            np.empty((n_walkers, 3)),
        )
        contact = scratch[6]
        for w in range(n_walkers):
            contact[w] = False
        veff = scratch[7]
        v0 = np.empty((n_walkers, 3))
        ctrl = (inertia, inv_tau, drive, force, torque)
        for k in range(n_steps):
            kd = k if per_step else 0
            for w in range(n_walkers):
                if amp[w] > 0.0:
                    fill_standard_normal(rng[first + w], xi[w])
            _drift_arena(ys, f0, scratch, design, first, ctrl, kd, ring, pair, flags)
            if SCHEME == EULER:
                for w in range(n_walkers):
                    for j in range(size):
                        ys[w, j] += dt * f0[w, j]
                    if inertia[first + w] == 0.0:
                        for j in range(3):
                            ys[w, 3 + j] = veff[w, j]
            elif SCHEME == SYMPLECTIC:
                for w in range(n_walkers):
                    momentum = inertia[first + w] > 0.0
                    for j in range(3):
                        if momentum:  # velocity first, then the pose moves with the new one
                            ys[w, 3 + j] += dt * f0[w, 3 + j]
                            ys[w, j] += dt * ys[w, 3 + j]
                        else:
                            ys[w, j] += dt * f0[w, j]
                            ys[w, 3 + j] = veff[w, j]
                    for j in range(6, size):
                        ys[w, j] += dt * f0[w, j]
            else:
                for w in range(n_walkers):
                    for j in range(3):
                        v0[w, j] = veff[w, j]
                for w in range(n_walkers):
                    for j in range(size):
                        ystar[w, j] = ys[w, j] + dt * f0[w, j]
                    for i in range(n):
                        ystar[w, 6 + i] += amp[w] * xi[w, i]
                    _reflect_bistable(ystar, w, 6, design[2])
                _drift_arena(ystar, f1, scratch, design, first, ctrl, kd, ring, pair, flags)
                for w in range(n_walkers):
                    for j in range(size):
                        ys[w, j] += 0.5 * dt * (f0[w, j] + f1[w, j])
                    if inertia[first + w] == 0.0:
                        for j in range(3):
                            ys[w, 3 + j] = 0.5 * (v0[w, j] + veff[w, j])
            diverged = False
            for w in range(n_walkers):
                if amp[w] > 0.0:
                    for i in range(n):
                        ys[w, 6 + i] += amp[w] * xi[w, i]
                _reflect_bistable(ys, w, 6, design[2])
                finite = True
                for j in range(6):
                    if not math.isfinite(ys[w, j]):
                        finite = False
                speed2 = ys[w, 3] * ys[w, 3] + ys[w, 4] * ys[w, 4]
                dist2 = ys[w, 0] * ys[w, 0] + ys[w, 1] * ys[w, 1]
                if not finite or speed2 > SPEED_LIMIT**2 or dist2 > escape_radius**2:
                    status[first + w] = k + 1
                    diverged = True
            if diverged:
                break
            if record_every > 0 and (k + 1) % record_every == 0:
                r = (k + 1) // record_every - 1
                for w in range(n_walkers):
                    for j in range(6):
                        records[first + w, r, j] = ys[w, j]
                    records[first + w, r, 6] = 1.0 if contact[w] else 0.0
                    contact[w] = False


# ----------------------------------------------------------------------------------------------
# One compiled kernel per dimension, scheme, unit mix and threading
# ----------------------------------------------------------------------------------------------

#: The integration scheme a compiled copy of the templates above runs (:func:`compiled_kernel`
#: fixes it in each copy; numba drops the other schemes' branches).
SCHEME = EULER
#: The units of the design a copy is compiled for: ``POLAR`` (all polar), ``BISTABLE`` (all
#: bistable) or ``MIXED`` (per-unit ``kinds``); a pure design compiles one unit model only.
MIXED = 2
UNITS = MIXED

_UNIT_NAMES = {POLAR: "polar", BISTABLE: "bistable", MIXED: "mixed"}
#: The helpers that read :data:`UNITS` (and those that call them), callees first: each kernel
#: copy compiles its own copies of them.
_UNIT_HELPERS = {
    1: (_reflect_bistable, _drift_1d),
    2: (_reflect_bistable, _frame_2d, _rates_2d, _drift_arena),
}


def unit_mix(kinds: np.ndarray) -> int:
    """``POLAR`` or ``BISTABLE`` when every unit of ``kinds`` is that kind, else ``MIXED``."""
    kinds = np.asarray(kinds)
    if kinds.size and np.all(kinds == POLAR):
        return POLAR
    if kinds.size and np.all(kinds == BISTABLE):
        return BISTABLE
    return MIXED


@functools.cache
def compiled_kernel(dim: int, scheme: str, units: int, parallel: bool) -> Callable[..., None]:
    """The kernel advancing ``dim``-D systems with ``scheme``, serial or threaded over systems.

    A copy of ``_advance_1d_impl`` / ``_advance_2d_impl`` (and of its helpers that depend on
    the units) with :data:`SCHEME` and :data:`UNITS` fixed
    (:func:`~cilia_envs.physics.specialise.named_copy`): a scene compiles only its own scheme
    and unit model, which cut the 2D env's cold first step by about 0.7 s and the 1D env's by
    0.5 s. Compiled on first call and cached on disk; one dispatcher per process and key.

    numba keys a cached compilation on the function's name, not on the compile options, so a
    serial and a ``parallel=True`` dispatcher of one function would share cache files (one
    process's parallel code was loaded by another's serial dispatcher and crashed): each copy
    has its own name, ``advance_{dim}d_{scheme}_{units}_{serial|parallel}``.

    Args:
        dim: 1 (Eqs. rigid_1D) or 2 (Eqs. rigid_2D).
        scheme: ``"euler"``, ``"heun"`` or ``"symplectic"``
            (:data:`~cilia_envs.physics.schemes.SCHEMES`).
        units: ``POLAR``, ``BISTABLE`` or ``MIXED`` (:func:`unit_mix` of the design's kinds);
            a pure value with units of the other kind gives wrong results, so let
            :func:`unit_mix` choose it.
        parallel: threads over systems (``prange``) when true. The first threaded copy starts
            numba's thread pool with the package's wait policy
            (:func:`~cilia_envs.physics.threads.apply`: threads out of work sleep instead of
            spinning, which stalled the threaded kernel beside other jobs); the systems are
            split evenly over numba's threads, and every system's result is the same bits
            serial, with one thread or with several.
    """
    if dim not in (1, 2):
        raise ValueError(f"dim must be 1 or 2, got {dim!r}")
    if units not in _UNIT_NAMES:
        raise ValueError(f"units must be one of {sorted(_UNIT_NAMES)}, got {units!r}")
    code = scheme_code(scheme)
    suffix = f"{dim}d_{scheme}_{_UNIT_NAMES[units]}"
    fixed: dict[str, object] = {"SCHEME": code, "UNITS": units}
    for helper in _UNIT_HELPERS[dim]:
        name = helper.__name__
        fixed[name] = register_jitable(named_copy(helper, f"{name}_{suffix}", **fixed))
    impl = _advance_1d_impl if dim == 1 else _advance_2d_impl
    if parallel:
        threads.apply()  # before numba's pool starts: compiling or loading this copy starts it
    name = f"advance_{suffix}_{'parallel' if parallel else 'serial'}"
    return njit(cache=True, parallel=bool(parallel))(named_copy(impl, name, **fixed))


# ----------------------------------------------------------------------------------------------
# The kernels' arguments, by name: one record per kernel family
# ----------------------------------------------------------------------------------------------
# The fields are the parameters of the kernel itself, so the record cannot disagree with it.
# :meth:`~cilia_envs.physics.active_solid.ActiveSolid.kernel_args` builds it (the one place
# that lists where each argument comes from); ``kernel(*args)`` calls it.

#: Arguments of ``advance_1d_*`` (the parameters of ``_advance_1d_impl``, in order).
Advance1DArgs = namedtuple("Advance1DArgs", tuple(inspect.signature(_advance_1d_impl).parameters))
#: Arguments of ``advance_2d_*`` (the parameters of ``_advance_2d_impl``, in order).
Advance2DArgs = namedtuple("Advance2DArgs", tuple(inspect.signature(_advance_2d_impl).parameters))
