"""Read the rl-baselines3-zoo hyperparameter files in ``agents/hyperparams/``.

The files are ``<algo>.yml`` keyed by env id, as the zoo's (so ``python -m rl_zoo3.train
--gym-packages cilia_envs --conf-file agents/hyperparams/ppo.yml ...`` reads them too). Of the
zoo's own keys, ``n_envs``, ``n_timesteps``, ``policy``, ``env_kwargs`` and ``vec_env_wrapper``
(``"module.Class"`` or ``{"module.Class": {kwargs}}``, e.g. :class:`agents.wrappers.ActionRepeat`)
are understood here; the rest of an entry goes to the algorithm's constructor. Zoo keys that need
its machinery (per-env wrappers, frame stacking, normalisation, callbacks, string-coded
schedules) are rejected with a message rather than silently ignored.

:func:`run_provenance` is what a run (and its evaluation) cites: version, commit and the
fingerprint of its env id and arguments.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

#: Env arguments whose default changed in a release, with the value a run trained before that
#: release ran with (its ``versions.yml`` names the package version): 0.3 appended the mode
#: block to the observation (``observe_mode``).
CHANGED_DEFAULTS: tuple[tuple[tuple[int, ...], dict[str, Any]], ...] = (
    ((0, 3, 0), {"observe_mode": False}),
)
#: Env arguments of a run's decisions (how many intervals one action holds, how the reward of
#: a decision is summed, an episode's length in decisions): the evaluation scores every policy
#: at one interval per step and holds the action instead (:func:`trained_env_kwargs`).
DECISION_KEYS = ("decision_steps", "decision_reward", "max_episode_steps")
#: Folder of the hyperparameter files.
HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
#: Zoo keys that are not constructor arguments and that :func:`load_hyperparams` interprets.
RUN_KEYS = ("n_envs", "n_timesteps", "policy", "env_kwargs", "vec_env_wrapper")
#: Zoo keys this loader does not implement.
UNSUPPORTED_KEYS = (
    "env_wrapper",
    "frame_stack",
    "callback",
    "normalize",
    "monitor_kwargs",
    "replay_buffer_class",
)


@dataclass(frozen=True)
class RunSpec:
    """One training run's settings: the YAML entry split into run and algorithm parts.

    Attributes:
        algo: ``"ppo"``, ``"sac"`` or ``"dqn"`` (a Discrete action only).
        env_id: registered env id.
        n_envs: sub-envs of the native vector env.
        n_timesteps: training budget (env steps, summed over sub-envs).
        policy: SB3 policy name.
        env_kwargs: env arguments.
        algo_kwargs: the algorithm's constructor arguments.
        vec_env_wrapper: the zoo-format wrapper of the training env, or None.
    """

    algo: str
    env_id: str
    n_envs: int
    n_timesteps: int
    policy: str = "MlpPolicy"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    vec_env_wrapper: str | dict[str, Any] | None = None

    def to_yaml_dict(self) -> dict[str, Any]:
        """The entry in the zoo's format (what ``config.yml`` of a run folder holds)."""
        entry: dict[str, Any] = {
            "n_envs": self.n_envs,
            "n_timesteps": self.n_timesteps,
            "policy": self.policy,
            **self.algo_kwargs,
        }
        if self.env_kwargs:
            entry["env_kwargs"] = dict(self.env_kwargs)
        if self.vec_env_wrapper is not None:
            entry["vec_env_wrapper"] = self.vec_env_wrapper
        return {self.env_id: dict(sorted(entry.items()))}

    def wrap(self, venv: Any) -> Any:
        """``venv`` inside :attr:`vec_env_wrapper` (as the zoo builds it), or ``venv``."""
        if self.vec_env_wrapper is None:
            return venv
        spec = self.vec_env_wrapper
        name, kwargs = (spec, {}) if isinstance(spec, str) else next(iter(spec.items()))
        module, _, cls = name.rpartition(".")
        wrapper = getattr(importlib.import_module(module), cls)
        return wrapper(venv, **(kwargs or {}))


def hyperparams_path(algo: str) -> Path:
    """The file of ``algo`` in :data:`HYPERPARAMS_DIR`."""
    return HYPERPARAMS_DIR / f"{algo}.yml"


def read_file(path: Path | str) -> dict[str, dict[str, Any]]:
    """All entries of a hyperparameter file (YAML merge keys resolved)."""
    with open(path) as f:
        data = yaml.safe_load(f)
    if not isinstance(data, dict) or not all(isinstance(v, dict) for v in data.values()):
        raise ValueError(f"{path}: expected a mapping of env ids to mappings")
    return data


