"""Score learned policies and the baselines on one env under the evaluation protocol.

Usage (from the repository root)::

    PYTHONPATH=. python agents/evaluate.py --env ENV [--env-kwargs KEY:VALUE ...] \
        [--runs RUN_FOLDER ...] [--seed 1000000] [--episodes 100] [--max-steps N] \
        [--out results.json]

The command line of :func:`agents.evaluation.run` (the one evaluation loop; which envs, which
baselines, what the JSON holds: :mod:`agents.evaluation`). It prints the table of
``docs/agents.md`` and each row as it is scored, and writes the JSON to ``--out``.

On a terminal (stdout) a progress bar on stderr counts the episodes run, selection episodes
included (``--progress`` shows it anywhere, ``--quiet`` hides it and the rows as they come: only
the table is printed). Every run folder is loaded and checked against the env before any
episode runs; an unknown env id, env arguments the env does not take, a missing run folder, a
model trained on another env (its observation or action shape), or an ``--out`` that cannot be
written end the script with one line and status 2 (``--debug``: the traceback;
:mod:`agents.script_errors`).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import argparse

from agents.evaluation import EvalConfig, run, write_results
from agents.learners import limit_threads
from agents.protocol import EvalProtocol
from agents.run_spec import parse_env_kwargs
from agents.script_errors import (
    add_debug_option,
    check_env_id,
    check_env_kwargs,
    check_output_file,
    check_run_folder,
    known_env_ids,
    run_main,
)


def build_parser() -> argparse.ArgumentParser:
    """The script's arguments."""
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--env", required=True)
    p.add_argument("--env-kwargs", nargs="*", metavar="KEY:VALUE")
    p.add_argument("--runs", nargs="*", type=Path, default=[], help="run folders to score")
    p.add_argument("--episodes", type=int, default=100, help="protocol episodes [100]")
    p.add_argument("--seed", type=int, default=EvalProtocol.seed, help="protocol's first seed")
    p.add_argument("--batch", type=int, default=100, help="episodes side by side [100]")
    p.add_argument(
        "--max-steps", type=int, default=None, help="intervals per episode [registered length]"
    )
    p.add_argument("--sweep-episodes", type=int, default=50, help="selection episodes [50]")
    p.add_argument("--no-baselines", action="store_true", help="score only the runs")
    p.add_argument("--gamma-step", type=float, default=0.25, help="constant sweep step [0.25]")
    p.add_argument("--groups", nargs="+", help="score only these baseline groups [all]")
    p.add_argument("--out", type=Path, help="write the results as JSON here")
    p.add_argument("--numba-threads", type=int, default=1, help="physics kernel threads [1]")
    shown = p.add_mutually_exclusive_group()
    shown.add_argument(
        "--progress",
        action="store_true",
        help="show a progress bar of the episodes on stderr [when stdout is a terminal]",
    )
    shown.add_argument(
        "--quiet", action="store_true", help="print only the table: no bar, no row as it comes"
    )
    add_debug_option(p)
    return p


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Parse ``argv``, evaluate, print the table, write the JSON.

    The env id, the run folders and ``--out`` are checked before anything runs (raising
    :class:`~agents.script_errors.ScriptError`; the script prints it as one line, status 2).
    """
    args = build_parser().parse_args(argv)
    check_env_id(args.env, known_env_ids())
    env_kwargs = parse_env_kwargs(args.env_kwargs)
    check_env_kwargs(args.env, env_kwargs)
    runs = [check_run_folder(path, "--runs") for path in args.runs]
    if args.out is not None:
        check_output_file(args.out, "--out")
    limit_threads(1, args.numba_threads)
    config = EvalConfig(
        env_id=args.env,
        env_kwargs=env_kwargs,
        runs=runs,
        protocol=EvalProtocol(args.episodes, args.seed, args.batch, max_steps=args.max_steps),
        sweep_episodes=args.sweep_episodes,
        baselines=not args.no_baselines,
        gamma_step=args.gamma_step,
        groups=args.groups,
    )
    show = args.progress or (not args.quiet and sys.stdout.isatty())
    results = run(config, log=(lambda line: None) if args.quiet else print, progress=show)
    write_results(results, args.out)
    return results


if __name__ == "__main__":
    sys.exit(run_main(main, "agents/evaluate.py"))
