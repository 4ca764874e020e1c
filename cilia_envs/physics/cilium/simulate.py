"""Initial states and time integration of the single-cilium chain (fast and reference methods).

Two families of methods integrate the same equations of motion (see :mod:`.kernels`):

* ``"semi-implicit"``: the compiled fixed-step scheme of :func:`.kernels.advance`, batched over
  B systems (production use);
* ``"rk45-paper"``: the paper's method, :class:`scipy.integrate.RK45` with rtol 1e-8, atol 1e-10
  on the NumPy right-hand side of :mod:`.reference` (slow: about a minute per simulated second).
  :func:`simulate_ivp` runs any scipy solver and tolerance, on the NumPy or the compiled
  right-hand side (``rhs="numba"``), for the work-precision benchmark.

Both record the top body (x, z, v_x, v_z) at ``t = k record_dt`` (k = 0, 1, ..., the initial
state included) and stop with :class:`~cilia_envs.errors.SimulationDiverged`, never with NaN.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Literal

import numpy as np

from cilia_envs.errors import SimulationDiverged
from cilia_envs.physics.cilium import kernels
from cilia_envs.physics.cilium.params import CiliumParams
from cilia_envs.physics.cilium.reference import full_positions, make_rhs
from cilia_envs.validation import check_choice, check_int, check_positive, check_real, fail

Method = Literal["semi-implicit", "rk45-paper"]
#: Default step of the fast scheme, s (see docs/cilium.md for the work-precision study).
DEFAULT_DT = 1.25e-5

#: The ``scipy.integrate`` solver classes :func:`simulate_ivp` accepts, by name. scipy.integrate
#: is imported only when one runs (it is most of the cost of importing the cilium env).
_SOLVERS = ("RK45", "DOP853", "RK23", "Radau", "BDF", "LSODA")
_REASONS = {
    kernels.DIVERGED_NONFINITE: "non-finite position or velocity",
    kernels.DIVERGED_STRETCH: f"a segment left [1/{kernels.MAX_STRETCH:g}, "
    f"{kernels.MAX_STRETCH:g}] rest lengths",
}


@dataclasses.dataclass(frozen=True)
class CiliumState:
    """State of B cilia: positions ``X`` (B, N, 2) m, velocities ``V`` (B, N, 2) m/s, ``t`` (B,) s.

    Node 0 is always consistent with node 1 (x_0 = x_1, z_0 = z_1 + L_seg, v_0 = v_1).
    """

    #: The arrays a saved env state holds (``cilia_envs.envs.state``).
    STATE_FIELDS = ("X", "V", "t")

    X: np.ndarray
    V: np.ndarray
    t: np.ndarray

    @property
    def batch(self) -> int:
        """B, number of systems."""
        return self.X.shape[0]

    def copy(self) -> CiliumState:
        """An independent copy (the fast kernel updates its arrays in place)."""
        return CiliumState(self.X.copy(), self.V.copy(), self.t.copy())


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """Recorded output of :func:`simulate`.

    Attributes:
        params: the model parameters.
        gamma: (B,) peak plate acceleration Gamma of each system, in g.
        method: integration method; ``dt``: its fixed step (s), or None for adaptive ones.
        t: (n_rec,) record times, s (the first is the initial time).
        top: (B, n_rec, 4) top-body x (m), z (m), v_x (m/s), v_z (m/s).
        chain: (B, n_rec, N, 2) node positions (m), or None when not requested.
        steps: (B,) integration steps taken.
        wall_seconds: wall-clock time of the integration, s.
        final: the state at the last record.
    """

    params: CiliumParams
    gamma: np.ndarray
    method: str
    dt: float | None
    t: np.ndarray
    top: np.ndarray
    chain: np.ndarray | None
    steps: np.ndarray
    wall_seconds: float
    final: CiliumState


def initial_state(
    p: CiliumParams, batch: int = 1, *, rng: np.random.Generator | None = None, bow: float = 1e-3
) -> CiliumState:
    """B straight, vertical cilia at rest in the middle of the track, tip on the plate (SI S5).

    A perfectly straight chain never buckles (every x-force is exactly zero), so each one gets a
    small bow x_i = bow L u sin(pi s_i / L), s_i the distance of node i from the base; u is drawn
    uniformly in [-1, 1] from ``rng`` (its sign picks the buckling direction), or u = 1 when
    ``rng`` is None. The tip sits at z = z0, the plate height at t = 0.
    """
    check_int("batch", batch, at_least=1)
    check_real("bow", bow, above=-0.1, below=0.1)
    n, seg = p.n_nodes, p.segment_length
    s = np.arange(n) * seg
    u = np.ones(batch) if rng is None else rng.uniform(-1.0, 1.0, batch)
    X = np.empty((batch, n, 2))
    X[:, :, 0] = bow * p.length * u[:, None] * np.sin(np.pi * s / p.length)
    X[:, :, 1] = p.z0 + p.length - s
    X[:, 0, 0] = X[:, 1, 0]
    return CiliumState(X, np.zeros_like(X), np.zeros(batch))


def _gammas(gamma: float | np.ndarray, batch: int) -> np.ndarray:
    g = np.broadcast_to(np.asarray(gamma, dtype=float), (batch,)).copy()
    bad = ~np.isfinite(g) | (g < 0)
    if bad.any():
        fail("gamma", "finite and >= 0", float(g[bad][0]))
    return g


def advance(
    p: CiliumParams,
    state: CiliumState,
    gamma: float | np.ndarray,
    n_steps: int,
    dt: float = DEFAULT_DT,
    *,
    stride: int | None = None,
    record_chain: bool = False,
    status: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Advance ``state`` in place by ``n_steps`` steps of the semi-implicit scheme.

    Args:
        p: parameters.
        state: B systems, updated in place.
        gamma: Gamma (in g) for every system, scalar or (B,) (the control).
        n_steps: number of steps.
        dt: step, s.
        stride: record every ``stride`` steps (default: only the end).
        record_chain: also record every node's position.
        status: (B,) int64 array that receives each system's divergence code (0: fine, else
            ``kernels.DIVERGED_*``); when given, divergence is reported there instead of
            raised (batched callers such as the envs flag it per system).

    Returns:
        (top, chain): (B, n_steps // stride, 4) top-body x, z, v_x, v_z, and
        (B, n_steps // stride, N, 2) positions or None. A diverged system stops where it was
        detected; its later records stay zero.

    Raises:
        SimulationDiverged: a system became non-finite or over-stretched (``status`` None).
    """
    check_positive("dt", dt)
    check_int("n_steps", n_steps, at_least=0)
    stride = max(n_steps, 1) if stride is None else check_int("stride", stride, at_least=1)
    B = state.batch
    g = _gammas(gamma, B)
    _check_finite(state)
    n_rec = n_steps // stride
    top = np.zeros((B, n_rec, 4))
    chain = np.zeros((B, n_rec if record_chain else 0, p.n_nodes, 2))
    flag = status is not None
    if status is None:
        status = np.zeros(B, dtype=np.int64)
    elif status.shape != (B,) or status.dtype != np.int64:
        fail("status", f"a ({B},) int64 array", got=f"{status.shape} {status.dtype}")
    status[:] = 0  # an output here: every system steps (the kernel would hold a HELD one)
    done = np.zeros(B, dtype=np.int64)
    c = kernels.chain_consts(p)
    kernels.advance(
        state.X, state.V, state.t, p.amplitude(g), c, dt, n_steps, stride, top, chain, status, done
    )
    bad = np.flatnonzero(status)
    if bad.size and not flag:
        b = int(bad[0])
        raise SimulationDiverged(
            b,
            int(done[b]),
            f"{_REASONS[int(status[b])]} at t={state.t[b]:.6g} s with Gamma={g[b]:g}, dt={dt:g} s,"
            f" k_N={p.k_N:g} N/m, load_mass={p.load_mass:g} kg, load_force={p.load_force:g} N",
        )
    return top, (chain if record_chain else None)


