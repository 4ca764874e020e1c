"""Try scripted bad inputs on every user path and count how each one ends.

Usage (from the repository root)::

    PYTHONPATH=. python experiments/bad_inputs.py [--only cli|agents|api] [--markdown]
        [--json FILE]

Each case is one wrong thing a user may type: a command line of ``cilia-envs`` or of an
``agents/`` script (run as a real subprocess, 60 s at most), or a call of the Python API (run in
this process). A case ends in one of:

* ``one line``: the command exits with status 2 (130 for Ctrl-C) and its stderr is one line
  without a traceback (argparse's usage lines above it allowed); for the API, a
  ``ValueError``/``TypeError`` (or a :mod:`cilia_envs.errors` exception) whose message names
  the offending input;
* ``traceback``: a command prints a Python traceback, or an API call fails with another
  exception type or a message that does not name the input;
* ``accepted``: the bad input is silently taken (exit 0, or no exception).

One API case expects a warning, not an error: ``swarm_v0``'s ``reset`` ignores an unknown key
of ``options`` with a ``UserWarning`` that names it (the Gymnasium envs raise), because
PettingZoo's API tests (``pettingzoo.test.parallel_api_test``, ``api_test``) call
``reset(seed=0, options={"options": 1})`` and require the reset to happen. The case records the
warnings of its call and counts a ``UserWarning`` naming the key as ``one line``.

The table this prints is the one in ``docs/benchmarks.md`` ("Bad inputs"); the goal is 0
tracebacks and 0 accepted.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time
import warnings
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUTCOMES: tuple[str, ...] = ("one line", "traceback", "accepted")


class ExpectedWarning(ValueError):
    """A case's expected warning, raised so that it counts as ``one line`` (module docstring)."""


@dataclass(frozen=True)
class Case:
    """One bad input: a command line (``argv``) or an API call (``call``).

    ``names`` is a word the error must contain (the input's name) for an API case to count as
    ``one line``; a command only needs exit status 2 and no traceback.
    """

    group: str
    label: str
    argv: tuple[str, ...] = ()
    call: Callable[[], object] | None = None
    names: str = ""


def _run_command(case: Case, scratch: Path) -> tuple[str, str]:
    """Run a command case; return its outcome and its error line (``{tmp}`` for ``scratch``)."""
    outcome, message = _classify_command(case, scratch)
    return outcome, message.replace(str(scratch), "{tmp}")


def _classify_command(case: Case, scratch: Path) -> tuple[str, str]:
    """Run a command case in ``scratch``; return its outcome and the line that says why."""
    argv = [arg.replace("{tmp}", str(scratch)) for arg in case.argv]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    try:
        done = subprocess.run(
            [sys.executable, *argv],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
        )
    except subprocess.TimeoutExpired:
        return "accepted", "(still running after 60 s)"
    text = done.stdout + done.stderr
    first = next((line for line in done.stderr.splitlines() if line.strip()), "")
    if "Traceback (most recent call last)" in text:
        return "traceback", done.stderr.strip().splitlines()[-1][:160]
    if done.returncode == 0:
        return "accepted", "(exit 0)"
    error = next((line for line in done.stderr.splitlines() if "error:" in line), first)
    if done.returncode in (2, 130) and len(done.stderr.strip().splitlines()) <= 12:
        return "one line", error[:160]  # argparse prints its usage above the line
    return "traceback", f"(exit {done.returncode}) {first[:140]}"


def _run_call(case: Case) -> tuple[str, str]:
    """Run an API case; return its outcome and the exception's message."""
    from cilia_envs import errors

    known = (ValueError, TypeError, errors.SimulationDiverged, errors.DependencyNotInstalled)
    try:
        assert case.call is not None
        case.call()
    except known as exc:
        message = f"{type(exc).__name__}: {exc}".splitlines()[0][:160]
        named = case.names.lower() in str(exc).lower()
        return ("one line" if named else "traceback"), message
    except Exception as exc:  # the point is to see what escapes
        return "traceback", f"{type(exc).__name__}: {exc}".splitlines()[0][:160]
    return "accepted", "(no error)"


