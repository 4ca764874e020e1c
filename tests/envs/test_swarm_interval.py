"""cilia_envs/envs/swarm_interval.py: the compiled swarm interval against a NumPy step, bitwise.

The reference, :class:`NumpyStep`, is the swarm's interval written with NumPy on top of
``ActiveSolid.advance`` (how the core computed it before the compiled interval): controls, the
engine call, pose and velocity, the Schmitt trigger stepped by ``update_modes``, the cooperative
reward on the credited modes (a mode counts only over a driven interval) and the observation
with a stable ``argsort`` for the nearest walkers and its own ``ModeObserver`` for the mode
block.
"""

from __future__ import annotations

import numpy as np
import pytest

from cilia_envs.analysis.modes import (
    MODE_SCALE_FLOOR,
    Mode,
    motion_scores_rows,
    update_modes,
)
from cilia_envs.envs import trails
from cilia_envs.envs.controls import gamma_cost, gamma_of_action, nudge_cost
from cilia_envs.envs.mode_observation import ModeObserver
from cilia_envs.envs.swarm_config import SwarmConfig
from cilia_envs.envs.swarm_core import SwarmCore
from cilia_envs.envs.swarm_interval import CONSTANTS, swarm_interval
from cilia_envs.envs.swarm_observation import observe_swarm
from cilia_envs.envs.swarm_task import TARGET_MODES
from cilia_envs.envs.walker_interval import make_constants
from cilia_envs.physics.kernels import MIXED, Advance2DArgs
from cilia_envs.physics.vibration import VibrationMap
from tests.envs.test_mode_observation import reference_update

SMALL = {"n_walkers": 3, "arena_radius_cm": 7.0, "k_neighbors": 2, "trail_length": 4}


