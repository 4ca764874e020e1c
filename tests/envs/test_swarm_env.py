import subprocess
import sys
import warnings

import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from pettingzoo.test import api_test, parallel_api_test, render_test

from cilia_envs import swarm_v0
from cilia_envs.analysis.modes import MODE_ENTER, MODE_LEAVE, Mode, classify_2d
from cilia_envs.envs.swarm_config import SwarmConfig
from cilia_envs.envs.swarm_core import SwarmCore
from cilia_envs.physics.vibration import VibrationMap
from cilia_envs.rendering import HumanViewer, draw_swarm, swarm_label
from tests.swarm_frames import drawn_by_hand, hud_only

SMALL = {"n_walkers": 3, "arena_radius_cm": 8.0}  # three 10x10 walkers in a 16 cm disk
#: the default 5 ms symplectic step is inside the walker-collision bound with nudges
FAST = SMALL
#: action of Gamma = 1.5 (the paper's Fig 6) with the default gamma_max = 6
PAPER_ACTION = np.array([2 * 1.5 / 6.0 - 1.0], dtype=np.float32)


def _paper_actions(env):
    return {a: PAPER_ACTION for a in env.agents}


# --- PettingZoo's own checks ------------------------------------------------------------------
#: PettingZoo's API tests reset with ``options={"options": 1}``: ignored, with a warning.
IGNORED_OPTION = r"unknown option\(s\) \['options'\]"


def test_parallel_api():
    with pytest.warns(UserWarning, match=IGNORED_OPTION):
        parallel_api_test(swarm_v0.parallel_env(**FAST, max_cycles=40), num_cycles=40)


def test_aec_api_of_the_derived_turn_based_form():
    with pytest.warns(UserWarning, match=IGNORED_OPTION):
        api_test(swarm_v0.env(**FAST, max_cycles=40), num_cycles=40)


def test_render_rgb_and_human():
    render_test(lambda render_mode=None: swarm_v0.env(**FAST, render_mode=render_mode))


# --- seeding ----------------------------------------------------------------------------------
def _rollout(seed: int, steps: int):
    env = swarm_v0.parallel_env(**FAST, nudges=True, max_cycles=steps)
    env.reset(seed=seed)
    for i, agent in enumerate(env.possible_agents):
        env.action_space(agent).seed(seed + i)
    trace = []
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rewards, *_ = env.step(actions)
        trace.append((np.stack(list(obs.values())), np.array(list(rewards.values()))))
    return trace


def test_one_seed_replays_all_observations_and_rewards_for_500_steps():
    first, second = _rollout(7, 500), _rollout(7, 500)
    assert len(first) == len(second) == 500
    for (obs1, rew1), (obs2, rew2) in zip(first, second, strict=True):
        np.testing.assert_array_equal(obs1, obs2)
        np.testing.assert_array_equal(rew1, rew2)
    other = _rollout(8, 20)
    assert not np.array_equal(other[-1][0], first[19][0])


# --- spaces, episode end, arguments -----------------------------------------------------------
def test_spaces_are_one_cached_object_for_all_agents():
    env = swarm_v0.parallel_env(n_walkers=5, k_neighbors=2)
    spaces = {id(env.observation_space(a)) for a in env.possible_agents}
    assert len(spaces) == 1
    assert env.observation_space("walker_0") is env.observation_space("walker_4")
    assert len({id(env.action_space(a)) for a in env.possible_agents}) == 1
    assert env.possible_agents == [f"walker_{i}" for i in range(5)]
    # 7 own + wall + 2 neighbours x 4 + the mode block (3 classes, clock, 1 action, 4 averages,
    # the credited fraction) + commanded-mode one-hot
    assert env.observation_space("walker_0").shape == (7 + 1 + 8 + 10 + 2,)
    assert env.state_space.shape == (7 * 5 + 2,)
    assert swarm_v0.parallel_env(n_walkers=1).observation_space("walker_0").shape == (20,)
    old = swarm_v0.parallel_env(n_walkers=1, observe_mode=False)  # the observation of 0.2
    assert old.observation_space("walker_0").shape == (10,)
    assert swarm_v0.parallel_env(**SMALL, nudges=True).action_space("walker_0").shape == (4,)


