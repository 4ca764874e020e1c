"""Input checks for every public configuration and argument, with one message style.

Every check raises ``ValueError`` (``TypeError`` for a value of the wrong kind where the
caller asks for it) worded as::

    <name> must be <what is allowed>, got <the value's repr>

so that a message names the argument, says what it may be and shows what it was. The physics,
the statistics, the envs and the command line all check through these functions; they sit at
the bottom of the package's layers (``tests/test_layers.py``) and import only NumPy.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from numbers import Integral, Real
from typing import Any, NoReturn, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

T = TypeVar("T")


def fail(name: str, allowed: str, value: object = None, *, got: str | None = None) -> NoReturn:
    """Raise ``ValueError("<name> must be <allowed>, got <value!r>")``.

    ``got`` replaces the value's repr with a description (``"an array of shape (2, 3)"``).
    """
    raise ValueError(f"{name} must be {allowed}, got {got if got is not None else repr(value)}")


def is_finite_real(value: object) -> bool:
    """Whether ``value`` is a finite real number (a ``bool`` is not one; a 0-d array may be)."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    return isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value)


def check_real(
    name: str,
    value: object,
    *,
    above: float | None = None,
    at_least: float | None = None,
    below: float | None = None,
    at_most: float | None = None,
) -> float:
    """``value`` as a float after checking it is a finite real number within the bounds.

    ``above``/``below`` are strict bounds, ``at_least``/``at_most`` inclusive ones; the message
    states the allowed range, e.g. ``"dt must be a finite number > 0, got -0.01"``.
    """
    limits = (("> ", above, float.__gt__), (">= ", at_least, float.__ge__))
    limits += (("< ", below, float.__lt__), ("<= ", at_most, float.__le__))
    allowed = " and ".join(f"{sign}{limit:g}" for sign, limit, _ in limits if limit is not None)
    ok = is_finite_real(value) and all(
        holds(float(value), float(limit))  # type: ignore[arg-type]
        for _, limit, holds in limits
        if limit is not None
    )
    if not ok:
        fail(name, f"a finite number {allowed}".strip(), value)
    return float(value)  # type: ignore[arg-type]


def check_positive(name: str, value: object, *, allow_zero: bool = False) -> float:
    """``value`` as a float after checking it is finite and > 0 (>= 0 with ``allow_zero``)."""
    if allow_zero:
        return check_real(name, value, at_least=0.0)
    return check_real(name, value, above=0.0)


def check_int(name: str, value: object, *, at_least: int | None = None) -> int:
    """``value`` as an int after checking it is an integer (not a bool) ``>= at_least``."""
    ok = isinstance(value, Integral) and not isinstance(value, bool)
    if not ok or (at_least is not None and value < at_least):
        fail(name, "an integer" + (f" >= {at_least}" if at_least is not None else ""), value)
    return int(value)  # type: ignore[arg-type]


def check_bool(name: str, value: object) -> bool:
    """``value`` after checking it is a ``bool`` (or NumPy's)."""
    if not isinstance(value, bool | np.bool_):
        fail(name, "True or False", value)
    return bool(value)


def check_choice(name: str, value: T, choices: Iterable[T]) -> T:
    """``value`` after checking it is one of ``choices`` (listed in the message)."""
    allowed = tuple(choices)
    if value not in allowed:
        fail(name, "one of " + ", ".join(repr(c) for c in allowed), value)
    return value


# -- arrays (the statistics' inputs) --------------------------------------------------------------


def finite_1d(name: str, values: ArrayLike, *, min_size: int = 1) -> NDArray[np.float64]:
    """``values`` as a 1D float64 array after checking shape, size and finiteness.

    Raises:
        ValueError: if the array is not 1D, has fewer than ``min_size`` samples, is not real,
            or holds NaN or infinite values (the message gives the first bad index).
    """
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an array of real numbers ({exc})") from exc
    if array.ndim != 1:
        fail(name, "1D", got=f"an array of shape {array.shape}")
    if array.size < min_size:
        fail(name, f"at least {min_size} samples long", got=f"{array.size} samples")
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        fail(name, "finite", got=f"{bad.size} NaN/inf value(s), the first at index {bad[0]}")
    return array


def same_size(**arrays: NDArray[Any]) -> None:
    """Raise ``ValueError`` unless every array has the same number of samples."""
    sizes = {name: array.shape[0] for name, array in arrays.items()}
    if len(set(sizes.values())) > 1:
        listed = ", ".join(f"{name}: {size}" for name, size in sizes.items())
        fail("the arrays", "of the same length", got=listed)


def increasing(name: str, t: NDArray[np.float64]) -> None:
    """Raise ``ValueError`` unless ``t`` is strictly increasing (the first offending index)."""
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0])
        fail(
            name,
            "strictly increasing",
            got=f"{name}[{i + 1}] = {t[i + 1]} after {name}[{i}] = {t[i]}",
        )


def value_range(range: tuple[float, float] | None) -> tuple[float, float] | None:
    """``range`` as ``(low, high)`` floats, checking it is finite with low < high."""
    if range is None:
        return None
    try:
        low, high = (float(v) for v in range)
    except (TypeError, ValueError):
        fail("range", "a pair (low, high) of numbers", range)
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        fail("range", "finite with low < high", range)
    return low, high


def bin_spec(bins: int | ArrayLike) -> int | NDArray[np.float64]:
    """``bins`` as a positive int or a strictly increasing 1D array of >= 2 edges."""
    if np.ndim(bins) == 0:
        if not isinstance(bins, int | np.integer) or isinstance(bins, bool) or bins < 1:
            fail("bins", "a positive integer or an array of edges", bins)
        return int(bins)
    edges = finite_1d("bins", bins, min_size=2)
    increasing("bins", edges)
    return edges
