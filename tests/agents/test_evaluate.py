"""agents/evaluate.py and agents/protocol.py: one evaluation loop, the meter chosen by the task."""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

from agents import evaluate, evaluation
from agents.baselines import ShakeWhileOffBand, local_rule, no_nudges, schedule_baseline, shared
from agents.protocol import (
    PLATE_MEASURES,
    SWARM_MEASURES,
    BandMeter,
    EvalProtocol,
    ModesMeter,
    MotionMeter,
    NoTaskMeter,
    ParallelEpisodes,
    PlateTrace,
    ShuttleMeter,
    SwarmModeMeter,
    VectorEpisodes,
    meter_for,
    run_episodes,
    trace_episodes,
)
from cilia_envs.envs.tasks import ModeSwitchTask, MotionSwitchTask, ShuttleTask, Task
from cilia_envs.schedules import Constant

MODELS = Path(__file__).resolve().parents[2] / "agents" / "models"
SWARM = {"n_walkers": 4, "shared_plate": True, "nudges": True}
PLATE = {"n_walkers": 3, "hold_min_s": 0.2, "hold_max_s": 0.4}


@dataclass
class _SlowerMotion(MotionSwitchTask):
    """A user's variant of the translate-or-spin task (metered as its base)."""


@dataclass
class _OwnTask(Task):
    """A user's task with no command."""


def test_the_task_type_chooses_the_meter_along_its_mro():
    for task, meter in (
        (ShuttleTask(), ShuttleMeter),
        (ModeSwitchTask(), ModesMeter),
        (MotionSwitchTask(), MotionMeter),
        (_SlowerMotion(), MotionMeter),
        (_OwnTask(), NoTaskMeter),
    ):
        assert meter_for(SimpleNamespace(task=task)) is meter


def test_every_env_family_gets_its_meter():
    for env_id, kwargs, meter in (
        ("CiliaWalker1D-v0", {}, ShuttleMeter),
        ("CiliaWalker2D-v0", {}, MotionMeter),
        ("CiliaWalker2D-v0", {"task": "modes_handed", "nudges": True}, ModesMeter),
        ("CiliaSingleCilium-v0", {}, ShuttleMeter),
        ("CiliaSwarm-v0", PLATE, BandMeter),
    ):
        episodes = VectorEpisodes(env_id, 1, kwargs)
        assert episodes.meter is meter, env_id
        episodes.close()
    assert ParallelEpisodes("swarm_v0", 1, SWARM).meter is SwarmModeMeter
    # the plate's passive task is the walkers' NoTask: return and vibration are scored
    passive = VectorEpisodes("CiliaSwarm-v0", 1, {**PLATE, "task": "none"})
    assert passive.meter is NoTaskMeter
    passive.close()
    with pytest.raises(ValueError, match="no meter for task 'none'"):
        ParallelEpisodes("swarm_v0", 1, {**SWARM, "task": "none"})


def _step(meter, active, reward, **info):
    meter.update(
        None,
        np.asarray(reward, float),
        {k: np.asarray(v) for k, v in info.items()},
        np.asarray(active),
    )


def test_band_meter_by_hand():
    """The command in force is the one reported before the step; ended episodes count nothing."""
    start = {"commanded_fraction": np.array([0.3, 0.5])}
    meter = BandMeter(2, 0.1, np.zeros((2, 13)), start, EvalProtocol())
    _step(
        meter,
        [1, 1],
        [-0.1, -0.2],
        spin_fraction=[0.4, 0.1],
        in_band=[True, False],
        gamma=[2.0, 4.0],
        commanded_fraction=[0.3, 0.5],
    )
    _step(
        meter,
        [1, 1],
        [-0.0, -0.1],
        spin_fraction=[0.3, 0.5],
        in_band=[True, True],
        gamma=[2.0, 6.0],
        commanded_fraction=[0.1, 0.5],
    )  # env 0's command changes after
    _step(
        meter,
        [1, 0],
        [-0.2, -9.0],
        spin_fraction=[0.3, 0.9],
        in_band=[False, False],
        gamma=[0.0, 6.0],
        commanded_fraction=[0.1, 0.5],
    )  # env 1 has ended
    out = meter.results()
    assert list(out) == list(PLATE_MEASURES)
    np.testing.assert_allclose(out["time_in_band"], [2 / 3, 1 / 2])
    np.testing.assert_allclose(out["mean_error"], [(0.1 + 0.0 + 0.2) / 3, (0.4 + 0.0) / 2])
    np.testing.assert_allclose(out["return"], [-0.3, -0.3])
    np.testing.assert_allclose(out["mean_gamma"], [4 / 3, 5.0])
    np.testing.assert_allclose(out["gamma_energy"], [0.8, (16 + 36) * 0.1])


