"""Where the semi-implicit cilium scheme is stable: the step limit and the crushing Gamma.

Two bounds, checked before a run (:func:`check_stability`) so that a configuration that would
diverge is rejected with the numbers instead of ending an episode mid-way:

1. **The crushing Gamma** (a limit of the model, at any step). The plate's amplitude
   ``A = Gamma g / (2 pi f)^2`` must stay below the cilium's length ``L``:

       Gamma < Gamma_crush = L (2 pi f)^2 / g        (38.7 for the default cilium).

   Above it the plate sweeps further than the chain is long, the penalty ground swallows the
   whole chain at every impact and the segments are crushed (stretch outside [1/20, 20]). The
   measured threshold of divergence of the default cilium is Gamma = 41-45 at every step from
   6.25e-6 to 2.5e-5 s (``experiments/cilium_stability.py``): a property of the model, not
   of the step.

2. **The step limit** (a limit of the scheme). The conservative forces are explicit (symplectic
   Euler; friction and damping are implicit), so the linearised chain is stable for
   ``dt < 2 / omega_max``, ``omega_max`` the largest natural frequency of the chain at rest
   (axial springs, bending springs and the ground, the top body's mass at node 1):
   :func:`linear_step_limit`, 8.9e-5 s for the default cilium. Impacts compress the segments
   and stiffen the bending springs (their force grows as a segment shortens), the harder the
   more momentum the top body brings, so the stable step shrinks with the top body's momentum
   at the plate's peak speed, ``P = m_top Gamma g / (2 pi f)``:

       dt <= dt_lin / (1 + P / P_star),        P_star = 6e-4 kg m/s,

   a conservative reading of the measured stability map (``experiments/cilium_stability.py``:
   8 sub-envs, 5 s, half at ``gamma_max``, half at random Gamma; stable / diverged steps in s):

   | reading | Gamma | bound | stable at | diverged at |
   |---|---|---|---|---|
   | default (m_top 0.88 g) | 6 | 6.6e-5 | 8.3e-5 | 1.0e-4 |
   | default | 20 | 4.1e-5 | 6.25e-5 | 8.3e-5 |
   | default | 30 | 3.3e-5 | 5.0e-5 | 6.25e-5 |
   | default | 38 | 2.8e-5 | 3.1e-5 | 4.0e-5 |
   | load-as-mass (m_top 8.3 g) | 2.4 | 3.9e-5 | 8.3e-5 | 1.0e-4 |
   | load-as-mass | 6 | 2.1e-5 | 3.1e-5 | 4.0e-5 |
   | load-as-mass | 20 | 7.6e-6 | 2.5e-5 | 3.1e-5 |

   The edge is ragged: at Gamma 38 one stress run stayed bounded at 4.2e-5 s and another
   diverged at 4.0e-5 s, hence the margin (``P_star`` 1e-3 kg m/s, fitted closer, let 3.8e-5 s
   through there); every step at and below the bound (1, 0.93, 0.85 and 0.75 of it) stayed
   bounded in the cases of the table and at Gamma 38.6.

   The default step, 1.25e-5 s, is 5.3 times inside the bound at Gamma 6.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from cilia_envs.physics.cilium.params import CiliumParams
from cilia_envs.physics.cilium.reference import make_rhs
from cilia_envs.physics.schemes import round_down

#: Top-body momentum at the plate's peak speed that halves the step limit (kg m/s).
IMPACT_MOMENTUM_SCALE = 6e-4
#: Relative size of the finite-difference displacements of the stiffness matrix.
_FD_STEP = 1e-7


def crushing_gamma(p: CiliumParams) -> float:
    """``L (2 pi f)^2 / g``: the Gamma whose plate amplitude equals the cilium's length (g)."""
    return p.length * (2.0 * math.pi * p.frequency) ** 2 / p.g


