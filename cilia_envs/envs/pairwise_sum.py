"""NumPy's pairwise summation in compiled code, bit for bit (``np.sum`` of a float64 run).

The swarm's shared plate averages its walkers' Gamma requests with :func:`numpy_sum`, so the
compiled interval gives the same bits as the NumPy step it replaced
(``tests/envs/test_pairwise_sum.py`` compares it with ``np.sum``).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _block_sum(values, start, n):  # pragma: no cover (compiled)
    """NumPy's pairwise sum of a block of at most 128 terms (see :func:`numpy_sum`)."""
    if n < 8:
        total = 0.0
        for i in range(n):
            total += values[start + i]
        return total
    r0, r1, r2, r3 = values[start], values[start + 1], values[start + 2], values[start + 3]
    r4, r5, r6, r7 = values[start + 4], values[start + 5], values[start + 6], values[start + 7]
    whole = n - n % 8
    for i in range(start + 8, start + whole, 8):
        r0 += values[i]
        r1 += values[i + 1]
        r2 += values[i + 2]
        r3 += values[i + 3]
        r4 += values[i + 4]
        r5 += values[i + 5]
        r6 += values[i + 6]
        r7 += values[i + 7]
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    for i in range(start + whole, start + n):
        total += values[i]
    return total


@njit(cache=True)
def numpy_sum(values, start, n):  # pragma: no cover (compiled; tested against NumPy)
    """``np.sum(values[start:start + n])`` with NumPy's pairwise summation, bit for bit.

    Below 8 terms a running sum; up to 128, eight interleaved partial sums added as
    ``((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))``, then the tail; above, the two halves
    (the first a multiple of 8 long) summed so and added. The halving runs on an explicit stack
    (a recursive function is not safe in numba's cache).
    """
    if n <= 128:
        return _block_sum(values, start, n)
    # tasks: (start, n) to sum, or n = -1 for "add the two sums on top of the value stack"
    task_start = np.empty(128, dtype=np.int64)
    task_n = np.empty(128, dtype=np.int64)
    sums = np.empty(64)
    tasks, done = 1, 0
    task_start[0], task_n[0] = start, n
    while tasks:
        tasks -= 1
        s, m = task_start[tasks], task_n[tasks]
        if m < 0:
            right = sums[done - 1]
            done -= 1
            sums[done - 1] = sums[done - 1] + right
        elif m <= 128:
            sums[done] = _block_sum(values, s, m)
            done += 1
        else:
            half = m // 2
            half -= half % 8
            task_start[tasks], task_n[tasks] = 0, -1
            task_start[tasks + 1], task_n[tasks + 1] = s + half, m - half
            task_start[tasks + 2], task_n[tasks + 2] = s, half
            tasks += 3
    return sums[0]
