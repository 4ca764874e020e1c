import argparse
import re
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


def _parsers() -> dict[str, argparse.ArgumentParser]:
    """Every subcommand's full parser, by name, and the top-level one as ``cilia-envs``."""
    top = build_parser()
    sub = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    return {"cilia-envs": top, **sub.choices}


#: reStructuredText that would reach the terminal as is: literals, roles, interpreted text.
RST = re.compile(r"``|:[a-z]+:`|`[^`]*`")
#: Words that do not say what an option does.
FILLER = {"the", "a", "an", "of", "default", "s"}


def _words(text: str) -> set[str]:
    return set(re.findall(r"[a-z0-9]+", text.lower())) - FILLER


@pytest.mark.parametrize("name", ["cilia-envs", *COMMANDS])
def test_every_help_line_says_what_the_option_does_in_plain_text(name):
    parser = _parsers()[name]
    texts = {"description": parser.description or ""}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            texts |= {f"{c.dest} (summary)": c.help for c in action._choices_actions}
            continue
        label = "/".join(action.option_strings) or action.dest
        assert action.help, f"{name} {label} has no help"
        texts[label] = action.help
        named = _words(" ".join([action.dest, *action.option_strings, action.metavar or ""]))
        said = _words(action.help.replace("%(default)s", ""))
        assert said - named, f"{name} {label}: the help {action.help!r} only repeats the name"
    for label, text in texts.items():
        assert not RST.search(text), f"{name} {label} shows markup: {text!r}"
    assert parser.format_help()  # every %(...)s in the help lines expands


def test_the_help_check_catches_a_name_repeated_and_markup():
    assert not _words("wall force [%(default)s]".replace("%(default)s", "")) - _words(
        "wall_force --wall-force"
    )
    assert RST.search("see :func:`cilia_envs.stats.simulate`")
    assert RST.search("the ``--dt`` option")


def test_ctrl_c_in_any_command_is_one_line_and_exit_130(monkeypatch, capsys):
    from cilia_envs.cli import figure

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(figure, "run", interrupted)
    try:
        code = main(["figure", "--list"])
    except KeyboardInterrupt:
        pytest.fail("the KeyboardInterrupt escaped cilia_envs.cli.main")
    assert code == 130
    captured = capsys.readouterr()
    assert captured.err == "cilia-envs figure: interrupted\n"
    with pytest.raises(KeyboardInterrupt):
        main(["--debug", "figure", "--list"])


def test_plain_text_takes_the_markup_out_of_a_docstring():
    from cilia_envs.cli._help import plain_text

    rst = (
        ":func:`~cilia_envs.stats.simulate` runs; :class:`the scene <cilia_envs.stats.SceneConfig>`"
        " and :py:data:`cilia_envs.stats.PROGRESS_ENV`;\n``--dt 0.01`` or `x`"
    )
    assert plain_text(rst) == (
        "simulate runs; the scene and cilia_envs.stats.PROGRESS_ENV;\n--dt 0.01 or x"
    )
    assert plain_text(None) == ""