class NumpyStep:
    """The interval of :class:`SwarmCore` in NumPy, applied to a second core (same config)."""

    def __init__(self, core: SwarmCore) -> None:
        self.core = core
        cfg, rows = core.config, core.n_arenas * core.n_walkers
        self.observer = ModeObserver(
            rows, 3, core.n_actions, cfg.control_dt, core.speed_bound, core.rate_bound
        )
        self.fraction = np.zeros(core.n_arenas)

    def step(self, actions: np.ndarray) -> np.ndarray:
        core, cfg = self.core, self.core.config
        B, W = core.n_arenas, core.n_walkers
        actions = np.clip(actions, -1.0, 1.0)
        gamma = gamma_of_action(actions[..., 0], cfg.gamma_max)
        if cfg.shared_plate:
            gamma = np.repeat(gamma.mean(axis=1, keepdims=True), W, axis=1)
        drive, noise = core.vibration.controls(gamma)
        rows = B * W
        force, torque = np.zeros((rows, 2)), np.zeros(rows)
        if cfg.nudges:
            force = cfg.force_max * actions[..., 1:3].reshape(rows, 2)
            torque = cfg.torque_max * core.design.inertia * actions[..., 3].reshape(rows)
        before = core.state.y[:, :3].copy()
        rec = core.solid.advance(
            core.state,
            cfg.n_substeps,
            drive=np.asarray(drive).reshape(rows),
            noise=np.asarray(noise).reshape(rows),
            force=force,
            torque=torque,
            record_every=cfg.n_substeps,
            on_divergence="flag",
        )
        diverged = (core.state.status != 0).reshape(B, W)
        core.diverged[:] = diverged.any(axis=1)
        after = np.nan_to_num(core.state.y[:, :3])
        change = np.where(diverged.reshape(-1, 1), 0.0, after - before).reshape(B, W, 3)
        core.position[:] = np.where(
            diverged[..., None], core.position, after[:, :2].reshape(B, W, 2)
        )
        core.velocity[:] = change / (cfg.n_substeps * core.dt)
        core.contact[:] = rec.contact[:, -1].reshape(B, W) & ~diverged
        core.steps[:] += 1
        core.gamma[:] = gamma
        core.drive[:] = np.asarray(drive).reshape(B, W)
        trails.record(core.trail, core.position, core.steps)
        speed, omega = motion_scores_rows(
            core.velocity.reshape(-1, 3),
            core.drive.reshape(-1).copy(),
            core.omega_v,
            MODE_SCALE_FLOOR,
        )
        core.modes[:] = update_modes(core.modes.ravel(), speed, omega).reshape(B, W)
        translating = core.modes == Mode.TRANSLATION
        spinning = (core.modes == Mode.ROTATION_CW) | (core.modes == Mode.ROTATION_CCW)
        driven = np.asarray(drive).reshape(B, W) > 0.0
        hit = np.where((core.target == 0)[:, None], translating, spinning) & driven
        shared = hit.mean(axis=1, keepdims=True)
        self.fraction = shared[:, 0]
        mode_class = np.where(translating, 1, np.where(spinning, 2, 0)).reshape(rows)
        applied = np.concatenate(
            [gamma.reshape(rows, 1) / cfg.gamma_max, actions[..., 1:].reshape(rows, -1)], axis=1
        )
        velocity = core.velocity.reshape(rows, 3)
        reference_update(
            self.observer,
            mode_class,
            applied,
            np.hypot(velocity[:, 0], velocity[:, 1]),
            velocity[:, 2],
        )
        if cfg.task == "none":
            return np.zeros((B, W))
        nudge = 0.0
        if cfg.nudges:
            squares = np.sum(actions[..., 1:] ** 2, axis=-1)
            nudge = nudge_cost(squares, actions.shape[-1] - 1, cfg.nudge_cost)
        return shared - gamma_cost(gamma, cfg.gamma_max, cfg.gamma_cost) - nudge

    def observe(self) -> np.ndarray:
        core = self.core
        B, W, k = core.n_arenas, core.n_walkers, core.config.neighbors
        R = core.boundary.radius
        phi = np.nan_to_num(core.state.phi).reshape(B, W)
        own = np.concatenate(
            [core.position / R, np.cos(phi)[..., None], np.sin(phi)[..., None], core.velocity],
            axis=-1,
        )
        wall = 1.0 - np.hypot(core.position[..., 0], core.position[..., 1]) / R
        rel_pos = core.position[:, None, :, :] - core.position[:, :, None, :]
        rel_vel = core.velocity[:, None, :, :2] - core.velocity[:, :, None, :2]
        dist = np.hypot(rel_pos[..., 0], rel_pos[..., 1])
        dist[:, np.arange(W), np.arange(W)] = np.inf
        nearest = np.argsort(dist, axis=-1, kind="stable")[..., :k]
        near_pos = np.take_along_axis(rel_pos, nearest[..., None], axis=2) / R
        near_vel = np.take_along_axis(rel_vel, nearest[..., None], axis=2)
        neighbours = np.concatenate([near_pos, near_vel], axis=-1).reshape(B, W, 4 * k)
        task = np.eye(len(TARGET_MODES))[core.target][:, : core.task.n_obs]
        task = np.repeat(task[:, None, :], W, axis=1)
        parts = [own, wall[..., None], neighbours]
        if core.config.observe_mode and core.config.task == "mode":
            fraction = np.repeat(self.fraction[:, None, None], W, axis=1)
            parts += [self.observer.observation().reshape(B, W, -1), fraction]
        obs = np.concatenate([*parts, task], axis=-1)
        low, high = core.observation_bounds()
        return np.clip(np.nan_to_num(obs), low, high).astype(np.float32)


class SlowMap(VibrationMap):
    """A VibrationMap subclass: not the exact type, so the core maps Gamma in Python."""


OUTPUTS = ("position", "velocity", "gamma", "drive", "modes", "contact", "diverged", "steps")


def _pair(n_arenas: int, **kwargs: object) -> tuple[SwarmCore, SwarmCore]:
    cores = []
    for _ in range(2):
        core = SwarmCore(SwarmConfig(**{**SMALL, **kwargs}), n_arenas)
        rngs = [np.random.default_rng(100 + b) for b in range(n_arenas)]
        core.reset_arenas(np.arange(n_arenas), rngs, None)
        cores.append(core)
    return cores[0], cores[1]