def _check_finite(state: CiliumState) -> None:
    for name in ("X", "V", "t"):
        if not np.all(np.isfinite(getattr(state, name))):
            fail(f"state.{name}", "finite", got="NaN or inf entries")


def _record_stride(record_dt: float, dt: float) -> int:
    check_positive("dt", dt)
    stride = round(record_dt / dt)
    if stride < 1 or abs(stride * dt - record_dt) > 1e-9 * record_dt:
        fail("record_dt", f"a whole multiple of dt={dt!r}", record_dt)
    return stride


def _top_of(state: CiliumState) -> np.ndarray:
    return np.concatenate([state.X[:, 1, :], state.V[:, 1, :]], axis=1)


def simulate(
    p: CiliumParams,
    gamma: float | np.ndarray,
    duration: float,
    *,
    method: Method = "semi-implicit",
    dt: float = DEFAULT_DT,
    record_dt: float | None = None,
    state: CiliumState | None = None,
    rng: np.random.Generator | None = None,
    record_chain: bool = False,
) -> Trajectory:
    """Simulate B cilia for ``duration`` seconds from ``state`` (default :func:`initial_state`).

    Args:
        p: parameters.
        gamma: Gamma (in g), scalar or (B,); B is taken from ``state`` or from ``gamma``.
        duration: simulated time, s.
        method: ``"semi-implicit"`` (fast, step ``dt``) or ``"rk45-paper"`` (the paper's
            RK45, rtol 1e-8, atol 1e-10, NumPy right-hand side).
        dt: step of the fast scheme, s.
        record_dt: record interval, s (default 1 / (10 f), ten samples per plate period).
        state: initial state (not modified).
        rng: generator for the bow of the default initial state.
        record_chain: also record every node.
    """
    if method == "rk45-paper":
        return simulate_ivp(
            p, gamma, duration, record_dt=record_dt, state=state, rng=rng, record_chain=record_chain
        )
    if method != "semi-implicit":
        fail("method", "'semi-implicit' or 'rk45-paper'", method)
    state, g, record_dt, n_rec = _prepare(p, gamma, duration, record_dt, state, rng)
    stride = _record_stride(record_dt, dt)
    top0 = _top_of(state)
    X0 = state.X.copy()
    times = state.t[0] + record_dt * np.arange(n_rec + 1)
    start = time.perf_counter()
    top, chain = advance(p, state, g, n_rec * stride, dt, stride=stride, record_chain=record_chain)
    wall = time.perf_counter() - start
    if chain is not None:
        chain = np.concatenate([X0[:, None], chain], axis=1)
    return Trajectory(
        params=p,
        gamma=g,
        method=method,
        dt=dt,
        t=times,
        top=np.concatenate([top0[:, None], top], axis=1),
        chain=chain,
        steps=np.full(state.batch, n_rec * stride),
        wall_seconds=wall,
        final=state,
    )


