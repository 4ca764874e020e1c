"""Locomotion modes of a walker, sample by sample, with hysteresis.

The modes are the lobes of the paper's distributions (Fig. 4A-ii, S9D, S10A): translation at
finite |V| and omega ~ 0, clockwise and counter-clockwise rotation at finite omega and small
|V|; a walker that does neither is static (2D) or trapped at a wall (1D track, Fig. 2).

## The rule
Each locomotion mode k has a dimensionless score ``s_k``, about 1 when the walker is in the
middle of that lobe:

- 2D (:func:`classify_2d`): translation ``a = |V| / v_ref``, clockwise rotation
  ``b_cw = -omega / omega_ref``, counter-clockwise rotation ``b_ccw = omega / omega_ref``
  (so ``|omega| / omega_ref`` is the score of the rotation in the sense the walker turns, and
  the other one is negative);
- 1D (:func:`classify_1d`): translation ``a = |V_x| / v_ref``.

``v_ref`` and ``omega_ref`` are the caller's scales, typically the peak positions v0 and
|omega0| (:mod:`cilia_envs.analysis.peaks`). With ``0 < leave <= enter``, a Schmitt trigger per
sample, starting from the rest mode (STATIC in 2D, the chosen rest mode in 1D):

1. Mode k *dominates* when ``s_k > s_j`` for every other mode j. A mode is *entered* when it
   dominates and ``s_k >= enter``.
2. While in mode k, the walker stays in k as long as ``s_k >= leave``, unless another mode j
   *takes over*: ``s_j >= enter > s_k`` and j dominates.
3. When it leaves k (``s_k < leave``, or a take-over), the new mode is the entered mode if
   there is one (rule 1), else the rest mode.

So a score must rise above ``enter`` to start a mode and fall below ``leave`` to end it: noise
that makes a score cross one threshold back and forth does not switch modes, as it would with a
plain threshold (``leave == enter``). A direct change between two locomotion modes needs the new
score above ``enter`` and the old one below it.

Then, with ``min_dwell > 1``, runs shorter than ``min_dwell`` samples are relabelled, left to
right: a short run takes the mode of the run before it (once that one is final); short runs at
the start take the mode of the first run that is long enough (nothing changes if none is).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from cilia_envs.validation import check_positive, finite_1d, same_size

#: Default score to enter a mode (half-way to the centre of its lobe).
DEFAULT_ENTER = 0.5
#: Default score below which a mode is left.
DEFAULT_LEAVE = 0.25


@dataclass(frozen=True)
class ModeDefinition:
    """A named mode classifier: Schmitt thresholds and a minimum dwell in time units.

    Switching rates depend on these choices (``docs/analysis.md``, "Which classifier"), so a
    rate is quoted with the definition that produced it (:meth:`describe`).

    Attributes:
        enter: score at which a mode is entered (> 0).
        leave: score below which it is left (0 < leave <= enter).
        min_dwell: runs shorter than this are relabelled (time units of the samples, >= 0).
    """

    enter: float = DEFAULT_ENTER
    leave: float = DEFAULT_LEAVE
    min_dwell: float = 0.0

    def __post_init__(self) -> None:
        for name in ("enter", "leave", "min_dwell"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise ValueError(f"{name} must be a finite number, got {value!r}")
        if not 0 < self.leave <= self.enter:
            raise ValueError(f"need 0 < leave <= enter, got leave={self.leave}, enter={self.enter}")
        if self.min_dwell < 0:
            raise ValueError(f"min_dwell must be >= 0 (time units), got {self.min_dwell!r}")

    def dwell_samples(self, sample_every: float) -> int:
        """``min_dwell`` in samples of spacing ``sample_every`` (> 0), rounded to the nearest."""
        return round(self.min_dwell / check_positive("sample_every", sample_every))

    def describe(self) -> str:
        """One line naming the rule, e.g. for ``cilia-envs stats``."""
        return (
            f"Schmitt trigger, enter {self.enter:g}, leave {self.leave:g}; runs shorter than "
            f"{self.min_dwell:g} time units merged into their neighbours"
        )


#: The definition ``docs/analysis.md`` recommends for switching rates: a 10 time-unit dwell,
#: above which the rate no longer depends on the thresholds (D = 0.3, ``experiments/
#: classifier_sensitivity.py``). ``cilia-envs stats`` keeps ``min_dwell = 1`` by default (the
#: numbers in the docs were measured with it); ``--min-dwell 10`` selects this one.
RECOMMENDED_DEFINITION = ModeDefinition(enter=0.5, leave=0.25, min_dwell=10.0)


class Mode(IntEnum):
    """Locomotion modes; "cw" (clockwise) means omega < 0."""

    STATIC = 0
    TRANSLATION = 1
    ROTATION_CW = 2
    ROTATION_CCW = 3
    TRAPPED = 4


#: The modes that move the walker; switches are changes between two of them.
LOCOMOTION_MODES: frozenset[Mode] = frozenset(
    {Mode.TRANSLATION, Mode.ROTATION_CW, Mode.ROTATION_CCW}
)


@njit(cache=True, inline="always")
def schmitt_step(scores, current, enter, leave):  # pragma: no cover (compiled; see the tests)
    """One sample of the Schmitt trigger: the new mode index from the scores ``(K,)`` of a sample.

    ``current`` and the result are column indices of the scores, -1 for the rest mode (rules
    1–3 of the module docstring). :func:`classify_2d`, :func:`classify_1d` and the envs'
    per-step mode update all go through this function.
    """
    k = scores.shape[0]
    best = 0
    unique = True
    for j in range(1, k):
        if scores[j] > scores[best]:
            best = j
            unique = True
        elif scores[j] == scores[best]:
            unique = False
    entered = best if unique and scores[best] >= enter else -1
    if current >= 0:
        own = scores[current]
        takeover = entered >= 0 and entered != current and own < enter
        if own < leave or takeover:
            return entered
        return current
    return entered


@njit(cache=True)
def _schmitt(scores, enter, leave):  # pragma: no cover (compiled; checked against a reference)
    """Index of the mode (column of ``scores``, shape (N, K)) per sample, -1 for the rest mode."""
    n = scores.shape[0]
    state = np.empty(n, dtype=np.int64)
    current = -1
    for i in range(n):
        current = schmitt_step(scores[i], current, enter, leave)
        state[i] = current
    return state


def _remove_short_runs(modes: NDArray[np.int8], min_dwell: int) -> NDArray[np.int8]:
    """Relabel runs shorter than ``min_dwell`` samples (the module docstring's rule)."""
    starts = np.flatnonzero(np.diff(modes, prepend=np.int8(-1)) != 0)
    lengths = np.diff(np.append(starts, modes.size))
    labels = modes[starts].copy()
    long_runs = np.flatnonzero(lengths >= min_dwell)
    if long_runs.size == 0:
        return modes
    labels[: long_runs[0]] = labels[long_runs[0]]
    for r in range(long_runs[0] + 1, labels.size):
        if lengths[r] < min_dwell:
            labels[r] = labels[r - 1]
    return np.repeat(labels, lengths)


def _classify(
    scores: NDArray[np.float64],
    labels: tuple[Mode, ...],
    rest: Mode,
    enter: float,
    leave: float,
    min_dwell: int,
) -> NDArray[np.int8]:
    enter = check_positive("enter", enter)
    leave = check_positive("leave", leave)
    if leave > enter:
        raise ValueError(f"need 0 < leave <= enter, got leave={leave} > enter={enter}")
    if isinstance(min_dwell, bool) or not isinstance(min_dwell, int | np.integer) or min_dwell < 0:
        raise ValueError(f"min_dwell must be an integer >= 0 (samples), got {min_dwell!r}")
    index = _schmitt(np.ascontiguousarray(scores), enter, leave)
    table = np.array([*labels, rest], dtype=np.int8)  # index -1 picks the rest mode
    modes = table[index]
    return _remove_short_runs(modes, int(min_dwell)) if min_dwell > 1 else modes


def classify_2d(
    speed: ArrayLike,
    omega: ArrayLike,
    v_ref: float,
    omega_ref: float,
    enter: float = DEFAULT_ENTER,
    leave: float = DEFAULT_LEAVE,
    min_dwell: int = 0,
) -> NDArray[np.int8]:
    """Return the locomotion mode of each sample of a 2D trajectory.

    Scores ``a = speed / v_ref``, ``b_cw = -omega / omega_ref``, ``b_ccw = omega / omega_ref``
    and the hysteresis and dwell rules of the module docstring; the rest mode is STATIC.

    Args:
        speed: |V| per sample, shape (N,), >= 0 (L/T).
        omega: rotation rate per sample, shape (N,) (rad/T).
        v_ref: speed scale of the translational mode, e.g. v0 (L/T, > 0).
        omega_ref: rotation-rate scale of the rotational modes, e.g. |omega0| (rad/T, > 0).
        enter: score at which a mode is entered (> 0).
        leave: score below which a mode is left (0 < leave <= enter; equal for no hysteresis).
        min_dwell: runs shorter than this many samples are relabelled (0 or 1: none).

    Returns:
        :class:`Mode` values (STATIC, TRANSLATION, ROTATION_CW, ROTATION_CCW), int8, shape (N,).

    Raises:
        ValueError: on empty, non-finite or unequal-length inputs, negative speeds, scales that
            are not > 0, or thresholds that break ``0 < leave <= enter`` or ``min_dwell >= 0``.
    """
    speeds = finite_1d("speed", speed)
    rates = finite_1d("omega", omega)
    same_size(speed=speeds, omega=rates)
    if speeds.min() < 0:
        raise ValueError(f"speed must be >= 0 (it is |V|), got a minimum of {speeds.min()}")
    v_scale = check_positive("v_ref", v_ref)
    omega_scale = check_positive("omega_ref", omega_ref)
    scores = np.column_stack((speeds / v_scale, -rates / omega_scale, rates / omega_scale))
    labels = (Mode.TRANSLATION, Mode.ROTATION_CW, Mode.ROTATION_CCW)
    return _classify(scores, labels, Mode.STATIC, enter, leave, min_dwell)


def classify_1d(
    vx: ArrayLike,
    v_ref: float,
    enter: float = DEFAULT_ENTER,
    leave: float = DEFAULT_LEAVE,
    min_dwell: int = 0,
    rest: Mode = Mode.TRAPPED,
) -> NDArray[np.int8]:
    """Return TRANSLATION or the rest mode for each sample of a 1D (track) trajectory.

    Score ``a = |V_x| / v_ref`` with the hysteresis and dwell rules of the module docstring.
    On a track a walker that stops has stopped at a wall (Fig. 2's trapped regime), hence the
    default rest mode TRAPPED; pass ``rest=Mode.STATIC`` for a walker that never moves.

    Args:
        vx: V_x per sample, shape (N,) (L/T).
        v_ref: speed scale, e.g. the peak of |V_x| (L/T, > 0).
        enter: score at which translation is entered (> 0).
        leave: score below which it is left (0 < leave <= enter).
        min_dwell: runs shorter than this many samples are relabelled (0 or 1: none).
        rest: TRAPPED or STATIC.

    Returns:
        :class:`Mode` values, int8, shape (N,).

    Raises:
        ValueError: on empty or non-finite ``vx``, ``v_ref`` not > 0, invalid thresholds, or
            another rest mode.
    """
    velocities = finite_1d("vx", vx)
    if rest not in (Mode.TRAPPED, Mode.STATIC):
        raise ValueError(f"rest must be Mode.TRAPPED or Mode.STATIC, got {rest!r}")
    scores = (np.abs(velocities) / check_positive("v_ref", v_ref))[:, None]
    return _classify(scores, (Mode.TRANSLATION,), Mode(rest), enter, leave, min_dwell)


def mode_fractions(modes: ArrayLike) -> dict[str, float]:
    """Return the fraction of samples in each mode (time fractions for even sampling).

    Args:
        modes: :class:`Mode` values, shape (N,), N >= 1.

    Returns:
        Keys ``"translation"``, ``"rotation"`` (cw + ccw), ``"rotation_cw"``,
        ``"rotation_ccw"``, ``"static"``, ``"trapped"``; the values other than ``"rotation"``
        sum to 1.

    Raises:
        ValueError: on an empty or non-1D array or values that are not modes.
    """
    labels = validate_modes(modes)
    counts = np.bincount(labels, minlength=len(Mode)) / labels.size
    fractions = {mode.name.lower(): float(counts[mode]) for mode in Mode}
    return {
        "translation": fractions["translation"],
        "rotation": fractions["rotation_cw"] + fractions["rotation_ccw"],
        "rotation_cw": fractions["rotation_cw"],
        "rotation_ccw": fractions["rotation_ccw"],
        "static": fractions["static"],
        "trapped": fractions["trapped"],
    }


def validate_modes(modes: ArrayLike) -> NDArray[np.int8]:
    """Return ``modes`` as a 1D int8 array of :class:`Mode` values, or raise ``ValueError``."""
    array = np.asarray(modes)
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"modes must be a non-empty 1D array, got shape {array.shape}")
    if not np.issubdtype(array.dtype, np.integer):
        raise ValueError(f"modes must hold integer Mode values, got dtype {array.dtype}")
    bad = np.flatnonzero((array < 0) | (array >= len(Mode)))
    if bad.size:
        raise ValueError(
            f"modes[{bad[0]}] = {array[bad[0]]} is not a Mode (allowed: "
            f"{', '.join(f'{m.value} {m.name}' for m in Mode)})"
        )
    return array.astype(np.int8)


