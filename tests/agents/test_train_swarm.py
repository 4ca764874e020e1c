"""agents/train_swarm.py: per-walker PPO on swarm_v0 through SuperSuit, and its baselines."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from agents import train_swarm
from cilia_envs import swarm_v0

pytest.importorskip("stable_baselines3")
pytest.importorskip("supersuit", reason='SuperSuit is part of the rl extra: pip install -e ".[rl]"')

SMALL = {"n_walkers": 2, "shared_plate": True, "nudges": True, "max_cycles": 4}


def observation(vx, vy, omega, cos_phi=1.0, sin_phi=0.0, rotate=False):
    """A swarm_v0 observation row with only the entries the rule reads set."""
    env = swarm_v0.parallel_env(n_walkers=2, nudges=True)
    row = np.zeros(env.observation_space("walker_0").shape, np.float32)
    row[2:7] = cos_phi, sin_phi, vx, vy, omega
    row[-2:] = (0.0, 1.0) if rotate else (1.0, 0.0)
    return row


def test_local_rule_pushes_each_walker_towards_the_commanded_mode():
    rule = train_swarm.local_rule(gamma=1.5, gamma_max=6.0, gain=2.0)
    obs = np.stack(
        [
            observation(0.0, 0.0, -0.3, rotate=True),  # spinning cw: torque cw
            observation(0.0, 0.0, 0.0, rotate=True),  # at rest: ccw
            observation(3.0, 4.0, 0.2),  # translate: force along V, torque against omega
            observation(0.0, 0.0, -0.8, cos_phi=0.0, sin_phi=1.0),  # at rest: along heading
        ]
    )
    actions = rule(obs)
    np.testing.assert_allclose(actions[:, 0], 2 * 1.5 / 6 - 1)
    np.testing.assert_allclose(actions[0, 1:], [0, 0, -1])
    np.testing.assert_allclose(actions[1, 1:], [0, 0, 1])
    np.testing.assert_allclose(actions[2, 1:], [0.6, 0.8, -0.4], rtol=1e-6)
    np.testing.assert_allclose(actions[3, 1:], [0, 1, 1])


def test_no_nudges_holds_gamma_and_pushes_nothing():
    actions = train_swarm.no_nudges(gamma=3.0, gamma_max=6.0)(np.zeros((3, 20), np.float32))
    np.testing.assert_array_equal(actions, [[0, 0, 0, 0]] * 3)


def test_vec_env_has_one_sub_env_per_walker_of_each_arena_seeded_per_arena():
    venv = train_swarm.make_vec_env(SMALL, arenas=3, seed=10)
    assert venv.num_envs == 6
    obs = venv.reset()
    for arena in range(3):
        env = swarm_v0.parallel_env(**SMALL)
        want, _ = env.reset(seed=10 + arena)
        for i, agent in enumerate(env.possible_agents):
            np.testing.assert_array_equal(obs[2 * arena + i], want[agent])


def test_the_time_limit_is_a_truncation_and_the_episode_restarts():
    venv = train_swarm.make_vec_env(SMALL, arenas=1, seed=0)
    venv.reset()
    for _ in range(SMALL["max_cycles"]):
        _, _, dones, infos = venv.step(np.zeros((2, 4), np.float32))
    assert dones.all()
    assert all(info["TimeLimit.truncated"] for info in infos)
    assert all("terminal_observation" in info for info in infos)
    assert all("episode" in info for info in infos)  # VecMonitor's record, per walker


def test_train_and_evaluate_from_the_command_line(tmp_path, monkeypatch):
    monkeypatch.setattr(
        train_swarm, "PPO_KWARGS", {**train_swarm.PPO_KWARGS, "n_steps": 8, "batch_size": 16}
    )
    run = tmp_path / "run"
    kwargs = ["--env-kwargs", "n_walkers:2", "max_cycles:6"]
    assert train_swarm.main(["train", "-n", "16", "--arenas", "1", "--out", str(run), *kwargs]) == 0
    for name in ("model.zip", "args.json", "versions.json", "timing.json"):
        assert (run / name).is_file()
    assert json.loads((run / "timing.json").read_text())["agent_steps"] == 16
    scores = tmp_path / "scores.json"
    figure = tmp_path / "protocol.png"
    argv = ["evaluate", "--model", str(run / "model.zip"), "--episodes", "2", "--out", str(scores)]
    assert train_swarm.main([*argv, "--plot", str(figure), *kwargs]) == 0
    assert matplotlib.image.imread(figure).shape[1] > 0
    written = json.loads(scores.read_text())
    assert written["env_id"] == "swarm_v0"
    assert written["env_kwargs"] == {
        **train_swarm.DEFAULT_ENV_KWARGS,
        "n_walkers": 2,
        "max_cycles": 6,
    }
    assert [
        (r["name"], r["kind"], r["from_scratch"], r["teacher"]) for r in written["results"]
    ] == [
        ("no nudges (Gamma = 1.5)", "open-loop", None, None),
        ("local rule (Gamma = 1.5)", "feedback", None, None),
        ("PPO (16 steps, seed 0; run)", "learned", True, None),
    ]
    for result in written["results"]:
        assert all(0.0 <= f <= 1.0 for f in result["episodes"]["commanded_fraction"])
        assert result["summary"]["commanded_fraction_translation"]["n"] == 1
        assert len(result["trace"]["in_target"]) == 6
    model = ["--model", str(run / "model.zip")]
    argv = ["evaluate", *model, "--model", str(run), "--skip-baselines", "--out", str(scores)]
    with pytest.raises(ValueError, match="twice"):
        train_swarm.main([*argv, *kwargs])
    other = tmp_path / "other"
    shutil.copytree(run, other)
    argv = ["evaluate", *model, "--model", str(other), "--skip-baselines", "--episodes", "1"]
    assert train_swarm.main([*argv, "--out", str(scores), *kwargs]) == 0
    names = [r["name"] for r in json.loads(scores.read_text())["results"]]
    assert names == ["PPO (16 steps, seed 0; run)", "PPO (16 steps, seed 0; other)"]
    # a run trained on decisions of 3 intervals is scored one interval per step, holding them
    args = json.loads((other / "args.json").read_text())
    args["env_kwargs"]["decision_steps"] = 3
    (other / "args.json").write_text(json.dumps(args))
    argv = ["evaluate", "--model", str(other), "--skip-baselines", "--episodes", "1"]
    assert train_swarm.main([*argv, "--out", str(scores), *kwargs]) == 0
    actions = np.array(json.loads(scores.read_text())["results"][0]["trace"]["actions"])
    assert actions.shape == (6, 2, 4)  # six intervals, not six decisions
    for start in (0, 3):
        np.testing.assert_array_equal(actions[start : start + 3], actions[[start] * 3])
    assert not np.array_equal(actions[2], actions[3])


@pytest.mark.parametrize(
    "argv",
    [
        ["train", "-n", "0"],
        ["train", "--arenas", "0"],
        ["evaluate", "--episodes", "0"],
        ["evaluate", "--batch", "0"],
        ["evaluate", "--max-cycles", "0"],
    ],
)
def test_bad_arguments_are_refused(argv):
    with pytest.raises(SystemExit):
        train_swarm.parse_args(argv)


def test_the_committed_policies_act_in_the_env_they_were_trained_on():
    """agents/models/swarm_v0 (docs/agents.md's table): same env arguments, valid actions."""
    from stable_baselines3 import PPO

    from agents.evaluation import EvalConfig, run_env_kwargs
    from agents.evaluation import run as run_evaluation
    from agents.protocol import EvalProtocol

    folder = Path(__file__).resolve().parents[2] / "agents" / "models" / "swarm_v0"
    for seed in range(3):
        run = folder / f"ppo_seed{seed}"
        args = json.loads((run / "args.json").read_text())
        assert args["env_kwargs"] == train_swarm.DEFAULT_ENV_KWARGS
        assert args["seed"] == seed
        model = PPO.load(run / "model.zip", device="cpu")
        kwargs = run_env_kwargs(run, "swarm_v0", args["env_kwargs"])
        assert model.observation_space == swarm_v0.parallel_env(**kwargs).observation_space("x")
    config = EvalConfig(
        "swarm_v0",
        dict(train_swarm.DEFAULT_ENV_KWARGS),
        runs=[folder / f"ppo_seed{seed}" for seed in range(3)],
        protocol=EvalProtocol(1, 0, 1, max_steps=3),
        baselines=False,
    )
    for result in run_evaluation(config, log=lambda line: None)["results"]:
        assert 0.0 <= result["episodes"]["commanded_fraction"][0] <= 1.0
        assert (result["kind"], result["from_scratch"], result["teacher"]) == (
            "learned",
            True,
            None,
        )
