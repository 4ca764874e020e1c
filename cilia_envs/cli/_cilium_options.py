"""Options shared by the single-cilium subcommands (``cilium``, ``compression``)."""

from __future__ import annotations

import argparse


def add_cilium_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--set FIELD=VALUE`` (repeatable CiliumParams overrides) and ``--json``."""
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override a CiliumParams field (repeatable)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
