"""The single cilium's compiled interval against a NumPy step written from its docstring."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import gymnasium as gym
import numpy as np
import pytest

from cilia_envs.analysis.modes import MODE_ENTER, MODE_LEAVE, Mode
from cilia_envs.envs import cilium_core as ce
from cilia_envs.envs.tasks import Task
from cilia_envs.physics.cilium import CiliumParams, advance

ID = "CiliaSingleCilium-v0"
#: The default interval and step (500 chain steps) keep the test at a second or two.
FAST = dict(control_dt=0.025)


def numpy_interval(core, action, before):
    """Expected outputs of one interval from the core's state ``before`` it (NumPy only)."""
    cfg, p = core.config, core.params
    state = before["state"].copy()
    gamma = cfg.gamma_max * (np.clip(action, -1, 1) + 1) / 2
    status = np.zeros(core.n_envs, dtype=np.int64)
    top, _ = advance(
        p, state, gamma, cfg.n_substeps, cfg.physics_dt, stride=cfg.wall_stride, status=status
    )
    x = state.X[:, 1, 0]
    limit = 0.5 * p.track_length
    window = np.roll(before["window"], -1, axis=1)
    window[:, -1] = x
    steps = before["steps"] + 1
    lag = np.minimum(steps, window.shape[1] - 1)
    speed = np.abs(window[:, -1] - window[np.arange(core.n_envs), -1 - lag]) / (
        lag * cfg.control_dt
    )
    modes = []
    for b in range(core.n_envs):  # the Schmitt trigger of the docstring, one cilium at a time
        moving = before["modes"][b] == Mode.TRANSLATION
        score = speed[b] / ce.MODE_SPEED
        moving = score >= MODE_LEAVE if moving else score >= MODE_ENTER
        near_wall = abs(x[b]) >= limit - ce.WALL_ZONE
        rest = Mode.TRAPPED if near_wall and gamma[b] > 0 else Mode.STATIC
        modes.append(Mode.TRANSLATION if moving else rest)
    phase = 2 * math.pi * p.frequency * state.t
    pose = np.column_stack(
        [
            x / limit,
            (state.X[:, 1, 1] - p.z0) / p.length,
            (x - before["position"]) / cfg.control_dt / ce.SPEED_SCALE,
            state.V[:, 1, 0] / ce.SPEED_SCALE,
            state.V[:, 1, 1] / ce.SPEED_SCALE,
            np.cos(phase),
            np.sin(phase),
        ]
    )
    low, high = core.observation_bounds()
    return {
        "x": x,
        "gamma": gamma,
        "wall": (np.abs(top[:, :, 0]).max(axis=1) > limit) | (np.abs(x) > limit),
        "modes": np.array(modes, dtype=np.int8),
        "pose": np.clip(pose, low[:7], high[:7]).astype(np.float32),
    }


def test_every_output_matches_the_numpy_step():
    short = CiliumParams(track_length=0.03)  # walls within reach: TRAPPED and wall contacts
    env = gym.make_vec(ID, num_envs=3, vectorization_mode="vector_entry_point", params=short)
    env.reset(seed=4)
    core = env.unwrapped.core
    rng = np.random.default_rng(0)
    seen_modes, seen_walls = set(), False
    for _ in range(100):
        action = rng.uniform(-0.6, 1.0, 3)
        before = {
            "state": core.state.copy(),
            "window": core.window.copy(),
            "steps": core.steps.copy(),
            "modes": core.modes.copy(),
            "position": core.position[:, 0].copy(),
        }
        obs, *_ = env.step(action[:, None].astype(np.float32))
        want = numpy_interval(core, action.astype(np.float32).astype(np.float64), before)
        np.testing.assert_array_equal(core.state.X[:, 1, 0], want["x"])
        np.testing.assert_array_equal(core.gamma, want["gamma"])
        np.testing.assert_array_equal(core.wall_contact, want["wall"])
        np.testing.assert_array_equal(core.modes, want["modes"])
        np.testing.assert_allclose(obs[:, :7], want["pose"], rtol=0, atol=1e-6)
        seen_modes.update(core.modes.tolist())
        seen_walls |= bool(core.wall_contact.any())
    assert {Mode.TRANSLATION, Mode.TRAPPED} <= seen_modes  # both branches were exercised
    assert seen_walls