@lru_cache(maxsize=64)
def linear_step_limit(p: CiliumParams) -> float:
    """``2 / omega_max`` (s): the symplectic-Euler limit of the chain linearised at rest.

    ``omega_max^2`` is the largest eigenvalue of ``-d a / d q``, the Jacobian of the
    accelerations of the free nodes (1 to N-1, node 0 slaved to node 1) with respect to their
    positions, by central differences of the reference right-hand side at the straight chain
    standing on the plate at rest (Gamma = 0, zero velocities, the tip sunk by its load).
    """
    n_free = p.n_nodes - 1
    s = np.arange(1, p.n_nodes) * p.segment_length
    sink = p.total_weight / p.k_N  # the tip rests this deep in the penalty ground
    q0 = np.column_stack([np.zeros(n_free), p.z0 + p.length - s - sink]).ravel()
    rhs = make_rhs(p, 0.0)
    h = _FD_STEP * p.length
    size = q0.size
    jacobian = np.empty((size, size))
    for j in range(size):
        step = np.zeros(2 * size)
        step[j] = h
        y = np.concatenate([q0, np.zeros(size)])
        jacobian[:, j] = (rhs(0.0, y + step)[size:] - rhs(0.0, y - step)[size:]) / (2.0 * h)
    omega_sq = float(np.max(np.linalg.eigvals(-jacobian).real))
    return 2.0 / math.sqrt(omega_sq) if omega_sq > 0 else math.inf


def impact_momentum(p: CiliumParams, gamma: float) -> float:
    """``m_top Gamma g / (2 pi f)`` (kg m/s): the top body at the plate's peak speed."""
    return p.top_mass * gamma * p.g / (2.0 * math.pi * p.frequency)


def step_limit(p: CiliumParams, gamma_max: float) -> float:
    """Largest stable step (s) for Gammas up to ``gamma_max`` (< the crushing Gamma)."""
    return linear_step_limit(p) / (1.0 + impact_momentum(p, gamma_max) / IMPACT_MOMENTUM_SCALE)


def check_stability(
    p: CiliumParams,
    gamma_max: float,
    dt: float | None,
    names: tuple[str, str] = ("gamma_max", "dt"),
) -> None:
    """Raise ``ValueError`` if ``gamma_max`` or ``dt`` lies outside the bounds of this module.

    Args:
        p: the cilium.
        gamma_max: the largest Gamma the run applies (g).
        dt: the step of the semi-implicit scheme (s); None for an adaptive solver (only the
            crushing bound applies).
        names: how the caller calls the two (e.g. ``("--gamma", "--dt")`` for the CLI).
    """
    gamma_name, dt_name = names
    crush = crushing_gamma(p)
    if gamma_max >= crush:
        raise ValueError(
            f"{gamma_name} = {gamma_max:g} would diverge: the plate's amplitude "
            f"Gamma g / (2 pi f)^2 = {1e3 * float(p.amplitude(gamma_max)):.3g} mm exceeds the "
            f"cilium's length {1e3 * p.length:g} mm, so the plate crushes the chain; allowed: "
            f"{gamma_name} < {crush:.4g} (L (2 pi f)^2 / g)"
        )
    limit = step_limit(p, gamma_max)
    if dt is not None and dt > limit:
        per_gamma = impact_momentum(p, 1.0) / IMPACT_MOMENTUM_SCALE
        largest_gamma = (linear_step_limit(p) / dt - 1.0) / per_gamma
        gamma_hint = (
            f"{gamma_name} <= {round_down(largest_gamma):g} at this {dt_name}"
            if largest_gamma > 0
            else f"no {gamma_name} at this {dt_name} (the linear limit is "
            f"{linear_step_limit(p):.3g} s)"
        )
        raise ValueError(
            f"{dt_name} = {dt:g} s with {gamma_name} = {gamma_max:g} would diverge: the chain's "
            f"explicit step needs dt <= {limit:.4g} s at this Gamma; allowed: {dt_name} <= "
            f"{round_down(limit):g} s, or {gamma_hint}"
        )
