"""CiliaSingleCilium-v0: checkers, determinism, physics parity, phase, task, modes, rendering.

The env-generic contract (pickling, single env == sub-env 0 across autoresets, seeding of
sub-env b, bad actions, clipping, info types, the SB3 adapter) runs for this env too, from
``test_walkers.py`` and ``test_sb3.py`` over every registered id.
"""

from __future__ import annotations

import math
import warnings
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.cilium_config import CiliumConfig
from cilia_envs.envs.tasks import ShuttleTask
from cilia_envs.physics.cilium import CiliumParams, advance, initial_state
from cilia_envs.rendering import draw_cilium
from tests.envs.test_walkers import _rollout

ID = "CiliaSingleCilium-v0"
P = CiliumParams()
HALF_PERIOD = 0.5 / P.frequency
#: A step four times the default but inside the stable region (<= 8e-5 s, docs/cilium.md):
#: the tests that check bookkeeping rather than accuracy run 4x fewer kernel steps with it.
FAST = {"physics_dt": 5e-5}


def _shift(core, dx: float) -> None:
    """Move the just-reset cilium of sub-env 0 by ``dx`` (m) along the track."""
    core.state.X[0, :, 0] += dx
    core.position[0] += dx
    core.window[0] += dx


def _action(gamma: float, gamma_max: float = 6.0) -> np.ndarray:
    return np.array([2.0 * gamma / gamma_max - 1.0], np.float32)


@pytest.mark.parametrize(
    "kwargs", [{}, {"task": "none"}, {"task": "shuttle", "control_dt": HALF_PERIOD}]
)
def test_gymnasium_check_env(kwargs):
    env = gym.make(ID, render_mode="rgb_array", **FAST, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=False)


def test_sb3_check_env():
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(gym.make(ID, **FAST))


def test_seeded_determinism_500_steps():
    # 500 random-Gamma steps at FAST's step: 12.5 s of simulated time in about a second.
    a_obs, a_rew = _rollout(gym.make(ID, **FAST), 7, 500)
    b_obs, b_rew = _rollout(gym.make(ID, **FAST), 7, 500)
    np.testing.assert_array_equal(a_obs, b_obs)
    np.testing.assert_array_equal(a_rew, b_rew)
    c_obs, _ = _rollout(gym.make(ID, **FAST), 8, 50)
    assert not np.array_equal(a_obs[:51], c_obs[:51])


def test_env_runs_the_cilium_kernel_at_the_chosen_gamma():
    env = gym.make(ID, init="aligned", task="none")
    env.reset(seed=0)
    state = initial_state(P, 1)
    cfg = env.unwrapped.config
    for gamma in (1.5, 3.0, 0.0, 2.25):
        obs, *_, info = env.step(_action(gamma))
        advance(P, state, gamma, cfg.n_substeps, cfg.physics_dt)
        assert info["gamma"] == pytest.approx(gamma, abs=1e-6)
    core = env.unwrapped.core
    np.testing.assert_allclose(core.state.X[0], state.X[0], rtol=0, atol=1e-12)
    assert obs[0] == pytest.approx(state.X[0, 1, 0] / (P.track_length / 2), abs=1e-6)
    assert obs[1] == pytest.approx(state.X[0, 1, 1] / P.length, rel=1e-6)


def test_gamma_changes_only_at_plate_zero_crossings():
    env = gym.make(ID, control_dt=3 * HALF_PERIOD, task="none", **FAST)
    env.reset(seed=0)
    for k in range(1, 5):
        obs, *_, info = env.step(_action(2.0))
        t = env.unwrapped.core.state.t[0]
        assert t == pytest.approx(3 * k * HALF_PERIOD, rel=1e-12)
        assert info["time"] == pytest.approx(t)
        assert obs[5] == pytest.approx((-1.0) ** k, abs=1e-6)  # odd half periods alternate
        assert obs[6] == pytest.approx(0.0, abs=1e-6)
    assert math.sin(2 * math.pi * P.frequency * t) == pytest.approx(0.0, abs=1e-9)


