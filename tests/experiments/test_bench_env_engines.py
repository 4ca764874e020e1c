"""experiments/bench_env_engines.py: both engines timed, the old one the ratio's unit."""

from __future__ import annotations

import json

import gymnasium as gym

from experiments import bench_env_engines


def test_the_engines_are_the_default_and_the_old_one():
    default, old = (
        gym.make("CiliaWalker2D-v0", **kw).unwrapped.config
        for kw in bench_env_engines.ENGINES.values()
    )
    assert (default.scheme, default.physics_dt) == ("heun", 0.01)
    assert (old.scheme, old.physics_dt) == ("euler", 0.005)


def test_smoke_run_writes_rates_and_ratios(tmp_path, capsys):
    assert bench_env_engines.main(["--smoke", "--out", str(tmp_path)]) == 0
    record = json.loads((tmp_path / "bench_env_engines.json").read_text())
    for env_id in bench_env_engines.ENVS:
        cells = record["results"][env_id]["2"]
        assert cells[bench_env_engines.OLD]["cost_ratio"] == 1.0
        assert all(c["env_steps_per_s"] > 0 for c in cells.values())
    assert "| CiliaWalker2D-v0 | 2 |" in capsys.readouterr().out
