"""experiments/soak.py at a tiny size: every env soaked, the counts and the memory reported."""

from __future__ import annotations

import runpy
from pathlib import Path
from types import SimpleNamespace

import numpy as np

import cilia_envs

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
soak = SimpleNamespace(**runpy.run_path(str(EXPERIMENTS / "soak.py"), run_name="soak"))


def test_action_blocks_mix_uniform_and_extreme_actions():
    acts = soak.action_blocks(np.random.default_rng(0), (2,))
    block = np.array([next(acts) for _ in range(2000)])
    assert block.shape == (2000, 2)
    assert block.dtype == np.float32
    extreme = np.isin(block, soak.EXTREMES)
    assert 0.4 < extreme.mean() < 0.6  # half the steps are extremes
    assert np.all(np.abs(block[~extreme]) <= 1.0)
    assert {-10.0, 10.0} <= set(np.unique(block[extreme]))


def test_tiny_soak_counts_steps_resets_and_memory():
    lines = []
    rows = soak.run(
        steps=60,
        n_envs=3,
        swarm_steps=12,
        n_walkers=2,
        reset_every=2,
        cilium_steps=12,
        log=lines.append,
    )
    names = [r["env"] for r in rows]
    for env_id in cilia_envs.ENV_IDS:
        assert env_id in names
        assert f"{env_id} vector B=3" in names
    assert "swarm_v0 n_walkers=2" in names
    for row in rows:
        expected = 12 if "Cilium" in row["env"] or "swarm" in row["env"] else 60
        # a vector step counts its 3 sub-envs: the soak stops at the first multiple of 3
        assert expected <= row["steps"] < expected + 3
        assert row["resets"] > 0  # a random reset every 2 steps on average
        assert row["divergences"] == 0
        assert row["non_finite"] == 0
        assert row["rss_start_mb"] > 10
        assert row["rss_end_mb"] > 10
    assert len(lines) == len(rows)
    assert all(line.endswith(("ok", "FAIL")) for line in lines)


def test_rss_is_the_resident_memory_of_this_process():
    before = soak.rss_mb()
    block = np.ones(64 * 2**20 // 8)  # 64 MiB, touched
    assert soak.rss_mb() - before > 50
    del block


def test_forms_pick_the_single_or_the_vector_env():
    rows = soak.run(
        steps=6,
        n_envs=2,
        swarm_steps=2,
        reset_every=3,
        log=lambda _: None,
        only=("CiliaWalker1D-v0",),
        forms=("vector",),
    )
    assert [r["env"] for r in rows] == ["CiliaWalker1D-v0 vector B=2"]
