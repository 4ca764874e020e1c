"""A branch-light ``sincos`` for the kernels' hot loops.

The unit angles need ``cos theta_i`` and ``sin theta_i`` at every step; the C library's pair
of calls was the largest cost of a 2D step. :func:`sincos` reduces the argument by Cody–Waite
with ``pi/2`` split in three parts (exact products for ``|x| < 2^20``), then evaluates the
Taylor polynomials of sin (degree 15) and cos (degree 16) on ``|r| <= pi/4``, whose truncation
error is below 2e-17 there, and picks the quadrant. Measured error against the C library:
below 1e-15 for ``|x| <= 1e5`` (``tests/physics/test_fastmath.py``).
"""

from __future__ import annotations

import math

from numba import njit

_TWO_OVER_PI = 0.6366197723675814
# pi/2 = _PIO2_1 + _PIO2_2 + _PIO2_3, the first two with 33 significant bits (fdlibm's split)
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624879595063154e-21

_S3 = -1.0 / 6.0
_S5 = 1.0 / 120.0
_S7 = -1.0 / 5040.0
_S9 = 1.0 / 362880.0
_S11 = -1.0 / 39916800.0
_S13 = 1.0 / 6227020800.0
_S15 = -1.0 / 1307674368000.0
_C4 = 1.0 / 24.0
_C6 = -1.0 / 720.0
_C8 = 1.0 / 40320.0
_C10 = -1.0 / 3628800.0
_C12 = 1.0 / 479001600.0
_C14 = -1.0 / 87178291200.0
_C16 = 1.0 / 20922789888000.0


@njit(cache=True, inline="always")
def sincos(x):
    """Return ``(sin x, cos x)`` for a float64 ``x`` (accurate to ~1e-16 for ``|x| <= 1e5``)."""
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    r2 = r * r
    s = r + r * r2 * (
        _S3 + r2 * (_S5 + r2 * (_S7 + r2 * (_S9 + r2 * (_S11 + r2 * (_S13 + r2 * _S15)))))
    )
    c = 1.0 + r2 * (
        -0.5
        + r2 * (_C4 + r2 * (_C6 + r2 * (_C8 + r2 * (_C10 + r2 * (_C12 + r2 * (_C14 + r2 * _C16))))))
    )
    q = int(k) & 3
    sin_x = c if q & 1 else s
    cos_x = s if q & 1 else c
    if q == 1 or q == 2:
        cos_x = -cos_x
    if q >= 2:
        sin_x = -sin_x
    return sin_x, cos_x
