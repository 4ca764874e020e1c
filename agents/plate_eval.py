"""Score plate controllers of CiliaSwarm-v0 (a thin wrapper of ``agents/evaluate.py``).

Usage (from the repository root)::

    PYTHONPATH=. python agents/plate_eval.py [--gammas 1.5 2.5 4 6] \
        [--runs runs/ppo/CiliaSwarm-v0_seed0] [--episodes 100] [--seed 1000000] [--batch 10] \
        [--max-steps 2000] [--out scores.json] [--plot protocol.png] [--skip-baselines]

The same as ``agents/evaluate.py --env CiliaSwarm-v0`` with the baselines fixed to one constant
Gamma per ``--gammas`` (each scored on the protocol, none selected) and the feedback rule
:class:`~agents.baselines.ShakeWhileOffBand`: the one evaluation loop
(:func:`agents.protocol.run_episodes`) and its plate meter (:class:`agents.protocol.BandMeter`:
``time_in_band``, ``mean_error``, ``return``, ``mean_gamma``, ``gamma_energy``), the same
seeding (episode ``i`` seeded ``seed + i``), the same JSON (:func:`agents.evaluation.run`).
``--max-steps`` is the protocol's episode length for every policy. ``--plot`` draws, for each
policy, its Gamma and the commanded and actual spinning fraction over the first protocol
episode (the trace in its result, :func:`agents.plots.plot_protocols`).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.baselines import ShakeWhileOffBand, schedule_baseline
from agents.protocol import PLATE_MEASURES, EvalProtocol, PolicyFactory
from agents.run_spec import parse_env_kwargs
from cilia_envs.schedules import Constant

__all__ = ["ENV_ID", "PLATE_MEASURES", "ShakeWhileOffBand", "baselines", "main", "parse_args"]

ENV_ID = "CiliaSwarm-v0"


def baselines(gammas: Sequence[float]) -> dict[str, dict[str, PolicyFactory]]:
    """Baseline groups: a constant Gamma for each of ``gammas`` and :class:`ShakeWhileOffBand`."""
    return {
        "constant": {
            f"constant Gamma = {g:g}": schedule_baseline(Constant(float(g))) for g in gammas
        },
        "feedback": {"shake while off the band (hold 1.5, shake 6)": ShakeWhileOffBand.factory()},
    }


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line (see the module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--gammas", type=float, nargs="*", default=[1.5, 2.5, 4.0, 6.0])
    p.add_argument("--runs", type=Path, nargs="*", default=[], help="agents/train.py run folders")
    p.add_argument(
        "--skip-baselines", action="store_true", help="score the runs only (no constants, no rule)"
    )
    p.add_argument("--env-kwargs", nargs="*", default=[], help="CiliaSwarm-v0 arguments")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=1_000_000)
    p.add_argument("--batch", type=int, default=10, help="episodes side by side")
    p.add_argument("--max-steps", type=int, default=None, help="steps per episode [2000]")
    p.add_argument("--out", type=Path, default=None, help="write the results as JSON here")
    p.add_argument(
        "--plot", type=Path, default=None, help="draw each policy's first protocol episode here"
    )
    args = p.parse_args(argv)
    for name in ("episodes", "batch", "max_steps"):
        value = getattr(args, name)
        if value is not None and value < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    """Score the baselines and any run folders; print the table, optionally write JSON, plot."""
    from agents.evaluation import EvalConfig, run, write_results

    args = parse_args(argv)
    if args.skip_baselines and not args.runs:
        raise SystemExit("plate_eval: --skip-baselines needs --runs")
    folders = [run.resolve() for run in args.runs]
    if len(set(folders)) < len(folders):
        raise SystemExit("plate_eval: --runs names a run twice")
    config = EvalConfig(
        env_id=ENV_ID,
        env_kwargs=parse_env_kwargs(args.env_kwargs),
        runs=list(args.runs),
        protocol=EvalProtocol(args.episodes, args.seed, args.batch, max_steps=args.max_steps),
        baselines=not args.skip_baselines,
        baseline_groups=baselines(args.gammas),
        select=False,
    )
    results = run(config, log=lambda line: None)
    write_results(results, args.out)
    if args.plot is not None:
        from agents.plots import plot_protocols

        traces = {f"{r['name']} (episode seed {args.seed})": r["trace"] for r in results["results"]}
        args.plot.parent.mkdir(parents=True, exist_ok=True)
        plot_protocols(traces, args.plot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
