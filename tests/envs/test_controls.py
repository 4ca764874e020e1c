"""The action -> Gamma mapping and the control costs, in NumPy and compiled."""

from __future__ import annotations

import numpy as np
import pytest

from cilia_envs.envs import controls, interval_controls
from cilia_envs.envs.controls import gamma_cost, gamma_of_action, nudge_cost


def test_gamma_of_action_maps_the_action_interval_onto_zero_to_gamma_max():
    """Actions -1, 0, 1 give Gamma = 0, gamma_max / 2, gamma_max; the map is affine."""
    a = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
    np.testing.assert_array_equal(gamma_of_action(a, 6.0), [0.0, 1.5, 3.0, 4.5, 6.0])


def test_costs_are_the_documented_fractions():
    """``cost Gamma / gamma_max`` and ``cost mean(a^2)`` (from the sum of squares)."""
    assert gamma_cost(3.0, 6.0, 0.01) == pytest.approx(0.005)
    actions = np.array([0.5, -1.0, 0.25])
    squares = float(np.sum(actions**2))
    assert nudge_cost(squares, 3, 0.05) == pytest.approx(0.05 * np.mean(actions**2))


@pytest.mark.parametrize(
    ("name", "args"),
    [
        ("gamma_of_action", (-0.37, 6.0)),
        ("gamma_cost", (2.71, 6.0, 0.01)),
        ("nudge_cost", (1.3, 3, 0.05)),
    ],
)
def test_the_compiled_step_uses_the_same_functions_bit_for_bit(name, args):
    """The prepare's compiled copies give the same floats as the NumPy callers'."""
    python = getattr(controls, name)
    fast = getattr(interval_controls, f"_{name}")
    assert fast(*args) == python(*args)
    assert fast.py_func is python
