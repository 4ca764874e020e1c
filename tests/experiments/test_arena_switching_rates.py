"""experiments/arena_switching_rates.py: its comparison arithmetic and a --smoke run."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import pytest

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


@pytest.fixture(scope="module")
def module():
    spec = importlib.util.spec_from_file_location(
        "arena_switching_rates", EXPERIMENTS / "arena_switching_rates.py"
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules["arena_switching_rates"] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def test_biases_are_against_the_reference_and_the_error_scales_with_time(module):
    measured = {
        ("heun", 0.01): {"rate_total": (1.05, 0.03)},
        ("heun", 0.0025): {"rate_total": (1.00, 0.04)},
        ("euler", 0.01): {"rate_total": (1.30, 0.03)},
    }
    rows = module.compare(measured, ("heun", 0.0025), simulated_time=16 * 5000 * 9)
    ref = rows["heun 0.0025"]["rate_total"]
    assert ref["bias"] == 0
    assert ref["bias_error"] == 0.04
    heun = rows["heun 0.01"]["rate_total"]
    assert heun["bias"] == pytest.approx(0.05)
    assert heun["bias_error"] == pytest.approx(0.05)  # hypot(0.03, 0.04)
    assert heun["stat_error_16x5000"] == pytest.approx(0.09)  # 9x the time: 3x the error
    assert heun["bias_bound"] == pytest.approx(0.15)
    assert heun["below_16x5000"] is True  # 0.05 < 0.09
    assert heun["below_16x5000_2sigma"] is False  # 0.05 + 2 * 0.05 > 0.09
    assert heun["within_10_percent"] is True
    assert heun["within_10_percent_2sigma"] is False
    assert ref["below_16x5000"] is None  # the reference's bias is 0 by construction
    assert rows["euler 0.01"]["rate_total"]["relative_bias"] == pytest.approx(0.30)
    tight = module.compare(
        {("heun", 0.01): {"r": (1.02, 0.01)}, ("heun", 0.0025): {"r": (1.0, 0.01)}},
        ("heun", 0.0025),
        simulated_time=16 * 5000 * 100,
    )["heun 0.01"]["r"]
    assert tight["below_16x5000_2sigma"]
    assert tight["within_10_percent_2sigma"]


def test_bad_configurations_say_what_is_allowed(module):
    with pytest.raises(ValueError, match="one integer >= 2 per noise"):
        module.Config(noises=(0.3, 0.4), systems=(16,))
    with pytest.raises(ValueError, match="coarse to fine"):
        module.Config(heun_dts=(0.0025, 0.01))
    with pytest.raises(ValueError, match="seeds must be distinct"):
        module.Config(seeds=(1, 1))
    with pytest.raises(ValueError, match="must be one of the runs"):
        module.Config(default=("heun", 0.02))


def test_smoke_run_writes_rates_that_add_up_and_resumes(module, tmp_path, capsys):
    assert module.main(["--smoke", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "arena_switching_rates.json").read_text())
    (block,) = data["noises"]
    assert block["reference"] == "heun 0.01"
    for row in block["rows"].values():
        total = row["rate_t_to_r"]["value"] + row["rate_r_to_t"]["value"]
        assert math.isclose(row["rate_total"]["value"], total, abs_tol=1e-12)
    assert block["rows"]["heun 0.01"]["rate_total"]["bias"] == 0
    assert "| 0.4 | heun 0.01 (reference) |" in capsys.readouterr().out
    assert (tmp_path / "arena_switching_rates.png").stat().st_size > 0
    assert module.main(["--smoke", "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().err.count("loaded") == 3
    # a second seed adds a batch to every run; the first seed's runs are loaded
    assert module.main(["--smoke", "--seeds", "0", "1", "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert err.count("seed 0: loaded") == 3
    assert err.count("seed 1: ran") == 3
    (block,) = json.loads((tmp_path / "arena_switching_rates.json").read_text())["noises"]
    assert block["systems"] == 4
    # a finer Heun step on the command line becomes the reference; the others are loaded
    assert (
        module.main(["--smoke", "--heun-dts", "0.02", "0.01", "0.005", "--out", str(tmp_path)]) == 0
    )
    err = capsys.readouterr().err
    assert err.count("seed 0: loaded") == 3
    assert "heun dt=0.005 seed 0: ran" in err
    (block,) = json.loads((tmp_path / "arena_switching_rates.json").read_text())["noises"]
    assert block["reference"] == "heun 0.005"
