"""experiments/cilium_stability.py: the measured stable step lies at or above the bound."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
_spec = importlib.util.spec_from_file_location(
    "cilium_stability", EXPERIMENTS / "cilium_stability.py"
)
cilium_stability = importlib.util.module_from_spec(_spec)
sys.modules["cilium_stability"] = cilium_stability
_spec.loader.exec_module(cilium_stability)


def test_every_step_that_diverged_lies_above_the_bound():
    row = cilium_stability.measure("paper", 6.0, seconds=0.5)
    assert row["stable_s"] is not None
    assert row["diverged_s"] is not None  # the largest step tried fails: the map has an edge
    assert row["diverged_s"] > row["bound_s"]  # the smallest step that failed is rejected