def test_swarm_meter_by_hand():
    start = {"target": np.array([0, 1])}  # translation, rotation
    meter = SwarmModeMeter(2, 0.1, np.zeros((2, 3, 20)), start, EvalProtocol())
    hits = [
        [[True, False, False], [True, True, True]],
        [[True, True, False], [False, False, True]],
    ]
    rewards = [[[1.0, 2.0, 3.0], [0.0, 0.0, 3.0]], [[1.0, 1.0, 1.0], [6.0, 6.0, 6.0]]]
    for k, (hit, reward) in enumerate(zip(hits, rewards, strict=True)):
        active = np.array([True, k == 0])
        meter.update(None, np.array(reward), {"in_target": np.array(hit)}, active)
    out = meter.results()
    assert list(out) == list(SWARM_MEASURES)
    np.testing.assert_allclose(out["commanded_fraction"], [(1 / 3 + 2 / 3) / 2, 1.0])
    np.testing.assert_allclose(out["return"], [2.0 + 1.0, 1.0])
    assert out["commanded_fraction_translation"][0] == out["commanded_fraction"][0]
    assert math.isnan(out["commanded_fraction_translation"][1])
    assert math.isnan(out["commanded_fraction_rotation"][0])
    assert out["commanded_fraction_rotation"][1] == 1.0


def test_plate_loop_against_single_envs_stepped_by_hand():
    """The old plate loop's measures: one env, step by step, the command of the step before."""
    protocol = EvalProtocol(n_episodes=3, seed=40, batch=2, max_steps=8)  # batches 2 + 1
    got, trace = run_episodes(schedule_baseline(Constant(2.0)), "CiliaSwarm-v0", PLATE, protocol)
    assert isinstance(trace, PlateTrace)
    action = np.array([2 * 2.0 / 6 - 1], np.float32)
    for i in range(3):
        env = gym.make("CiliaSwarm-v0", max_episode_steps=8, **PLATE)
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


def test_swarm_loop_against_a_direct_count_of_the_modes():
    """swarm_v0 through the loop: the modes counted from the per-agent infos, by hand."""
    from cilia_envs import swarm_v0
    from cilia_envs.analysis.modes import Mode

    kwargs = {"n_walkers": 2, "shared_plate": True, "nudges": True}
    protocol = EvalProtocol(n_episodes=2, seed=5, batch=2, max_steps=4)
    got, trace = run_episodes(shared(no_nudges()), "swarm_v0", kwargs, protocol)
    wanted = {"translation": (Mode.TRANSLATION,), "rotation": (Mode.ROTATION_CW, Mode.ROTATION_CCW)}
    for i, mode in enumerate(("translation", "rotation")):
        env = swarm_v0.parallel_env(max_cycles=4, **kwargs)
        env.reset(seed=5 + i, options={"target_mode": mode})
        fractions, total = [], 0.0
        while env.agents:
            actions = dict.fromkeys(env.possible_agents, np.array([-0.5, 0, 0, 0], np.float32))
            _, rewards, _, _, infos = env.step(actions)
            modes = [infos[a]["mode"] for a in env.possible_agents]
            fractions.append(np.mean([m in wanted[mode] for m in modes]))
            total += np.mean(list(rewards.values()))
        assert got["commanded_fraction"][i] == pytest.approx(np.mean(fractions))
        assert got[f"commanded_fraction_{mode}"][i] == got["commanded_fraction"][i]
        assert got["return"][i] == pytest.approx(total)
    assert math.isnan(got["commanded_fraction_rotation"][0])
    assert trace.target == "translation"
    assert np.asarray(trace.actions).shape == (4, 2, 4)
    assert trace.commanded_fraction == pytest.approx(np.mean(trace.in_target))


