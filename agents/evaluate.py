"""Score learned policies and the baselines on one env under the evaluation protocol.

Usage (from the repository root)::

    PYTHONPATH=. python agents/evaluate.py --env CiliaWalker2D-v0 [--env-kwargs nudges:True] \
        [--runs runs/ppo/CiliaWalker2D-v0_seed0 ...] [--out results/2d.json]

Baselines (:mod:`agents.baselines`): the constant Gamma sweep and the pulse-train grid are
first scored on ``--sweep-episodes`` selection episodes (seeds from 2 000 000, never the
protocol's), and only the best of each goes to the protocol, so that picking the best does not
bias its score; the random Gamma schedule, the ramp and the feedback heuristics go straight to
the protocol. Learned runs are loaded from their folders' ``model.zip`` and act
deterministically. The JSON holds every result (per-episode measures, summaries, episode 0's
trace) and the selection scores; the script prints the table of ``docs/agents.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym
import numpy as np
import yaml

from agents.baselines import (
    NudgeFeedback,
    PulseUntilMode,
    ShakeUntilMotion,
    ShakeWhileWrong,
    TrapAtTarget,
    random_gamma,
    schedule_baseline,
    sweep,
)
from agents.protocol import EvalProtocol, EvalResult, PolicyFactory, evaluate
from agents.run_spec import DECISION_KEYS, parse_env_kwargs, trained_env_kwargs
from agents.train import algorithm_class, limit_threads
from agents.wrappers import RepeatedActions, action_repeat_of
from cilia_envs.schedules import Constant, PulseTrain, QuenchTrain, Ramp

#: The env arguments that choose the engine (scheme and step), not the task.
ENGINE_KEYS = ("scheme", "physics_dt")
#: Seed of the selection episodes of the sweeps (disjoint from the protocol's and training's).
SELECTION_SEED = 2_000_000
#: Columns of the printed table: measure and heading.
COLUMNS = (
    ("return", "return"),
    ("commanded_fraction", "time in commanded mode"),
    ("switches", "successful switches"),
    ("switch_success", "per command change"),
    ("switch_time", "median time to the commanded mode (s)"),
    ("gamma_energy", "Gamma energy (s)"),
)


@dataclass
class EvalConfig:
    """What :func:`run` evaluates.

    Attributes:
        env_id: registered walker id.
        env_kwargs: env arguments (a learned run must have been trained with the same).
        runs: run folders of :mod:`agents.train`.
        protocol: the scored episodes.
        sweep_episodes: selection episodes per sweep candidate.
        baselines: whether to score the baselines.
        gamma_step: step of the constant Gamma sweep.
        groups: the baseline groups to score (None: all of :func:`baseline_groups`).
    """

    env_id: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    runs: list[Path] = field(default_factory=list)
    protocol: EvalProtocol = field(default_factory=EvalProtocol)
    sweep_episodes: int = 50
    baselines: bool = True
    gamma_step: float = 0.25
    groups: list[str] | None = None


def baseline_groups(
    env_id: str, env_kwargs: Mapping[str, Any], gamma_step: float = 0.25
) -> dict[str, dict[str, PolicyFactory]]:
    """The baselines of an env, in groups; a group with several candidates is swept.

    The constant sweep covers Gamma from 1 to ``gamma_max`` in steps of ``gamma_step``.
    """
    env = gym.make(env_id, **dict(env_kwargs))
    base = env.unwrapped
    gmax, task = float(base.gamma_max), base.core.task.name
    nudges = bool(getattr(base.config, "nudges", False))
    duration = env.spec.max_episode_steps * base.control_dt
    env.close()
    constants = np.arange(1.0, gmax + 1e-9, gamma_step)
    ramp = schedule_baseline(Ramp(0.0, duration, 1.0, gmax))
    groups: dict[str, dict[str, PolicyFactory]] = {
        "constant": {f"constant Gamma = {g:g}": schedule_baseline(Constant(g)) for g in constants},
        "pulse train": {
            f"pulse train {b:g}/{gmax:g}, {w:g} s every {p:g} s": schedule_baseline(
                PulseTrain(base=b, peak=gmax, period=p, width=w)
            )
            for b in (1.5, 2.5)
            for p, w in ((10.0, 3.0), (20.0, 5.0))
        },
        "ramp": {f"ramp 1 -> {gmax:g} over the episode": ramp},
        "random": {"random Gamma (uniform, 2 s steps)": random_gamma(2.0)},
    }
    if task == "shuttle" and getattr(base.core.task, "dwell_s", 0.0) > 0:
        reach = float(base.core.task.reach)
        groups["feedback"] = {
            f"trap at the target (Gamma {t:g} away, 1 there)": TrapAtTarget.factory(
                travel=t, hold=1.0, reach=reach
            )
            for t in (1.8, 2.4, 3.0)
        }
    if task == "modes":
        groups["quench train"] = {
            f"quench train: 0 for 3 s, {gmax:g} for 3 s, {h:g} until {p:g} s": schedule_baseline(
                QuenchTrain(hold=h, peak=gmax, period=p, stop_s=3.0, shake_s=3.0)
            )
            for h in (1.25, 3.0)
            for p in (20.0, 60.0)
        }
        groups["feedback"] = {
            f"shake while the motion is wrong (hold {ht:g} / {hs:g})": ShakeWhileWrong.factory(
                hold_translate=ht, hold_spin=hs
            )
            for ht in (2.5, 3.0)
            for hs in (1.1, 1.25, 1.5)
        }
        groups["timed feedback"] = {
            f"shake until the motion appears (hold {ht:g} / {hs:g}, "
            f"stop {stop:g} s, shake {shake:g} s, settle {settle:g} s)": ShakeUntilMotion.factory(
                hold_translate=ht, hold_spin=hs, stop_s=stop, shake_s=shake, settle_s=settle
            )
            for ht in (3.0,)
            for hs in (1.1, 1.25)
            for stop, shake, settle in ((3.0, 3.0, 4.0), (3.0, 3.0, 6.0))
        }
        groups["pulse feedback"] = {
            "pulse until the mode appears (feedback)": PulseUntilMode.factory()
        }
    if task == "modes_handed":
        groups["feedback"] = {"pulse until the mode appears (feedback)": PulseUntilMode.factory()}
        if nudges:
            groups["nudge feedback"] = {"torque pulse feedback (nudges)": NudgeFeedback.factory()}
    return groups


#: Kind of each baseline group in the JSON and the tables.
GROUP_KINDS = {
    "constant": "open-loop",
    "pulse train": "open-loop",
    "ramp": "open-loop",
    "random": "open-loop",
    "quench train": "open-loop",
}


#: Env arguments a run brings to its evaluation: its observation and action (the run's own,
#: whatever the evaluation's arguments say).
POLICY_KEYS = ("observe_mode", "gamma_levels")


def _task_kwargs(env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The env arguments without the engine's, the decisions' and the policy interface's."""
    skip = (*ENGINE_KEYS, *DECISION_KEYS, *POLICY_KEYS)
    return {k: v for k, v in dict(env_kwargs).items() if k not in skip}


