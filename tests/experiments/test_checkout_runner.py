"""experiments/checkout_runner.py: an env of another checkout stepped in a worker process."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from experiments import checkout_runner as cr

ROOT = Path(cr.__file__).resolve().parents[1]
SMALL = {"n_walkers": 2, "max_cycles": 3}


def test_the_worker_steps_the_package_of_the_checkout_it_is_given_across_resets():
    runner = cr.CheckoutRunner(ROOT, "swarm_v0", SMALL)
    try:
        assert Path(runner.package_file).resolve() == ROOT / "cilia_envs" / "__init__.py"
        runner(7)  # three episodes of 3 steps: the worker resets the ended ones
        runner(1)
    finally:
        runner.close()
    assert runner._process.returncode == 0


def test_a_worker_that_fails_is_an_error_naming_it():
    with pytest.raises(RuntimeError, match="n_walkers must be an integer >= 1"):
        cr.CheckoutRunner(ROOT, "swarm_v0", {"n_walkers": 0})
    runner = cr.CheckoutRunner(ROOT, "swarm_v0", SMALL)
    try:
        with pytest.raises(RuntimeError, match="invalid literal"):
            runner._ask("many")
    finally:
        runner.close()


def test_the_in_process_runner_is_the_workers_and_steps_a_gymnasium_env():
    run = cr.step_runner("CiliaSwarm-v0", {"n_walkers": 2, "max_episode_steps": 2})
    run(5)  # ends and resets twice
    run = cr.step_runner("swarm_v0", SMALL)
    run(4)


def test_checkout_makes_a_worktree_of_the_commit_and_removes_it():
    head = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True
    )
    if head.returncode != 0:
        pytest.skip("not a git checkout")
    with cr.checkout("HEAD") as tree:
        assert (tree / "cilia_envs" / "__init__.py").is_file()
        listed = subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "list"], capture_output=True, text=True
        ).stdout
        assert str(tree) in listed
    assert not tree.exists()
    assert (
        str(tree)
        not in subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "list"], capture_output=True, text=True
        ).stdout
    )


def test_the_swarm_benchmark_takes_the_checkout_as_its_baseline():
    sys.path.insert(0, str(ROOT / "experiments"))
    import bench_swarm

    rows = bench_swarm.env_rates(repeats=1, calls=2, against=ROOT)
    labels = [r["engine"] for r in rows if r["env"] == "swarm_v0"]
    assert labels == [f"checkout {ROOT.name} (its defaults)", *bench_swarm.ENV_ENGINES]
    assert rows[0]["ratio_to_before"] == 1.0
    assert all(r["env_steps_per_s"] > 0 for r in rows)