def test_swarm_episodes_replay_whatever_the_batch():
    kwargs = {"n_walkers": 3, "shared_plate": True, "nudges": True}
    runs = [
        run_episodes(
            shared(local_rule()),
            "swarm_v0",
            kwargs,
            EvalProtocol(n_episodes=3, seed=11, batch=b, max_steps=6),
        )[0]
        for b in (1, 3)
    ]
    for key in SWARM_MEASURES:
        np.testing.assert_array_equal(runs[0][key], runs[1][key])
    traces = trace_episodes(
        shared(local_rule()), "swarm_v0", kwargs, EvalProtocol(3, 11, 1, max_steps=6), (0, 1)
    )
    assert [t.target for t in traces] == ["translation", "rotation"]
    assert traces[1].commanded_fraction == runs[0]["commanded_fraction"][1]
    with pytest.raises(ValueError, match="episodes must lie"):
        trace_episodes(shared(local_rule()), "swarm_v0", kwargs, EvalProtocol(3), (3,))


def test_the_committed_swarm_scores_re_score_bit_for_bit():
    """agents/models/swarm_v0/scores.json (the old train_swarm loop) from the one loop."""
    scores = json.loads((MODELS / "swarm_v0" / "scores.json").read_text())["scores"]
    protocol = EvalProtocol(n_episodes=2, seed=1_000_000, batch=2)
    got, _ = run_episodes(shared(no_nudges()), "swarm_v0", SWARM, protocol)
    for key in ("commanded_fraction", "return"):
        assert got[key].tolist() == scores["no_nudges"]["episodes"][key][:2]
    pytest.importorskip("stable_baselines3")
    run = MODELS / "swarm_v0" / "ppo_seed0"
    make = evaluation.model_policy(run, "swarm_v0", SWARM)
    kwargs = evaluation.run_env_kwargs(run, "swarm_v0", SWARM)  # its observation (0.1's)
    got, _ = run_episodes(make, "swarm_v0", kwargs, EvalProtocol(1, 1_000_000, 1))
    for key in ("commanded_fraction", "return"):
        assert got[key].tolist() == scores["ppo[0] ppo_seed0"]["episodes"][key][:1]


def test_the_episode_length_is_given_once():
    with pytest.raises(ValueError, match="give the episode length once"):
        VectorEpisodes("CiliaWalker1D-v0", 1, {"max_episode_steps": 5}, max_steps=6)
    with pytest.raises(ValueError, match="give the episode length once"):
        ParallelEpisodes("swarm_v0", 1, {"max_cycles": 5}, max_steps=6)
    assert VectorEpisodes("CiliaWalker1D-v0", 1, {"max_episode_steps": 5}, 5).max_steps == 5
    assert ParallelEpisodes("swarm_v0", 1, {}, max_steps=7).max_steps == 7
    with pytest.raises(ValueError, match="max_steps"):
        EvalProtocol(max_steps=0)
    assert "max_steps" not in EvalProtocol().to_dict()  # files before it compare equal
    assert EvalProtocol(max_steps=3).to_dict()["max_steps"] == 3


