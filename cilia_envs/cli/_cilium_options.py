"""Options shared by the single-cilium subcommands (``cilium``, ``compression``)."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from cilia_envs.physics.cilium import CiliumParams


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


def with_overrides(params: CiliumParams, assignments: list[str]) -> CiliumParams:
    """``params.with_overrides(assignments)``; a refusal names the ``--set`` it comes from.

    Raises:
        ValueError: ``"--set FIELD=VALUE: <why>"`` (an unknown field, a value that is not of
            the field's type, one out of range).
    """
    try:
        return params.with_overrides(assignments)
    except ValueError as exc:
        for item in assignments:  # the first assignment refused on its own, if one is
            try:
                params.with_overrides([item])
            except ValueError as alone:
                raise ValueError(f"--set {item}: {_why(params, item, alone)}") from exc
        given = " ".join(f"--set {item}" for item in assignments)
        raise ValueError(f"{given}: {exc}") from exc


#: What a value of each field type must be, for a value that does not parse as one.
_KINDS = {int: "an integer", float: "a number"}


def _why(params: CiliumParams, item: str, exc: ValueError) -> str:
    """``exc``'s message, or for a value that is no number what the field takes."""
    name, _, text = item.partition("=")
    kind = _KINDS.get(type(getattr(params, name, None)))
    if kind is not None and str(exc).startswith(("could not convert", "invalid literal")):
        return f"{name} must be {kind}, got {text!r}"
    return str(exc)
