"""The tasks' compiled rules (``envs/task_rules.py``): one per task code, the credit rule."""

import numpy as np
import pytest

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.task_rules import (
    COMMANDABLE_MODES,
    PYTHON_TASK,
    SHUTTLE_TASK,
    TASK_KERNELS,
    credited_modes,
    task_interval_batch,
    task_kernels,
    task_observation_batch,
    task_params,
)
from cilia_envs.envs.tasks import TASKS


def test_every_task_code_has_its_compiled_rules_under_its_name():
    """TASK_KERNELS names each built-in task by its ``task=`` spelling, and covers every code."""
    for name, cls in TASKS.items():
        assert TASK_KERNELS[cls.code].name == name
    assert set(TASK_KERNELS) == {cls.code for cls in TASKS.values()} | {PYTHON_TASK}


def test_an_unknown_task_code_is_refused():
    assert task_kernels(SHUTTLE_TASK) is TASK_KERNELS[SHUTTLE_TASK]
    for code in (42, None):
        with pytest.raises(ValueError, match="task_code must be one of"):
            task_kernels(code)


def test_only_a_driven_mode_is_credited():
    modes = np.array([Mode.TRANSLATION, Mode.ROTATION_CW, Mode.ROTATION_CCW])
    got = credited_modes(modes, [True, False, True])
    assert got.tolist() == [Mode.TRANSLATION, Mode.STATIC, Mode.ROTATION_CCW]
    assert COMMANDABLE_MODES == (Mode.TRANSLATION, Mode.ROTATION_CW, Mode.ROTATION_CCW)


def test_the_shuttle_rule_rewards_progress_and_flips_the_command_on_arrival():
    """The shuttle rule reads its record's reach, bonus, dwell, half track and interval."""
    params = task_params(
        code=SHUTTLE_TASK, charged=True, reach=0.9, arrival_bonus=1.0, x_max=10.0, control_dt=0.1
    )
    state = np.array([[1.0, 0.0], [-1.0, 0.0], [1.0, 0.0]])
    x, dx = np.array([9.5, 0.0, 5.0]), np.array([0.5, -1.0, 1.0])
    active = np.array([True, True, False])
    reward, due = np.zeros(3), np.zeros(3, dtype=bool)
    mode = np.zeros(3, dtype=np.int64)
    task_interval_batch(params, state, x, dx, mode, np.zeros(3), active, reward, due)
    np.testing.assert_allclose(reward, [0.05 + 1.0, 0.1, 0.0])  # arrived; progress; held
    assert state[:, 0].tolist() == [-1.0, -1.0, 1.0]
    assert not due.any()
    out = np.zeros((3, 1))
    task_observation_batch(params, state, out)
    assert out[:, 0].tolist() == [-1.0, -1.0, 1.0]


def test_the_compiled_motion_rule_and_its_numpy_table_agree_on_every_mode():
    """One rule for "translate or spin": compiled, and the table NumPy callers index."""
    from cilia_envs.analysis.modes import Mode
    from cilia_envs.envs.task_rules import MOTION_OF_MODE, motion_of_mode

    expected = {Mode.TRANSLATION: 0, Mode.ROTATION_CW: 1, Mode.ROTATION_CCW: 1}
    for mode in Mode:
        assert motion_of_mode(int(mode)) == expected.get(mode, -1)  # the compiled copy
        assert MOTION_OF_MODE[int(mode)] == expected.get(mode, -1)


def test_task_params_names_a_field_it_does_not_know():
    with pytest.raises(TypeError, match="task_params takes code and"):
        task_params(code=SHUTTLE_TASK, rech=0.9)
    assert task_params(code=SHUTTLE_TASK, dwell_s=2.0)[0]["dwell_s"] == 2.0


def test_the_swarms_rule_pays_the_arenas_commanded_motion_and_is_never_due():
    """``arena_motion_interval``: 1 where the mode does the arena's target motion, else 0."""
    from numba import njit

    from cilia_envs.envs.swarm_task import ARENA_STATE
    from cilia_envs.envs.task_rules import MOTION_OF_MODE, arena_motion_interval

    @njit
    def rule(state, b, mode):
        return arena_motion_interval(None, state, b, 0.0, 0.0, mode, 0.0, True)

    state = np.zeros(2, dtype=ARENA_STATE)
    state["target"] = [0, 1]  # translation, rotation
    for mode in Mode:
        for b in range(2):
            value, due = rule(state, b, int(mode))
            assert value == float(MOTION_OF_MODE[int(mode)] == state["target"][b]), (mode, b)
            assert not due