def load_hyperparams(
    algo: str,
    env_id: str,
    path: Path | str | None = None,
    env_kwargs: dict[str, Any] | None = None,
    n_timesteps: int | None = None,
) -> RunSpec:
    """The :class:`RunSpec` of ``env_id`` in ``algo``'s file (or ``path``).

    Args:
        algo: algorithm name (selects the default file).
        env_id: the entry to read.
        path: another file in the same format.
        env_kwargs: env arguments that update the entry's ``env_kwargs`` (the zoo's
            ``--env-kwargs``).
        n_timesteps: overrides the budget (the zoo's ``-n``).
    """
    path = Path(path) if path is not None else hyperparams_path(algo)
    entries = read_file(path)
    if env_id not in entries:
        raise KeyError(f"{path} has no entry for {env_id!r}; entries: {sorted(entries)}")
    entry = dict(entries[env_id])
    bad = sorted(set(entry) & set(UNSUPPORTED_KEYS))
    if bad:
        raise ValueError(f"{path}[{env_id}]: keys {bad} need rl_zoo3; train with the zoo instead")
    for key in ("learning_rate", "clip_range"):
        if isinstance(entry.get(key), str):
            raise ValueError(
                f"{path}[{env_id}]: {key}={entry[key]!r} is a zoo schedule string; use a number"
            )
    merged_env_kwargs = {**entry.pop("env_kwargs", {}), **(env_kwargs or {})}
    budget = entry.pop("n_timesteps", None) if n_timesteps is None else n_timesteps
    entry.pop("n_timesteps", None)
    if budget is None:
        raise ValueError(f"{path}[{env_id}]: n_timesteps is missing")
    wrapper = entry.pop("vec_env_wrapper", None)
    if not (
        wrapper is None
        or isinstance(wrapper, str)
        or (isinstance(wrapper, dict) and len(wrapper) == 1)
    ):
        raise ValueError(
            f"{path}[{env_id}]: vec_env_wrapper must be 'module.Class' or "
            f"{{'module.Class': {{kwargs}}}}, got {wrapper!r}"
        )
    return RunSpec(
        algo=algo,
        env_id=env_id,
        n_envs=int(entry.pop("n_envs", 1)),
        n_timesteps=int(budget),
        policy=str(entry.pop("policy", "MlpPolicy")),
        env_kwargs=merged_env_kwargs,
        algo_kwargs=entry,
        vec_env_wrapper=wrapper,
    )


def _version_tuple(text: str) -> tuple[int, ...]:
    """``"0.3.0"`` -> ``(0, 3, 0)``; a local or pre-release tail is ignored."""
    parts = []
    for piece in str(text).split(".")[:3]:
        digits = "".join(c for c in piece if c.isdigit())
        parts.append(int(digits) if digits else 0)
    return tuple(parts)


def trained_env_kwargs(run: Path | str) -> dict[str, Any]:
    """The env arguments a run folder's policy was trained on, as today's env spells them.

    ``args.yml``'s ``env_kwargs`` plus, for a run trained before a release that changed a
    default (:data:`CHANGED_DEFAULTS`; the version from ``versions.yml``, a run without one
    counts as older), the value that default had then.
    """
    run = Path(run)
    args = yaml.safe_load((run / "args.yml").read_text())
    kwargs = dict(args.get("env_kwargs") or {})
    versions_file = run / "versions.yml"
    recorded = yaml.safe_load(versions_file.read_text()) if versions_file.is_file() else {}
    version = (recorded or {}).get("cilia_envs") or (recorded or {}).get("cilia-envs")
    trained = _version_tuple(version) if version else (0,)
    for release, old in CHANGED_DEFAULTS:
        if trained < release:
            kwargs = {**old, **kwargs}
    return kwargs


def parse_env_kwargs(items: list[str] | None) -> dict[str, Any]:
    """``["nudges:True", "gamma_max:5"]`` -> ``{"nudges": True, "gamma_max": 5}`` (zoo syntax)."""
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition(":")
        if not sep or not key:
            raise ValueError(f"env kwargs are key:value, got {item!r}")
        out[key] = yaml.safe_load(value)
    return out


def run_provenance(env_id: str, env_kwargs: Mapping[str, Any]) -> dict[str, str | None]:
    """What a result on ``env_id`` with ``env_kwargs`` cites (:func:`.run_info.provenance`).

    The fingerprint is that of ``{"env_id": env_id, "env_kwargs": env_kwargs}``: a training
    run (``provenance.json``) and an evaluation (``agents/evaluate.py``'s JSON) on the same env
    arguments share it, and any change of an argument changes it.
    """
    from cilia_envs.run_info import provenance

    return provenance({"env_id": env_id, "env_kwargs": dict(env_kwargs)})
