"""Train PPO or SAC on a walker env's native vector env (through the SB3 ``VecEnv`` adapter).

Usage (from the repository root)::

    PYTHONPATH=. python agents/train.py --algo ppo --env CiliaWalker2D-v0 \
        [--env-kwargs nudges:True] [--n-timesteps 400000] [--seed 0] [--progress]

Hyperparameters come from ``agents/hyperparams/<algo>.yml`` (rl-baselines3-zoo format). Each run
gets a folder ``<log-folder>/<algo>/<env>[_<env kwargs>]_seed<seed>[_<k>]`` with

* ``config.yml`` (the entry as trained, zoo format), ``args.yml``, ``command.txt``,
  ``versions.yml`` (Python, packages, git commit, machine);
* ``progress.csv`` and TensorBoard event files (``tensorboard --logdir <folder>``), the SB3
  logger's output (also printed while training; ``--progress`` adds a progress bar);
* ``monitor.csv`` (every training episode's return and length);
* ``warm_start.json`` with ``--warm-start TEACHER`` (the demonstrations' seed and size, the
  teacher's reward per step, the clone's losses; :mod:`agents.warm_start`);
* ``model.zip`` (the final model) and ``timing.json`` (wall time, time inside the env, the env's
  fraction of it).

Seeds: the model and sub-env ``b`` of the training env use ``seed`` and ``seed + b``.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import yaml

from agents.run_spec import RunSpec, load_hyperparams, parse_env_kwargs
from agents.wrappers import action_repeat_of
from cilia_envs.errors import DependencyNotInstalled

#: The run folder's last word: "done ...", "interrupted ..." (the model so far is saved) or
#: "failed: ..." (the error; no model).
STATUS_FILE = "status.txt"
#: Algorithms this script trains, by the zoo's names.
ALGOS = ("ppo", "sac")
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


def algorithm_class(algo: str) -> type:
    """The SB3 class of ``algo``; :class:`DependencyNotInstalled` without the ``rl`` extra."""
    try:
        import stable_baselines3
    except ImportError as err:
        raise DependencyNotInstalled("stable-baselines3", "rl") from err
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    return getattr(stable_baselines3, algo.upper())


def limit_threads(torch_threads: int | None = None, numba_threads: int = 1) -> None:
    """Set torch's (when installed) and numba's thread counts.

    numba's parallel kernels wait for every worker thread at each call; on a loaded shared
    machine a descheduled worker stalls the whole batch, and one thread measured 4x faster at
    32 sub-envs and 18x at 2 (2D walker, load average 10 on 2 cores).
    """
    import numba

    numba.set_num_threads(min(numba_threads, numba.config.NUMBA_NUM_THREADS))
    if torch_threads is None:
        return
    try:
        import torch
    except ImportError:  # baselines-only evaluation runs without the rl extra
        return
    torch.set_num_threads(torch_threads)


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


def _timed_vec_env(venv: Any) -> Any:
    """Wrap an SB3 ``VecEnv`` so that it adds up the seconds spent in ``reset``/``step_wait``."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class TimedVecEnv(VecEnvWrapper):
        """Accumulates the env's own time in :attr:`seconds`."""

        def __init__(self, inner: Any) -> None:
            super().__init__(inner)
            self.seconds = 0.0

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
    """
    cls = algorithm_class(spec.algo)
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecMonitor

    from cilia_envs.envs.sb3 import make_sb3_vec_env

    limit_threads(threads, numba_threads)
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
    }
    (folder / "args.yml").write_text(yaml.safe_dump(args, sort_keys=False))
    (folder / "command.txt").write_text((command or shlex.join(sys.argv)) + "\n")
    (folder / "versions.yml").write_text(yaml.safe_dump(versions(), sort_keys=False))

    timed = _timed_vec_env(
        make_sb3_vec_env(spec.env_id, spec.n_envs, seed, monitor=False, **spec.env_kwargs)
    )
    venv = VecMonitor(spec.wrap(timed), filename=str(folder / "monitor.csv"))
    model = cls(spec.policy, venv, seed=seed, verbose=verbose, device="cpu", **spec.algo_kwargs)
    model.set_logger(
        configure(
            str(folder), ["stdout", "csv", "tensorboard"] if verbose else ["csv", "tensorboard"]
        )
    )
    start = time.perf_counter()
    status = "done"
    try:
        if warm_start is not None:
            report = warm_start_model(model, spec, warm_start, seed)
            (folder / "warm_start.json").write_text(json.dumps(report, indent=2) + "\n")
        if spec.n_timesteps > 0:
            model.learn(spec.n_timesteps, progress_bar=progress)
    except KeyboardInterrupt:  # Ctrl-C: keep what was learned, say so
        status = "interrupted"
    except BaseException as err:
        (folder / STATUS_FILE).write_text(f"failed: {type(err).__name__}: {err}\n")
        raise
    wall = time.perf_counter() - start
    model.save(folder / "model.zip")
    timing = {
        "wall_s": wall,
        "env_s": timed.seconds,
        "env_fraction": timed.seconds / max(wall, 1e-12),
        "timesteps": int(model.num_timesteps),
        "steps_per_s": model.num_timesteps / max(wall, 1e-12),
    }
    (folder / "timing.json").write_text(json.dumps(timing, indent=2) + "\n")
    (folder / STATUS_FILE).write_text(f"{status} after {int(model.num_timesteps)} steps\n")
    venv.close()
    if status == "interrupted":
        raise TrainingInterrupted(folder, int(model.num_timesteps))
    return folder


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C during training: the model so far is saved in ``folder`` (``status.txt`` says so)."""

    def __init__(self, folder: Path, steps: int) -> None:
        super().__init__(f"interrupted after {steps} steps; the model so far: {folder}/model.zip")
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
    p.add_argument("--algo", choices=ALGOS, required=True)
    p.add_argument("--env", required=True, help="registered env id, e.g. CiliaWalker2D-v0")
    p.add_argument("--env-kwargs", nargs="*", metavar="KEY:VALUE", help="env arguments")
    p.add_argument("--conf-file", type=Path, help="hyperparameter file [agents/hyperparams]")
    p.add_argument("-n", "--n-timesteps", type=int, help="override the budget")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("-f", "--log-folder", type=Path, default=Path("runs"))
    p.add_argument("--progress", action="store_true", help="show a progress bar")
    p.add_argument("--threads", type=int, default=1, help="torch threads [1]")
    p.add_argument("--numba-threads", type=int, default=1, help="physics kernel threads [1]")
    p.add_argument("--quiet", action="store_true", help="do not print the logger's tables")
    p.add_argument(
        "--warm-start",
        metavar="TEACHER",
        help="fit the policy to a baseline's demonstrations first (shake-while-wrong; PPO)",
    )
    return p


