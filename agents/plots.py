"""Figures and tables of ``docs/agents.md`` from the JSON files of :mod:`agents.evaluation`.

Usage (from the repository root)::

    PYTHONPATH=. python agents/plots.py runs/results/*.json --out docs/figures

Results of one setting (same env id and env kwargs) may be spread over several files (baselines
and learned runs scored separately); they are merged. For each setting the script prints the
markdown table and writes

* ``<prefix>_curves.png`` (``--prefix``, default ``agents``): the learning curves (mean
  training-episode return, from each run's ``progress.csv``) with the protocol scores of the
  best open-loop schedule and of the feedback heuristics as horizontal lines;
* ``<prefix>_protocol.png``: Gamma(t), the nudge torque when there is one, and the commanded
  and actual mode sequences (shuttle tasks: the commanded end, the position and the trapped
  intervals) of the first protocol episode of each setting's best learned policy; for the
  translate-or-spin task also that of the best feedback rule, beside it.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from agents.evaluation import format_table
from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.motions import motion_of

#: Prefixes of open-loop baseline names (see :func:`agents.evaluation.baseline_groups`).
OPEN_LOOP = ("constant", "pulse train", "ramp", "random", "quench train")
#: Prefixes of learned policies' result names (see :func:`agents.evaluation.run`).
LEARNED = ("PPO", "SAC")
_MODE_NAMES = {
    Mode.STATIC: "static",
    Mode.TRANSLATION: "translate",
    Mode.ROTATION_CW: "cw",
    Mode.ROTATION_CCW: "ccw",
}


def setting_label(env_id: str, env_kwargs: Mapping[str, Any]) -> str:
    """``"CiliaWalker2D-v0, nudges=True"``."""
    return ", ".join([env_id, *(f"{k}={v}" for k, v in sorted(env_kwargs.items()))])


def merge(paths: Sequence[Path | str]) -> dict[str, dict[str, Any]]:
    """Results of the files grouped by setting label: ``{"results": [...], "runs": [...]}``."""
    out: dict[str, dict[str, Any]] = {}
    for path in paths:
        data = json.loads(Path(path).read_text())
        entry = out.setdefault(
            setting_label(data["env_id"], data["env_kwargs"]), {"results": [], "runs": []}
        )
        entry["results"].extend(data["results"])
        entry["runs"].extend(data.get("runs", []))
    return out


def kind_of(result: Mapping[str, Any]) -> str:
    """``"open-loop"``, ``"feedback"`` or ``"learned"``.

    The result's ``kind``, or (files written before results had one) what its name says.
    """
    if result.get("kind"):
        return str(result["kind"])
    name = result["name"]
    if name.startswith(OPEN_LOOP):
        return "open-loop"
    return "learned" if name.startswith(LEARNED) else "feedback"


def best_of(results: Sequence[Mapping[str, Any]], kind: str) -> Mapping[str, Any] | None:
    """The result of ``kind`` with the largest mean return (None if there is none)."""
    candidates = [r for r in results if kind_of(r) == kind]
    return max(candidates, key=lambda r: r["summary"]["return"]["mean"], default=None)


def best_open_loop(results: Sequence[Mapping[str, Any]]) -> Mapping[str, Any]:
    """The open-loop baseline with the largest mean return."""
    best = best_of(results, "open-loop")
    if best is None:
        raise ValueError("no open-loop result to compare with")
    return best


def read_curve(run: Path | str) -> tuple[np.ndarray, np.ndarray]:
    """``(timesteps, mean training-episode return)`` of a run folder's ``progress.csv``."""
    steps, returns = [], []
    with open(Path(run) / "progress.csv") as f:
        for row in csv.DictReader(f):
            if row.get("rollout/ep_rew_mean"):
                steps.append(float(row["time/total_timesteps"]))
                returns.append(float(row["rollout/ep_rew_mean"]))
    return np.asarray(steps), np.asarray(returns)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_curves(settings: Mapping[str, Mapping[str, Any]], path: Path) -> None:
    """Learning curves per setting with the baselines' protocol returns (see the module doc)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(settings), figsize=(5 * len(settings), 3.6), squeeze=False)
    for ax, (label, entry) in zip(axes[0], settings.items(), strict=True):
        for run in entry["runs"]:
            steps, returns = read_curve(run)
            if not len(steps):  # a behaviour clone: no training episodes
                continue
            timing = json.loads((Path(run) / "timing.json").read_text())
            ax.plot(
                steps,
                returns,
                label=f"{Path(run).parent.name.upper()} (training, "
                f"{timing['wall_s'] / 60:.0f} min)",
            )
        refs = [best_open_loop(entry["results"])]
        refs += [r for r in entry["results"] if kind_of(r) == "feedback"]
        for r, style in zip(refs, ("--", ":", "-."), strict=False):
            s = r["summary"]["return"]
            ax.axhline(s["mean"], ls=style, color="k", lw=1, label=f"{r['name']} (protocol)")
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("env steps")
        ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 0))
        ax.set_ylabel("episode return")
        ax.legend(fontsize=6, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_protocols(traces: Mapping[str, Mapping[str, Any]], path: Path) -> None:
    """Gamma(t) (and the torque action) above the commanded and actual modes, per trace.

    A trace has ``time``, ``gamma``, ``actions``, ``command_name``, ``command`` and ``mode``
    (for ``command_name="commanded_fraction"``, CiliaSwarm-v0's, ``mode`` is the fraction
    spinning and ``band`` the at-level tolerance).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(
        2 * len(traces), 1, figsize=(9, 2.6 * len(traces)), sharex=True, squeeze=False
    )
    for k, (label, trace) in enumerate(traces.items()):
        top, bottom = axes[2 * k, 0], axes[2 * k + 1, 0]
        t = np.asarray(trace["time"])
        top.step(t, trace["gamma"], where="pre", color="tab:red", lw=1)
        top.set_ylabel("Gamma")
        top.set_title(label, fontsize=9)
        actions = np.asarray(trace["actions"])
        if actions.shape[1] == 4:
            twin = top.twinx()
            twin.step(t, actions[:, 3], where="pre", color="tab:blue", lw=0.8, alpha=0.7)
            twin.set_ylabel("torque action", color="tab:blue")
            twin.set_ylim(-1.1, 1.1)
        if trace["command_name"] == "target_end":  # shuttle: where the walker is, and why
            bottom.step(t, trace["command"], where="pre", color="k", lw=2, label="commanded end")
            bottom.plot(t, trace["position"], color="tab:green", lw=1, label="x / (L/2)")
            trapped = np.asarray(trace["mode"]) == Mode.TRAPPED
            bottom.fill_between(
                t,
                -1.1,
                1.1,
                where=trapped,
                step="pre",
                color="tab:orange",
                alpha=0.25,
                lw=0,
                label="trapped at a wall",
            )
            bottom.set_ylim(-1.15, 1.15)
            bottom.set_ylabel("position")
        elif trace["command_name"] == "commanded_motion":  # translate (0) or spin (1)
            motion = motion_band(np.asarray(trace["mode"]))
            met = motion == np.asarray(trace["command"])
            bottom.fill_between(
                t,
                -0.15,
                1.15,
                where=met,
                step="pre",
                color="tab:green",
                alpha=0.15,
                lw=0,
                label="commanded motion met",
            )
            bottom.step(t, trace["command"], where="pre", color="k", lw=2, label="commanded")
            bottom.step(t, motion, where="pre", color="tab:green", lw=1, label="motion")
            bottom.set_yticks([0.0, 0.5, 1.0], ["translate", "neither", "spin"])
        elif trace["command_name"] == "commanded_fraction":  # CiliaSwarm-v0: fraction spinning
            command, band = np.asarray(trace["command"]), float(trace["band"])
            bottom.fill_between(
                t,
                command - band,
                command + band,
                step="pre",
                color="tab:green",
                alpha=0.15,
                lw=0,
                label="band around the command",
            )
            bottom.step(t, command, where="pre", color="k", lw=2, label="commanded fraction")
            bottom.step(t, trace["mode"], where="pre", color="tab:green", lw=1, label="spinning")
            bottom.set_ylim(-0.05, 1.05)
            bottom.set_ylabel("fraction spinning")
        else:
            bottom.step(t, trace["command"], where="pre", color="k", lw=2, label="commanded")
            bottom.step(t, trace["mode"], where="pre", color="tab:green", lw=1, label="mode")
            bottom.set_yticks(list(_MODE_NAMES), list(_MODE_NAMES.values()))
        bottom.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_walker_protocols(traces: Mapping[tuple[str, str], Mapping[str, Any]], path: Path) -> None:
    """swarm_v0's per-walker protocols: each walker's nudges above the fraction in the mode.

    ``traces`` maps ``(policy name, commanded mode)`` to a trace of
    :func:`agents.train_swarm.trace_episode`. One column per commanded mode, two rows per
    policy: each walker's torque action (solid) and force-action magnitude (dotted), then the
    fraction of walkers in the commanded mode, with the episode's time average in the title.
    """
    plt = _pyplot()
    names = list(dict.fromkeys(name for name, _ in traces))
    modes = list(dict.fromkeys(mode for _, mode in traces))
    fig, axes = plt.subplots(
        2 * len(names),
        len(modes),
        figsize=(5 * len(modes), 2.4 * len(names)),
        sharex=True,
        squeeze=False,
    )
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for (name, mode), trace in traces.items():
        row, col = 2 * names.index(name), modes.index(mode)
        top, bottom = axes[row, col], axes[row + 1, col]
        t, actions = np.asarray(trace["time"]), np.asarray(trace["actions"])
        for w in range(actions.shape[1]):
            colour = colours[w % len(colours)]
            top.step(t, actions[:, w, 3], where="pre", color=colour, lw=0.8)
            force = np.hypot(actions[:, w, 1], actions[:, w, 2])
            top.step(t, force, where="pre", color=colour, lw=0.8, ls=":")
        top.set_ylim(-1.1, 1.5)
        top.set_ylabel("torque, |force|")
        score = float(trace["commanded_fraction"])
        top.set_title(f"{name}: {mode} commanded (fraction {score:.2f})", fontsize=9)
        fraction = np.asarray(trace["in_target"]).mean(axis=1)
        bottom.step(t, fraction, where="pre", color="tab:green", lw=1)
        bottom.set_ylim(-0.05, 1.05)
        bottom.set_ylabel(f"fraction {mode}", fontsize=8)
    for col in range(len(modes)):
        axes[-1, col].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def motion_band(modes: np.ndarray) -> np.ndarray:
    """0 while translating, 1 while rotating (either sense), 0.5 otherwise (for the plot)."""
    motion = motion_of(modes)
    return np.where(motion < 0, 0.5, motion.astype(np.float64))


