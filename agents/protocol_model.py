"""A Markov decision model of the Gamma protocol problem of ``CiliaWalker2D-v0`` (``task="modes"``).

The task commands *translate* or *spin* (either sense); the command flips every 150–300 s and
the only action is the plate's vibration strength Gamma. ``docs/envs/control.md`` measured what a
Gamma protocol can do (``experiments/control_physics.py``): how long each motion persists at a
constant Gamma (its section 1) and what a re-draw (stop, shake, hold) turns it into (section 2).
This module builds a small Markov decision process (MDP) from those numbers, solves it for the
best long-run fraction of time in the commanded motion ("the bound") and its policy, and scores
the rule :class:`agents.baselines.ShakeWhileWrong` in the same model. Pure NumPy (the env is
imported only by :class:`ModelPolicy`, which runs a model policy on the env to check it).
``docs/protocol_model.md`` has the assumptions, the numbers and the check on the env.

## States (a decision every ``step_s`` = 1 s)

``(command, walker)``, the command ``translate`` or ``spin``. The walker's motion class is
``translate``, ``spin`` (an established vortex), ``young spin`` (a vortex that has just formed:
it reverts with hazard ``YoungVortex.to_translation`` until it becomes established,
``YoungVortex.to_established``; only with ``young``), or ``neither`` (disordered by a sustained
shake; only with ``shake``); its position class ``centre`` (within 0.6 of the wall ring's
radius, as control.md) or ``wall``. Three kinds of walker state:

* ``ready(m, p)``: every allowed action may be taken.
* ``settling(o, p, l)``, ``l = 1 .. resettle_s`` s left: a re-draw has ended in ``o``
  (translate or spin, as control.md reads it 8 s after the shake, so no switch happens here).
  Credited for ``o``; holds, pause and the shake allowed, not a new re-draw: control.md
  measured each re-draw from a walker that had held its mode for 8 s, and back-to-back short
  shakes are one long shake (1 s: P(rot | was T) = 0.05, 3 s: 0.06, not 1 - 0.95^3 = 0.14).
  Then ``ready(o)`` (a vortex as ``young spin``).
* ``redraw(o, p, k)``, ``k`` s left: being stopped, shaken or re-ordering (no credit); the
  outcome ``o`` is drawn at the start and revealed at the end; no decision (all actions equal).

## Actions

* ``hold G``: one step at Gamma ``G``. From translate/spin: a spontaneous switch with
  ``1 - exp(-k dt)``, ``k`` = control.md's switches per 100 s / (100 s x that motion's share of
  time) (at 1.25 a vortex: 0.15 / (100 s x 0.67) = 1/450 s); a new vortex is ``young``. From
  ``neither``: the cilia re-order (:class:`ShakeCounts`, only at the Gammas measured there).
  The walker moves between centre and wall (:class:`PositionRates`). Credit 1 for the
  commanded motion.
* ``pause``: Gamma 0 for a step; nothing moves, no credit.
* ``redraw stop S shake K hold H`` (control.md section 2, one per row): ``S`` s at 0, ``K`` s
  at 6, ``settle_s`` s at ``H`` (no credit, position frozen), a vortex with probability
  ``P(rot | motion before, position)`` (:class:`Redraw`), then ``settling``.
* ``shake``: one step at Gamma 6, as the rule shakes (from translate/spin; only with
  ``shake``): the 1 s transitions counted on the env under the rule (:class:`ShakeCounts`),
  to ``neither``, to the other motion (a young vortex) or staying; no credit.

## Conversions and the command

Per-second rates become per-step probabilities ``1 - exp(-k dt)``; motion and position move
independently within a hold step. The task holds each command uniform in [150, 300] s; the
long-run MDP flips it with probability ``q = dt / 225 s`` per step (a geometric hold of the
same mean). :func:`episode_value` and :func:`episode_optimum` use the exact uniform hold (the
command's age in the state) over the task's 600 s episodes from the env's reset.

## Solution

A policy's long-run fraction of time in the commanded motion is its average reward ``g``.
:func:`relative_value_iteration` solves ``h + g = max_a [r_a + P_a h]`` by relative value
iteration after the aperiodicity transform ``P -> tau I + (1 - tau) P`` (which keeps the gain
and the optimal policies; Puterman, *Markov Decision Processes*, 8.5.4–8.5.5); at convergence
``min(Th - h) <= g* <= max(Th - h)``. :func:`evaluate_policy` gives a fixed policy's gain from
its stationary distribution.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, NoReturn, Protocol

import numpy as np
from numpy.typing import NDArray

#: Commands, in index order.
MOTIONS = ("translate", "spin")
#: Motion classes of the walker, in index order (the first two are also the commands).
CLASSES = ("translate", "spin", "young spin", "neither")
T, R, Y, N = range(4)
#: Position classes, in index order.
POSITIONS = ("centre", "wall")
#: The env's top Gamma (the shake).
GAMMA_SHAKE = 6.0


def _fail(name: str, allowed: str, value: object) -> NoReturn:
    raise ValueError(f"{name} must be {allowed}, got {value!r}")


def _number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _check_probability(name: str, value: object) -> float:
    if not _number(value) or not 0 <= value <= 1:  # type: ignore[operator]
        _fail(name, "a probability in [0, 1]", value)
    return float(value)  # type: ignore[arg-type]


def _check_rate(name: str, value: object, *, positive: bool = False) -> float:
    if not _number(value) or value < 0 or (positive and value == 0):  # type: ignore[operator]
        _fail(name, "a finite number " + ("> 0" if positive else ">= 0"), value)
    return float(value)  # type: ignore[arg-type]


def _steps(name: str, seconds: float, step_s: float) -> int:
    """``seconds / step_s`` as an int; ValueError unless it is a whole number of steps."""
    n = seconds / step_s
    if abs(n - round(n)) > 1e-9:
        _fail(name, f"a whole number of {step_s:g} s steps", seconds)
    return round(n)


def _sigmoid(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-x))


def _bisect(f: Callable[[float], float], lo: float, hi: float) -> float:
    """The root of the increasing ``f`` in [lo, hi] (an end if ``f`` has no sign change)."""
    if f(lo) >= 0:
        return lo
    if f(hi) <= 0:
        return hi
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


def _per_step(rate: float, dt: float) -> float:
    return 1.0 - math.exp(-rate * dt)


@dataclass(frozen=True)
class HoldRates:
    """One row of control.md's section 1: the walker at a constant Gamma.

    Attributes:
        gamma: the plate's Gamma.
        translation: fraction of time translating.
        rotation: fraction of time rotating (either sense).
        t_to_r_per_100s: translation -> rotation switches per 100 s of walker time.
        r_to_t_per_100s: rotation -> translation switches per 100 s of walker time.
    """

    gamma: float
    translation: float
    rotation: float
    t_to_r_per_100s: float
    r_to_t_per_100s: float

    def __post_init__(self) -> None:
        _check_rate("gamma", self.gamma)
        _check_probability("translation", self.translation)
        _check_probability("rotation", self.rotation)
        if self.translation + self.rotation > 1 + 1e-6:
            _fail("translation + rotation", "<= 1", self.translation + self.rotation)
        _check_rate("t_to_r_per_100s", self.t_to_r_per_100s)
        _check_rate("r_to_t_per_100s", self.r_to_t_per_100s)
        for name, share, rate in (
            ("translation", self.translation, self.t_to_r_per_100s),
            ("rotation", self.rotation, self.r_to_t_per_100s),
        ):
            if rate > 0 and share == 0:
                _fail(f"{name} (it has switches out of it)", "> 0", share)

    def hazard_per_s(self, motion: int) -> float:
        """Hazard (1/s) of leaving ``motion`` (0 translate, 1 spin): rate / (100 s x share)."""
        share, rate = (
            (self.translation, self.t_to_r_per_100s)
            if motion == T
            else (self.rotation, self.r_to_t_per_100s)
        )
        return rate / (100.0 * share) if rate > 0 else 0.0


@dataclass(frozen=True)
class Redraw:
    """A re-draw (control.md section 2) and its outcome table.

    Attributes:
        stop_s: seconds at Gamma 0 first.
        shake_s: seconds at Gamma 6 (> 0).
        hold_gamma: the Gamma held after the shake.
        p_rot: ``p_rot[m][p]``, P(vortex after | motion before ``m`` (0 translate, 1 spin),
            position ``p`` (0 centre, 1 wall) at the start).
    """

    stop_s: float
    shake_s: float
    hold_gamma: float
    p_rot: tuple[tuple[float, float], tuple[float, float]]

    def __post_init__(self) -> None:
        _check_rate("stop_s", self.stop_s)
        _check_rate("shake_s", self.shake_s, positive=True)
        _check_rate("hold_gamma", self.hold_gamma)
        if np.shape(self.p_rot) != (2, 2):
            _fail("p_rot", "a 2 x 2 table [motion before][position]", self.p_rot)
        for m, p in np.ndindex(2, 2):
            _check_probability(f"p_rot[{m}][{p}]", self.p_rot[m][p])

    @property
    def label(self) -> str:
        """The action's name."""
        return f"redraw stop {self.stop_s:g} shake {self.shake_s:g} hold {self.hold_gamma:g}"

    @classmethod
    def from_marginals(
        cls,
        stop_s: float,
        shake_s: float,
        hold_gamma: float,
        *,
        p_rot: float,
        p_rot_from_t: float,
        p_t_from_rot: float,
        p_rot_centre: float,
        p_rot_wall: float,
        position_weight: float = 1.0,
    ) -> Redraw:
        """The outcome table from one row of control.md's section 2 (its marginals).

        control.md splits P(rot) by the motion before and, separately, by the position. Their
        shares follow from P(rot): ``pi_T = (P(R|R) - P(rot)) / (P(R|R) - P(R|T))`` translating
        before, ``x_W = (P(R|C) - P(rot)) / (P(R|C) - P(R|W))`` near the wall (clipped to
        [0.01, 0.99]). The table is the additive logit model
        ``logit P(R | m, p) = a_m + w b s_p`` (``s_centre = 1/2``, ``s_wall = -1/2``,
        ``w = position_weight``): at ``w = 1``, ``a_m`` and ``b`` reproduce all four marginals
        *if* the motion before and the position were independent at the start; at ``w = 0``
        the position has no effect of its own (control.md's centre/wall difference is then all
        vortices sitting at the centre); in between ``b`` is scaled and ``a_m`` refitted to the
        two motion marginals.
        """
        _check_probability("position_weight", position_weight)
        pr = _check_probability("p_rot", p_rot)
        by_motion = (
            _check_probability("p_rot_from_t", p_rot_from_t),
            1.0 - _check_probability("p_t_from_rot", p_t_from_rot),
        )
        centre = _check_probability("p_rot_centre", p_rot_centre)
        wall = _check_probability("p_rot_wall", p_rot_wall)

        def share(high: float, low: float) -> float:
            return min(max((high - pr) / (high - low), 0.01), 0.99) if high != low else 0.5

        pi_t = share(by_motion[1], by_motion[0])
        weights = (1.0 - share(centre, wall), share(centre, wall))
        sign = (0.5, -0.5)

        def fit_a(b: float) -> list[float]:
            return [
                _bisect(
                    lambda a, m=m: (
                        sum(weights[p] * _sigmoid(a + b * sign[p]) for p in (0, 1)) - by_motion[m]
                    ),
                    -30.0,
                    30.0,
                )
                for m in (0, 1)
            ]

        def centre_excess(b: float) -> float:
            a = fit_a(b)
            return pi_t * _sigmoid(a[0] + b / 2) + (1 - pi_t) * _sigmoid(a[1] + b / 2) - centre

        b = position_weight * _bisect(centre_excess, -30.0, 30.0)
        a = fit_a(b)
        table = tuple(tuple(_sigmoid(a[m] + b * sign[p]) for p in (0, 1)) for m in (0, 1))
        return cls(stop_s, shake_s, hold_gamma, table)  # type: ignore[arg-type]


