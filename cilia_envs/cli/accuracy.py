"""``cilia-envs accuracy``: bias against wall-clock time for each scheme at a ladder of steps."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

HELP = "work-precision study: bias and statistical error against wall time per scheme"
#: The scenes (kept here so that building the parser imports no simulator).
SCENES = ("track", "track-bidirectional", "arena", "swarm", "cilium")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``accuracy`` subcommand."""
    parser = subparsers.add_parser(
        "accuracy",
        help=HELP,
        description="Run every scheme of SCENE at a ladder of steps and report, per observable, "
        "its value, statistical error (over independent systems), bias against the converged "
        "reference (finest step, or Richardson where the order is clean) and the wall time.",
    )
    parser.add_argument("scene", choices=SCENES, help="the scene to study")
    parser.add_argument("--smoke", action="store_true", help="a seconds-long size (tests)")
    parser.add_argument(
        "--dts",
        type=float,
        nargs="+",
        default=None,
        help="steps, coarse to fine, at least two (override)",
    )
    parser.add_argument("--systems", type=int, default=None, help="independent systems per step")
    parser.add_argument("--duration", type=float, default=None, help="simulated time per system")
    parser.add_argument("--schemes", nargs="+", default=None, help="schemes to run (default all)")
    parser.add_argument("--seed", type=int, default=0, help="seed of every step [%(default)s]")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--markdown", action="store_true", help="print Markdown tables")
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="write accuracy_SCENE.json and accuracy_SCENE.png here",
    )
    parser.add_argument("--progress", action="store_true", help="one line per run on stderr")
    parser.add_argument(
        "--checkpoint",
        type=Path,
        default=None,
        metavar="DIR",
        help="keep each finished run here; a rerun with the same DIR loads them",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the study and print it (text or JSON); write the JSON and figure under ``--out``.

    Raises:
        ValueError: before any run, if ``--out`` or ``--checkpoint`` is not (and cannot be
            created as) a folder this user can write in, or ``--dts`` (at least two steps,
            coarse to fine), ``--systems`` or ``--duration`` is refused by
            :class:`~cilia_envs.accuracy.study.StudySize`.
    """
    from dataclasses import replace

    from cilia_envs.cli.paths import check_output_folder

    for option, folder in (("--out", args.out), ("--checkpoint", args.checkpoint)):
        if folder is not None:
            check_output_folder(folder, option)  # before the heavy imports and the runs
    from cilia_envs.accuracy.study import (
        SIZES,
        format_study,
        markdown_study,
        plot_study,
        run_study,
    )

    size = SIZES[args.scene]["smoke" if args.smoke else "full"]
    changes = {
        "dts": None if args.dts is None else tuple(args.dts),
        "systems": args.systems,
        "duration": args.duration,
    }
    given = {k: v for k, v in changes.items() if v is not None}
    try:
        size = replace(size, **given)
    except ValueError as exc:  # StudySize's message starts with the field's name
        field = str(exc).split(" ", 1)[0]
        if field not in given:
            raise
        value = given[field]
        shown = " ".join(f"{v:g}" for v in value) if isinstance(value, tuple) else f"{value:g}"
        raise ValueError(f"--{field} {shown}: {exc}") from exc
    result = run_study(
        args.scene,
        size,
        schemes=args.schemes,
        seed=args.seed,
        progress=args.progress,
        checkpoint=args.checkpoint,
    )
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / f"accuracy_{args.scene}.json").write_text(json.dumps(result, indent=1))
        plot_study(result, args.out / f"accuracy_{args.scene}.png")
    if args.json:
        print(json.dumps(result))
    else:
        print(markdown_study(result) if args.markdown else format_study(result))
    return 0
