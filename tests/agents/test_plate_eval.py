"""agents/plate_eval.py: CiliaSwarm-v0's plate controllers scored under the evaluation protocol."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from agents import plate_eval
from agents.baselines import schedule_baseline
from agents.protocol import EvalProtocol
from cilia_envs.schedules import Constant

KWARGS = {"n_walkers": 3, "hold_min_s": 0.2, "hold_max_s": 0.4}


def test_shake_while_off_the_band():
    rule = plate_eval.ShakeWhileOffBand(gamma_max=6.0, n_actions=1, hold=1.5, shake=6.0)
    actions = rule(np.zeros((3, 13), np.float32), {"in_band": np.array([True, False, True])})
    np.testing.assert_allclose(actions[:, 0], [-0.5, 1.0, -0.5])


def test_measures_against_a_direct_loop_over_single_envs():
    protocol = EvalProtocol(n_episodes=3, seed=40, batch=2)  # two batches: 2 + 1 episodes
    got = plate_eval.run_plate_episodes(
        schedule_baseline(Constant(2.0)), KWARGS, protocol, max_steps=8
    )
    action = np.array([2 * 2.0 / 6 - 1], np.float32)
    for i in range(3):
        env = gym.make(plate_eval.ENV_ID, max_episode_steps=8, **KWARGS)
        _, info = env.reset(seed=40 + i)
        in_band, errors, total, done = [], [], 0.0, False
        while not done:
            command = info["commanded_fraction"]
            _, reward, terminated, truncated, info = env.step(action)
            in_band.append(info["in_band"])
            errors.append(abs(info["spin_fraction"] - command))
            total += reward
            done = terminated or truncated
        assert len(in_band) == 8
        assert got["time_in_band"][i] == pytest.approx(np.mean(in_band))
        assert got["mean_error"][i] == pytest.approx(np.mean(errors))
        assert got["return"][i] == pytest.approx(total)
        assert got["mean_gamma"][i] == pytest.approx(2.0)
        assert got["gamma_energy"][i] == pytest.approx(4.0 * 0.1 * 8)


def test_command_line_writes_every_policy(tmp_path):
    out = tmp_path / "scores.json"
    argv = ["--gammas", "2", "--episodes", "2", "--batch", "2", "--max-steps", "4"]
    assert plate_eval.main([*argv, "--env-kwargs", "n_walkers:2", "--out", str(out)]) == 0
    scores = json.loads(out.read_text())["scores"]
    assert len(scores) == 2  # the constant and the feedback rule
    for score in scores.values():
        assert score["summary"]["time_in_band"]["n"] == 2
        assert all(0.0 <= x <= 1.0 for x in score["episodes"]["time_in_band"])


@pytest.mark.parametrize("argv", [["--episodes", "0"], ["--batch", "0"], ["--max-steps", "0"]])
def test_bad_arguments_are_refused(argv):
    with pytest.raises(SystemExit):
        plate_eval.parse_args(argv)


def test_trace_follows_the_episode_the_protocol_scores(tmp_path):
    trace = plate_eval.trace_plate_episode(
        plate_eval.ShakeWhileOffBand.factory(), KWARGS, seed=40, max_steps=6
    )
    env = gym.make(plate_eval.ENV_ID, max_episode_steps=6, **KWARGS)
    _, info = env.reset(seed=40)
    rule = plate_eval.ShakeWhileOffBand(gamma_max=6.0, n_actions=1)
    for k in range(6):  # the same rule on one env, step by step
        command = info["commanded_fraction"]
        action = rule(None, {"in_band": np.array([info.get("in_band", False)])})[0]
        _, _, _, _, info = env.step(action)
        assert trace["gamma"][k] == pytest.approx(info["gamma"])
        assert trace["command"][k] == pytest.approx(command)
        assert trace["mode"][k] == pytest.approx(info["spin_fraction"])
        assert trace["time"][k] == pytest.approx(info["time"])
    assert trace["command_name"] == "commanded_fraction"
    assert trace["band"] == pytest.approx(0.1)
    path = tmp_path / "protocol.png"
    argv = ["--gammas", "2", "--episodes", "1", "--batch", "1", "--max-steps", "3"]
    assert plate_eval.main([*argv, "--env-kwargs", "n_walkers:2", "--plot", str(path)]) == 0
    assert path.stat().st_size > 10_000


def test_skip_baselines_needs_runs():
    with pytest.raises(SystemExit, match="needs --runs"):
        plate_eval.main(["--skip-baselines", "--episodes", "1"])


@pytest.mark.parametrize("name", [f"ppo{w}_seed{s}" for w in ("", "_warm") for s in range(3)])
def test_the_committed_plate_controllers_act_in_their_env(name):
    """agents/models/CiliaSwarm-v0 (docs/swarm.md's table): they load and score an episode."""
    from pathlib import Path

    from agents.evaluate import model_policy

    run = Path(__file__).resolve().parents[2] / "agents" / "models" / plate_eval.ENV_ID / name
    assert (run / "model.zip").is_file()
    protocol = EvalProtocol(n_episodes=1, seed=5, batch=1)
    policy = model_policy(run, plate_eval.ENV_ID, {})
    scores = plate_eval.run_plate_episodes(policy, {}, protocol, max_steps=12)
    assert 0.0 <= scores["time_in_band"][0] <= 1.0
    assert 0.0 <= scores["mean_gamma"][0] <= 6.0


def test_the_same_run_twice_is_refused():
    from pathlib import Path

    run = (
        Path(__file__).resolve().parents[2] / "agents" / "models" / plate_eval.ENV_ID / "ppo_seed0"
    )
    with pytest.raises(SystemExit, match="twice"):
        plate_eval.main(["--skip-baselines", "--runs", str(run), str(run), "--episodes", "1"])
