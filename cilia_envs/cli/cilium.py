"""``cilia-envs cilium``: simulate one vibrated cilium on the track and classify its motion."""

from __future__ import annotations

import argparse
import json
import math

from cilia_envs.cli._cilium_options import add_cilium_options, with_overrides

#: One-line summary for ``cilia-envs --help``.
HELP = "simulate a single vibrated cilium (SI section 2) and report its regime"

#: The reading used unless ``--reading`` says otherwise (see docs/cilium.md).
DEFAULT_READING = "paper"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``cilium`` subcommand."""
    parser = subparsers.add_parser(
        "cilium",
        help=HELP,
        description="Simulate a single vibrated cilium on the 20 cm track (SI section 2) and "
        "report its locomotion regime, cruise speed and <V_x^2>.",
    )
    parser.add_argument("--gamma", type=float, default=2.4, help="peak plate acceleration, in g")
    parser.add_argument("--duration", type=float, default=20.0, help="simulated time, s")
    parser.add_argument("--seed", type=int, default=0, help="seed of the initial bow")
    parser.add_argument(
        "--method",
        choices=("semi-implicit", "rk45-paper"),
        default="semi-implicit",
        help="integrator (rk45-paper is ~500x slower)",
    )
    parser.add_argument("--dt", type=float, default=None, help="step of the fast scheme, s")
    parser.add_argument(
        "--reading",
        default=DEFAULT_READING,
        choices=("paper", "load-as-weight", "load-as-mass"),
        help="reading of the paper's load W_body",
    )
    add_cilium_options(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Simulate and print the observables."""
    import numpy as np

    from cilia_envs.errors import SimulationDiverged
    from cilia_envs.physics.cilium import DEFAULT_DT, CiliumParams, simulate
    from cilia_envs.physics.cilium.regimes import analyse
    from cilia_envs.physics.cilium.stability import check_stability

    p = with_overrides(CiliumParams.readings()[args.reading], args.overrides)
    dt = DEFAULT_DT if args.dt is None else args.dt
    record_dt = 1.0 / (10.0 * p.frequency)  # simulate's default: ten samples per plate period
    if not (math.isfinite(dt) and 0 < dt <= record_dt):
        raise ValueError(
            f"--dt must be a finite number in (0, {record_dt:g}] s (the recording "
            f"interval), got {dt!r}; the default is {DEFAULT_DT:g} s"
        )
    if abs(round(record_dt / dt) * dt - record_dt) > 1e-9 * record_dt:
        raise ValueError(
            f"--dt {dt:g} s must divide the recording interval {record_dt:g} s "
            f"into whole steps; the default is {DEFAULT_DT:g} s"
        )
    fixed_step = dt if args.method == "semi-implicit" else None
    check_stability(p, args.gamma, fixed_step, names=("--gamma", "--dt"))
    try:
        tr = simulate(
            p,
            args.gamma,
            args.duration,
            method=args.method,
            dt=dt,
            rng=np.random.default_rng(args.seed),
        )
    except SimulationDiverged as exc:
        raise ValueError(
            f"--dt {dt:g} s is too coarse for this cilium: the simulation diverged "
            f"at step {exc.step} ({exc.details}); use a smaller --dt (default "
            f"{DEFAULT_DT:g} s)"
        ) from exc
    res = analyse(tr.t, tr.top[0, :, 0], p.frequency, 0.5 * p.track_length)
    out = {
        "gamma": args.gamma,
        "duration_s": args.duration,
        "seed": args.seed,
        "reading": args.reading,
        "method": tr.method,
        "dt_s": tr.dt,
        **res.summary(),
        "final_x_cm": 100 * float(tr.top[0, -1, 0]),
        "integration_steps": int(tr.steps[0]),
        "wall_seconds": tr.wall_seconds,
    }
    if args.json:
        print(json.dumps(out))
    else:
        for key, value in out.items():
            print(f"{key:20s} {value}")
    return 0
