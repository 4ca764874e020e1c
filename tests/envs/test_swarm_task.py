"""swarm_v0's task descriptions (cilia_envs/envs/swarm_task.py) as the core reads them."""

from __future__ import annotations

import numpy as np
import pytest

from cilia_envs import swarm_v0
from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.commands import CommandSchedule
from cilia_envs.envs.swarm_config import SwarmConfig
from cilia_envs.envs.swarm_task import (
    MODE_CLASSES,
    SWARM_TASKS,
    TARGET_MODES,
    SwarmModeTask,
    SwarmNoTask,
    mode_class_of,
)

SMALL = {"n_walkers": 3, "arena_radius_cm": 8.0}


def test_the_names_select_the_task_types():
    assert {"none": SwarmNoTask, "mode": SwarmModeTask} == SWARM_TASKS
    for name, task_type in SWARM_TASKS.items():
        env = swarm_v0.parallel_env(task=name, **SMALL)
        assert type(env.core.task) is task_type
    with pytest.raises(ValueError, match=r"task must be one of \('none', 'mode'\)"):
        SwarmConfig(task="modes")


def test_the_mode_task_commands_translation_or_either_rotation():
    assert SwarmModeTask.n_obs == len(TARGET_MODES)
    assert SwarmModeTask.mode_classes == MODE_CLASSES
    want = {Mode.TRANSLATION: 1, Mode.ROTATION_CW: 2, Mode.ROTATION_CCW: 2, Mode.STATIC: 0}
    for mode, cls in want.items():
        assert mode_class_of(np.array([mode]))[0] == cls


@pytest.mark.parametrize("task", ["none", "mode"])
def test_reset_draws_the_command_from_the_schedule_after_the_physics_seed(task):
    """The command is the schedule's first draw, after the seed of the walkers' placement."""
    env = swarm_v0.parallel_env(task=task, **SMALL)
    for seed in range(6):
        env.reset(seed=seed)
        by_hand = np.random.default_rng(seed)
        by_hand.integers(2**63 - 1)  # the engine's seed (placement and noise)
        command, due = CommandSchedule(len(TARGET_MODES), None).first(by_hand)
        assert env.core.target[0] == command
        assert due == np.inf


def test_the_passive_task_pays_nothing_and_observes_no_command():
    env = swarm_v0.parallel_env(task="none", **SMALL)
    obs, _ = env.reset(seed=1)
    action = np.array([0.0], np.float32)
    _, rewards, *_ = env.step(dict.fromkeys(env.possible_agents, action))
    assert set(rewards.values()) == {0.0}
    mode_env = swarm_v0.parallel_env(task="mode", **SMALL)
    mode_obs, _ = mode_env.reset(seed=1)
    agent = env.possible_agents[0]
    # the mode task adds its mode block and the one-hot command; the passive task neither
    assert obs[agent].size < mode_obs[agent].size
    np.testing.assert_array_equal(mode_obs[agent][-2:], np.eye(2)[mode_env.core.target[0]])


def test_the_compiled_finish_reads_each_task_as_the_swarm_code_charged_when_rewarded():
    from cilia_envs.envs.task_rules import SWARM_TASK, TASK_KERNELS

    assert SWARM_TASK not in TASK_KERNELS  # no walker env compiles the swarm's rule
    for task_type in SWARM_TASKS.values():
        params = task_type().kernel_params()
        assert params[0]["code"] == SWARM_TASK
        assert bool(params[0]["charged"]) is task_type.rewarded
    assert SwarmModeTask.rewarded
    assert not SwarmNoTask.rewarded


def test_a_spawned_task_owns_its_arenas_state_and_a_reset_draws_one_arena():
    """``spawn`` gives each core its own records; ``reset(b)`` writes arena b's command only."""
    from cilia_envs.envs.swarm_task import ARENA_STATE

    task = SwarmModeTask().spawn(3)
    other = SwarmModeTask().spawn(3)
    assert task.state.dtype == ARENA_STATE
    assert task.state.shape == (3,)
    assert not np.shares_memory(task.state, other.state)
    task.state["fraction"] = 0.5
    task.reset(1, np.random.default_rng(4))
    command, _ = SwarmModeTask.schedule.first(np.random.default_rng(4))
    assert task.state["target"][1] == command
    np.testing.assert_array_equal(task.state["fraction"], [0.5, 0.0, 0.5])
    assert task == other  # the parameters, not the state, compare
