"""Locomotion observables of a simulated cilium: V_x per plate period, regime, <V_x^2>.

The paper does not define how its simulated V_x is sampled or how regimes are told apart; the
definitions used here (all thresholds are keyword arguments) are:

* ``V_x``: the top body's mean velocity over each plate period, (x(t + T) - x(t)) / T, T = 1/f,
  which removes the 40 Hz stick-slip oscillation (the experiments smooth their tracks too).
* wall episode: the top body beyond a wall at any record (x_1 penetrating it, where the wall
  force acts; a bounce can be shorter than a plate period);
  a new episode starts only after it has left that wall by more than ``leave`` (default 1 cm).
* reversal: after an episode, the top body travels ``depart`` (default 2 cm) back from that wall.
* interior reversal: the direction of the 0.25 s running mean of V_x flips (with hysteresis
  ``v_flip``, the larger of 0.05 cm/s and a quarter of the cruise speed) while the window stays
  farther than ``leave`` from both walls, i.e. a spontaneous change of buckling direction.
* the first ``transient`` = 0.5 s, the initial buckling of the straight cilium, is left out.
* regime, first that applies: ``static`` (cruise speed below ``v_static``, default 0.05 cm/s),
  ``erratic`` (an interior reversal), ``reversing`` (a reversal), ``trapped`` (an episode and no
  reversal), ``cruising`` (moving, no wall reached in the run: the run was too short to tell).
* cruise speed: median of |running mean of V_x over ``smooth`` = 0.25 s| over the windows spent
  farther than ``leave`` from both walls (directed motion, not the jitter of V_x).
"""

from __future__ import annotations

import dataclasses

import numpy as np

REGIMES = ("static", "erratic", "reversing", "trapped", "cruising")


@dataclasses.dataclass(frozen=True)
class Locomotion:
    """Observables of one run (lengths in m, speeds in m/s).

    Attributes:
        regime: one of :data:`REGIMES`.
        vx: (n_periods,) period-averaged velocity V_x, m/s.
        cruise_speed: median |0.25 s running mean of V_x| away from the walls, m/s.
        vx2: <V_x^2> over the run, m^2/s^2.
        wall_contacts: number of wall episodes.
        reversals: episodes followed by a departure of ``depart`` from that wall.
        interior_reversals: spontaneous direction changes away from the walls.
    """

    regime: str
    vx: np.ndarray
    cruise_speed: float
    vx2: float
    wall_contacts: int
    reversals: int
    interior_reversals: int

    def summary(self) -> dict[str, float | int | str]:
        """The scalar observables in the CLI's units (cm, s), for JSON output."""
        return {
            "regime": self.regime,
            "cruise_speed_cm_s": 100 * self.cruise_speed,
            "vx2_cm2_s2": 1e4 * self.vx2,
            "wall_contacts": self.wall_contacts,
            "reversals": self.reversals,
            "interior_reversals": self.interior_reversals,
        }


def period_velocity(t: np.ndarray, x: np.ndarray, frequency: float) -> np.ndarray:
    """(n_periods,) m/s: V_x = (x(t + T) - x(t)) / T for consecutive plate periods T = 1/f.

    ``t`` must be uniformly sampled with an integer number of samples per period.
    """
    dt = t[1] - t[0]
    per = round(1.0 / (frequency * dt))
    if per < 1 or abs(per * dt * frequency - 1.0) > 1e-6:
        raise ValueError(f"record interval {dt!r} s does not divide the period 1/{frequency!r} s")
    xs = x[::per]
    return np.diff(xs) * frequency


def analyse(
    t: np.ndarray,
    x: np.ndarray,
    frequency: float,
    half_track: float,
    *,
    leave: float = 0.01,
    depart: float = 0.02,
    v_static: float = 5e-4,
    smooth: float = 0.25,
    transient: float = 0.5,
) -> Locomotion:
    """Classify one top-body track ``x(t)`` (m, s) on a track with walls at +-``half_track``.

    The first ``transient`` seconds (the initial buckling) are left out of every observable.
    """
    per = round(1.0 / (frequency * (t[1] - t[0])))
    skip = per * min(round(transient * frequency), (t.size - 1) // per - 1)
    t, x = t[skip:], x[skip:]
    vx = period_velocity(t, x, frequency)
    xp = x[::per][: vx.size + 1]
    side = np.where(x > half_track, 1, np.where(x < -half_track, -1, 0))  # every record: a
    episodes: list[tuple[int, int]] = []  # bounce can be shorter than a plate period
    current = 0
    reversals = 0
    departed = False
    for k, (s, xk) in enumerate(zip(side, x, strict=True)):
        if current and current * xk < half_track - leave:
            current = 0
        if s and s != current:
            episodes.append((int(s), k))
            current = int(s)
            departed = False
        if episodes and not departed and episodes[-1][0] * xk < half_track - depart:
            reversals += 1
            departed = True
    far = np.abs(x[: (xp.size - 1) * per]).reshape(-1, per).max(axis=1)
    away = far < half_track - leave  # the whole period away from both walls
    vs, ok = _running_mean(vx, away, frequency, smooth)
    cruise = float(np.median(np.abs(vs[ok]))) if ok.any() else 0.0
    interior = _interior_reversals(vs, ok, max(5e-4, 0.25 * cruise))
    vx2 = float(np.mean(vx**2))
    if cruise < v_static:
        regime = "static"
    elif interior:
        regime = "erratic"
    elif reversals:
        regime = "reversing"
    elif episodes:
        regime = "trapped"
    else:
        regime = "cruising"
    return Locomotion(regime, vx, cruise, vx2, len(episodes), reversals, interior)


def _running_mean(
    vx: np.ndarray, away: np.ndarray, frequency: float, smooth: float
) -> tuple[np.ndarray, np.ndarray]:
    """Running mean of V_x over ``smooth`` seconds, and whether the whole window was away."""
    w = min(max(1, round(smooth * frequency)), vx.size)
    vs = np.convolve(vx, np.ones(w) / w, mode="valid")
    ok = np.convolve(away.astype(float), np.ones(w), mode="valid") == w
    return vs, ok


def _interior_reversals(vs: np.ndarray, ok: np.ndarray, v_flip: float) -> int:
    """Flips of the running mean ``vs`` between > v_flip and < -v_flip, away from the walls."""
    count, sign = 0, 0
    for v, a in zip(vs, ok, strict=True):
        s = 1 if v > v_flip else (-1 if v < -v_flip else 0)
        if s == 0:
            continue
        if not a:
            sign = 0  # near a wall: any flip there belongs to the collision
            continue
        if sign and s != sign:
            count += 1
        sign = s
    return count
