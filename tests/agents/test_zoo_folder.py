import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from agents.script_errors import ScriptError
from agents.zoo_folder import read_run, zoo_folder

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = ROOT / "agents" / "models" / "CiliaWalker2D-v0" / "ppo_seed0"


def test_layout_is_the_zoos(tmp_path):
    (log_path,) = zoo_folder([COMMITTED], tmp_path)
    assert log_path == tmp_path / "ppo" / "CiliaWalker2D-v0_1"
    assert (log_path / "CiliaWalker2D-v0.zip").read_bytes() == (
        COMMITTED / "model.zip"
    ).read_bytes()
    hyperparams = yaml.safe_load((log_path / "CiliaWalker2D-v0" / "config.yml").read_text())
    assert hyperparams == read_run(COMMITTED)[1]
    assert hyperparams["n_envs"] > 0
    with pytest.raises(ScriptError, match=r"RUN \S+: not a run folder \(no args\.yml"):
        read_run(tmp_path / "ppo")  # a folder, but no run's


def _zoo_folder(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    """``python agents/zoo_folder.py ARGS`` in ``cwd``, as a user runs it."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1"}
    command = [sys.executable, str(ROOT / "agents" / "zoo_folder.py"), *args]
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=120)


def _one_line(done: subprocess.CompletedProcess, expected: str) -> None:
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("agents/zoo_folder.py: error: "), line
    assert expected in line, line


def _copy_run(to: Path, *names: str) -> Path:
    to.mkdir()
    for name in names:
        shutil.copyfile(COMMITTED / name, to / name)
    return to


@pytest.mark.parametrize(
    ("run", "expected"),
    [
        ("no-run", "RUN no-run: no such run folder"),
        ("empty", "RUN empty: not a run folder (no args.yml of agents/train.py or args.json"),
        ("unfinished", "RUN unfinished: no model.zip (the run never finished"),
        ("no_config", "RUN no_config: not a run folder of agents/train.py (no config.yml; it "),
        ("bad_yaml", "RUN bad_yaml: cannot read config.yml ("),
        ("other_env", "RUN other_env: config.yml has no entry for 'CiliaWalker2D-v0' (it has"),
    ],
)
def test_a_bad_run_folder_is_one_line_and_nothing_is_copied(tmp_path, run, expected):
    (tmp_path / "empty").mkdir()
    _copy_run(tmp_path / "unfinished", "args.yml", "config.yml")
    _copy_run(tmp_path / "no_config", "args.yml", "model.zip")
    _copy_run(tmp_path / "bad_yaml", "args.yml", "model.zip")
    (tmp_path / "bad_yaml" / "config.yml").write_text("a: [unclosed\n")
    _copy_run(tmp_path / "other_env", "args.yml", "model.zip")
    (tmp_path / "other_env" / "config.yml").write_text(yaml.safe_dump({"CiliaWalker1D-v0": {}}))
    # a good run first: nothing of it is copied either, as the second is refused
    _one_line(_zoo_folder(tmp_path, str(COMMITTED), run, "--out", "zoo"), expected)
    assert not (tmp_path / "zoo").exists()


def test_an_out_that_holds_the_experiment_or_cannot_be_made_is_one_line(tmp_path):
    assert _zoo_folder(tmp_path, str(COMMITTED), "--out", "zoo").returncode == 0
    before = sorted(p.relative_to(tmp_path) for p in (tmp_path / "zoo").rglob("*"))
    done = _zoo_folder(tmp_path, str(COMMITTED), "--out", "zoo")
    _one_line(done, "--out zoo: zoo/ppo/CiliaWalker2D-v0_1 exists already")
    assert sorted(p.relative_to(tmp_path) for p in (tmp_path / "zoo").rglob("*")) == before
    (tmp_path / "a_file").write_text("")
    _one_line(_zoo_folder(tmp_path, str(COMMITTED), "--out", "a_file/zoo"), "a_file is a file")
    if Path("/proc/self").is_dir():  # refused even to root
        done = _zoo_folder(tmp_path, str(COMMITTED), "--out", "/proc/zoo")
        _one_line(done, "--out /proc/zoo: cannot be made")


def test_debug_shows_the_traceback(tmp_path):
    done = _zoo_folder(tmp_path, "no-run", "--out", "zoo", "--debug")
    assert done.returncode == 1
    assert "Traceback" in done.stderr
    assert "ScriptError: RUN no-run: no such run folder" in done.stderr


def test_rl_zoo3_enjoy_runs_a_committed_model(tmp_path):
    pytest.importorskip("rl_zoo3", reason="the rl extra is not installed")
    zoo_folder([COMMITTED], tmp_path / "zoo")
    # a cache of its own: the suite's many processes compile the same kernels side by side,
    # and a shared cache has been seen to hand this process a crashing entry (the closing
    # note of 0.2's first stop; open)
    env = {
        **os.environ,
        "PYTHONPATH": str(ROOT),
        "NUMBA_NUM_THREADS": "1",
        "NUMBA_CACHE_DIR": str(tmp_path / "numba"),
    }
    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.enjoy",
        "--gym-packages",
        "cilia_envs",
        "--env",
        "CiliaWalker2D-v0",
        "--algo",
        "ppo",
        "-f",
        str(tmp_path / "zoo"),
        "--exp-id",
        "1",
        "-n",
        "20",
        "--no-render",
    ]
    done = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "CiliaWalker2D-v0.zip" in done.stdout
