import importlib.util
import json
import sys
from pathlib import Path

import pytest

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, EXPERIMENTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses and pickling look the module up by name
    spec.loader.exec_module(module)
    return module


fig6 = _load("fig6_density")


def test_smoke_run_writes_the_figure_and_the_results(tmp_path):
    assert fig6.main(["--smoke", "--out", str(tmp_path)]) == 0
    for ext in ("png", "pdf", "json"):
        assert (tmp_path / f"fig6_density.{ext}").stat().st_size > 0
    results = json.loads((tmp_path / "fig6_density.json").read_text())
    per_n = results["settings"]["vortex"]["per_n"]
    assert [p["n"] for p in per_n] == [1, 3]
    # a lone vortex in the middle of the arena touches nothing and keeps spinning
    assert per_n[0]["spin_fraction"] > 0.95
    assert per_n[0]["switches_per_1000"] == 0.0
    for p in per_n:
        assert sum(p["speed_pdf"]) * 1.2 / len(p["speed_pdf"]) == pytest.approx(1.0)


def test_trend_is_the_weighted_slope():
    per_n = [{"n": n, "spin_fraction": 0.9 - 0.05 * n, "spin_fraction_err": 0.01}
             for n in range(1, 6)]  # fmt: skip
    trend = fig6.spin_trend(per_n)
    assert trend["slope"] == pytest.approx(-0.05)
    assert trend["slope_err"] == pytest.approx(0.01 / 10**0.5)  # sigma / sqrt(sum (n - mean)^2)


def test_unknown_setting_is_refused():
    with pytest.raises(ValueError, match="unknown settings"):
        fig6.Config(settings=("moon",))