def test_trapped_at_the_wall_at_low_gamma():
    env = gym.make(ID, init="aligned", task="none", **FAST)
    env.reset(seed=0)
    _shift(env.unwrapped.core, -0.09)  # start 1 cm from the wall it walks to
    infos = [env.step(_action(1.2))[4] for _ in range(80)]
    modes = [i["mode"] for i in infos]
    assert Mode.TRANSLATION in modes[:20]
    assert modes[-20:] == [Mode.TRAPPED] * 20
    assert any(i["wall_contact"] for i in infos)


def test_dwell_at_the_commanded_end_pays_and_flips_the_command():
    env = gym.make(ID, init="aligned", **FAST)
    env.reset(seed=0)
    core = env.unwrapped.core
    core.task.target[0] = -1.0  # the end this cilium walks to at Gamma 1.2
    _shift(core, -0.095)  # already beyond 90 % of the way there
    rewards, targets = [], []
    for _ in range(120):  # 3 s, trapped at the wall
        _, reward, _, _, info = env.step(_action(1.2))
        rewards.append(reward)
        targets.append(info["target_end"])
    flip = targets.index(1)
    assert rewards[flip] > 0.9  # the arrival bonus, once
    assert max(rewards[:flip] + rewards[flip + 1 :]) < 0.1
    assert flip + 1 == round(2.0 / env.unwrapped.control_dt)  # 2 s there, from the start


def test_shuttle_dwell_counts_whole_intervals_and_restarts_on_leaving():
    task = ShuttleTask(dwell_s=0.3, arrival_bonus=1.0).spawn(1)
    core = SimpleNamespace(
        position=np.zeros((1, 1)),
        displacement=np.zeros((1, 1)),
        modes=np.zeros(1, np.int8),
        time_s=np.zeros(1),
        rngs=[None],
        position_limit=1.0,
        control_dt=0.1,
    )
    task.reset(0, np.random.default_rng(0), core)
    task.target[0] = 1.0
    active = np.ones(1, dtype=bool)
    paid = []
    for x in (0.95, 0.95, 0.5, 0.95, 0.95, 0.95, 0.95):
        core.position[0, 0] = x
        paid.append(task.step(core, active)[0][0] >= 1.0)
    assert paid == [False, False, False, False, False, True, False]
    assert task.target[0] == -1.0
    with pytest.raises(ValueError, match="dwell_s"):
        ShuttleTask(dwell_s=-1.0)


def test_divergence_is_undone_flagged_and_terminates():
    env = gym.make(ID, **FAST)
    env.reset(seed=0)
    core = env.unwrapped.core
    core.state.V[0, 5, 0] = 1e9  # a blown-up tip velocity
    before = core.state.X.copy()
    obs, _, terminated, truncated, info = env.step(_action(2.0))
    assert terminated
    assert not truncated
    assert info["diverged"]
    np.testing.assert_array_equal(core.state.X, before)
    assert np.all(np.isfinite(obs))


def test_vector_env_flags_only_the_diverged_subenv():
    vec = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point", **FAST)
    vec.reset(seed=0)
    vec.unwrapped.core.state.V[1, 5, 0] = 1e9
    _, _, terminated, _, info = vec.step(np.zeros((2, 1), np.float32))
    np.testing.assert_array_equal(terminated, [False, True])
    np.testing.assert_array_equal(info["diverged"], [False, True])


def test_render_shapes():
    env = gym.make(ID, render_mode="rgb_array", **FAST)
    env.reset(seed=0)
    env.step(_action(2.0))
    frame = env.render()
    assert frame.shape == (300, 600, 3)
    assert frame.dtype == np.uint8
    assert frame.std() > 0
    vec = gym.make_vec(
        ID, num_envs=2, vectorization_mode="vector_entry_point", render_mode="rgb_array", **FAST
    )
    vec.reset(seed=0)
    frames = vec.render()
    assert len(frames) == 2
    assert frames[1].shape == (300, 600, 3)


