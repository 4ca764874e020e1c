"""Fixed-step stochastic schemes used by the compiled kernels, and their stability limits.

Both schemes treat the noise as additive (it is, in every model here: it enters the unit
angles ``theta_i`` and polarizations ``m_i`` with a constant amplitude ``sqrt(2 D / tau_n)``):

* ``"euler"`` — Euler–Maruyama, the SI's scheme (``dt = 1e-2``):
  ``y_{n+1} = y_n + dt f(y_n) + g dW_n``. Weak and strong order 1; deterministic order 1.
* ``"heun"`` — stochastic Heun (trapezoidal predictor–corrector with the same increment):
  ``y* = y_n + dt f(y_n) + g dW_n``, ``y_{n+1} = y_n + dt/2 [f(y_n) + f(y*)] + g dW_n``.
  Deterministic order 2; for additive noise strong order 1 and weak order 2.
* ``"symplectic"`` — symplectic (semi-implicit) Euler for the momentum: the velocities
  ``V, omega`` take the Euler step, then the pose ``X, Y, phi`` moves with the *new*
  velocities, ``x_{n+1} = x_n + dt v_{n+1}``; the unit angles and polarizations take the Euler
  step with ``V_n`` and the same noise. One drift evaluation per step, as Euler; weak and strong
  order 1. For ``M = 0`` (no momentum) it is Euler.

The velocity relaxation ``M V' = F - V`` has the amplification factor ``1 - z`` (Euler) or
``1 - z + z^2/2`` (Heun) per step, ``z = dt / M``; both stay below 1 in modulus only for
``dt < 2 M``. The alignment ``theta' = -(V/tau_n) sin theta`` adds ``dt |V| / tau_n < 2``.

A walker pressed against the WCA ring of the arena adds a third limit (:func:`contact_step_limit`):
linearised about the contact, the normal coordinate obeys ``M x'' + x' + k x = 0`` with ``k`` the
contact stiffness, whose eigenvalues ``lambda`` solve ``M lambda^2 + lambda + k = 0`` (``lambda =
-k`` for ``M = 0``). A step ``dt`` is linearly stable when every ``|R(dt lambda)| < 1``, ``R(z) =
1 + z`` (Euler) or ``1 + z + z^2/2`` (Heun). For Euler this reads ``dt k < 1`` when the contact
oscillates (``4 M k > 1``), ``dt < 4 M / (1 + sqrt(1 - 4 M k))`` otherwise, ``dt k < 2`` for
``M = 0``. The WCA force steepens as it is pressed, so ``k`` grows with the load the drive pushes
into the ring (:meth:`~cilia_envs.physics.boundaries.DiskArena.contact_stiffness`): this is the
limit a strong drive (large Gamma) or a coarse ``dt`` breaks.

Symplectic Euler on the same contact has the step matrix of :func:`symplectic_step_matrix`,
whose determinant ``1 - dt/M`` is below 1: it contracts phase-space area and never gains
energy, and it is stable up to ``dt = (sqrt(1 + 4 M k) - 1) / k``, about ``2 sqrt(M / k)``: for
the walkers' stiff WCA contacts (``M = 4``, ``k`` = 80 at Gamma = 6) 35 times Euler's ``1 / k``.

An inertial walker (``M > 0``) also *hits* the ring: arriving at speed ``V`` it presses deeper
than its static load, to a stiffness ``k_imp`` (:meth:`~cilia_envs.physics.boundaries.DiskArena.
impact_stiffness`). Euler gains energy on an under-resolved oscillation (``|1 + z|^2 = 1 - dt/M +
dt^2 k/M`` per step): over one contact, ``pi / (omega dt)`` steps with ``omega = sqrt(k_imp/M)``,
the energy grows by ``exp(pi omega dt)``. Between bounces friction takes it back, by
``exp(-2 T / M)`` over the flight ``T`` across the arena. A walker whose bounces gain more than
the flights lose leaves faster than it came, bounce after bounce, and escapes the ring: that is
the divergence seen. :func:`impact_step_limit` asks the gain to be at most half the loss,
``pi omega dt <= T / M`` (``docs/physics.md``: the measured onset lies at 1.5-2 times that step).
Symplectic Euler has no such gain; its impact bound is the linear one at ``k_imp``
(:meth:`~cilia_envs.physics.active_solid.ActiveSolid.contact_step_limit`).
"""

from __future__ import annotations

import math

import numpy as np

from cilia_envs.validation import check_positive

#: Scheme names and the integer codes the kernels take.
SCHEMES: dict[str, int] = {"euler": 0, "heun": 1, "symplectic": 2}

#: Deterministic order of accuracy of each scheme (checked by the convergence tests).
ORDER: dict[str, int] = {"euler": 1, "heun": 2, "symplectic": 1}


def scheme_code(name: str) -> int:
    """Integer code of a scheme name; ``ValueError`` listing the allowed names otherwise."""
    try:
        return SCHEMES[name]
    except KeyError:
        raise ValueError(f"scheme must be one of {sorted(SCHEMES)}, got {name!r}") from None


