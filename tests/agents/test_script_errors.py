"""The agents/ scripts in real processes: a bad argument is one line on stderr and status 2.

Each case runs ``agents/train.py``, ``agents/evaluate.py`` or ``agents/train_swarm.py`` as a
user would (``python agents/<script>.py ...`` from a scratch folder) and checks the status, that
stderr is one line naming the problem, that there is no traceback (``--debug`` shows one) and
that nothing was created.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
SWARM_ARGS = {"env_kwargs": {"n_walkers": 4, "shared_plate": True, "nudges": True}}


def _run(cwd: Path, script: str, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1"}
    command = [sys.executable, str(ROOT / "agents" / script), *args]
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def _refused(done: subprocess.CompletedProcess, script: str, *words: str) -> str:
    """The one line of a refusal; asserts its status, its form and that it names ``words``."""
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith(f"agents/{script}: error: ")
    for word in words:
        assert word in line
    return line


@pytest.fixture(scope="module")
def models(tmp_path_factory) -> dict[str, Path]:
    """Run folders holding a CiliaWalker1D-v0 policy as their ``model.zip``.

    ``"2d"`` claims to be a CiliaWalker2D-v0 run of agents/train.py, ``"swarm"`` a swarm_v0
    run of agents/train_swarm.py.
    """
    sb3 = pytest.importorskip("stable_baselines3")
    from cilia_envs.envs.sb3 import make_sb3_vec_env

    root = tmp_path_factory.mktemp("models")
    model = sb3.PPO("MlpPolicy", make_sb3_vec_env("CiliaWalker1D-v0", 1, 0), device="cpu")
    folders = {"2d": root / "walker2d_run", "swarm": root / "swarm_run"}
    for folder in folders.values():
        folder.mkdir()
        model.save(folder / "model.zip")
    record = {"seed": 0, "n_timesteps": 1}
    args = {"algo": "ppo", "env": "CiliaWalker2D-v0", "env_kwargs": {}, **record}
    (folders["2d"] / "args.yml").write_text(yaml.safe_dump(args))
    (folders["swarm"] / "args.json").write_text(json.dumps({**SWARM_ARGS, **record}))
    return folders


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (
            ["--algo", "ppo", "--env", "CiliaWalker9D-v0", "-f", "runs"],
            ["--env CiliaWalker9D-v0: unknown env id; one of CiliaWalker1D-v0"],
        ),
        (
            ["--algo", "ppo", "--env", "CiliaWalker1D-v0", "--conf-file", "no.yml", "-f", "runs"],
            ["--conf-file no.yml: no such file"],
        ),
        (
            ["--algo", "ppo", "--env", "CiliaWalker1D-v0", "-f", "a_file/runs"],
            ["-f/--log-folder a_file/runs: a_file is a file, not a folder"],
        ),
        (
            ["--algo", "ppo", "--env", "CiliaWalker1D-v0", "--env-kwargs", "colour:3"],
            ["--env-kwargs: CiliaWalker1D-v0 has no argument(s) colour; it takes", "gamma_max"],
        ),
        (
            ["--algo", "ppo", "--env", "CiliaWalker1D-v0", "--env-kwargs", "gamma_max:-1"],
            ["--env-kwargs gamma_max:-1: CiliaWalker1D-v0 refuses them: gamma_max must be"],
        ),
        (["--resume", "runs/nothing"], ["--resume runs/nothing: no such run folder"]),
    ],
)
def test_train_refuses_before_any_run_folder(tmp_path, args, words):
    (tmp_path / "a_file").write_text("")
    _refused(_run(tmp_path, "train.py", *args), "train.py", *words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_train_refuses_a_log_folder_it_cannot_write(tmp_path):
    if os.geteuid() != 0:
        (tmp_path / "locked").mkdir(mode=0o500)
        done = _run(
            tmp_path, "train.py", "--algo", "ppo", "--env", "CiliaWalker1D-v0", "-f", "locked"
        )
        _refused(done, "train.py", "-f/--log-folder locked", "permission denied")
    if Path("/proc/self").is_dir():  # refused even to root, whatever its permission bits say
        args = ["--algo", "ppo", "--env", "CiliaWalker1D-v0", "-f", "/proc/cilia_runs"]
        _refused(_run(tmp_path, "train.py", *args), "train.py", "/proc/cilia_runs: cannot be made")


def test_train_refuses_to_resume_a_run_with_nothing_saved(tmp_path):
    run = tmp_path / "run"  # what a run that crashed before its first checkpoint leaves
    run.mkdir()
    (run / "config.yml").write_text(yaml.safe_dump({"CiliaWalker1D-v0": {"n_timesteps": 64}}))
    args = {"algo": "ppo", "env": "CiliaWalker1D-v0", "seed": 0, "n_timesteps": 64}
    (run / "args.yml").write_text(yaml.safe_dump(args))
    (run / "status.txt").write_text("failed: RuntimeError: crash\n")
    done = _run(tmp_path, "train.py", "--resume", "run")
    _refused(done, "train.py", "--resume run: nothing to resume from", "--save-freq")
    assert sorted(p.name for p in run.iterdir()) == ["args.yml", "config.yml", "status.txt"]


def test_debug_shows_the_traceback(tmp_path):
    done = _run(tmp_path, "train.py", "--algo", "ppo", "--env", "Nope-v0", "--debug")
    assert done.returncode == 1
    assert "Traceback" in done.stderr
    assert "ScriptError: --env Nope-v0: unknown env id" in done.stderr


def test_evaluate_refuses_bad_arguments_before_any_episode(tmp_path, models):
    (tmp_path / "out").mkdir()
    cases = [
        (["--env", "Nope-v0"], ["--env Nope-v0: unknown env id", "swarm_v0"]),
        (["--env", "swarm_v0", "--env-kwargs", "n_walkers:0"], ["swarm_v0 refuses them"]),
        (["--env", "CiliaWalker2D-v0", "--runs", "gone"], ["--runs gone: no such run folder"]),
        (["--env", "CiliaWalker2D-v0", "--out", "out"], ["--out out: it is a folder"]),
        (
            ["--env", "CiliaWalker2D-v0", "--runs", str(models["2d"])],
            ["does not fit CiliaWalker2D-v0", "shape (3,)", "a model trained on another env"],
        ),
    ]
    for args, words in cases:
        _refused(_run(tmp_path, "evaluate.py", *args), "evaluate.py", *words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_train_swarm_refuses_bad_arguments_before_anything_runs(tmp_path, models):
    (tmp_path / "a_file").write_text("")
    cases = [
        (["evaluate", "--model", "gone/model.zip"], ["--model gone/model.zip: no such run folder"]),
        (
            ["evaluate", "--model", str(models["swarm"]), "--skip-baselines"],
            ["does not fit swarm_v0", "a model trained on another env"],
        ),
        (["evaluate", "--model", str(models["2d"])], ["was trained on CiliaWalker2D-v0"]),
        (["train", "--out", "a_file"], ["--out a_file: it is a file, not a folder"]),
    ]
    for args, words in cases:
        _refused(_run(tmp_path, "train_swarm.py", *args), "train_swarm.py", *words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_the_one_handler_turns_user_errors_into_one_line(capsys):
    from agents.script_errors import ScriptError, run_main

    def main(argv):
        if argv[0] == "refuse":
            raise ScriptError("--x 3: too big\n  at most 2")
        if argv[0] == "stop":
            raise KeyboardInterrupt
        if argv[0] == "bug":
            raise TypeError("a bug")
        return 7 if argv[0] == "seven" else {"results": []}

    assert run_main(main, "agents/x.py", ["refuse"]) == 2
    assert capsys.readouterr().err == "agents/x.py: error: --x 3: too big; at most 2\n"
    assert run_main(main, "agents/x.py", ["stop"]) == 130
    assert capsys.readouterr().err == "agents/x.py: interrupted\n"
    assert run_main(main, "agents/x.py", ["seven"]) == 7
    assert run_main(main, "agents/x.py", ["done"]) == 0
    with pytest.raises(TypeError):  # not the user's mistake: the traceback
        run_main(main, "agents/x.py", ["bug"])
    with pytest.raises(ScriptError):
        run_main(main, "agents/x.py", ["refuse", "--debug"])


def test_a_run_folder_must_hold_its_record_and_its_model(tmp_path):
    from agents.script_errors import ScriptError, check_run_folder

    run = tmp_path / "run"
    run.mkdir()
    with pytest.raises(ScriptError, match="run: not a run folder"):
        check_run_folder(run, "--runs")
    (run / "args.yml").write_text("{}")
    with pytest.raises(ScriptError, match=r"no model\.zip .*--resume"):
        check_run_folder(run, "--runs")
    (run / "model.zip").write_bytes(b"")
    assert check_run_folder(run, "--runs") == run
    assert check_run_folder(run / "model.zip", "--model") == run
    with pytest.raises(ScriptError, match=r"args\.yml: a file; give a run folder"):
        check_run_folder(run / "args.yml", "--model")
