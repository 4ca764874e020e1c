"""agents/train.py --save-freq and --resume: checkpoints, and a stopped run continued to its budget.

A crash (an exception inside an update) and Ctrl-C (a ``KeyboardInterrupt`` there) are made
in-process by patching the algorithm's ``train``, so they fall at a known step: a PPO rollout
here is 2 sub-envs x 16 steps = 32 steps, followed by one gradient step (one epoch of one
batch), so a model's Adam step count is its number of updates.
"""

from __future__ import annotations

import csv
import json
import pickle
from pathlib import Path

import pytest
import yaml

from agents import train
from agents.script_errors import ScriptError

sb3 = pytest.importorskip("stable_baselines3")
from stable_baselines3.common.save_util import load_from_pkl, load_from_zip_file  # noqa: E402

ENV = "CiliaWalker1D-v0"
PPO_ENTRY = {
    "n_envs": 2,
    "n_timesteps": 256,
    "policy": "MlpPolicy",
    "n_steps": 16,
    "batch_size": 32,
    "n_epochs": 1,
}
SAC_ENTRY = {
    "n_envs": 2,
    "n_timesteps": 200,
    "policy": "MlpPolicy",
    "learning_starts": 50,
    "batch_size": 32,
    "buffer_size": 1000,
}


def _argv(tmp_path: Path, entry: dict, algo: str = "ppo") -> list[str]:
    conf = tmp_path / f"{algo}.yml"
    conf.write_text(yaml.safe_dump({ENV: entry}))
    return ["--algo", algo, "--env", ENV, "--conf-file", str(conf), "-f", str(tmp_path / "runs")]


def _fail_updates_from(monkeypatch, cls: type, steps: int, error: BaseException) -> None:
    """Make ``cls.train`` (one update) raise ``error`` once the model has ``steps`` steps."""
    original = cls.train

    def failing(self, *args, **kwargs):
        if self.num_timesteps >= steps:
            raise error
        return original(self, *args, **kwargs)

    monkeypatch.setattr(cls, "train", failing)


def _only_run(tmp_path: Path, algo: str = "ppo") -> Path:
    (folder,) = (tmp_path / "runs" / algo).iterdir()
    return folder


def _adam_steps(model_zip: Path) -> int:
    _, params, _ = load_from_zip_file(model_zip, device="cpu")
    return int(params["policy.optimizer"]["state"][0]["step"])


def _logged_steps(folder: Path) -> list[int]:
    with open(folder / "progress.csv", newline="") as f:
        return [int(float(row[train.LOGGED_STEPS])) for row in csv.DictReader(f)]


def test_a_crashed_run_resumes_from_its_checkpoint_with_its_optimizer(tmp_path, monkeypatch):
    argv = [*_argv(tmp_path, PPO_ENTRY), "--quiet", "--save-freq", "64"]
    with monkeypatch.context() as patch:
        _fail_updates_from(patch, sb3.PPO, 160, RuntimeError("the machine died"))
        with pytest.raises(RuntimeError, match="the machine died"):
            train.main(argv)
    folder = _only_run(tmp_path)
    assert (folder / "status.txt").read_text().startswith("failed: RuntimeError")
    assert not (folder / "model.zip").exists()
    # checkpoints at the rollouts starting at 64 and 128; only the latest is kept, nothing half
    assert [p.name for p in (folder / "checkpoints").iterdir()] == ["128"]
    checkpoint = train.latest_checkpoint(folder)
    state = json.loads((checkpoint / "state.json").read_text())
    assert state["timesteps"] == 128
    assert state["wall_s"] > 0
    assert _adam_steps(checkpoint / "model.zip") == 4  # the optimizer's state is in it
    assert yaml.safe_load((folder / "args.yml").read_text())["save_freq"] == 64

    assert train.main(["--resume", str(folder), "--quiet"]) == folder
    assert (folder / "status.txt").read_text() == "done after 256 steps (resumed from 128 steps)\n"
    model = sb3.PPO.load(folder / "model.zip", device="cpu")
    assert model.num_timesteps == 256
    assert (model.n_steps, model.batch_size) == (16, 32)  # the run's hyperparameters
    assert _adam_steps(folder / "model.zip") == 8  # 4 + 4: the optimizer went on, not anew
    # the rows the crashed part logged past the checkpoint (160) are gone, the rest goes on
    assert _logged_steps(folder) == list(range(32, 257, 32))
    timing = json.loads((folder / "timing.json").read_text())
    assert (timing["timesteps"], timing["resumed_from"]) == (256, 128)
    assert timing["wall_s"] > state["wall_s"]
    commands = (folder / "command.txt").read_text().splitlines()
    assert len(commands) == 2
    assert commands[1].endswith(f"--resume {folder} --quiet")
    cited = json.loads((folder / "provenance.json").read_text())
    assert [r["from_steps"] for r in cited["resumes"]] == [128]
    assert cited["resumes"][0]["config_fingerprint"] == cited["config_fingerprint"]
    with pytest.raises(ScriptError, match=r"the run is done \(256 of 256 steps\)"):
        train.main(["--resume", str(folder)])