def test_plate_results_say_what_each_policy_is_and_how_it_was_trained():
    pytest.importorskip("stable_baselines3")
    runs = [MODELS / "CiliaSwarm-v0" / name for name in ("ppo_seed0", "ppo_warm_seed0")]
    config = evaluation.EvalConfig(
        env_id="CiliaSwarm-v0",
        env_kwargs={},
        runs=runs,
        protocol=EvalProtocol(n_episodes=2, seed=3, batch=2, max_steps=4),
        baseline_groups={
            "constant": {"constant Gamma = 4": schedule_baseline(Constant(4.0))},
            "feedback": {"shake": ShakeWhileOffBand.factory()},
        },
    )
    out = evaluation.run(config, log=lambda line: None)
    head = [(r["name"], r["kind"], r["from_scratch"], r["teacher"]) for r in out["results"]]
    assert head == [
        ("constant Gamma = 4", "open-loop", None, None),
        ("shake", "feedback", None, None),
        ("PPO (200,000 steps, seed 0; ppo_seed0)", "learned", True, None),
        (
            "PPO warm-started from shake-while-off-band (100,000 steps, seed 0; ppo_warm_seed0)",
            "learned",
            False,
            "shake-while-off-band",
        ),
    ]
    for result in out["results"]:
        assert list(result)[:4] == ["name", "kind", "from_scratch", "teacher"]
        assert list(result["summary"]) == list(PLATE_MEASURES)
        assert set(result["summary"]["time_in_band"]) == {"mean", "std", "ci95", "n"}
        assert result["summary"]["time_in_band"]["n"] == 2
        assert len(result["trace"]["gamma"]) == 4
    assert out["protocol"] == {
        "n_episodes": 2,
        "seed": 3,
        "batch": 2,
        "success_hold_s": 1.0,
        "max_steps": 4,
    }
    table = evaluation.format_table(out["results"])
    assert table.splitlines()[0] == (
        "| policy | time in band | mean \\|f - c\\| | return | Gamma energy (s) |"
    )
    assert table.count("\n") == 5
    with pytest.raises(ValueError, match="given twice"):
        evaluation.run(
            evaluation.EvalConfig("CiliaSwarm-v0", runs=[runs[0], runs[0]], baselines=False)
        )


def test_the_command_line_scores_swarm_v0_runs_and_baselines(tmp_path):
    pytest.importorskip("stable_baselines3")
    out = tmp_path / "swarm.json"
    argv = ["--env", "swarm_v0", "--env-kwargs", "n_walkers:4", "shared_plate:True",
            "nudges:True", "--runs", str(MODELS / "swarm_v0" / "ppo_seed1"), "--episodes", "2",
            "--batch", "2", "--max-steps", "3", "--out", str(out)]  # fmt: skip
    results = evaluate.main(argv)
    written = json.loads(out.read_text())
    assert written["results"] == json.loads(json.dumps(results["results"]))
    assert [(r["name"], r["kind"], r["from_scratch"]) for r in written["results"]] == [
        ("no nudges (Gamma = 1.5)", "open-loop", None),
        ("local rule (Gamma = 1.5)", "feedback", None),
        ("PPO (1,000,000 steps, seed 1; ppo_seed1)", "learned", True),
    ]
    assert all(list(r["summary"]) == list(SWARM_MEASURES) for r in written["results"])
    assert written["engine"] == {"scheme": "symplectic", "physics_dt": 0.005}
    with pytest.raises(ValueError, match="was trained on"):
        evaluate.main([*argv[:2], "--runs", argv[7], "--no-baselines", "--episodes", "1"])
    passive = evaluation.baseline_groups("swarm_v0", {"n_walkers": 2})  # no nudges: Gamma only
    assert list(passive) == ["no nudges"]
    got, _ = run_episodes(
        passive["no nudges"]["no nudges (Gamma = 1.5)"],
        "swarm_v0",
        {"n_walkers": 2},
        EvalProtocol(1, 0, 1, max_steps=2),
    )
    assert got["commanded_fraction"].shape == (1,)