@dataclass
class DistanceTask(Task):
    """A NumPy task: reward -|x| / x_max, observation x / x_max (no compiled rule)."""

    name: ClassVar[str] = "distance"
    dims: ClassVar[tuple[int, ...]] = (1,)
    n_obs: ClassVar[int] = 1
    charged: ClassVar[bool] = True

    def obs_bounds(self):
        return np.array([-1.0]), np.array([1.0])

    def step(self, core, active):
        reward = -np.abs(core.position[:, 0]) / core.position_limit
        return reward, np.zeros(active.shape, dtype=bool)

    def observe(self, n_envs):
        return np.full((n_envs, 1), 0.25)


def test_a_numpy_task_is_stepped_after_the_compiled_interval():
    env = gym.make(ID, task=DistanceTask(), gamma_cost=0.01, **FAST)
    obs, _ = env.reset(seed=1)
    assert obs[7] == pytest.approx(0.25)
    core = env.unwrapped.core
    for a in (0.5, -0.2, 1.0):
        obs, reward, *_ = env.step(np.array([a], np.float32))
        x = core.position[0, 0]
        cost = 0.01 * core.gamma[0] / core.config.gamma_max
        assert reward == pytest.approx(-abs(x) / core.position_limit - cost, rel=1e-12)
        assert obs[7] == pytest.approx(0.25)
        assert obs[0] == pytest.approx(x / core.position_limit, abs=1e-6)


def test_a_non_finite_action_is_named_and_advances_nothing():
    env = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point", **FAST)
    env.reset(seed=0)
    core = env.unwrapped.core
    X = core.state.X.copy()
    with pytest.raises(ValueError, match="must be finite"):
        core.step(np.array([[0.1], [np.nan]]), np.ones(2, dtype=bool))
    np.testing.assert_array_equal(core.state.X, X)


def test_the_outputs_are_compiled_once_per_task_and_named_after_it():
    """One (finish, observe) pair per task code; an unknown code is refused."""
    from cilia_envs.envs.cilium_interval import cilium_functions
    from cilia_envs.envs.task_rules import NO_TASK, SHUTTLE_TASK

    finish, observe = cilium_functions(SHUTTLE_TASK)
    assert cilium_functions(SHUTTLE_TASK) == (finish, observe)
    assert finish.py_func.__name__ == "cilium_finish_shuttle"
    assert observe.py_func.__name__ == "cilium_observe_rows_shuttle"
    assert cilium_functions(NO_TASK)[0].py_func.__name__ == "cilium_finish_none"
    with pytest.raises(ValueError, match="task_code must be one of"):
        cilium_functions(42)


@pytest.mark.parametrize(
    ("template", "bundle", "trailing"),
    [
        ("cilium_prepare", "PrepareArgs", ["actions", "active"]),
        ("_cilium_finish", "FinishArgs", ["active"]),
        ("_observe_rows", "ObserveArgs", ["rows"]),
    ],
)
def test_each_argument_bundle_is_its_templates_parameters_in_order(template, bundle, trailing):
    """The core calls ``f(*bundle, *call_args)``: the bundle's fields come first, by name."""
    import inspect

    from cilia_envs.envs import cilium_interval

    function = getattr(cilium_interval, template)
    names = list(inspect.signature(getattr(function, "py_func", function)).parameters)
    assert names == [*getattr(cilium_interval, bundle)._fields, *trailing]


def test_the_chain_bundle_is_the_kernels_parameters_in_order():
    import inspect

    from cilia_envs.envs.cilium_interval import ChainArgs
    from cilia_envs.physics.cilium import kernels

    assert ChainArgs._fields == tuple(inspect.signature(kernels.advance.py_func).parameters)


def test_a_pickled_core_is_bound_to_its_own_arrays():
    import pickle

    import gymnasium as gym

    core = gym.make("CiliaSingleCilium-v0").unwrapped.core
    copy = pickle.loads(pickle.dumps(core))
    assert copy._finish_args.position is copy.position
    assert copy._chain_args.X is copy.state.X
    assert copy._finish_args.task_state is copy.task.state
