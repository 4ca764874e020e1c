"""agents/train_swarm.py: per-walker PPO on swarm_v0 through SuperSuit, and its baselines."""

from __future__ import annotations

import json

import matplotlib.image
import numpy as np
import pytest

from agents import train_swarm
from cilia_envs import swarm_v0
from cilia_envs.analysis.modes import Mode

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


def test_evaluation_against_a_direct_count_of_the_modes():
    got = train_swarm.evaluate(train_swarm.no_nudges(), SMALL, episodes=2, seed=5)
    for i, mode in enumerate(("translation", "rotation")):
        env = swarm_v0.parallel_env(**SMALL)
        env.reset(seed=5 + i, options={"target_mode": mode})
        fractions = []
        while env.agents:
            actions = dict.fromkeys(env.possible_agents, np.array([-0.5, 0, 0, 0], np.float32))
            *_, infos = env.step(actions)
            modes = [infos[a]["mode"] for a in env.possible_agents]
            wanted = (
                (Mode.TRANSLATION,)
                if mode == "translation"
                else (Mode.ROTATION_CW, Mode.ROTATION_CCW)
            )
            fractions.append(np.mean([m in wanted for m in modes]))
        assert got["episodes"]["commanded_fraction"][i] == pytest.approx(np.mean(fractions))
        by_mode = got["summary_by_mode"][mode]["commanded_fraction"]
        assert by_mode["n"] == 1
        assert by_mode["mean"] == pytest.approx(np.mean(fractions))
    assert got["summary"]["commanded_fraction"]["n"] == 2


def test_the_trace_is_the_scored_episode_step_by_step():
    policy = train_swarm.local_rule()
    score = train_swarm.evaluate(policy, SMALL, episodes=2, seed=7)
    for i, mode in enumerate(("translation", "rotation")):
        trace = train_swarm.trace_episode(policy, SMALL, seed=7 + i, target=mode)
        steps, walkers = SMALL["max_cycles"], SMALL["n_walkers"]
        assert trace["actions"].shape == (steps, walkers, 4)
        assert trace["in_target"].shape == (steps, walkers)
        np.testing.assert_allclose(trace["time"], 0.1 * np.arange(1, steps + 1))
        np.testing.assert_allclose(trace["gamma"], train_swarm.BASELINE_GAMMA)
        fraction = trace["in_target"].mean()
        assert trace["commanded_fraction"] == pytest.approx(fraction)
        assert score["episodes"]["commanded_fraction"][i] == pytest.approx(fraction)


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
    written = json.loads(scores.read_text())["scores"]
    assert set(written) == {"no_nudges", "local_rule", "ppo"}
    for score in written.values():
        assert all(0.0 <= f <= 1.0 for f in score["episodes"]["commanded_fraction"])
    model = ["--model", str(run / "model.zip")]
    argv = ["evaluate", *model, *model, "--skip-baselines", "--episodes", "1", "--out", str(scores)]
    assert train_swarm.main([*argv, *kwargs]) == 0
    assert set(json.loads(scores.read_text())["scores"]) == {"ppo[0] run", "ppo[1] run"}


@pytest.mark.parametrize(
    "argv", [["train", "-n", "0"], ["train", "--arenas", "0"], ["evaluate", "--episodes", "0"]]
)
def test_bad_arguments_are_refused(argv):
    with pytest.raises(SystemExit):
        train_swarm.parse_args(argv)


def test_the_committed_policies_act_in_the_env_they_were_trained_on():
    """agents/models/swarm_v0 (docs/agents.md's table): same env arguments, valid actions."""
    from stable_baselines3 import PPO

    folder = train_swarm.Path(__file__).resolve().parents[2] / "agents" / "models" / "swarm_v0"
    for seed in range(3):
        run = folder / f"ppo_seed{seed}"
        args = json.loads((run / "args.json").read_text())
        assert args["env_kwargs"] == train_swarm.DEFAULT_ENV_KWARGS
        assert args["seed"] == seed
        model = PPO.load(run / "model.zip", device="cpu")
        kwargs = {**args["env_kwargs"], "max_cycles": 3}
        assert model.observation_space == swarm_v0.parallel_env(**kwargs).observation_space("x")
        score = train_swarm.evaluate(train_swarm.sb3_policy(model), kwargs, 1, 0)
        assert 0.0 <= score["episodes"]["commanded_fraction"][0] <= 1.0
