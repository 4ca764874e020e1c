"""``cilia-envs stats``: run one passive scene and print its statistics (text or JSON)."""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import fields

#: One-line summary for ``cilia-envs --help``.
HELP = "simulate a passive scene and print its mode statistics"

_HELP = {
    "scene": "track (polar, Eqs. rigid_1D), track-bidirectional, or arena (Eqs. rigid_2D)",
    "design": "square5, square10, bidirectional5 or ring16",
    "inertia": "momentum M (0 = overdamped)",
    "noise": "angular noise D",
    "tau_n": "alignment length tau_n (spacings)",
    "dt": "time step (l0/V0)",
    "duration": "simulated time per system after the transient (l0/V0)",
    "init": "random (paper), aligned (translating) or vortex (rotating)",
    "systems": "independent systems run batched and pooled",
    "n_pinned": "pinned particles of the arena ring (0: the SI's spacing, 200 up to R = 30)",
    "walkers": "walkers per arena (arena scene; statistics pooled per walker)",
}


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``stats`` subcommand: one option per :class:`~cilia_envs.stats.SceneConfig` field."""
    from cilia_envs.stats import SCENES, SceneConfig

    parser = subparsers.add_parser(
        "stats",
        help=HELP,
        description=__doc__,
    )
    for field in fields(SceneConfig):
        flag = "--" + field.name.replace("_", "-")
        kwargs: dict = {"default": field.default, "type": type(field.default)}
        if field.name == "scene":
            kwargs["choices"] = SCENES
        kwargs["help"] = _HELP.get(field.name, field.name.replace("_", " ")) + " [%(default)s]"
        parser.add_argument(flag, dest=field.name, **kwargs)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--progress", action="store_true", help="show a progress bar")
    parser.set_defaults(func=run)


#: How the memory check names the options it suggests changing.
OPTION_NAMES = {"duration": "--duration", "sample_every": "--sample-every", "systems": "--systems"}


def run(args: argparse.Namespace) -> int:
    """Run the scene and print the statistics.

    Raises:
        ValueError: before anything runs, for a ``--dt`` the scene cannot run, or a run whose
            records would take more than half of this machine's physical memory
            (:func:`cilia_envs.stats.check_memory`, naming ``--duration`` and the limit).
    """
    from cilia_envs.stats import SceneConfig, check_memory, scene_statistics

    options = {f.name: getattr(args, f.name) for f in fields(SceneConfig)}
    _check_dt(options)
    check_memory(SceneConfig(**options), names=OPTION_NAMES)
    result = scene_statistics(progress=args.progress, **options)
    if args.json:
        print(json.dumps(result))
        return 0
    for key, value in result.items():
        if key != "config":
            print(f"{key:>24}: {value}")
    return 0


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
