"""experiments/cilium_env_step.py on a tiny size: rows, differences and the table."""

from __future__ import annotations

import json

import pytest

from experiments import cilium_env_step as ces


def test_the_same_step_twice_differs_by_nothing_and_another_step_is_compared(tmp_path):
    rows = ces.measure([2.4], [5e-5, 5e-5, 2.5e-5], cilia=2, duration=0.3)
    diffs = ces.differences(rows)
    assert [d["dt"] for d in diffs] == [5e-5, 5e-5, 2.5e-5]
    assert diffs[1]["cruise_speed"]["relative"] == 0.0  # same step, same seed: same bits
    assert diffs[1]["vx2"]["sigmas"] == 0.0
    assert diffs[1]["same_regimes"]
    assert rows[2]["vx2"][0] != rows[0]["vx2"][0]  # another step does change the run
    assert sum(rows[0]["regimes"].values()) == 2
    table = ces.markdown(rows)
    assert len(table) == 2 + len(rows)
    assert "sigma" in table[-1]
    out = tmp_path / "rows.json"
    ces.main(
        [
            "--gammas",
            "2.4",
            "--steps",
            "5e-5",
            "--cilia",
            "2",
            "--duration",
            "0.2",
            "--json",
            str(out),
        ]
    )
    saved = json.loads(out.read_text())
    assert saved["rows"][0]["gamma"] == pytest.approx(2.4)
