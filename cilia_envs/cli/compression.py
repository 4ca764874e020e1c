"""``cilia-envs compression``: the simulated Instron compression test of Fig S3B."""

from __future__ import annotations

import argparse
import json

from cilia_envs.cli._cilium_options import add_cilium_options, with_overrides

#: One-line summary for ``cilia-envs --help``.
HELP = "quasi-static compression of the x5 cilium (Fig S3B): peak force and displacement"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``compression`` subcommand."""
    parser = subparsers.add_parser(
        "compression",
        help=HELP,
        description="Compress the scaled-up cilium quasi-statically (SI 2.E.2, Fig S3B) and "
        "report the peak of its force-displacement curve.",
    )
    parser.add_argument("--scale", type=float, default=5.0, help="sample size / cilium size")
    parser.add_argument(
        "--compression", type=float, default=0.6, help="final displacement / sample length"
    )
    parser.add_argument("--points", type=int, default=61, help="equilibria along the curve")
    add_cilium_options(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the test and print the peak."""
    from cilia_envs.physics.cilium import CiliumParams
    from cilia_envs.physics.cilium.compression import CompressionTest, run_compression

    p = with_overrides(CiliumParams(), args.overrides)
    test = CompressionTest(scale=args.scale, compression=args.compression, n_points=args.points)
    res = run_compression(p, test)
    force, disp = res.peak
    out = {
        "scale": test.scale,
        "sample_length_mm": 1e3 * p.length * test.scale,
        "peak_force_N": force,
        "peak_displacement_mm": 1e3 * disp,
        "final_force_N": float(res.force[-1]),
        "final_displacement_mm": float(1e3 * res.displacement[-1]),
        "points": test.n_points,
    }
    if args.json:
        print(json.dumps(out))
    else:
        for key, value in out.items():
            print(f"{key:22s} {value}")
    return 0
