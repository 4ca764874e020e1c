"""CiliaSwarm-v0 (cilia_envs/envs/plate.py): checkers, the summary, the task, vector = single."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import cilia_envs
from cilia_envs import swarm_v0
from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.plate import CiliaSwarmEnv
from cilia_envs.envs.plate_config import SwarmPlateConfig
from cilia_envs.envs.plate_summary import BAND_OBS, SUMMARY, TASK_OBS, plate_summary
from cilia_envs.rendering import HumanViewer, swarm_label
from tests.swarm_frames import drawn_by_hand, hud_only

ID = "CiliaSwarm-v0"
#: Short command holds, so that a few dozen steps see several command changes.
QUICK = {"hold_min_s": 0.3, "hold_max_s": 0.6}


def gamma_action(gamma: float, gamma_max: float = 6.0) -> np.ndarray:
    return np.array([2.0 * gamma / gamma_max - 1.0], np.float32)


def test_registered_with_the_other_gymnasium_ids():
    assert ID in cilia_envs.SWARM_ENV_IDS
    assert ID in cilia_envs.ENV_IDS  # the checker, state, fuzz and soak suites cover it
    spec = gym.spec(ID)
    assert spec.max_episode_steps == 2000
    assert spec.vector_entry_point is not None


def test_gymnasium_check_env():
    check_env(gym.make(ID, n_walkers=4).unwrapped, skip_render_check=True)


def test_sb3_check_env_and_vec_env():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    from cilia_envs.envs.sb3 import make_sb3_vec_env

    sb3_check_env(gym.make(ID, n_walkers=3), warn=True)
    venv = make_sb3_vec_env(ID, num_envs=2, seed=1, n_walkers=3, max_episode_steps=3)
    obs = venv.reset()
    assert obs.shape == (2, len(SUMMARY) + len(TASK_OBS) + len(BAND_OBS))
    for _ in range(3):
        obs, _, dones, infos = venv.step(np.zeros((2, 1), np.float32))
    assert dones.all()
    assert "terminal_observation" in infos[0]
    assert "episode" in infos[0]  # VecMonitor's episode record


@pytest.mark.parametrize("reward_rule", ["band", "distance"])
def test_summary_against_a_direct_computation_from_the_swarm(reward_rule):
    """Observation and reward recomputed from SwarmCore's modes, positions and Gamma."""
    env = gym.make(ID, reward=reward_rule, **QUICK)
    env.reset(seed=3)
    core = env.unwrapped.core
    swarm = core.swarm
    checked, undriven, held, was_in_band = 0, 0, 0.0, False
    for t in range(40):
        gamma = 1.0 + 4.0 * (t % 10) / 10  # Gamma 1 (the onset) drives nothing
        command_before = core.task.command[0]
        obs, reward, *_, info = env.step(gamma_action(gamma))
        modes = swarm.modes[0]
        raw_spin = np.isin(modes, (Mode.ROTATION_CW, Mode.ROTATION_CCW)).mean()
        spin = raw_spin if gamma > 1.0 else 0.0  # credited: only driven walkers spin
        undriven += int(gamma <= 1.0 and raw_spin > 0)
        assert info["driven"] == (gamma > 1.0)
        assert obs[0] == pytest.approx(raw_spin)  # the classifier's state, as observed
        assert info["spin_fraction"] == pytest.approx(spin)
        in_band = abs(spin - command_before) <= 0.1 + 1e-12
        held = held + 0.1 if (t > 0 and in_band == was_in_band) else 0.1
        was_in_band = in_band
        band_obs = obs[len(SUMMARY) + len(TASK_OBS) :]
        expected_band = [spin, float(in_band), min(held, 30.0) / 30.0]
        assert band_obs[:3] == pytest.approx(expected_band, abs=1e-6)
        assert obs[1] == pytest.approx(np.mean(modes == Mode.TRANSLATION))
        assert obs[2] == pytest.approx(np.mean(modes == Mode.STATIC))
        chirality = np.mean(modes == Mode.ROTATION_CCW) - np.mean(modes == Mode.ROTATION_CW)
        assert obs[3] == pytest.approx(chirality, abs=1e-6)
        r = [np.hypot(x, y) / swarm.boundary.radius for x, y in swarm.position[0]]
        assert obs[7] == pytest.approx(np.mean(r), abs=1e-6)
        assert obs[8] == pytest.approx(np.std(r), abs=1e-6)
        assert obs[9] == pytest.approx(np.mean(swarm.contact[0]))
        assert obs[10] == pytest.approx(gamma / 6.0, abs=1e-6)
        assert info["gamma"] == pytest.approx(gamma, abs=1e-6)
        assert obs[11] == pytest.approx(info["commanded_fraction"])
        gain = float(in_band) if reward_rule == "band" else -abs(spin - command_before)
        assert reward == pytest.approx(gain - 0.01 * gamma / 6.0, abs=1e-9)
        assert info["in_band"] == (abs(spin - info["commanded_fraction"]) <= 0.1 + 1e-12) or (
            info["commanded_fraction"] != command_before
        )
        checked += int(spin > 0)
    assert checked > 0, "no walker spun: the spinning entries were never tested away from 0"
    assert undriven > 0, "no undriven spinner: the credit rule was never tested"


