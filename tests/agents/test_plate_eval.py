"""agents/plate_eval.py: CiliaSwarm-v0's controllers through the one evaluation loop."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from agents import evaluate, evaluation, plate_eval
from agents.protocol import PLATE_MEASURES, EvalProtocol

KWARGS = {"n_walkers": 3, "hold_min_s": 0.2, "hold_max_s": 0.4}
MODELS = Path(__file__).resolve().parents[2] / "agents" / "models" / plate_eval.ENV_ID


def test_shake_while_off_the_band():
    rule = plate_eval.ShakeWhileOffBand(gamma_max=6.0, n_actions=1, hold=1.5, shake=6.0)
    actions = rule(np.zeros((3, 13), np.float32), {"in_band": np.array([True, False, True])})
    np.testing.assert_allclose(actions[:, 0], [-0.5, 1.0, -0.5])


def _main(tmp_path, *argv):
    out = tmp_path / "scores.json"
    assert plate_eval.main([*argv, "--out", str(out)]) == 0
    return json.loads(out.read_text())


def test_command_line_writes_every_policy_as_evaluate_does(tmp_path):
    argv = ["--gammas", "2", "--episodes", "2", "--batch", "2", "--max-steps", "4"]
    written = _main(tmp_path, *argv, "--env-kwargs", "n_walkers:2")
    results = written["results"]
    assert [(r["name"], r["kind"]) for r in results] == [
        ("constant Gamma = 2", "open-loop"),
        ("shake while off the band (hold 1.5, shake 6)", "feedback"),
    ]
    assert written["protocol"]["max_steps"] == 4
    for result in results:
        assert list(result["summary"]) == list(PLATE_MEASURES)
        assert result["summary"]["time_in_band"]["n"] == 2
        assert all(0.0 <= x <= 1.0 for x in result["episodes"]["time_in_band"])
        assert len(result["trace"]["time"]) == 4
    # the wrapper is evaluate.py with its baselines fixed: the same numbers for the rule
    rule_only = ["--env", plate_eval.ENV_ID, "--env-kwargs", "n_walkers:2", "--groups", "feedback"]
    same = evaluate.main([*rule_only, *argv[2:]])
    assert same["results"][0]["episodes"] == results[1]["episodes"]


@pytest.mark.parametrize("argv", [["--episodes", "0"], ["--batch", "0"], ["--max-steps", "0"]])
def test_bad_arguments_are_refused(argv):
    with pytest.raises(SystemExit):
        plate_eval.parse_args(argv)


def test_the_trace_is_the_scored_episode_step_by_step(tmp_path):
    argv = ["--gammas", "--episodes", "1", "--batch", "1", "--max-steps", "6", "--seed", "40"]
    args = [f"{k}:{v}" for k, v in KWARGS.items()]
    path = tmp_path / "protocol.png"
    (result,) = _main(tmp_path, *argv, "--env-kwargs", *args, "--plot", str(path))["results"]
    trace = result["trace"]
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
    assert path.stat().st_size > 10_000


def test_skip_baselines_needs_runs():
    with pytest.raises(SystemExit, match="needs --runs"):
        plate_eval.main(["--skip-baselines", "--episodes", "1"])


@pytest.mark.parametrize("name", [f"ppo{w}_seed{s}" for w in ("", "_warm") for s in range(3)])
def test_the_committed_plate_controllers_act_in_their_env(name):
    """agents/models/CiliaSwarm-v0 (docs/swarm.md's table): they load and score an episode."""
    pytest.importorskip("stable_baselines3")
    run = MODELS / name
    assert (run / "model.zip").is_file()
    config = evaluation.EvalConfig(
        plate_eval.ENV_ID,
        runs=[run],
        protocol=EvalProtocol(1, 5, 1, max_steps=12),
        baselines=False,
    )
    (result,) = evaluation.run(config, log=lambda line: None)["results"]
    assert 0.0 <= result["episodes"]["time_in_band"][0] <= 1.0
    assert 0.0 <= result["episodes"]["mean_gamma"][0] <= 6.0
    assert result["from_scratch"] is ("warm" not in name)
    assert result["teacher"] == ("shake-while-off-band" if "warm" in name else None)


def test_the_same_run_twice_is_refused():
    run = MODELS / "ppo_seed0"
    with pytest.raises(SystemExit, match="twice"):
        plate_eval.main(["--skip-baselines", "--runs", str(run), str(run), "--episodes", "1"])
