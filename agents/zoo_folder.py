r"""Lay out run folders of :mod:`agents.train` the way rl-baselines3-zoo's scripts read them.

``rl_zoo3.enjoy`` (and ``record_video``) load ``<folder>/<algo>/<env>_<exp id>/<env>.zip`` with
the hyperparameters in ``.../<env>/config.yml`` and the arguments in ``.../<env>/args.yml``; a
run folder (``agents/models/<env>/<algo>_seed<k>/`` for the committed ones) keeps ``model.zip``,
``config.yml`` (zoo hyperparameter-file format, keyed by env id) and ``args.yml``. This script
copies the latter into the former, numbering the experiments of each algorithm and env from 1::

    PYTHONPATH=. python agents/zoo_folder.py agents/models/CiliaWalker2D-v0/ppo_seed0 --out zoo
    python -m rl_zoo3.enjoy --gym-packages cilia_envs --env CiliaWalker2D-v0 --algo ppo \
        -f zoo --exp-id 1 -n 6000 --no-render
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

#: Files a run folder must hold.
RUN_FILES = ("model.zip", "config.yml", "args.yml")


def read_run(run: Path) -> tuple[dict, dict]:
    """A run folder's ``args.yml`` and hyperparameters (the ``config.yml`` entry of its env)."""
    missing = [name for name in RUN_FILES if not (run / name).is_file()]
    if missing:
        raise FileNotFoundError(f"{run} is not a run folder of agents/train.py: no {missing}")
    args = yaml.safe_load((run / "args.yml").read_text())
    config = yaml.safe_load((run / "config.yml").read_text())
    if args["env"] not in config:
        raise ValueError(f"{run}/config.yml has no entry for {args['env']!r}: {sorted(config)}")
    return args, config[args["env"]]


def zoo_folder(runs: Sequence[Path], out: Path) -> list[Path]:
    """Copy ``runs`` into the zoo's layout under ``out``; return the experiment folders."""
    exp_ids: Counter[tuple[str, str]] = Counter()
    made = []
    for run in map(Path, runs):
        args, hyperparams = read_run(run)
        algo, env = args["algo"], args["env"]
        exp_ids[algo, env] += 1
        log_path = out / algo / f"{env}_{exp_ids[algo, env]}"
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
    args = p.parse_args(argv)
    made = zoo_folder(args.runs, args.out)
    for path in made:
        print(path)
    return made


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
