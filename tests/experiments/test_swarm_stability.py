"""experiments/swarm_stability.py on a tiny sweep: counts, the admitted Gamma, the table."""

from __future__ import annotations

import json

from experiments import swarm_stability as ss


def test_a_tiny_sweep_counts_divergences_and_names_the_admitted_gamma(tmp_path):
    rows = ss.sweep([("symplectic", 0.05), ("symplectic", 0.005)], [6.0], intervals=100)
    assert [(r["scheme"], r["physics_dt"], r["scene"]) for r in rows] == [
        ("symplectic", 0.05, "crowd"),
        ("symplectic", 0.05, "aligned"),
        ("symplectic", 0.005, "crowd"),
        ("symplectic", 0.005, "aligned"),
    ]
    assert rows[1]["diverged"][6.0] > 0  # 50 ms is far beyond the bound: collisions blow up
    assert rows[2]["diverged"][6.0] == rows[3]["diverged"][6.0] == 0
    assert rows[0]["admitted_gamma"] < 6.0 < rows[2]["admitted_gamma"]
    table = ss.markdown(rows)
    assert len(table) == 2 + 2  # one line per engine
    assert table[2].startswith("| symplectic, 50 ms | ")
    out = tmp_path / "sweep.json"
    ss.main(
        ["--engines", "symplectic:0.005", "--gammas", "6", "--intervals", "3", "--json", str(out)]
    )
    assert json.loads(out.read_text())["rows"][0]["diverged"] == {"6.0": 0}


def test_unchecked_restores_the_construction_check():
    import cilia_envs.envs.stability

    check = cilia_envs.envs.stability.check_contact_stability
    with ss.unchecked():
        assert cilia_envs.envs.stability.check_contact_stability is not check
    assert cilia_envs.envs.stability.check_contact_stability is check


def test_a_step_the_engine_refuses_is_marked_not_counted():
    # 50 ms at Gamma 40: dt |V| / tau_n = 0.18 x 6.2 / 0.5 > 2, refused by every call
    rows = ss.sweep([("symplectic", 0.05)], [40.0], intervals=2, scenes=["crowd"])
    assert rows[0]["diverged"] == {40.0: None}
    assert "refused" in ss.markdown(rows)[2]
