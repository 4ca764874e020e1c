"""Input checks shared by the analysis modules; each raises ``ValueError`` saying what is wrong."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray


def finite_1d(name: str, values: ArrayLike, *, min_size: int = 1) -> NDArray[np.float64]:
    """Return ``values`` as a 1D float64 array after checking shape, size and finiteness.

    Args:
        name: the argument's name, used in the error message.
        values: anything ``np.asarray`` turns into a real array.
        min_size: the fewest samples allowed.

    Raises:
        ValueError: if the array is not 1D, has fewer than ``min_size`` samples, is not real,
            or holds NaN or infinite values (the message gives the first bad index).
    """
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an array of real numbers ({exc})") from exc
    if array.ndim != 1:
        raise ValueError(f"{name} must be 1D, got an array of shape {array.shape}")
    if array.size < min_size:
        raise ValueError(f"{name} must hold at least {min_size} samples, got {array.size}")
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise ValueError(
            f"{name} must be finite: {bad.size} NaN/inf value(s), the first at index {bad[0]}"
        )
    return array


def same_size(**arrays: NDArray) -> None:
    """Raise ``ValueError`` unless every array has the same number of samples."""
    sizes = {name: array.shape[0] for name, array in arrays.items()}
    if len(set(sizes.values())) > 1:
        listed = ", ".join(f"{name}: {size}" for name, size in sizes.items())
        raise ValueError(f"arrays must have the same length, got {listed}")


def increasing(name: str, t: NDArray[np.float64]) -> None:
    """Raise ``ValueError`` unless ``t`` is strictly increasing (the first offending index)."""
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"{name} must be strictly increasing: {name}[{i + 1}] = {t[i + 1]} follows "
            f"{name}[{i}] = {t[i]}"
        )


def positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float after checking it is finite and > 0 (>= 0 if allowed)."""
    number = float(value)
    if not math.isfinite(number) or number < 0 or (number == 0 and not allow_zero):
        allowed = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be a finite number {allowed}, got {value!r}")
    return number


def value_range(range: tuple[float, float] | None) -> tuple[float, float] | None:
    """Return ``range`` as ``(low, high)`` floats, checking it is finite with low < high."""
    if range is None:
        return None
    try:
        low, high = (float(v) for v in range)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"range must be a pair (low, high) of numbers, got {range!r}") from exc
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise ValueError(f"range must be finite with low < high, got {range!r}")
    return low, high


def bin_spec(bins: int | ArrayLike) -> int | NDArray[np.float64]:
    """Return ``bins`` as a positive int or a strictly increasing 1D array of >= 2 edges."""
    if np.ndim(bins) == 0:
        if not isinstance(bins, int | np.integer) or isinstance(bins, bool) or bins < 1:
            raise ValueError(f"bins must be a positive integer or an array of edges, got {bins!r}")
        return int(bins)
    edges = finite_1d("bins", bins, min_size=2)
    increasing("bins", edges)
    return edges
