"""Rendered trails: ring buffers of past positions, one convention for every core.

A trail of length ``L`` is an array ``(..., L, dim)``: the position after a tracker's step ``s``
sits at index ``s % L`` of its ``L`` axis (the position at reset is step 0), unset rows are NaN.
The walker core's compiled interval writes its trail this way
(:mod:`cilia_envs.envs.walker_interval`); the cilium and swarm cores use :func:`restart` and
:func:`record`. Nothing is copied per step, and a trail of length 0 (no ``render_mode``) costs
nothing.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def restart(trail: NDArray[np.float64], indices: ArrayLike, positions: ArrayLike) -> None:
    """Clear the trails of ``indices`` (first axis) and put ``positions`` at step 0."""
    trail[indices] = np.nan
    if trail.shape[-2]:
        trail[indices, ..., 0, :] = positions


def record(trail: NDArray[np.float64], positions: ArrayLike, steps: NDArray[np.int64]) -> None:
    """Write ``positions`` (``trail.shape[:-2] + (dim,)``) at each system's ``steps % L``.

    ``steps`` holds one step count per system of the first axis (after this step).
    """
    length = trail.shape[-2]
    if length:
        trail[np.arange(trail.shape[0]), ..., np.asarray(steps) % length, :] = positions


def ordered(trail: NDArray[np.float64], steps: int) -> NDArray[np.float64]:
    """One system's trail ``(..., L, dim)`` oldest first (unset rows stay NaN)."""
    length = trail.shape[-2]
    return trail if length == 0 else np.roll(trail, -((steps % length) + 1), axis=-2)


def trail_in_order(trail: NDArray[np.float64], steps: int) -> NDArray[np.float64]:
    """One tracker's trail ``(L, dim)`` oldest first, only the rows that are set."""
    rows = ordered(trail, steps)
    return rows[np.all(np.isfinite(rows), axis=-1)]
