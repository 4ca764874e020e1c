import inspect
import json
import sys

import numpy as np
import pytest
import yaml

from agents import evaluate, evaluation, train
from agents.run_spec import (
    HYPERPARAMS_DIR,
    RUN_KEYS,
    load_hyperparams,
    parse_env_kwargs,
    read_file,
)
from cilia_envs.errors import DependencyNotInstalled

FILES = sorted(HYPERPARAMS_DIR.glob("*.yml"))
#: (file, algorithm, env id) of every entry: ``ppo.yml``, ``sac.yml``, ``dqn.yml`` and variants
#: such as ``ppo_warm.yml`` (the algorithm is the name before the first underscore).
ENTRIES = [(f, f.stem.split("_")[0], env_id) for f in FILES for env_id in read_file(f)]
SHORT = ["--env-kwargs", "max_episode_steps:20"]
#: Tiny settings that make a run take seconds (same keys as the real entries).
TINY = {
    "ppo": {"n_envs": 2, "n_timesteps": 128, "n_steps": 32, "batch_size": 32, "n_epochs": 1},
    "sac": {
        "n_envs": 2,
        "n_timesteps": 200,
        "learning_starts": 50,
        "batch_size": 32,
        "buffer_size": 1000,
    },
    "dqn": {
        "n_envs": 2,
        "n_timesteps": 200,
        "learning_starts": 50,
        "batch_size": 32,
        "buffer_size": 1000,
        "target_update_interval": 50,
    },
}
#: Env arguments an algorithm needs (given to the training and the scoring alike): DQN a
#: Discrete action.
NEEDS = {"dqn": ["gamma_levels:[0.0, 3.0, 6.0]"]}


def test_every_file_has_ppo_and_sac_entries_for_the_walkers():
    assert {"ppo", "sac", "dqn"} <= {f.stem for f in FILES}
    assert {a for _, a, _ in ENTRIES} == {"ppo", "sac", "dqn"}
    for algo in ("ppo", "sac"):
        walkers = {e for f, a, e in ENTRIES if f.stem == algo}
        assert {"CiliaWalker1D-v0", "CiliaWalker2D-v0"} <= walkers
    # DQN needs a Discrete action (Gamma levels); each entry has its PPO recipe's interface
    dqn_envs = {e for f, a, e in ENTRIES if f.stem == "dqn"}
    assert "CiliaWalker2D-v0" in dqn_envs
    for env_id in dqn_envs:
        dqn, ppo = (read_file(HYPERPARAMS_DIR / f"{a}.yml")[env_id] for a in ("dqn", "ppo"))
        assert dqn["env_kwargs"]["gamma_levels"], env_id
        assert dqn["env_kwargs"] == ppo["env_kwargs"], env_id


@pytest.mark.parametrize(("path", "algo", "env_id"), ENTRIES)
def test_entries_load_and_split(path, algo, env_id):
    entry_kwargs = read_file(path)[env_id].get("env_kwargs", {})
    spec = load_hyperparams(algo, env_id, path, env_kwargs={"nudges": True}, n_timesteps=10)
    assert spec.n_timesteps == 10
    assert spec.env_kwargs == {**entry_kwargs, "nudges": True}  # the command line's win
    assert spec.n_envs >= 1
    assert not set(RUN_KEYS) & set(spec.algo_kwargs)
    assert yaml.safe_load(yaml.safe_dump(spec.to_yaml_dict()))[env_id]["n_envs"] == spec.n_envs


@pytest.mark.parametrize(("path", "algo", "env_id"), ENTRIES)
def test_entries_are_constructor_arguments(path, algo, env_id):
    pytest.importorskip("stable_baselines3")
    params = inspect.signature(train.algorithm_class(algo)).parameters
    assert set(load_hyperparams(algo, env_id, path).algo_kwargs) <= set(params)


@pytest.mark.parametrize(("path", "algo", "env_id"), ENTRIES)
def test_rl_zoo3_reads_the_entries(path, algo, env_id, tmp_path):
    zoo = pytest.importorskip("rl_zoo3.exp_manager")
    import argparse

    manager = zoo.ExperimentManager(
        argparse.Namespace(),
        algo,
        env_id,
        str(tmp_path),
        config=str(path),
        verbose=0,
    )
    hyperparams, _ = manager.read_hyperparameters()
    left, *_ = manager._preprocess_hyperparams(hyperparams)
    assert manager.n_envs == load_hyperparams(algo, env_id, path).n_envs
    params = inspect.signature(train.algorithm_class(algo)).parameters
    assert set(left) <= set(params)


def test_bad_entries_are_rejected(tmp_path):
    path = tmp_path / "x.yml"
    path.write_text(
        "A-v0:\n  n_timesteps: 10\n  normalize: true\nB-v0:\n  n_envs: 2\n"
        "C-v0:\n  n_timesteps: 10\n  learning_rate: lin_3e-4\n"
    )
    with pytest.raises(ValueError, match="normalize"):
        load_hyperparams("ppo", "A-v0", path)
    with pytest.raises(ValueError, match="n_timesteps"):
        load_hyperparams("ppo", "B-v0", path)
    with pytest.raises(ValueError, match="schedule"):
        load_hyperparams("ppo", "C-v0", path)
    with pytest.raises(KeyError, match="D-v0"):
        load_hyperparams("ppo", "D-v0", path)
    with pytest.raises(ValueError, match="key:value"):
        parse_env_kwargs(["nudges"])
    assert parse_env_kwargs(["nudges:True", "gamma_max:5"]) == {"nudges": True, "gamma_max": 5}