# -- one sample at a time (the envs' step) --------------------------------------------------------
#: Reference scales of the mode classifier never fall below this fraction of ``V_ref``.
MODE_SCALE_FLOOR = 0.1
#: Classifier thresholds on the scores ``|V| / a(Gamma)`` and ``omega / (a omega_v)``: the
#: scales are the noiseless cruise speed and vortex rate, and noise lowers both (a 5x5 walker
#: at the paper's D = 0.2 cruises at about half its noiseless speed), hence thresholds lower
#: than the statistics' defaults, which expect measured peak positions as scales.
MODE_ENTER = 0.3
MODE_LEAVE = 0.15


@njit(cache=True, inline="always")
def motion_scores(vx, vy, omega, drive, rotation_rate, floor):
    """The envs' 2D mode scores of one interval: ``(|V| / v_ref, omega / (v_ref omega_v))``.

    ``v_ref = max(drive, floor)`` is the cruise speed the interval's drive sustains (``V0``,
    floored at :data:`MODE_SCALE_FLOOR` so that an undriven walker's jitter scores low) and
    ``omega_v`` (``rotation_rate``) the design's vortex rotation rate per unit drive. The
    walker envs' compiled interval and the swarm both score with it.
    """
    v_ref = max(drive, floor)
    return math.hypot(vx, vy) / v_ref, omega / (v_ref * rotation_rate)


