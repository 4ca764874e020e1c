"""Train PPO, SAC or DQN on a walker env's native vector env (through the SB3 ``VecEnv`` adapter).

Usage (from the repository root)::

    PYTHONPATH=. python agents/train.py --algo ppo --env CiliaWalker2D-v0 \
        [--env-kwargs nudges:True] [--n-timesteps 400000] [--seed 0] [--progress] \
        [--save-freq 50000]
    # continue a stopped, interrupted or crashed run to its budget
    PYTHONPATH=. python agents/train.py --resume runs/ppo/CiliaWalker2D-v0_seed0

Hyperparameters come from ``agents/hyperparams/<algo>.yml`` (rl-baselines3-zoo format). Each run
gets a folder ``<log-folder>/<algo>/<env>[_<env kwargs>]_seed<seed>[_<k>]`` with

* ``config.yml`` (the entry as trained, zoo format), ``args.yml``, ``command.txt`` (one line per
  command that trained it), ``versions.yml`` (Python, packages, git commit, machine);
* ``provenance.json``: :func:`cilia_envs.run_info.provenance` of the env id and env arguments
  (``cilia_envs_version``, ``git_commit``, ``config_fingerprint``: the same fingerprint as an
  ``agents/evaluate.py`` result on the same env arguments), and one entry per resume;
* ``progress.csv`` and TensorBoard event files (``tensorboard --logdir <folder>``), the SB3
  logger's output (also printed while training; ``--progress`` adds a progress bar);
* ``monitor.csv`` (every training episode's return and length);
* ``warm_start.json`` with ``--warm-start TEACHER`` (the demonstrations' seed and size, the
  teacher's reward per step, the clone's losses; :mod:`agents.warm_start`);
* ``checkpoints/<steps>/`` with ``--save-freq N`` (:func:`write_checkpoint`): the latest
  checkpoint, written at the first rollout boundary at or after each multiple of N env steps;
* ``model.zip`` (the final model; ``vecnormalize.pkl`` beside it when the entry's wrapper is
  a ``VecNormalize``), ``timing.json`` (wall time, time inside the env, the env's fraction of
  it) and ``status.txt`` (``done after N steps``, ``interrupted after N steps`` or ``failed:
  ERROR``; ``(resumed from M steps)`` after a resume).

Steps are SB3's ``num_timesteps``: env steps summed over the sub-envs (decisions, with an
``ActionRepeat`` wrapper), the unit of ``n_timesteps``.

Seeds: the model and sub-env ``b`` of the training env use ``seed`` and ``seed + b``; a run
resumed at step ``M`` reseeds both with ``seed + M`` (so it draws new episodes; it is not the
same as an uninterrupted run, whose env state and random streams were not saved).

Errors in the arguments (an unknown env id, env arguments the env does not take, a missing
``--conf-file``, a ``-f`` that is a file or cannot be written, a ``--resume`` folder with
nothing to resume) are found before a run folder is made and end the script with one line and
status 2 (``--debug``: the traceback; :mod:`agents.script_errors`).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import pickle
import shlex
import shutil
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import yaml

from agents.held_actions import action_repeat_of
from agents.learners import ALGOS, algorithm_class, limit_threads
from agents.run_spec import (
    RunSpec,
    hyperparams_path,
    load_hyperparams,
    parse_env_kwargs,
    read_file,
    run_provenance,
)
from agents.script_errors import (
    ScriptError,
    add_debug_option,
    check_env_id,
    check_env_kwargs,
    check_output_folder,
    known_env_ids,
    one_line,
    run_main,
)
from cilia_envs.cli.paths import os_error_reason

#: The run folder's last word: "done ...", "interrupted ..." (the model so far is saved) or
#: "failed: ..." (the error; no model).
STATUS_FILE = "status.txt"
#: What a run folder cites (:func:`run_provenance`, and one entry per resume).
PROVENANCE_FILE = "provenance.json"
#: Folder of a run's checkpoints (:func:`write_checkpoint`).
CHECKPOINTS = "checkpoints"
#: A checkpoint's last file: its step count and the wall and env seconds up to it.
CHECKPOINT_STATE = "state.json"
#: ``VecNormalize`` statistics, beside a ``model.zip`` (when the training env has them).
VECNORMALIZE_FILE = "vecnormalize.pkl"
#: An off-policy algorithm's replay buffer, in a checkpoint.
REPLAY_BUFFER_FILE = "replay_buffer.pkl"
#: The column of ``progress.csv`` that says at which step a row was logged.
LOGGED_STEPS = "time/total_timesteps"
#: Seed of the warm start's demonstrations (plus 1000 per training seed).
DEMO_SEED = 3_000_000
#: Packages whose versions a run folder records.
VERSIONED = (
    "numpy",
    "numba",
    "gymnasium",
    "torch",
    "stable-baselines3",
    "rl-zoo3",
    "tensorboard",
)
#: Options that choose what a run trains: a resumed run takes them from its folder.
RUN_OPTIONS = {
    "algo": "--algo",
    "env": "--env",
    "env_kwargs": "--env-kwargs",
    "conf_file": "--conf-file",
    "n_timesteps": "-n/--n-timesteps",
    "seed": "--seed",
    "log_folder": "-f/--log-folder",
    "warm_start": "--warm-start",
}


def versions() -> dict[str, Any]:
    """Python, package versions, git commit and machine, for a run folder."""
    from cilia_envs.run_info import git_commit, machine, package_versions

    return {
        **package_versions(VERSIONED),
        "machine": machine()["platform"],
        "git_commit": git_commit(),
    }


def run_folder(log_folder: Path, spec: RunSpec, seed: int) -> Path:
    """A new folder name for this run (``_2``, ``_3``... if the plain one exists)."""
    tags = "".join(f"_{k}-{v}" for k, v in sorted(spec.env_kwargs.items()))
    base = log_folder / spec.algo / f"{spec.env_id}{tags}_seed{seed}"
    path, k = base, 1
    while path.exists():
        k += 1
        path = base.with_name(f"{base.name}_{k}")
    return path


def load_spec(
    algo: str,
    env_id: str,
    conf_file: Path | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    n_timesteps: int | None = None,
) -> RunSpec:
    """:func:`~agents.run_spec.load_hyperparams`, with what a user can get wrong checked first.

    Raises:
        ScriptError: the hyperparameter file cannot be read or is not YAML, ``env_id`` is not
            one of cilia_envs's registered envs, or the file has no entry for it (the message
            lists its entries).
    """
    path = Path(conf_file) if conf_file is not None else hyperparams_path(algo)
    try:
        entries = read_file(path)
    except OSError as err:
        raise ScriptError(f"--conf-file {path}: {os_error_reason(err)}") from None
    except yaml.YAMLError as err:
        raise ScriptError(f"--conf-file {path}: not a YAML file ({one_line(err)})") from None
    except ValueError:
        raise ScriptError(
            f"--conf-file {path}: not a hyperparameter file (a mapping of env ids to entries)"
        ) from None
    check_env_id(env_id, known_env_ids(parallel=False))
    if env_id not in entries:
        raise ScriptError(
            f"--env {env_id}: {path} has no entry for it; its entries: {', '.join(entries)}"
        )
    return load_hyperparams(algo, env_id, path, dict(env_kwargs or {}), n_timesteps)


def _timed_vec_env(venv: Any, seconds: float = 0.0) -> Any:
    """Wrap an SB3 ``VecEnv`` so that it adds up the seconds spent in ``reset``/``step_wait``."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class TimedVecEnv(VecEnvWrapper):
        """Accumulates the env's own time in :attr:`seconds` (from ``seconds``)."""

        def __init__(self, inner: Any) -> None:
            super().__init__(inner)
            self.seconds = seconds

        def reset(self) -> Any:
            start = time.perf_counter()
            obs = self.venv.reset()
            self.seconds += time.perf_counter() - start
            return obs

        def step_wait(self) -> Any:
            start = time.perf_counter()
            out = self.venv.step_wait()
            self.seconds += time.perf_counter() - start
            return out

    return TimedVecEnv(venv)