def test_time_limit_truncates_every_agent_and_never_terminates():
    env = swarm_v0.parallel_env(**SMALL, max_cycles=3)
    env.reset(seed=0)
    for _ in range(3):
        _, _, terminations, truncations, _ = env.step(_paper_actions(env))
    assert all(truncations.values())
    assert not any(terminations.values())
    assert env.agents == []


def test_arguments_are_checked():
    with pytest.raises(TypeError, match="unknown argument"):
        swarm_v0.parallel_env(n_walker=3)
    with pytest.raises(ValueError, match="n_walkers"):
        swarm_v0.parallel_env(n_walkers=0)
    with pytest.raises(ValueError, match="task"):
        swarm_v0.parallel_env(task="dance")
    with pytest.raises(ValueError, match="do not fit"):
        swarm_v0.parallel_env(n_walkers=12, arena_radius_cm=8.0)
    env = swarm_v0.parallel_env(**SMALL)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="walker_1"):
        env.step({"walker_0": PAPER_ACTION, "walker_2": PAPER_ACTION})
    with pytest.raises(ValueError, match="finite"):
        env.step({a: np.array([np.nan]) for a in env.agents})
    with pytest.raises(ValueError, match="target_mode"):
        env.reset(options={"target_mode": "hover"})


def test_import_of_the_package_does_not_load_pettingzoo():
    code = "import sys, cilia_envs; assert 'pettingzoo' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


# --- observations and state -------------------------------------------------------------------
def test_observation_holds_own_pose_wall_distance_and_nearest_walkers():
    env = swarm_v0.parallel_env(n_walkers=4, k_neighbors=2)
    obs, _ = env.reset(seed=3)
    for _ in range(5):
        obs, *_ = env.step(_paper_actions(env))
    core = env.core
    R = core.boundary.radius
    pos, vel = core.position[0], core.velocity[0]
    phi = core.state.phi
    for i, agent in enumerate(env.possible_agents):
        o = obs[agent].astype(np.float64)
        own = np.concatenate([pos[i] / R, [np.cos(phi[i]), np.sin(phi[i])], vel[i]])
        np.testing.assert_allclose(o[:7], own, rtol=1e-6, atol=1e-6)
        assert o[7] == pytest.approx(1.0 - np.hypot(*pos[i]) / R, abs=1e-6)
        others = sorted((j for j in range(4) if j != i), key=lambda j: np.hypot(*(pos[j] - pos[i])))
        for slot, j in enumerate(others[:2]):
            expect = np.concatenate([(pos[j] - pos[i]) / R, vel[j, :2] - vel[i, :2]])
            np.testing.assert_allclose(o[8 + 4 * slot : 12 + 4 * slot], expect, atol=1e-6)
    state = env.state()
    assert env.state_space.contains(state)
    np.testing.assert_array_equal(
        state[:-2].reshape(4, 7), np.stack([obs[a][:7] for a in env.possible_agents])
    )


def test_modes_are_the_classifier_on_each_walkers_own_series():
    core = SwarmCore(SwarmConfig(**SMALL), 2)
    rngs = [np.random.default_rng(s) for s in (0, 1)]
    core.reset_arenas(np.arange(2), rngs, None)
    actions = np.full((2, 3, 1), PAPER_ACTION[0])
    speeds, omegas = [], []
    for _ in range(60):
        core.step(actions)
        v_ref = np.maximum(core.drive, 0.1)
        speeds.append(np.hypot(core.velocity[..., 0], core.velocity[..., 1]) / v_ref)
        omegas.append(core.velocity[..., 2] / (v_ref * core.omega_v))
    speeds, omegas = np.array(speeds), np.array(omegas)
    for b in range(2):
        for w in range(3):
            alone = classify_2d(
                speeds[:, b, w], omegas[:, b, w], 1.0, 1.0, enter=MODE_ENTER, leave=MODE_LEAVE
            )
            assert core.modes[b, w] == alone[-1]