@dataclass(frozen=True)
class PositionRates:
    """Moves between centre and wall (1/s) by motion and Gamma; not in control.md.

    Measured once on the env (docs/protocol_model.md, "One-off measurements"): 128 walkers,
    200 s at Gamma 1.25, 3 and 5, motion and position sampled every second, moves counted over
    seconds without a change of motion. Linear in Gamma between those, constant outside; no
    move while paused or re-drawn.

    Attributes:
        gammas: the measured Gammas (increasing).
        translate_to_centre: wall -> centre rate of a translating walker at each Gamma.
        translate_to_wall: centre -> wall rate of a translating walker.
        spin_to_centre: wall -> centre rate of a vortex.
        spin_to_wall: centre -> wall rate of a vortex.
        scale: factor on every rate (1: as measured).
    """

    gammas: tuple[float, ...] = (1.25, 3.0, 5.0)
    translate_to_centre: tuple[float, ...] = (0.0011, 0.0108, 0.0330)
    translate_to_wall: tuple[float, ...] = (0.090, 0.190, 0.161)
    spin_to_centre: tuple[float, ...] = (0.018, 0.118, 0.107)
    spin_to_wall: tuple[float, ...] = (0.010, 0.049, 0.059)
    scale: float = 1.0

    def __post_init__(self) -> None:
        n = len(self.gammas)
        if n < 1 or any(b <= a for a, b in zip(self.gammas, self.gammas[1:], strict=False)):
            _fail("gammas", "a non-empty increasing tuple", self.gammas)
        for name in ("translate_to_centre", "translate_to_wall", "spin_to_centre", "spin_to_wall"):
            if len(getattr(self, name)) != n:
                _fail(f"len({name})", f"len(gammas) = {n}", len(getattr(self, name)))
            for v in getattr(self, name):
                _check_rate(name, v)
        _check_rate("scale", self.scale)

    def rates(self, gamma: float, spinning: bool) -> tuple[float, float]:
        """``(wall -> centre, centre -> wall)`` rates (1/s) at ``gamma``."""
        to_c, to_w = (
            (self.spin_to_centre, self.spin_to_wall)
            if spinning
            else (self.translate_to_centre, self.translate_to_wall)
        )
        interp = np.interp
        return (
            self.scale * float(interp(gamma, self.gammas, to_c)),
            self.scale * float(interp(gamma, self.gammas, to_w)),
        )


