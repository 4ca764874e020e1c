import gymnasium as gym
import numpy as np
import pytest

import cilia_envs  # noqa: F401 (registers the envs)
from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.motions import Motion, motion_matches
from cilia_envs.envs.tasks import TASKS, ModeSwitchTask, MotionSwitchTask, make_task

ALL_MODES = list(Mode)


def test_motion_task_flips_the_command_and_holds_within_the_bounds():
    task = MotionSwitchTask(hold_min_s=10.0, hold_max_s=30.0).spawn(64)
    rng = np.random.default_rng(0)
    for b in range(64):
        task.reset(b, rng, None)
    first = task.command.copy()
    assert set(first.tolist()) == {0, 1}  # both commands are drawn at reset
    assert np.all((task.state[:, 1] >= 10.0) & (task.state[:, 1] <= 30.0))
    due = task.state[:, 1].copy()
    for b in range(64):
        task.on_due(b, rng)
    np.testing.assert_array_equal(task.command, 1 - first)  # always to the other motion
    gaps = task.state[:, 1] - due
    assert np.all((gaps >= 10.0) & (gaps <= 30.0))


def test_handed_task_changes_to_one_of_the_two_other_modes():
    task = ModeSwitchTask().spawn(200)
    rng = np.random.default_rng(1)
    for b in range(200):
        task.reset(b, rng, None)
    before = task.command.copy()
    for b in range(200):
        task.on_due(b, rng)
    after = task.command
    assert np.all(after != before)
    assert set(((after - before) % 3).tolist()) == {1, 2}


@pytest.mark.parametrize("task_class", [MotionSwitchTask, ModeSwitchTask])
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"hold_min_s": 0.0}, "hold_min_s"),
        ({"hold_min_s": 5.0, "hold_max_s": 4.0}, "hold_max_s"),
        ({"hold_max_s": float("nan")}, "hold_max_s"),
    ],
)
def test_bad_hold_times_name_the_parameter(task_class, kwargs, match):
    with pytest.raises(ValueError, match=match):
        task_class(**kwargs)


def test_task_names_select_the_two_mode_tasks():
    assert isinstance(make_task("modes", 2, "modes"), MotionSwitchTask)
    assert isinstance(make_task("modes_handed", 2, "modes"), ModeSwitchTask)
    assert {"none", "shuttle", "modes", "modes_handed"} <= set(TASKS)
    with pytest.raises(ValueError, match="modes_handed"):
        make_task("modes_hand", 2, "modes")  # the message lists what is allowed


def test_default_2d_task_observes_and_reports_the_commanded_motion():
    env = gym.make("CiliaWalker2D-v0")
    obs, info = env.reset(seed=3)
    # pose 7, task 3, mode block: 3 classes + clock + Gamma + 4 averages
    assert env.observation_space.shape == (19,)
    assert obs[7:9].tolist() == [float(info["commanded_motion"] == m) for m in Motion]
    assert obs[9] == 0.0  # the missing clock starts at 0
    assert obs[10:].tolist() == [1.0] + [0.0] * 8  # at rest: class "neither", nothing held
    assert "commanded_mode" not in info
    assert env.spec.max_episode_steps == 6000
    handed = gym.make("CiliaWalker2D-v0", task="modes_handed")
    obs, info = handed.reset(seed=3)
    assert obs.shape == (20,)  # four classes: other, translation, cw, ccw
    assert "commanded_mode" in info
    before = gym.make("CiliaWalker2D-v0", observe_mode=False)
    assert before.observation_space.shape == (10,)  # the observation of 0.2


@pytest.mark.parametrize("task", ["modes", "modes_handed"])
def test_a_parked_walker_earns_nothing_while_its_mode_keeps_the_label(task):
    """Gamma = 0 after a translation: the body coasts, the classifier keeps TRANSLATION."""
    env = gym.make("CiliaWalker2D-v0", task=task, init="aligned", gamma_cost=0.0)
    _, info = env.reset(seed=0)
    hold = np.array([0.0], np.float32)  # Gamma = 3: an aligned walker translates
    for _ in range(50):
        _, reward, _, _, info = env.step(hold)
    assert info["mode"] == Mode.TRANSLATION
    assert info["driven"]
    parked = []
    for _ in range(20):
        obs, reward, _, _, info = env.step(np.array([-1.0], np.float32))  # Gamma = 0
        parked.append((info["mode"], info["driven"], reward, obs[4:6]))
    assert all(mode == Mode.TRANSLATION for mode, *_ in parked)  # the label stays
    assert all(np.hypot(*v) > 0.05 for *_, v in parked[:5])  # and the body still coasts
    assert all(not driven and reward == 0.0 for _, driven, reward, _ in parked)
    _, reward, _, _, info = env.step(hold)  # driven again: credited again when commanded
    assert info["driven"]
    assert reward == float(env.unwrapped.core.task.met(np.array([info["mode"]]), [True])[0])


def test_missing_clock_counts_up_while_the_command_is_missed_and_restarts_when_met():
    task = MotionSwitchTask(missing_cap_s=2.0)
    env = gym.make("CiliaWalker2D-v0", task=task, init="aligned")
    _, info = env.reset(seed=0)
    clock, seen_met, seen_capped = 0.0, False, False
    for _ in range(60):
        command = info["commanded_motion"]
        obs, _, _, _, info = env.step(np.array([-0.5], np.float32))  # Gamma = 1.5
        met = bool(motion_matches(info["mode"], command))
        clock = 0.0 if met else clock + 0.1
        assert obs[9] == pytest.approx(min(clock, 2.0) / 2.0, abs=1e-6)
        seen_met |= met
        seen_capped |= clock > 2.0
    # an aligned walker translates: a TRANSLATE command is met, a SPIN command hits the cap
    assert seen_met or seen_capped
    with pytest.raises(ValueError, match="missing_cap_s"):
        MotionSwitchTask(missing_cap_s=0.0)
