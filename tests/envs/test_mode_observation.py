"""The mode observer against its docstring's formulas (analytic sums, the clock's rule)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.mode_observation import AVERAGE_TAUS_S, CLOCK_CAP_S, ModeObserver, observer_for


def reference_update(obs: ModeObserver, mode_class, action, speed, rotation) -> None:
    """The module docstring's rules in NumPy: one interval of every row (the slow reference)."""
    same = mode_class == obs.mode_class
    obs.held_s = np.where(same, obs.held_s + obs.control_dt, obs.control_dt)
    obs.mode_class[:] = mode_class
    obs.last_action[:] = action
    n_taus = len(AVERAGE_TAUS_S)
    alpha = np.array([1.0 - math.exp(-obs.control_dt / tau) for tau in AVERAGE_TAUS_S] * 2)
    sample = np.repeat(np.stack([speed, rotation], axis=1), n_taus, axis=1)
    obs.averages += alpha * (np.nan_to_num(sample) - obs.averages)


def observer(n: int = 2, n_actions: int = 1) -> ModeObserver:
    return ModeObserver(n, 3, n_actions, 0.1, speed_bound=4.0, rate_bound=2.0)


def test_constant_input_gives_the_geometric_sum_of_the_exponential_average():
    obs = observer()
    for _ in range(25):
        reference_update(
            obs, np.array([1, 2]), np.array([[0.5], [1.0]]), np.array([2.0, 0.5]), np.ones(2)
        )
    for j, tau in enumerate(AVERAGE_TAUS_S):
        weight = 1.0 - math.exp(-0.1 * 25 / tau)  # 1 - (1 - alpha)^n, alpha = 1 - e^(-dt/tau)
        np.testing.assert_allclose(obs.averages[:, j], [2.0 * weight, 0.5 * weight])
        np.testing.assert_allclose(obs.averages[:, 2 + j], [weight, weight])
    row = obs.observation()
    np.testing.assert_array_equal(row[:, :3], [[0, 1, 0], [0, 0, 1]])
    np.testing.assert_allclose(row[:, 3], 2.5 / CLOCK_CAP_S)  # 25 intervals of the same class
    np.testing.assert_array_equal(row[:, 4], [0.5, 1.0])


def test_the_clock_restarts_on_a_change_of_class_and_reads_one_past_the_cap():
    obs = observer(1)
    step = (np.array([[0.0]]), np.zeros(1), np.zeros(1))
    for _ in range(3):
        reference_update(obs, np.array([1]), *step)
    assert obs.held_s[0] == pytest.approx(0.3)
    reference_update(obs, np.array([2]), *step)
    assert obs.held_s[0] == pytest.approx(0.1)
    for _ in range(400):
        reference_update(obs, np.array([2]), *step)
    assert obs.observation()[0, 3] == 1.0


def test_reset_clears_only_the_given_rows_and_bounds_match_the_layout():
    obs = observer(2, n_actions=4)
    reference_update(obs, np.array([1, 1]), np.full((2, 4), 0.5), np.ones(2), np.ones(2))
    obs.reset(np.array([0]))
    row = obs.observation()
    np.testing.assert_array_equal(row[0], [1, 0, 0] + [0] * (1 + 4 + 4))
    assert row[1, 1] == 1.0
    low, high = obs.bounds()
    assert low.shape == high.shape == (obs.n_obs,) == (3 + 1 + 4 + 4,)
    np.testing.assert_array_equal(low[4:8], [0, -1, -1, -1])  # Gamma / gamma_max, nudges
    np.testing.assert_array_equal(high[8:], [4.0, 4.0, 2.0, 2.0])
    assert np.all(low[8:10] == 0.0)
    assert np.all(low[10:] == -2.0)


@pytest.mark.parametrize("dim", [1, 2])
def test_the_compiled_record_and_write_equal_the_numpy_rules(dim):
    rng = np.random.default_rng(dim)
    table = np.array([0, 1, 2, 2, 0])  # the motion task's classes of the five modes
    slow, fast = (
        ModeObserver(5, 3, 2, 0.1, speed_bound=4.0, rate_bound=2.0, class_table=table)
        for _ in range(2)
    )
    for _ in range(30):
        modes = rng.integers(0, 5, 5).astype(np.int8)
        gamma = rng.uniform(0, 6, 5)
        actions = rng.uniform(-1.5, 1.5, (5, 2)).astype(np.float32)
        velocity = rng.normal(0, 1, (5, 3 if dim == 2 else 1))
        fast.record(modes, gamma, 6.0, actions, velocity)
        speed = np.hypot(velocity[:, 0], velocity[:, 1]) if dim == 2 else np.abs(velocity[:, 0])
        applied = np.stack([gamma / 6.0, np.clip(actions[:, 1], -1, 1)], axis=1)
        reference_update(
            slow, table[modes], applied, speed, velocity[:, -1] if dim == 2 else velocity[:, 0]
        )
    for name in ("mode_class", "held_s", "last_action", "averages"):
        np.testing.assert_allclose(getattr(fast, name), getattr(slow, name), rtol=1e-15)
    low, high = slow.bounds()
    bounds = np.stack([np.r_[np.zeros(2), low], np.r_[np.zeros(2), high]]).astype(np.float32)
    obs = np.full((5, 2 + slow.n_obs), -9.0, np.float32)
    fast.write(obs, 2, bounds)
    np.testing.assert_array_equal(obs[:, :2], -9.0)  # the entries before start untouched
    np.testing.assert_array_equal(
        obs[:, 2:], np.clip(slow.observation(), low, high).astype(np.float32)
    )
    with pytest.raises(ValueError, match="class_table"):
        ModeObserver(1, 3, 1, 0.1, 1.0, 1.0).record(
            np.zeros(1, np.int8), np.zeros(1), 6.0, np.zeros((1, 1)), np.zeros((1, 3))
        )


def test_observer_for_a_task_reads_its_classes_or_is_none():
    from cilia_envs.envs.swarm_task import SwarmModeTask, SwarmNoTask
    from cilia_envs.envs.tasks import MotionSwitchTask, NoTask

    assert observer_for(NoTask(), 2, 1, 0.1, 4.0, 2.0) is None
    assert observer_for(SwarmNoTask(), 2, 1, 0.1, 4.0, 2.0) is None
    walker = observer_for(MotionSwitchTask(), 2, 1, 0.1, 4.0, 2.0)
    swarm = observer_for(SwarmModeTask(), 6, 4, 0.1, 4.0, 2.0)
    # the walker's motion task and the swarm's mode task class the modes alike
    np.testing.assert_array_equal(walker.class_table, swarm.class_table)
    assert walker.class_table[Mode.TRANSLATION] == 1
    assert walker.class_table[Mode.ROTATION_CW] == walker.class_table[Mode.ROTATION_CCW] == 2
    assert (walker.n_classes, swarm.n_classes) == (3, 3)
    assert swarm.last_action.shape == (6, 4)