@dataclass(frozen=True)
class YoungVortex:
    """A vortex that has just formed reverts to translation until it is established.

    Not in control.md (its section 1 rates are those of established modes): measured once on
    the env (docs/protocol_model.md): after stop 3 s, shake 6 s and a hold at 1.1 or 1.25, of the
    vortices present 8 s after the shake 66% / 55% / 49% were still there 10 / 20 / 50 s later,
    against 96–98% at control.md's rate (1/450 s). Least squares of the survival of
    ``young -> translate`` (``to_translation``) competing with ``young -> established``
    (``to_established``), then control.md's rate, over those six points.

    Attributes:
        to_translation: hazard (1/s) of a young vortex reverting to translation.
        to_established: hazard (1/s) of it becoming an established vortex.
    """

    to_translation: float = 0.060
    to_established: float = 0.069

    def __post_init__(self) -> None:
        _check_rate("to_translation", self.to_translation)
        _check_rate("to_established", self.to_established, positive=True)


#: 1 s transitions of ShakeWhileWrong (hold 3 / 1.1) on the env, 100 protocol episodes sampled
#: every second (docs/protocol_model.md): ``(gamma, class before, position before) -> counts of
#: (class after, position after)`` over (neither, translate, spin) x (centre, wall).
SHAKE_COUNTS: dict[tuple[float, int, int], tuple[int, ...]] = {
    (6.0, T, 0): (84, 4, 2670, 290, 74, 5),
    (6.0, T, 1): (3, 118, 232, 7061, 5, 223),
    (6.0, R, 0): (83, 3, 57, 1, 1572, 62),
    (6.0, R, 1): (1, 46, 5, 69, 92, 860),
    (1.1, N, 0): (417, 2, 100, 4, 59, 1),
    (1.1, N, 1): (10, 280, 5, 89, 0, 57),
    (3.0, N, 0): (236, 4, 73, 4, 54, 2),
    (3.0, N, 1): (1, 63, 0, 31, 0, 31),
}


@dataclass(frozen=True)
class ShakeCounts:
    """The sustained shake and the re-ordering after it, as counted on the env.

    control.md measured re-draws of 1–6 s from a settled walker; the rule shakes until the
    motion is no longer wrong (from a translation at the wall a median 35 s), a regime it did
    not measure. ``counts[(gamma, before, position)]``: six counts of the next second's (class,
    position) over (neither, translate, spin) x (centre, wall); ``gamma`` 6 from translate or
    spin (the shake), a hold Gamma from neither (re-ordering).

    Attributes:
        counts: the counts (defaults: :data:`SHAKE_COUNTS`).
    """

    counts: Mapping[tuple[float, int, int], tuple[int, ...]] = field(
        default_factory=lambda: dict(SHAKE_COUNTS)
    )

    def __post_init__(self) -> None:
        for key, row in self.counts.items():
            if len(key) != 3 or key[1] not in (T, R, N) or key[2] not in (0, 1):
                _fail("counts key", "(gamma, 0 | 1 | 3, 0 | 1)", key)
            if len(row) != 6 or any(not isinstance(c, int) or c < 0 for c in row) or not any(row):
                _fail(f"counts[{key}]", "six non-negative integers, not all 0", row)
        for m, p in np.ndindex(2, 2):
            if self.probabilities(GAMMA_SHAKE, m, p) is None:
                allowed = f"a mapping with a row for the shake from {CLASSES[m]} at {POSITIONS[p]}"
                _fail("counts", allowed, sorted(self.counts))

    def probabilities(self, gamma: float, before: int, position: int) -> NDArray | None:
        """``(3, 2)`` next (class, position) probabilities, or None if not counted."""
        for (g, m, p), row in self.counts.items():
            if abs(g - gamma) < 1e-9 and m == before and p == position:
                return np.asarray(row, dtype=float).reshape(3, 2) / sum(row)
        return None

    def release_gammas(self) -> tuple[float, ...]:
        """The hold Gammas with counts from ``neither``."""
        return tuple(sorted({g for g, m, _ in self.counts if m == N}))


#: control.md section 1: every row with negligible "neither" (1.25–5).
CONTROL_MD_HOLDS: tuple[HoldRates, ...] = (
    HoldRates(1.25, 0.33, 0.67, 0.04, 0.15),
    HoldRates(1.5, 0.47, 0.53, 0.09, 0.19),
    HoldRates(2.0, 0.61, 0.39, 0.13, 0.25),
    HoldRates(2.5, 0.72, 0.28, 0.25, 0.44),
    HoldRates(3.0, 0.84, 0.16, 0.33, 0.52),
    HoldRates(3.5, 0.82, 0.18, 0.57, 0.72),
    HoldRates(4.0, 0.85, 0.15, 0.67, 0.85),
    HoldRates(4.5, 0.82, 0.18, 1.03, 1.17),
    HoldRates(5.0, 0.78, 0.22, 1.66, 1.74),
)
#: Gamma 1.1, the rule's spin hold (not in control.md), with the rates of 1.25.
HOLD_1_1 = replace(CONTROL_MD_HOLDS[0], gamma=1.1)
#: The default holds: 1.25–3, where the modes persist longest, and 1.1. Above 3 control.md's
#: switch counts include short-lived flickers that the model would take for real switches.
DEFAULT_HOLDS: tuple[HoldRates, ...] = (*CONTROL_MD_HOLDS[:5], HOLD_1_1)

#: control.md section 2: ``(stop, shake, hold, P(rot), P(rot | was T), P(T | was rot),
#: P(rot | centre), P(rot | near wall))``.
CONTROL_MD_REDRAW_ROWS: tuple[tuple[float, ...], ...] = (
    (0, 1, 1.5, 0.46, 0.05, 0.13, 0.73, 0.27),
    (0, 1, 3, 0.30, 0.10, 0.29, 0.47, 0.15),
    (0, 3, 1.5, 0.30, 0.06, 0.28, 0.52, 0.19),
    (0, 3, 3, 0.26, 0.12, 0.40, 0.39, 0.16),
    (0, 6, 1.5, 0.29, 0.12, 0.40, 0.45, 0.18),
    (0, 6, 3, 0.23, 0.13, 0.49, 0.40, 0.13),
    (3, 1, 1.5, 0.24, 0.07, 0.39, 0.43, 0.16),
    (3, 1, 3, 0.24, 0.11, 0.43, 0.40, 0.13),
    (3, 3, 1.5, 0.27, 0.16, 0.50, 0.33, 0.24),
    (3, 3, 3, 0.25, 0.17, 0.53, 0.36, 0.16),
    (3, 6, 1.5, 0.26, 0.21, 0.61, 0.34, 0.21),
    (3, 6, 3, 0.24, 0.18, 0.60, 0.31, 0.18),
)

#: The same re-draws split jointly by motion before and position (one-off run on the env,
#: docs/protocol_model.md; n = 1024 per row): ``(stop, shake, hold, P(R | T, centre),
#: P(R | T, wall), P(R | R, centre), P(R | R, wall))``.
JOINT_REDRAW_ROWS: tuple[tuple[float, ...], ...] = (
    (0, 1, 1.5, 0.145, 0.011, 0.897, 0.865),
    (0, 1, 3, 0.174, 0.023, 0.774, 0.690),
    (0, 3, 1.5, 0.169, 0.018, 0.791, 0.622),
    (0, 3, 3, 0.241, 0.031, 0.696, 0.591),
    (0, 6, 1.5, 0.214, 0.026, 0.654, 0.484),
    (0, 6, 3, 0.232, 0.040, 0.646, 0.574),
    (3, 1, 1.5, 0.136, 0.036, 0.696, 0.578),
    (3, 1, 3, 0.217, 0.047, 0.564, 0.484),
    (3, 3, 1.5, 0.211, 0.099, 0.589, 0.396),
    (3, 3, 3, 0.268, 0.106, 0.509, 0.411),
    (3, 6, 1.5, 0.347, 0.166, 0.477, 0.339),
    (3, 6, 3, 0.275, 0.174, 0.442, 0.366),
)


