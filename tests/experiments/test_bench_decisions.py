"""experiments/bench_decisions.py: every way runs the same decisions, the python loop the unit."""

from __future__ import annotations

import pytest

from experiments import bench_decisions


def test_the_ways_hold_one_decision_of_ten_intervals():
    for kwargs, calls in bench_decisions.WAYS.values():
        assert kwargs.get("decision_steps", 1) * calls == bench_decisions.K


def test_the_sb3_ways_step_the_same_intervals():
    pytest.importorskip("stable_baselines3")
    for name in ("SB3 decision_steps=10", "SB3 ActionRepeat"):
        kwargs, calls = bench_decisions.WAYS[name]
        run = bench_decisions.decision_runner(2, kwargs, calls)
        run(1)  # one decision of ten intervals, without error


def test_smoke_run_prints_rates_and_ratios(capsys):
    results = bench_decisions.main(["--smoke", "--sizes", "2"])
    assert results[2][bench_decisions.BASELINE]["cost_ratio"] == 1.0
    assert all(cell["decisions_per_s"] > 0 for cell in results[2].values())
    assert "| 2 |" in capsys.readouterr().out
