"""The work–precision study: every scheme of a scene at a ladder of steps, bias against cost.

For each scheme (:attr:`Scene.schemes`) and each step of the ladder, :func:`run_study` runs the
scene's ``systems`` independent groups with the same seed, and reports per observable

* ``value``: the pooled value; ``stat_error``: the standard error over the groups
  (:func:`~cilia_envs.accuracy.estimates.standard_error`);
* ``bias`` and ``bias_error``: against the scheme's reference
  (:func:`~cilia_envs.accuracy.estimates.reference`: Richardson on the two finest steps when
  the order fitted from the three finest is within ``tolerance`` of the scheme's weak order and
  both differences are resolved, else the finest step; the JSON says which and why).

The steps share the seed, so they share the initial states (the cilium's bows); their noise
paths differ (a step draws its own increments). The bias error treats the steps as independent,
which overstates it where the initial states correlate the steps.

A categorical observable (the cilium's ``regime``) is compared group by group with the finest
step: ``value`` is the fraction of groups whose label matches it (``stat_error`` the binomial
``sqrt(f (1 - f) / n)``), the reference is 1 by definition, ``bias = value - 1``, and ``label``
is the most common label at that step.

A step at which the scene diverges is kept with ``diverged: true`` and its message; its
observables are None. Wall times are the integration's only (compilation excluded).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cilia_envs.accuracy.checkpoint import RunRequest, checkpointed_run
from cilia_envs.accuracy.estimates import (
    ORDER_TOLERANCE,
    RESOLVED_SIGMAS,
    biases,
    reference,
    standard_error,
)
from cilia_envs.accuracy.scenes import Run, Scene, get_scene
from cilia_envs.run_info import provenance


@dataclass(frozen=True)
class StudySize:
    """How big a study is.

    Attributes:
        dts: the ladder, coarse to fine, at least two steps (scene units: ``l0 / V0``, or s
            for the cilium).
        systems: independent groups per step (>= 2, for a standard error).
        duration: simulated time per group after the transient.
    """

    dts: tuple[float, ...]
    systems: int
    duration: float

    def __post_init__(self) -> None:
        if not self.dts or any(not (math.isfinite(d) and d > 0) for d in self.dts):
            raise ValueError(f"dts must be finite steps > 0, got {self.dts!r}")
        if any(b >= a for a, b in zip(self.dts, self.dts[1:], strict=False)):
            raise ValueError(f"dts must decrease strictly (coarse to fine), got {self.dts!r}")
        if len(self.dts) < 2:  # one step would be its own reference: a bias of 0, always
            raise ValueError(
                "dts must hold at least two steps, coarse to fine (the bias of each is measured "
                f"against the finest), got {self.dts!r}"
            )
        if not isinstance(self.systems, int) or self.systems < 2:
            raise ValueError(f"systems must be an integer >= 2, got {self.systems!r}")
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration must be finite and > 0, got {self.duration!r}")


#: The study sizes per scene: ``"full"`` (minutes on one core) and ``"smoke"`` (seconds).
SIZES: dict[str, dict[str, StudySize]] = {
    "track": {
        "full": StudySize((0.04, 0.02, 0.01, 0.005), 16, 2000.0),
        "smoke": StudySize((0.02, 0.01, 0.005), 2, 20.0),
    },
    "track-bidirectional": {
        "full": StudySize((0.04, 0.02, 0.01, 0.005), 16, 2000.0),
        "smoke": StudySize((0.02, 0.01, 0.005), 2, 20.0),
    },
    "arena": {
        "full": StudySize((0.02, 0.01, 0.005, 0.0025), 16, 1500.0),
        "smoke": StudySize((0.02, 0.01, 0.005), 2, 20.0),
    },
    "swarm": {
        "full": StudySize((0.01, 0.005, 0.0025), 8, 2000.0),
        "smoke": StudySize((0.01, 0.005, 0.0025), 2, 10.0),
    },
    "cilium": {
        "full": StudySize((5e-5, 2.5e-5, 1.25e-5, 6.25e-6), 6, 20.0),
        "smoke": StudySize((5e-5, 2.5e-5, 1.25e-5), 2, 0.6),
    },
}


def _label_agreement(labels: list[str], finest: list[str]) -> tuple[float, float]:
    match = np.array([a == b for a, b in zip(labels, finest, strict=True)], dtype=float)
    f = float(match.mean())
    return f, math.sqrt(f * (1.0 - f) / match.size)


def _numeric(
    scene: Scene, runs: list[Run], dts: Sequence[float], order: float, tol: float, sigmas: float
) -> tuple[dict, dict]:
    refs: dict = {}
    per_step: dict = {name: [] for name in scene.observables}
    for name in scene.observables:
        values = [None if r.diverged else r.pooled[name] for r in runs]
        errors = [None if r.diverged else standard_error(r.groups[name]) for r in runs]
        ref = reference(dts, values, errors, order, tol, sigmas)
        refs[name] = ref.as_dict()
        for v, e, (b, be) in zip(values, errors, biases(values, errors, ref), strict=True):
            per_step[name].append({"value": v, "stat_error": e, "bias": b, "bias_error": be})
    return refs, per_step


def _categorical(scene: Scene, runs: list[Run]) -> tuple[dict, dict]:
    refs: dict = {}
    per_step: dict = {name: [] for name in scene.categorical}
    for name in scene.categorical:
        finest = None if runs[-1].diverged else runs[-1].labels[name]
        label = None if finest is None else Counter(finest).most_common(1)[0][0]
        refs[name] = {
            "value": None if finest is None else 1.0,
            "error": 0.0,
            "label": label,
            "method": "finest",
            "note": "fraction of systems with the finest step's label",
        }
        for r in runs:
            if r.diverged or finest is None:
                per_step[name].append(
                    {
                        "value": None,
                        "stat_error": None,
                        "bias": None,
                        "bias_error": None,
                        "label": None,
                    }
                )
                continue
            f, e = _label_agreement(r.labels[name], finest)
            common = Counter(r.labels[name]).most_common(1)[0][0]
            per_step[name].append(
                {"value": f, "stat_error": e, "bias": f - 1.0, "bias_error": e, "label": common}
            )
    return refs, per_step


def run_study(
    scene: str | Scene,
    size: StudySize | str = "full",
    *,
    schemes: Sequence[str] | None = None,
    seed: int = 0,
    tolerance: float = ORDER_TOLERANCE,
    sigmas: float = RESOLVED_SIGMAS,
    progress: bool = False,
    checkpoint: str | Path | None = None,
) -> dict:
    """Run the study of ``scene`` and return it as a JSON-able dict.

    Args:
        scene: a name of :data:`~cilia_envs.accuracy.scenes.SCENES` or a :class:`Scene`.
        size: a :class:`StudySize` or ``"full"`` / ``"smoke"`` (:data:`SIZES`, named scenes).
        schemes: the schemes to run (default: all of the scene's).
        seed: the seed of every step.
        tolerance: largest ``|p_fit - p|`` that still extrapolates
            (:func:`~cilia_envs.accuracy.estimates.reference`).
        sigmas: standard errors each step difference must exceed to extrapolate.
        progress: print one line per run to stderr.
        checkpoint: a directory that keeps every finished run
            (:mod:`~cilia_envs.accuracy.checkpoint`): a study started again with it loads
            those runs instead of running them again.

    Returns:
        ``{"scene", "parameters", "size", "seed", "order_tolerance", "resolved_sigmas",
        "schemes": [{"scheme", "expected_order", "reference": {observable: {...}},
        "steps": [{"dt", "wall_seconds", "diverged", "message",
        "observables": {observable: {"value", "stat_error", "bias", "bias_error"}}}]}],
        "cilia_envs_version", "git_commit", "config_fingerprint"}``: the last three are
        ``cilia_envs.run_info.provenance`` of the study's configuration, the keys before
        ``schemes`` with the schemes run (``{"scene", "parameters", "size", "seed",
        "order_tolerance", "resolved_sigmas", "schemes": [names]}``).
    """
    import sys

    if isinstance(scene, str):
        scene = get_scene(scene)
    if isinstance(size, str):
        if scene.name not in SIZES or size not in SIZES[scene.name]:
            raise ValueError(f"size must be 'full', 'smoke' or a StudySize, got {size!r}")
        size = SIZES[scene.name][size]
    chosen = list(scene.schemes) if schemes is None else list(schemes)
    unknown = [s for s in chosen if s not in scene.schemes]
    if unknown or not chosen:
        raise ValueError(f"schemes must be among {sorted(scene.schemes)}, got {chosen!r}")
    out_schemes = []
    for name in chosen:
        runs = []
        for dt in size.dts:
            request = RunRequest(scene, name, dt, size.systems, size.duration, seed)
            run, loaded = checkpointed_run(request, checkpoint)
            runs.append(run)
            if progress:
                done = "loaded" if loaded else "ran"
                print(
                    f"{scene.name} {name} dt={dt:g}: {run.wall_seconds:.2f} s ({done})",
                    file=sys.stderr,
                )
        order = scene.schemes[name]
        refs, per_step = _numeric(scene, runs, size.dts, order, tolerance, sigmas)
        cat_refs, cat_steps = _categorical(scene, runs)
        refs.update(cat_refs)
        per_step.update(cat_steps)
        steps = [
            {
                "dt": dt,
                "wall_seconds": None if math.isnan(r.wall_seconds) else r.wall_seconds,
                "diverged": r.diverged,
                "message": r.message,
                "observables": {k: v[i] for k, v in per_step.items()},
            }
            for i, (dt, r) in enumerate(zip(size.dts, runs, strict=True))
        ]
        out_schemes.append(
            {"scheme": name, "expected_order": order, "reference": refs, "steps": steps}
        )
    config = {
        "scene": scene.name,
        "parameters": scene.parameters(),
        "size": {"dts": list(size.dts), "systems": size.systems, "duration": size.duration},
        "seed": seed,
        "order_tolerance": tolerance,
        "resolved_sigmas": sigmas,
    }
    return {
        **config,
        "schemes": out_schemes,
        **provenance({**config, "schemes": chosen}),
    }


def _fmt(x: float | None, digits: int = 4) -> str:
    return "-" if x is None else f"{x:.{digits}g}"


def _resolved(o: dict) -> bool:
    """The bias exceeds :data:`RESOLVED_SIGMAS` of its error (marked ``*`` in the table)."""
    b, e = o["bias"], o["bias_error"]
    return b is not None and e is not None and abs(b) > RESOLVED_SIGMAS * e


def format_study(result: dict) -> str:
    """The study as text: per scheme its references, then one row per step and observable.

    A ``*`` after a bias marks it resolved: larger than :data:`RESOLVED_SIGMAS` of its error.
    """
    lines = [
        f"scene {result['scene']}  {result['parameters']}",
        f"systems {result['size']['systems']} x duration {result['size']['duration']:g}, "
        f"seed {result['seed']}",
    ]
    for s in result["schemes"]:
        lines.append(f"\n== {s['scheme']} (expected weak order {s['expected_order']:g})")
        for name, ref in s["reference"].items():
            order = ref.get("fitted_order")
            fitted = "" if order is None else f", fitted order {order:.2f}"
            shown = ref.get("label") or _fmt(ref["value"])
            lines.append(
                f"  reference {name}: {shown} +- {_fmt(ref['error'], 2)} "
                f"[{ref['method']}{fitted}: {ref['note']}]"
            )
        lines.append(
            f"  {'dt':>9} {'wall s':>8}  {'observable':<22}{'value':>11} "
            f"{'stat err':>10} {'bias':>11} {'bias err':>10}"
        )
        for step in s["steps"]:
            head = f"  {step['dt']:>9.3g} {_fmt(step['wall_seconds'], 3):>8}"
            if step["diverged"]:
                lines.append(f"{head}  diverged: {step['message']}")
                continue
            for i, (name, o) in enumerate(step["observables"].items()):
                value = _fmt(o["value"]) + (f" ({o['label']})" if o.get("label") else "")
                mark = " *" if _resolved(o) else ""
                lines.append(
                    f"{head if i == 0 else ' ' * len(head)}  {name:<22}{value:>11} "
                    f"{_fmt(o['stat_error'], 2):>10} {_fmt(o['bias'], 3):>11} "
                    f"{_fmt(o['bias_error'], 2):>10}{mark}"
                )
    return "\n".join(lines)


def _pm(value: float | None, error: float | None, digits: int = 4) -> str:
    return _fmt(value, digits) + ("" if error is None else f" ± {_fmt(error, 2)}")


def markdown_study(result: dict) -> str:
    """The study as Markdown tables: one per scheme, a row per step, a column per observable.

    Each cell is ``value ± stat_error`` over ``bias ± bias_error`` (bold when resolved); below
    the table, how each reference was made.
    """
    parts = []
    for s in result["schemes"]:
        names = list(s["reference"])
        head = "| dt | wall s | " + " | ".join(names) + " |"
        rows = [
            f"**{s['scheme']}** (expected weak order {s['expected_order']:g})",
            "",
            head,
            "|" + "---|" * (len(names) + 2),
        ]
        for step in s["steps"]:
            cells = []
            for name in names:
                o = step["observables"][name]
                if step["diverged"]:
                    cells.append("diverged")
                    continue
                label = f" ({o['label']})" if o.get("label") else ""
                bias = _pm(o["bias"], o["bias_error"], 2)
                bias = f"**{bias}**" if _resolved(o) else bias
                cells.append(f"{_pm(o['value'], o['stat_error'])}{label}<br>{bias}")
            rows.append(
                f"| {step['dt']:g} | {_fmt(step['wall_seconds'], 3)} | " + " | ".join(cells) + " |"
            )
        rows.append("")
        for name in names:
            ref = s["reference"][name]
            order = ref.get("fitted_order")
            fitted = "" if order is None else f", fitted order {order:.2f}"
            rows.append(
                f"- {name}: reference {ref.get('label') or _pm(ref['value'], ref['error'])}"
                f" ({ref['method']}{fitted}: {ref['note']})"
            )
        parts.append("\n".join(rows))
    return "\n\n".join(parts)


def plot_study(result: dict, path: str | Path) -> Path:
    """Draw the bias against wall seconds, one panel per observable and one line per scheme.

    The signed bias with ``bias_error`` as error bars, and the statistical error of each step
    as open squares at ``+stat_error`` (the bias is resolved where the bar clears zero).
    Wall time on a log axis. Writes ``path`` (PNG) and returns it.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    names = list(result["schemes"][0]["steps"][0]["observables"])
    cols = min(4, len(names))
    rows = math.ceil(len(names) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 2.9 * rows), squeeze=False)
    for ax, name in zip(axes.ravel(), names, strict=False):
        for k, s in enumerate(result["schemes"]):
            pts = [
                (st["wall_seconds"], st["observables"][name])
                for st in s["steps"]
                if not st["diverged"] and st["observables"][name]["bias"] is not None
            ]
            if not pts:
                continue
            wall = np.array([w for w, _ in pts])
            bias = np.array([o["bias"] for _, o in pts])
            err = np.array([o["bias_error"] or 0.0 for _, o in pts])
            stat = np.array([o["stat_error"] or np.nan for _, o in pts])
            colour = f"C{k}"
            ax.errorbar(
                wall,
                bias,
                yerr=err,
                marker="o",
                color=colour,
                capsize=2,
                label=f"{s['scheme']}: bias",
            )
            ax.plot(
                wall,
                stat,
                ls="none",
                marker="s",
                mfc="none",
                color=colour,
                label=f"{s['scheme']}: stat. error",
            )
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("wall s")
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(names) :]:
        ax.axis("off")
    axes[0, 0].legend(fontsize=6)
    fig.suptitle(f"work-precision: {result['scene']}", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