def test_a_run_is_scored_with_only_the_interface_its_env_has():
    """A run from before 0.3 brings observe_mode=False; an env without that argument drops it."""
    run = MODELS / "CiliaSingleCilium-v0" / "ppo_warm_seed0"
    assert evaluation.trained_env_kwargs(run) == {"observe_mode": False}
    kwargs = evaluation.run_env_kwargs(run, "CiliaSingleCilium-v0", {})
    accepted = evaluation.env_arguments("CiliaSingleCilium-v0")
    assert ("observe_mode" in kwargs) == ("observe_mode" in accepted)
    gym.make("CiliaSingleCilium-v0", **kwargs).close()  # the env it is scored on exists
    swarm = MODELS / "swarm_v0" / "ppo_seed0"
    assert evaluation.run_record(swarm)["env"] == "swarm_v0"
    assert evaluation.run_record(swarm)["warm_start"] is None
    kwargs = evaluation.run_env_kwargs(swarm, "swarm_v0", {**SWARM, "max_cycles": 10})
    assert kwargs["max_cycles"] == 10  # the evaluation's length, not the training's
    with pytest.raises(FileNotFoundError, match="args"):
        evaluation.run_record(MODELS)


def test_a_swarm_run_brings_its_interface_and_leaves_its_decisions(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    trained = {**SWARM, "max_cycles": 100, "decision_steps": 5, "observe_mode": True}
    (run / "args.json").write_text(json.dumps({"env_kwargs": trained, "seed": 0, "n_timesteps": 1}))
    (run / "versions.json").write_text(json.dumps({"cilia_envs": "0.3.0"}))
    accepted = evaluation.env_arguments("swarm_v0")
    kwargs = evaluation.run_env_kwargs(run, "swarm_v0", {**SWARM, "observe_mode": False})
    assert kwargs == {**SWARM, **({"observe_mode": True} if "observe_mode" in accepted else {})}
    assert evaluation.run_name(evaluation.run_record(run), run.name) == "PPO (1 steps, seed 0; run)"
    with pytest.raises(ValueError, match="was trained on"):
        evaluation.run_env_kwargs(run, "swarm_v0", {**SWARM, "n_walkers": 3})


#: A quick command line: two groups of CiliaWalker1D-v0's baselines (one swept), 5 intervals.
QUICK = ["--env", "CiliaWalker1D-v0", "--env-kwargs", "max_episode_steps:5", "--episodes", "2",
         "--batch", "2", "--sweep-episodes", "1", "--gamma-step", "2.5", "--groups", "constant",
         "random"]  # fmt: skip


def test_the_progress_bar_counts_every_episode_on_a_terminal_only(capsys, monkeypatch):
    results = evaluate.main([*QUICK, "--progress"])
    out, err = capsys.readouterr()
    config = evaluation.EvalConfig(
        "CiliaWalker1D-v0",
        {"max_episode_steps": 5},
        protocol=EvalProtocol(2, batch=2, max_steps=None),
        sweep_episodes=1,
        gamma_step=2.5,
        groups=["constant", "random"],
    )
    total = evaluation.planned_episodes(config, evaluation.chosen_groups(config))
    assert total == 3 * 1 + 2 + 2  # three constants on a selection episode each, two winners
    assert f"{total}/{total}" in err
    assert "episode" in err
    table = evaluation.format_table(results["results"])
    assert out.endswith(table + "\n")
    assert "constant: best" in out  # the rows as they come, above the bar
    evaluate.main(QUICK)  # stdout is not a terminal here: no bar
    out, err = capsys.readouterr()
    assert "episode" not in err
    assert "constant: best" in out
    evaluate.main([*QUICK, "--quiet"])  # the table alone
    out, err = capsys.readouterr()
    assert (out, err) == (table + "\n", "")
    monkeypatch.setattr(sys.stdout, "isatty", lambda: True)
    evaluate.main(QUICK)  # a terminal: the bar
    assert f"{total}/{total}" in capsys.readouterr().err


def test_the_json_cites_the_version_the_commit_and_the_env_fingerprint(tmp_path):
    from cilia_envs import run_info

    out = tmp_path / "scores.json"
    evaluate.main([*QUICK, "--quiet", "--out", str(out)])
    written = json.loads(out.read_text())
    cited = run_info.provenance(
        {"env_id": "CiliaWalker1D-v0", "env_kwargs": {"max_episode_steps": 5}}
    )
    assert {k: written[k] for k in cited} == cited
    other = evaluate.main([*QUICK[:3], "max_episode_steps:6", *QUICK[4:], "--quiet"])
    assert other["config_fingerprint"] != written["config_fingerprint"]
