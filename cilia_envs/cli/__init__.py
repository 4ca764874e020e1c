"""The ``cilia-envs`` command line.

Each subcommand lives in its own module of this package, which defines ``register(subparsers)``
(adds its parser and sets ``func``) and is listed in :data:`COMMANDS`. Modules are imported only
to build the parser, so ``cilia-envs --help`` stays fast; heavy work happens inside ``func``.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Sequence

#: Subcommand modules, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = ("demo", "stats", "sweep", "figure", "cilium", "compression")


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="cilia-envs", description="Simulate, analyse and control vibrated ciliary walkers."
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"cilia_envs.cli.{name}").register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` and run the chosen subcommand; return the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:  # bad input reaches the user as a one-line error, not a trace
        parser.error(str(exc))
        return 2  # pragma: no cover (parser.error exits)