def control_md_redraws(position_weight: float = 1.0) -> tuple[Redraw, ...]:
    """control.md's twelve re-draws, tables by :meth:`Redraw.from_marginals`."""
    return tuple(
        Redraw.from_marginals(
            s,
            k,
            h,
            p_rot=pr,
            p_rot_from_t=rt,
            p_t_from_rot=tr,
            p_rot_centre=c,
            p_rot_wall=w,
            position_weight=position_weight,
        )
        for s, k, h, pr, rt, tr, c, w in CONTROL_MD_REDRAW_ROWS
    )


def joint_redraws() -> tuple[Redraw, ...]:
    """The twelve re-draws with the jointly measured tables (:data:`JOINT_REDRAW_ROWS`)."""
    return tuple(Redraw(s, k, h, ((a, b), (c, d))) for s, k, h, a, b, c, d in JOINT_REDRAW_ROWS)


@dataclass(frozen=True)
class ModelParams:
    """Everything the model is built from (defaults: docs/protocol_model.md's default model).

    Attributes:
        holds: the hold actions (control.md section 1 rows).
        redraws: the re-draw actions (control.md section 2).
        positions: centre/wall moves.
        young: the young-vortex state, or None (every vortex established at once).
        shake: the sustained shake and the ``neither`` state, or None (no such action).
        step_s: the decision interval (s).
        settle_s: seconds without credit after a re-draw's shake (control.md: the new mode is
            there at the shake's end in most re-draws, median 0–0.8 s, p90 up to 3.6 s).
        resettle_s: seconds of ``settling`` after that (``settle_s + resettle_s = 8``: the
            outcome is read 8 s after the shake, the next re-draw starts there).
        command_hold_min_s: the task's shortest command hold (s).
        command_hold_max_s: the task's longest command hold (s).
        episode_s: the task's episode (s).
        start_p_rot: P(vortex) after the env's reset (control.md: 0.30 at 10 s); the walker
            starts at the centre.
        start_disordered_s: seconds without credit after a reset.
        allow_pause: whether ``pause`` (Gamma 0) is offered.
    """

    holds: tuple[HoldRates, ...] = DEFAULT_HOLDS
    redraws: tuple[Redraw, ...] = field(default_factory=control_md_redraws)
    positions: PositionRates = field(default_factory=PositionRates)
    young: YoungVortex | None = field(default_factory=YoungVortex)
    shake: ShakeCounts | None = field(default_factory=ShakeCounts)
    step_s: float = 1.0
    settle_s: float = 1.0
    resettle_s: float = 7.0
    command_hold_min_s: float = 150.0
    command_hold_max_s: float = 300.0
    episode_s: float = 600.0
    start_p_rot: float = 0.30
    start_disordered_s: float = 1.0
    allow_pause: bool = True

    def __post_init__(self) -> None:
        step = _check_rate("step_s", self.step_s, positive=True)
        gammas = [h.gamma for h in self.holds]
        if not gammas or len(set(gammas)) != len(gammas):
            _fail("holds", "a non-empty tuple of HoldRates with distinct Gammas", gammas)
        for name in ("settle_s", "resettle_s", "start_disordered_s"):
            _steps(name, _check_rate(name, getattr(self, name)), step)
        for r in self.redraws:
            _steps("stop_s", r.stop_s, step)
            _steps("shake_s", r.shake_s, step)
        lo = _check_rate("command_hold_min_s", self.command_hold_min_s, positive=True)
        hi = _check_rate("command_hold_max_s", self.command_hold_max_s, positive=True)
        if hi < lo:
            _fail("command_hold_max_s", f">= command_hold_min_s = {lo:g}", hi)
        for name, value in (("command_hold_min_s", lo), ("command_hold_max_s", hi)):
            _steps(name, value, step)
        _steps("episode_s", _check_rate("episode_s", self.episode_s, positive=True), step)
        _check_probability("start_p_rot", self.start_p_rot)

    @property
    def flip_probability(self) -> float:
        """Per-step command flip probability of the long-run MDP: ``dt / mean hold``."""
        return self.step_s / (0.5 * (self.command_hold_min_s + self.command_hold_max_s))

    def hold_index(self, gamma: float) -> int:
        """Index of the hold action at ``gamma``."""
        for i, h in enumerate(self.holds):
            if abs(h.gamma - gamma) < 1e-9:
                return i
        raise ValueError(f"gamma must be one of {[h.gamma for h in self.holds]}, got {gamma!r}")


@dataclass(frozen=True)
class WalkerModel:
    """The walker's part of the MDP (the command is added by :func:`build_mdp`).

    Attributes:
        transitions: ``(A, W, W)`` per-step transition probabilities.
        credited: ``(A, W, 2)``: 1 where action ``a`` in state ``w`` does command ``c``'s motion.
        valid: ``(A, W)`` the allowed actions.
        actions: action names (holds, pause, re-draws, shake).
        states: state names.
        keys: ``(kind, class, position, seconds left)`` of each state.
        decision: ``(W,)`` whether the state is a ``ready`` or ``settling`` one.
        start: ``(W,)`` the walker's distribution after a reset.
    """

    transitions: NDArray[np.float64]
    credited: NDArray[np.float64]
    valid: NDArray[np.bool_]
    actions: tuple[str, ...]
    states: tuple[str, ...]
    keys: tuple[tuple[str, int, int, int], ...]
    decision: NDArray[np.bool_]
    start: NDArray[np.float64]

    def index(self, kind: str, cls: int, position: int, left: int = 0) -> int:
        """Index of a walker state."""
        return self.keys.index((kind, cls, position, left))


