"""Tests of the locomotion observables on synthetic tracks with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from cilia_envs.physics.cilium.regimes import analyse, period_velocity

F = 40.0  # Hz
H = 0.1  # m, half track


def track(*legs: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Piecewise-constant velocity track: legs of (duration s, velocity m/s), 10 samples/period."""
    dt = 0.1 / F
    v = np.concatenate([np.full(round(d / dt), u) for d, u in legs])
    x = np.concatenate([[0.0], np.cumsum(v) * dt])
    x = np.clip(x, -H - 1e-4, H + 1e-4)  # the wall stops it just inside its penalty
    return dt * np.arange(x.size), x


def test_period_velocity_is_exact_for_uniform_motion() -> None:
    t, x = track((1.0, 0.03))
    np.testing.assert_allclose(period_velocity(t, x, F), 0.03, rtol=1e-12)


def test_period_velocity_needs_whole_periods() -> None:
    t = np.arange(100) * 0.003
    with pytest.raises(ValueError, match="does not divide"):
        period_velocity(t, t, F)


def test_static() -> None:
    t, x = track((5.0, 1e-4))
    res = analyse(t, x, F, H)
    assert res.regime == "static"
    assert res.wall_contacts == 0


def test_trapped_at_the_first_wall() -> None:
    t, x = track((20.0, 0.02))
    res = analyse(t, x, F, H)
    assert res.regime == "trapped"
    assert res.wall_contacts == 1
    assert res.reversals == 0
    assert res.cruise_speed == pytest.approx(0.02)


def test_reversing_between_walls() -> None:
    t, x = track((3.0, 0.04), (6.0, -0.04), (6.0, 0.04))
    res = analyse(t, x, F, H, transient=0.0)
    assert res.regime == "reversing"
    assert res.wall_contacts == 3
    assert res.reversals == 2
    assert res.vx2 == pytest.approx(np.mean(period_velocity(t, x, F) ** 2))


def test_spontaneous_reversal_is_erratic() -> None:
    t, x = track((1.0, 0.03), (2.0, -0.03), (1.0, 0.03), (1.0, 0.0))
    res = analyse(t, x, F, H)
    assert res.regime == "erratic"
    assert res.interior_reversals == 2


def test_moving_without_reaching_a_wall_is_cruising() -> None:
    t, x = track((2.0, 0.01))
    assert analyse(t, x, F, H).regime == "cruising"
