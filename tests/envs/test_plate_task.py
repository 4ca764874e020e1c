"""CiliaSwarm-v0's task (cilia_envs/envs/plate_task.py) on hand-made fractions and clocks."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from cilia_envs.envs.commands import CommandSchedule
from cilia_envs.envs.plate_task import SpinFractionTask, check_command_levels

LEVELS = (0.1, 0.3, 0.5)


def core_of(fractions, time_s, seeds=(0, 1)):
    return SimpleNamespace(
        spin_fraction=np.asarray(fractions, float),
        time_s=np.asarray(time_s, float),
        rngs=[np.random.default_rng(s) for s in seeds],
        control_dt=0.1,
    )


def started(task, seeds=(0, 1)):
    task = task.spawn(len(seeds))
    for b, seed in enumerate(seeds):
        task.reset(b, np.random.default_rng(seed), None)
    return task


def test_reset_draws_the_schedules_first_command():
    task = started(SpinFractionTask(command_levels=LEVELS, hold_min_s=5.0, hold_max_s=9.0))
    for b, seed in enumerate((0, 1)):
        command, due = CommandSchedule(3, (5.0, 9.0)).first(np.random.default_rng(seed))
        assert task.command[b] == LEVELS[command]
        assert task.state[b, 1] == due
    assert not task.in_band.any()
    np.testing.assert_array_equal(task.observe(2)[:, 1], 0.0)


@pytest.mark.parametrize("rule", ["band", "distance"])
def test_reward_is_the_band_or_the_distance_and_held_rows_get_nothing(rule):
    task = started(SpinFractionTask(command_levels=(0.3,), band=0.1, reward=rule))
    active = np.array([True, False])
    reward, ended = task.step(core_of([0.5, 0.3], [0.1, 0.1]), active)
    want = 0.0 if rule == "band" else -0.2  # |0.5 - 0.3| = 0.2 > band
    assert reward[0] == pytest.approx(want)
    assert reward[1] == 0.0
    assert not ended.any()
    assert task.in_band.tolist() == [False, False]  # the held row keeps its flag
    reward, _ = task.step(core_of([0.4, 0.3], [0.2, 0.2]), np.array([True, True]))
    assert task.in_band.tolist() == [True, True]  # 0.1 away is in a band of 0.1
    if rule == "band":
        assert reward.tolist() == [1.0, 1.0]
    else:
        assert reward == pytest.approx([-0.1, 0.0])


def test_a_due_command_changes_after_the_interval_and_its_clock_restarts():
    task = started(SpinFractionTask(command_levels=LEVELS, hold_min_s=1.0, hold_max_s=2.0))
    due = task.state[0, 1]
    before = task.command[0]
    steps = int(np.ceil(due / 0.1 - 1e-9))
    for k in range(1, steps):
        task.step(core_of([before, before], [k * 0.1, k * 0.1]), np.array([True, False]))
    assert task.command[0] == before  # not due yet
    assert task.observe(2)[0, 1] == pytest.approx((steps - 1) * 0.1 / 2.0)
    assert task.observe(2)[1, 1] == 0.0  # the held arena's clock did not run
    reward, _ = task.step(core_of([before, 0.0], [steps * 0.1, 0.0]), np.array([True, False]))
    assert reward[0] == 1.0  # rewarded against the command in force during the interval
    assert task.command[0] != before
    assert task.state[0, 1] > due  # the next change, a hold after the due time
    assert task.observe(2)[0, 1] == 0.0


def test_info_and_observation_name_the_command():
    task = started(SpinFractionTask(command_levels=LEVELS))
    info = task.info()
    np.testing.assert_array_equal(info["commanded_fraction"], task.command)
    np.testing.assert_array_equal(task.observe(2)[:, 0], task.command)
    assert info["in_band"].dtype == bool
    assert task.info_of(1) == {
        "commanded_fraction": float(task.command[1]),
        "in_band": False,
    }


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"command_levels": ()}, "command_levels must be a non-empty"),
        ({"command_levels": (0.2, 1.5)}, r"command_levels must lie in \[0, 1\]"),
        ({"command_levels": (True,)}, r"command_levels must lie in \[0, 1\]"),
        ({"hold_min_s": -1.0}, "hold_min_s must be a finite number > 0"),
        ({"hold_min_s": 5.0, "hold_max_s": 4.0}, "hold_max_s must be a finite number >= 5"),
        ({"band": 1.0}, r"band must be in \[0, 1\)"),
        ({"reward": "time"}, "reward must be one of"),
    ],
)
def test_bad_parameters_say_what_is_allowed(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SpinFractionTask(**kwargs)


def test_levels_are_normalised_to_floats():
    assert check_command_levels([0, 1]) == (0.0, 1.0)
