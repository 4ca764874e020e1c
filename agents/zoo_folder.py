r"""Lay out run folders of :mod:`agents.train` the way rl-baselines3-zoo's scripts read them.

``rl_zoo3.enjoy`` (and ``record_video``) load ``<folder>/<algo>/<env>_<exp id>/<env>.zip`` with
the hyperparameters in ``.../<env>/config.yml`` and the arguments in ``.../<env>/args.yml``; a
run folder (``agents/models/<env>/<algo>_seed<k>/`` for the committed ones) keeps ``model.zip``,
``config.yml`` (zoo hyperparameter-file format, keyed by env id) and ``args.yml``. This script
copies the latter into the former, numbering the experiments of each algorithm and env from 1::

    PYTHONPATH=. python agents/zoo_folder.py agents/models/CiliaWalker2D-v0/ppo_seed0 --out zoo
    python -m rl_zoo3.enjoy --gym-packages cilia_envs --env CiliaWalker2D-v0 --algo ppo \
        -f zoo --exp-id 1 -n 6000 --no-render

A wrong argument (a folder that is no finished run of ``agents/train.py``, an ``--out`` that
cannot be written or already holds an experiment of the same number) is one line on stderr and
exit status 2, before anything is copied; ``--debug`` shows the traceback
(:mod:`agents.script_errors`).
"""

from __future__ import annotations

import argparse
import shutil
import sys
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import yaml

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.run_spec import trained_env_kwargs
from agents.script_errors import (
    ScriptError,
    add_debug_option,
    check_output_folder,
    check_run_folder,
    run_main,
)

#: Files a run folder must hold.
RUN_FILES = ("model.zip", "config.yml", "args.yml")
#: How a refusal names a run folder (the positional argument).
RUN_OPTION = "RUN"


def _read_yaml(path: Path) -> object:
    """``path`` parsed as YAML; a ``ScriptError`` naming it if it cannot be read or parsed."""
    try:
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        what = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ScriptError(f"{RUN_OPTION} {path.parent}: cannot read {path.name} ({what})") from err


def read_run(run: Path) -> tuple[dict, dict]:
    """A run folder's ``args.yml`` and hyperparameters (the ``config.yml`` entry of its env).

    Raises:
        ScriptError: ``"RUN <path>: <what is wrong>"``: no such folder, no finished run (no
            ``model.zip``), a run of ``agents/train_swarm.py`` or another folder (no
            ``config.yml`` and ``args.yml`` of ``agents/train.py``), files that are not its
            YAML records.
    """
    run = check_run_folder(run, RUN_OPTION)
    missing = [name for name in RUN_FILES if not (run / name).is_file()]
    if missing:
        raise ScriptError(
            f"{RUN_OPTION} {run}: not a run folder of agents/train.py (no {', '.join(missing)}; "
            f"it needs {', '.join(RUN_FILES)})"
        )
    args = _read_yaml(run / "args.yml")
    config = _read_yaml(run / "config.yml")
    if not isinstance(args, dict) or not {"algo", "env", "seed"} <= set(args):
        raise ScriptError(f"{RUN_OPTION} {run}: args.yml does not name the run's algo, env, seed")
    if not isinstance(config, dict) or args["env"] not in config:
        entries = sorted(config) if isinstance(config, dict) else []
        raise ScriptError(
            f"{RUN_OPTION} {run}: config.yml has no entry for {args['env']!r} (it has {entries})"
        )
    return args, config[args["env"]]


def zoo_folder(runs: Sequence[Path], out: Path) -> list[Path]:
    """Copy ``runs`` into the zoo's layout under ``out``; return the experiment folders.

    Every run and ``out`` are checked before anything is copied.

    Raises:
        ScriptError: a run refused by :func:`read_run`; an ``out`` that cannot be written
            (:func:`~agents.script_errors.check_output_folder`) or already holds an
            experiment folder this would make.
    """
    read = [(Path(run), *read_run(Path(run))) for run in runs]
    check_output_folder(out, "--out")
    exp_ids: Counter[tuple[str, str]] = Counter()
    planned = []
    for run, args, hyperparams in read:
        algo, env = args["algo"], args["env"]
        exp_ids[algo, env] += 1
        log_path = out / algo / f"{env}_{exp_ids[algo, env]}"
        if log_path.exists():
            raise ScriptError(
                f"--out {out}: {log_path} exists already (experiments are numbered from 1); "
                "give a new or empty --out"
            )
        planned.append((run, args, hyperparams, log_path))
    made = []
    for run, args, hyperparams, log_path in planned:
        algo, env = args["algo"], args["env"]
        saved = log_path / env
        saved.mkdir(parents=True, exist_ok=False)
        shutil.copyfile(run / "model.zip", log_path / f"{env}.zip")
        (saved / "config.yml").write_text(yaml.safe_dump(hyperparams))
        zoo_args = {
            "algo": algo,
            "env": env,
            "seed": args["seed"],
            "env_kwargs": trained_env_kwargs(run),  # with the defaults of its release
        }
        (saved / "args.yml").write_text(yaml.safe_dump(zoo_args))
        made.append(log_path)
    return made


def main(argv: Sequence[str] | None = None) -> list[Path]:
    """Parse ``argv`` and lay out the runs."""
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument(
        "runs", nargs="+", type=Path, help="run folders (model.zip, config.yml, args.yml)"
    )
    p.add_argument("--out", type=Path, required=True, help="the zoo's log folder (-f)")
    add_debug_option(p)
    args = p.parse_args(argv)
    made = zoo_folder(args.runs, args.out)
    for path in made:
        print(path)
    return made


if __name__ == "__main__":
    sys.exit(run_main(main, "agents/zoo_folder.py"))
