import subprocess
import sys

import pytest

from cilia_envs.cli import COMMANDS, build_parser, main


def test_every_registered_command_has_help():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert set(COMMANDS) <= set(sub.choices)


def test_module_entry_point_runs():
    res = subprocess.run(
        [sys.executable, "-m", "cilia_envs", "--help"], capture_output=True, text=True, check=False
    )
    assert res.returncode == 0
    assert "stats" in res.stdout


def test_import_is_light():
    code = "import sys, cilia_envs; print('numba' in sys.modules, 'matplotlib' in sys.modules)"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.split() == ["False", "False"]


def test_missing_command_is_an_error():
    with pytest.raises(SystemExit):
        build_parser().parse_args([])


def test_help_imports_no_numerical_module():
    """``cilia-envs --help`` builds the parser from the summaries alone (issue 11's start-up)."""
    code = (
        "import sys\n"
        "from cilia_envs.cli import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit as exc:\n    assert exc.code == 0\n"
        "top = {m.split('.')[0] for m in sys.modules}\n"
        "heavy = sorted(top & {'numba', 'scipy', 'matplotlib'})\n"
        "print('HEAVY', *heavy, 'cilia_envs.stats' in sys.modules)"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    last = res.stdout.strip().splitlines()[-1]
    assert last == "HEAVY False", res.stdout
    for name in COMMANDS:  # every subcommand is still listed with its summary
        assert name in res.stdout


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["stats", "--dt", "0.5"], "--dt 0.5 must not exceed --sample-every"),
        (["stats", "--dt", "-0.01"], "--dt must be a finite number > 0"),
        (["stats", "--dt", "0.5", "--sample-every", "0.5"], "--dt 0.5 would diverge"),
        (
            ["cilium", "--dt", "0.0025", "--duration", "0.1"],
            "--dt = 0.0025 s with --gamma = 2.4 would diverge",
        ),
        (["cilium", "--dt", "1"], "--dt must be a finite number in (0, 0.0025] s"),
    ],
)
def test_bad_dt_is_one_line_naming_the_option(argv, expected, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    err = capsys.readouterr().err
    assert info.value.code == 2
    assert err.count("\n") == 1
    assert expected in err
    assert "Traceback" not in err
    assert "record_dt" not in err
    assert "sample_every (" not in err


def test_debug_shows_the_traceback():
    with pytest.raises(ValueError, match="--dt must be a finite number > 0"):
        main(["--debug", "stats", "--dt", "-0.01"])