def test_draw_cilium_rejects_a_bad_chain():
    with pytest.raises(ValueError, match="chain"):
        draw_cilium(np.zeros(12), 0.0, 0.2)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"gamm_max": 3.0}, TypeError, "gamm_max"),
        ({"gamma_max": -1.0}, ValueError, "gamma_max"),
        ({"control_dt": 0.01}, ValueError, "half plate period"),
        ({"physics_dt": 3e-5}, ValueError, "physics_dt"),
        ({"init": "x"}, ValueError, "init"),
        ({"task": "modes"}, ValueError, "task"),
        ({"params": {"k_N": 1}}, ValueError, "params"),
        ({"gamma_cost": -0.1}, ValueError, "gamma_cost"),
        ({"trail_length": -1}, ValueError, "trail_length"),
        ({"nudges": True}, TypeError, "nudges"),
    ],
)
def test_bad_kwargs(kwargs, error, match):
    with pytest.raises(error, match=match):
        gym.make(ID, **kwargs)


def test_config_fields_read_as_attributes():
    env = gym.make(ID, params=CiliumParams.load_as_mass(), gamma_max=4.0)
    assert env.unwrapped.params.load_mass == 8.2e-3
    assert env.unwrapped.gamma_max == 4.0
    assert CiliumConfig().n_substeps == 500  # 25 ms of 5e-5 s steps
    assert CiliumConfig(physics_dt=1.25e-5).n_substeps == 2000
    assert env.unwrapped.metadata["render_fps"] == pytest.approx(40.0)


def test_default_step_is_the_largest_within_the_bound_and_divides_the_interval():
    """physics_dt=None: control_dt / k for the fewest k within 5e-5 s and the step limit."""
    from cilia_envs.envs.cilium_config import ENV_PHYSICS_DT
    from cilia_envs.physics.cilium.stability import step_limit

    for params, gamma_max in ((P, 6.0), (P, 20.0), (CiliumParams.load_as_mass(), 4.0)):
        cfg = CiliumConfig(params=params, gamma_max=gamma_max)
        limit = min(ENV_PHYSICS_DT, step_limit(params, gamma_max))
        k = cfg.n_substeps
        assert cfg.control_dt / k == pytest.approx(cfg.physics_dt, rel=1e-12)
        assert cfg.physics_dt <= limit * (1 + 1e-12)
        assert cfg.control_dt / (k - 1) > limit  # one step fewer would break a bound
    assert CiliumConfig().physics_dt == ENV_PHYSICS_DT


def test_cilium_decisions_and_levels_are_steps_of_the_box_env():
    levels = (0.0, 3.0, 6.0)
    fine = gym.make("CiliaSingleCilium-v0", gamma_levels=levels)
    coarse = gym.make("CiliaSingleCilium-v0", gamma_levels=levels, decision_steps=3)
    box = gym.make("CiliaSingleCilium-v0")
    assert coarse.action_space == gym.spaces.Discrete(3)
    for env in (fine, coarse, box):
        env.reset(seed=4)
    for level in (2, 2, 1, 0):
        rewards = []
        for _ in range(3):
            o_f, r_f, *_, i_f = fine.step(level)
            o_b, r_b, *_, i_b = box.step(np.array([2.0 * levels[level] / 6.0 - 1.0]))
            np.testing.assert_array_equal(o_f, o_b)
            assert (r_f, i_f) == (r_b, i_b)
            rewards.append(r_f)
        o_c, r_c, *_, i_c = coarse.step(level)
        np.testing.assert_array_equal(o_c, o_f)
        assert r_c == pytest.approx(np.mean(rewards), rel=1e-12, abs=1e-15)
        assert i_c == i_f
