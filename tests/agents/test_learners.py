"""agents/learners.py, and the agents modules that score baselines without the rl extra."""

import os
import subprocess
import sys
from pathlib import Path

import numba
import pytest

from agents.learners import ALGOS, algorithm_class, limit_threads
from cilia_envs.errors import DependencyNotInstalled

ROOT = Path(__file__).resolve().parents[2]

#: Stable-Baselines3 and torch made unimportable, then a baseline scored end to end.
WITHOUT_RL = """
import sys

class Blocked:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("stable_baselines3", "torch", "sb3_contrib"):
            raise ImportError(f"{name} is blocked in this test")

sys.meta_path.insert(0, Blocked())
from agents import baselines, evaluation, held_actions, learners, plate_eval, protocol, run_spec
from agents.protocol import EvalProtocol

config = evaluation.EvalConfig(
    "CiliaWalker1D-v0", protocol=EvalProtocol(n_episodes=2, max_steps=20), groups=["constant"],
    sweep_episodes=2,
)
results = evaluation.run(config, log=lambda line: None)["results"]
assert results and all(r["kind"] == "open-loop" for r in results), results
try:
    learners.algorithm_class("ppo")
except Exception as exc:
    print(type(exc).__name__)
loaded = sorted(m for m in sys.modules if m.split(".")[0] in ("stable_baselines3", "torch"))
print(loaded)
"""


def test_algorithms_are_found_by_the_zoos_names():
    pytest.importorskip("stable_baselines3")
    import stable_baselines3

    assert [algorithm_class(a) for a in ALGOS] == [
        stable_baselines3.PPO,
        stable_baselines3.SAC,
        stable_baselines3.DQN,
    ]
    with pytest.raises(ValueError, match="algo must be one of"):
        algorithm_class("dqn2")


def test_limit_threads_sets_numbas_threads_within_its_pool():
    before = numba.get_num_threads()
    try:
        limit_threads(None, 1)
        assert numba.get_num_threads() == 1
        limit_threads(None, 10_000)  # capped at the pool numba started with
        assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS
    finally:
        numba.set_num_threads(before)


def test_baselines_are_scored_without_stable_baselines3_or_torch():
    done = subprocess.run(
        [sys.executable, "-c", WITHOUT_RL],
        cwd=ROOT,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == [DependencyNotInstalled.__name__, "[]"]


def test_limit_threads_starts_numbas_pool_with_the_packages_wait_policy():
    code = (
        "import os; os.environ.pop('OMP_WAIT_POLICY', None)\n"
        "from agents.learners import limit_threads\n"
        "limit_threads(None, 1)\n"
        "import numba; from cilia_envs.physics import threads\n"
        "print(threads.state()['applied'], numba.get_num_threads())\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("CILIA_ENVS_THREADS", "GOMP_SPINCOUNT")}
    done = subprocess.run(
        [sys.executable, "-c", code],
        cwd=ROOT,
        env={**env, "PYTHONPATH": str(ROOT)},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True", "1"]