def test_missing_sb3_names_the_extra_and_baselines_need_neither(monkeypatch):
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)
    monkeypatch.setitem(sys.modules, "torch", None)
    with pytest.raises(DependencyNotInstalled, match=r"cilia-envs\[rl\]"):
        train.algorithm_class("ppo")
    argv = [
        "--env",
        "CiliaWalker1D-v0",
        "--env-kwargs",
        "max_episode_steps:5",
        "--episodes",
        "1",
        "--batch",
        "1",
        "--sweep-episodes",
        "1",
    ]
    results = evaluate.main(argv)
    assert results["selection"]["constant"]["best"].startswith("constant")


def timing_steps(folder):
    """The step count a run folder's ``timing.json`` records."""
    return json.loads((folder / "timing.json").read_text())["timesteps"]


@pytest.mark.parametrize("algo", ["ppo", "sac", "dqn"])
def test_smoke_train_then_evaluate(algo, tmp_path, monkeypatch, capsys):
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("tensorboard")
    conf = tmp_path / f"{algo}.yml"
    conf.write_text(yaml.safe_dump({"CiliaWalker2D-v0": TINY[algo]}))
    argv = [
        "--algo",
        algo,
        "--env",
        "CiliaWalker2D-v0",
        "--conf-file",
        str(conf),
        "-f",
        str(tmp_path / "runs"),
        "--quiet",
        "--seed",
        "3",
        *SHORT,
        *NEEDS.get(algo, []),
    ]
    folder = train.main(argv)
    for name in (
        "config.yml",
        "args.yml",
        "command.txt",
        "versions.yml",
        "provenance.json",
        "progress.csv",
        "monitor.csv",
        "model.zip",
        "timing.json",
    ):
        assert (folder / name).is_file(), name
    assert list(folder.glob("events.out.tfevents.*"))
    args = yaml.safe_load((folder / "args.yml").read_text())
    assert args["seed"] == 3
    needs = parse_env_kwargs(NEEDS.get(algo, []))
    assert args["env_kwargs"] == {"max_episode_steps": 20, **needs}
    assert "--conf-file" in (folder / "command.txt").read_text()
    assert yaml.safe_load((folder / "versions.yml").read_text())["stable-baselines3"]
    cited = json.loads((folder / "provenance.json").read_text())
    assert set(cited) == {"cilia_envs_version", "git_commit", "config_fingerprint"}
    assert (folder / "status.txt").read_text() == f"done after {timing_steps(folder)} steps\n"
    timing = json.loads((folder / "timing.json").read_text())
    assert timing["timesteps"] >= TINY[algo]["n_timesteps"]
    assert 0 < timing["env_fraction"] < 1

    out = tmp_path / "eval.json"
    results = evaluate.main(
        [
            "--env",
            "CiliaWalker2D-v0",
            *SHORT,
            *NEEDS.get(algo, []),
            "--runs",
            str(folder),
            "--episodes",
            "2",
            "--batch",
            "2",
            "--no-baselines",
            "--out",
            str(out),
        ]
    )
    assert "| PPO" in capsys.readouterr().out or algo != "ppo"
    (result,) = results["results"]
    assert result["name"].startswith(algo.upper())
    assert result["summary"]["return"]["n"] == 2
    # NaN (switch measures without a command change) compares equal here, as it should
    np.testing.assert_equal(
        json.loads(out.read_text())["results"][0]["episodes"], result["episodes"]
    )
    assert results["engine"] == {"scheme": "heun", "physics_dt": 0.01}  # the env's default
    # the run and its scores on the same env arguments cite the same configuration
    assert results["config_fingerprint"] == cited["config_fingerprint"]
    with pytest.raises(ValueError, match="trained on"):
        evaluation.model_policy(folder, "CiliaWalker2D-v0", {"nudges": True})
    # the engine may differ from the training's: the same policy, scored on other physics
    euler = {**args["env_kwargs"], "scheme": "euler", "physics_dt": 0.005}
    assert callable(evaluation.model_policy(folder, "CiliaWalker2D-v0", euler))
    assert evaluation.engine_of("CiliaWalker2D-v0", euler) == {
        "scheme": "euler",
        "physics_dt": 0.005,
    }