def main(argv: Sequence[str] | None = None) -> Path:
    """Parse ``argv``, train, print and return the run folder.

    Arguments are checked before a run folder is made (a bad one exits with status 2 and a
    one-line message); Ctrl-C saves the model so far, marks the folder ``interrupted`` and
    exits with status 130 after one line.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.n_timesteps is not None and args.n_timesteps < (0 if args.warm_start else 1):
        least = "0 (with --warm-start: the clone alone)" if args.warm_start else "1"
        parser.error(f"-n/--n-timesteps must be at least {least}, got {args.n_timesteps}")
    for name in ("threads", "numba_threads"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    spec = load_hyperparams(
        args.algo, args.env, args.conf_file, parse_env_kwargs(args.env_kwargs), args.n_timesteps
    )
    command = shlex.join(["python", "agents/train.py", *(sys.argv[1:] if argv is None else argv)])
    folder = train(
        spec,
        args.seed,
        args.log_folder,
        args.progress,
        args.threads,
        args.numba_threads,
        command,
        verbose=0 if args.quiet else 1,
        warm_start=args.warm_start,
    )
    print(folder)
    return folder


if __name__ == "__main__":
    try:
        main()
    except TrainingInterrupted as stop:
        print(f"agents/train.py: {stop}", file=sys.stderr)
        sys.exit(130)
