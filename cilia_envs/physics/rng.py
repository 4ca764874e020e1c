"""Per-system random streams that numba kernels can advance in parallel.

Every simulated system owns a xoshiro256++ generator (four 64-bit words, Blackman & Vigna 2019)
stored in a row of a ``(B, 4)`` ``uint64`` array. A kernel that advances system ``b`` draws only
from row ``b``, so a trajectory depends on its own seed and on nothing else: not on the batch
size, not on the number of threads, not on the other systems. Standard normals are produced in
pairs by Marsaglia's polar method.

Seeding: system ``b`` of a batch seeded with ``seed`` uses ``SeedSequence(seed, spawn_key=(b,))``,
so sub-system 0 of a vector of environments replays the single environment with the same seed.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_INV_2_52 = 2.0 / 9007199254740992.0  # maps 53 random bits onto [0, 2)


@njit(inline="always")
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@njit(cache=True)
def next_uint64(state):
    """Advance one xoshiro256++ state (a length-4 ``uint64`` array) in place; return 64 bits."""
    s0 = state[0]
    s1 = state[1]
    s2 = state[2]
    s3 = state[3]
    result = _rotl(s0 + s3, 23) + s0
    t = s1 << np.uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, 45)
    state[0] = s0
    state[1] = s1
    state[2] = s2
    state[3] = s3
    return result


@njit(cache=True)
def fill_standard_normal(state, out):
    """Fill the 1-D float64 array ``out`` with standard normals drawn from ``state``.

    Marsaglia's polar method, in pairs: ``(u, v)`` uniform in the square [-1, 1)^2 from the top
    53 bits of two draws, rejected unless ``0 < s = u^2 + v^2 < 1``, then
    ``(u, v) sqrt(-2 ln s / s)`` are two independent standard normals. No trigonometry, one log
    per pair. For odd lengths the last normal of the final pair is dropped.
    """
    n = out.shape[0]
    i = 0
    while i < n:
        while True:
            u = (next_uint64(state) >> np.uint64(11)) * _INV_2_52 - 1.0
            v = (next_uint64(state) >> np.uint64(11)) * _INV_2_52 - 1.0
            s = u * u + v * v
            if 0.0 < s < 1.0:
                break
        factor = math.sqrt(-2.0 * math.log(s) / s)
        out[i] = u * factor
        if i + 1 < n:
            out[i + 1] = v * factor
        i += 2


def seed_states(seed: int, n_systems: int) -> np.ndarray:
    """Return a ``(n_systems, 4)`` ``uint64`` array of independent xoshiro256++ states.

    Args:
        seed: non-negative integer seed of the whole batch.
        n_systems: number of systems ``B`` (>= 1).
    """
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if n_systems < 1:
        raise ValueError(f"n_systems must be >= 1, got {n_systems}")
    states = np.empty((n_systems, 4), dtype=np.uint64)
    for b in range(n_systems):
        words = np.random.SeedSequence(int(seed), spawn_key=(b,)).generate_state(4, np.uint64)
        if not words.any():  # the all-zero state is the one fixed point of xoshiro
            words[0] = np.uint64(0x9E3779B97F4A7C15)
        states[b] = words
    return states


def system_generator(seed: int, system: int) -> np.random.Generator:
    """NumPy generator for the initial condition of one system (independent of its noise)."""
    child = np.random.SeedSequence(int(seed), spawn_key=(system, 1))
    return np.random.default_rng(child)
