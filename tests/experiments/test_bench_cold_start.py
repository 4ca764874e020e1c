"""experiments/bench_cold_start.py: interleaved rounds and the medians' ratios."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from experiments import bench_cold_start as bench


def test_rounds_interleave_envs_and_checkouts_and_the_summary_gives_median_ratios():
    calls = []

    def measure(env_id, root):
        calls.append((env_id, root.name))
        cold = {"new": 2.0, "old": 4.0}[root.name] + len(calls) * 0.0
        return {"cold": cold, "cached": cold / 4}

    roots = {"now": Path("new"), "base": Path("old")}
    times = bench.compare(["A", "B"], roots, rounds=2, measure=measure)
    assert calls == [("A", "new"), ("A", "old"), ("B", "new"), ("B", "old")] * 2
    assert times["A"]["now"]["cold"] == [2.0, 2.0]
    lines = bench.summary(times, base="base")
    assert lines[0] == "A cold: now 2.00 s (2.00x), base 4.00 s (1.00x)"
    assert lines[1] == "A cached: now 0.50 s (2.00x), base 1.00 s (1.00x)"
    with pytest.raises(ValueError, match="rounds must be >= 1"):
        bench.compare(["A"], roots, rounds=0, measure=measure)


def test_a_first_call_puts_the_root_first_on_the_path_and_uses_a_fresh_cache(monkeypatch):
    """Two subprocesses (cold, then cached) share one new cache folder and import ``root``."""
    from experiments import bench_envs

    seen = []

    def check_output(command, env, text, cwd):
        assert cwd == Path("/some/checkout")  # python -c puts its folder first on sys.path
        seen.append((env["PYTHONPATH"].split(os.pathsep)[0], env["NUMBA_CACHE_DIR"]))
        return f"{len(seen)}.5\n"

    monkeypatch.setattr(bench_envs.subprocess, "check_output", check_output)
    times = bench_envs.first_call_seconds("CiliaWalker1D-v0", root=Path("/some/checkout"))
    assert times == {"cold": 1.5, "cached": 2.5}
    assert [path for path, _ in seen] == ["/some/checkout"] * 2
    assert seen[0][1] == seen[1][1] != os.environ.get("NUMBA_CACHE_DIR")


def test_steady_state_times_each_checkout_in_its_own_warmed_up_worker():
    """One worker per checkout (here this one twice), timed in alternation, then closed."""
    root = Path(bench.__file__).resolve().parents[1]
    seconds = bench.steady_state(["CiliaWalker1D-v0"], {"a": root, "b": root}, rounds=2, steps=5)
    assert set(seconds["CiliaWalker1D-v0"]) == {"a", "b"}
    assert all(len(v) == 2 and min(v) > 0 for v in seconds["CiliaWalker1D-v0"].values())