@njit(cache=True)
def motion_scores_rows(velocity, drive, rotation_rate, floor):
    """:func:`motion_scores` of each row of ``velocity`` ``(n, 3)`` (V_x, V_y, omega)."""
    n = velocity.shape[0]
    speed = np.empty(n)
    omega = np.empty(n)
    for i in range(n):
        speed[i], omega[i] = motion_scores(
            velocity[i, 0], velocity[i, 1], velocity[i, 2], drive[i], rotation_rate, floor
        )
    return speed, omega


@njit(cache=True, inline="always")
def next_mode_2d(mode, speed_score, omega_score, enter, leave, scores):  # pragma: no cover
    """:func:`next_mode` in 2D: the Schmitt trigger on (speed, -omega, omega) scores."""
    current = -1
    if mode == Mode.TRANSLATION:
        current = 0
    elif mode == Mode.ROTATION_CW:
        current = 1
    elif mode == Mode.ROTATION_CCW:
        current = 2
    scores[0] = speed_score
    scores[1] = -omega_score
    scores[2] = omega_score
    index = schmitt_step(scores, current, enter, leave)
    if index == 0:
        return Mode.TRANSLATION
    if index == 1:
        return Mode.ROTATION_CW
    if index == 2:
        return Mode.ROTATION_CCW
    return Mode.STATIC


