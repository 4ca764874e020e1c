"""experiments/bench_envs.py: interleaved rounds, rates and the summary lines."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import cilia_envs

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
_spec = importlib.util.spec_from_file_location("bench_envs", EXPERIMENTS / "bench_envs.py")
bench_envs = importlib.util.module_from_spec(_spec)
sys.modules["bench_envs"] = bench_envs
_spec.loader.exec_module(bench_envs)


def test_interleaved_times_every_runner_each_round():
    order = []

    def runner(name):
        return lambda k: order.append((name, k))

    secs = bench_envs.interleaved({"a": runner("a"), "b": runner("b")}, {"a": 10, "b": 30}, 3)
    assert order == [("a", 1), ("b", 3)] + [("a", 10), ("b", 30)] * 3  # warm-up, then rounds
    assert [len(v) for v in secs.values()] == [3, 3]
    assert all(x >= 0 for v in secs.values() for x in v)


def test_smoke_run_reports_every_env():
    res = bench_envs.run(5, 2, (1, 2), first_call=False)
    lines = bench_envs.summary(res)
    assert set(bench_envs.BENCHED_IDS) == set(cilia_envs.ENV_IDS) - set(cilia_envs.SWARM_ENV_IDS)
    for env_id in bench_envs.BENCHED_IDS:
        assert any(line.startswith(env_id) for line in lines)
    kinds = {(r["what"], r["env"], r["B"]) for r in res["rows"]}
    assert ("kernel", "CiliaWalker2D-v0", 1) in kinds
    assert ("vector env", "CiliaSingleCilium-v0", 2) in kinds
    for row in res["rows"]:
        assert len(row["seconds"]) == 2
        assert row["rate"] == 1.0 / np.median(row["seconds"])
    assert ("no physics", "CiliaSingleCilium-v0", 1) in kinds
    assert any("zero chain steps" in line for line in lines)


def test_the_no_physics_runner_steps_the_env_without_moving_the_chain():
    # zero chain steps: the env's outputs are computed, the chain stays where it was
    run = bench_envs.cilium_no_physics_runner("CiliaSingleCilium-v0", 1)
    run(3)  # steps without error (the finish copes with an interval of no chain steps)
    env = gym.make("CiliaSingleCilium-v0")
    env.reset(seed=0)
    core = env.unwrapped.core
    bench_envs.no_chain_steps(core)
    before = core.state.X.copy()
    env.step(np.zeros(env.action_space.shape, np.float32))
    np.testing.assert_array_equal(core.state.X, before)