def build_walker(params: ModelParams) -> WalkerModel:
    """The walker states, actions and per-step transitions of the module docstring."""
    dt = params.step_s
    settle = _steps("settle_s", params.settle_s, dt)
    lock = _steps("resettle_s", params.resettle_s, dt)
    start_k = _steps("start_disordered_s", params.start_disordered_s, dt)
    durations = [
        _steps("stop_s", r.stop_s, dt) + _steps("shake_s", r.shake_s, dt) + settle
        for r in params.redraws
    ]
    k_max = max([*durations, start_k + 1]) - 1
    classes = [T, R] + [Y] * (params.young is not None) + [N] * (params.shake is not None)
    keys = [("ready", m, p, 0) for m in classes for p in (0, 1)]
    keys += [("settling", o, p, ell) for o in (T, R) for p in (0, 1) for ell in range(1, lock + 1)]
    keys += [("redraw", o, p, k) for o in (T, R) for p in (0, 1) for k in range(1, k_max + 1)]
    at = {key: i for i, key in enumerate(keys)}
    new_vortex = Y if params.young is not None else R

    def ready_after_lock(o: int, p: int) -> int:
        return at[("ready", new_vortex if o == R else T, p, 0)]

    def after_redraw(o: int, p: int) -> int:
        return at[("settling", o, p, lock)] if lock else ready_after_lock(o, p)

    def after_step(kind: str, cls: int, p: int, left: int) -> int:
        """Where a hold or pause step from a ready or settling state leads, in ``(cls, p)``."""
        if kind == "ready":
            return at[("ready", cls, p, 0)]
        return ready_after_lock(cls, p) if left == 1 else at[("settling", cls, p, left - 1)]

    actions = [f"hold {h.gamma:g}" for h in params.holds] + ["pause"] * params.allow_pause
    actions += [r.label for r in params.redraws] + ["shake"] * (params.shake is not None)
    n_a, n_w = len(actions), len(keys)
    i_pause = len(params.holds) if params.allow_pause else -1
    i_redraw = len(params.holds) + int(params.allow_pause)
    i_shake = n_a - 1 if params.shake is not None else -1
    P = np.zeros((n_a, n_w, n_w))
    credited = np.zeros((n_a, n_w, 2))
    valid = np.zeros((n_a, n_w), dtype=bool)
    P[:, np.arange(n_w), np.arange(n_w)] = 1.0  # invalid actions: a proper row all the same
    releases = params.shake.release_gammas() if params.shake is not None else ()
    young_switches: dict[int, float] = {}
    if params.young is not None:
        k_t, k_e = params.young.to_translation, params.young.to_established
        total = _per_step(k_t + k_e, dt)
        young_switches = {
            Y: 1.0 - total,
            T: total * k_t / (k_t + k_e),
            R: total * k_e / (k_t + k_e),
        }
    for w, (kind, m, p, left) in enumerate(keys):
        if kind == "redraw":
            P[:, w] = 0.0
            P[:, w, after_redraw(m, p) if left == 1 else at[("redraw", m, p, left - 1)]] = 1.0
            valid[:, w] = True
            continue
        spinning = m in (R, Y)
        for a, h in enumerate(params.holds):
            row = np.zeros(n_w)
            if m == N:
                if not any(abs(h.gamma - g) < 1e-9 for g in releases):
                    continue
                probs = params.shake.probabilities(h.gamma, N, p)  # type: ignore[union-attr]
                for (c2, p2), pr in np.ndenumerate(probs):
                    row[at[("ready", (N, T, new_vortex)[c2], p2, 0)]] += pr
            else:
                if kind == "settling":
                    switches = {m: 1.0}
                elif m == Y:
                    switches = young_switches
                else:
                    flip = _per_step(h.hazard_per_s(T if m == T else R), dt)
                    switches = {m: 1.0 - flip, (new_vortex if m == T else T): flip}
                to_c, to_w = params.positions.rates(h.gamma, spinning)
                move = _per_step(to_c if p == 1 else to_w, dt)
                for c2, pc in switches.items():
                    for p2, pp in ((p, 1.0 - move), (1 - p, move)):
                        row[after_step(kind, c2, p2, left)] += pc * pp
                credited[a, w, 0 if m == T else 1] = 1.0
            P[a, w], valid[a, w] = row, True
        if params.allow_pause:
            P[i_pause, w] = 0.0
            P[i_pause, w, after_step(kind, m, p, left) if m != N else w] = 1.0
            valid[i_pause, w] = True
        if kind == "ready" and m != N:
            for j, (r, d) in enumerate(zip(params.redraws, durations, strict=True)):
                q = r.p_rot[0 if m == T else 1][p]
                P[i_redraw + j, w] = 0.0
                for o, po in ((R, q), (T, 1.0 - q)):
                    nxt = after_redraw(o, p) if d == 1 else at[("redraw", o, p, d - 1)]
                    P[i_redraw + j, w, nxt] += po
                valid[i_redraw + j, w] = True
        if params.shake is not None and m != N:
            probs = params.shake.probabilities(GAMMA_SHAKE, T if m == T else R, p)
            P[i_shake, w] = 0.0
            for (c2, p2), pr in np.ndenumerate(probs):
                cls = (N, T, m if spinning else new_vortex)[c2]
                P[i_shake, w, at[("ready", cls, p2, 0)]] += pr
            valid[i_shake, w] = True
    start = np.zeros(n_w)
    for o, po in ((R, params.start_p_rot), (T, 1.0 - params.start_p_rot)):
        start[at[("redraw", o, 0, start_k)] if start_k else ready_after_lock(o, 0)] += po
    names = tuple(
        f"{kind}({CLASSES[m]}, {POSITIONS[p]}" + (f", {left} s)" if left else ")")
        for kind, m, p, left in keys
    )
    decision = np.array([k[0] != "redraw" for k in keys])
    return WalkerModel(P, credited, valid, tuple(actions), names, tuple(keys), decision, start)


class WalkerChain(Protocol):
    """What :func:`build_mdp`, :func:`episode_value` and :func:`episode_optimum` read of a walker.

    :class:`WalkerModel` (built from control.md's tables) and
    :class:`agents.fitted_model.FittedWalker` (counted on the env) both are one.
    """

    transitions: NDArray[np.float64]  #: ``(A, W, W)`` per-step transition probabilities
    credited: NDArray[np.float64]  #: ``(A, W, 2)`` credit per step for each command
    valid: NDArray[np.bool_]  #: ``(A, W)`` the allowed actions
    actions: tuple[str, ...]
    states: tuple[str, ...]
    start: NDArray[np.float64]  #: ``(W,)`` the walker's distribution after a reset


@dataclass(frozen=True)
class MDP:
    """A finite MDP: ``transitions[a, s, s']``, ``rewards[a, s]``, ``valid[a, s]``."""

    transitions: NDArray[np.float64]
    rewards: NDArray[np.float64]
    valid: NDArray[np.bool_]
    actions: tuple[str, ...] = ()
    states: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        P, R_, V = self.transitions, self.rewards, self.valid
        if P.ndim != 3 or P.shape[1] != P.shape[2]:
            _fail("transitions", "an (A, S, S) array", P.shape)
        if R_.shape != P.shape[:2] or V.shape != P.shape[:2]:
            _fail("rewards and valid", f"arrays of shape {P.shape[:2]}", (R_.shape, V.shape))
        if np.any(P < -1e-12) or not np.allclose(P.sum(axis=2), 1.0, atol=1e-9):
            _fail("transitions", "non-negative with every row summing to 1", "other rows")
        if not np.all(V.any(axis=0)):
            _fail("valid", "True for at least one action in every state", "a state without")


def build_mdp(params: ModelParams, walker: WalkerChain | None = None) -> MDP:
    """The long-run MDP, ``s = c W + w``, the command flipping with probability ``q``.

    ``P[a, (c, w), (c', w')] = C[c, c'] P_w[a, w, w']`` with ``C = [[1-q, q], [q, 1-q]]``,
    ``r[a, (c, w)] = credited[a, w, c]``.
    """
    walker = walker or build_walker(params)
    q = params.flip_probability
    C = np.array([[1.0 - q, q], [q, 1.0 - q]])
    P = np.stack([np.kron(C, pa) for pa in walker.transitions])
    rewards = np.concatenate([walker.credited[:, :, 0], walker.credited[:, :, 1]], axis=1)
    valid = np.concatenate([walker.valid, walker.valid], axis=1)
    states = tuple(f"{MOTIONS[c]} commanded, {s}" for c in (0, 1) for s in walker.states)
    return MDP(P, rewards, valid, walker.actions, states)