@pytest.mark.parametrize(
    ("n_arenas", "kwargs"),
    [
        (1, {}),  # the fused call
        (1, {"nudges": True, "shared_plate": True}),
        (1, {"task": "none", "init": "vortex"}),
        (4, {"nudges": True}),  # three calls, threaded kernel
        (2, {"vibration": SlowMap.isotropic(spacing_cm=0.3)}),  # Gamma mapped in Python
    ],
)
def test_the_compiled_interval_is_the_numpy_step_bit_for_bit(n_arenas, kwargs):
    compiled, reference = _pair(n_arenas, **kwargs)
    numpy_step = NumpyStep(reference)
    assert (compiled._fused is not None) == (n_arenas == 1 and "vibration" not in kwargs)
    rng = np.random.default_rng(7)
    for t in range(25):
        shape = (n_arenas, compiled.n_walkers, compiled.n_actions)
        actions = rng.uniform(-1.3, 1.3, shape)  # beyond [-1, 1]: clipped by both
        reward = compiled.step(actions).copy()
        want = numpy_step.step(actions)
        assert reward.tobytes() == want.tobytes(), f"reward at step {t}"
        for name in OUTPUTS:
            got, expected = getattr(compiled, name), getattr(reference, name)
            assert got.tobytes() == expected.tobytes(), f"{name} at step {t}"
        assert compiled.state.y.tobytes() == reference.state.y.tobytes()
        assert compiled.state.time.tobytes() == reference.state.time.tobytes()
        assert compiled.trail.tobytes() == reference.trail.tobytes()
        assert compiled.observe().tobytes() == numpy_step.observe().tobytes()
    assert np.any(compiled.modes != Mode.STATIC)  # the classifier had something to do


def test_a_diverged_walker_freezes_its_arena_only():
    core, _ = _pair(2)
    core.step(np.zeros((2, 3, 1)))
    before = core.position.copy()
    time = core.state.time.copy()
    core.state.status[1] = 3  # walker 1 of arena 0 diverged (a code of the kernel's)
    core.step(np.full((2, 3, 1), 0.5))
    np.testing.assert_array_equal(core.diverged, [True, False])
    np.testing.assert_array_equal(core.outputs["diverged"], [True] * 3 + [False] * 3)  # per row
    np.testing.assert_array_equal(core.state.status[:3], [3, 3, 3])
    np.testing.assert_array_equal(core.state.status[3:], 0)
    np.testing.assert_array_equal(core.position[0], before[0])
    np.testing.assert_array_equal(core.velocity[0], 0.0)
    assert not core.contact[0].any()
    np.testing.assert_array_equal(core.state.time[:3], time[:3])
    assert np.all(core.state.time[3:] > time[3:])
    assert np.any(core.position[1] != before[1])


def test_a_non_finite_action_names_the_walker_and_advances_nothing():
    core, _ = _pair(2, nudges=True)
    y = core.state.y.copy()
    actions = np.zeros((2, 3, 4))
    actions[1, 2, 3] = np.nan
    with pytest.raises(ValueError, match=r"action of walker_2 \(arena 1\) must be finite"):
        core.step(actions)
    np.testing.assert_array_equal(core.state.y, y)
    np.testing.assert_array_equal(core.steps, 0)
    with pytest.raises(ValueError, match=r"shape \(2, 3, 4\)"):
        core.step(np.zeros((2, 3, 1)))


def test_nearest_walkers_at_equal_distances_are_taken_in_index_order():
    core, reference = _pair(1, n_walkers=5, k_neighbors=3)
    square = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0], [-2.0, 0.0], [0.0, -2.0]])
    for c in (core, reference):
        c.position[0] = square  # walker 0 has four neighbours at distance 2
    obs = core.observe()
    np.testing.assert_array_equal(obs, NumpyStep(reference).observe())
    R = core.boundary.radius
    np.testing.assert_allclose(obs[0, 0, 8:20:4], [2.0 / R, 0.0, -2.0 / R], rtol=1e-6)


