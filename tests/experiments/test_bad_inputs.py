"""experiments/bad_inputs.py: each way a bad input can end is told apart, and real cases run."""

from __future__ import annotations

import runpy
from pathlib import Path
from types import SimpleNamespace

import pytest

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
bad = SimpleNamespace(**runpy.run_path(str(EXPERIMENTS / "bad_inputs.py"), run_name="bad"))


def _command(code: str) -> object:
    return bad.Case("cli", "synthetic", argv=("-c", code))


@pytest.mark.parametrize(
    ("code", "outcome"),
    [
        ("import sys; sys.exit(0)", "accepted"),
        ("raise KeyError('x')", "traceback"),
        ("import sys; sys.stderr.write('prog: error: bad --x\\n'); sys.exit(2)", "one line"),
        ("import sys; sys.stderr.write('it went wrong\\n'); sys.exit(1)", "traceback"),
    ],
)
def test_a_command_is_accepted_a_traceback_or_one_line(tmp_path, code, outcome):
    assert bad._run_command(_command(code), tmp_path)[0] == outcome


def test_the_scratch_folder_is_reported_as_tmp(tmp_path):
    code = (
        "import sys; sys.stderr.write('p: error: ' + sys.argv[1] + ' is missing\\n'); sys.exit(2)"
    )
    case = bad.Case("cli", "synthetic", argv=("-c", code, "{tmp}/x"))
    assert bad._run_command(case, tmp_path) == ("one line", "p: error: {tmp}/x is missing")


def test_the_error_line_is_reported_below_argparses_usage(tmp_path):
    code = "import sys; sys.stderr.write('usage: p [-h]\\np: error: no --y\\n'); sys.exit(2)"
    assert bad._run_command(_command(code), tmp_path) == ("one line", "p: error: no --y")


def _raise(exc: Exception) -> None:
    raise exc


@pytest.mark.parametrize(
    ("call", "outcome"),
    [
        (lambda: None, "accepted"),
        (lambda: _raise(ValueError("gamma_max must be > 0")), "one line"),
        (lambda: _raise(ValueError("must be > 0")), "traceback"),  # does not name the input
        (lambda: _raise(IndexError("gamma_max")), "traceback"),
    ],
)
def test_an_api_call_must_raise_a_value_or_type_error_naming_its_input(call, outcome):
    case = bad.Case("api", "synthetic", call=call, names="gamma_max")
    assert bad._run_call(case)[0] == outcome


def test_real_cases_of_each_kind_end_in_one_line():
    cli = next(c for c in bad.command_cases() if c.label == "stats: unknown scheme")
    api = next(c for c in bad.api_cases() if c.label == "2D: gamma_max < 0")
    rows = bad.run_cases([cli, api])
    assert [row["outcome"] for row in rows] == ["one line", "one line"]
    assert "scheme" in rows[0]["message"]
    assert "gamma_max" in rows[1]["message"]
    table = bad.markdown(rows)
    assert "| cli | 1 | 1 | 0 | 0 |" in table
    assert "| api | 1 | 1 | 0 | 0 |" in table
