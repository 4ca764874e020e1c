"""``cilia-envs figure``: list the paper-figure reproductions, or run one.

``cilia-envs figure --list`` prints one line per figure, its name first. ``cilia-envs figure
NAME [--smoke] [--out DIR]`` runs the figure's script from the repository's ``experiments/``
folder (found as :func:`cilia_envs.figures.experiments_dir` says: ``--experiments``, then
``$CILIA_ENVS_EXPERIMENTS``, then the nearest ``experiments/`` at or above the current folder,
then the one beside the package's source) and writes ``NAME.json`` and the figure's PNG and PDF
files into ``DIR`` (default ``results/NAME``; ``results/NAME-smoke`` with ``--smoke``, so that a
smoke run never replaces a full run's files). ``--from-json FILE`` redraws the figure from a
previous run's JSON without simulating (default ``DIR`` as for the run that wrote it: the
``-smoke`` folder for a smoke run's JSON). While a figure runs, each of its simulations shows a
progress bar on stderr when stderr is a terminal (``--progress`` / ``--no-progress`` decide
otherwise). ``NAME.json`` records the provenance of the figure's configuration
(``cilia_envs_version``, ``git_commit``, ``config_fingerprint``). See ``docs/reproducing.md``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from cilia_envs.cli._help import plain_text
from cilia_envs.cli._progress import add_progress_option, show_progress

#: One-line summary for ``cilia-envs --help``.
HELP = "list or run the paper-figure reproductions"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``figure`` subcommand."""
    parser = subparsers.add_parser("figure", help=HELP, description=plain_text(__doc__))
    parser.add_argument("name", nargs="?", help="the figure to run or redraw (see --list)")
    parser.add_argument("--list", action="store_true", help="list the figures, one per line")
    parser.add_argument(
        "--smoke", action="store_true", help="run a few seconds' size on the same code path"
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder [results/NAME; results/NAME-smoke with --smoke]",
    )
    parser.add_argument(
        "--experiments",
        type=Path,
        default=None,
        help="folder of the figure scripts [$CILIA_ENVS_EXPERIMENTS, else the nearest "
        "experiments/ at or above the current folder]",
    )
    parser.add_argument(
        "--from-json",
        type=Path,
        default=None,
        metavar="FILE",
        help="redraw the figure from this JSON of an earlier run, without simulating",
    )
    add_progress_option(parser, "each simulation")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """List the figures, or run (or redraw) the one named.

    Raises:
        ValueError: for a missing experiments folder, an unknown figure, an ``--out`` that is
            not a writable folder, or a ``--from-json`` file that cannot be read or is not a
            figure run's JSON (one line each, see :mod:`cilia_envs.cli`).
    """
    try:
        return _run(args)
    except FileNotFoundError as exc:  # no experiments folder: a one-line error, not a trace
        raise ValueError(str(exc)) from exc


def _run(args: argparse.Namespace) -> int:
    from cilia_envs.cli.paths import check_output_folder, read_json
    from cilia_envs.figures import default_out_dir, discover, get_figure, replot, report, run_figure

    if args.list:
        for entry in discover(args.experiments).values():
            print(entry.describe())
        return 0
    if not args.name:
        raise ValueError("give a figure NAME or --list")
    entry = get_figure(args.name, args.experiments)
    if args.from_json:
        record = read_json(args.from_json, "--from-json")
        if not isinstance(record, dict) or "results" not in record:
            raise ValueError(
                f"--from-json {args.from_json}: not the JSON of a figure run (an object with "
                "'figure' and 'results', as `cilia-envs figure NAME` writes)"
            )
        smoke = record.get("smoke") is True
    else:
        smoke = args.smoke
    out = args.out if args.out is not None else default_out_dir(entry.name, smoke=smoke)
    check_output_folder(out, "--out")
    if args.from_json:
        for path in replot(entry, args.from_json, out):
            print(f"wrote {path}")
        return 0
    report(run_figure(entry, out, smoke=args.smoke, progress=show_progress(args.progress)))
    return 0
