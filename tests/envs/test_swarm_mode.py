"""swarm_v0's "mode" task: credit only driven motion, observe what the reward reads (issue 26).

The credit rule is :func:`cilia_envs.envs.task_rules.credited_mode`'s (a walker's mode counts only
over an interval its plate drove); the mode block (``observe_mode=True``) holds, per agent, the
walker's classified mode class and its clock, its last applied action, the 1 s / 5 s averages
of its speed and rotation, and the arena's credited fraction the reward pays.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cilia_envs import swarm_v0
from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.mode_observation import AVERAGE_TAUS_S, CLOCK_CAP_S
from cilia_envs.envs.swarm_config import SwarmConfig
from cilia_envs.envs.swarm_core import SwarmCore
from cilia_envs.envs.swarm_task import MODE_CLASSES, mode_class_of

SMALL = {"n_walkers": 3, "arena_radius_cm": 8.0}
#: action of Gamma = 1.5 (the paper's Fig 6) with the default gamma_max = 6; -1: Gamma = 0
PAPER = np.array([2 * 1.5 / 6.0 - 1.0], dtype=np.float32)
PARKED = np.array([-1.0], dtype=np.float32)
SPINNING = (Mode.ROTATION_CW, Mode.ROTATION_CCW)


def _block(env, obs):
    """``agent -> (classes, clock, action, averages, fraction)`` of the mode block."""
    core = env.core
    start, A = core._mode_start, core.n_actions
    out = {}
    for agent in env.possible_agents:
        o = obs[agent][start : start + core.n_mode_obs].astype(np.float64)
        out[agent] = (o[:3], o[3], o[4 : 4 + A], o[4 + A : 8 + A], o[8 + A])
    return out


def test_parked_walkers_keep_their_labels_and_earn_nothing():
    env = swarm_v0.parallel_env(**SMALL, init="vortex", gamma_cost=0.0)
    env.reset(seed=0, options={"target_mode": "rotation"})
    for _ in range(20):
        obs, rewards, _, _, infos = env.step(dict.fromkeys(env.agents, PAPER))
    assert all(info["mode"] in SPINNING and info["driven"] for info in infos.values())
    assert set(rewards.values()) == {1.0}
    assert env.core.target_fraction[0] == 1.0
    # walker_0 parks (Gamma 0 after spinning): it coasts, keeps its label, earns no credit
    acts = {"walker_0": PARKED, "walker_1": PAPER, "walker_2": PAPER}
    obs, rewards, _, _, infos = env.step(acts)
    assert infos["walker_0"]["mode"] in SPINNING  # the Schmitt trigger keeps the label
    assert not infos["walker_0"]["driven"]
    assert infos["walker_1"]["driven"]
    assert list(rewards.values()) == [2 / 3] * 3  # hits / W, exactly
    np.testing.assert_array_equal(env.core.in_target()[0], [False, True, True])
    block = _block(env, obs)
    assert block["walker_0"][0].tolist() == [0.0, 0.0, 1.0]  # observed: the label (rotation)
    assert block["walker_0"][2].tolist() == [0.0]  # ... and the Gamma that parked it
    assert block["walker_2"][4] == pytest.approx(2.0 / 3.0)  # the fraction the reward pays
    # every walker parked: labels kept, nothing credited, nothing paid (no Gamma, no cost)
    for _ in range(3):
        obs, rewards, _, _, infos = env.step(dict.fromkeys(env.agents, PARKED))
    assert all(info["mode"] in SPINNING for info in infos.values())
    assert not any(info["driven"] for info in infos.values())
    assert set(rewards.values()) == {0.0}
    assert env.core.target_fraction[0] == 0.0
    assert not env.core.in_target().any()
    assert all(b[4] == 0.0 for b in _block(env, obs).values())


def test_the_shared_plate_parks_every_walker_at_once():
    env = swarm_v0.parallel_env(**SMALL, init="vortex", gamma_cost=0.0, shared_plate=True)
    env.reset(seed=0, options={"target_mode": "rotation"})
    for _ in range(10):
        env.step(dict.fromkeys(env.agents, PAPER))
    # mean Gamma (0 + 0 + 3) / 3 = 1: the map's onset, no drive
    acts = {"walker_0": PARKED, "walker_1": PARKED, "walker_2": np.array([0.0], np.float32)}
    _, rewards, _, _, infos = env.step(acts)
    assert all(info["gamma"] == pytest.approx(1.0) for info in infos.values())
    assert not any(info["driven"] for info in infos.values())
    assert set(rewards.values()) == {0.0}


def test_the_mode_block_is_what_the_reward_reads():
    env = swarm_v0.parallel_env(**SMALL, nudges=True, gamma_cost=0.0, nudge_cost=0.0)
    obs, _ = env.reset(seed=4, options={"target_mode": "translation"})
    n_obs = env.observation_space("walker_0").shape[0]
    assert n_obs == 8 + 4 * 2 + (3 + 1 + 4 + 4 + 1) + 2  # one-hot of the task stays last
    core, dt = env.core, env.config.control_dt
    alphas = [1.0 - math.exp(-dt / tau) for tau in AVERAGE_TAUS_S]
    W = 3
    averages = np.zeros((W, 4))
    held, last_class = np.zeros(W), np.zeros(W, dtype=int)
    seen = set()
    rng = np.random.default_rng(0)
    for _ in range(40):
        acts = {a: rng.uniform(-1.3, 1.3, 4).astype(np.float32) for a in env.agents}
        obs, rewards, _, _, infos = env.step(acts)
        velocity = core.velocity[0]
        for i, agent in enumerate(env.possible_agents):
            cls = {Mode.TRANSLATION: 1, Mode.ROTATION_CW: 2, Mode.ROTATION_CCW: 2}.get(
                infos[agent]["mode"], 0
            )
            held[i] = held[i] + dt if cls == last_class[i] else dt
            last_class[i] = cls
            seen.add(cls)
            speed, omega = math.hypot(*velocity[i, :2]), velocity[i, 2]
            for j, x in enumerate((speed, speed, omega, omega)):
                averages[i, j] += alphas[j % 2] * (x - averages[i, j])
            classes, clock, action, avg, fraction = _block(env, obs)[agent]
            assert classes.tolist() == np.eye(3)[cls].tolist()
            assert clock == pytest.approx(min(held[i], CLOCK_CAP_S) / CLOCK_CAP_S, rel=1e-6)
            applied = [infos[agent]["gamma"] / 6.0, *np.clip(acts[agent][1:], -1, 1)]
            np.testing.assert_allclose(action, applied, rtol=1e-6, atol=1e-7)
            np.testing.assert_allclose(avg, averages[i], rtol=1e-5, atol=1e-6)
            assert fraction == pytest.approx(rewards[agent], abs=1e-7)  # no costs: reward
            np.testing.assert_array_equal(obs[agent][-2:], [1.0, 0.0])  # translation
        assert env.observation_space("walker_0").contains(obs["walker_0"])
    assert len(seen) >= 2  # the classifier had something to do


def test_the_mode_block_changes_nothing_else():
    """The old observation is the new one without the block; the dynamics are the same."""
    new = swarm_v0.parallel_env(**SMALL, k_neighbors=2)
    old = swarm_v0.parallel_env(**SMALL, k_neighbors=2, observe_mode=False)
    assert old.observation_space("walker_0").shape == (8 + 8 + 2,)
    assert new.core.n_mode_obs == 10
    obs_n, _ = new.reset(seed=2)
    obs_o, _ = old.reset(seed=2)
    rng = np.random.default_rng(1)
    for step in range(25):
        for a in new.possible_agents:
            np.testing.assert_array_equal(obs_n[a][:16], obs_o[a][:16])
            np.testing.assert_array_equal(obs_n[a][-2:], obs_o[a][-2:])
            if step == 0:  # after a reset: class 0 ("other"), nothing held, nothing averaged
                assert obs_n[a][16:26].tolist() == [1.0] + [0.0] * 9
        acts = {a: rng.uniform(-1, 1, 1).astype(np.float32) for a in new.agents}
        obs_n, rew_n, *_, inf_n = new.step(acts)
        obs_o, rew_o, *_, inf_o = old.step(acts)
        assert (rew_n, inf_n) == (rew_o, inf_o)
        np.testing.assert_array_equal(new.state(), old.state())  # state() is unchanged
    obs_n, _ = new.reset(seed=3)  # a reset clears the block
    assert obs_n["walker_0"][16:26].tolist() == [1.0] + [0.0] * 9


def test_the_block_is_only_for_the_mode_task():
    passive = swarm_v0.parallel_env(**SMALL, task="none")
    assert passive.core.mode_observer is None
    assert passive.observation_space("walker_0").shape == (8 + 8,)
    # CiliaSwarm-v0's swarm core: passive, one plate, no neighbours (its observation is its own)
    plate = SwarmCore(
        SwarmConfig(n_walkers=4, task="none", shared_plate=True, k_neighbors=0, gamma_cost=0.0), 2
    )
    assert plate.mode_observer is None
    assert plate.observe().shape == (2, 4, 8)


def test_mode_classes_follow_the_target_modes():
    assert MODE_CLASSES == ("other", "translation", "rotation")
    modes = np.array([Mode.STATIC, Mode.TRANSLATION, Mode.ROTATION_CW, Mode.ROTATION_CCW, 4])
    np.testing.assert_array_equal(mode_class_of(modes), [0, 1, 2, 2, 0])
