"""Statistics of walkers on a 1D track (Fig. 2C-H, Fig. S7H, S8H).

On a track the walker's velocity ``V_x`` (along the track, L/T) tells the regimes apart: its
PDF is sharply peaked at ``V_x = 0`` in the trapped regime and bimodal at ``+-v0`` in the
reversing regime (Fig. 2C); the second moment ``<V_x^2>`` jumps at the transition (Fig. 2E);
the statistical weight of the trapped state is the fraction of time with ``|V_x|`` below a
threshold (Fig. S7H, S8H).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cilia_envs.analysis.pdfs import pdf_1d
from cilia_envs.validation import check_positive, finite_1d


def trapped_fraction(vx: ArrayLike, threshold: float) -> float:
    """Return the statistical weight of the trapped state, the fraction of ``|V_x| < threshold``.

    Args:
        vx: V_x samples, shape (N,), N >= 1, evenly spaced in time (L/T).
        threshold: speed below which the walker counts as trapped (L/T, > 0), e.g. a small
            fraction of the cruise velocity v0.

    Returns:
        The fraction in [0, 1].

    Raises:
        ValueError: on empty or non-finite ``vx`` or a threshold that is not > 0.
    """
    velocities = finite_1d("vx", vx)
    return float(np.mean(np.abs(velocities) < check_positive("threshold", threshold)))


def second_moment(vx: ArrayLike) -> float:
    """Return ``<V_x^2>``, the mean of the squared velocity ((L/T)^2).

    Raises:
        ValueError: on empty or non-finite ``vx``.
    """
    velocities = finite_1d("vx", vx)
    return float(np.mean(velocities**2))


def vx_pdf(
    vx: ArrayLike, bins: int | ArrayLike = 101, limit: float | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the PDF of ``V_x`` on bins symmetric about 0 (Fig. 2C, F).

    Args:
        vx: V_x samples, shape (N,) (L/T).
        bins: number of equal bins on ``[-limit, limit]`` (odd by default, so that a bin is
            centred on ``V_x = 0`` where the trapped peak sits), or explicit edges.
        limit: half-width of the range (L/T, > 0); None uses ``max|V_x|``.

    Returns:
        ``(centers, density)`` as :func:`cilia_envs.analysis.pdfs.pdf_1d`.

    Raises:
        ValueError: on invalid samples, bins or limit.
    """
    velocities = finite_1d("vx", vx)
    if limit is None:
        limit = float(np.abs(velocities).max()) or 1.0  # all zero: any symmetric range will do
    half_width = check_positive("limit", limit)
    return pdf_1d(velocities, bins, (-half_width, half_width))
