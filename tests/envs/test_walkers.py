import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import cilia_envs
from cilia_envs.analysis.modes import MODE_ENTER, MODE_LEAVE, Mode, classify_2d, update_modes
from cilia_envs.envs.tasks import ModeSwitchTask
from cilia_envs.physics.vibration import VibrationMap

#: The env-generic contract tests run over every registered id (the single-cilium env's own
#: tests are in test_cilium_env.py); the walker-specific ones over WALKER_IDS.
IDS = cilia_envs.ENV_IDS
WALKER_IDS = ("CiliaWalker1D-v0", "CiliaWalker2D-v0")
VARIANTS = [{}, {"nudges": True, "observe_cilia": True}, {"task": "none"}]


def _rollout(env, seed, n, action_seed=1):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(action_seed)
    out = [obs]
    rewards = []
    for _ in range(n):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        out.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            obs, _ = env.reset()
            out.append(obs)
    return np.array(out), np.array(rewards)


@pytest.mark.parametrize("env_id", WALKER_IDS)
@pytest.mark.parametrize("kwargs", VARIANTS)
def test_gymnasium_check_env(env_id, kwargs):
    env = gym.make(env_id, render_mode="rgb_array", **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=False)


@pytest.mark.parametrize("env_id", WALKER_IDS)
def test_sb3_check_env(env_id):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(gym.make(env_id, nudges=True))


@pytest.mark.parametrize("env_id", WALKER_IDS)
def test_seeded_determinism_500_steps(env_id):
    a_obs, a_rew = _rollout(gym.make(env_id, nudges=True), 7, 500)
    b_obs, b_rew = _rollout(gym.make(env_id, nudges=True), 7, 500)
    np.testing.assert_array_equal(a_obs, b_obs)
    np.testing.assert_array_equal(a_rew, b_rew)
    c_obs, _ = _rollout(gym.make(env_id, nudges=True), 8, 50)
    assert not np.array_equal(a_obs[:51], c_obs[:51])


@pytest.mark.parametrize("env_id", IDS)
def test_pickled_env_continues_identically(env_id):
    env = gym.make(env_id)
    env.reset(seed=3)
    for _ in range(20):
        env.step(env.action_space.sample())
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(30):
        action = env.action_space.sample()
        a = env.step(action)
        b = clone.step(action)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("autoreset", ["NextStep", "SameStep"])
def test_single_env_equals_subenv_zero_across_resets(env_id, autoreset):
    horizon, steps = 40, 130
    single = gym.make(env_id, max_episode_steps=horizon)
    vec = gym.make_vec(
        env_id,
        num_envs=1,
        vectorization_mode="vector_entry_point",
        max_episode_steps=horizon,
        autoreset_mode=autoreset,
    )
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, 1)).astype(np.float32)
    s_obs, _ = single.reset(seed=11)
    v_obs, _ = vec.reset(seed=11)
    np.testing.assert_array_equal(s_obs, v_obs[0])
    pending = False
    for k in range(steps):
        v_obs, v_rew, v_term, v_trunc, v_info = vec.step(actions[k][None])
        if pending:  # NEXT_STEP: this step only resets sub-env 0
            s_obs, _ = single.reset()
            np.testing.assert_array_equal(s_obs, v_obs[0])
            assert v_rew[0] == 0.0
            pending = False
            continue
        s_obs, s_rew, s_term, s_trunc, _ = single.step(actions[k])
        assert (s_rew, s_term, s_trunc) == (v_rew[0], v_term[0], v_trunc[0])
        if s_term or s_trunc:
            if autoreset == "SameStep":
                np.testing.assert_array_equal(s_obs, v_info["final_obs"][0])
                s_obs, _ = single.reset()
            else:
                pending = True
        np.testing.assert_array_equal(s_obs, v_obs[0])


@pytest.mark.parametrize("env_id", IDS)
def test_subenv_b_replays_single_env_seeded_seed_plus_b(env_id):
    vec = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    v_obs, _ = vec.reset(seed=5)
    single = gym.make(env_id)
    s_obs, _ = single.reset(seed=7)
    np.testing.assert_array_equal(s_obs, v_obs[2])
    for _ in range(20):
        v_obs, v_rew, *_ = vec.step(np.full((3, 1), 0.2, np.float32))
        s_obs, s_rew, *_ = single.step(np.array([0.2], np.float32))
    np.testing.assert_array_equal(s_obs, v_obs[2])
    assert s_rew == v_rew[2]


@pytest.mark.parametrize("env_id", IDS)
def test_bad_actions(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan], np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, np.float32))
    vec = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((3, 1), np.float32))


