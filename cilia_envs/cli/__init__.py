"""The ``cilia-envs`` command line.

Each subcommand lives in its own module of this package, which defines ``HELP`` (its one-line
summary) and ``register(subparsers)`` (adds its full parser and sets ``func``) and is listed in
:data:`COMMANDS`. :func:`main` registers in full only the subcommand the command line names; the
others get a parser holding just their summary, so ``cilia-envs --help`` imports no numerical
module (no numba, scipy or the statistics): heavy work happens inside ``func``.

Errors: a ``ValueError``, :class:`~cilia_envs.errors.SimulationDiverged` or
:class:`~cilia_envs.errors.OutputLocked` raised by a subcommand reaches the user as one line on
stderr and exit status 2; ``--debug`` shows the traceback instead. Subcommands turn what goes
wrong with the paths they are given (a missing file, an output folder that is a file or not
writable, a file that is not JSON) into such a ``ValueError`` before any simulation starts
(:mod:`cilia_envs.cli.paths`).

Ctrl-C (``KeyboardInterrupt``) ends any subcommand with one line on stderr, ``cilia-envs
COMMAND: interrupted`` and what the interrupt says (``stats``: how much was simulated; it
prints the statistics of that part first), and exit status 130 (128 + SIGINT), as a shell
reports a process that SIGINT ended; ``--debug`` shows the traceback. ``sweep`` handles SIGINT
itself (:mod:`cilia_envs.cli.sweep`).

Help text: option help says what the option does (never only its name) and is plain text; a
module docstring used as a ``--help`` description goes through
:func:`cilia_envs.cli._help.plain_text`.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Iterable, Sequence

#: Exit status after Ctrl-C: 128 + SIGINT, as a shell reports a process ended by SIGINT.
INTERRUPTED_STATUS = 130

#: Subcommand modules, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = ("demo", "stats", "sweep", "figure", "cilium", "compression")
COMMANDS += ("accuracy",)  # the work-precision study (cilia_envs/cli/accuracy.py)


def build_parser(full: Iterable[str] | None = None) -> argparse.ArgumentParser:
    """Return the top-level parser.

    Args:
        full: subcommands to register with all their options (default: every one); the others
            get a parser with their one-line help only, which is all ``cilia-envs --help`` needs.
    """
    parser = argparse.ArgumentParser(
        prog="cilia-envs", description="Simulate, analyse and control vibrated ciliary walkers."
    )
    parser.add_argument(
        "--debug", action="store_true", help="show the full traceback of an error or interrupt"
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    chosen = set(COMMANDS if full is None else full)
    for name in COMMANDS:
        module = importlib.import_module(f"cilia_envs.cli.{name}")
        if name in chosen:
            module.register(subparsers)
        else:
            subparsers.add_parser(name, help=module.HELP)
    return parser


def _command(argv: Sequence[str]) -> str | None:
    """The subcommand ``argv`` names (its first word that is not an option), if any."""
    return next((arg for arg in argv if not arg.startswith("-")), None)


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` and run the chosen subcommand; return the process exit code."""
    from cilia_envs.errors import OutputLocked, SimulationDiverged

    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(full=[c for c in COMMANDS if c == _command(argv)])
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, SimulationDiverged, OutputLocked) as exc:  # one line, not a trace
        if args.debug:
            raise
        parser.exit(2, f"cilia-envs {args.command}: error: {exc}\n")
        return 2  # pragma: no cover (parser.exit exits)
    except KeyboardInterrupt as exc:  # Ctrl-C: one line and 130, not a trace
        if args.debug:
            raise
        detail = f" {exc}" if str(exc) else ""
        print(f"cilia-envs {args.command}: interrupted{detail}", file=sys.stderr)
        return INTERRUPTED_STATUS
