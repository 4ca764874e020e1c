"""agents/train.py in a real process: bad arguments refused early, Ctrl-C keeps the model."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.processes import default_sigint

ROOT = Path(__file__).resolve().parents[2]
ENTRY = """CiliaWalker1D-v0:
  n_envs: 2
  n_timesteps: !!float 1e9
  policy: 'MlpPolicy'
  n_steps: 16
  batch_size: 32
  n_epochs: 1
"""


def _train(tmp_path: Path, *args: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1"}
    command = [sys.executable, str(ROOT / "agents" / "train.py"), "--algo", "ppo", *args]
    return subprocess.Popen(
        command,
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=default_sigint,
    )


def test_a_negative_budget_is_refused_before_any_folder(tmp_path):
    proc = _train(tmp_path, "--env", "CiliaWalker1D-v0", "-n", "-5", "-f", "runs")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2
    assert "-n/--n-timesteps must be at least 1, got -5" in err
    assert not (tmp_path / "runs").exists()


def test_ctrl_c_saves_the_model_and_marks_the_folder(tmp_path):
    pytest.importorskip("stable_baselines3")
    conf = tmp_path / "tiny.yml"
    conf.write_text(ENTRY)
    proc = _train(
        tmp_path, "--env", "CiliaWalker1D-v0", "--conf-file", str(conf), "-f", "runs", "--quiet"
    )
    deadline = time.monotonic() + 240
    progress = None
    while time.monotonic() < deadline and proc.poll() is None:  # wait for a logged rollout
        found = list((tmp_path / "runs").glob("ppo/*/progress.csv"))
        if found and len(found[0].read_text().splitlines()) >= 2:
            progress = found[0]
            break
        time.sleep(0.5)
    assert progress is not None, "training never logged a rollout"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith("agents/train.py: interrupted after ")
    assert last.endswith(f"--resume {progress.parent.relative_to(tmp_path)} continues it)")
    folder = progress.parent
    assert (folder / "model.zip").stat().st_size > 0
    assert (folder / "status.txt").read_text().startswith("interrupted after ")