@pytest.mark.parametrize("env_id", IDS)
def test_out_of_range_actions_are_clipped(env_id):
    outs = []
    for value in (1.0, 7.5):
        env = gym.make(env_id)
        env.reset(seed=2)
        outs.append(env.step(np.array([value], np.float32)))
    np.testing.assert_array_equal(outs[0][0], outs[1][0])
    assert outs[1][4]["gamma"] == env.unwrapped.gamma_max


@pytest.mark.parametrize("env_id", WALKER_IDS)
@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"gamm_max": 3.0}, TypeError, "gamm_max"),
        ({"gamma_max": -1.0}, ValueError, "gamma_max"),
        ({"control_dt": 0.0123, "physics_dt": 0.005}, ValueError, "multiple"),
        ({"design": "nope"}, ValueError, "design"),
        ({"init": "x"}, ValueError, "init"),
        ({"task": "fly"}, ValueError, "task"),
        ({"nudges": 1}, ValueError, "nudges"),
        ({"vibration": "x"}, TypeError, "GammaMap"),
    ],
)
def test_bad_kwargs(env_id, kwargs, error, match):
    with pytest.raises(error, match=match):
        gym.make(env_id, **kwargs)


def test_task_of_the_other_scene_is_rejected():
    with pytest.raises(ValueError, match="task"):
        gym.make("CiliaWalker1D-v0", task="modes")
    with pytest.raises(ValueError, match="task"):
        gym.make("CiliaWalker2D-v0", task=cilia_envs.envs.tasks.ShuttleTask())


@pytest.mark.parametrize(("env_id", "shape"), [(IDS[0], (200, 600, 3)), (IDS[1], (400, 400, 3))])
def test_render_shapes(env_id, shape):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.array([0.5], np.float32))
    frame = env.render()
    assert frame.shape == shape
    assert frame.dtype == np.uint8
    assert frame.std() > 0
    vec = gym.make_vec(
        env_id, num_envs=2, vectorization_mode="vector_entry_point", render_mode="rgb_array"
    )
    vec.reset(seed=0)
    frames = vec.render()
    assert len(frames) == 2
    assert frames[0].shape == shape


@pytest.mark.parametrize("env_id", IDS)
def test_info_types_and_time(env_id):
    env = gym.make(env_id)
    _, info = env.reset(seed=0)
    for _ in range(3):
        _, reward, terminated, _truncated, info = env.step(np.array([0.0], np.float32))
    assert isinstance(reward, float)
    assert isinstance(terminated, bool)
    assert isinstance(info["gamma"], float)
    assert info["gamma"] == pytest.approx(3.0)
    if env_id in cilia_envs.SWARM_ENV_IDS:  # one plate, many walkers: their spinning fraction
        assert isinstance(info["spin_fraction"], float)
        assert 0.0 <= info["spin_fraction"] <= 1.0
    else:
        assert isinstance(info["mode"], int)
        assert isinstance(info["wall_contact"], bool)
    assert info["time"] == pytest.approx(3 * env.unwrapped.control_dt)
    registered = {"CiliaWalker2D-v0": 6000, "CiliaSwarm-v0": 2000}
    assert gym.spec(env_id).max_episode_steps == registered.get(env_id, 1000)