def test_an_interrupted_run_resumes_from_its_model(tmp_path, monkeypatch):
    with monkeypatch.context() as patch:
        _fail_updates_from(patch, sb3.PPO, 96, KeyboardInterrupt())
        with pytest.raises(train.TrainingInterrupted, match="--resume"):
            train.main([*_argv(tmp_path, PPO_ENTRY), "--quiet"])
    folder = _only_run(tmp_path)
    assert (folder / "status.txt").read_text() == "interrupted after 96 steps\n"
    assert not (folder / "checkpoints").exists()
    assert _adam_steps(folder / "model.zip") == 2
    train.main(["--resume", str(folder), "--quiet"])
    assert (folder / "status.txt").read_text() == "done after 256 steps (resumed from 96 steps)\n"
    assert _adam_steps(folder / "model.zip") == 7  # 2 + the 5 rollouts from 96 to 256
    assert _logged_steps(folder) == list(range(32, 257, 32))


def test_vec_normalize_statistics_go_on_from_the_checkpoint(tmp_path, monkeypatch):
    entry = {**PPO_ENTRY, "vec_env_wrapper": "stable_baselines3.common.vec_env.VecNormalize"}
    with monkeypatch.context() as patch:
        _fail_updates_from(patch, sb3.PPO, 160, RuntimeError("crash"))
        with pytest.raises(RuntimeError):
            train.main([*_argv(tmp_path, entry), "--quiet", "--save-freq", "64"])
    folder = _only_run(tmp_path)
    with open(folder / "checkpoints" / "128" / "vecnormalize.pkl", "rb") as f:
        at_checkpoint = pickle.load(f).obs_rms.count
    assert 128 <= at_checkpoint < 140  # one observation per sub-env step, and the resets
    train.main(["--resume", str(folder), "--quiet"])
    with open(folder / "vecnormalize.pkl", "rb") as f:
        final = pickle.load(f).obs_rms.count
    assert final >= at_checkpoint + 128  # counted on from the checkpoint, not from zero


def test_sac_checkpoints_its_replay_buffer_and_resumes_with_it(tmp_path, monkeypatch):
    with monkeypatch.context() as patch:
        _fail_updates_from(patch, sb3.SAC, 150, RuntimeError("crash"))
        with pytest.raises(RuntimeError):
            train.main([*_argv(tmp_path, SAC_ENTRY, "sac"), "--quiet", "--save-freq", "64"])
    folder = _only_run(tmp_path, "sac")
    checkpoint = train.latest_checkpoint(folder)
    assert checkpoint.name == "128"
    assert load_from_pkl(checkpoint / "replay_buffer.pkl").size() == 64  # 128 steps, 2 sub-envs
    loaded = []
    original = sb3.SAC.load_replay_buffer

    def spy(self, path, *args, **kwargs):
        loaded.append(Path(path))
        return original(self, path, *args, **kwargs)

    monkeypatch.setattr(sb3.SAC, "load_replay_buffer", spy)
    train.main(["--resume", str(folder), "--quiet"])
    assert loaded == [checkpoint / "replay_buffer.pkl"]
    assert (folder / "status.txt").read_text() == "done after 200 steps (resumed from 128 steps)\n"