@dataclass(frozen=True)
class Solution:
    """What :func:`relative_value_iteration` returns.

    Attributes:
        gain: the optimal average reward per step (the bracket's midpoint).
        gain_low: ``min(Th - h)`` at convergence, a lower bound on it.
        gain_high: ``max(Th - h)``, an upper bound.
        policy: ``(S,)`` an optimal action per state (the lowest index among ties within 1e-9).
        bias: ``(S,)`` relative values of the transformed MDP, 0 at ``ref``.
        iterations: iterations run.
    """

    gain: float
    gain_low: float
    gain_high: float
    policy: NDArray[np.int64]
    bias: NDArray[np.float64]
    iterations: int


def relative_value_iteration(
    mdp: MDP,
    *,
    tol: float = 1e-10,
    max_iter: int = 200_000,
    aperiodicity: float = 0.5,
    ref: int = 0,
) -> Solution:
    """The average-reward optimal gain and a policy reaching it (communicating MDP).

    With ``P~ = tau I + (1 - tau) P`` (``tau = aperiodicity``): ``(Th)(s) = max_a [r(a, s) +
    (P~_a h)(s)]`` over valid actions, ``h <- Th - (Th)(ref)``, until ``span(Th - h) < tol``.

    Raises:
        ValueError: bad arguments, or no convergence within ``max_iter`` iterations.
    """
    if not (_number(aperiodicity) and 0 <= aperiodicity < 1):
        _fail("aperiodicity", "a number in [0, 1)", aperiodicity)
    _check_rate("tol", tol, positive=True)
    P, rewards = mdp.transitions, mdp.rewards
    mask = np.where(mdp.valid, 0.0, -np.inf)
    h = np.zeros(P.shape[1])
    for it in range(1, max_iter + 1):
        q = rewards + aperiodicity * h[None, :] + (1.0 - aperiodicity) * (P @ h) + mask
        th = q.max(axis=0)
        diff = th - h
        h = th - th[ref]
        if diff.max() - diff.min() < tol:
            policy = np.argmax(q >= th[None, :] - 1e-9, axis=0)
            lo, hi = float(diff.min()), float(diff.max())
            return Solution(0.5 * (lo + hi), lo, hi, policy, h, it)
    raise ValueError(f"max_iter must be large enough to converge to tol, got {max_iter!r}")


def policy_chain(mdp: MDP, policy: NDArray[np.integer]) -> tuple[NDArray, NDArray]:
    """``(P_pi, r_pi)``: the Markov chain and the reward of a deterministic policy."""
    policy = np.asarray(policy)
    n = mdp.transitions.shape[1]
    if policy.shape != (n,) or np.any(policy < 0) or np.any(policy >= len(mdp.transitions)):
        _fail("policy", f"an array of {n} action indices", policy)
    s = np.arange(n)
    if not np.all(mdp.valid[policy, s]):
        _fail("policy", "an allowed action in every state", np.flatnonzero(~mdp.valid[policy, s]))
    return mdp.transitions[policy, s], mdp.rewards[policy, s]


def stationary_distribution(P: NDArray[np.float64]) -> NDArray[np.float64]:
    """The ``pi`` with ``pi P = pi``, ``sum pi = 1`` of a unichain chain.

    Raises:
        ValueError: if it is not unique (several closed classes).
    """
    n = P.shape[0]
    A = P.T - np.eye(n)
    A[-1] = 1.0
    b = np.zeros(n)
    b[-1] = 1.0
    message = "the chain must be unichain (one closed class), got several"
    try:
        pi = np.linalg.solve(A, b)
    except np.linalg.LinAlgError:
        raise ValueError(message) from None
    if pi.min() < -1e-9 or not np.allclose(pi @ P, pi, atol=1e-9):
        raise ValueError(message)
    pi = np.clip(pi, 0.0, None)
    return pi / pi.sum()


def evaluate_policy(mdp: MDP, policy: NDArray[np.integer]) -> tuple[float, NDArray[np.float64]]:
    """``(g, pi)``: a fixed policy's long-run average reward ``g = pi . r_pi`` and ``pi``."""
    P, r = policy_chain(mdp, policy)
    pi = stationary_distribution(P)
    return float(pi @ r), pi


def rule_policy(
    params: ModelParams, walker: WalkerModel, shake_s: float = 3.0
) -> NDArray[np.int64]:
    """:class:`agents.baselines.ShakeWhileWrong` (hold 3 / 1.1) as a policy of the long-run MDP.

    Commanded motion: hold 3 (translate) or 1.1 (spin); ``neither``: the same. Wrong motion:
    the ``shake`` action where the model has it (the rule exactly). Without it, the
    stand-in is control.md's re-draw without stop, shaking ``shake_s`` s, held at 3 (translate)
    or 1.5 (spin; 1.1 was not measured), from ``ready`` states; ``settling`` states hold.
    """
    holds = (params.hold_index(3.0), params.hold_index(1.1))
    if params.shake is not None:
        wrong_action = (len(walker.actions) - 1,) * 2
    else:
        labels = (
            Redraw(0.0, shake_s, 3.0, ((0, 0), (0, 0))).label,
            Redraw(0.0, shake_s, 1.5, ((0, 0), (0, 0))).label,
        )
        if any(label not in walker.actions for label in labels):
            _fail("shake_s", "the shake of a re-draw without stop in params.redraws", shake_s)
        wrong_action = tuple(walker.actions.index(label) for label in labels)
    n_w = len(walker.keys)
    policy = np.zeros(2 * n_w, dtype=np.int64)
    for c in (0, 1):
        for w, (kind, m, _, _) in enumerate(walker.keys):
            if kind == "redraw":
                continue
            wrong = m != N and (m == T) != (c == 0)
            allowed = kind == "ready" or params.shake is not None
            policy[c * n_w + w] = wrong_action[c] if wrong and allowed else holds[c]
    return policy


def _age_hazard(params: ModelParams) -> NDArray[np.float64]:
    """``h[a] = P(H = a + 1 | H > a)``: the command flips after the step begun at age ``a``.

    ``H`` (steps) is uniform on ``{command_hold_min_s, ..., command_hold_max_s} / step_s``.
    """
    n_min = _steps("command_hold_min_s", params.command_hold_min_s, params.step_s)
    n_max = _steps("command_hold_max_s", params.command_hold_max_s, params.step_s)
    a = np.arange(n_max)
    return np.where(a + 1 >= n_min, 1.0 / np.maximum(n_max - a, 1), 0.0)


def episode_value(params: ModelParams, walker: WalkerChain, policy: NDArray[np.integer]) -> float:
    """Expected fraction of a task episode in the commanded motion under a fixed policy.

    The episode starts from :attr:`WalkerModel.start` with a uniform command of age 0 and lasts
    ``episode_s``; each command is held uniform in [``command_hold_min_s``,
    ``command_hold_max_s``] (exactly, in steps). ``policy`` is one of :func:`build_mdp` (it
    does not see the command's age). Forward propagation of the distribution over
    (command, age, walker state).
    """
    hazard = _age_hazard(params)
    n_w = walker.transitions.shape[1]
    policy = np.asarray(policy)
    w = np.arange(n_w)
    Pp = [walker.transitions[policy[c * n_w : (c + 1) * n_w], w] for c in (0, 1)]
    rp = [walker.credited[policy[c * n_w : (c + 1) * n_w], w, c] for c in (0, 1)]
    D = np.zeros((2, len(hazard), n_w))
    D[:, 0] = 0.5 * walker.start
    steps = _steps("episode_s", params.episode_s, params.step_s)
    total = 0.0
    for _ in range(steps):
        total += sum(float(D[c].sum(axis=0) @ rp[c]) for c in (0, 1))
        moved = np.stack([D[c] @ Pp[c] for c in (0, 1)])
        flipped = (hazard[None, :, None] * moved).sum(axis=1)
        D = np.zeros_like(D)
        D[:, 1:] = ((1.0 - hazard)[None, :, None] * moved)[:, :-1]
        D[:, 0] += flipped[::-1]
    return total / steps