def test_plate_summary_on_hand_made_walkers():
    modes = np.array([[Mode.ROTATION_CW, Mode.ROTATION_CCW, Mode.TRANSLATION, Mode.STATIC]])
    speed = np.array([[0.0, 0.0, 5.0, 0.0]])  # 5 is capped at 3
    omega = np.array([[-1.0, 2.0, 0.0, 0.0]])
    velocity = np.array([[[1.0, 0.0, 0], [2.0, 0.0, 0], [0.0, 3.0, 0], [0.0, 0.0, 0]]])
    position = np.array([[[3.0, 4.0], [0.0, 0.0], [-5.0, 0.0], [0.0, 10.0]]])
    contact = np.array([[True, False, False, False]])
    got = plate_summary(modes, speed, omega, velocity, position, 10.0, contact)[0]
    r = np.array([0.5, 0.0, 0.5, 1.0])
    want = [0.5, 0.25, 0.25, 0.0, 0.75, 0.75, np.hypot(2, 1) / 4, r.mean(), r.std(), 0.25]
    np.testing.assert_allclose(got, want)


def test_same_physics_as_swarm_v0_on_a_shared_plate():
    """The plate env is swarm_v0 with one Gamma for all: same seed, same walkers, bit for bit."""
    plate = gym.make(ID, n_walkers=5, task="none").unwrapped
    swarm = swarm_v0.parallel_env(n_walkers=5, shared_plate=True, task="none")
    plate.reset(seed=11)
    swarm.reset(seed=11)
    for t in range(25):
        gamma = 1.5 + (t % 5)
        plate.step(gamma_action(gamma))
        swarm.step(dict.fromkeys(swarm.possible_agents, gamma_action(gamma)))
    np.testing.assert_array_equal(plate.core.swarm.state.y, swarm.core.state.y)
    np.testing.assert_array_equal(plate.core.swarm.modes, swarm.core.modes)


def test_commands_change_to_another_level_within_the_hold_range():
    env = gym.make(ID, n_walkers=3, command_levels=(0.0, 0.5, 1.0), **QUICK)
    _, info = env.reset(seed=5)
    commands = [info["commanded_fraction"]]
    for _ in range(60):
        *_, info = env.step(gamma_action(2.0))
        commands.append(info["commanded_fraction"])
    changes = np.flatnonzero(np.diff(commands)) + 1
    assert len(changes) >= 5
    assert set(commands) <= {0.0, 0.5, 1.0}
    holds = np.diff(changes)
    assert holds.min() >= 3  # 0.3-0.6 s at 0.1 s
    assert holds.max() <= 6
    assert changes[0] <= 6


