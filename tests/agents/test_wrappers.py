import numpy as np
import pytest
from stable_baselines3.common.vec_env import VecEnv

from agents.wrappers import ActionRepeat


class CountingVecEnv(VecEnv):
    """Rewards 1, 2, 3... per step; sub-env 0's episode ends after ``ends_at`` steps."""

    def __init__(self, ends_at: int = 100) -> None:
        import gymnasium as gym

        space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        super().__init__(2, space, space)
        self.t, self.ends_at, self.actions = 0, ends_at, []

    def reset(self):
        return np.zeros((2, 1), np.float32)

    def step_async(self, actions):
        self.actions.append(np.array(actions))

    def step_wait(self):
        self.t += 1
        dones = np.array([self.t == self.ends_at, False])
        obs = np.full((2, 1), self.t, np.float32)
        return obs, np.full(2, float(self.t), np.float32), dones, [{}, {}]

    def close(self): ...
    def get_attr(self, name, indices=None):
        return [None, None]

    def set_attr(self, name, value, indices=None): ...
    def env_method(self, name, *args, indices=None, **kwargs): ...
    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False, False]


def test_action_repeat_holds_the_action_and_sums_the_rewards():
    inner = CountingVecEnv()
    env = ActionRepeat(inner, repeat=3)
    env.step_async(np.array([[0.5], [-0.5]]))
    obs, reward, dones, _ = env.step_wait()
    assert len(inner.actions) == 3
    assert all(np.array_equal(a, [[0.5], [-0.5]]) for a in inner.actions)
    np.testing.assert_array_equal(reward, [1 + 2 + 3, 1 + 2 + 3])
    np.testing.assert_array_equal(obs[:, 0], [3, 3])
    assert not dones.any()


def test_a_decision_ends_with_the_episode():
    inner = CountingVecEnv(ends_at=2)
    env = ActionRepeat(inner, repeat=5)
    env.step_async(np.zeros((2, 1)))
    _, reward, dones, _ = env.step_wait()
    assert inner.t == 2  # no step of the next episode is added to this one
    np.testing.assert_array_equal(reward, [3, 3])
    np.testing.assert_array_equal(dones, [True, False])


def test_observe_action_appends_the_held_action_and_zeros_after_an_episode_ends():
    inner = CountingVecEnv(ends_at=4)
    env = ActionRepeat(inner, repeat=2, observe_action=True)
    assert env.observation_space.shape == (2,)
    np.testing.assert_array_equal(env.reset()[:, 1], [0.0, 0.0])
    env.step_async(np.array([[0.5], [3.0]]))
    obs, _, dones, _ = env.step_wait()
    np.testing.assert_array_equal(obs[:, 1], [0.5, 1.0])  # clipped to the action space
    env.step_async(np.array([[-0.25], [0.25]]))
    obs, _, dones, _ = env.step_wait()
    np.testing.assert_array_equal(dones, [True, False])
    np.testing.assert_array_equal(obs[:, 1], [0.0, 0.25])  # sub-env 0 starts a new episode


def test_observe_mode_appends_the_last_intervals_motion_and_rest_after_a_reset():
    from cilia_envs.analysis.modes import Mode

    class ModeVecEnv(CountingVecEnv):
        def step_wait(self):
            obs, reward, dones, _ = super().step_wait()
            modes = [Mode.TRANSLATION, Mode.ROTATION_CW] if self.t % 2 else [Mode.STATIC] * 2
            infos = [{"mode": int(m)} for m in modes]
            if dones[0]:
                infos[0]["terminal_observation"] = obs[0].copy()
            return obs, reward, dones, infos

    env = ActionRepeat(ModeVecEnv(ends_at=3), repeat=1, observe_action=True, observe_mode=True)
    assert env.observation_space.shape == (5,)  # obs, action, three motions
    np.testing.assert_array_equal(env.reset()[:, 2:], [[1, 0, 0], [1, 0, 0]])
    env.step_async(np.zeros((2, 1)))
    obs, _, _, _ = env.step_wait()  # t = 1: translate, spin
    np.testing.assert_array_equal(obs[:, 2:], [[0, 1, 0], [0, 0, 1]])
    env.step_async(np.zeros((2, 1)))
    env.step_wait()
    env.step_async(np.zeros((2, 1)))
    obs, _, dones, infos = env.step_wait()  # t = 3: sub-env 0 ends translating
    assert dones[0]
    np.testing.assert_array_equal(obs[0, 2:], [1, 0, 0])  # the new episode starts at rest
    np.testing.assert_array_equal(infos[0]["terminal_observation"][2:], [0, 1, 0])
    np.testing.assert_array_equal(obs[1, 2:], [0, 0, 1])


def test_a_repeat_that_is_not_a_whole_number_is_refused():
    with pytest.raises(ValueError, match="repeat"):
        ActionRepeat(CountingVecEnv(), repeat=2.5)