# --- controls and tasks -----------------------------------------------------------------------
def test_each_agent_drives_its_own_walker_and_a_shared_plate_averages_them():
    env = swarm_v0.parallel_env(**SMALL, init="aligned")
    env.reset(seed=1)
    start = env.core.position[0].copy()
    actions = {"walker_0": np.array([-1.0]), "walker_1": PAPER_ACTION, "walker_2": PAPER_ACTION}
    for _ in range(20):
        _, _, _, _, infos = env.step(actions)
    moved = np.hypot(*(env.core.position[0] - start).T)
    assert infos["walker_0"]["gamma"] == 0.0
    assert infos["walker_1"]["gamma"] == 1.5
    assert moved[0] == 0.0  # Gamma = 0: no drive, no noise, nothing pushes it
    # aligned walkers at a = 0.5 for 2 s = 7.2 t0 from rest (M_e = 2) cover
    # a (t - M_e (1 - exp(-t / M_e))) = 2.6 l0 without noise
    assert np.all(moved[1:] > 1.5)
    shared = swarm_v0.parallel_env(**SMALL, shared_plate=True)
    shared.reset(seed=1)
    _, _, _, _, infos = shared.step(actions)
    assert all(info["gamma"] == pytest.approx(1.0) for info in infos.values())  # (0 + 1.5 + 1.5)/3


def test_cooperative_reward_is_the_fraction_in_the_commanded_mode():
    env = swarm_v0.parallel_env(**SMALL, init="vortex", gamma_cost=0.0)
    env.reset(seed=0, options={"target_mode": "rotation"})
    for _ in range(20):
        obs, rewards, _, _, infos = env.step(_paper_actions(env))
    spinning = [infos[a]["mode"] in (Mode.ROTATION_CW, Mode.ROTATION_CCW) for a in env.agents]
    assert all(r == pytest.approx(np.mean(spinning)) for r in rewards.values())
    assert np.mean(spinning) == 1.0  # vortices apart from each other keep spinning
    np.testing.assert_array_equal(obs["walker_0"][-2:], [0.0, 1.0])
    passive = swarm_v0.parallel_env(**SMALL, task="none")
    passive.reset(seed=0)
    _, rewards, *_ = passive.step(_paper_actions(passive))
    assert set(rewards.values()) == {0.0}
    assert passive.observation_space("walker_0").shape == (7 + 1 + 8,)


def test_default_gamma_map_is_the_10x10_walkers_isotropic_map():
    env = swarm_v0.parallel_env(**SMALL)
    assert env.core.vibration == VibrationMap.isotropic(spacing_cm=0.3)
    assert env.core.dt == pytest.approx(0.005 / (0.3 / 1.08))  # physics_dt / t0
    assert env.core.solid.params.scheme == "symplectic"
    # the ring sits where the body's edge meets the 8 cm wall: 8 / 0.3 + sigma - margin
    assert env.core.boundary.radius == pytest.approx(8.0 / 0.3 + 0.9 - 0.5)
    with pytest.raises(TypeError, match="GammaMap"):
        swarm_v0.parallel_env(vibration="isotropic")


