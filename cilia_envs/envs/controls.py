"""The action -> Gamma mapping and the control costs, one implementation for every core.

Plain arithmetic on floats or NumPy arrays: the single-cilium core and the swarm call these on
arrays, and :mod:`~cilia_envs.envs.walker_interval` compiles the same functions for the walker
cores' per-interval step (so every env maps and charges alike, bit for bit).
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np

Value = TypeVar("Value", float, np.ndarray)


def gamma_of_action(action: Value, gamma_max: float) -> Value:
    """``Gamma = gamma_max (a + 1) / 2``: the vibration action ``a`` in [-1, 1] to Gamma."""
    return gamma_max * 0.5 * (action + 1.0)


def gamma_cost(gamma: Value, gamma_max: float, cost: float) -> Value:
    """Reward cost of one interval at ``gamma``: ``cost Gamma / gamma_max`` (``cost`` >= 0)."""
    return cost * gamma / gamma_max


def nudge_cost(sum_of_squares: Value, n_nudges: int, cost: float) -> Value:
    """Reward cost of one interval's nudges: ``cost mean(a_nudge^2)``, from ``sum(a_nudge^2)``."""
    return cost * (sum_of_squares / n_nudges)