def test_dqn_checkpoints_its_replay_buffer_and_resumes_with_it(tmp_path, monkeypatch):
    entry = {
        **SAC_ENTRY,
        "target_update_interval": 50,
        "env_kwargs": {"gamma_levels": [0.0, 3.0, 6.0], "max_episode_steps": 20},
    }
    conf = tmp_path / "dqn.yml"
    conf.write_text(yaml.safe_dump({"CiliaWalker2D-v0": entry}))
    argv = ["--algo", "dqn", "--env", "CiliaWalker2D-v0", "--conf-file", str(conf)]
    with monkeypatch.context() as patch:
        _fail_updates_from(patch, sb3.DQN, 150, RuntimeError("crash"))
        with pytest.raises(RuntimeError):
            train.main([*argv, "-f", str(tmp_path / "runs"), "--quiet", "--save-freq", "64"])
    folder = _only_run(tmp_path, "dqn")
    checkpoint = train.latest_checkpoint(folder)
    assert checkpoint.name == "128"  # a rollout is train_freq 4 x 2 sub-envs = 8 steps
    assert load_from_pkl(checkpoint / "replay_buffer.pkl").size() == 64
    train.main(["--resume", str(folder), "--quiet"])
    assert (folder / "status.txt").read_text() == "done after 200 steps (resumed from 128 steps)\n"
    assert isinstance(sb3.DQN.load(folder / "model.zip", device="cpu"), sb3.DQN)


class _FakeModel:
    """What :func:`train.write_checkpoint` asks of a model; ``save`` may fail half-way."""

    replay_buffer = None

    def __init__(self, steps: int, fail: bool = False) -> None:
        self.num_timesteps = steps
        self.fail = fail

    def save(self, f) -> None:
        f.write(b"half a zip")
        if self.fail:
            raise KeyboardInterrupt

    def get_vec_normalize_env(self) -> None:
        return None


def test_a_checkpoint_or_file_cut_short_leaves_the_previous_one_whole(tmp_path):
    clock = {"wall_s": 1.0, "env_s": 0.5}
    first = train.write_checkpoint(_FakeModel(64), tmp_path, clock)
    assert first == tmp_path / "checkpoints" / "64"
    assert json.loads((first / "state.json").read_text()) == {"timesteps": 64, **clock}
    with pytest.raises(KeyboardInterrupt):
        train.write_checkpoint(_FakeModel(128, fail=True), tmp_path, clock)
    assert [p.name for p in (tmp_path / "checkpoints").iterdir()] == ["64"]
    (tmp_path / "checkpoints" / ".96.123.tmp").mkdir()  # a crash's leftover is not a checkpoint
    assert train.latest_checkpoint(tmp_path) == first
    target = tmp_path / "model.zip"
    target.write_bytes(b"the old model")
    with pytest.raises(KeyboardInterrupt):
        train.atomic_write(target, _FakeModel(0, fail=True).save)
    assert target.read_bytes() == b"the old model"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checkpoints", "model.zip"]


def test_resume_refuses_a_folder_with_nothing_to_resume(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    with pytest.raises(ScriptError, match="no such run folder"):
        train.resume_point(tmp_path / "missing")
    with pytest.raises(ScriptError, match=r"not a run folder of agents/train\.py"):
        train.resume_point(folder)
    spec = train.load_spec("ppo", ENV, n_timesteps=64)
    (folder / "config.yml").write_text(yaml.safe_dump(spec.to_yaml_dict()))
    (folder / "args.yml").write_text(yaml.safe_dump({"algo": "ppo", "env": ENV, "n_timesteps": 64}))
    with pytest.raises(ScriptError, match="nothing to resume from: no checkpoint"):
        train.resume_point(folder)
    (folder / "model.zip").write_bytes(b"cut short")  # unreadable: not a resume point
    with pytest.raises(ScriptError, match="nothing to resume from"):
        train.resume_point(folder)