def _prepare(p, gamma, duration, record_dt, state, rng):
    duration = check_positive("duration", duration)
    record_dt = 0.1 / p.frequency if record_dt is None else record_dt
    check_real("record_dt", record_dt, above=0.0, at_most=duration)
    if state is None:
        B = np.asarray(gamma).size
        state = initial_state(p, B, rng=rng)
    else:
        _check_finite(state)
        state = state.copy()
    g = _gammas(gamma, state.batch)
    return state, g, record_dt, round(duration / record_dt)


def simulate_ivp(
    p: CiliumParams,
    gamma: float | np.ndarray,
    duration: float,
    *,
    solver: str = "RK45",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    rhs: Literal["numpy", "numba"] = "numpy",
    max_step: float = 1e-3,
    record_dt: float | None = None,
    state: CiliumState | None = None,
    rng: np.random.Generator | None = None,
    record_chain: bool = False,
) -> Trajectory:
    """Integrate each system with an adaptive scipy solver (default: the paper's RK45).

    The paper's "Delta t = 1e-3 s" is taken as ``max_step`` (the error control keeps the step
    far below it). ``rhs="numba"`` uses the compiled :func:`.kernels.rhs` instead of the NumPy
    one. Only the regularised friction law has a right-hand side (``ValueError`` otherwise).
    Arguments otherwise as in :func:`simulate`.
    """
    check_choice("solver", solver, _SOLVERS)
    if p.friction_law != "regularized":
        fail(
            "friction_law",
            "'regularized' for an ODE solver (a set-valued law needs the semi-implicit "
            "scheme, simulate())",
            p.friction_law,
        )
    check_choice("rhs", rhs, ("numpy", "numba"))
    state, g, record_dt, n_rec = _prepare(p, gamma, duration, record_dt, state, rng)
    n = p.n_nodes
    B = state.batch
    times = state.t[0] + record_dt * np.arange(n_rec + 1)
    top = np.zeros((B, n_rec + 1, 4))
    chain = np.zeros((B, n_rec + 1, n, 2)) if record_chain else None
    steps = np.zeros(B, dtype=np.int64)
    start = time.perf_counter()
    for b in range(B):
        fun = make_rhs(p, g[b]) if rhs == "numpy" else _numba_rhs(p, g[b])
        y0 = np.concatenate([state.X[b, 1:].ravel(), state.V[b, 1:].ravel()])
        ts = times - times[0] + state.t[b]
        ys = _integrate(p, fun, ts, y0, solver, rtol, atol, max_step, b, g[b], steps)
        q = ys[:, : 2 * (n - 1)].reshape(-1, n - 1, 2)
        v = ys[:, 2 * (n - 1) :].reshape(-1, n - 1, 2)
        top[b] = np.concatenate([q[:, 0], v[:, 0]], axis=1)
        if chain is not None:
            chain[b] = [full_positions(p, qk) for qk in q]
        state.X[b] = full_positions(p, q[-1])
        state.V[b] = np.vstack([v[-1, :1], v[-1]])
        state.t[b] = ts[-1]
    wall = time.perf_counter() - start
    return Trajectory(
        params=p,
        gamma=g,
        method=f"{solver.lower()}-{rhs}",
        dt=None,
        t=times,
        top=top,
        chain=chain,
        steps=steps,
        wall_seconds=wall,
        final=state,
    )


