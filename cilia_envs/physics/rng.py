"""Per-system random streams that numba kernels can advance in parallel.

Every simulated system owns a xoshiro256++ generator (four 64-bit words, Blackman & Vigna 2019)
stored in a row of a ``(B, 4)`` ``uint64`` array. A kernel that advances system ``b`` draws only
from row ``b``, so a trajectory depends on its own seed and on nothing else: not on the batch
size, not on the number of threads, not on the other systems. Standard normals are produced in
by the ziggurat method.

The two helpers of the normal draw are ``register_jitable`` (compiled into their callers, no
Python entry point of their own: less to compile on a cold start).

Seeding: system ``b`` of a batch seeded with ``seed`` uses ``SeedSequence(seed, spawn_key=(b,))``,
so sub-system 0 of a vector of environments replays the single environment with the same seed.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba.extending import register_jitable

_INV_2_52 = 2.0 / 9007199254740992.0  # maps 53 random bits onto [0, 2)
_INV_2_53 = 1.0 / 9007199254740992.0  # maps 53 random bits onto [0, 1)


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


def _ziggurat_tables(
    layers: int = 128, edge: float = 3.442619855899, area: float = 9.91256303526217e-3
):
    """Layer edges ``x_i`` and ratios ``x_{i+1} / x_i`` of the normal ziggurat (Doornik 2005).

    ``edge`` is the start ``R`` of the tail and ``area`` the common area ``V`` of the 128 layers
    under ``f(x) = exp(-x^2 / 2)``; layer 0 is the base strip including the tail.
    """
    x = np.zeros(layers + 1)
    f = math.exp(-0.5 * edge * edge)
    x[0] = area / f
    x[1] = edge
    for i in range(2, layers):
        x[i] = math.sqrt(-2.0 * math.log(area / x[i - 1] + f))
        f = math.exp(-0.5 * x[i] * x[i])
    return x, x[1:] / x[:-1], edge


_ZIG_X, _ZIG_RATIO, _ZIG_EDGE = _ziggurat_tables()


@register_jitable
def _uniform_open(state):
    """Uniform on (0, 1] from the top 53 bits of one draw."""
    return ((next_uint64(state) >> np.uint64(11)) + np.uint64(1)) * _INV_2_53


@register_jitable
def _ziggurat_slow(state, i, u):
    """Finish a ziggurat draw that failed the fast test: tail (layer 0), wedge, or redraw."""
    while True:
        if i == 0:
            while True:
                x = math.log(_uniform_open(state)) / _ZIG_EDGE
                y = math.log(_uniform_open(state))
                if -2.0 * y >= x * x:
                    break
            return x - _ZIG_EDGE if u < 0.0 else _ZIG_EDGE - x
        x = u * _ZIG_X[i]
        f0 = math.exp(-0.5 * (_ZIG_X[i] * _ZIG_X[i] - x * x))
        f1 = math.exp(-0.5 * (_ZIG_X[i + 1] * _ZIG_X[i + 1] - x * x))
        if f1 + _uniform_open(state) * (f0 - f1) < 1.0:
            return x
        bits = next_uint64(state)
        i = np.int64(bits & np.uint64(127))
        u = (bits >> np.uint64(11)) * _INV_2_52 - 1.0
        if abs(u) < _ZIG_RATIO[i]:
            return u * _ZIG_X[i]


@njit(cache=True)
def fill_standard_normal(state, out):
    """Fill the 1-D float64 array ``out`` with standard normals drawn from ``state``.

    Ziggurat method (Marsaglia & Tsang 2000, in Doornik's 2005 form with 128 layers): one
    64-bit draw gives both the layer ``i`` (its 7 low bits) and the abscissa ``u`` in [-1, 1)
    (its 53 high bits); about 98.8% of draws return ``u x_i`` at once. The others finish in
    :func:`_ziggurat_slow`: the wedges are accepted against ``exp(-x^2/2)``, the tail beyond
    ``R`` is drawn by Marsaglia's exponential rejection.
    """
    for k in range(out.shape[0]):
        bits = next_uint64(state)
        i = np.int64(bits & np.uint64(127))
        u = (bits >> np.uint64(11)) * _INV_2_52 - 1.0
        if abs(u) < _ZIG_RATIO[i]:
            out[k] = u * _ZIG_X[i]
        else:
            out[k] = _ziggurat_slow(state, i, u)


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
