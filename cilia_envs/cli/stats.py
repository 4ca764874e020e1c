"""``cilia-envs stats``: run one passive scene and print its statistics (text or JSON).

Every option is a field of :class:`~cilia_envs.stats.SceneConfig`. The output is the dict of
:func:`~cilia_envs.stats.scene_statistics` with the keys of
:func:`~cilia_envs.run_info.provenance` of the scene's configuration (``cilia_envs_version``,
``git_commit``, ``config_fingerprint``). A progress bar of the simulated chunks is shown on
stderr when it is a terminal (``--progress`` / ``--no-progress`` decide otherwise; none by
default when the ``--json`` output goes to a pipe or file). Ctrl-C stops the run: the
statistics of the time simulated so far are printed (``partial`` true, their
``simulated_duration``), then one line on stderr, and the exit status is 130.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import fields

from cilia_envs.cli._help import plain_text
from cilia_envs.cli._progress import add_progress_option, show_progress

#: One-line summary for ``cilia-envs --help``.
HELP = "simulate a passive scene and print its mode statistics"

#: What each :class:`~cilia_envs.stats.SceneConfig` field's option does (its ``--help`` line).
#: Only ``--scene`` has argparse choices: the other names are checked by ``SceneConfig``,
#: whose one-line error lists the allowed values (argparse would print its long usage too).
FIELD_HELP = {
    "scene": "the scene: track (polar units, Eqs. rigid_1D), track-bidirectional (bistable "
    "units along x) or arena (a disk, Eqs. rigid_2D)",
    "design": "the walker's cilia array: square5, square10, bidirectional5 or ring16",
    "inertia": "dimensionless mass M (0: overdamped)",
    "noise": "angular noise D on the cilia's directions",
    "tau_n": "alignment length tau_n of the cilia's directions (spacings l0)",
    "dt": "integration time step (l0/V0)",
    "scheme": "stochastic integrator: heun (switching rates independent of the step at dt "
    "0.01), euler (the SI's Euler-Maruyama) or symplectic (symplectic Euler)",
    "duration": "simulated time per system after the transient (l0/V0)",
    "transient": "time simulated and discarded before sampling starts (l0/V0)",
    "seed": "random seed of the batch of systems",
    "init": "initial directions: random (the paper's), aligned (translating) or vortex (rotating)",
    "track_length": "length L_track of the track, 1D scenes (l0)",
    "arena_radius": "radius R_arena of the disk, arena scene (l0)",
    "n_pinned": "pinned particles of the arena's ring (0: the SI's spacing, 200 up to R = 30)",
    "wall_force": "how the ring's summed force enters the translation equation: mean "
    "(divided by the unit count) or sum (the printed sum, unscaled)",
    "wca_form": "the WCA force of the ring: as_written (the SI's formula) or gradient (with "
    "the 1/r of the potential's gradient)",
    "systems": "independent systems, run batched and pooled",
    "sample_every": "interval between the pose samples that are classified (l0/V0)",
    "min_dwell": "shortest mode run the classifier keeps; shorter ones merge into their "
    "neighbours (l0/V0)",
    "trapped_threshold": "|V_x| below which a 1D sample counts as trapped (V0)",
    "walkers": "walkers per arena (arena scene; statistics pooled per walker)",
}


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``stats`` subcommand: one option per :class:`~cilia_envs.stats.SceneConfig` field."""
    from cilia_envs.stats import SCENES, SceneConfig

    # a short usage line: argparse's own lists every option (16 lines above a refused value)
    parser = subparsers.add_parser(
        "stats", help=HELP, description=plain_text(__doc__), usage="%(prog)s [options]"
    )
    for field in fields(SceneConfig):
        parser.add_argument(
            "--" + field.name.replace("_", "-"),
            dest=field.name,
            default=field.default,
            type=type(field.default),
            choices=SCENES if field.name == "scene" else None,
            help=FIELD_HELP[field.name] + " [%(default)s]",
        )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_progress_option(parser, "the simulated chunks", json=True)
    parser.set_defaults(func=run)


#: How the memory check names the options it suggests changing.
OPTION_NAMES = {"duration": "--duration", "sample_every": "--sample-every", "systems": "--systems"}


def run(args: argparse.Namespace) -> int:
    """Run the scene and print the statistics, with the provenance of its configuration.

    Raises:
        ValueError: before anything runs, for a ``--dt`` the scene cannot run, a
            ``--transient`` not shorter than ``--duration``, or a run whose
            records would take more than half of this machine's physical memory
            (:func:`cilia_envs.stats.check_memory`, naming ``--duration`` and the limit).
        SceneInterrupted: on Ctrl-C during the simulation, after the statistics of the part
            simulated were printed (:func:`cilia_envs.cli.main` makes it one line and 130).
    """
    from cilia_envs.stats import SceneConfig, SceneInterrupted, check_memory, scene_statistics

    options = {f.name: getattr(args, f.name) for f in fields(SceneConfig)}
    _check_dt(options)
    check_memory(SceneConfig(**options), names=OPTION_NAMES)
    progress = show_progress(args.progress, json_output=args.json)
    try:
        result = scene_statistics(progress=progress, **options)
    except SceneInterrupted as exc:
        partial = exc.statistics()
        if partial is not None:
            _print(partial, args.json)
        raise
    _print(result, args.json)
    return 0


def _print(result: dict, as_json: bool) -> None:
    """Print ``result`` and its provenance: one JSON object, or one ``key: value`` a line."""
    from cilia_envs.run_info import provenance

    cited = {**result, **provenance(result["config"])}
    if as_json:
        print(json.dumps(cited), flush=True)
        return
    for key, value in cited.items():
        if key != "config":
            print(f"{key:>24}: {value}")


def _check_dt(options: dict) -> None:
    """Reject a ``--dt`` the scene cannot run, naming ``--dt`` and what it may be."""
    from cilia_envs.stats import SceneConfig

    dt, sample_every = options["dt"], options["sample_every"]
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"--dt must be a finite number > 0, got {dt!r}")
    if dt > sample_every:
        raise ValueError(f"--dt {dt:g} must not exceed --sample-every {sample_every:g}")
    try:
        solid = SceneConfig(**options).build()
    except ValueError as exc:
        if "dt" not in str(exc):
            raise
        raise ValueError(f"--dt {dt:g}: {exc}") from exc
    limit, what = solid.contact_step_limit(1.0)  # passive scenes: drive 1, speed 1 V0
    if dt > limit:
        raise ValueError(f"--dt {dt:g} would diverge: {what} needs --dt <= {limit:.4g}")
