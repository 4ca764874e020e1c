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


def test_trend_is_the_least_squares_slope_with_its_error():
    # 0.85 - 0.06 n plus residuals e = (0.01, -0.02, 0, 0.02, -0.01): sum e = sum n e = 0
    fractions = [0.80, 0.71, 0.67, 0.63, 0.54]
    per_n = [{"n": n, "spin_fraction": f} for n, f in enumerate(fractions, start=1)]
    trend = fig6.spin_trend(per_n)
    assert trend["slope"] == pytest.approx(-0.06)
    # sqrt(SSR / (5 - 2) / sum (n - 3)^2) with SSR = sum e^2 = 0.001
    assert trend["slope_err"] == pytest.approx((0.001 / 3 / 10) ** 0.5, rel=1e-6)
    assert fig6.spin_trend(per_n[:2]) == {"slope": None, "slope_err": None}


def test_unknown_setting_is_refused():
    with pytest.raises(ValueError, match="unknown settings"):
        fig6.Config(settings=("moon",))