def _numba_rhs(p: CiliumParams, gamma: float):
    c = kernels.chain_consts(p)
    amp = float(p.amplitude(gamma))
    X = np.empty((p.n_nodes, 2))
    F = np.empty((p.n_nodes, 2))
    FN = np.empty(p.n_nodes)

    def fun(t: float, y: np.ndarray) -> np.ndarray:
        dy = np.empty_like(y)
        kernels.rhs(y, t, amp, c, X, F, FN, dy)
        return dy

    return fun


def _check_flat(p: CiliumParams, y: np.ndarray) -> int:
    n = p.n_nodes
    X = full_positions(p, y[: 2 * (n - 1)].reshape(n - 1, 2))
    return kernels.check_state(X, np.zeros_like(X), p.segment_length)


def _integrate(p, fun, ts, y0, solver, rtol, atol, max_step, b, gamma, steps):
    """Step a scipy solver through ``ts``; return y at each time, count steps in ``steps[b]``."""
    import scipy.integrate

    integ = getattr(scipy.integrate, solver)(
        fun, ts[0], y0, ts[-1], rtol=rtol, atol=atol, max_step=max_step
    )
    out = np.empty((ts.size, y0.size))
    out[0] = y0
    k = 1
    while k < ts.size:
        msg = integ.step()
        steps[b] += 1
        if integ.status == "failed" or not np.all(np.isfinite(integ.y)):
            raise SimulationDiverged(
                b,
                int(steps[b]),
                f"{solver} failed at t={integ.t:.6g} s with Gamma={gamma:g}: {msg}",
            )
        if code := _check_flat(p, integ.y):
            raise SimulationDiverged(
                b, int(steps[b]), f"{_REASONS[code]} at t={integ.t:.6g} s with Gamma={gamma:g}"
            )
        hi = np.searchsorted(ts, integ.t, side="right")
        if hi > k:
            out[k:hi] = integ.dense_output()(ts[k:hi]).T
            k = hi
    return out
