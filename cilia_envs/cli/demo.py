"""``cilia-envs demo``: a short 2D run that prints the mode statistics and writes two plots.

The 10x10 isotropic walker of the SI's Fig S9 (M = 1, tau_n = 0.5) in a disk of radius 30,
four systems from random orientations, pooled, at noise D = 0.3 instead of Fig S9's 0.2: at
0.2 a walker switches mode less than once in the 6000 time units of the run (a demo would
show none; ``--noise 0.2`` gives Fig S9's scene), at 0.3 the walkers switch between
translation and rotation a few times (4 with ``--seed 0``). It prints the mode fractions, the
translational peak v0, the rotational peaks omega0 and the switching rate, and writes
``speed_omega_map.png`` (the |V|–omega PDF, as Fig S9D) and ``trajectory.png`` (one panel per
walker: its path in the arena, shaded from light grey at the start to black at the end along a
time colour bar, over a coloured band that says its mode, with the start and end marked) into
``--out``. Lengths are in units of the cilia spacing ``l0``, speeds in ``V0`` (the speed of a
fully polarized walker), rates in rad per ``l0 / V0``. A progress bar of the simulation is
shown on stderr when it is a terminal (``--progress`` / ``--no-progress`` decide otherwise).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from cilia_envs.cli._help import plain_text
from cilia_envs.cli._progress import add_progress_option, show_progress

if TYPE_CHECKING:
    import numpy as np
    from matplotlib.figure import Figure

    from cilia_envs.physics.active_solid import Records

#: The demo's noise D: Fig S9's 0.2 gives no switch in a run this short (see above).
DEMO_NOISE = 0.3

#: One-line summary for ``cilia-envs --help``.
HELP = "short 2D demo run with plots"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo`` subcommand."""
    parser = subparsers.add_parser("demo", help=HELP, description=plain_text(__doc__))
    parser.add_argument(
        "--out", type=Path, default=Path("cilia_demo"), help="folder the plots are written to"
    )
    parser.add_argument(
        "--duration", type=float, default=1500.0, help="simulated time per walker (l0/V0)"
    )
    parser.add_argument(
        "--systems", type=int, default=4, help="independent walkers, one arena and panel each"
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed of the walkers' run")
    parser.add_argument(
        "--noise", type=float, default=DEMO_NOISE, help="angular noise D on the cilia's directions"
    )
    add_progress_option(parser, "the simulated chunks")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Simulate, print the statistics, write the plots.

    Raises:
        ValueError: before simulating, if ``--out`` is not (and cannot be created as) a
            folder this user can write in, or the run's records would not fit in memory.
    """
    from cilia_envs.cli.paths import check_output_folder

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
    rec, seconds, steps = simulate(config, progress=show_progress(args.progress))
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


def _plot_trajectories(
    rec: Records, modes: Sequence[np.ndarray], radius: float, path: Path
) -> None:
    trajectory_figure(rec, modes, radius).savefig(path, dpi=120)


#: Colour of each mode's band in :func:`trajectory_figure` (by name; legend order).
MODE_COLOURS = {
    "STATIC": "tab:green",
    "TRANSLATION": "tab:blue",
    "ROTATION_CW": "tab:red",
    "ROTATION_CCW": "tab:orange",
}
#: Colour map of the path's time: light grey at the start to black at the end.
TIME_CMAP_RANGE = (0.35, 1.0)


def trajectory_figure(rec: Records, modes: Sequence[np.ndarray], radius: float) -> Figure:
    """The walkers' paths in the arena, one panel each (a matplotlib figure).

    Each path is a line coloured by time (a grey scale, light at the start to black at the
    end, read off one colour bar in ``l0 / V0``; the path's ``LineCollection`` holds each
    segment's mid-time as its array), drawn over a wide translucent band coloured by mode
    (the legend lists only the modes that occur), with the start (open circle) and end
    (filled circle) marked. Axes in ``l0`` with a 10 ``l0`` scale bar. The layout keeps every
    title, label, the colour bar and the legend inside the figure.

    Args:
        rec: ``x`` and ``y`` of shape ``(walkers, R)`` and the sample times ``t`` ``(R,)``.
        modes: per walker, the mode (:class:`~cilia_envs.analysis.modes.Mode`) of each sample.
        radius: the arena's radius (``l0``).
    """
    import numpy as np
    from matplotlib import colormaps
    from matplotlib.collections import LineCollection
    from matplotlib.colors import ListedColormap, Normalize
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    from cilia_envs.analysis.modes import Mode

    t = np.asarray(rec.t, dtype=float)
    greys = colormaps["Greys"](np.linspace(*TIME_CMAP_RANGE, 256))
    time_map, norm = ListedColormap(greys, name="time"), Normalize(t[0], t[-1])
    n = len(modes)
    fig = Figure(figsize=(2.8 * n + 1.2, 3.5), layout="compressed")
    axes = list(fig.subplots(1, n, sharex=True, sharey=True, squeeze=False).flat)
    shown: dict[Mode, Line2D] = {}
    for b, ax in enumerate(axes):
        xy = np.column_stack([rec.x[b], rec.y[b]])
        segments = np.stack([xy[:-1], xy[1:]], axis=1)
        ax.add_patch(Circle((0, 0), radius, fill=False, color="k", lw=1))
        for name, colour in MODE_COLOURS.items():
            mode = Mode[name]
            along = np.asarray(modes[b][:-1]) == mode
            if along.any():
                ax.add_collection(
                    LineCollection(segments[along], colors=colour, lw=5, alpha=0.3, zorder=1)
                )
                shown[mode] = Line2D([], [], color=colour, lw=5, alpha=0.3)
        path = LineCollection(segments, cmap=time_map, norm=norm, lw=1.0, zorder=2)
        path.set_array(0.5 * (t[:-1] + t[1:]))  # each segment at its mid-time
        ax.add_collection(path)
        ax.plot(*xy[0], "o", mfc="w", mec="k", ms=5, zorder=3)
        ax.plot(*xy[-1], "o", color="k", ms=5, zorder=3)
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
    axes[0].set_ylabel("y (l0)", fontsize=8)
    colour_bar = fig.colorbar(path, ax=axes, shrink=0.8, pad=0.02)
    colour_bar.set_label("time (l0/V0)", fontsize=8)
    colour_bar.ax.tick_params(labelsize=7)
    occurring = [Mode[name] for name in MODE_COLOURS if Mode[name] in shown]
    handles = [shown[mode] for mode in occurring]
    labels = [mode.name.lower().replace("_", " ") for mode in occurring]
    handles += [
        Line2D([], [], ls="", marker="o", mfc="w", mec="k", ms=5),
        Line2D([], [], ls="", marker="o", color="k", ms=5),
    ]
    fig.legend(
        handles,
        [*labels, "start", "end"],
        loc="outside lower center",
        ncol=len(handles),
        frameon=False,
        fontsize=8,
    )
    return fig