def _cli(label: str, *argv: str) -> Case:
    return Case("cli", label, argv=("-m", "cilia_envs", *argv))


def _agents(label: str, command: str) -> Case:
    """``command`` is ``SCRIPT ARGS...`` of ``agents/`` (split like a shell)."""
    script, *argv = shlex.split(command)
    return Case("agents", label, argv=(f"agents/{script}", *argv))


def command_cases() -> list[Case]:
    """Bad command lines of ``cilia-envs`` and of the ``agents/`` scripts."""
    fig4 = "fig4_isotropic"  # a figure that exists, so that the option is what is refused
    cli = [
        _cli("no subcommand"),
        _cli("unknown subcommand", "simulate"),
        _cli("stats: unknown scene", "stats", "--scene", "cube"),
        _cli("stats: negative duration", "stats", "--duration", "-5"),
        _cli("stats: zero duration", "stats", "--duration", "0"),
        _cli("stats: NaN duration", "stats", "--duration", "nan"),
        _cli("stats: duration 1e12 (memory)", "stats", "--duration", "1e12"),
        _cli("stats: negative noise", "stats", "--noise", "-1"),
        _cli("stats: infinite noise", "stats", "--noise", "inf"),
        _cli("stats: negative inertia", "stats", "--inertia", "-1"),
        _cli("stats: negative tau_n", "stats", "--tau-n", "-0.5"),
        _cli("stats: negative dt", "stats", "--dt", "-0.01"),
        _cli("stats: dt larger than the run", "stats", "--dt", "1e6", "--duration", "10"),
        _cli("stats: unknown scheme", "stats", "--scheme", "rk4"),
        _cli("stats: negative transient", "stats", "--transient", "-5"),
        _cli("stats: zero systems", "stats", "--systems", "0"),
        _cli("stats: non-integer systems", "stats", "--systems", "two"),
        _cli("stats: unknown design", "stats", "--design", "triangle"),
        _cli("stats: unknown init", "stats", "--init", "sideways"),
        _cli("stats: negative track length", "stats", "--track-length", "-10"),
        _cli("stats: zero arena radius", "stats", "--scene", "arena", "--arena-radius", "0"),
        _cli("stats: negative wall force", "stats", "--wall-force", "-1"),
        _cli("stats: unknown wca form", "stats", "--wca-form", "soft"),
        _cli("stats: zero sample_every", "stats", "--sample-every", "0"),
        _cli("stats: negative min dwell", "stats", "--min-dwell", "-1"),
        _cli("stats: negative walkers", "stats", "--walkers", "-2"),
        _cli("stats: negative seed", "stats", "--seed", "-1"),
        _cli("demo: negative duration", "demo", "--duration", "-1"),
        _cli("demo: zero systems", "demo", "--systems", "0"),
        _cli("demo: negative noise", "demo", "--noise", "-0.3"),
        _cli("demo: --out is a file", "demo", "--out", "pyproject.toml"),
        _cli("demo: --out under a file", "demo", "--out", "pyproject.toml/x"),
        _cli("demo: --out not writable", "demo", "--out", "/proc/cilia"),
        _cli("sweep: missing config", "sweep", "{tmp}/missing.yaml"),
        _cli("sweep: config not YAML", "sweep", "README.md"),
        _cli("sweep: config is a folder", "sweep", "docs"),
        _cli("sweep: --out is a file", "sweep", "docs/sweeps/example.yaml", "--out", "README.md"),
        _cli("sweep: zero workers", "sweep", "docs/sweeps/example.yaml", "--workers", "0"),
        _cli("figure: unknown name", "figure", "fig99"),
        _cli("figure: no name", "figure"),
        _cli("figure: --from-json missing", "figure", fig4, "--from-json", "{tmp}/no.json"),
        _cli("figure: --from-json not JSON", "figure", fig4, "--from-json", "README.md"),
        _cli("figure: --out is a file", "figure", fig4, "--smoke", "--out", "README.md"),
        _cli("figure: --experiments missing", "figure", fig4, "--experiments", "{tmp}/e"),
        _cli("cilium: negative Gamma", "cilium", "--gamma", "-1"),
        _cli("cilium: NaN Gamma", "cilium", "--gamma", "nan"),
        _cli("cilium: zero duration", "cilium", "--duration", "0"),
        _cli("cilium: negative dt", "cilium", "--dt=-1e-4"),  # argparse: -1e-4 is no number
        _cli("cilium: unknown method", "cilium", "--method", "euler"),
        _cli("cilium: unknown field", "cilium", "--set", "colour=3"),
        _cli("cilium: --set without =", "cilium", "--set", "length"),
        _cli("cilium: --set not a number", "cilium", "--set", "length=long"),
        _cli("compression: negative scale", "compression", "--scale", "-2"),
        _cli("compression: compression > 1", "compression", "--compression", "2"),
        _cli("compression: one point", "compression", "--points", "1"),
        _cli("accuracy: unknown scene", "accuracy", "box"),
        _cli("accuracy: negative dt", "accuracy", "track", "--dts", "-0.01", "0.01"),
        _cli("accuracy: one dt", "accuracy", "track", "--dts", "0.01"),
        _cli("accuracy: unknown scheme", "accuracy", "track", "--schemes", "rk4"),
        _cli("accuracy: one system", "accuracy", "track", "--systems", "1"),
        _cli("accuracy: --out is a file", "accuracy", "track", "--smoke", "--out", "README.md"),
        _cli("accuracy: --checkpoint a file", "accuracy", "track", "--checkpoint", "README.md"),
    ]
    w1 = "--algo ppo --env CiliaWalker1D-v0"
    run2d = "agents/models/CiliaWalker2D-v0/ppo_levels_seed0"
    agents = [
        _agents("train: unknown env", "train.py --algo ppo --env NoSuchEnv-v0"),
        _agents("train: unknown algo", "train.py --algo dqn2 --env CiliaWalker1D-v0"),
        _agents("train: -n -5", f"train.py {w1} -n -5"),
        _agents("train: --threads 0", f"train.py {w1} --threads 0"),
        _agents("train: missing --conf-file", f"train.py {w1} --conf-file {{tmp}}/no.yml"),
        _agents("train: env not in --conf-file", f"train.py {w1} --conf-file mkdocs.yml"),
        _agents("train: -f is a file", f"train.py {w1} -n 64 -f README.md"),
        _agents("train: -f not writable", f"train.py {w1} -n 64 -f /proc/cilia"),
        _agents("train: unknown env kwarg", f"train.py {w1} -n 64 --env-kwargs colour:3"),
        _agents("train: bad env kwarg value", f"train.py {w1} -n 64 --env-kwargs gamma_max:-1"),
        _agents("train: env kwarg without value", f"train.py {w1} -n 64 --env-kwargs gamma_max"),
        _agents("train: --resume missing folder", "train.py --resume {tmp}/no-run"),
        _agents("evaluate: unknown env", "evaluate.py --env NoSuchEnv-v0"),
        _agents(
            "evaluate: missing run folder", "evaluate.py --env CiliaWalker1D-v0 --runs {tmp}/x"
        ),
        _agents(
            "evaluate: run of another env", f"evaluate.py --env CiliaWalker1D-v0 --runs {run2d}"
        ),
        _agents("evaluate: zero episodes", "evaluate.py --env CiliaWalker1D-v0 --episodes 0"),
        _agents("evaluate: --out is a folder", "evaluate.py --env CiliaWalker1D-v0 --out docs"),
        _agents("train_swarm: missing model", "train_swarm.py evaluate --model {tmp}/none.zip"),
        _agents(
            "train_swarm: model of another env",
            f"train_swarm.py evaluate --model {run2d}/model.zip",
        ),
        _agents("train_swarm: -n -1", "train_swarm.py train -n -1"),
        _agents("zoo_folder: missing run", "zoo_folder.py {tmp}/no-run --out {tmp}/z"),
        _agents("rllib_train: unknown env", "rllib_train.py --env NoSuchEnv-v0"),
    ]
    return cli + agents