@njit(cache=True, inline="always")
def next_mode_1d(mode, speed_score, near_wall, driven, enter, leave, scores):  # pragma: no cover
    """:func:`next_mode` in 1D: the trigger on ``|speed|``; at rest, TRAPPED if driven at a wall."""
    scores[0] = abs(speed_score)
    index = schmitt_step(scores, 0 if mode == Mode.TRANSLATION else -1, enter, leave)
    if index == 0:
        return Mode.TRANSLATION
    return Mode.TRAPPED if near_wall and driven else Mode.STATIC


@njit(cache=True, inline="always")
def next_mode(dim, mode, speed_score, omega_score, near_wall, driven, enter, leave, scores):
    """The mode after one interval (the envs' docstrings: 2D Schmitt trigger; 1D rest rule)."""
    if dim == 2:
        return next_mode_2d(mode, speed_score, omega_score, enter, leave, scores)
    return next_mode_1d(mode, speed_score, near_wall, driven, enter, leave, scores)


def update_modes(
    previous: NDArray[np.int8],
    speed_score: NDArray[np.float64],
    omega_score: NDArray[np.float64] | None,
) -> NDArray[np.int8]:
    """Advance the statistics' mode classifier by one sample for each of B walkers.

    The rule of :mod:`cilia_envs.analysis.modes` with the envs' thresholds
    (:data:`MODE_ENTER`, :data:`MODE_LEAVE`), stepped from each walker's previous mode by
    :func:`~cilia_envs.analysis.modes.schmitt_step` (so a walker's labels over an episode are
    what ``classify_2d`` / ``classify_1d`` give its whole series).

    Args:
        previous: ``(B,)`` previous modes (TRANSLATION / ROTATION_* / a rest mode).
        speed_score: ``(B,)`` ``|V| / v_ref``.
        omega_score: ``(B,)`` ``omega / omega_ref`` (2D) or None (1D).

    Returns:
        ``(B,)`` int8 modes; in 1D the rest mode is returned as ``Mode.TRAPPED``.
    """
    prev = np.ascontiguousarray(previous, dtype=np.int8)
    speed = np.ascontiguousarray(speed_score, dtype=np.float64)
    if omega_score is None:
        return _update_modes(1, prev, speed, np.zeros_like(speed), MODE_ENTER, MODE_LEAVE)
    omega = np.ascontiguousarray(omega_score, dtype=np.float64)
    return _update_modes(2, prev, speed, omega, MODE_ENTER, MODE_LEAVE)


@njit(cache=True)
def _update_modes(dim, previous, speed, omega, enter, leave):  # pragma: no cover (compiled)
    out = np.empty(previous.shape[0], dtype=np.int8)
    scores = np.zeros(3 if dim == 2 else 1)
    for b in range(previous.shape[0]):
        # 1D: near_wall = driven = True makes TRAPPED the rest mode (callers refine it)
        out[b] = next_mode(dim, previous[b], speed[b], omega[b], True, True, enter, leave, scores)
    return out
