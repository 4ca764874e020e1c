"""``cilia-envs sweep CONFIG.yaml``: run (or resume) a parameter sweep; see ``docs/sweeps.md``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cilia_envs.cli._progress import add_progress_option, show_progress

#: One-line summary for ``cilia-envs --help``.
HELP = "run or resume a parameter sweep from a YAML config"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` subcommand."""
    parser = subparsers.add_parser(
        "sweep",
        help=HELP,
        description=(
            "Evaluate a point function over a grid or list of parameters and seeds. Each "
            "finished point is written to OUT/points/<id>.json at once, with the package "
            "version, git commit and fingerprint of its call; rerunning the same command "
            "resumes a killed sweep without recomputing finished points."
        ),
    )
    parser.add_argument("config", type=Path, help="the sweep's YAML file (docs/sweeps.md)")
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="folder the points are written to (default: runs/sweeps/<config>)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes that evaluate points (default: all cores)",
    )
    parser.add_argument(
        "--dask",
        metavar="ADDRESS|local",
        default=None,
        help="run on a Dask cluster: a scheduler address (tcp://host:8786) or 'local'",
    )
    add_progress_option(parser, "the points done")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the sweep; return 0 when every point is done, 1 when some failed.

    Raises:
        ValueError: if the config cannot be read (no such file, a folder, permission denied)
            or is invalid, or the output folder is not (and cannot be created as) a folder
            this user can write in; all before any point runs.
        OutputLocked: if another sweep is writing to the output folder (its PID and start
            time in the message).
    """
    from cilia_envs.cli.paths import check_output_folder, os_error_reason
    from cilia_envs.sweep import SweepConfig, SweepInterrupted, run_sweep

    try:
        config = SweepConfig.from_yaml(args.config)
    except OSError as exc:
        raise ValueError(
            f"cannot read the sweep config {args.config}: {os_error_reason(exc)}"
        ) from exc
    if args.out is not None:
        out, option = args.out, "--out"
    else:
        out, option = Path("runs", "sweeps", args.config.stem), "the default --out"
    check_output_folder(out, option)
    try:
        report = run_sweep(
            config, out, workers=args.workers, dask=args.dask, progress=show_progress(args.progress)
        )
    except SweepInterrupted as exc:  # the workers are stopped; finished points are on disk
        done = exc.report
        print(
            f"{done.out_dir}: {exc}; {done.skipped + done.completed} of {done.total} points "
            "are on disk; rerun the command to resume",
            file=sys.stderr,
        )
        return 128 + exc.signum
    print(
        f"{report.out_dir}: {report.total} points, {report.skipped} already done, "
        f"{report.completed} computed, {len(report.failed)} failed"
    )
    if report.failed:
        print(
            f"failed points (tracebacks in {report.out_dir / 'failed'}): "
            f"{', '.join(report.failed)}; rerun the command to retry them",
            file=sys.stderr,
        )
        return 1
    return 0