def episode_optimum(params: ModelParams, walker: WalkerChain) -> float:
    """The best expected episode fraction, by backward induction over the episode.

    The episodes of :func:`episode_value`, but the policy may use the time and the command's
    age (a controller with memory can count both): the model's upper estimate for the task's
    episodes. ``V_t(c, a, w) = max_u [r_u(c, w) + sum_w' P_u(w, w') ((1 - h_a) V_{t+1}(c, a+1,
    w') + h_a V_{t+1}(1 - c, 0, w'))]``.
    """
    hazard = _age_hazard(params)
    n_age, n_w = len(hazard), walker.transitions.shape[1]
    PT = walker.transitions.transpose(0, 2, 1)
    mask = np.where(walker.valid, 0.0, -np.inf)[:, None, None, :]
    reward = walker.credited.transpose(0, 2, 1)[:, :, None, :]
    steps = _steps("episode_s", params.episode_s, params.step_s)
    V = np.zeros((2, n_age + 1, n_w))
    for _ in range(steps):
        X = (1.0 - hazard)[None, :, None] * V[:, 1:] + hazard[None, :, None] * V[::-1, :1]
        Q = reward + (X.reshape(-1, n_w) @ PT).reshape(len(PT), 2, n_age, n_w) + mask
        V[:, :n_age] = Q.max(axis=0)
    return float(0.5 * (V[0, 0] + V[1, 0]) @ walker.start) / steps


class ModelPolicy:
    """Runs a policy of the long-run MDP on ``CiliaWalker2D-v0`` (``task="modes"``).

    A policy for :mod:`agents.protocol` (``policy(obs, info) -> actions``, ``reset(seeds)``).
    When a walker has no Gamma queued it reads the command (``info["commanded_motion"]``), the
    classified motion (``info["mode"]``) and the position class (``|obs[0:2]| < 0.6``), maps
    them to the model's state and queues the action's Gammas: a hold or a shake for ``step_s``;
    a re-draw's stop, shake and settle, after which its ``settling`` states apply for
    ``resettle_s``. A vortex counts as ``young`` for ``1 / (to_translation + to_established)``
    s after it appeared (the model's young state is not observable; this is its mean
    duration). *Neither* outside a queue, in a model without that state, keeps the last Gamma.

    Args:
        params: the model's parameters.
        policy: ``(2 W,)`` action indices over :func:`build_mdp`'s states.
        gamma_max: the env's top Gamma.
        control_dt: the env's control interval (s).
        n_actions: the env's action size (Gamma first, the rest zero).
    """

    def __init__(
        self,
        params: ModelParams,
        policy: NDArray[np.integer],
        gamma_max: float,
        control_dt: float,
        n_actions: int = 1,
    ) -> None:
        from cilia_envs.envs.motions import motion_of  # the env layer, only to drive the env

        self.motion_of = motion_of
        self.params = params
        self.walker = build_walker(params)
        self.policy = np.asarray(policy)
        self.gamma_max, self.control_dt, self.n_actions = gamma_max, control_dt, n_actions
        self.per_step = max(1, round(params.step_s / control_dt))
        young = params.young
        self.young_s = 1.0 / (young.to_translation + young.to_established) if young else 0.0
        self.queues: list[list[float]] = []
        self.lock_end = self.spin_since = self.last = np.zeros(0)

    @classmethod
    def factory(cls, params: ModelParams, policy: NDArray[np.integer]) -> Callable[[Any], Any]:
        """A policy factory (``venv -> policy``) for :func:`agents.protocol.evaluate`."""
        from agents.protocol import gamma_controls  # the env layer, only to drive the env

        return lambda venv: cls(params, policy, *gamma_controls(venv))

    def reset(self, seeds: Sequence[int]) -> None:
        """Empty queues, no lock, no vortex."""
        n = len(seeds)
        self.queues = [[] for _ in range(n)]
        self.lock_end = np.full(n, -1e9)
        self.spin_since = np.full(n, np.nan)
        self.last = np.full(n, 3.0)

    def state_of(self, b: int, command: int, motion: int, centre: bool, t: float) -> int | None:
        """The model state (index of :func:`build_mdp`) of walker ``b``, None if it has none."""
        p, w = self.params, self.walker
        pos = 0 if centre else 1
        left = math.ceil((self.lock_end[b] - t) / p.step_s - 1e-9)
        if motion < 0:
            cls = N
        elif motion == 0:
            cls = T
        else:
            cls = Y if p.young is not None and t - self.spin_since[b] < self.young_s else R
        if cls != N and left > 0 and p.resettle_s > 0:
            key = ("settling", T if cls == T else R, pos, min(left, round(p.resettle_s / p.step_s)))
        else:
            key = ("ready", cls, pos, 0)
        return command * len(w.keys) + w.keys.index(key) if key in w.keys else None

    def _queue(self, b: int, s: int | None, t: float) -> list[float]:
        p, n = self.params, self.per_step
        if s is None:
            return [self.last[b]] * n
        name = self.walker.actions[int(self.policy[s])]
        if name.startswith("hold"):
            self.last[b] = float(name.split()[1])
            return [self.last[b]] * n
        if name == "pause":
            return [0.0] * n
        if name == "shake":
            return [self.gamma_max] * n
        r = p.redraws[self.walker.actions.index(name) - len(p.holds) - int(p.allow_pause)]
        stop, shake, settle = (round(x / p.step_s) * n for x in (r.stop_s, r.shake_s, p.settle_s))
        self.lock_end[b] = t + (stop + shake + settle) * self.control_dt + p.resettle_s
        self.last[b] = r.hold_gamma
        return [0.0] * stop + [self.gamma_max] * shake + [r.hold_gamma] * settle

    def __call__(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.float32]:
        """The Gamma action of each sub-env."""
        command = np.asarray(info["commanded_motion"])
        motion = self.motion_of(np.asarray(info["mode"]))
        centre = np.hypot(obs[:, 0], obs[:, 1]) < 0.6
        t = np.asarray(info["time"], dtype=np.float64)
        self.spin_since = np.where(
            motion == 1, np.where(np.isnan(self.spin_since), t, self.spin_since), np.nan
        )
        gamma = np.empty(len(command))
        for b in range(len(command)):
            if not self.queues[b]:
                s = self.state_of(b, int(command[b]), int(motion[b]), bool(centre[b]), float(t[b]))
                self.queues[b] = self._queue(b, s, float(t[b]))
            gamma[b] = self.queues[b].pop(0)
        out = np.zeros((len(command), self.n_actions), dtype=np.float32)
        out[:, 0] = 2.0 * np.clip(gamma, 0.0, self.gamma_max) / self.gamma_max - 1.0
        return out