def test_seeded_runs_replay_bit_for_bit():
    def run(seed):
        env = gym.make(ID, n_walkers=4, **QUICK)
        out = [env.reset(seed=seed)[0]]
        for t in range(15):
            out.append(env.step(gamma_action(1.0 + 0.3 * t))[0])
        return np.array(out)

    np.testing.assert_array_equal(run(2), run(2))
    assert not np.array_equal(run(2), run(3))


def test_vector_env_replays_single_envs_across_an_autoreset():
    """Sub-env b seeded s replays the single env seeded s + b, next-step autoreset included."""
    B, T, limit = 2, 14, 6
    kwargs = {"n_walkers": 3, **QUICK}
    vec = gym.make_vec(
        ID, num_envs=B, vectorization_mode="vector_entry_point", max_episode_steps=limit, **kwargs
    )
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (T, B, 1)).astype(np.float32)
    obs, _ = vec.reset(seed=7)
    got_obs, got_rew = [obs], []
    for t in range(T):
        obs, rew, _, _, _ = vec.step(actions[t])
        got_obs.append(obs)
        got_rew.append(rew)
    for b in range(B):
        env = CiliaSwarmEnv(**kwargs)
        want_obs, want_rew = [env.reset(seed=7 + b)[0]], []
        steps = 0
        for t in range(T):
            if steps == limit:  # the vector env resets this sub-env and ignores the action
                want_obs.append(env.reset()[0])
                want_rew.append(0.0)
                steps = 0
                continue
            obs, rew, *_ = env.step(actions[t, b])
            want_obs.append(obs)
            want_rew.append(rew)
            steps += 1
        np.testing.assert_array_equal(np.array(got_obs)[:, b], np.array(want_obs))
        np.testing.assert_array_equal(np.array(got_rew)[:, b], np.array(want_rew))


def test_passive_task_and_nudges():
    env = gym.make(ID, n_walkers=3, task="none", nudges=True)
    assert env.observation_space.shape == (len(SUMMARY),)
    assert env.action_space.shape == (4,)
    env.reset(seed=0)
    _, reward, *_, info = env.step(np.array([0.0, 1.0, 0.0, 0.0], np.float32))
    assert reward == 0.0
    assert "commanded_fraction" not in info
    # the nudge is global: every walker got the same force, so all moved along +x on average
    assert env.unwrapped.core.swarm.velocity[0, :, 0].min() > 0


def test_nudge_cost_enters_the_reward():
    env = gym.make(ID, n_walkers=3, nudges=True, gamma_cost=0.0, nudge_cost=0.3, reward="distance")
    env.reset(seed=0)
    core = env.unwrapped.core
    command = core.task.command[0]
    _, reward, *_ = env.step(np.array([-1.0, 1.0, -1.0, 0.0], np.float32))
    assert reward == pytest.approx(-abs(core.spin_fraction[0] - command) - 0.3 * 2 / 3)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"n_walkers": 0}, ValueError, "n_walkers must be an integer >= 1"),
        ({"n_walkers": 2.5}, ValueError, "n_walkers"),
        ({"n_walkers": 400}, ValueError, "do not fit"),
        ({"gamma_max": -1.0}, ValueError, "gamma_max"),
        ({"task": "spin"}, ValueError, "task must be one of"),
        ({"command_levels": ()}, ValueError, "command_levels must be a non-empty"),
        ({"command_levels": (0.2, 1.5)}, ValueError, r"command_levels must lie in \[0, 1\]"),
        ({"command_levels": (0.2, float("nan"))}, ValueError, "command_levels"),
        ({"command_levels": 0.3}, ValueError, "command_levels"),
        ({"hold_min_s": 0.0}, ValueError, "hold_min_s must be a finite number > 0"),
        ({"hold_min_s": 0.05}, ValueError, "hold_min_s must be >= control_dt"),
        ({"hold_min_s": 20.0, "hold_max_s": 10.0}, ValueError, "hold_max_s must be >= hold_min_s"),
        ({"band": 1.0}, ValueError, r"band must be in \[0, 1\)"),
        ({"band": -0.1}, ValueError, "band must be a finite number >= 0"),
        ({"gamma_cost": float("inf")}, ValueError, "gamma_cost"),
        ({"nudge_cost": -1}, ValueError, "nudge_cost"),
        ({"init": "spinning"}, ValueError, "init must be one of"),
        ({"physics_dt": 0.03}, ValueError, "control_dt must be a positive whole multiple of the"),
        ({"scheme": "rk4"}, ValueError, r"scheme must be one of \['euler', 'heun', 'symplectic'\]"),
        ({"scheme": "euler"}, ValueError, "would diverge.*physics_dt <= 0.00"),  # Euler at 5 ms
        ({"shared_plate": False}, TypeError, "unknown argument"),
        ({"n_walker": 3}, TypeError, "unknown argument"),
    ],
)
def test_constructor_inputs_are_validated(kwargs, error, match):
    with pytest.raises(error, match=match):
        gym.make(ID, **kwargs)


