"""swarm_v0's Discrete Gamma levels and decisions of several intervals (issue 26 section 3).

A decision of k intervals must be k steps of the step-by-step env, bit for bit; a level must
be the Box action of its Gamma; PettingZoo's API tests must pass with both; ``max_cycles``
counts decisions.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from gymnasium import spaces
from pettingzoo.test import api_test, parallel_api_test

from cilia_envs import swarm_v0
from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.swarm_config import SwarmConfig
from cilia_envs.envs.swarm_core import SwarmCore
from tests.decision_cases import BAD_DECISION_ARGUMENTS
from tests.envs.test_state import assert_same
from tests.envs.test_swarm_env import IGNORED_OPTION

SMALL = {"n_walkers": 3, "arena_radius_cm": 8.0}
#: the 2D recipe's levels (0: parked, 1.1: just above the map's onset)
LEVELS = (0.0, 1.1, 2.0, 3.0, 4.5, 6.0)


def credited_hit(info: dict, target: int) -> bool:
    """The walker was credited in the commanded mode (target 0 translation, 1 rotation)."""
    mode = info["mode"]
    in_mode = mode == Mode.TRANSLATION if target == 0 else mode in (2, 3)
    return bool(in_mode and info["driven"])


def _random_actions(env, rng):
    space = env.action_space("walker_0")
    if isinstance(space, spaces.Discrete):
        return {a: int(rng.integers(space.n)) for a in env.possible_agents}
    return {a: rng.uniform(-1.2, 1.2, space.shape).astype(np.float32) for a in env.possible_agents}


@pytest.mark.parametrize(
    ("kwargs", "k", "rule"),
    [
        ({"gamma_levels": LEVELS}, 4, "mean"),
        ({"gamma_levels": LEVELS, "shared_plate": True, "init": "vortex"}, 3, "sum"),
        ({"nudges": True, "init": "aligned"}, 3, "mean"),  # the Box action, with nudges
    ],
)
def test_a_decision_replays_k_steps_of_the_step_by_step_env_bit_for_bit(kwargs, k, rule):
    decisions = 12
    fine = swarm_v0.parallel_env(**SMALL, **kwargs, max_cycles=decisions * k)
    coarse = swarm_v0.parallel_env(
        **SMALL, **kwargs, decision_steps=k, decision_reward=rule, max_cycles=decisions
    )
    obs_f, infos_f = fine.reset(seed=5)
    obs_c, infos_c = coarse.reset(seed=5)
    for a in fine.possible_agents:
        np.testing.assert_array_equal(obs_c[a], obs_f[a])
        assert infos_c[a].pop("met_intervals") == 0
    target = int(fine.core.target[0])
    rng = np.random.default_rng(0)
    met_seen, undriven_hits = set(), 0
    for d in range(decisions):
        actions = _random_actions(fine, rng)
        totals = dict.fromkeys(fine.possible_agents, 0.0)
        met = dict.fromkeys(fine.possible_agents, 0)
        for _ in range(k):
            obs_f, rewards_f, terms_f, truncs_f, infos_f = fine.step(actions)
            for a in fine.possible_agents:
                totals[a] += rewards_f[a]  # float64, in interval order: the core's sum
                met[a] += credited_hit(infos_f[a], target)
                in_mode = infos_f[a]["mode"] in ((1,) if target == 0 else (2, 3))
                undriven_hits += in_mode and not infos_f[a]["driven"]
        obs_c, rewards_c, terms_c, truncs_c, infos_c = coarse.step(actions)
        for a in fine.possible_agents:
            assert obs_c[a].tobytes() == obs_f[a].tobytes(), f"obs of {a} at decision {d}"
            expected = totals[a] if rule == "sum" else totals[a] / k
            assert rewards_c[a] == expected, f"reward of {a} at decision {d}"  # bit for bit
            assert infos_c[a].pop("met_intervals") == met[a]
            assert infos_c[a] == infos_f[a]
            met_seen.add(met[a])
        assert terms_c == terms_f
        assert truncs_c == truncs_f  # max_cycles: decisions here, intervals there
        assert coarse.state().tobytes() == fine.state().tobytes()
    assert coarse.agents == fine.agents == []  # both truncated at the last decision
    assert infos_c["walker_0"]["time"] == pytest.approx(decisions * k * 0.1)
    np.testing.assert_array_equal(coarse.core.state.y, fine.core.state.y)
    assert len(met_seen) >= 2  # credited and missed intervals were both counted
    if "gamma_levels" in kwargs and not kwargs.get("shared_plate"):
        assert undriven_hits > 0  # parked walkers labelled in the commanded mode, not counted


def test_a_level_is_the_box_action_of_its_gamma_bit_for_bit():
    levels = swarm_v0.parallel_env(**SMALL, gamma_levels=LEVELS)
    box = swarm_v0.parallel_env(**SMALL)
    assert levels.action_space("walker_0") == spaces.Discrete(len(LEVELS))
    assert levels.action_space("walker_0") is levels.action_space("walker_2")
    levels.reset(seed=3)
    box.reset(seed=3)
    rng = np.random.default_rng(2)
    for _ in range(15):
        idx = rng.integers(len(LEVELS), size=3)
        acts = {a: int(i) for a, i in zip(levels.possible_agents, idx, strict=True)}
        o1, r1, _, _, i1 = levels.step(acts)
        o2, r2, _, _, i2 = box.step(
            {a: np.array([2.0 * LEVELS[i] / 6.0 - 1.0]) for a, i in acts.items()}
        )
        for a in levels.possible_agents:
            assert o1[a].tobytes() == o2[a].tobytes()
            assert (r1[a], i1[a]) == (r2[a], i2[a])
            assert i1[a]["gamma"] == pytest.approx(LEVELS[acts[a]], abs=1e-12)
            assert i1[a]["driven"] == (LEVELS[acts[a]] > 1.0)


def test_parallel_api_with_levels_and_decisions():
    env = swarm_v0.parallel_env(**SMALL, gamma_levels=LEVELS, decision_steps=3, max_cycles=15)
    with pytest.warns(UserWarning, match=IGNORED_OPTION):
        parallel_api_test(env, num_cycles=15)


def test_aec_api_with_levels_and_decisions():
    env = swarm_v0.env(**SMALL, gamma_levels=LEVELS, decision_steps=3, max_cycles=15)
    with pytest.warns(UserWarning, match=IGNORED_OPTION):
        api_test(env, num_cycles=15)


def test_max_cycles_counts_decisions():
    env = swarm_v0.parallel_env(**SMALL, gamma_levels=LEVELS, decision_steps=5, max_cycles=3)
    env.reset(seed=0)
    steps = 0
    while env.agents:
        _, _, terminations, truncations, infos = env.step(dict.fromkeys(env.agents, 3))
        steps += 1
    assert steps == 3
    assert all(truncations.values())
    assert not any(terminations.values())
    assert infos["walker_0"]["time"] == pytest.approx(1.5)  # 3 decisions of 5 intervals of 0.1 s
    env.reset(seed=1)  # the counter starts again
    _, _, _, truncations, _ = env.step(dict.fromkeys(env.agents, 3))
    assert not any(truncations.values())
    assert env.core.decisions[0] == 1
    assert env.core.steps[0] == 5


def test_a_diverged_arena_ends_its_decision_and_the_others_go_on():
    k = 3
    cfg = {**SMALL, "trail_length": 4}
    coarse = SwarmCore(SwarmConfig(**cfg, decision_steps=k), 2)
    fine = SwarmCore(SwarmConfig(**cfg), 2)
    for core in (coarse, fine):
        core.reset_arenas(np.arange(2), [np.random.default_rng(s) for s in (0, 1)], None)
        core.state.status[1] = 3  # walker 1 of arena 0 diverged (a code of the kernel's)
    actions = np.full((2, 3, 1), 0.5)
    reward = coarse.step(actions).copy()
    rewards = [fine.step(actions).copy() for _ in range(k)]
    np.testing.assert_array_equal(reward[0], rewards[0][0])  # one interval counted, of 1
    np.testing.assert_array_equal(reward[1], ((rewards[0][1] + rewards[1][1]) + rewards[2][1]) / k)
    np.testing.assert_array_equal(coarse.diverged, [True, False])
    np.testing.assert_array_equal(coarse.decisions, [1, 1])


@pytest.mark.parametrize(("kwargs", "match"), BAD_DECISION_ARGUMENTS)
def test_bad_decision_arguments_say_what_is_allowed(kwargs, match):
    with pytest.raises(ValueError, match=match):
        swarm_v0.parallel_env(**SMALL, **kwargs)


@pytest.mark.parametrize("bad", [6, -1, 2.5, np.nan, "1", [1]])
def test_a_bad_level_index_names_the_agent(bad):
    env = swarm_v0.parallel_env(**SMALL, gamma_levels=LEVELS)
    env.reset(seed=0)
    y = env.core.state.y.copy()
    with pytest.raises(ValueError, match=r"action of walker_1: .*level indices"):
        env.step({"walker_0": 1, "walker_1": bad, "walker_2": 2})
    np.testing.assert_array_equal(env.core.state.y, y)  # nothing advanced
    env.step({"walker_0": np.int64(1), "walker_1": np.array(2.0), "walker_2": 5})  # these pass


def test_the_aec_form_of_levels_refuses_an_index_out_of_range():
    env = swarm_v0.env(**SMALL, gamma_levels=LEVELS)
    env.reset(seed=0)
    with pytest.raises(AssertionError):
        env.step(len(LEVELS))


def test_a_decision_env_restores_from_a_state_bit_for_bit():
    def make():
        return swarm_v0.parallel_env(**SMALL, gamma_levels=LEVELS, decision_steps=4, max_cycles=5)

    def run(env, acts):
        out = []
        for a in acts:
            if not env.agents:
                out.append(pickle.loads(pickle.dumps(env.reset())))
            step = env.step(
                {agent: int(i) for agent, i in zip(env.possible_agents, a, strict=True)}
            )
            out.append(pickle.loads(pickle.dumps((step, env.state()))))
        return out

    actions = np.random.default_rng(4).integers(len(LEVELS), size=(9, 3))
    env = make()
    env.reset(seed=8)
    run(env, actions[:3])
    saved = env.get_state()
    original = run(env, actions[3:])
    fresh = make()
    fresh.set_state(pickle.loads(pickle.dumps(saved)))
    assert_same(run(fresh, actions[3:]), original)  # exact, arrays with their dtypes