# -- saving: atomic files, checkpoints ---------------------------------------------------------
def atomic_write(path: Path, write: Callable[[BinaryIO], object]) -> Path:
    """Write ``path`` through ``write(file)``, atomically: all of it or, after a crash, nothing.

    ``write`` fills a temporary file beside ``path``, which is flushed to disk and renamed onto
    ``path`` (an existing file is replaced whole); if ``write`` raises (Ctrl-C included), the
    temporary file is removed and ``path`` is as it was. Returns ``path``.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def save_model(model: Any, folder: Path, replay_buffer: bool = False) -> None:
    """Save ``model.zip`` (with its optimizer state and step count) into ``folder``, atomically.

    Beside it: the ``VecNormalize`` statistics of the training env (:data:`VECNORMALIZE_FILE`,
    when it has a ``VecNormalize``) and, with ``replay_buffer``, an off-policy algorithm's
    replay buffer (:data:`REPLAY_BUFFER_FILE`).
    """
    atomic_write(folder / "model.zip", model.save)
    normalize = model.get_vec_normalize_env()
    if normalize is not None:
        atomic_write(folder / VECNORMALIZE_FILE, lambda f: pickle.dump(normalize, f))
    if replay_buffer and getattr(model, "replay_buffer", None) is not None:
        atomic_write(folder / REPLAY_BUFFER_FILE, model.save_replay_buffer)


def write_checkpoint(model: Any, folder: Path, clock: Mapping[str, float]) -> Path:
    """Write ``model``'s checkpoint into ``folder/checkpoints/<steps>``; return that folder.

    It holds :func:`save_model`'s files (the replay buffer included) and
    :data:`CHECKPOINT_STATE` (``timesteps`` and ``clock``'s ``wall_s`` and ``env_s``). The
    checkpoint is written into a hidden temporary folder that is renamed when complete, so a
    crash leaves the previous checkpoint, never a half one; the older checkpoints are removed
    after that (a run keeps its latest).
    """
    root = folder / CHECKPOINTS
    root.mkdir(exist_ok=True)
    steps = int(model.num_timesteps)
    done = root / str(steps)
    tmp = root / f".{steps}.{os.getpid()}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    try:
        save_model(model, tmp, replay_buffer=True)
        state = {"timesteps": steps, **{k: float(clock[k]) for k in ("wall_s", "env_s")}}
        atomic_write(tmp / CHECKPOINT_STATE, lambda f: f.write(json.dumps(state).encode()))
        shutil.rmtree(done, ignore_errors=True)
        os.replace(tmp, done)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    for old in root.iterdir():
        if old != done:
            shutil.rmtree(old, ignore_errors=True)
    return done


def latest_checkpoint(folder: Path) -> Path | None:
    """The complete checkpoint of ``folder`` with the most steps, or None."""
    root = Path(folder) / CHECKPOINTS
    done = [
        p
        for p in (root.iterdir() if root.is_dir() else ())
        if p.name.isdigit() and (p / CHECKPOINT_STATE).is_file() and (p / "model.zip").is_file()
    ]
    return max(done, key=lambda p: int(p.name), default=None)


def _checkpoint_callback(folder: Path, save_freq: int, clock: Callable[[], dict]) -> Any:
    """An SB3 callback that calls :func:`write_checkpoint` every ``save_freq`` steps.

    It checks at the start of each rollout (after the previous update: every step counted so
    far has been learned from) whether a multiple of ``save_freq`` was passed since the last
    checkpoint (or the start of this ``learn``).
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class Checkpoints(BaseCallback):
        """Writes the run's checkpoints (:func:`write_checkpoint`)."""

        def __init__(self) -> None:
            super().__init__()
            self.saved_at = 0

        def _on_training_start(self) -> None:
            self.saved_at = int(self.model.num_timesteps)

        def _on_rollout_start(self) -> None:
            steps = int(self.model.num_timesteps)
            if steps // save_freq > self.saved_at // save_freq:
                write_checkpoint(self.model, folder, clock())
                self.saved_at = steps

        def _on_step(self) -> bool:
            return True

    return Checkpoints()


# -- resuming ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class ResumePoint:
    """Where a run folder continues from: its latest checkpoint or its ``model.zip``.

    Attributes:
        folder: the run folder.
        model: the ``model.zip`` to load.
        steps: its step count.
        wall_s: wall seconds of training up to it (0 when not recorded).
        env_s: seconds inside the env up to it.
        vecnormalize: the ``VecNormalize`` statistics saved with it, or None.
        replay_buffer: the replay buffer saved with it, or None.
    """

    folder: Path
    model: Path
    steps: int
    wall_s: float = 0.0
    env_s: float = 0.0
    vecnormalize: Path | None = None
    replay_buffer: Path | None = None


def _model_steps(path: Path) -> int | None:
    """The step count a ``model.zip`` holds, or None when it cannot be read."""
    from stable_baselines3.common.save_util import load_from_zip_file

    try:
        data, _, _ = load_from_zip_file(path, device="cpu")
    except (OSError, ValueError, RuntimeError, EOFError):  # cut short (saves before atomic ones)
        return None
    return int(data["num_timesteps"]) if data and "num_timesteps" in data else None


def _saved_with(folder: Path, name: str) -> Path | None:
    return folder / name if (folder / name).is_file() else None


def resume_point(folder: Path | str) -> ResumePoint:
    """The point ``folder`` (an ``agents/train.py`` run) resumes from.

    The more advanced of its latest checkpoint and its ``model.zip`` (the final or interrupted
    model); a checkpoint on a tie (it has the replay buffer).

    Raises:
        ScriptError: the folder does not exist, is not a run folder of this script, cannot be
            written, has no checkpoint and no readable ``model.zip``, or is done (its budget
            reached; and its warm start, if it has one).
    """
    folder = Path(folder)
    where = f"--resume {folder}"
    if not folder.is_dir():
        raise ScriptError(f"{where}: {'a file, not' if folder.exists() else 'no such'} run folder")
    if not all((folder / name).is_file() for name in ("args.yml", "config.yml")):
        raise ScriptError(f"{where}: not a run folder of agents/train.py (no args.yml, config.yml)")
    check_output_folder(folder, "--resume")
    points = []
    checkpoint = latest_checkpoint(folder)
    if checkpoint is not None:
        state = json.loads((checkpoint / CHECKPOINT_STATE).read_text())
        points.append(
            ResumePoint(
                folder,
                checkpoint / "model.zip",
                int(state["timesteps"]),
                float(state.get("wall_s", 0.0)),
                float(state.get("env_s", 0.0)),
                _saved_with(checkpoint, VECNORMALIZE_FILE),
                _saved_with(checkpoint, REPLAY_BUFFER_FILE),
            )
        )
    final = folder / "model.zip"
    steps = _model_steps(final) if final.is_file() else None
    if steps is not None:
        timing_file = folder / "timing.json"
        timing = json.loads(timing_file.read_text()) if timing_file.is_file() else {}
        same = timing.get("timesteps") == steps
        points.append(
            ResumePoint(
                folder,
                final,
                steps,
                float(timing.get("wall_s", 0.0)) if same else 0.0,
                float(timing.get("env_s", 0.0)) if same else 0.0,
                _saved_with(folder, VECNORMALIZE_FILE),
            )
        )
    if not points:
        raise ScriptError(
            f"{where}: nothing to resume from: no checkpoint ({CHECKPOINTS}/) and no model.zip "
            "(train with --save-freq N to write checkpoints)"
        )
    point = max(points, key=lambda p: p.steps)  # max keeps the first (the checkpoint) on a tie
    args = yaml.safe_load((folder / "args.yml").read_text())
    budget = int(args["n_timesteps"])
    warm_started = not args.get("warm_start") or (folder / "warm_start.json").is_file()
    if point.steps >= budget and warm_started:
        raise ScriptError(f"{where}: the run is done ({point.steps} of {budget} steps)")
    return point


def _appending_csv(path: Path, steps: int) -> Any:
    """SB3's CSV output format, continuing the log ``path`` of a run resumed at ``steps``.

    The rows logged after ``steps`` (their :data:`LOGGED_STEPS`: a run that went on past its
    last checkpoint and crashed; that training is lost) and a row cut short are dropped; new
    rows follow the old ones under the old header (SB3's own format truncates the file).
    """
    from stable_baselines3.common.logger import CSVOutputFormat

    class AppendingCSV(CSVOutputFormat):
        """:class:`CSVOutputFormat` on an existing log."""

        def __init__(self, filename: Path) -> None:
            rows = list(csv.reader(filename.open(newline=""))) if filename.is_file() else []
            if not rows:
                super().__init__(str(filename))
                return
            keys = rows[0]
            at = keys.index(LOGGED_STEPS) if LOGGED_STEPS in keys else None

            def kept(row: list[str]) -> bool:
                if len(row) != len(keys):
                    return False
                try:
                    return at is None or float(row[at]) <= steps
                except ValueError:  # not logged in this row
                    return True

            text = io.StringIO()
            csv.writer(text, lineterminator="\n").writerows([keys, *filter(kept, rows[1:])])
            atomic_write(filename, lambda f: f.write(text.getvalue().encode()))
            self.file = open(filename, "r+")  # noqa: SIM115 (closed by close())
            self.file.seek(0, os.SEEK_END)
            self.keys = keys
            self.separator, self.quotechar = ",", '"'

    return AppendingCSV(path)


def _logger(folder: Path, verbose: int, resumed_at: int | None) -> Any:
    """The run's SB3 logger: stdout (``verbose``), ``progress.csv``, TensorBoard.

    A resumed run (``resumed_at``: its step count) continues ``progress.csv``
    (:func:`_appending_csv`) instead of rewriting it.
    """
    from stable_baselines3.common.logger import Logger, configure, make_output_format

    names = ["stdout", "csv", "tensorboard"] if verbose else ["csv", "tensorboard"]
    if resumed_at is None:
        return configure(str(folder), names)
    formats = [
        _appending_csv(folder / "progress.csv", resumed_at)
        if name == "csv"
        else make_output_format(name, str(folder))
        for name in names
    ]
    return Logger(str(folder), formats)


def _monitor(venv: Any, path: Path, resumed_wall_s: float | None) -> Any:
    """SB3's ``VecMonitor`` writing ``path``; for a resumed run, appending, its times going on."""
    from stable_baselines3.common.monitor import ResultsWriter
    from stable_baselines3.common.vec_env import VecMonitor

    if resumed_wall_s is None or not path.is_file():
        return VecMonitor(venv, filename=str(path))
    monitor = VecMonitor(venv)
    monitor.t_start -= resumed_wall_s
    monitor.results_writer = ResultsWriter(
        str(path), header={"t_start": monitor.t_start}, override_existing=False
    )
    return monitor


def _load(cls: type, point: ResumePoint, venv: Any, seed: int, verbose: int) -> Any:
    """``point``'s model on ``venv``: statistics and buffer restored, reseeded ``seed + steps``."""
    if point.vecnormalize is not None:
        normalize = _vec_normalize(venv)
        if normalize is not None:
            with open(point.vecnormalize, "rb") as f:
                saved = pickle.load(f)
            normalize.obs_rms, normalize.ret_rms = saved.obs_rms, saved.ret_rms
    model = cls.load(point.model, env=venv, device="cpu", verbose=verbose)
    model.set_random_seed(seed + point.steps)
    if hasattr(model, "load_replay_buffer"):
        if point.replay_buffer is not None:
            model.load_replay_buffer(point.replay_buffer)
        else:
            print(
                f"agents/train.py: {point.model} holds no replay buffer; it refills from empty",
                file=sys.stderr,
            )
    return model


def _vec_normalize(venv: Any) -> Any:
    from stable_baselines3.common.vec_env import unwrap_vec_normalize

    return unwrap_vec_normalize(venv)


# -- training ----------------------------------------------------------------------------------
def train(
    spec: RunSpec,
    seed: int,
    log_folder: Path | str = "runs",
    progress: bool = False,
    threads: int = 1,
    numba_threads: int = 1,
    command: str | None = None,
    verbose: int = 1,
    warm_start: str | None = None,
    save_freq: int | None = None,
) -> Path:
    """Train one run and write its folder (see the module docstring); return the folder.

    Args:
        spec: what to train.
        seed: model seed; sub-env ``b`` of the training env is seeded ``seed + b``.
        log_folder: parent of the run folders.
        progress: show SB3's progress bar.
        threads: torch's intra-op threads (1 suits a shared 2-core machine).
        numba_threads: threads of the physics kernels (see :func:`limit_threads`).
        command: the command line to record (default: this process's).
        verbose: SB3 verbosity (1: print the logger's tables).
        warm_start: a teacher of :data:`agents.warm_start.TEACHERS`: the policy is first fit
            to its demonstrations (:func:`warm_start_model`); PPO only.
        save_freq: write a checkpoint every this many steps (:func:`write_checkpoint`); None:
            none.

    Raises:
        TrainingInterrupted: Ctrl-C; the model so far is saved and the folder says so.
    """
    cls = algorithm_class(spec.algo)
    folder = run_folder(Path(log_folder), spec, seed)
    folder.mkdir(parents=True)
    (folder / "config.yml").write_text(yaml.safe_dump(spec.to_yaml_dict(), sort_keys=False))
    args = {
        "algo": spec.algo,
        "env": spec.env_id,
        "seed": seed,
        "n_timesteps": spec.n_timesteps,
        "env_kwargs": spec.env_kwargs,
        "threads": threads,
        "numba_threads": numba_threads,
        "warm_start": warm_start,
        "save_freq": save_freq,
    }
    (folder / "args.yml").write_text(yaml.safe_dump(args, sort_keys=False))
    (folder / "command.txt").write_text((command or shlex.join(sys.argv)) + "\n")
    (folder / "versions.yml").write_text(yaml.safe_dump(versions(), sort_keys=False))
    cited = run_provenance(spec.env_id, spec.env_kwargs)
    (folder / PROVENANCE_FILE).write_text(json.dumps(cited, indent=2) + "\n")
    return _learn(
        cls,
        folder,
        spec,
        seed,
        point=None,
        progress=progress,
        threads=threads,
        numba_threads=numba_threads,
        verbose=verbose,
        warm_start=warm_start,
        save_freq=save_freq,
    )


def resume(
    point: ResumePoint | Path | str,
    progress: bool = False,
    threads: int | None = None,
    numba_threads: int | None = None,
    command: str | None = None,
    verbose: int = 1,
    save_freq: int | None = None,
) -> Path:
    """Continue a run folder from ``point`` (:func:`resume_point`) to its budget; return it.

    The run's own settings (``config.yml``: the entry and its env arguments; ``args.yml``: the
    algorithm, seed, budget, warm start) are kept; the model is loaded with its optimizer state
    and step count, learning goes on without resetting it (``reset_num_timesteps=False``), and
    ``progress.csv``, ``monitor.csv``, ``command.txt`` and ``timing.json`` are continued.
    ``status.txt`` ends with ``(resumed from M steps)``, and ``provenance.json`` gets the
    version and commit of the resume.

    Args:
        point: where to resume, or the run folder (its :func:`resume_point`).
        progress: show SB3's progress bar.
        threads: torch's threads; None: the run's own.
        numba_threads: the physics kernels' threads; None: the run's own.
        command: the command line to record (default: this process's).
        verbose: SB3 verbosity (1: print the logger's tables).
        save_freq: steps between checkpoints; None: the run's own (none if it had none).

    Raises:
        ScriptError: the folder has nothing to resume (:func:`resume_point`).
        TrainingInterrupted: Ctrl-C, as :func:`train`.
    """
    if not isinstance(point, ResumePoint):
        point = resume_point(point)
    folder = point.folder
    args = yaml.safe_load((folder / "args.yml").read_text())
    spec = load_hyperparams(args["algo"], args["env"], folder / "config.yml")
    with open(folder / "command.txt", "a") as f:
        f.write((command or shlex.join(sys.argv)) + "\n")
    cited_file = folder / PROVENANCE_FILE
    cited = json.loads(cited_file.read_text()) if cited_file.is_file() else {}
    now = run_provenance(spec.env_id, spec.env_kwargs)
    resumes = [*cited.get("resumes", []), {"from_steps": point.steps, **now}]
    cited_file.write_text(json.dumps({**cited, "resumes": resumes}, indent=2) + "\n")
    threads = int(args.get("threads", 1)) if threads is None else threads
    numba_threads = int(args.get("numba_threads", 1)) if numba_threads is None else numba_threads
    return _learn(
        algorithm_class(spec.algo),
        folder,
        spec,
        int(args["seed"]),
        point=point,
        progress=progress,
        threads=threads,
        numba_threads=numba_threads,
        verbose=verbose,
        warm_start=args.get("warm_start"),
        save_freq=args.get("save_freq") if save_freq is None else save_freq,
    )


def _learn(
    cls: type,
    folder: Path,
    spec: RunSpec,
    seed: int,
    *,
    point: ResumePoint | None,
    progress: bool,
    threads: int,
    numba_threads: int,
    verbose: int,
    warm_start: str | None,
    save_freq: int | None,
) -> Path:
    """Build the env and the model (new, or ``point``'s), learn to the budget, save, report.

    The arguments are :func:`train`'s; ``point`` None trains a new model. Whatever happens the
    folder's ``status.txt`` says it: done, interrupted (the model saved; then
    :class:`TrainingInterrupted` is raised) or failed (the error re-raised).
    """
    from cilia_envs.envs.sb3 import make_sb3_vec_env

    limit_threads(threads, numba_threads)
    before = (point.wall_s, point.env_s) if point is not None else (0.0, 0.0)
    timed = _timed_vec_env(
        make_sb3_vec_env(spec.env_id, spec.n_envs, seed, monitor=False, **spec.env_kwargs),
        seconds=before[1],
    )
    venv = _monitor(
        spec.wrap(timed), folder / "monitor.csv", before[0] if point is not None else None
    )
    if point is None:
        model = cls(spec.policy, venv, seed=seed, verbose=verbose, device="cpu", **spec.algo_kwargs)
    else:
        model = _load(cls, point, venv, seed, verbose)
    model.set_logger(_logger(folder, verbose, point.steps if point is not None else None))
    start = time.perf_counter()

    def clock() -> dict[str, float]:
        return {"wall_s": before[0] + time.perf_counter() - start, "env_s": timed.seconds}

    callback = None if not save_freq else _checkpoint_callback(folder, save_freq, clock)
    status = "done"
    try:
        if warm_start is not None and not (folder / "warm_start.json").is_file():
            report = warm_start_model(model, spec, warm_start, seed)
            (folder / "warm_start.json").write_text(json.dumps(report, indent=2) + "\n")
        remaining = spec.n_timesteps - int(model.num_timesteps)
        if remaining > 0:
            model.learn(
                remaining,
                callback=callback,
                progress_bar=progress,
                reset_num_timesteps=point is None,
            )
    except KeyboardInterrupt:  # Ctrl-C: keep what was learned, say so
        status = "interrupted"
    except BaseException as err:
        (folder / STATUS_FILE).write_text(f"failed: {type(err).__name__}: {err}\n")
        raise
    times = clock()
    save_model(model, folder)
    steps = int(model.num_timesteps)
    timing = {
        **times,
        "env_fraction": times["env_s"] / max(times["wall_s"], 1e-12),
        "timesteps": steps,
        "steps_per_s": steps / max(times["wall_s"], 1e-12),
    }
    if point is not None:
        timing["resumed_from"] = point.steps
    (folder / "timing.json").write_text(json.dumps(timing, indent=2) + "\n")
    resumed = f" (resumed from {point.steps} steps)" if point is not None else ""
    (folder / STATUS_FILE).write_text(f"{status} after {steps} steps{resumed}\n")
    venv.close()
    if status == "interrupted":
        raise TrainingInterrupted(folder, steps)
    return folder


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C during training: the model so far is saved in ``folder`` (``status.txt`` says so)."""

    def __init__(self, folder: Path, steps: int) -> None:
        super().__init__(
            f"interrupted after {steps} steps; the model so far: {folder}/model.zip "
            f"(agents/train.py --resume {folder} continues it)"
        )
        self.folder = folder


def warm_start_model(model: Any, spec: RunSpec, teacher: str, seed: int) -> dict[str, Any]:
    """Fit ``model`` to one episode of ``teacher`` on 64 sub-envs; return what was done.

    The demonstrations are seeded ``DEMO_SEED + 1000 seed`` (away from the evaluation's and the
    training's seeds) and built with the entry's :class:`~agents.wrappers.ActionRepeat`
    settings and ``gamma``, so the clone sees what the trained policy will.
    """
    from agents.warm_start import TEACHERS, clone, collect

    if teacher not in TEACHERS:
        raise ValueError(f"warm_start must be one of {sorted(TEACHERS)}, got {teacher!r}")
    if spec.algo != "ppo":
        raise ValueError(f"warm_start needs --algo ppo, got {spec.algo!r}")
    repeat, observe_action, observe_mode = action_repeat_of(spec.to_yaml_dict()[spec.env_id])
    demo_seed = DEMO_SEED + 1000 * seed
    demos = collect(
        spec.env_id,
        TEACHERS[teacher](),
        env_kwargs=spec.env_kwargs,
        repeat=repeat,
        observe_action=observe_action,
        observe_mode=observe_mode,
        gamma=float(spec.algo_kwargs.get("gamma", 0.99)),
        seed=demo_seed,
    )
    losses = clone(model, demos, seed=seed)
    return {
        "teacher": teacher,
        "demo_seed": demo_seed,
        "decisions": len(demos.actions),
        "teacher_reward_per_step": demos.mean_reward_per_step,
        **losses,
    }


def build_parser() -> argparse.ArgumentParser:
    """The script's arguments (the zoo's names where it has them)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--algo", choices=ALGOS, help="required unless --resume")
    p.add_argument(
        "--env", help="registered env id, e.g. CiliaWalker2D-v0 (required unless --resume)"
    )
    p.add_argument("--env-kwargs", nargs="*", metavar="KEY:VALUE", help="env arguments")
    p.add_argument("--conf-file", type=Path, help="hyperparameter file [agents/hyperparams]")
    p.add_argument("-n", "--n-timesteps", type=int, help="override the budget")
    p.add_argument("--seed", type=int, help="[0]")
    p.add_argument("-f", "--log-folder", type=Path, help="parent of the run folders [runs]")
    p.add_argument("--progress", action="store_true", help="show a progress bar")
    p.add_argument("--threads", type=int, help="torch threads [1; --resume: the run's]")
    p.add_argument(
        "--numba-threads", type=int, help="physics kernel threads [1; --resume: the run's]"
    )
    p.add_argument("--quiet", action="store_true", help="do not print the logger's tables")
    p.add_argument(
        "--warm-start",
        metavar="TEACHER",
        help="fit the policy to a baseline's demonstrations first (shake-while-wrong; PPO)",
    )
    p.add_argument(
        "--save-freq",
        type=int,
        metavar="N",
        help="write a checkpoint every N env steps [none; --resume: the run's]",
    )
    p.add_argument(
        "--resume",
        type=Path,
        metavar="RUN_FOLDER",
        help="continue this run from its last checkpoint or model.zip, to its budget",
    )
    add_debug_option(p)
    return p


def _check_numbers(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Refuse a budget, thread count or checkpoint frequency out of range (argparse's way)."""
    if args.n_timesteps is not None and args.n_timesteps < (0 if args.warm_start else 1):
        least = "0 (with --warm-start: the clone alone)" if args.warm_start else "1"
        parser.error(f"-n/--n-timesteps must be at least {least}, got {args.n_timesteps}")
    for name in ("threads", "numba_threads", "save_freq"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {value}")


def main(argv: Sequence[str] | None = None) -> Path:
    """Parse ``argv``, train (or resume), print and return the run folder.

    Everything is checked before a run folder is made or changed: a bad number exits through
    argparse (status 2, with the usage); a bad env id, hyperparameter file, log folder or
    resume folder raises :class:`~agents.script_errors.ScriptError` (one line and status 2 from
    the script, :func:`~agents.script_errors.run_main`). Ctrl-C saves the model so far, marks
    the folder ``interrupted`` and raises :class:`TrainingInterrupted` (one line and status
    130 from the script).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    _check_numbers(parser, args)
    command = shlex.join(["python", "agents/train.py", *(sys.argv[1:] if argv is None else argv)])
    verbose = 0 if args.quiet else 1
    if args.resume is not None:
        given = [option for name, option in RUN_OPTIONS.items() if getattr(args, name) is not None]
        if given:
            parser.error(f"--resume trains with the run's own settings; drop {', '.join(given)}")
        point = resume_point(args.resume)
        folder = resume(
            point,
            args.progress,
            args.threads,
            args.numba_threads,
            command,
            verbose,
            args.save_freq,
        )
    else:
        if args.algo is None or args.env is None:
            parser.error("--algo and --env are required (or --resume RUN_FOLDER)")
        spec = load_spec(
            args.algo,
            args.env,
            args.conf_file,
            parse_env_kwargs(args.env_kwargs),
            args.n_timesteps,
        )
        check_env_kwargs(spec.env_id, spec.env_kwargs)
        log_folder = args.log_folder if args.log_folder is not None else Path("runs")
        check_output_folder(log_folder, "-f/--log-folder")
        try:  # the last check: a folder the OS refuses in spite of its permissions (/proc)
            log_folder.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            reason = os_error_reason(err)
            raise ScriptError(f"-f/--log-folder {log_folder}: cannot be made ({reason})") from None
        folder = train(
            spec,
            0 if args.seed is None else args.seed,
            log_folder,
            args.progress,
            1 if args.threads is None else args.threads,
            1 if args.numba_threads is None else args.numba_threads,
            command,
            verbose=verbose,
            warm_start=args.warm_start,
            save_freq=args.save_freq,
        )
    print(folder)
    return folder


if __name__ == "__main__":
    sys.exit(run_main(main, "agents/train.py"))
