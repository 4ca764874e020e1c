"""experiments/swarm_env_step.py and the swarm envs' rows of bench_swarm.py, on tiny sizes."""

from __future__ import annotations

import json

import pytest

from experiments import swarm_env_step as ses


def test_the_same_engine_twice_differs_by_nothing_and_another_engine_is_compared(tmp_path):
    engines = [("symplectic", 0.005), ("symplectic", 0.005), ("euler", 0.001)]
    rows = ses.measure([1.5], engines, walkers=3, arenas=2, duration=3.0)
    diffs = ses.differences(rows)
    assert [(d["scheme"], d["physics_dt"]) for d in diffs] == engines
    for name in ("spinning_fraction", "switching_rate"):
        assert rows[1][name] == rows[0][name]  # same engine, same seeds: the same bits
        assert diffs[1][name]["sigmas"] == 0.0
        assert rows[0][name][0] >= 0.0
    assert rows[0]["spinning_fraction"][0] <= 1.0
    assert all(row["diverged"] == 0 for row in rows)
    table = ses.markdown(rows)
    assert len(table) == 2 + len(rows)
    assert "euler, 1 ms" in table[-1]
    out = tmp_path / "rows.json"
    args = ["--gammas", "4", "--walkers", "2", "--arenas", "2", "--duration", "1"]
    ses.main([*args, "--engines", "symplectic:0.005", "--json", str(out)])
    saved = json.loads(out.read_text())
    assert saved["rows"][0]["gamma"] == pytest.approx(4.0)


def test_an_engine_must_name_scheme_and_step():
    assert ses.parse_engine("euler:0.001") == ("euler", 0.001)
    with pytest.raises(ValueError, match="SCHEME:PHYSICS_DT"):
        ses.parse_engine("euler")
    with pytest.raises(ValueError, match="physics_dt must be"):
        ses.parse_engine("euler:-1")


def test_the_swarm_env_benchmark_times_both_engines_of_both_envs():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(ses.__file__).resolve().parent))
    import bench_swarm

    rows = bench_swarm.env_rates(repeats=1, calls=2)
    assert [(r["env"], r["engine"]) for r in rows] == [
        (env, engine) for env in ("swarm_v0", "CiliaSwarm-v0") for engine in bench_swarm.ENV_ENGINES
    ]
    for row in rows:
        assert row["env_steps_per_s"] > 0
        per_step = row["n_walkers"] if row["env"] == "swarm_v0" else 1
        assert row["agent_steps_per_s"] == pytest.approx(row["env_steps_per_s"] * per_step)
    assert rows[0]["ratio_to_before"] == 1.0
