"""Compiled (numba) kernels of the single-cilium chain, batched over B systems.

Arrays, all float64: positions ``X`` and velocities ``V`` of shape (B, N, 2) with columns (x, z)
in m and m/s, node 0 at the base (top body) and node N-1 at the tip; times ``t`` (B,) in s;
plate amplitudes ``amp`` (B,) in m. The model constants travel in a :class:`ChainConsts` tuple
built by :func:`chain_consts`.

Equation of motion (SI Eq. motion), for every node i,

    m_i r_i'' = F_lin,i + F_tor,i + F_ground,i + F_wall,i - m_i g e_z - c_damp r_i',

with node 0 slaved to node 1 (x_0 = x_1, z_0 = z_1 + L_seg, r_0' = r_1'): the pair moves as one
translating top body of mass m_0 + m_1 + m_load under the sum of their forces and the load
-(m_load g + F_load) e_z. The kernels below hold the conservative part (shared by the ODE
right-hand side and the time stepper), the explicit right-hand side for ``solve_ivp``, and the
fixed-step semi-implicit scheme. They use numba's ``error_model="numpy"``: a division by zero
(two nodes on top of each other) gives inf or NaN, which the divergence check reports, instead
of an exception from inside the kernel.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from cilia_envs.physics.cilium.params import CiliumParams
from cilia_envs.physics.status import HELD

#: Divergence codes written by :func:`advance` (0 = fine).
DIVERGED_NONFINITE = 1
DIVERGED_STRETCH = 2
#: A segment longer than this many rest lengths, or shorter than its inverse, is divergence.
MAX_STRETCH = 20.0
#: Newton iterations allowed for the implicit friction of one node (converges in about 5).
_NEWTON_MAX = 40


class ChainConsts(NamedTuple):
    """Model constants in the form the kernels take (see :class:`CiliumParams` for meaning)."""

    m: np.ndarray  # (N,) kg, nodal masses
    k_s: np.ndarray  # (N-1,) N/m
    k_b: np.ndarray  # (N,) N m/rad
    seg: float  # L_seg, m
    g: float
    omega: float  # 2 pi f, rad/s
    z0: float
    k_N: float  # noqa: N815 (the paper's symbol)
    mu_g: float
    beta: float  # friction_reg, s/m
    set_valued: bool  # friction_law == "set-valued": exact Coulomb stick-slip
    c_damp: float
    load_mass: float
    load_force: float
    k_W: float  # noqa: N815 (the paper's symbol)
    half_track: float
    walls: bool


def chain_consts(p: CiliumParams) -> ChainConsts:
    """Collect the constants of ``p`` for the kernels."""
    return ChainConsts(
        m=p.node_masses,
        k_s=p.k_s,
        k_b=p.k_b,
        seg=p.segment_length,
        g=p.g,
        omega=2.0 * math.pi * p.frequency,
        z0=p.z0,
        k_N=p.k_N,
        mu_g=p.mu_g,
        beta=p.friction_reg,
        set_valued=p.friction_law == "set-valued",
        c_damp=p.c_damp,
        load_mass=p.load_mass,
        load_force=p.load_force,
        k_W=p.k_W,
        half_track=0.5 * p.track_length,
        walls=p.walls,
    )


@numba.njit(cache=True, error_model="numpy")
def conservative_forces(X, t, amp, c, F, FN):  # noqa: D417 (numba kernel, Args below)
    """Forces of one system that depend on positions only; writes ``F`` (N, 2) and ``FN`` (N,).

    Args:
        X: (N, 2) node positions, m.
        t: time, s; amp: plate amplitude A, m; c: :class:`ChainConsts`.
        F: (N, 2) output, N: axial springs, exact bending gradient, gravity, ground penalty
            k_N (z_ground - z_i)^+, the load on node 0 and the wall penalty on node 1.
        FN: (N,) output, N: ground normal force on each node (0 off contact).
    """
    n = X.shape[0]
    for i in range(n):
        F[i, 0] = 0.0
        F[i, 1] = -c.m[i] * c.g
    F[0, 1] -= c.load_mass * c.g + c.load_force
    # Axial springs: f_ij = -k_s (|d| - L_seg) d / |d| on node i, opposite on j (SI Eq. linear).
    for j in range(n - 1):
        dx = X[j + 1, 0] - X[j, 0]
        dz = X[j + 1, 1] - X[j, 1]
        d = math.sqrt(dx * dx + dz * dz)
        f = c.k_s[j] * (d - c.seg) / d
        F[j, 0] += f * dx
        F[j, 1] += f * dz
        F[j + 1, 0] -= f * dx
        F[j + 1, 1] -= f * dz
    # Torsional springs: E_b = k_b phi^2 / 2 with phi the turning angle at node i (0 when
    # straight; phi = theta - pi wrapped to (-pi, pi], theta the SI's atan2 angle), F = -dE_b/dr.
    for i in range(1, n - 1):
        kb = c.k_b[i]
        if kb == 0.0:
            continue
        ax = X[i, 0] - X[i - 1, 0]
        az = X[i, 1] - X[i - 1, 1]
        bx = X[i + 1, 0] - X[i, 0]
        bz = X[i + 1, 1] - X[i, 1]
        phi = math.atan2(ax * bz - az * bx, ax * bx + az * bz)
        qa = ax * ax + az * az
        qb = bx * bx + bz * bz
        # d phi / d r_{i-1} = perp(a) / |a|^2, d phi / d r_{i+1} = perp(b) / |b|^2, perp = (-z, x)
        s = -kb * phi
        gax, gaz = -az / qa, ax / qa
        gbx, gbz = -bz / qb, bx / qb
        F[i - 1, 0] += s * gax
        F[i - 1, 1] += s * gaz
        F[i + 1, 0] += s * gbx
        F[i + 1, 1] += s * gbz
        F[i, 0] -= s * (gax + gbx)
        F[i, 1] -= s * (gaz + gbz)
    # Ground penalty on the vibrating plate z_ground(t) = A sin(omega t) + z0.
    zg = amp * math.sin(c.omega * t) + c.z0
    for i in range(n):
        pen = zg - X[i, 1]
        if pen > 0.0:
            FN[i] = c.k_N * pen
            F[i, 1] += FN[i]
        else:
            FN[i] = 0.0
    if c.walls:
        x1 = X[1, 0]
        if x1 < -c.half_track:
            F[1, 0] += c.k_W * (-c.half_track - x1)
        elif x1 > c.half_track:
            F[1, 0] -= c.k_W * (x1 - c.half_track)


@numba.njit(cache=True, error_model="numpy")
def _friction(v, fn, c):
    """Regularised Coulomb friction -mu_g F_N (1 - exp(-beta |v|)) sgn(v), N.

    The right-hand side of the ODE solvers always uses this law (a set-valued one has no
    single-valued right-hand side; :func:`~cilia_envs.physics.cilium.simulate.simulate_ivp`
    refuses it).
    """
    if v == 0.0 or fn == 0.0:
        return 0.0
    mag = c.mu_g * fn * (1.0 - math.exp(-c.beta * abs(v)))
    return -mag if v > 0.0 else mag


@numba.njit(cache=True, error_model="numpy")
def rhs(y, t, amp, c, X, F, FN, dy):  # noqa: D417 (numba kernel, Args below)
    """Explicit right-hand side dy/dt of one system in reduced coordinates (writes ``dy``).

    Args:
        y: (4 (N-1),) state: x, z of nodes 1..N-1, then their velocities (node 0 is implied).
        t: time, s; amp: plate amplitude, m; c: :class:`ChainConsts`.
        X, F: (N, 2) and FN (N,) work arrays.
        dy: (4 (N-1),) output.
    """
    n = X.shape[0]
    nf = n - 1
    for k in range(nf):
        X[k + 1, 0] = y[2 * k]
        X[k + 1, 1] = y[2 * k + 1]
    X[0, 0] = X[1, 0]
    X[0, 1] = X[1, 1] + c.seg
    conservative_forces(X, t, amp, c, F, FN)
    for k in range(nf):
        i = k + 1
        vx = y[2 * nf + 2 * k]
        vz = y[2 * nf + 2 * k + 1]
        fx = F[i, 0]
        fz = F[i, 1]
        fn = FN[i]
        if i == 1:  # the top body carries node 0 as well
            m = c.m[0] + c.m[1] + c.load_mass
            damp = 2.0 * c.c_damp
            fx += F[0, 0]
            fz += F[0, 1]
            fn += FN[0]
        else:
            m = c.m[i]
            damp = c.c_damp
        fx += _friction(vx, fn, c) - damp * vx
        fz -= damp * vz
        dy[2 * k] = vx
        dy[2 * k + 1] = vz
        dy[2 * nf + 2 * k] = fx / m
        dy[2 * nf + 2 * k + 1] = fz / m


@numba.njit(cache=True, error_model="numpy")
def implicit_friction_velocity(p, a, d, beta, set_valued):
    """The new tangential velocity of a node under backward-Euler friction and damping, m/s.

    Solves ``a v - p = -d f(v)`` for v, with ``a = m + dt c`` (kg) and ``d = dt mu_g F_N``
    (N s) >= 0 and ``p`` (kg m/s) the explicit momentum ``m v^n + dt F_x``:

    * regularised law (``set_valued`` False), ``f(v) = (1 - exp(-beta |v|)) sgn(v)``: the left
      side ``a v + d f(v)`` is odd and increasing, so the root is unique and has the sign of
      ``p``; for u = |v| it is concave, so Newton from u = 0 increases monotonically to the root
      without overshooting;
    * set-valued Coulomb law, ``f(v) in Sgn(v)`` with ``Sgn(0) = [-1, 1]``: the exact solution
      of the inclusion ``p - a v in d Sgn(v)``, ``v = sgn(p) max(|p| - d, 0) / a``. The node
      sticks (``v = 0`` exactly, friction impulse ``p`` with ``|p| <= d``) when the impulse of
      the other forces fits inside the friction cone, and otherwise slides with the full
      impulse ``d`` against its motion, so friction never does positive work.
    """
    if p == 0.0:
        return 0.0
    target = abs(p)
    if set_valued:
        u = max(target - d, 0.0) / a
        return u if p > 0.0 else -u
    if d == 0.0:  # off the plate: the Newton loop below without its exp (d (1 - e) is 0),
        u = target / a  # the same two steps, so the same bits; the second only corrects
        if u > 1e-13 * u + 1e-300:  # the rounding of the first
            u -= (a * u - target) / a
        return u if p > 0.0 else -u
    u = 0.0
    for _ in range(_NEWTON_MAX):
        e = math.exp(-beta * u)
        h = a * u + d * (1.0 - e) - target
        step = h / (a + d * beta * e)
        u -= step
        if abs(step) <= 1e-13 * u + 1e-300:
            break
    return u if p > 0.0 else -u


@numba.njit(cache=True, error_model="numpy")
def check_state(X, V, seg):
    """0 when the state is finite with every segment within the stretch bounds, else a code."""
    n = X.shape[0]
    for i in range(n):
        for k in range(2):
            if not (math.isfinite(X[i, k]) and math.isfinite(V[i, k])):
                return DIVERGED_NONFINITE
    for j in range(n - 1):
        dx = X[j + 1, 0] - X[j, 0]
        dz = X[j + 1, 1] - X[j, 1]
        d = math.sqrt(dx * dx + dz * dz)
        if d > MAX_STRETCH * seg or d * MAX_STRETCH < seg:
            return DIVERGED_STRETCH
    return 0


@numba.njit(cache=True, error_model="numpy")
def advance(X, V, t, amp, c, dt, n_steps, stride, rec_top, rec_chain, status, steps_done):
    """Advance B systems by ``n_steps`` fixed steps of the semi-implicit scheme, in place.

    One step (first order, symplectic Euler for the conservative forces):

        p_i     = m_i v_i^n + dt F_i(r^n, t^n)
        v_z^n+1 = p_z / (m_i + dt c_i)
        v_x^n+1 solves (m_i + dt c_i) v + dt mu_g F_N,i (1 - exp(-beta |v|)) sgn(v) = p_x
                (set-valued law: p_x - (m_i + dt c_i) v in dt mu_g F_N,i Sgn(v), exact stick)
        r^n+1   = r^n + dt v^n+1,  then r_0 = r_1 + L_seg e_z, v_0 = v_1,

    where node 1 stands for the top body (mass m_0 + m_1 + m_load, damping 2 c_damp, the forces
    and normal reactions of nodes 0 and 1 summed). Friction and damping are backward Euler
    (:func:`implicit_friction_velocity`), so the stiff stick phase needs no small step; the
    explicit limit is set by the axial springs.

    Args:
        X: (B, N, 2) positions, m, updated in place.
        V: (B, N, 2) velocities, m/s, updated in place.
        t: (B,) times, s, updated in place (t0 + k dt, without accumulated rounding).
        amp: (B,) plate amplitudes A, m (the control).
        c: :class:`ChainConsts`.
        dt: step, s.
        n_steps: steps to take.
        stride: record every ``stride`` steps (the state after steps stride, 2 stride, ...).
        rec_top: (B, n_steps // stride, 4) output: x, z, v_x, v_z of the top body.
        rec_chain: (B, n_steps // stride, N, 2) output positions, or shape (B, 0, N, 2) to skip.
        status: (B,) output, 0 or a ``DIVERGED_*`` code; a diverged system stops there. On
            entry, :data:`~cilia_envs.physics.status.HELD` holds a system: it is not
            advanced, and its status, records and state are left as they are.
        steps_done: (B,) output, steps taken (the step of detection for a diverged system;
            0 for a held one).
    """
    B, n, _ = X.shape
    F = np.empty((n, 2))
    FN = np.empty(n)
    keep_chain = rec_chain.shape[1] > 0
    m_top = c.m[0] + c.m[1] + c.load_mass
    for b in range(B):
        if status[b] == HELD:
            steps_done[b] = 0
            continue
        t0 = t[b]
        status[b] = 0
        steps_done[b] = n_steps
        Xb = X[b]
        Vb = V[b]
        for step in range(n_steps):
            conservative_forces(Xb, t0 + step * dt, amp[b], c, F, FN)
            F[1, 0] += F[0, 0]
            F[1, 1] += F[0, 1]
            FN[1] += FN[0]
            for i in range(1, n):
                if i == 1:
                    m = m_top
                    a = m + dt * 2.0 * c.c_damp
                else:
                    m = c.m[i]
                    a = m + dt * c.c_damp
                Vb[i, 1] = (m * Vb[i, 1] + dt * F[i, 1]) / a
                Vb[i, 0] = implicit_friction_velocity(
                    m * Vb[i, 0] + dt * F[i, 0], a, dt * c.mu_g * FN[i], c.beta, c.set_valued
                )
                Xb[i, 0] += dt * Vb[i, 0]
                Xb[i, 1] += dt * Vb[i, 1]
            Xb[0, 0] = Xb[1, 0]
            Xb[0, 1] = Xb[1, 1] + c.seg
            Vb[0, 0] = Vb[1, 0]
            Vb[0, 1] = Vb[1, 1]
            done = step + 1
            if done % stride == 0 or done == n_steps:
                code = check_state(Xb, Vb, c.seg)
                if code != 0:
                    status[b] = code
                    steps_done[b] = done
                    break
                if done % stride == 0:
                    r = done // stride - 1
                    rec_top[b, r, 0] = Xb[1, 0]
                    rec_top[b, r, 1] = Xb[1, 1]
                    rec_top[b, r, 2] = Vb[1, 0]
                    rec_top[b, r, 3] = Vb[1, 1]
                    if keep_chain:  # element by element: an array assignment compiles
                        for i in range(n):  # numba's broadcast checks (seconds at first use)
                            rec_chain[b, r, i, 0] = Xb[i, 0]
                            rec_chain[b, r, i, 1] = Xb[i, 1]
        t[b] = t0 + steps_done[b] * dt