@pytest.mark.parametrize("env_id", WALKER_IDS)
def test_divergence_terminates_with_flag(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    core = env.unwrapped.core
    core.state.y[0, 1 if core.dim == 1 else 3] = 1e9  # a blown-up speed
    obs, _, terminated, truncated, info = env.step(np.array([0.0], np.float32))
    assert terminated
    assert not truncated
    assert info["diverged"]
    assert np.all(np.isfinite(obs))


def test_no_task_gives_zero_reward_and_no_task_inputs():
    env = gym.make("CiliaWalker2D-v0", task="none")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (7,)
    rewards = [env.step(np.array([1.0], np.float32))[1] for _ in range(5)]
    assert rewards == [0.0] * 5


def test_modes_observed_from_the_classifier():
    env = gym.make("CiliaWalker2D-v0", init="vortex", task="none")
    env.reset(seed=0)
    modes = [env.step(np.array([-1 / 3], np.float32))[4]["mode"] for _ in range(30)]
    assert modes[-1] == Mode.ROTATION_CCW
    env = gym.make("CiliaWalker2D-v0", init="aligned", task="none")
    env.reset(seed=0)
    modes = [env.step(np.array([-1 / 3], np.float32))[4]["mode"] for _ in range(30)]
    assert modes[-1] == Mode.TRANSLATION
    env = gym.make("CiliaWalker1D-v0", task="none")
    env.reset(seed=0)
    assert env.step(np.array([-1.0], np.float32))[4]["mode"] == Mode.STATIC


def test_trapped_at_the_wall_in_the_trapped_regime():
    env = gym.make("CiliaWalker1D-v0", init="aligned", task="none")
    env.reset(seed=0)
    gamma = 1.5
    for _ in range(600):
        info = env.step(np.array([2 * gamma / 6.0 - 1], np.float32))[4]
    assert info["mode"] == Mode.TRAPPED


def test_update_modes_replays_classify_2d_on_the_whole_series():
    rng = np.random.default_rng(4)
    t = np.arange(400)
    speed = np.abs(np.sin(t / 30.0) + 0.3 * rng.normal(size=t.size))
    omega = np.cos(t / 17.0) + 0.3 * rng.normal(size=t.size)
    expected = classify_2d(speed, omega, 1.0, 1.0, enter=MODE_ENTER, leave=MODE_LEAVE)
    modes = np.full(1, Mode.STATIC, np.int8)
    got = []
    for s, w in zip(speed, omega, strict=True):
        modes = update_modes(modes, np.array([s]), np.array([w]))
        got.append(modes[0])
    np.testing.assert_array_equal(got, expected)
    assert len(set(got)) >= 3


def test_shuttle_flips_the_target_on_arrival():
    env = gym.make("CiliaWalker1D-v0", init="aligned")
    _, info = env.reset(seed=1)
    targets, rewards = [info["target_end"]], []
    for _ in range(400):
        _, reward, _, _, info = env.step(np.array([-1 / 6], np.float32))  # Gamma = 2.5
        targets.append(info["target_end"])
        rewards.append(reward)
    assert len(set(targets)) == 2
    assert max(rewards) > 1.0  # an arrival bonus was paid


def test_mode_switch_task_changes_command_after_hold_and_charges_costs():
    task = ModeSwitchTask(hold_min_s=1.0, hold_max_s=1.0)
    env = gym.make("CiliaWalker2D-v0", task=task, gamma_cost=0.5)
    _, info = env.reset(seed=0)
    first = previous = info["commanded_mode"]
    for _ in range(10):
        obs, reward, _, _, info = env.step(np.array([1.0], np.float32))  # Gamma = gamma_max
        assert reward == pytest.approx(float(info["mode"] == previous) - 0.5)
        previous = info["commanded_mode"]
    assert previous != first
    assert obs[7:10].sum() == 1.0  # the one-hot command


def test_per_subenv_vibration_maps():
    maps = [VibrationMap.isotropic(), VibrationMap(noise=0.3, inertia=1.0)]
    vec = gym.make_vec(
        "CiliaWalker2D-v0", num_envs=2, vectorization_mode="vector_entry_point", vibration=maps
    )
    vec.reset(seed=0)
    vec.step(np.zeros((2, 1), np.float32))
    np.testing.assert_array_equal(vec.unwrapped.core.solid.inertia, [4.0, 1.0])
    with pytest.raises(ValueError, match="time_unit_s"):
        gym.make_vec(
            "CiliaWalker2D-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            vibration=[VibrationMap(), VibrationMap(speed_cm_s=2.0)],
        )


def test_partial_reset_with_mask_in_disabled_mode():
    vec = gym.make_vec(
        "CiliaWalker1D-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        autoreset_mode="Disabled",
    )
    vec.reset(seed=0)
    for _ in range(5):
        obs, *_ = vec.step(np.ones((2, 1), np.float32))
    obs2, info = vec.reset(options={"reset_mask": np.array([True, False])})
    assert info["time"][0] == 0.0
    assert info["time"][1] == pytest.approx(0.5)
    np.testing.assert_array_equal(obs2[1], obs[1])


def test_2d_default_map_is_the_erratic_preset_for_isotropic_designs():
    def preset(**kwargs):
        return gym.make("CiliaWalker2D-v0", **kwargs).unwrapped.core.maps[0]

    assert preset() == VibrationMap.isotropic_erratic()
    assert preset(design="square10") == VibrationMap.isotropic_erratic(spacing_cm=0.3)
    assert preset(design="bidirectional5") == VibrationMap.bidirectional()
    assert preset(vibration=VibrationMap.isotropic()) == VibrationMap.isotropic()
    assert gym.make("CiliaWalker1D-v0").unwrapped.core.maps[0] == VibrationMap.bidirectional()


def test_reset_refuses_options_it_does_not_know():
    env = gym.make("CiliaWalker2D-v0")
    with pytest.raises(ValueError, match=r"unknown option\(s\) \['mask'\]; known: none"):
        env.reset(seed=0, options={"mask": [True]})
    env.reset(seed=0, options={})  # empty is fine
    vec = gym.make_vec("CiliaWalker1D-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match=r"known: \['reset_mask'\]"):
        vec.reset(seed=0, options={"reset_maks": [True, False]})