def _api(label: str, names: str, call: Callable[[], object]) -> Case:
    return Case("api", label, call=call, names=names)


def api_cases() -> list[Case]:
    """Bad arguments of the Python API (envs, vector envs, the swarm, the statistics)."""
    import gymnasium as gym
    import numpy as np

    import cilia_envs  # noqa: F401 (registers the ids)
    from cilia_envs.swarm_v0 import parallel_env

    def make(env_id: str, **kwargs: object) -> Callable[[], object]:
        return lambda: gym.make(env_id, **kwargs).reset(seed=0)

    def step(env_id: str, action: object, **kwargs: object) -> Callable[[], object]:
        def go() -> object:
            env = gym.make(env_id, **kwargs)
            env.reset(seed=0)
            return env.step(action)

        return go

    def vec(num_envs: object, **kwargs: object) -> Callable[[], object]:
        return lambda: gym.make_vec(
            "CiliaWalker2D-v0", num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs
        ).reset(seed=0)

    def reset_options(env_id: str, options: dict) -> Callable[[], object]:
        return lambda: gym.make(env_id).reset(seed=0, options=options)

    def swarm(**kwargs: object) -> Callable[[], object]:
        return lambda: parallel_env(**kwargs).reset(seed=0)

    def swarm_reset_warns(options: dict) -> Callable[[], object]:
        """swarm_v0's reset warns of an unknown option instead of raising (module docstring)."""

        def go() -> object:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                result = parallel_env().reset(seed=0, options=options)
            warned = [w for w in caught if issubclass(w.category, UserWarning)]
            naming = [w for w in warned if any(str(key) in str(w.message) for key in options)]
            for warning in naming or warned:  # the one naming the key, else any other
                raise ExpectedWarning(f"UserWarning: {warning.message}")
            return result

        return go

    w2, w1, cil = "CiliaWalker2D-v0", "CiliaWalker1D-v0", "CiliaSingleCilium-v0"
    plate = "CiliaSwarm-v0"
    cases = [
        _api("2D: gamma_max < 0", "gamma_max", make(w2, gamma_max=-1.0)),
        _api("2D: gamma_max NaN", "gamma_max", make(w2, gamma_max=float("nan"))),
        _api("2D: unknown task", "task", make(w2, task="fly")),
        _api("2D: unknown kwarg", "colour", make(w2, colour=3)),
        _api("2D: control_dt < 0", "control_dt", make(w2, control_dt=-0.01)),
        _api("2D: control_dt not a multiple", "physics_dt", make(w2, physics_dt=0.03)),
        _api("2D: unknown scheme", "scheme", make(w2, scheme="rk4")),
        _api("2D: unknown design", "design", make(w2, design="triangle")),
        _api("2D: unknown init", "init", make(w2, init="sideways")),
        _api("2D: arena radius 0", "arena_radius_cm", make(w2, arena_radius_cm=0.0)),
        _api("2D: gamma_cost < 0", "gamma_cost", make(w2, gamma_cost=-1.0)),
        _api("2D: trail_length < 0", "trail_length", make(w2, trail_length=-1)),
        _api("2D: levels with nudges", "nudges", make(w2, nudges=True, gamma_levels=(0, 3))),
        _api("2D: gamma_levels empty", "gamma_levels", make(w2, gamma_levels=())),
        _api("2D: gamma_levels above gamma_max", "gamma_levels", make(w2, gamma_levels=(0, 99))),
        _api("2D: gamma_levels negative", "gamma_levels", make(w2, gamma_levels=(-1, 2))),
        _api("2D: decision_steps 0", "decision_steps", make(w2, decision_steps=0)),
        _api("2D: decision_steps 1.5", "decision_steps", make(w2, decision_steps=1.5)),
        _api("2D: decision_reward unknown", "decision_reward", make(w2, decision_reward="max")),
        _api("2D: action NaN", "action", step(w2, np.array([np.nan], dtype=np.float32))),
        _api("2D: action wrong shape", "action", step(w2, np.zeros(3, dtype=np.float32))),
        _api("2D: level index out of range", "action", step(w2, 9, gamma_levels=(0, 3))),
        _api("2D: unknown reset option", "colour", reset_options(w2, {"colour": 1})),
        _api("2D: unknown render_mode", "render_mode", make(w2, render_mode="ascii")),
        _api("1D: gamma_max < 0", "gamma_max", make(w1, gamma_max=-1.0)),
        _api("1D: track length < 0", "track_length_cm", make(w1, track_length_cm=-5.0)),
        _api("1D: unknown task", "task", make(w1, task="fly")),
        _api("1D: action NaN", "action", step(w1, np.array([np.nan], dtype=np.float32))),
        _api("1D: unknown reset option", "colour", reset_options(w1, {"colour": 1})),
        _api("cilium: gamma_max < 0", "gamma_max", make(cil, gamma_max=-1.0)),
        _api("cilium: unknown task", "task", make(cil, task="fly")),
        _api("cilium: action NaN", "action", step(cil, np.array([np.nan], dtype=np.float32))),
        _api("plate: unknown reward", "reward", make(plate, reward="speed")),
        _api("plate: walkers 0", "n_walkers", make(plate, n_walkers=0)),
        _api("vector: num_envs 0", "num_envs", vec(0)),
        _api("vector: num_envs 2.5", "num_envs", vec(2.5)),
        _api("swarm_v0: n_walkers 0", "n_walkers", swarm(n_walkers=0)),
        _api("swarm_v0: unknown task", "task", swarm(task="fly")),
        _api("swarm_v0: unknown reset option", "colour", swarm_reset_warns({"colour": 1})),
    ]
    return cases