def run_env_kwargs(run: Path, env_id: str, env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The env arguments a run is scored with: the evaluation's, with the run's interface.

    The run's :data:`POLICY_KEYS` (:func:`~agents.run_spec.trained_env_kwargs`), no
    :data:`~agents.run_spec.DECISION_KEYS` (the protocol steps one interval at a time and the
    policy holds its action, :func:`model_policy`), the rest the evaluation's, which must equal
    the training's except the engine (:data:`ENGINE_KEYS`).
    """
    args = yaml.safe_load((run / "args.yml").read_text())
    trained = trained_env_kwargs(run)
    if args["env"] != env_id or _task_kwargs(trained) != _task_kwargs(env_kwargs):
        raise ValueError(
            f"{run} was trained on {args['env']} {trained}, not {env_id} {dict(env_kwargs)} "
            f"(only {', '.join(ENGINE_KEYS + DECISION_KEYS + POLICY_KEYS)} may differ)"
        )
    interface = {k: trained[k] for k in POLICY_KEYS if k in trained}
    kept = {k: v for k, v in dict(env_kwargs).items() if k not in DECISION_KEYS + POLICY_KEYS}
    return {**kept, **interface}


def engine_of(env_id: str, env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The engine an env steps with these arguments: its config's :data:`ENGINE_KEYS`."""
    env = gym.make(env_id, **dict(env_kwargs))
    config = env.unwrapped.config
    env.close()
    return {key: getattr(config, key) for key in ENGINE_KEYS if hasattr(config, key)}


def model_policy(run: Path, env_id: str, env_kwargs: Mapping[str, Any]) -> PolicyFactory:
    """The deterministic policy of a run folder's final model.

    It holds each action as many control intervals as it was trained to: the env's
    ``decision_steps`` times the :class:`~agents.wrappers.ActionRepeat` of its entry. The env
    it is scored on is :func:`run_env_kwargs`'s: a policy sees observations, not the scheme
    that integrated them, so a run trained on one engine may be scored on another (the results
    record which, :func:`engine_of`), and a decision of k intervals is k steps of the env with
    the action held (the same observations and rewards, ``tests/envs/test_decisions.py``).
    """
    args = yaml.safe_load((run / "args.yml").read_text())
    run_env_kwargs(run, env_id, env_kwargs)  # the check
    model = algorithm_class(args["algo"]).load(run / "model.zip", device="cpu")
    repeat, observe_action, observe_mode = action_repeat_of(
        yaml.safe_load((run / "config.yml").read_text())[env_id]
    )
    repeat *= int(trained_env_kwargs(run).get("decision_steps", 1))

    def act(obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        return model.predict(obs, deterministic=True)[0]

    return lambda venv: RepeatedActions(act, repeat, observe_action, observe_mode)


def run_name(args: Mapping[str, Any], folder: str) -> str:
    """How a run folder is named in the results: algorithm, budget, warm start, seed, folder.

    A warm-started run (``args["warm_start"]``, :mod:`agents.warm_start`) says so; with no
    training steps after the warm start it is the teacher's behaviour clone.
    """
    algo, steps, seed = args["algo"].upper(), args["n_timesteps"], args["seed"]
    teacher = args.get("warm_start")
    if teacher and steps == 0:
        return f"behaviour clone of {teacher} ({algo} policy, seed {seed}; {folder})"
    if teacher:
        return f"{algo} warm-started from {teacher} ({steps:,} steps, seed {seed}; {folder})"
    return f"{algo} ({steps:,} steps, seed {seed}; {folder})"


def run(config: EvalConfig, log: Any = print) -> dict[str, Any]:
    """Evaluate the baselines and the runs; return a JSON-ready dict (see the module doc)."""
    results: list[EvalResult] = []
    selection: dict[str, Any] = {}
    if config.baselines:
        select = EvalProtocol(
            n_episodes=config.sweep_episodes,
            seed=SELECTION_SEED,
            batch=config.protocol.batch,
            success_hold_s=config.protocol.success_hold_s,
        )
        groups = baseline_groups(config.env_id, config.env_kwargs, config.gamma_step)
        unknown = sorted(set(config.groups or ()) - set(groups))
        if unknown:
            raise ValueError(
                f"unknown baseline group(s) {unknown}; {config.env_id} has {sorted(groups)}"
            )
        for group, candidates in groups.items():
            if config.groups is not None and group not in config.groups:
                continue
            if len(candidates) > 1:
                best, scored = sweep(candidates, config.env_id, config.env_kwargs, select)
                selection[group] = {"best": best, "scores": {r.name: r.summary for r in scored}}
                log(f"{group}: best {best}")
                candidates = {best: candidates[best]}
            for name, make in candidates.items():
                result = evaluate(name, make, config.env_id, config.env_kwargs, config.protocol)
                results.append(replace(result, kind=GROUP_KINDS.get(group, "feedback")))
                log(format_row(results[-1]))
    for path in config.runs:
        args = yaml.safe_load((Path(path) / "args.yml").read_text())
        make = model_policy(Path(path), config.env_id, config.env_kwargs)
        name = run_name(args, Path(path).name)
        kwargs = run_env_kwargs(Path(path), config.env_id, config.env_kwargs)
        result = evaluate(name, make, config.env_id, kwargs, config.protocol)
        results.append(replace(result, kind="learned"))
        log(format_row(results[-1]))
    return {
        "env_id": config.env_id,
        "env_kwargs": config.env_kwargs,
        "engine": engine_of(config.env_id, config.env_kwargs),
        "protocol": vars(config.protocol),
        "selection": selection,
        "runs": [str(path) for path in config.runs],
        "results": [r.to_dict() for r in results],
    }


def _cell(summary: Mapping[str, Mapping[str, float]], measure: str) -> str:
    s = summary[measure]
    if not math.isfinite(s["mean"]):
        return "n/a"
    digits = (
        3
        if measure == "commanded_fraction"
        else 2
        if measure == "switch_success"
        else (1 if abs(s["mean"]) < 100 else 0)
    )
    return f"{s['mean']:.{digits}f} ± {s['ci95']:.{digits}f}"


def format_row(result: EvalResult | Mapping[str, Any]) -> str:
    """One markdown table row: name and mean ± 95% half-width of each column's measure."""
    r = result.to_dict() if isinstance(result, EvalResult) else result
    return "| " + " | ".join([r["name"], *(_cell(r["summary"], m) for m, _ in COLUMNS)]) + " |"


def format_table(results: Sequence[EvalResult | Mapping[str, Any]]) -> str:
    """The markdown table of ``results``."""
    head = "| policy | " + " | ".join(h for _, h in COLUMNS) + " |"
    rule = "|---" * (len(COLUMNS) + 1) + "|"
    return "\n".join([head, rule, *(format_row(r) for r in results)])


def build_parser() -> argparse.ArgumentParser:
    """The script's arguments."""
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--env", required=True)
    p.add_argument("--env-kwargs", nargs="*", metavar="KEY:VALUE")
    p.add_argument("--runs", nargs="*", type=Path, default=[], help="run folders to score")
    p.add_argument("--episodes", type=int, default=100, help="protocol episodes [100]")
    p.add_argument("--seed", type=int, default=EvalProtocol.seed, help="protocol's first seed")
    p.add_argument("--batch", type=int, default=100, help="episodes per vector env [100]")
    p.add_argument("--sweep-episodes", type=int, default=50, help="selection episodes [50]")
    p.add_argument("--no-baselines", action="store_true", help="score only the runs")
    p.add_argument("--gamma-step", type=float, default=0.25, help="constant sweep step [0.25]")
    p.add_argument("--groups", nargs="+", help="score only these baseline groups [all]")
    p.add_argument("--out", type=Path, help="write the results as JSON here")
    p.add_argument("--numba-threads", type=int, default=1, help="physics kernel threads [1]")
    return p


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Parse ``argv``, evaluate, print the table, write the JSON."""
    args = build_parser().parse_args(argv)
    limit_threads(1, args.numba_threads)
    config = EvalConfig(
        env_id=args.env,
        env_kwargs=parse_env_kwargs(args.env_kwargs),
        runs=list(args.runs),
        protocol=EvalProtocol(args.episodes, args.seed, args.batch),
        sweep_episodes=args.sweep_episodes,
        baselines=not args.no_baselines,
        gamma_step=args.gamma_step,
        groups=args.groups,
    )
    results = run(config)
    print(format_table(results["results"]))
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(results, default=str) + "\n")
    return results


if __name__ == "__main__":
    main()
