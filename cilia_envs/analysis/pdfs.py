"""Normalised histograms: the probability densities of the paper's figures.

The densities integrate to 1 over the histogram's range: ``sum(density * widths) == 1`` in 1D and
``sum(density * area) == 1`` in 2D, so their units are the inverse of the samples' (e.g. T/L for
a velocity PDF). Samples outside ``range`` are left out before normalising, so the density is
the one conditioned on the range. Typical planes: ``pdf_2d(speed, omega, ...)`` (|V|-omega,
Fig. 4A-ii and S10A) and ``pdf_2d(v_par, v_perp, ...)`` (V_par-V_perp, Fig. 4A-i).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cilia_envs.validation import bin_spec, finite_1d, same_size, value_range

Range = tuple[float, float]


def _centers(edges: NDArray[np.float64]) -> NDArray[np.float64]:
    return 0.5 * (edges[1:] + edges[:-1])


def _require_counted(counted: int, range: object) -> None:
    if counted == 0:
        raise ValueError(f"no sample lies inside range={range!r}; widen it or pass range=None")


def pdf_1d(
    samples: ArrayLike, bins: int | ArrayLike, range: Range | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the bin centres and the normalised density of ``samples``.

    Args:
        samples: shape (N,), N >= 1, finite.
        bins: number of equal bins over ``range``, or the bin edges (increasing).
        range: ``(low, high)`` of the bins; None spans the samples' minimum to maximum.

    Returns:
        ``(centers, density)``, each of shape (n_bins,).

    Raises:
        ValueError: on an empty or non-finite sample, invalid bins or range, or when no
            sample lies inside the range.
    """
    edges, counts = histogram_1d(samples, bins, range)
    return _centers(edges), counts / (counts.sum() * np.diff(edges))


def histogram_1d(
    samples: ArrayLike, bins: int | ArrayLike, range: Range | None = None
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Return the bin edges and the counts of ``samples`` (the inputs of :func:`pdf_1d`).

    Raises:
        ValueError: as :func:`pdf_1d`.
    """
    values = finite_1d("samples", samples)
    counts, edges = np.histogram(values, bins=bin_spec(bins), range=value_range(range))
    _require_counted(int(counts.sum()), range)
    return edges, counts


def pdf_2d(
    a: ArrayLike,
    b: ArrayLike,
    bins: int | ArrayLike | tuple[int | ArrayLike, int | ArrayLike],
    range: tuple[Range, Range] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Return the bin centres along ``a`` and ``b`` and their normalised joint density.

    Args:
        a: first coordinate of the samples, shape (N,), N >= 1, finite (the x axis).
        b: second coordinate, shape (N,), finite (the y axis).
        bins: one spec for both axes (a count or edges) or a pair ``(bins_a, bins_b)``.
        range: ``((a_low, a_high), (b_low, b_high))``, or None for the samples' extent.

    Returns:
        ``(a_centers, b_centers, density)`` with ``density[i, j]`` the density at
        ``(a_centers[i], b_centers[j])`` (shape (n_a, n_b); transpose it for ``imshow``).

    Raises:
        ValueError: on empty, non-finite or unequal-length samples, invalid bins or ranges, or
            when no sample lies inside the ranges.
    """
    first = finite_1d("a", a)
    second = finite_1d("b", b)
    same_size(a=first, b=second)
    if isinstance(bins, tuple):
        if len(bins) != 2:
            raise ValueError(f"bins must be one spec or a pair (bins_a, bins_b), got {bins!r}")
        specs = [bin_spec(spec) for spec in bins]
    else:
        specs = [bin_spec(bins)] * 2
    if range is None:
        bounds = None
    elif len(range) != 2:
        raise ValueError(f"range must be ((a_low, a_high), (b_low, b_high)), got {range!r}")
    else:
        bounds = [value_range(axis_range) for axis_range in range]
    counts, edges_a, edges_b = np.histogram2d(first, second, bins=specs, range=bounds)
    _require_counted(int(counts.sum()), range)
    area = np.outer(np.diff(edges_a), np.diff(edges_b))
    return _centers(edges_a), _centers(edges_b), counts / (counts.sum() * area)