@dataclass(frozen=True)
class Result:
    """One model's numbers: fractions of time in the commanded motion.

    Attributes:
        bound: the optimal long-run gain.
        bound_bracket: the solver's bracket on it.
        rule: ShakeWhileWrong's long-run gain in the model.
        bound_episode: the age-aware episode optimum (:func:`episode_optimum`).
        optimal_policy_episode: the long-run optimal policy over episodes.
        rule_episode: the rule over episodes.
        redraw_share: long-run share of time stopping, shaking or re-ordering: optimal, rule.
        policy: the optimal action of every decision state.
    """

    bound: float
    bound_bracket: tuple[float, float]
    rule: float
    bound_episode: float
    optimal_policy_episode: float
    rule_episode: float
    redraw_share: tuple[float, float]
    policy: dict[str, str]


def solve(params: ModelParams, rule_shake_s: float = 3.0, episodes: bool = True) -> Result:
    """Build and solve the model, evaluate the rule; ``episodes`` adds the episode numbers."""
    walker = build_walker(params)
    mdp = build_mdp(params, walker)
    sol = relative_value_iteration(mdp)
    rule = rule_policy(params, walker, rule_shake_s)
    g_rule, pi_rule = evaluate_policy(mdp, rule)
    g_opt, pi_opt = evaluate_policy(mdp, sol.policy)
    if abs(g_opt - sol.gain) > 1e-6:
        raise RuntimeError(f"the greedy policy's gain {g_opt} differs from the bound {sol.gain}")
    n_w = len(walker.keys)
    busy = ~np.concatenate([walker.decision] * 2)
    no_credit = np.array([a.startswith(("redraw", "shake")) for a in walker.actions])
    share = tuple(
        float(pi[busy].sum() + pi[no_credit[pol]].sum())
        for pi, pol in ((pi_opt, sol.policy), (pi_rule, rule))
    )
    policy = {
        mdp.states[s]: walker.actions[sol.policy[s]]
        for s in range(2 * n_w)
        if walker.decision[s % n_w]
    }
    nan = math.nan
    return Result(
        bound=sol.gain,
        bound_bracket=(sol.gain_low, sol.gain_high),
        rule=g_rule,
        bound_episode=episode_optimum(params, walker) if episodes else nan,
        optimal_policy_episode=episode_value(params, walker, sol.policy) if episodes else nan,
        rule_episode=episode_value(params, walker, rule) if episodes else nan,
        redraw_share=share,  # type: ignore[arg-type]
        policy=policy,
    )


def control_md_only() -> ModelParams:
    """The model from control.md's tables alone (and the position moves).

    Every hold 1.1–5, no young-vortex state, no sustained shake.
    """
    return ModelParams(holds=(*CONTROL_MD_HOLDS, HOLD_1_1), young=None, shake=None)


def sensitivity_cases(base: ModelParams) -> dict[str, ModelParams]:
    """The variations of docs/protocol_model.md's sensitivity table."""
    pos = base.positions
    at_3 = PositionRates(
        (3.0,),
        (pos.translate_to_centre[1],),
        (pos.translate_to_wall[1],),
        (pos.spin_to_centre[1],),
        (pos.spin_to_wall[1],),
    )
    young = base.young or YoungVortex()
    return {
        "base": base,
        "control.md alone (holds to 5, no young state, no sustained shake)": control_md_only(),
        "no young-vortex state": replace(base, young=None),
        "young vortices revert 2x faster": replace(
            base, young=replace(young, to_translation=2 * young.to_translation)
        ),
        "no sustained shake": replace(base, shake=None),
        "holds up to 5": replace(base, holds=(*CONTROL_MD_HOLDS, HOLD_1_1)),
        "re-draw outcomes: w = 0 (position no effect)": replace(
            base, redraws=control_md_redraws(0.0)
        ),
        "re-draw outcomes: w = 0.5": replace(base, redraws=control_md_redraws(0.5)),
        "re-draw outcomes: joint one-off table": replace(base, redraws=joint_redraws()),
        "position moves x 1/4": replace(base, positions=replace(pos, scale=0.25)),
        "position moves x 4": replace(base, positions=replace(pos, scale=4.0)),
        "position moves at every Gamma as at 3": replace(base, positions=at_3),
        "settle 0 s, re-settle 8 s": replace(base, settle_s=0.0, resettle_s=8.0),
        "settle 3 s, re-settle 5 s": replace(base, settle_s=3.0, resettle_s=5.0),
        "re-settle 0 s (back-to-back re-draws)": replace(base, resettle_s=0.0),
    }


def markdown(main: Result, cases: Mapping[str, Result]) -> str:
    """The result, policy and sensitivity tables of docs/protocol_model.md."""
    f = "{:.3f}".format
    lines = [
        "| policy | long run (geometric hold) | 600 s episodes (exact hold) | time re-drawing |",
        "|---|---|---|---|",
        f"| optimal, age- and time-aware | | {f(main.bound_episode)} | |",
        f"| optimal stationary: **the bound** | **{f(main.bound)}** "
        f"| {f(main.optimal_policy_episode)} | {f(main.redraw_share[0])} |",
        f"| ShakeWhileWrong (hold 3 / 1.1) | {f(main.rule)} | {f(main.rule_episode)} "
        f"| {f(main.redraw_share[1])} |",
        "",
        "| command | motion | position | optimal action, ready | while settling |",
        "|---|---|---|---|---|",
    ]
    for c in MOTIONS:
        for cls in CLASSES:
            for pos in POSITIONS:
                head = f"{c} commanded, "
                ready = main.policy.get(f"{head}ready({cls}, {pos})")
                if ready is None:
                    continue
                settling = sorted(
                    {
                        a
                        for s, a in main.policy.items()
                        if s.startswith(f"{head}settling({cls}, {pos},")
                    }
                )
                lines.append(f"| {c} | {cls} | {pos} | {ready} | {' / '.join(settling) or '-'} |")
    lines += [
        "",
        "| case | bound | rule | bound, episodes (age-aware) | rule, episodes |",
        "|---|---|---|---|---|",
    ]
    for name, r in cases.items():
        lines.append(
            f"| {name} | {f(r.bound)} | {f(r.rule)} | {f(r.bound_episode)} | {f(r.rule_episode)} |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Solve a model and the sensitivity cases, print the tables, write JSON (``--out``)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--out", type=Path, default=None, help="write the numbers as JSON here")
    parser.add_argument(
        "--base",
        choices=("default", "control-md"),
        default="default",
        help="the model: the default one, or control.md's tables alone",
    )
    parser.add_argument("--no-sensitivity", action="store_true", help="the base model only")
    parser.add_argument("--no-episodes", action="store_true", help="long-run numbers only")
    args = parser.parse_args(argv)
    base = ModelParams() if args.base == "default" else control_md_only()
    episodes = not args.no_episodes
    main_result = solve(base, episodes=episodes)
    cases = (
        {}
        if args.no_sensitivity
        else {k: solve(p, episodes=episodes) for k, p in sensitivity_cases(base).items()}
    )
    print(markdown(main_result, cases))
    out = {
        "base": args.base,
        "result": asdict(main_result),
        "sensitivity": {k: {**asdict(r), "policy": None} for k, r in cases.items()},
    }
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(out, indent=1) + "\n")
        print(f"wrote {args.out}")
    return out


if __name__ == "__main__":
    main()