def test_draw_swarm_draws_every_walker():
    env = swarm_v0.parallel_env(n_walkers=6, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (500, 500, 3)
    assert frame.dtype == np.uint8
    empty = draw_swarm(
        np.zeros((0, 2)),
        np.zeros(0),
        env.core.design.positions,
        np.zeros((0, 100, 2)),
        env.core.boundary.radius,
    )
    # the walkers' bodies and arrows cover pixels the empty arena leaves white
    assert np.count_nonzero(np.any(frame != empty, axis=-1)) > 6 * 300


@pytest.mark.slow
def test_default_step_survives_strong_vibration_collisions():
    # 10 aligned walkers at Gamma = 6 collide hard; Euler's 2-5 ms steps diverged in 20-100 s
    env = swarm_v0.parallel_env(n_walkers=10, init="aligned", task="none", max_cycles=1000)
    env.reset(seed=0)
    full = {a: np.ones(1, dtype=np.float32) for a in env.agents}
    while env.agents:
        _, _, terminations, _, infos = env.step(full)
    assert not any(terminations.values())
    assert not any(info["diverged"] for info in infos.values())
    assert infos["walker_0"]["time"] == pytest.approx(100.0)  # ended by truncation


def test_action_dict_with_an_unknown_or_missing_agent_is_an_error():
    env = swarm_v0.parallel_env(n_walkers=2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"unknown agent\(s\) \['walker_7'\]"):
        env.step({"walker_0": np.zeros(1), "walker_1": np.zeros(1), "walker_7": np.zeros(1)})
    with pytest.raises(ValueError, match="missing action of walker_1"):
        env.step({"walker_0": np.zeros(1)})


def test_a_step_beyond_the_arena_bound_is_rejected():
    with pytest.raises(ValueError, match=r"would diverge.*physics_dt <= "):
        swarm_v0.parallel_env(physics_dt=0.05)


# --- the HUD and the episode's end (issue 27) -------------------------------------------------
def _hud_run(render_mode="rgb_array", **kwargs):
    env = swarm_v0.parallel_env(**SMALL, render_mode=render_mode, **kwargs)
    env.reset(seed=1, options={"target_mode": "rotation"})
    for _ in range(3):
        _, _, _, _, infos = env.step(_paper_actions(env))
    return env, infos


@pytest.mark.parametrize(
    ("kwargs", "command"), [({}, "rotation"), ({"task": "none", "shared_plate": True}, None)]
)
def test_the_frame_carries_the_hud_of_gamma_time_modes_and_command(kwargs, command):
    env, infos = _hud_run(**kwargs)
    frame = env.render()
    core = env.core
    label = swarm_label(
        [infos[a]["gamma"] for a in env.possible_agents],
        infos["walker_0"]["time"],
        [Mode(infos[a]["mode"]).name for a in env.possible_agents],
        command,
    )
    assert label.startswith("Gamma   1.50\nt       0.3 s\nmode    ")
    assert ("command rotation" in label) == (command is not None)
    np.testing.assert_array_equal(frame, drawn_by_hand(core, label))
    # another Gamma changes the frame where the HUD is, and only there
    core.gamma[0, 0] = 4.0
    assert hud_only(env.render(), frame)


def test_a_human_window_shows_the_same_frames(monkeypatch):
    shown = []
    monkeypatch.setattr(HumanViewer, "show", lambda self, frame: shown.append(frame))
    human, _ = _hud_run("human")
    assert len(shown) == 4  # the reset and three steps
    rgb, _ = _hud_run("rgb_array")
    np.testing.assert_array_equal(shown[-1], rgb.render())
    assert human.render() is None


def test_nothing_is_drawn_without_a_render_mode(monkeypatch):
    from cilia_envs.envs import swarm_observation as swarm

    def refuse(*args, **kwargs):
        raise AssertionError("drew a frame without a render_mode")

    monkeypatch.setattr(swarm, "draw_swarm", refuse)
    env, _ = _hud_run(None)
    assert env.render() is None


def test_a_step_after_the_episode_ended_asks_for_a_reset():
    env = swarm_v0.parallel_env(**SMALL, max_cycles=2)
    with pytest.raises(ResetNeeded, match=r"call reset\(\)"):  # never started
        env.step(_paper_actions(env))
    env.reset(seed=0)
    actions = _paper_actions(env)
    while env.agents:
        env.step(actions)
    for late in ({}, actions):
        with pytest.raises(ResetNeeded, match=r"the episode is over .* call reset\(\)"):
            env.step(late)
    env.reset(seed=0)  # and the next episode runs
    _, rewards, *_ = env.step(actions)
    assert set(rewards) == set(env.possible_agents)


def test_unknown_reset_options_are_named_and_a_non_dict_is_an_error():
    env = swarm_v0.parallel_env(**SMALL)
    with pytest.warns(UserWarning, match=r"unknown option\(s\) \['target'\].*'target_mode'"):
        env.reset(seed=0, options={"target": "rotation"})
    with pytest.raises(ValueError, match="options must be a dict"):
        env.reset(options=["target_mode"])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a known key alone is quiet
        env.reset(seed=0, options={"target_mode": "translation"})
    assert env.core.target[0] == 0


def test_an_arena_too_small_for_the_walkers_names_arena_radius_cm():
    with pytest.raises(ValueError, match=r"arena_radius_cm = 1.0 is too small for design"):
        swarm_v0.parallel_env(arena_radius_cm=1.0)
