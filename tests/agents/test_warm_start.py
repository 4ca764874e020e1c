"""agents/warm_start.py: demonstrations as the trained policy sees them, and the clone's fit."""

import numpy as np
import pytest

from agents import train
from agents.run_spec import HYPERPARAMS_DIR, load_hyperparams
from agents.warm_start import TEACHERS, Demonstrations, clone, collect
from agents.wrappers import ActionRepeat

ENV = "CiliaWalker1D-v0"  # 1000 registered steps: a whole episode takes a second
GAMMAS = np.array([0.2, -0.6], dtype=np.float32)


def constant_teacher(venv):
    """Sub-env 0 at action 0.2, sub-env 1 at -0.6, every interval."""
    return lambda obs, info: np.repeat(GAMMAS[:, None], 1, axis=1)[: len(obs)]


def test_collected_inputs_are_what_action_repeat_shows_the_policy():
    from cilia_envs.envs.sb3 import make_sb3_vec_env

    demos = collect(
        ENV, constant_teacher, n_envs=2, repeat=5, observe_mode=True, gamma=0.9, seed=11
    )
    assert demos.observations.shape[0] == demos.actions.shape[0] == 2 * 1000 // 5
    wrapped = ActionRepeat(make_sb3_vec_env(ENV, 2, 11, monitor=False), 5, observe_mode=True)
    seen = [wrapped.reset()]
    for _ in range(1000 // 5 - 1):
        wrapped.step_async(GAMMAS[:, None])
        seen.append(wrapped.step_wait()[0])
    np.testing.assert_allclose(demos.observations, np.concatenate(seen), atol=1e-6)
    np.testing.assert_array_equal(demos.actions[:, 0], np.tile(GAMMAS, 1000 // 5))


def test_returns_are_the_discounted_decision_rewards_of_an_independent_run():
    import gymnasium as gym

    demos = collect(ENV, constant_teacher, n_envs=2, repeat=10, gamma=0.5, seed=3)
    venv = gym.make_vec(ENV, num_envs=2, vectorization_mode="vector_entry_point")
    venv.reset(seed=3)
    rewards = np.array(
        [sum(venv.step(GAMMAS[:, None])[1] for _ in range(10)) for _ in range(1000 // 10)]
    )
    expected_first = sum(0.5**k * rewards[k] for k in range(len(rewards)))
    np.testing.assert_allclose(demos.returns.reshape(-1, 2)[0], expected_first, rtol=1e-5)
    assert demos.mean_reward_per_step == pytest.approx(rewards.sum() / 2000)


def _ppo(obs_dim: int, log_std_init: float = -1.0):
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    class Box(gym.Env):
        observation_space = gym.spaces.Box(-1, 1, (obs_dim,), np.float32)
        action_space = gym.spaces.Box(-1, 1, (1,), np.float32)

    return PPO(
        "MlpPolicy",
        DummyVecEnv([Box]),
        policy_kwargs={"log_std_init": log_std_init},
        seed=0,
        device="cpu",
    )


def test_clone_fits_a_teacher_it_can_represent():
    rng = np.random.default_rng(0)
    obs = rng.uniform(-1, 1, (16000, 3)).astype(np.float32)
    actions = np.where(obs[:, :1] > 0, 0.8, -0.5).astype(np.float32)  # a step, as the rules
    demos = Demonstrations(obs, actions, obs[:, 1] * 10.0, 0.0)
    model = _ppo(3)
    losses = clone(model, demos, epochs=20)
    assert losses["actor_mse"] < 0.02
    assert losses["critic_mse_normalized"] < 0.05
    test = rng.uniform(-1, 1, (500, 3)).astype(np.float32)
    test = test[np.abs(test[:, 0]) > 0.1]  # away from the step
    predicted = model.predict(test, deterministic=True)[0][:, 0]
    np.testing.assert_allclose(predicted, np.where(test[:, 0] > 0, 0.8, -0.5), atol=0.15)
    assert float(model.policy.log_std[0]) == pytest.approx(-1.0)  # left alone by default
    clone(model, demos, epochs=1, log_std=-3.0)
    assert float(model.policy.log_std[0]) == pytest.approx(-3.0)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="gamma"):
        collect(ENV, constant_teacher, gamma=1.0)
    with pytest.raises(ValueError, match="n_envs"):
        collect(ENV, constant_teacher, n_envs=0)
    demos = Demonstrations(np.zeros((2, 3), np.float32), np.zeros((2, 1), np.float32), *[0] * 2)
    with pytest.raises(ValueError, match="epochs"):
        clone(_ppo(3), demos, epochs=0)


def test_train_rejects_an_unknown_teacher_and_sac():
    assert set(TEACHERS) == {"shake-while-wrong", "trap-at-target", "shake-while-off-band"}
    spec = load_hyperparams("ppo", "CiliaWalker2D-v0", HYPERPARAMS_DIR / "ppo_warm.yml")
    with pytest.raises(ValueError, match="warm_start must be one of"):
        train.warm_start_model(None, spec, "copy-the-oracle", 0)
    sac = load_hyperparams("sac", "CiliaWalker2D-v0")
    with pytest.raises(ValueError, match="needs --algo ppo"):
        train.warm_start_model(None, sac, "shake-while-wrong", 0)


def test_the_plate_teacher_acts_on_what_its_clone_observes():
    # shake-while-off-band reads info["in_band"], the band test against the command of the
    # interval just run; the clone sees the observation, whose entries 0 (fraction spinning)
    # and 11 (command) give the same test except where the command has just changed
    demos = collect(
        "CiliaSwarm-v0", TEACHERS["shake-while-off-band"](), env_kwargs={"n_walkers": 4}, n_envs=1
    )
    obs = demos.observations
    off = np.abs(obs[:, 0] - obs[:, 11]) > 0.1 + 1e-9
    expected = np.where(off, 1.0, 2 * 1.5 / 6.0 - 1.0)  # Gamma 6 off the band, 1.5 in it
    same_command = obs[1:, 11] == obs[:-1, 11]
    assert same_command.mean() > 0.99
    np.testing.assert_allclose(demos.actions[1:, 0][same_command], expected[1:][same_command])
    assert 0.05 < off.mean() < 0.95  # both branches are exercised
