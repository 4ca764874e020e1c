"""agents/rllib_swarm.py: RLlib PPO with one shared module on swarm_v0 (extra distributed-rl)."""

from __future__ import annotations

import importlib.util
import json
import sys

import numpy as np
import pytest

from agents import rllib_swarm
from cilia_envs import swarm_v0
from cilia_envs.errors import DependencyNotInstalled

HAVE_RLLIB = importlib.util.find_spec("ray") is not None and (
    importlib.util.find_spec("ray.rllib") is not None
)
needs_rllib = pytest.mark.skipif(
    not HAVE_RLLIB,
    reason='ray[rllib] is not installed (the extra: pip install -e ".[distributed-rl]")',
)


def refuse(constant):
    raise ValueError(f"not strict JSON: {constant}")


def test_every_walker_maps_to_the_shared_module():
    assert {rllib_swarm.shared_policy(f"walker_{i}", None) for i in range(10)} == {"shared"}


def test_missing_ray_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    with pytest.raises(DependencyNotInstalled, match=r"cilia-envs\[distributed-rl\]"):
        rllib_swarm.require_ray()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--iterations", "0"], "--iterations must be >= 1"),
        (["--n-walkers", "0"], "--n-walkers must be >= 1"),
        (["--num-env-runners", "-1"], "--num-env-runners must be >= 0"),
    ],
)
def test_bad_arguments_are_refused(argv, message, capsys):
    with pytest.raises(SystemExit):
        rllib_swarm.parse_args(argv)
    assert message in capsys.readouterr().err


@needs_rllib
def test_one_tiny_iteration_trains_a_policy_that_acts_in_the_env(tmp_path):
    args = rllib_swarm.parse_args(
        [
            "--iterations=1",
            "--n-walkers=2",
            "--env-kwargs",
            "max_cycles:16",
            "--train-batch-size=32",
            "--minibatch-size=16",
            "--num-epochs=1",
            "--num-cpus=2",
            f"--out={tmp_path}",
        ]
    )
    summary = rllib_swarm.train_from_args(args)
    (step,) = summary["progress"]
    assert step["env_steps"] == 32
    assert step["agent_steps"] == 64  # two walkers, both through the one module
    progress = json.loads((tmp_path / "progress.json").read_text(), parse_constant=refuse)
    assert progress == summary["progress"]  # strict JSON: a NaN return would be null
    assert json.loads((tmp_path / "args.json").read_text())["env_kwargs"] == {
        "n_walkers": 2,
        "max_cycles": 16,
    }
    assert (tmp_path / "checkpoint").is_dir()

    module = summary["algo"].get_module(rllib_swarm.SHARED_MODULE)
    env = swarm_v0.parallel_env(n_walkers=2, max_cycles=16)
    obs, _ = env.reset(seed=0)
    total = 0.0
    while env.agents:
        actions = rllib_swarm.deterministic_actions(module, obs)
        assert set(actions) == set(env.possible_agents)
        for a in actions.values():
            assert a.shape == env.action_space("walker_0").shape
            assert np.all(np.isfinite(a))
        obs, rewards, *_ = env.step(actions)
        total += sum(rewards.values())
    assert np.isfinite(total)
    # the deterministic action is the policy's mean: the same observation, the same action
    first, again = (rllib_swarm.deterministic_actions(module, obs) for _ in range(2))
    np.testing.assert_array_equal(again["walker_0"], first["walker_0"])
