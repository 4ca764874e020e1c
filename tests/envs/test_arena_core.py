"""The one arena core: the 2D walker and the swarm are one class's B arenas of W walkers."""

from __future__ import annotations

import numpy as np
import pytest

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.arena import DiskScene
from cilia_envs.envs.arena_core import ArenaCore, ArenaTask
from cilia_envs.envs.swarm_config import SwarmConfig
from cilia_envs.envs.swarm_core import SwarmCore
from cilia_envs.envs.walker1d import Walker1DConfig, Walker1DCore
from cilia_envs.envs.walker2d import Walker2DConfig, Walker2DCore
from cilia_envs.physics.vibration import VibrationMap

SMALL = {"design": "square5", "arena_radius_cm": 8.0, "trail_length": 4}


class SlowMap(VibrationMap):
    """Not the exact type: the core maps Gamma in NumPy (``ArenaCore._python_controls``)."""


def swarm(n_arenas: int = 3, **kwargs: object) -> SwarmCore:
    core = SwarmCore(SwarmConfig(**{"n_walkers": 2, **SMALL, **kwargs}), n_arenas)
    rngs = [np.random.default_rng(7 + b) for b in range(n_arenas)]
    core.reset_arenas(np.arange(n_arenas), rngs, None)
    return core


def test_every_walker_scene_runs_the_arena_cores_interval_and_restart():
    for core_class in (Walker1DCore, Walker2DCore, SwarmCore):
        assert issubclass(core_class, ArenaCore)
        shared = ("_run_interval", "_restart", "_constants", "_python_controls", "_observe_mode")
        for name in shared:
            assert getattr(core_class, name) is getattr(ArenaCore, name), (core_class, name)
    for core_class in (Walker2DCore, SwarmCore):  # one disk scene: ring, scale, pose bounds
        assert issubclass(core_class, DiskScene)
        for name in ("make_boundary", "pose_bounds"):
            assert getattr(core_class, name) is getattr(DiskScene, name)


def test_every_core_reads_its_task_through_one_protocol():
    """The walker tasks and the swarm's: spawned state, reset, parameters and mode classes."""
    cores = [
        Walker1DCore(Walker1DConfig(), 2, render=False),
        Walker2DCore(Walker2DConfig(), 2, render=False),
        swarm(n_arenas=2),
    ]
    for core in cores:
        assert isinstance(core.task, ArenaTask), type(core.task)
        assert core._bound.finish_args.task_state is core.task.state
        assert core.task.state.shape[0] == 2
        assert "state" in core.task.STATE_FIELDS
        assert "task" in type(core).STATE_FIELDS
    walker = cores[1]
    before = walker.task.state.copy()
    walker.reset_envs(np.array([1]), [np.random.default_rng(3)])
    np.testing.assert_array_equal(walker.task.state[0], before[0])  # only sub-env 1 drew


def test_the_walker_and_the_swarm_build_the_same_scene_and_constants():
    vib = VibrationMap.isotropic_erratic(0.3)
    walker = Walker2DCore(
        Walker2DConfig(task="none", scheme="symplectic", physics_dt=0.005, vibration=vib),
        2,
        render=False,
    )
    one = SwarmCore(
        SwarmConfig(n_walkers=1, design="square5", arena_radius_cm=8.0, task="none", vibration=vib),
        2,
    )
    assert walker.boundary == one.boundary
    assert walker.solid.params == one.solid.params
    np.testing.assert_array_equal(walker.rotation_rates, one.rotation_rates)
    np.testing.assert_array_equal(walker.pose_bounds()[1], one.pose_bounds()[1])
    for name in walker._consts.dtype.names:  # the walker's record is the swarm's first fields
        assert walker._consts[0][name] == one._consts[0][name], name


def test_rows_are_arena_major_and_a_held_arena_masks_its_walkers():
    core = swarm(n_arenas=3, n_walkers=3)
    assert core.walker_shape == (3, 3)
    np.testing.assert_array_equal(core._rows_of(np.array([0, 2])), [0, 1, 2, 6, 7, 8])
    mask = core._row_mask(np.array([True, False, True]))
    np.testing.assert_array_equal(mask, [1, 1, 1, 0, 0, 0, 1, 1, 1])
    walker = Walker1DCore(Walker1DConfig(), 4, render=False)
    assert walker.walker_shape == (4,)
    active = np.array([True, False, True, True])
    assert walker._row_mask(active) is active  # one walker per sub-env: no copy


def test_every_field_is_a_view_shaped_by_the_walker_axis():
    core = swarm()
    for name in core.outputs.dtype.names:
        if name in ("diverged", "steps"):  # the arena's own: its first row
            assert getattr(core, name).shape == (3,)
        else:
            assert getattr(core, name).shape[:2] == (3, 2), name
        assert np.shares_memory(getattr(core, name), core.outputs), name
    assert core.contact is core.wall_contact
    walker = Walker2DCore(Walker2DConfig(), 2, render=False)
    assert walker.gamma.shape == (2,)
    assert np.shares_memory(walker.gamma, walker.outputs)


def test_a_restart_resets_only_its_arenas_rows():
    core = swarm(n_arenas=3)
    actions = np.full((3, 2, 1), 0.6)
    for _ in range(3):
        core.step(actions)
    y, outputs, trail = core.state.y.copy(), core.outputs.copy(), core.trail.copy()
    core.reset_arenas(np.array([1]), [np.random.default_rng(99)], None)
    kept = np.r_[0:2, 4:6]
    np.testing.assert_array_equal(core.state.y[kept], y[kept])
    np.testing.assert_array_equal(core.outputs[kept], outputs[kept])
    np.testing.assert_array_equal(core.trail[[0, 2]], trail[[0, 2]])
    fresh = swarm(n_arenas=1)  # the same generator restarts the same placement
    fresh.reset_arenas(np.array([0]), [np.random.default_rng(99)], None)
    np.testing.assert_array_equal(core.state.y[2:4], fresh.state.y)
    assert np.all(core.modes[1] == Mode.STATIC)
    assert np.all(core.gamma[1] == 0.0)
    np.testing.assert_array_equal(core.position[1], core.state.y[2:4, :2])
    np.testing.assert_array_equal(core.trail[1, :, 0], core.position[1])


def test_a_numpy_map_drives_only_the_live_arenas_rows():
    core = swarm(n_arenas=2, vibration=SlowMap.isotropic(spacing_cm=0.3))
    assert not core._bound.vibration_table
    core.step(np.full((2, 2, 1), 0.2))
    drive = core.drive.copy()
    core.step(np.full((2, 2, 1), 0.9), active=np.array([False, True]))
    np.testing.assert_array_equal(core.drive[0], drive[0])  # the held arena keeps its outputs
    expected, _ = core.vibration.controls(core.gamma[1])
    np.testing.assert_array_equal(core.drive[1], expected)


@pytest.mark.parametrize("n_envs", [0, -1, 1.5])
def test_the_number_of_arenas_must_be_a_positive_integer(n_envs):
    with pytest.raises(ValueError, match="num_envs must be a positive integer"):
        SwarmCore(SwarmConfig(**SMALL), n_envs)
