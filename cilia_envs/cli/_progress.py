"""The ``--progress / --no-progress`` switch of the subcommands that run for long.

Given, the switch decides; left out, a bar is shown when stderr is a terminal, and not when
the command's ``--json`` output goes to a pipe or a file (a script reading the JSON wants no
bar beside it). The bars themselves are tqdm's, on stderr
(:func:`cilia_envs.stats.progress_bar`).
"""

from __future__ import annotations

import argparse
import sys


def add_progress_option(parser: argparse.ArgumentParser, what: str, json: bool = False) -> None:
    """Add ``--progress / --no-progress`` (dest ``progress``: True, False or None if not given).

    Args:
        parser: the subcommand's parser.
        what: what the bar counts, for the help ("the simulated chunks").
        json: the command has ``--json``; the help then says the bar is off when that output
            goes to a pipe or file (:func:`show_progress` with ``json_output``).
    """
    quiet = "; not with --json to a pipe or file" if json else ""
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help=f"show (--no-progress: hide) a progress bar of {what} on stderr "
        f"[default: shown when stderr is a terminal{quiet}]",
    )


def show_progress(choice: bool | None, json_output: bool = False) -> bool:
    """Whether to show the bar: ``choice`` if the switch was given, else the default.

    The default is True when stderr is a terminal, unless ``json_output`` (the command prints
    JSON) and stdout is not a terminal.
    """
    if choice is not None:
        return choice
    if json_output and not sys.stdout.isatty():
        return False
    return sys.stderr.isatty()