def test_evaluate_script_scores_every_baseline_group(tmp_path):
    results = evaluate.main(
        [
            "--env",
            "CiliaWalker2D-v0",
            "--env-kwargs",
            "nudges:True",
            "task:modes_handed",
            "max_episode_steps:10",
            "--episodes",
            "2",
            "--batch",
            "2",
            "--sweep-episodes",
            "1",
        ]
    )
    names = [r["name"] for r in results["results"]]
    assert set(results["selection"]) == {"constant", "pulse train"}
    assert results["selection"]["constant"]["best"] in names
    assert any(n.startswith("random") for n in names)
    assert any(n.startswith("ramp") for n in names)
    assert any("feedback" in n for n in names)
    assert any("torque" in n for n in names)
    assert len(names) == 6
    table = evaluation.format_table(results["results"])
    assert table.count("\n") == len(names) + 1


def test_the_motion_task_baselines_and_their_kinds():
    argv = [
        "--env",
        "CiliaWalker2D-v0",
        "--env-kwargs",
        "max_episode_steps:10",
        "--episodes",
        "2",
        "--batch",
        "2",
        "--sweep-episodes",
        "1",
        "--gamma-step",
        "2.5",
    ]
    results = evaluate.main(argv)
    assert set(results["selection"]) == {
        "constant",
        "pulse train",
        "quench train",
        "feedback",
        "timed feedback",
    }
    kinds = {r["name"]: r["kind"] for r in results["results"]}
    assert kinds[results["selection"]["quench train"]["best"]] == "open-loop"
    assert kinds[results["selection"]["feedback"]["best"]] == "feedback"
    assert results["selection"]["feedback"]["best"].startswith("shake while the motion is wrong")
    assert sorted(set(kinds.values())) == ["feedback", "open-loop"]
    only = evaluate.main([*argv, "--groups", "feedback"])
    assert [r["kind"] for r in only["results"]] == ["feedback"]
    with pytest.raises(ValueError, match="unknown baseline group"):
        evaluate.main([*argv, "--groups", "feedbak"])


def test_a_vec_env_wrapper_entry_wraps_the_training_env(tmp_path):
    path = tmp_path / "x.yml"
    path.write_text(
        yaml.safe_dump(
            {
                "CiliaWalker2D-v0": {
                    "n_timesteps": 10,
                    "n_envs": 2,
                    "vec_env_wrapper": {"agents.wrappers.ActionRepeat": {"repeat": 4}},
                }
            }
        )
    )
    spec = load_hyperparams("ppo", "CiliaWalker2D-v0", path)
    assert spec.vec_env_wrapper == {"agents.wrappers.ActionRepeat": {"repeat": 4}}
    assert "vec_env_wrapper" not in spec.algo_kwargs
    assert spec.to_yaml_dict()["CiliaWalker2D-v0"]["vec_env_wrapper"] == spec.vec_env_wrapper
    from cilia_envs.envs.sb3 import make_sb3_vec_env

    wrapped = spec.wrap(make_sb3_vec_env("CiliaWalker2D-v0", 2, 0, monitor=False))
    assert type(wrapped).__name__ == "ActionRepeat"
    assert wrapped.repeat == 4
    path.write_text(yaml.safe_dump({"A-v0": {"n_timesteps": 1, "vec_env_wrapper": [1, 2]}}))
    with pytest.raises(ValueError, match="vec_env_wrapper"):
        load_hyperparams("ppo", "A-v0", path)


def _run_folder(tmp_path, version, env_kwargs, env="CiliaWalker2D-v0"):
    run = tmp_path / f"run_{version}"
    run.mkdir()
    args = {"algo": "ppo", "env": env, "seed": 0, "env_kwargs": env_kwargs}
    (run / "args.yml").write_text(yaml.safe_dump(args))
    if version is not None:
        (run / "versions.yml").write_text(yaml.safe_dump({"cilia_envs": version}))
    return run


def test_a_run_trained_before_a_changed_default_is_scored_with_the_old_one(tmp_path):
    from agents.run_spec import trained_env_kwargs

    assert trained_env_kwargs(_run_folder(tmp_path, "0.1.0", {})) == {"observe_mode": False}
    assert trained_env_kwargs(_run_folder(tmp_path, None, {"nudges": True})) == {
        "observe_mode": False,
        "nudges": True,
    }
    given = {"observe_mode": True, "decision_steps": 10}
    assert trained_env_kwargs(_run_folder(tmp_path, "0.2.9", given)) == given  # as recorded
    assert trained_env_kwargs(_run_folder(tmp_path, "0.3.0", {})) == {}


def test_a_run_is_scored_with_its_interface_and_one_interval_per_step(tmp_path):
    pytest.importorskip("stable_baselines3")
    from agents.evaluation import run_env_kwargs

    levels = [0.0, 3.0, 6.0]
    trained = {"gamma_levels": levels, "decision_steps": 10, "max_episode_steps": 600}
    run = _run_folder(tmp_path, "0.3.0", trained)
    kwargs = run_env_kwargs(run, "CiliaWalker2D-v0", {"scheme": "euler", "physics_dt": 0.005})
    assert kwargs == {"gamma_levels": levels, "scheme": "euler", "physics_dt": 0.005}
    with pytest.raises(ValueError, match="was trained on"):
        run_env_kwargs(run, "CiliaWalker2D-v0", {"gamma_cost": 0.5})
    with pytest.raises(ValueError, match="was trained on"):
        run_env_kwargs(run, "CiliaWalker1D-v0", {})