def check_step_stability(dt: float, inertia: float, tau_n: float, max_speed: float) -> None:
    """Raise ``ValueError`` if ``dt`` breaks the linear stability limits above.

    Args:
        dt: time step (units of ``l0 / V0``).
        inertia: ``M`` (0 = overdamped: no velocity relaxation to resolve).
        tau_n: alignment time ``tau_n``.
        max_speed: largest speed the active and external forces can produce (``V0``).
    """
    if inertia > 0 and dt >= 2.0 * inertia:
        raise ValueError(
            f"dt = {dt} is unstable for inertia M = {inertia}: explicit schemes need "
            f"dt < 2 M = {2 * inertia} (use inertia=0 for the overdamped limit)"
        )
    if max_speed > 0 and dt * max_speed / tau_n >= 2.0:
        raise ValueError(
            f"dt = {dt} is unstable for tau_n = {tau_n} at speed {max_speed:g}: the alignment "
            f"needs dt < 2 tau_n / speed = {2 * tau_n / max_speed:g}"
        )
    check_positive("dt", dt)


def _amplification(z: np.ndarray, scheme: str) -> np.ndarray:
    """``|R(z)|`` of one step of the scheme on ``y' = lambda y``, ``z = dt lambda``."""
    return np.abs(1.0 + z) if scheme == "euler" else np.abs(1.0 + z + 0.5 * z * z)


def contact_step_limit(inertia: float, stiffness: float, scheme: str = "euler") -> float:
    """Largest ``dt`` at which the linearised contact ``M x'' + x' + k x = 0`` is stable.

    Args:
        inertia: ``M`` (>= 0; 0 = overdamped, ``x' = -k x``).
        stiffness: ``k`` (>= 0, per unit friction: units of ``V0 / l0``).
        scheme: ``"euler"`` or ``"heun"``.

    Returns:
        The step (units of ``l0 / V0``) below which every ``|R(dt lambda)| < 1``; ``inf`` for
        ``k = 0`` and ``M = 0``. Found by bracketing and bisection on the exact amplification.
    """
    scheme_code(scheme)
    if scheme == "symplectic" and inertia > 0:
        return _symplectic_contact_limit(inertia, stiffness)
    if inertia > 0:
        lam = np.roots([inertia, 1.0, stiffness]).astype(complex)
    elif stiffness > 0:
        lam = np.array([-stiffness], dtype=complex)
    else:
        return math.inf

    def stable(dt: float) -> bool:
        return bool(np.all(_amplification(dt * lam, scheme) < 1.0))

    hi = 4.0 / float(np.max(np.abs(lam)))  # both regions lie within |z| <= 2 (Euler), 2 (Heun)
    lo = 0.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def symplectic_step_matrix(inertia: float, stiffness: float, dt: float) -> np.ndarray:
    """One symplectic-Euler step of ``M x'' + x' + k x = 0`` on ``(x, v)``, ``M > 0``.

    ``v_{n+1} = v_n + dt (-k x_n - v_n) / M``, then ``x_{n+1} = x_n + dt v_{n+1}``.
    """
    a = dt / inertia
    return np.array(
        [[1.0 - a * dt * stiffness, dt * (1.0 - a)], [-a * stiffness, 1.0 - a]], dtype=float
    )


def _symplectic_contact_limit(inertia: float, stiffness: float) -> float:
    """Largest ``dt`` keeping both eigenvalues of :func:`symplectic_step_matrix` inside 1.

    The determinant is ``1 - dt/M`` (the step contracts phase-space area: unlike Euler it
    never gains energy on an oscillation) and the trace ``2 - dt/M - dt^2 k/M``. Both
    eigenvalues lie inside the unit circle for ``dt < 2 M`` and ``trace > -(1 + det)``, i.e.
    ``k dt^2 + 2 dt - 4 M < 0``: ``dt < (sqrt(1 + 4 M k) - 1) / k``, about ``2 sqrt(M / k)``
    for a stiff contact (Euler's ``dt < 1 / k`` is ``2 sqrt(M k)`` times smaller).
    """
    if stiffness <= 0:
        return 2.0 * inertia
    return min(2.0 * inertia, (math.sqrt(1.0 + 4.0 * inertia * stiffness) - 1.0) / stiffness)


def impact_step_limit(inertia: float, stiffness: float, flight: float) -> float:
    """Largest ``dt`` at which an impact's Euler energy gain is half the flight's friction loss.

    Args:
        inertia: ``M`` (>= 0); 0: no momentum, no impact (``inf``).
        stiffness: ``k_imp`` at the impact's deepest point (per unit friction).
        flight: ``T``, time between two impacts (``l0 / V0``): the arena crossed at the speed.

    Returns:
        ``T / (pi M omega)``, ``omega = sqrt(k_imp / M)``: ``pi omega dt`` (the log energy gain
        of one contact) is at most ``T / M``, half the ``2 T / M`` friction takes in the flight.
    """
    if inertia <= 0 or stiffness <= 0:
        return math.inf
    return flight / (math.pi * inertia * math.sqrt(stiffness / inertia))


def round_down(value: float, digits: int = 4) -> float:
    """``value`` cut (not rounded) to ``digits`` significant digits, so that a printed bound passes.

    Error messages quote the largest value allowed; cutting instead of rounding keeps the
    quoted number on the allowed side of the bound.
    """
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(value)))
    return math.floor(value * scale) / scale