#: Traces :func:`plot_protocols` can draw: the mode tasks, and shuttles with positions.
PLOTTED_COMMANDS = ("commanded_mode", "commanded_motion", "target_end")


def plot(
    settings: Mapping[str, Mapping[str, Any]], out_dir: Path, prefix: str = "agents"
) -> list[Path]:
    """Write ``<prefix>_curves.png`` and ``<prefix>_protocol.png``; return the paths written.

    A setting's protocol panel shows the trace of its learned policy with the best mean return
    (a shuttle's only if the trace has positions: results written before they were recorded
    have none).
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    curves, protocol = out_dir / f"{prefix}_curves.png", out_dir / f"{prefix}_protocol.png"
    with_runs = {k: v for k, v in settings.items() if v["runs"]}
    written = [curves] if with_runs else []
    if with_runs:
        plot_curves(with_runs, curves)
    traces = {}
    for label, entry in settings.items():
        best = best_of(entry["results"], "learned")
        trace = best["trace"] if best is not None else {}
        mode_task = trace.get("command_name") in ("commanded_mode", "commanded_motion")
        if (
            best is not None
            and trace.get("command_name") in PLOTTED_COMMANDS
            and (mode_task or trace.get("position"))
        ):
            traces[f"{label}: {best['name']}"] = trace
            feedback = best_of(entry["results"], "feedback")
            if trace["command_name"] == "commanded_motion" and feedback is not None:
                traces[f"{label}: {feedback['name']}"] = feedback["trace"]
    if traces:
        plot_protocols(traces, protocol)
        written.append(protocol)
    return written


def main(argv: Sequence[str] | None = None) -> None:
    """Print the tables and write the figures."""
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("results", nargs="+", type=Path, help="JSON files of agents/evaluate.py")
    p.add_argument("--out", type=Path, default=Path("docs/figures"))
    p.add_argument("--prefix", default="agents", help="figure file names' prefix [agents]")
    args = p.parse_args(argv)
    settings = merge(args.results)
    for label, entry in settings.items():
        print(f"\n{label}\n\n{format_table(entry['results'])}")
    for path in plot(settings, args.out, args.prefix):
        print(path)


if __name__ == "__main__":
    main()
