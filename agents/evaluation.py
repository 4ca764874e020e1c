"""The one evaluation loop: every policy of every env scored under the protocol.

``agents/evaluate.py`` is its command line; ``agents/plate_eval.py`` and
``agents/train_swarm.py evaluate`` call :func:`run` too. ``ENV`` is any env the protocol runs
(:mod:`agents.protocol`): the walkers CiliaWalker1D-v0 and CiliaWalker2D-v0, the single cilium
CiliaSingleCilium-v0, the plate env CiliaSwarm-v0 and the PettingZoo ``swarm_v0``. Every policy
goes through the same loop; the env's task chooses the measures
(:func:`agents.protocol.meter_for`) and the baselines (:func:`baseline_groups`).

Baselines (:mod:`agents.baselines`): groups with several candidates (the constant Gamma sweep,
the pulse-train grid, the feedback rules' parameters) are first scored on ``sweep_episodes``
selection episodes (seeds from 2 000 000, never the protocol's), and only the best of each goes
to the protocol, so that picking the best does not bias its score; the other groups go straight
to the protocol. Learned runs are loaded from their folders' ``model.zip`` (``agents/train.py``
folders with ``args.yml``, ``agents/train_swarm.py`` folders with ``args.json``) and act
deterministically, holding each action as long as they were trained to (:func:`model_policy`).

:func:`run` returns every result: ``name``, ``kind`` (``open-loop``, ``feedback`` or
``learned``), ``from_scratch`` (a learned run without a warm start: no teacher in its record;
null for a baseline), ``teacher``, the per-episode measures, their ``summary`` (mean, std, 95% t
half-width ``ci95``, n) and episode 0's trace; beside them the selection scores and the
protocol, and what the scores cite (:func:`agents.run_spec.run_provenance` of the env id and
arguments: ``cilia_envs_version``, ``git_commit``, ``config_fingerprint``).
:func:`format_table` is the table of ``docs/agents.md`` (the env's measures as columns).

Stable-Baselines3 is imported only to load a learned run (:func:`model_policy`): scoring the
baselines needs no ``rl`` extra.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from agents.baselines import (
    BASELINE_GAMMA,
    NudgeFeedback,
    PulseUntilMode,
    ShakeUntilMotion,
    ShakeWhileOffBand,
    ShakeWhileWrong,
    SharedPolicy,
    TrapAtTarget,
    local_rule,
    no_nudges,
    random_gamma,
    schedule_baseline,
    shared,
    sweep,
)
from agents.held_actions import RepeatedActions, action_repeat_of
from agents.learners import algorithm_class
from agents.protocol import (
    PARALLEL_ENVS,
    BandMeter,
    EvalProtocol,
    EvalResult,
    PolicyFactory,
    evaluate,
    meter_for,
)
from agents.run_spec import (
    CHANGED_DEFAULTS,
    DECISION_KEYS,
    run_provenance,
    trained_env_kwargs,
)
from agents.script_errors import (
    ScriptError,
    env_arguments,
)
from cilia_envs.envs.tasks import ModeSwitchTask, MotionSwitchTask, ShuttleTask
from cilia_envs.schedules import Constant, PulseTrain, QuenchTrain, Ramp

#: The env arguments that choose the engine (scheme and step), not the task.
ENGINE_KEYS = ("scheme", "physics_dt")
#: Env arguments of an episode's length in control intervals (swarm_v0's): a run may have been
#: trained on another length than it is scored on.
LENGTH_KEYS = ("max_cycles",)
#: Seed of the selection episodes of the sweeps (disjoint from the protocol's and training's).
SELECTION_SEED = 2_000_000
#: Columns of the walker and cilium table: measure and heading.
COLUMNS = (
    ("return", "return"),
    ("commanded_fraction", "time in commanded mode"),
    ("switches", "successful switches"),
    ("switch_success", "per command change"),
    ("switch_time", "median time to the commanded mode (s)"),
    ("gamma_energy", "Gamma energy (s)"),
)
#: Columns of the plate env's table (CiliaSwarm-v0).
PLATE_COLUMNS = (
    ("time_in_band", "time in band"),
    ("mean_error", "mean \\|f - c\\|"),
    ("return", "return"),
    ("gamma_energy", "Gamma energy (s)"),
)
#: Columns of swarm_v0's table.
SWARM_COLUMNS = (
    ("commanded_fraction", "commanded fraction"),
    ("commanded_fraction_translation", "translation episodes"),
    ("commanded_fraction_rotation", "rotation episodes"),
    ("return", "return"),
)
#: Measures printed with three decimals (fractions of time or of walkers).
FRACTIONS = (
    "commanded_fraction",
    "commanded_fraction_translation",
    "commanded_fraction_rotation",
    "time_in_band",
    "mean_error",
)


@dataclass
class EvalConfig:
    """What :func:`run` evaluates.

    Attributes:
        env_id: a Gymnasium id or a PettingZoo env of :data:`~agents.protocol.PARALLEL_ENVS`.
        env_kwargs: env arguments (a learned run must have been trained with the same).
        runs: run folders of :mod:`agents.train` or :mod:`agents.train_swarm`.
        protocol: the scored episodes.
        sweep_episodes: selection episodes per sweep candidate.
        baselines: whether to score the baselines.
        gamma_step: step of the constant Gamma sweep.
        groups: the baseline groups to score (None: all of the groups).
        baseline_groups: the groups themselves (None: :func:`baseline_groups` of the env).
        select: pick the best candidate of a group on selection episodes (False: score every
            candidate on the protocol).
    """

    env_id: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    runs: list[Path] = field(default_factory=list)
    protocol: EvalProtocol = field(default_factory=EvalProtocol)
    sweep_episodes: int = 50
    baselines: bool = True
    gamma_step: float = 0.25
    groups: list[str] | None = None
    baseline_groups: Mapping[str, Mapping[str, PolicyFactory]] | None = None
    select: bool = True


def swarm_groups(
    gamma_max: float = 6.0, nudges: bool = True
) -> dict[str, dict[str, PolicyFactory]]:
    """swarm_v0's baselines: every walker holds :data:`~agents.baselines.BASELINE_GAMMA`.

    *No nudges* pushes nothing (the passive plate of Fig 6); with ``nudges`` (the env's
    force and torque actions) the *local rule* pushes each walker towards the commanded mode
    from its own observation (:func:`~agents.baselines.local_rule`).
    """
    g = f"Gamma = {BASELINE_GAMMA:g}"
    passive = no_nudges(gamma_max=gamma_max, n_actions=4 if nudges else 1)
    groups = {"no nudges": {f"no nudges ({g})": shared(passive)}}
    if nudges:
        groups["local rule"] = {f"local rule ({g})": shared(local_rule(gamma_max=gamma_max))}
    return groups


def baseline_groups(
    env_id: str, env_kwargs: Mapping[str, Any], gamma_step: float = 0.25
) -> dict[str, dict[str, PolicyFactory]]:
    """The baselines of an env, in groups; a group with several candidates is swept.

    Gymnasium envs: the open-loop schedules (the constant Gamma sweep from 1 to ``gamma_max``
    in steps of ``gamma_step``, the pulse-train grid, a ramp, a random schedule) and the
    feedback rules of the env's task, chosen by its type (the shuttle with a dwell, the
    translate-or-spin task, the handed mode task) or, for the plate env, by its meter;
    swarm_v0: :func:`swarm_groups`.
    """
    if env_id in PARALLEL_ENVS:
        config = env_config(env_id, env_kwargs)
        return swarm_groups(float(config.gamma_max), bool(config.nudges))
    env = gym.make(env_id, **dict(env_kwargs))
    base = env.unwrapped
    gmax = float(base.gamma_max)
    task = getattr(base.core, "task", None)
    meter = meter_for(base.core)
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
    if meter is BandMeter:
        groups["feedback"] = {
            "shake while off the band (hold 1.5, shake 6)": ShakeWhileOffBand.factory()
        }
    if isinstance(task, ShuttleTask) and task.dwell_s > 0:
        groups["feedback"] = {
            f"trap at the target (Gamma {t:g} away, 1 there)": TrapAtTarget.factory(
                travel=t, hold=1.0, reach=float(task.reach)
            )
            for t in (1.8, 2.4, 3.0)
        }
    if isinstance(task, MotionSwitchTask):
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
    if isinstance(task, ModeSwitchTask):
        groups["feedback"] = {"pulse until the mode appears (feedback)": PulseUntilMode.factory()}
        if nudges:
            groups["nudge feedback"] = {"torque pulse feedback (nudges)": NudgeFeedback.factory()}
    return groups


#: Kind of each baseline group in the JSON and the tables (a group not listed is feedback).
GROUP_KINDS = {
    "constant": "open-loop",
    "pulse train": "open-loop",
    "ramp": "open-loop",
    "random": "open-loop",
    "quench train": "open-loop",
    "no nudges": "open-loop",
}


#: Env arguments a run brings to its evaluation: its observation and action (the run's own,
#: whatever the evaluation's arguments say).
POLICY_KEYS = ("observe_mode", "gamma_levels")


def env_config(env_id: str, env_kwargs: Mapping[str, Any]) -> Any:
    """The config of ``env_id`` made with these arguments (a Gymnasium or PettingZoo env)."""
    if env_id in PARALLEL_ENVS:
        from agents.protocol import ParallelEpisodes

        episodes = ParallelEpisodes(env_id, 1, env_kwargs)
        config = episodes.config
        episodes.close()
        return config
    env = gym.make(env_id, **dict(env_kwargs))
    config = env.unwrapped.config
    env.close()
    return config


def run_record(run: Path) -> dict[str, Any]:
    """A run folder's record (``algo``, ``env``, ``seed``, ``n_timesteps``, ``env_kwargs``...).

    It always has ``warm_start`` (the teacher's name, or None). ``args.yml``
    (:mod:`agents.train`) as written; ``args.json`` (:mod:`agents.train_swarm`: shared PPO on
    swarm_v0, never warm-started) with those keys filled in.

    Raises:
        FileNotFoundError: the folder has neither.
    """
    run = Path(run)
    if (run / "args.yml").is_file():
        args = yaml.safe_load((run / "args.yml").read_text())
        return {"warm_start": None, **args}
    if (run / "args.json").is_file():
        args = json.loads((run / "args.json").read_text())
        return {
            "algo": "ppo",
            "env": "swarm_v0",
            "seed": args["seed"],
            "n_timesteps": args["n_timesteps"],
            "env_kwargs": dict(args.get("env_kwargs") or {}),
            "warm_start": None,
        }
    raise FileNotFoundError(f"{run} holds no args.yml (agents/train.py) or args.json")


def _trained_kwargs(run: Path) -> dict[str, Any]:
    """The env arguments a run was trained on, as today's env spells them.

    ``args.yml`` runs: :func:`~agents.run_spec.trained_env_kwargs`; ``args.json`` runs: their
    ``env_kwargs`` with the same :data:`~agents.run_spec.CHANGED_DEFAULTS` (by the
    ``cilia_envs`` version in ``versions.json``; none counts as older).
    """
    run = Path(run)
    if (run / "args.yml").is_file():
        return trained_env_kwargs(run)
    kwargs = run_record(run)["env_kwargs"]
    versions = run / "versions.json"
    recorded = json.loads(versions.read_text()) if versions.is_file() else {}
    version = str(recorded.get("cilia_envs") or recorded.get("cilia-envs") or "0")
    trained = tuple(int("".join(c for c in p if c.isdigit()) or 0) for p in version.split(".")[:3])
    for release, old in CHANGED_DEFAULTS:
        if trained < release:
            kwargs = {**old, **kwargs}
    return kwargs


def _task_kwargs(env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The env arguments without the engine's, the decisions', the length's and the interface's."""
    skip = (*ENGINE_KEYS, *DECISION_KEYS, *LENGTH_KEYS, *POLICY_KEYS)
    return {k: v for k, v in dict(env_kwargs).items() if k not in skip}


def run_env_kwargs(run: Path, env_id: str, env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The env arguments a run is scored with: the evaluation's, with the run's interface.

    The run's :data:`POLICY_KEYS` (:func:`~agents.run_spec.trained_env_kwargs`; a key the env
    does not accept is left out: the env has only the interface the key's old value names), no
    :data:`~agents.run_spec.DECISION_KEYS` (the protocol steps one interval at a time and the
    policy holds its action, :func:`model_policy`), the rest the evaluation's, which must equal
    the training's except the engine (:data:`ENGINE_KEYS`) and the length
    (:data:`LENGTH_KEYS`).

    Raises:
        ValueError: the run was trained on another env or task.
    """
    record = run_record(run)
    trained = _trained_kwargs(run)
    if record["env"] != env_id or _task_kwargs(trained) != _task_kwargs(env_kwargs):
        allowed = ENGINE_KEYS + DECISION_KEYS + LENGTH_KEYS + POLICY_KEYS
        raise ValueError(
            f"{run} was trained on {record['env']} {trained}, not {env_id} {dict(env_kwargs)} "
            f"(only {', '.join(allowed)} may differ)"
        )
    accepted = env_arguments(env_id)
    interface = {
        k: trained[k] for k in POLICY_KEYS if k in trained and (accepted is None or k in accepted)
    }
    kept = {k: v for k, v in dict(env_kwargs).items() if k not in DECISION_KEYS + POLICY_KEYS}
    return {**kept, **interface}


def engine_of(env_id: str, env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The engine an env steps with these arguments: its config's :data:`ENGINE_KEYS`."""
    config = env_config(env_id, env_kwargs)
    return {key: getattr(config, key) for key in ENGINE_KEYS if hasattr(config, key)}


def policy_spaces(env_id: str, env_kwargs: Mapping[str, Any]) -> tuple[Any, Any]:
    """The observation and action spaces a policy of ``env_id`` sees (one walker's on swarm_v0)."""
    if env_id in PARALLEL_ENVS:
        from agents.protocol import ParallelEpisodes

        episodes = ParallelEpisodes(env_id, 1, env_kwargs)
        env, agent = episodes.envs[0], episodes.possible_agents[0]
        spaces = (env.observation_space(agent), env.action_space(agent))
        episodes.close()
        return spaces
    env = gym.make(env_id, **dict(env_kwargs))
    spaces = (env.observation_space, env.action_space)
    env.close()
    return spaces


def _space_text(space: Any) -> str:
    """``Discrete(6)`` or ``Box(shape (5,))``."""
    n = getattr(space, "n", None)
    return (
        f"Discrete({int(n)})" if n is not None else f"{type(space).__name__}(shape {space.shape})"
    )


def check_model_fits(
    model: Any,
    run: Path,
    env_id: str,
    env_kwargs: Mapping[str, Any],
    observe_action: bool = False,
    observe_mode: bool = False,
) -> None:
    """Check that ``model`` (of the run folder ``run``) acts in ``env_id`` with ``env_kwargs``.

    Its observation must be the env's (:func:`policy_spaces`) with what its
    :class:`~agents.wrappers.ActionRepeat` appends (the held action with ``observe_action``,
    the motion's one-hot with ``observe_mode``), and its action space the env's.

    Raises:
        ValueError: one line naming both shapes: the model was trained on another env (a
            ``model.zip`` copied into another run's folder, a run folder of another env).
    """
    from agents.wrappers import N_MOTION_OBS

    observation, action = policy_spaces(env_id, env_kwargs)
    width = int(np.prod(observation.shape))
    if observe_action:
        width += int(np.prod(action.shape)) if action.shape else 1
    if observe_mode:
        width += N_MOTION_OBS
    expected = (width,)
    got_obs, got_action = tuple(model.observation_space.shape), model.action_space
    same_action = type(got_action) is type(action) and (
        getattr(got_action, "n", None) == getattr(action, "n", None)
        and got_action.shape == action.shape
    )
    if got_obs != expected or not same_action:
        raise ScriptError(
            f"{run}/model.zip does not fit {env_id} {dict(env_kwargs)}: it takes observations "
            f"of shape {got_obs} and gives {_space_text(got_action)} actions, the env has "
            f"{expected} and {_space_text(action)} (a model trained on another env)"
        )


def model_policy(run: Path, env_id: str, env_kwargs: Mapping[str, Any]) -> PolicyFactory:
    """The deterministic policy of a run folder's final model.

    It holds each action as many control intervals as it was trained to: the env's
    ``decision_steps`` times the :class:`~agents.wrappers.ActionRepeat` of its entry. The env
    it is scored on is :func:`run_env_kwargs`'s: a policy sees observations, not the scheme
    that integrated them, so a run trained on one engine may be scored on another (the results
    record which, :func:`engine_of`), and a decision of k intervals is k steps of the env with
    the action held (the same observations and rewards, ``tests/envs/test_decisions.py``). On a
    PettingZoo env the model is one policy shared by every walker, asked once per arena
    (:class:`~agents.baselines.SharedPolicy`).

    Raises:
        ValueError: the run was trained on another env or task (:func:`run_env_kwargs`), or its
            model does not fit the env's observation and action (:func:`check_model_fits`).
    """
    run = Path(run)
    record = run_record(run)
    kwargs = run_env_kwargs(run, env_id, env_kwargs)  # the env and task check
    model = algorithm_class(record["algo"]).load(run / "model.zip", device="cpu")
    config = run / "config.yml"
    entry = yaml.safe_load(config.read_text())[env_id] if config.is_file() else {}
    repeat, observe_action, observe_mode = action_repeat_of(entry)
    check_model_fits(model, run, env_id, kwargs, observe_action, observe_mode)
    repeat *= int(_trained_kwargs(run).get("decision_steps", 1))

    def predict(obs: np.ndarray) -> np.ndarray:
        return model.predict(obs, deterministic=True)[0]

    if env_id in PARALLEL_ENVS:
        walkers = SharedPolicy(predict)
        return lambda env: RepeatedActions(walkers, repeat, observe_action, observe_mode)

    def act(obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        return predict(obs)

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


class EpisodeProgress:
    """A tqdm bar on stderr over the episodes an evaluation runs; nothing with ``show=False``.

    Each call of the loop (one policy on the protocol, or a group's sweep on its selection
    episodes) runs inside :meth:`scoring`, which names it on the bar and counts its episodes
    when it is done; :meth:`say` prints a line above the bar.

    Args:
        total: the episodes to run (:func:`planned_episodes`).
        show: draw the bar.
    """

    def __init__(self, total: int, show: bool) -> None:
        from tqdm import tqdm

        self._tqdm = tqdm
        self.bar = tqdm(total=total, unit="episode", disable=not show, file=sys.stderr)

    @contextmanager
    def scoring(self, name: str, episodes: int) -> Iterator[None]:
        """Show ``name`` while the block runs; count ``episodes`` when it returns."""
        self.bar.set_description_str(name if len(name) <= 40 else name[:39] + "…")
        yield
        self.bar.update(episodes)

    def say(self, log: Callable[[str], Any], line: str) -> None:
        """``log(line)``, with the bar cleared and drawn again around it."""
        with self._tqdm.external_write_mode(file=sys.stderr):
            log(line)

    def close(self) -> None:
        """Leave the bar at its last state."""
        self.bar.close()


def _selection_protocol(config: EvalConfig) -> EvalProtocol:
    """The selection episodes of the swept groups (seeds from :data:`SELECTION_SEED`)."""
    return EvalProtocol(
        n_episodes=config.sweep_episodes,
        seed=SELECTION_SEED,
        batch=config.protocol.batch,
        success_hold_s=config.protocol.success_hold_s,
        max_steps=config.protocol.max_steps,
    )


def chosen_groups(config: EvalConfig) -> dict[str, Mapping[str, PolicyFactory]]:
    """The baseline groups ``config`` scores: its ``groups`` of its (or the env's) groups.

    Raises:
        ValueError: ``config.groups`` names a group the env does not have.
    """
    groups = config.baseline_groups
    if groups is None:
        groups = baseline_groups(config.env_id, config.env_kwargs, config.gamma_step)
    unknown = sorted(set(config.groups or ()) - set(groups))
    if unknown:
        raise ValueError(
            f"unknown baseline group(s) {unknown}; {config.env_id} has {sorted(groups)}"
        )
    return {g: c for g, c in groups.items() if config.groups is None or g in config.groups}


def _swept(config: EvalConfig, candidates: Mapping[str, PolicyFactory]) -> bool:
    return config.select and len(candidates) > 1


def planned_episodes(config: EvalConfig, groups: Mapping[str, Mapping[str, PolicyFactory]]) -> int:
    """The episodes :func:`run` steps: each swept group's selection, each policy's protocol."""
    n = config.protocol.n_episodes
    total = n * len(config.runs)
    for candidates in groups.values():
        if _swept(config, candidates):
            total += len(candidates) * config.sweep_episodes + n
        else:
            total += len(candidates) * n
    return total


def score_baselines(
    config: EvalConfig, log: Any = print, progress: EpisodeProgress | None = None
) -> tuple[list[EvalResult], dict[str, Any]]:
    """The baselines' results (with their kinds) and the selection scores of swept groups.

    ``progress`` (default: none shown) counts the episodes.
    """
    progress = progress or EpisodeProgress(0, show=False)
    results: list[EvalResult] = []
    selection: dict[str, Any] = {}
    select = _selection_protocol(config)
    for group, candidates in chosen_groups(config).items():
        if _swept(config, candidates):
            with progress.scoring(f"selecting {group}", len(candidates) * select.n_episodes):
                best, scored = sweep(candidates, config.env_id, config.env_kwargs, select)
            selection[group] = {"best": best, "scores": {r.name: r.summary for r in scored}}
            progress.say(log, f"{group}: best {best}")
            candidates = {best: candidates[best]}
        for name, make in candidates.items():
            with progress.scoring(name, config.protocol.n_episodes):
                result = evaluate(name, make, config.env_id, config.env_kwargs, config.protocol)
            results.append(replace(result, kind=GROUP_KINDS.get(group, "feedback")))
            progress.say(log, format_row(results[-1]))
    return results, selection


def score_run(path: Path, config: EvalConfig, make: PolicyFactory | None = None) -> EvalResult:
    """A run folder's result: ``kind="learned"``, how it was trained (:func:`run_record`).

    ``make``: the run's :func:`model_policy` when already loaded.
    """
    record = run_record(path)
    if make is None:
        make = model_policy(path, config.env_id, config.env_kwargs)
    kwargs = run_env_kwargs(path, config.env_id, config.env_kwargs)
    result = evaluate(
        run_name(record, Path(path).name), make, config.env_id, kwargs, config.protocol
    )
    teacher = record.get("warm_start")
    return replace(result, kind="learned", from_scratch=teacher is None, teacher=teacher)


def run(config: EvalConfig, log: Any = print, progress: bool = False) -> dict[str, Any]:
    """Evaluate the baselines and the runs; return a JSON-ready dict (see the module doc).

    Every run folder is loaded and checked (:func:`model_policy`) before the first episode.

    Args:
        config: what to evaluate.
        log: called with each line (the selected candidates, each row as it is scored).
        progress: show a progress bar of the episodes on stderr (:class:`EpisodeProgress`).

    Raises:
        ValueError: a run folder is given twice, an unknown baseline group is asked for, a
            run was trained on another env or task (:func:`run_env_kwargs`), or its model does
            not fit the env (:func:`check_model_fits`).
    """
    folders = [Path(p).resolve() for p in config.runs]
    twice = sorted({str(p) for p in folders if folders.count(p) > 1})
    if twice:
        raise ValueError(f"run folder(s) given twice: {twice}")
    learned = [model_policy(Path(p), config.env_id, config.env_kwargs) for p in config.runs]
    groups = chosen_groups(config) if config.baselines else {}
    bar = EpisodeProgress(planned_episodes(config, groups), progress)
    results: list[EvalResult] = []
    selection: dict[str, Any] = {}
    try:
        if config.baselines:
            results, selection = score_baselines(replace(config, baseline_groups=groups), log, bar)
        for path, make in zip(config.runs, learned, strict=True):
            with bar.scoring(Path(path).name, config.protocol.n_episodes):
                results.append(score_run(Path(path), config, make))
            bar.say(log, format_row(results[-1]))
    finally:
        bar.close()
    return {
        "env_id": config.env_id,
        "env_kwargs": config.env_kwargs,
        **run_provenance(config.env_id, config.env_kwargs),
        "engine": engine_of(config.env_id, config.env_kwargs),
        "protocol": config.protocol.to_dict(),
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
        if measure in FRACTIONS
        else 2
        if measure == "switch_success"
        else (1 if abs(s["mean"]) < 100 else 0)
    )
    return f"{s['mean']:.{digits}f} ± {s['ci95']:.{digits}f}"


def columns_of(summary: Mapping[str, Any]) -> tuple[tuple[str, str], ...]:
    """The table columns of a result: those of the first column set its summary has."""
    for columns in (COLUMNS, PLATE_COLUMNS, SWARM_COLUMNS):
        if all(m in summary for m, _ in columns):
            return columns
    return tuple((m, m) for m in summary)


def format_row(
    result: EvalResult | Mapping[str, Any], columns: Sequence[tuple[str, str]] | None = None
) -> str:
    """One markdown table row: name and mean ± 95% half-width of each column's measure."""
    r = result.to_dict() if isinstance(result, EvalResult) else result
    columns = columns_of(r["summary"]) if columns is None else columns
    return "| " + " | ".join([r["name"], *(_cell(r["summary"], m) for m, _ in columns)]) + " |"


def format_table(results: Sequence[EvalResult | Mapping[str, Any]]) -> str:
    """The markdown table of ``results`` (the columns of the first result's measures)."""
    rows = [r.to_dict() if isinstance(r, EvalResult) else r for r in results]
    columns = columns_of(rows[0]["summary"]) if rows else COLUMNS
    head = "| policy | " + " | ".join(h for _, h in columns) + " |"
    rule = "|---" * (len(columns) + 1) + "|"
    return "\n".join([head, rule, *(format_row(r, columns) for r in rows)])


def write_results(results: Mapping[str, Any], out: Path | None) -> None:
    """Print the table; write the JSON to ``out`` (when given)."""
    print(format_table(results["results"]))
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(results, default=str) + "\n")
