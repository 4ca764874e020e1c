"""Discrete Gamma levels and decisions of several intervals against the step-by-step env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import cilia_envs  # noqa: F401 (registers the envs)
from cilia_envs.envs.decisions import actions_of_levels, check_gamma_levels, checked_levels
from cilia_envs.envs.tasks import MotionSwitchTask
from tests.decision_cases import BAD_DECISION_ARGUMENTS
from tests.envs.test_walker_interval import commanded_indicator

LEVELS = (0.0, 1.1, 2.0, 3.0, 4.5, 6.0)


def level_action(i: int, gamma_max: float = 6.0) -> np.ndarray:
    """The Box action of level ``i``, as the module docstring defines it."""
    return np.array([2.0 * LEVELS[i] / gamma_max - 1.0])


@pytest.mark.parametrize(("k", "rule"), [(1, "mean"), (4, "mean"), (3, "sum")])
def test_a_decision_is_k_steps_of_the_step_by_step_env(k, rule):
    # commands change every 2-3 s: decisions that straddle a change are counted too
    kwargs = {"task": MotionSwitchTask(hold_min_s=2.0, hold_max_s=3.0), "init": "aligned"}
    fine = gym.make("CiliaWalker2D-v0", gamma_levels=LEVELS, **kwargs)
    coarse = gym.make(
        "CiliaWalker2D-v0", gamma_levels=LEVELS, decision_steps=k, decision_reward=rule, **kwargs
    )
    obs_f, info_f = fine.reset(seed=7)
    obs_c, info_c = coarse.reset(seed=7)
    np.testing.assert_array_equal(obs_f, obs_c)
    rng = np.random.default_rng(0)
    met_seen = set()
    for _ in range(30):
        level = int(rng.integers(len(LEVELS)))
        rewards, met = [], 0
        for _ in range(k):
            previous = info_f
            obs_f, reward, *_, info_f = fine.step(level)
            rewards.append(reward)
            met += commanded_indicator(info_f["mode"], previous, info_f["driven"]) > 0
        obs_c, reward_c, terminated, truncated, info_c = coarse.step(level)
        np.testing.assert_array_equal(obs_c, obs_f)  # bit for bit
        expected = np.sum(rewards) if rule == "sum" else np.sum(rewards) / k
        assert reward_c == pytest.approx(expected, rel=1e-12, abs=1e-15)
        assert not terminated
        assert not truncated
        if k > 1:
            assert info_c.pop("met_intervals") == met
            met_seen.add(met)
        assert info_c == info_f
    if k > 1:
        assert len(met_seen) >= 2  # both met and missed intervals were counted


def test_vector_decisions_replay_the_single_env_across_next_step_autoresets():
    k, n, limit = 5, 3, 4
    vec = gym.make_vec(
        "CiliaWalker2D-v0",
        num_envs=n,
        vectorization_mode="vector_entry_point",
        max_episode_steps=limit,
        gamma_levels=LEVELS,
        decision_steps=k,
    )
    singles = [
        gym.make("CiliaWalker2D-v0", gamma_levels=LEVELS, decision_steps=k, max_episode_steps=limit)
        for _ in range(n)
    ]
    obs, _ = vec.reset(seed=11)
    for b, env in enumerate(singles):
        np.testing.assert_array_equal(obs[b], env.reset(seed=11 + b)[0])
    rng = np.random.default_rng(1)
    done = np.zeros(n, dtype=bool)
    truncations = 0
    for _ in range(2 * limit + 2):
        levels = rng.integers(len(LEVELS), size=n)
        obs, reward, terminated, truncated, _ = vec.step(levels)
        for b, env in enumerate(singles):
            if done[b]:  # next-step autoreset: this step reset sub-env b (no seed: continues)
                np.testing.assert_array_equal(obs[b], env.reset()[0])
                assert reward[b] == 0.0
                continue
            o, r, term, trunc, _ = env.step(int(levels[b]))
            np.testing.assert_array_equal(obs[b], o)
            assert reward[b] == r
            assert (terminated[b], truncated[b]) == (term, trunc)
        done = terminated | truncated
        truncations += int(truncated.sum())
    assert truncations == 2 * n  # max_episode_steps counts decisions: two episodes each


def test_a_level_is_the_box_action_of_its_gamma():
    levels = gym.make("CiliaWalker2D-v0", gamma_levels=LEVELS)
    box = gym.make("CiliaWalker2D-v0")
    assert levels.action_space == gym.spaces.Discrete(len(LEVELS))
    levels.reset(seed=3)
    box.reset(seed=3)
    for i in [5, 5, 0, 1, 3, 4, 2, 5, 0]:
        o1, r1, *_, info1 = levels.step(i)
        o2, r2, *_, info2 = box.step(level_action(i))
        np.testing.assert_array_equal(o1, o2)
        assert (r1, info1) == (r2, info2)
        assert info1["gamma"] == pytest.approx(LEVELS[i], abs=1e-12)
    np.testing.assert_allclose(
        actions_of_levels(np.arange(6), np.array(LEVELS), 6.0)[:, 0],
        [level_action(i)[0] for i in range(6)],
    )


def test_the_checkers_accept_the_discrete_decision_env():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("CiliaWalker2D-v0", gamma_levels=LEVELS, decision_steps=10)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    sb3_checker.check_env(env, warn=True)


def test_the_sb3_adapter_takes_level_indices():
    pytest.importorskip("stable_baselines3")
    from cilia_envs.envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env(
        "CiliaWalker2D-v0", num_envs=2, seed=0, gamma_levels=LEVELS, decision_steps=10
    )
    assert venv.action_space == gym.spaces.Discrete(len(LEVELS))
    venv.reset()
    venv.step_async(np.array([5, 1]))
    obs, _reward, _dones, infos = venv.step_wait()
    assert obs.shape == (2, venv.observation_space.shape[0])
    assert [info["gamma"] for info in infos] == pytest.approx([6.0, 1.1])
    assert all("met_intervals" in info for info in infos)


@pytest.mark.parametrize(("kwargs", "match"), BAD_DECISION_ARGUMENTS)
def test_bad_decision_arguments_say_what_is_allowed(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("CiliaWalker2D-v0", **kwargs)


@pytest.mark.parametrize("bad", [6, -1, 2.5, np.nan, "1", [1]])
def test_a_bad_level_index_is_refused(bad):
    env = gym.make("CiliaWalker2D-v0", gamma_levels=LEVELS)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="level indices"):
        env.step(bad)


def test_level_helpers():
    assert check_gamma_levels([0, 6], 6.0, False) == (0.0, 6.0)
    assert check_gamma_levels(None, 6.0, True) is None
    np.testing.assert_array_equal(checked_levels(np.array([2.0, 0.0]), (2,), 3), [2, 0])
    cfg = gym.make("CiliaWalker2D-v0", gamma_levels=[0, 3]).unwrapped.config
    assert cfg.gamma_levels == (0.0, 3.0)  # a list becomes a tuple (hashable, fingerprinted)
