"""The committed from-scratch 2D policies load and play in a plain ``gym.make`` env."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import cilia_envs  # noqa: F401 (registers the envs)

MODELS = Path(__file__).resolve().parents[2] / "agents" / "models" / "CiliaWalker2D-v0"
RUNS = sorted(MODELS.glob("ppo_levels_seed*"))
#: the recipe at three times the budget (docs/agents.md, "Beyond the rule")
LONG_RUNS = sorted(MODELS.glob("ppo_levels_3e6_seed*"))


@pytest.mark.parametrize(
    ("runs", "prefix", "budget"),
    [(RUNS, "ppo_levels_seed", 1_000_000), (LONG_RUNS, "ppo_levels_3e6_seed", 3_000_000)],
)
def test_three_from_scratch_seeds_are_committed_with_their_records(runs, prefix, budget):
    assert [run.name for run in runs] == [f"{prefix}{s}" for s in range(3)]
    recipe = yaml.safe_load((MODELS.parents[1] / "hyperparams" / "ppo.yml").read_text())
    for seed, run in enumerate(runs):
        args = yaml.safe_load((run / "args.yml").read_text())
        assert args["warm_start"] is None  # from scratch: no teacher
        assert args["seed"] == seed
        assert args["env_kwargs"] == recipe["CiliaWalker2D-v0"]["env_kwargs"]
        assert args["n_timesteps"] == budget
        assert yaml.safe_load((run / "versions.yml").read_text())["cilia_envs"] == "0.3.0"


def test_the_docs_snippet_plays_a_committed_policy():
    ppo = pytest.importorskip("stable_baselines3").PPO
    trained = yaml.safe_load((RUNS[0] / "args.yml").read_text())["env_kwargs"]
    env = gym.make("CiliaWalker2D-v0", **trained)
    model = ppo.load(RUNS[0] / "model.zip", device="cpu")
    assert model.observation_space == env.observation_space
    obs, info = env.reset(seed=1_000_000)
    gammas = set()
    for _ in range(60):
        action, _ = model.predict(obs, deterministic=True)
        obs, _reward, terminated, truncated, info = env.step(action)
        gammas.add(info["gamma"])
        assert not terminated
        assert not truncated
    assert all(np.isclose(g, trained["gamma_levels"]).any() for g in gammas)  # levels only
