"""What the RLlib scripts share: Ray's import, the training loop, the run folder, the policy's act.

:mod:`agents.rllib_swarm` (one module shared by ``swarm_v0``'s walkers) and
:mod:`agents.rllib_train` (any of the package's Gymnasium ids) build different
``AlgorithmConfig`` objects and hand them to the same pieces here:

* :func:`require_ray`: ``import ray`` or :class:`DependencyNotInstalled` naming the
  ``distributed-rl`` extra;
* :func:`train_iterations`: a local Ray instance or a cluster (``address``), ``iterations`` calls
  of ``Algorithm.train()``, one :func:`progress_record` each, then the run folder's
  ``progress.json`` and ``checkpoint/``;
* :func:`write_run_files`: the run folder's ``args.json`` and ``versions.json``;
* :func:`write_json`: strict JSON (NaN and infinities written as ``null``: RLlib reports
  ``episode_return_mean`` as NaN until an episode ends, and ``json.dumps`` would write a bare
  ``NaN`` that strict parsers refuse);
* :func:`deterministic_action_batch` and :func:`restore_module`: a trained module's
  deterministic actions (the Gaussian's mean, the most probable level), from the live algorithm
  or from its checkpoint.

Nothing here imports ray, torch or numpy's heavy users at import time, so the argument checks
of both scripts run without the extra.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from cilia_envs.errors import DependencyNotInstalled

#: Keys of one :func:`progress_record`, in order.
PROGRESS_KEYS = (
    "iteration",
    "env_steps",
    "agent_steps",
    "episodes",
    "episode_return_mean",
    "wall_s",
)


def require_ray() -> Any:
    """Import ``ray``; :class:`DependencyNotInstalled` naming the ``distributed-rl`` extra."""
    try:
        import ray
        import ray.rllib  # the extra installs ray[rllib], not bare ray
    except ImportError as err:
        raise DependencyNotInstalled("ray[rllib]", "distributed-rl") from err
    return ray


def json_safe(value: Any) -> Any:
    """``value`` with every NaN or infinite float replaced by None, numpy scalars made Python.

    Mappings become dicts (keys as ``str``), tuples and lists become lists; anything else is
    returned as is (``json.dumps`` then decides).
    """
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path: Path, data: Any, indent: int | None = 1) -> None:
    """Write ``data`` as strict JSON (:func:`json_safe`, then ``allow_nan=False``)."""
    path.write_text(json.dumps(json_safe(data), indent=indent, allow_nan=False) + "\n")


def write_run_files(
    out: Path,
    args: Mapping[str, Any],
    env_kwargs: Mapping[str, Any],
    packages: Sequence[str],
    extra: Mapping[str, Any] | None = None,
) -> None:
    """Create ``out`` and write ``args.json`` and ``versions.json`` into it.

    Args:
        out: the run folder (created with its parents).
        args: the command line's arguments (``vars(namespace)``; paths become strings).
        env_kwargs: the env's arguments as trained, stored under ``"env_kwargs"``.
        packages: packages whose versions ``versions.json`` records (with ``cilia_envs``,
            Python and the git commit).
        extra: more entries of ``args.json`` (e.g. the hyperparameters as mapped).
    """
    from cilia_envs.run_info import git_commit, package_versions

    out.mkdir(parents=True, exist_ok=True)
    recorded = {k: str(v) if isinstance(v, Path) else v for k, v in args.items()}
    write_json(out / "args.json", {**recorded, "env_kwargs": dict(env_kwargs), **(extra or {})})
    versions = {**package_versions(tuple(packages)), "git_commit": git_commit()}
    write_json(out / "versions.json", versions)


@contextmanager
def ray_session(address: str | None = None, num_cpus: int | None = None) -> Iterator[Any]:
    """``ray`` inside a session: a local instance (shut down at the end) or a cluster.

    Args:
        address: None starts a local instance of ``num_cpus`` CPUs, shut down at the end;
            ``"auto"`` joins the cluster this machine is a node of, ``"ray://HEAD:10001"`` one
            through Ray Client; a cluster is left running and this process stays connected
            (its EnvRunners live on until the process ends).
        num_cpus: CPUs of the local instance (None: all of the machine's).
    """
    ray = require_ray()
    if address is None:
        ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)
    else:
        ray.init(address=address, log_to_driver=False)
    try:
        yield ray
    finally:
        if address is None:
            ray.shutdown()


def progress_record(
    iteration: int, result: Mapping[str, Any], started: float, module_id: str
) -> dict[str, Any]:
    """One iteration's line of ``progress.json`` from ``Algorithm.train()``'s result.

    Args:
        iteration: 1 for the first call of ``train()``.
        result: what ``train()`` returned.
        started: ``time.perf_counter()`` when the run began.
        module_id: the module whose sampled steps ``agent_steps`` counts.

    Returns:
        :data:`PROGRESS_KEYS`: env steps and ``module_id``'s agent steps sampled so far,
        episodes finished so far, RLlib's ``episode_return_mean`` (the sum over a
        multi-agent episode's agents; None where RLlib reports NaN or nothing: RLlib 2.60
        reports it only for an iteration in which an episode ended) and the seconds since
        ``started``.
    """
    runners = result.get("env_runners", {})
    modules = runners.get("num_module_steps_sampled_lifetime", {})
    episode_return = runners.get("episode_return_mean")
    episode_return = None if episode_return is None else float(episode_return)
    if episode_return is not None and not math.isfinite(episode_return):
        episode_return = None
    return {
        "iteration": iteration,
        "env_steps": int(runners.get("num_env_steps_sampled_lifetime", 0)),
        "agent_steps": int(modules.get(module_id, 0)),
        "episodes": int(runners.get("num_episodes_lifetime", 0)),
        "episode_return_mean": episode_return,
        "wall_s": time.perf_counter() - started,
    }


def train_iterations(
    config: Any,
    iterations: int,
    out: Path | None,
    module_id: str,
    address: str | None = None,
    num_cpus: int | None = None,
) -> dict[str, Any]:
    """Build ``config``'s algorithm in a :func:`ray_session`, train it, write the results.

    Args:
        config: an RLlib ``AlgorithmConfig`` (its env registered with ``register_env``).
        iterations: calls of ``Algorithm.train()``; each prints its :func:`progress_record`.
        out: the run folder: ``progress.json`` (the records, strict JSON) and ``checkpoint/``
            (``Algorithm.save_to_path``); None writes nothing.
        module_id: the module ``agent_steps`` counts.
        address: see :func:`ray_session`.
        num_cpus: see :func:`ray_session`.

    Returns:
        ``{"progress": [records], "algo": the trained Algorithm}`` and, with ``out``,
        ``"checkpoint"`` (its path). The algorithm's local module stays usable after the
        session ends (``algo.get_module(module_id)``); remote EnvRunners do not.
    """
    started = time.perf_counter()
    with ray_session(address, num_cpus):
        algo = config.build_algo()
        progress = []
        for i in range(iterations):
            progress.append(progress_record(i + 1, algo.train(), started, module_id))
            print(json.dumps(json_safe(progress[-1])), flush=True)
        summary: dict[str, Any] = {"progress": progress, "algo": algo}
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            write_json(out / "progress.json", progress)
            summary["checkpoint"] = str(algo.save_to_path(str((out / "checkpoint").resolve())))
        return summary


def deterministic_action_batch(module: Any, observations: np.ndarray) -> np.ndarray:
    """A module's deterministic actions for a batch of observations.

    Args:
        module: a trained RLModule (``algo.get_module(id)`` or :func:`restore_module`).
        observations: shape ``(n, *observation_shape)``.

    Returns:
        Shape ``(n, *action_shape)``: the Gaussian's mean for a Box action (float32; a raw
        mean may leave the Box, the envs clip) or the most probable index for a Discrete one
        (int64).
    """
    import torch

    obs = torch.as_tensor(np.asarray(observations), dtype=torch.float32)
    with torch.no_grad():
        out = module.forward_inference({"obs": obs})
    dist = module.get_inference_action_dist_cls().from_logits(out["action_dist_inputs"])
    actions = dist.to_deterministic().sample().numpy()
    return actions.astype(np.float32) if np.issubdtype(actions.dtype, np.floating) else actions


def restore_module(checkpoint: Path | str, module_id: str) -> Any:
    """The RLModule ``module_id`` of an ``Algorithm.save_to_path`` checkpoint, without Ray.

    It reads ``checkpoint/learner_group/learner/rl_module/<module_id>`` (RLlib 2.60's layout);
    restoring the whole algorithm instead (``Algorithm.from_checkpoint``) needs the env
    registered under the same name first.
    """
    require_ray()
    from ray.rllib.core.rl_module.rl_module import RLModule

    path = Path(checkpoint) / "learner_group" / "learner" / "rl_module" / module_id
    return RLModule.from_checkpoint(str(path.resolve()))