def test_config_levels_become_a_tuple_of_floats():
    assert SwarmPlateConfig(command_levels=[0, 1]).command_levels == (0.0, 1.0)


def test_bad_actions_raise():
    env = gym.make(ID, n_walkers=2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan], np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(2, np.float32))


def test_render():
    env = gym.make(ID, n_walkers=3, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(gamma_action(2.0))
    frame = env.render()
    assert frame.dtype == np.uint8
    assert frame.shape == (500, 500, 3)


def _continue(env, state, actions):
    env.set_state(pickle.loads(pickle.dumps(state)))
    return [env.step(a) for a in actions]


def test_saved_state_replays_the_continuation_bit_for_bit():
    """After set_state the same actions give the same steps, byte for byte.

    The state holds the swarm core, its engine state and noise streams, the plate's command
    and outputs (and the vector env's autoreset flags).
    """
    rng = np.random.default_rng(0)
    env = gym.make(ID, n_walkers=4).unwrapped
    env.reset(seed=3)
    for _ in range(3):
        env.step(gamma_action(rng.uniform(0, 6)))
    saved = env.get_state()
    actions = [gamma_action(rng.uniform(0, 6)) for _ in range(6)]
    first, again = _continue(env, saved, actions), _continue(env, saved, actions)
    for one, two in zip(first, again, strict=True):
        np.testing.assert_array_equal(one[0], two[0])
        assert one[1:4] == two[1:4]
        assert one[4] == two[4]
    vec = gym.make_vec(
        ID, num_envs=2, vectorization_mode="vector_entry_point", n_walkers=3, max_episode_steps=4
    )
    vec.reset(seed=1)
    vec.step(np.zeros((2, 1), np.float32))
    saved = vec.get_state()
    actions = [rng.uniform(-1, 1, (2, 1)).astype(np.float32) for _ in range(6)]  # an autoreset
    first, again = _continue(vec, saved, actions), _continue(vec, saved, actions)
    for one, two in zip(first, again, strict=True):
        for x, y in zip(one[:4], two[:4], strict=True):
            np.testing.assert_array_equal(x, y)
    other = gym.make(ID, n_walkers=5).unwrapped
    other.reset(seed=0)
    with pytest.raises(ValueError, match="n_walkers"):
        other.set_state(env.get_state())


@pytest.mark.parametrize(("k", "rule"), [(4, "mean"), (3, "sum")])
def test_a_decision_is_k_steps_of_the_step_by_step_plate(k, rule):
    levels = (0.0, 1.5, 6.0)
    fine = gym.make(ID, n_walkers=4, gamma_levels=levels, **QUICK)
    coarse = gym.make(
        ID, n_walkers=4, gamma_levels=levels, decision_steps=k, decision_reward=rule, **QUICK
    )
    np.testing.assert_array_equal(fine.reset(seed=5)[0], coarse.reset(seed=5)[0])
    assert coarse.action_space == gym.spaces.Discrete(3)
    rng = np.random.default_rng(2)
    met_counts = set()
    for _ in range(12):
        level = int(rng.integers(3))
        rewards, met = [], 0
        for _ in range(k):
            obs, reward, *_, info = fine.step(level)
            rewards.append(reward)
            met += info["in_band"]
        obs_c, reward_c, *_, info_c = coarse.step(level)
        np.testing.assert_array_equal(obs_c, obs)
        expected = np.sum(rewards) / (k if rule == "mean" else 1)
        assert reward_c == pytest.approx(expected, rel=1e-12, abs=1e-15)
        assert info_c.pop("met_intervals") == met
        met_counts.add(met)
        assert info_c == info
    assert len(met_counts) >= 2


def test_plate_levels_are_the_box_actions_of_their_gamma():
    levels = gym.make(ID, n_walkers=3, gamma_levels=(0.0, 2.5, 6.0))
    box = gym.make(ID, n_walkers=3)
    levels.reset(seed=1)
    box.reset(seed=1)
    for i in (2, 1, 0, 2):
        o1, r1, *_, i1 = levels.step(i)
        o2, r2, *_, i2 = box.step(np.array([2.0 * (0.0, 2.5, 6.0)[i] / 6.0 - 1.0]))  # float64
        np.testing.assert_array_equal(o1, o2)
        assert (r1, i1) == (r2, i2)
    with pytest.raises(ValueError, match="does not combine with nudges"):
        gym.make(ID, gamma_levels=(0.0, 6.0), nudges=True)
    with pytest.raises(ValueError, match="reward must be one of"):
        gym.make(ID, reward="in band")


# --- the HUD (issue 27) -----------------------------------------------------------------------
def _plate_run(render_mode="rgb_array", **kwargs):
    env = gym.make(ID, n_walkers=3, render_mode=render_mode, **kwargs)
    env.reset(seed=2)
    for _ in range(3):
        _, _, _, _, info = env.step(gamma_action(2.0))
    return env, info


@pytest.mark.parametrize("task", ["spin_fraction", "none"])
def test_the_frame_carries_the_hud_of_the_plate_and_its_command(task):
    env, info = _plate_run(task=task)
    frame = env.render()
    swarm = env.unwrapped.core.swarm
    command = f"spin fraction {info['commanded_fraction']:.2f}" if task != "none" else None
    label = swarm_label(
        [info["gamma"]] * 3, info["time"], [Mode(m).name for m in swarm.modes[0]], command
    )
    assert label.startswith("Gamma   2.00\nt       0.3 s\nmode    ")
    assert ("command spin fraction 0." in label) == (task != "none")
    np.testing.assert_array_equal(frame, swarm.draw(0, commanded=command))
    np.testing.assert_array_equal(frame, drawn_by_hand(swarm, label))
    swarm.gamma[0] = 5.0  # another Gamma: the frame changes where the HUD is, only there
    assert hud_only(env.render(), frame)


def test_human_and_vector_frames_carry_the_same_hud(monkeypatch):
    shown = []
    monkeypatch.setattr(HumanViewer, "show", lambda self, frame: shown.append(frame))
    _plate_run("human")
    assert len(shown) == 4  # the reset and three steps
    rgb, _ = _plate_run("rgb_array")
    np.testing.assert_array_equal(shown[-1], rgb.render())
    vec = gym.make_vec(ID, 2, "vector_entry_point", n_walkers=3, render_mode="rgb_array")
    vec.reset(seed=2)
    for _ in range(3):
        vec.step(np.repeat(gamma_action(2.0)[None], 2, axis=0))
    np.testing.assert_array_equal(vec.render()[0], shown[-1])  # sub-env 0 replays seed 2


def test_nothing_is_drawn_without_a_render_mode(monkeypatch):
    from cilia_envs.envs import swarm_observation as swarm

    def refuse(*args, **kwargs):
        raise AssertionError("drew a frame without a render_mode")

    monkeypatch.setattr(swarm, "draw_swarm", refuse)
    env, _ = _plate_run(None)
    assert env.unwrapped.core.swarm.trail.shape[-2] == 0  # no trail kept either
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_an_arena_too_small_for_the_walkers_names_arena_radius_cm():
    with pytest.raises(ValueError, match=r"arena_radius_cm = 1.0 is too small for design"):
        gym.make(ID, arena_radius_cm=1.0)