def test_constants_are_named_and_complete():
    fields = {name: 1 for name in CONSTANTS.names}
    assert make_constants(CONSTANTS, **fields)[0]["neighbors"] == 1
    with pytest.raises(TypeError, match="missing \\['neighbors'\\]"):
        make_constants(CONSTANTS, **{k: v for k, v in fields.items() if k != "neighbors"})
    with pytest.raises(TypeError, match="unknown \\['speed'\\]"):
        make_constants(CONSTANTS, **fields, speed=1.0)


def test_the_fused_interval_takes_its_bundles_in_order():
    """Its parameters: the finish's own arrays, the kernel record, then the call's own."""
    import inspect

    from cilia_envs.envs.swarm_interval import FusedInputs
    from cilia_envs.envs.walker_interval import FinishArgs

    names = list(inspect.signature(swarm_interval("symplectic", MIXED).py_func).parameters)
    assert names == [*FusedInputs._fields, *Advance2DArgs._fields, "actions", "active"]
    # the fused inputs are the finish's arrays (same names, same order) the kernel does not hold
    assert [f for f in FinishArgs._fields if f in FusedInputs._fields] == list(FusedInputs._fields)
    assert set(FinishArgs._fields) - set(FusedInputs._fields) <= set(Advance2DArgs._fields)


def test_the_swarm_runs_the_walker_envs_prepare_and_finish_templates():
    """One pipeline: the swarm's calls are copies of the walker envs' templates."""
    from cilia_envs.envs import interval_controls, walker_interval

    core, _ = _pair(2, **{"vibration": SlowMap.isotropic(spacing_cm=0.3)})  # the three calls
    prepare, finish = core._bound.prepare.func, core._bound.finish.func
    assert prepare.py_func.__code__ is interval_controls._prepare_controls.__code__
    assert finish.py_func.__code__ is walker_interval._finish_interval.__code__
    assert finish is walker_interval.swarm_finish_function()


def test_the_observation_is_a_copy_of_the_cores_buffer():
    core, _ = _pair(1)
    first = core.observe()
    core.step(np.zeros((1, 3, 1)))
    second = core.observe()
    assert first is not second
    assert not np.shares_memory(first, core._obs)
    observe_swarm(
        core.state.y,
        core.position,
        core.velocity,
        core.target,
        core._consts,
        core._obs_table,
        core._obs,
    )
    np.testing.assert_array_equal(core._obs, second)


def test_a_pickled_core_steps_its_own_arrays_like_the_original():
    import pickle

    core, _ = _pair(1, nudges=True)
    core.step(np.full((1, 3, 4), 0.3))
    copy = pickle.loads(pickle.dumps(core))
    actions = np.random.default_rng(1).uniform(-1, 1, (5, 1, 3, 4))
    for a in actions:
        np.testing.assert_array_equal(copy.step(a), core.step(a))
    np.testing.assert_array_equal(copy.state.y, core.state.y)
    np.testing.assert_array_equal(copy.position, core.position)
    assert not np.shares_memory(copy.position, core.position)


def test_the_cores_arrays_are_views_of_its_records_also_after_a_pickle():
    """``position``, ``gamma``... view ``outputs``; ``target``, ``target_fraction`` the state."""
    import pickle

    core, _ = _pair(2)
    core.step(np.zeros((2, 3, 1)))
    for c in (core, pickle.loads(pickle.dumps(core))):
        for name in ("position", "velocity", "gamma", "drive", "contact", "reward"):
            assert np.shares_memory(getattr(c, name), c.outputs), name
        for name in ("diverged", "steps"):
            np.testing.assert_array_equal(getattr(c, name), c.outputs[name][:: c.n_walkers])
            assert np.shares_memory(getattr(c, name), c.outputs), name
        assert np.shares_memory(c.target, c.task.state)
        assert np.shares_memory(c.target_fraction, c.task.state)
        np.testing.assert_array_equal(c.position, c.outputs["position"].reshape(2, 3, 2))
        assert (c.steps == 1).all()
        assert (c.outputs["steps"] == 1).all()  # every walker row of an arena counts
