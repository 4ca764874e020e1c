"""The ``cilium`` and ``compression`` subcommands, run through ``cilia_envs.cli.main``."""

from __future__ import annotations

import json

import pytest

import cilia_envs.cli
from cilia_envs.physics.cilium import DEFAULT_DT


@pytest.fixture(autouse=True)
def only_these_commands(monkeypatch: pytest.MonkeyPatch) -> None:
    """Build the parser from these subcommands only (others may live on other branches)."""
    monkeypatch.setattr(cilia_envs.cli, "COMMANDS", ("cilium", "compression"))


def run_json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict:
    assert cilia_envs.cli.main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_cilium_json(capsys: pytest.CaptureFixture[str]) -> None:
    out = run_json(
        capsys, ["cilium", "--gamma", "2.4", "--duration", "0.5", "--seed", "0", "--json"]
    )
    for key in (
        "regime",
        "cruise_speed_cm_s",
        "vx2_cm2_s2",
        "wall_contacts",
        "integration_steps",
        "wall_seconds",
    ):
        assert key in out
    assert out["regime"] in ("static", "trapped", "reversing", "erratic", "cruising")
    assert out["integration_steps"] == round(0.5 / DEFAULT_DT)
    assert out["vx2_cm2_s2"] >= 0


def test_cilium_is_deterministic(capsys: pytest.CaptureFixture[str]) -> None:
    argv = [
        "cilium",
        "--gamma",
        "1.8",
        "--duration",
        "0.3",
        "--json",
        "--reading",
        "load-as-weight",
    ]
    a, b = run_json(capsys, argv), run_json(capsys, argv)
    assert a.pop("wall_seconds") >= 0
    b.pop("wall_seconds")
    assert a == b


def test_cilium_text_output(capsys: pytest.CaptureFixture[str]) -> None:
    assert cilia_envs.cli.main(["cilium", "--duration", "0.1"]) == 0
    assert "regime" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--set", "k_N=-1"], "k_N must be a finite number > 0, got -1.0"),
        (["--set", "kN=1"], "--set kN=1: an assignment must be FIELD=VALUE"),
        (["--set", "length=long"], "--set length=long: length must be a number, got 'long'"),
        (["--set", "n_nodes=3.5"], "--set n_nodes=3.5: n_nodes must be an integer, got '3.5'"),
        (["--set", "length=0.01", "--set", "k_N=x"], "error: --set k_N=x: k_N must be a number"),
        (["--gamma", "-2"], "gamma must be finite and >= 0, got -2.0"),
        (["--duration", "0"], "duration must be a finite number > 0, got 0.0"),
    ],
)
def test_cilium_bad_input_is_a_usage_error(
    capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    with pytest.raises(SystemExit) as info:
        cilia_envs.cli.main(["cilium", "--duration", "0.1", *argv])
    assert info.value.code == 2
    assert message in capsys.readouterr().err


def test_compression_json(capsys: pytest.CaptureFixture[str]) -> None:
    out = run_json(capsys, ["compression", "--points", "11", "--json"])
    assert out["sample_length_mm"] == pytest.approx(30.0)
    assert 0 < out["peak_displacement_mm"] < out["final_displacement_mm"]
    assert out["peak_force_N"] > 0
