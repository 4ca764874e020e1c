"""The one finiteness rule of every compiled observation entry, and NumPy's ``nan_to_num``.

Every env's compiled observation (the walkers', the cilium's, the swarm's) writes each entry
through :func:`clip_entry`: NaN reads as 0, the value is clipped to the observation space's
bounds and stored as float32, so an observation is always finite and inside its space. A
non-finite engine state is detected and reported elsewhere (the divergence flags); this rule
only keeps what an agent sees valid.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def nan_to_num_value(v):  # pragma: no cover (compiled; tests/envs/test_entries.py)
    """NumPy's ``nan_to_num`` of one float: NaN -> 0, +-inf -> +-the largest float."""
    if math.isnan(v):
        return 0.0
    if math.isinf(v):
        return 1.7976931348623157e308 if v > 0 else -1.7976931348623157e308
    return v


@njit(cache=True, inline="always")
def clip_entry(value, bounds, j):  # pragma: no cover (compiled; tests/envs/test_entries.py)
    """``value`` with NaN as 0, clipped to ``bounds[:, j]``, as float32."""
    v = 0.0 if math.isnan(value) else value
    return np.float32(min(max(v, np.float64(bounds[0, j])), np.float64(bounds[1, j])))
