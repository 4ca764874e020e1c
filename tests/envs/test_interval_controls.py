"""cilia_envs/envs/interval_controls.py: the one prepare of the walker scenes and the swarm.

Checked against NumPy written from the module docstring (clip, Gamma, the shared plate's mean,
the map's drive and noise, nudges, costs, the pose, held arenas), bit for bit, for the swarm's
copy and the walker envs' copies; the argument bundle is pinned to the template.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from cilia_envs.envs import interval_controls
from cilia_envs.envs.controls import gamma_cost, gamma_of_action, nudge_cost
from cilia_envs.envs.interval_controls import PrepareArgs, prepare_function
from cilia_envs.envs.swarm_interval import CONSTANTS as SWARM_CONSTANTS
from cilia_envs.envs.walker_interval import (
    CONSTANTS,
    MAP_PARAMS,
    N_PER_ENV,
    make_constants,
    outputs,
)
from cilia_envs.physics.status import HELD
from cilia_envs.physics.vibration import VibrationMap

MAP = VibrationMap.isotropic_erratic(0.3)
COMMON = {
    "gamma_max": 4.0,
    "force_max": 0.5,
    "torque_scale": 0.25,
    "gamma_cost": 0.1,
    "nudge_cost": 0.2,
    "n_nudges": 3,
    "use_table": True,
}


def swarm_consts(n_walkers: int, shared_plate: bool) -> np.ndarray:
    """The swarm's constants with :data:`COMMON` (the fields the prepare does not read: 0)."""
    rest = {name: 0 for name in SWARM_CONSTANTS.names}
    return make_constants(
        SWARM_CONSTANTS, **{**rest, **COMMON, "n_walkers": n_walkers, "shared_plate": shared_plate}
    )


def walker_consts(**values: float) -> np.ndarray:
    """The walker envs' constants with :data:`COMMON` and ``values`` (the others 0)."""
    return make_constants(**{**{name: 0 for name in CONSTANTS.names}, **COMMON, **values})


def buffers(rows: int, dim: int, consts: np.ndarray, seed: int = 0) -> PrepareArgs:
    """A bundle of fresh arrays for ``rows`` engine rows (a random state, zero buffers)."""
    rng = np.random.default_rng(seed)
    per_env = np.zeros((rows, N_PER_ENV))
    per_env[:, MAP_PARAMS] = MAP.kernel_params()
    return PrepareArgs(
        y=rng.normal(size=(rows, 8)),
        before=np.zeros((rows, 3 if dim == 2 else 1)),
        per_env=per_env,
        consts=consts,
        out=outputs(rows, dim),
        kernel_drive=np.zeros((rows, 1)),
        kernel_noise=np.zeros(rows),
        kernel_force=np.zeros((rows, dim)),
        kernel_torque=np.zeros(rows),
        status=np.zeros(rows, dtype=np.int64),
    )


def test_the_bundle_is_the_templates_parameters_in_order():
    names = list(inspect.signature(interval_controls._prepare_controls).parameters)
    assert names == [*PrepareArgs._fields, "actions", "active"]


def test_one_copy_per_dimension_and_arena_kind_and_bad_dimensions_refused():
    assert prepare_function(2) is prepare_function(2)
    assert prepare_function(2).py_func.__name__ == "prepare_interval_2d"
    assert prepare_function(1).py_func.__name__ == "prepare_interval_1d"
    assert prepare_function(2, swarm=True).py_func.__name__ == "prepare_interval_2d_swarm"
    with pytest.raises(ValueError, match="dim must be 1 or 2"):
        prepare_function(3)


@pytest.mark.parametrize("shared_plate", [False, True])
def test_the_swarm_copy_is_the_documented_numpy_controls_bit_for_bit(shared_plate):
    B, W = 3, 4
    args = buffers(B * W, 2, swarm_consts(W, shared_plate))
    actions = np.random.default_rng(1).uniform(-1.4, 1.4, (B * W, 4))  # clipped
    active = np.array([True, False, True])
    assert prepare_function(2, swarm=True)(*args, actions, active) == -1

    clipped = np.clip(actions, -1.0, 1.0)
    gamma = gamma_of_action(clipped[:, 0], COMMON["gamma_max"]).reshape(B, W)
    if shared_plate:
        gamma = np.repeat(gamma.mean(axis=1, keepdims=True), W, axis=1)
    rows = np.repeat(active, W)
    gamma = gamma.reshape(-1)
    drive, noise = MAP.controls(gamma)
    np.testing.assert_array_equal(args.out["gamma"][rows], gamma[rows])
    np.testing.assert_array_equal(args.out["drive"][rows], drive[rows])
    np.testing.assert_array_equal(args.kernel_drive[rows, 0], drive[rows])
    np.testing.assert_array_equal(args.kernel_noise[rows], noise[rows])
    want_gamma_cost = gamma_cost(gamma, COMMON["gamma_max"], COMMON["gamma_cost"])
    np.testing.assert_array_equal(args.out["gamma_cost"][rows], want_gamma_cost[rows])
    squares = np.zeros(B * W)
    for j in range(3):  # in the template's order: the sum of squares is not NumPy's sum
        squares += clipped[:, 1 + j] * clipped[:, 1 + j]
    want_nudge_cost = nudge_cost(squares, 3, COMMON["nudge_cost"])
    np.testing.assert_array_equal(args.out["nudge_cost"][rows], want_nudge_cost[rows])
    np.testing.assert_array_equal(args.kernel_force[rows], 0.5 * clipped[rows, 1:3])
    np.testing.assert_array_equal(args.kernel_torque[rows], 0.25 * clipped[rows, 3])
    np.testing.assert_array_equal(args.before[rows], args.y[rows, :3])
    # the held arena: its rows are HELD for the kernel and nothing of them is written
    assert (args.status[~rows] == HELD).all()
    assert (args.status[rows] == 0).all()
    assert (args.out["gamma"][~rows] == 0).all()
    assert (args.before[~rows] == 0).all()
    assert (args.kernel_drive[~rows] == 0).all()


def test_the_walker_copies_run_one_walker_per_sub_env_on_the_walker_constants():
    """The walker envs' constants have no ``n_walkers`` nor ``shared_plate``: never read."""
    assert "shared_plate" not in CONSTANTS.names
    assert "n_walkers" not in CONSTANTS.names
    args = buffers(2, 1, walker_consts(n_nudges=1, dim=1))
    actions = np.array([[0.5, -2.0], [-0.25, 0.75]])
    assert prepare_function(1)(*args, actions, np.array([True, True])) == -1
    np.testing.assert_array_equal(args.out["gamma"], gamma_of_action(np.array([0.5, -0.25]), 4.0))
    np.testing.assert_array_equal(args.kernel_force[:, 0], 0.5 * np.array([-1.0, 0.75]))
    np.testing.assert_array_equal(args.before[:, 0], args.y[:, 0])


@pytest.mark.parametrize("swarm", [False, True])
def test_a_non_finite_action_is_named_by_its_flat_index_and_nothing_is_written(swarm):
    args = buffers(4, 2, swarm_consts(2, True) if swarm else walker_consts(dim=2))
    actions = np.zeros((4, 4))
    actions[3, 2] = np.nan
    active = np.ones(2 if swarm else 4, dtype=bool)
    assert prepare_function(2, swarm=swarm)(*args, actions, active) == 3 * 4 + 2
    assert (args.out["gamma"] == 0).all()
    assert (args.status == 0).all()
