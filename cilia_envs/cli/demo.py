"""``cilia-envs demo``: a short 2D run that prints the mode statistics and writes two plots.

The 10x10 isotropic walker of the SI's Fig S9 (M = 1, tau_n = 0.5) in a disk of radius 30,
four systems from random orientations, pooled, at noise D = 0.3 instead of Fig S9's 0.2: at
0.2 a walker switches mode less than once in the 6000 time units of the run (a demo would
show none; ``--noise 0.2`` gives Fig S9's scene), at 0.3 the walkers switch between
translation and rotation a few times (4 with ``--seed 0``). It prints the mode fractions, the
translational peak v0, the rotational peaks omega0 and the switching rate, and writes
``speed_omega_map.png`` (the |V|–omega PDF, as Fig S9D) and ``trajectory.png`` (the paths of
the walkers in the arena, coloured by mode) into ``--out``. Lengths are in units of the cilia
spacing ``l0``, speeds in ``V0`` (the speed of a fully polarized walker), rates in rad per
``l0 / V0``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

#: The demo's noise D: Fig S9's 0.2 gives no switch in a run this short (see above).
DEMO_NOISE = 0.3

#: One-line summary for ``cilia-envs --help``.
HELP = "short 2D demo run with plots"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo`` subcommand."""
    parser = subparsers.add_parser("demo", help=HELP, description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("cilia_demo"), help="output folder")
    parser.add_argument("--duration", type=float, default=1500.0, help="time units per walker")
    parser.add_argument("--systems", type=int, default=4, help="independent walkers")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--noise", type=float, default=DEMO_NOISE, help="angular noise D")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Simulate, print the statistics, write the plots.

    Raises:
        ValueError: before simulating, if ``--out`` is not (and cannot be created as) a
            folder this user can write in, or the run's records would not fit in memory.
    """
    from cilia_envs.cli._paths import check_output_folder

    check_output_folder(args.out, "--out")  # before the heavy imports and the run
    from cilia_envs.analysis.modes import classify_2d
    from cilia_envs.analysis.plots import plot_pdf_2d
    from cilia_envs.physics.active_solid import vortex_rotation_rate
    from cilia_envs.physics.designs import get_design
    from cilia_envs.stats import SceneConfig, check_memory, simulate, summarize, warm_up

    config = SceneConfig(
        duration=args.duration, systems=args.systems, seed=args.seed, noise=args.noise
    )
    check_memory(config, names={"duration": "--duration", "systems": "--systems"})
    compile_seconds = warm_up(config)
    rec, seconds, steps = simulate(config, progress=True)
    stats = summarize(config, rec, seconds, steps)
    fr = stats["mode_fractions"]
    print(
        f"10x10 walker, M={config.inertia}, D={config.noise}, tau_n={config.tau_n}, "
        f"R_arena={config.arena_radius}: {config.systems} walkers x {config.duration:g} "
        f"time units ({steps:,} steps in {seconds:.1f} s, after {compile_seconds:.1f} s of "
        f"compilation or cache loading)"
    )
    print(
        f"  mode fractions: translation {fr['translation']:.3f}, rotation cw "
        f"{fr['rotation_cw']:.3f}, ccw {fr['rotation_ccw']:.3f}, "
        f"static {fr['static']:.3f}"
    )
    v0 = "none" if stats["v0"] is None else f"{stats['v0']:.3f}"
    om = ", ".join(f"{w:+.3f}" for w in stats["omega0"]) or "none"
    print(
        f"  translational peak v0 = {v0} V0; rotational peaks omega0 = {om} "
        f"(noiseless vortex {stats['omega_vortex']:.3f})"
    )
    print(
        f"  switches: {stats['switches']} ({stats['switches_per_1000']:.2f} "
        f"+- {stats['switches_per_1000_err']:.2f} per 1000 time units)"
    )
    args.out.mkdir(parents=True, exist_ok=True)
    plot_pdf_2d(
        rec.speed.ravel(),
        rec.omega.ravel(),
        args.out / "speed_omega_map.png",
        labels=("speed |V| (V0)", "rotation rate omega (rad per l0/V0)"),
    )
    omega_ref = vortex_rotation_rate(get_design(config.design), config.tau_n)
    modes = [
        classify_2d(rec.speed[b], rec.omega[b], 1.0, omega_ref, min_dwell=10)
        for b in range(config.systems)
    ]
    _plot_trajectories(rec, modes, config.arena_radius, args.out / "trajectory.png")
    print(f"  wrote {args.out / 'speed_omega_map.png'} and {args.out / 'trajectory.png'}")
    return 0


def _plot_trajectories(rec, modes, radius: float, path: Path) -> None:
    trajectory_figure(rec, modes, radius).savefig(path, dpi=120)


def trajectory_figure(rec, modes, radius: float):
    """The walkers' paths in the arena coloured by mode (a matplotlib figure).

    Axes in ``l0`` with a 10 ``l0`` scale bar; the legend lists only the modes that occur.
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    from cilia_envs.analysis.modes import Mode

    colours = {
        Mode.STATIC: "0.6",
        Mode.TRANSLATION: "tab:blue",
        Mode.ROTATION_CW: "tab:red",
        Mode.ROTATION_CCW: "tab:orange",
    }
    fig = Figure(figsize=(3 * len(modes), 3.4), layout="constrained")
    axes = fig.subplots(1, len(modes), sharey=True, squeeze=False)
    handles = {}
    for b, ax in enumerate(axes.flat):
        ax.add_patch(Circle((0, 0), radius, fill=False, color="k", lw=1))
        for mode, colour in colours.items():
            mask = modes[b] == mode
            if mask.any():
                handles[mode] = ax.scatter(
                    rec.x[b][mask],
                    rec.y[b][mask],
                    s=0.3,
                    color=colour,
                    label=mode.name.lower().replace("_", " "),
                )
        ax.set_aspect("equal")
        ax.set_xlim(-radius, radius)
        ax.set_ylim(-radius, radius)
        ax.set_title(f"walker {b}", fontsize=9)
        ax.set_xlabel("x (l0)", fontsize=8)
        ax.tick_params(labelsize=7)
        bar = 10.0  # scale bar, bottom left
        x0, y0 = -0.95 * radius, -0.92 * radius
        ax.plot([x0, x0 + bar], [y0, y0], color="k", lw=2)
        ax.text(
            x0 + bar / 2, y0 + 0.03 * radius, f"{bar:g} l0", ha="center", va="bottom", fontsize=7
        )
    axes.flat[0].set_ylabel("y (l0)", fontsize=8)
    ordered = [handles[m] for m in colours if m in handles]
    fig.legend(
        ordered,
        [h.get_label() for h in ordered],
        loc="outside lower center",
        ncol=max(len(ordered), 1),
        markerscale=15,
        frameon=False,
        fontsize=8,
    )
    return fig