def run_cases(cases: list[Case]) -> list[dict[str, str]]:
    """Run every case; one row per case (group, label, outcome, message)."""
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        for case in cases:
            start = time.perf_counter()
            if case.call is None:
                outcome, message = _run_command(case, Path(scratch))
            else:
                outcome, message = _run_call(case)
            rows.append(
                {
                    "group": case.group,
                    "label": case.label,
                    "outcome": outcome,
                    "message": message,
                    "seconds": f"{time.perf_counter() - start:.1f}",
                }
            )
            print(f"{outcome:>10}  {case.group:<6} {case.label}: {message}", flush=True)
    return rows


def markdown(rows: list[dict[str, str]]) -> str:
    """The summary and the per-case table as Markdown."""
    counts = Counter((row["group"], row["outcome"]) for row in rows)
    groups = sorted({row["group"] for row in rows})
    lines = ["| path | cases | " + " | ".join(OUTCOMES) + " |", "|---|---|---|---|---|"]
    for group in groups:
        total = sum(counts[group, outcome] for outcome in OUTCOMES)
        cells = " | ".join(str(counts[group, outcome]) for outcome in OUTCOMES)
        lines.append(f"| {group} | {total} | {cells} |")
    lines += ["", "| path | bad input | outcome | first line of the error |", "|---|---|---|---|"]
    for row in rows:
        message = row["message"].replace("|", "\\|")
        lines.append(f"| {row['group']} | {row['label']} | {row['outcome']} | {message} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the cases and print the table; exit status 1 when any case is not ``one line``."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", choices=("cli", "agents", "api"), help="one group of cases")
    parser.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    parser.add_argument("--json", type=Path, help="write the rows to this JSON file")
    args = parser.parse_args(argv)
    cases = [*command_cases(), *api_cases()]
    cases = [case for case in cases if args.only in (None, case.group)]
    rows = run_cases(cases)
    if args.markdown:
        print(markdown(rows))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    print(dict(Counter(row["outcome"] for row in rows)))
    return int(any(row["outcome"] != "one line" for row in rows))


if __name__ == "__main__":
    sys.exit(main())
