"""Switching between locomotion modes: events, rates, dwell times, and collisions.

Input is a mode sequence (:mod:`cilia_envs.analysis.modes`) sampled at increasing times ``t``.
A *run* is a maximal block of consecutive samples in one mode; sample ``i`` stands for the
interval ``[t_i, t_{i+1})`` (the last one for the interval of the same length as the one
before), so a run from sample ``i`` to ``j`` lasts ``t_{j+1} - t_i``.

## What a switch is
A switch is a change between two different *locomotion* modes (TRANSLATION, ROTATION_CW,
ROTATION_CCW). The walker may pass through non-locomotion runs (STATIC or TRAPPED) on the way,
as it does when a collision stops it for a moment, as long as that spell lasts at most
``max_gap``:

- ``TRANSLATION -> ROTATION_CCW`` is a switch; so is ``TRANSLATION -> STATIC -> ROTATION_CCW``
  when the STATIC spell lasts <= ``max_gap``;
- ``ROTATION_CW -> ROTATION_CCW`` is a switch (a reversal of the spin);
- ``TRANSLATION -> STATIC -> TRANSLATION`` is not (the mode did not change), and neither is a
  change across a non-locomotion spell longer than ``max_gap`` (a stop, then a new start).

The switch's time is the first sample of the new mode's run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cilia_envs.analysis.modes import LOCOMOTION_MODES, Mode, validate_modes
from cilia_envs.validation import check_positive, finite_1d, increasing, same_size


@dataclass(frozen=True)
class SwitchEvents:
    """Switches of a mode sequence, in time order, as arrays of equal length.

    Attributes:
        time: time of each switch, the first sample of the new mode (T).
        from_mode: the locomotion mode before it (:class:`Mode` values, int8).
        to_mode: the locomotion mode after it (int8).
        gap: duration of the non-locomotion spell crossed, 0 for a direct change (T).
    """

    time: NDArray[np.float64]
    from_mode: NDArray[np.int8]
    to_mode: NDArray[np.int8]
    gap: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.time.size)


@dataclass(frozen=True)
class _Runs:
    """Runs of a mode sequence: first sample, label and duration of each."""

    start: NDArray[np.int64]
    mode: NDArray[np.int8]
    duration: NDArray[np.float64]


def _runs(modes: ArrayLike, t: ArrayLike) -> tuple[_Runs, NDArray[np.float64]]:
    labels = validate_modes(modes)
    times = finite_1d("t", t, min_size=2)
    same_size(modes=labels, t=times)
    increasing("t", times)
    edges = np.append(times, 2 * times[-1] - times[-2])  # sample i spans [edges[i], edges[i+1])
    start = np.flatnonzero(np.diff(labels, prepend=np.int8(-1)) != 0)
    stop = np.append(start[1:], labels.size)
    return _Runs(start=start, mode=labels[start], duration=edges[stop] - edges[start]), times


def switching_events(modes: ArrayLike, t: ArrayLike, max_gap: float = math.inf) -> SwitchEvents:
    """Return the switches between locomotion modes (the module docstring's definition).

    Args:
        modes: :class:`Mode` values, shape (N,), N >= 2.
        t: sample times, shape (N,), strictly increasing (T).
        max_gap: longest non-locomotion spell a switch may cross (T, >= 0; ``inf``: any,
            ``0``: direct changes only).

    Returns:
        The switches, in time order.

    Raises:
        ValueError: on invalid modes or times, unequal lengths, or a negative ``max_gap``.
    """
    if not max_gap >= 0:
        raise ValueError(f"max_gap must be >= 0 (or inf), got {max_gap!r}")
    runs, times = _runs(modes, t)
    moving = np.flatnonzero(np.isin(runs.mode, [int(m) for m in LOCOMOTION_MODES]))
    before, after = moving[:-1], moving[1:]
    # the non-locomotion runs between two successive locomotion runs are runs before+1..after-1
    cumulative = np.concatenate(([0.0], np.cumsum(runs.duration)))
    gap = cumulative[after] - cumulative[before + 1]
    is_switch = (runs.mode[before] != runs.mode[after]) & (gap <= max_gap)
    return SwitchEvents(
        time=times[runs.start[after[is_switch]]],
        from_mode=runs.mode[before[is_switch]],
        to_mode=runs.mode[after[is_switch]],
        gap=gap[is_switch],
    )


def switching_rate(events: SwitchEvents, total_time: float, per: float = 1000.0) -> float:
    """Return the number of switches per ``per`` time units: ``len(events) * per / total_time``.

    Args:
        events: the switches of a trajectory.
        total_time: duration of the trajectory (T, > 0).
        per: the time unit of the rate (T, > 0); the default counts switches per 1000 T.

    Raises:
        ValueError: if ``total_time`` or ``per`` is not > 0.
    """
    duration = check_positive("total_time", total_time)
    return len(events) * check_positive("per", per) / duration


def dwell_times(
    modes: ArrayLike, t: ArrayLike, include_censored: bool = False
) -> dict[Mode, NDArray[np.float64]]:
    """Return the durations of the runs of each mode.

    The first and the last run are cut by the start and end of the recording, so their true
    durations are unknown; they are left out unless ``include_censored``.

    Args:
        modes: :class:`Mode` values, shape (N,), N >= 2.
        t: sample times, shape (N,), strictly increasing (T).
        include_censored: keep the first and the last run.

    Returns:
        For every :class:`Mode`, the durations of its runs in time order (T; empty if none).

    Raises:
        ValueError: on invalid modes or times, or unequal lengths.
    """
    runs, _ = _runs(modes, t)
    keep = np.ones(runs.mode.size, dtype=bool)
    if not include_censored:
        keep[[0, -1]] = False
    return {mode: runs.duration[keep & (runs.mode == mode)] for mode in Mode}


def near_collision_fraction(
    event_times: ArrayLike, contact: ArrayLike, t: ArrayLike, window: float
) -> float:
    """Return the fraction of switches with a contact within ``window`` of them.

    A switch at time ``t_s`` is near a collision when ``contact`` is true at some sample ``i``
    with ``|t_i - t_s| <= window`` (before or after it).

    Args:
        event_times: switch times, shape (E,) (T), e.g. ``switching_events(...).time``.
        contact: per sample, whether the walker touches a wall or another walker, shape (N,),
            booleans (or 0/1).
        t: sample times of ``contact``, shape (N,), strictly increasing (T).
        window: half-width of the time window (T, >= 0).

    Returns:
        The fraction in [0, 1], or NaN when there is no switch (E = 0).

    Raises:
        ValueError: on non-finite event times, non-boolean contacts, invalid times, unequal
            lengths, or a negative window.
    """
    events = finite_1d("event_times", event_times, min_size=0)
    touching = np.asarray(contact)
    if touching.dtype != bool:
        if not np.issubdtype(touching.dtype, np.number) or not np.isin(touching, [0, 1]).all():
            raise ValueError("contact must hold booleans (or 0/1 values)")
        touching = touching.astype(bool)
    times = finite_1d("t", t)
    if touching.ndim != 1:
        raise ValueError(f"contact must be 1D, got shape {touching.shape}")
    same_size(contact=touching, t=times)
    increasing("t", times)
    half_width = check_positive("window", window, allow_zero=True)
    if events.size == 0:
        return math.nan
    contact_times = times[touching]
    if contact_times.size == 0:
        return 0.0
    first_after = np.searchsorted(contact_times, events - half_width, side="left")
    nearest = contact_times[np.minimum(first_after, contact_times.size - 1)]
    near = (first_after < contact_times.size) & (nearest <= events + half_width)
    return float(np.mean(near))
