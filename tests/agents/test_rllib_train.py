"""agents/rllib_train.py: RLlib PPO on any Gymnasium id of the package (extra distributed-rl).

The argument checks, the hyperparameter mapping and the strict JSON writer run without ray (the
normal suite); the tiny training run needs the extra (CI's RLlib line).
"""

from __future__ import annotations

import importlib.util
import json
import math
import sys

import gymnasium as gym
import numpy as np
import pytest

from agents import rllib_common, rllib_train
from agents.run_spec import HYPERPARAMS_DIR, RunSpec, read_file
from cilia_envs.errors import DependencyNotInstalled

HAVE_RLLIB = importlib.util.find_spec("ray") is not None and (
    importlib.util.find_spec("ray.rllib") is not None
)
needs_rllib = pytest.mark.skipif(
    not HAVE_RLLIB,
    reason='ray[rllib] is not installed (the extra: pip install -e ".[distributed-rl]")',
)
#: The from-scratch 2D recipe's env options (agents/hyperparams/ppo.yml).
#: The 2D entry of agents/hyperparams/ppo.yml, as the scripts read it.
ENTRY_2D = read_file(HYPERPARAMS_DIR / "ppo.yml")["CiliaWalker2D-v0"]
RECIPE_2D = {
    "gamma_levels": [0.0, 1.1, 2.0, 3.0, 4.5, 6.0],
    "decision_steps": 10,
    "max_episode_steps": 600,
}


def strict_loads(text: str):
    """``json.loads`` that refuses the bare NaN / Infinity Python's json writes by default."""

    def refuse(constant: str):
        raise ValueError(f"not strict JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


def spec(**algo_kwargs) -> RunSpec:
    return RunSpec("ppo", "CiliaWalker1D-v0", n_envs=4, n_timesteps=1000, algo_kwargs=algo_kwargs)


def test_the_2d_recipe_maps_to_rllib():
    recipe = rllib_train.load_recipe("CiliaWalker2D-v0")
    assert recipe.source == "agents/hyperparams/ppo.yml"
    assert recipe.env_kwargs == RECIPE_2D
    assert recipe.training == {
        "gamma": ENTRY_2D["gamma"],  # the entry's discount, whatever it is tuned to
        "lambda_": 0.95,
        "lr": 5e-4,
        "entropy_coeff": 0.01,
        "clip_param": 0.2,
        "minibatch_size": 512,
        "num_epochs": 10,
        "vf_loss_coeff": 0.5,  # SB3's defaults: the entry does not set them
        "grad_clip": 0.5,
        "train_batch_size_per_learner": 64 * 32,  # n_steps x n_envs
    }
    assert recipe.hidden == (64, 64)
    assert recipe.num_envs == 32
    assert recipe.iterations == math.ceil(1e6 / 2048)
    assert recipe.unmapped == {}


@pytest.mark.parametrize("env_id", rllib_train.ENV_IDS)
def test_every_env_has_a_default_entry(env_id):
    recipe = rllib_train.load_recipe(env_id)
    expected = "ppo_swarm.yml" if env_id == "CiliaSwarm-v0" else "ppo.yml"
    assert recipe.source == f"agents/hyperparams/{expected}"
    assert recipe.hidden == (64, 64)
    assert recipe.training["minibatch_size"] <= recipe.train_batch_size


def test_the_swarm_entry_keeps_its_levels_and_decisions():
    recipe = rllib_train.load_recipe("CiliaSwarm-v0")
    assert recipe.env_kwargs == {
        "gamma_levels": [0.0, 1.5, 2.5, 4.0, 6.0],
        "decision_steps": 10,
        "max_episode_steps": 200,
    }
    assert recipe.train_batch_size == 64 * 8


def test_absent_keys_take_sb3_defaults():
    recipe = rllib_train.map_hyperparams(spec())
    assert recipe.training == {
        "gamma": 0.99,
        "lambda_": 0.95,
        "lr": 3e-4,
        "entropy_coeff": 0.0,
        "clip_param": 0.2,
        "minibatch_size": 64,
        "num_epochs": 10,
        "vf_loss_coeff": 0.5,
        "grad_clip": 0.5,
        "train_batch_size_per_learner": 2048 * 4,
    }
    assert recipe.iterations == 1  # the budget, rounded up to one iteration


def test_keys_without_an_rllib_equivalent_are_recorded_not_dropped_silently():
    recipe = rllib_train.load_recipe("CiliaWalker1D-v0")
    assert recipe.unmapped == {"policy_kwargs.log_std_init": -1.0}
    recipe = rllib_train.map_hyperparams(spec(target_kl=0.02, normalize_advantage=True))
    assert recipe.unmapped == {"normalize_advantage": True, "target_kl": 0.02}


@pytest.mark.parametrize(
    ("algo_kwargs", "message"),
    [
        ({"n_step": 64}, r"keys \['n_step'\] are neither mapped"),
        ({"policy_kwargs": {"activation_fn": "nn.ReLU"}}, "activation_fn"),
        ({"policy_kwargs": {"net_arch": {"pi": [64], "vf": [32]}}}, "pi == vf"),
        ({"policy_kwargs": {"net_arch": [64, 0]}}, "positive ints"),
    ],
)
def test_unknown_or_unmappable_keys_raise(algo_kwargs, message):
    with pytest.raises(ValueError, match=message):
        rllib_train.map_hyperparams(spec(**algo_kwargs))


def test_equal_pi_and_vf_layers_map():
    arch = {"net_arch": {"pi": [32, 32], "vf": [32, 32]}}
    assert rllib_train.map_hyperparams(spec(policy_kwargs=arch)).hidden == (32, 32)


def test_an_entry_with_an_sb3_vec_env_wrapper_is_refused():
    with pytest.raises(ValueError, match="vec_env_wrapper"):
        rllib_train.load_recipe("CiliaWalker2D-v0", "agents/hyperparams/ppo_warm.yml")
    sac = RunSpec("sac", "CiliaWalker1D-v0", n_envs=1, n_timesteps=1)
    with pytest.raises(ValueError, match="only PPO"):
        rllib_train.map_hyperparams(sac)


def test_env_kwargs_and_overrides_update_the_entry():
    args = rllib_train.parse_args(
        ["--env=CiliaWalker2D-v0", "--env-kwargs", "decision_steps:5", "nudges:True", "--lr=1e-3"]
    )
    recipe = rllib_train.recipe_from_args(args)
    assert recipe.env_kwargs == {**RECIPE_2D, "decision_steps": 5, "nudges": True}
    assert recipe.training["lr"] == 1e-3
    assert recipe.training["gamma"] == ENTRY_2D["gamma"]  # the rest is the entry's
    assert str(args.out) == "results/rllib_train/CiliaWalker2D-v0_seed0"


def test_an_unknown_env_argument_is_refused_before_ray_starts():
    args = rllib_train.parse_args(["--env=CiliaWalker2D-v0", "--env-kwargs", "gamma_level:[1]"])
    with pytest.raises(TypeError, match=r"\['gamma_level'\].*gamma_levels"):
        rllib_train.recipe_from_args(args)


def test_a_minibatch_larger_than_the_batch_is_refused():
    args = rllib_train.parse_args(["--env=CiliaWalker1D-v0", "--train-batch-size=32"])
    with pytest.raises(ValueError, match="minibatch_size 512 > train batch 32"):
        rllib_train.recipe_from_args(args)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--iterations", "0"], "--iterations must be >= 1"),
        (["--num-env-runners", "-1"], "--num-env-runners must be >= 0"),
        (["--num-envs-per-env-runner", "0"], "--num-envs-per-env-runner must be >= 1"),
        (["--train-batch-size", "0"], "--train-batch-size must be >= 1"),
        (["--lr", "0"], "--lr must be > 0"),
        (["--env-kwargs", "decision_steps"], "--env-kwargs: env kwargs are key:value"),
        (["--vectorize", "async"], "invalid choice"),
    ],
)
def test_bad_arguments_are_refused(argv, message, capsys):
    with pytest.raises(SystemExit):
        rllib_train.parse_args(["--env=CiliaWalker2D-v0", *argv])
    assert message in capsys.readouterr().err


def test_an_unknown_env_id_is_refused(capsys):
    with pytest.raises(SystemExit):
        rllib_train.parse_args(["--env=CiliaWalker3D-v0"])
    assert "invalid choice" in capsys.readouterr().err
    with pytest.raises(ValueError, match="env must be one of"):
        rllib_train.load_recipe("CartPole-v1")


def test_max_episode_steps_goes_to_the_maker_not_the_env_config():
    env = rllib_train.make_env("CiliaWalker2D-v0", RECIPE_2D)
    assert env.spec.max_episode_steps == 600
    assert env.action_space == gym.spaces.Discrete(6)
    assert env.unwrapped.config.decision_steps == 10
    env.close()
    vec = rllib_train.make_env("CiliaWalker2D-v0", {**RECIPE_2D, "num_envs": 3})
    assert type(vec).__name__ == "CiliaWalker2DVectorEnv"  # the native vector env
    assert vec.num_envs == 3
    assert vec.single_action_space == gym.spaces.Discrete(6)
    assert vec.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP  # RLlib's
    vec.close()


def test_missing_ray_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    with pytest.raises(DependencyNotInstalled, match=r"cilia-envs\[distributed-rl\]"):
        rllib_train.build_config(rllib_train.load_recipe("CiliaWalker1D-v0"))


def test_progress_is_strict_json_while_no_episode_has_ended(tmp_path):
    result = {
        "env_runners": {
            "num_env_steps_sampled_lifetime": 32,
            "num_module_steps_sampled_lifetime": {"default_policy": 32},
            "episode_return_mean": float("nan"),  # RLlib's value before an episode ends
        }
    }
    record = rllib_common.progress_record(1, result, 0.0, "default_policy")
    assert record["episode_return_mean"] is None
    assert (record["env_steps"], record["agent_steps"], record["episodes"]) == (32, 32, 0)
    rllib_common.write_json(tmp_path / "p.json", [record, {"x": np.float64("inf")}])
    assert strict_loads((tmp_path / "p.json").read_text()) == [record, {"x": None}]


@needs_rllib
def test_one_tiny_iteration_on_the_2d_recipe_acts_in_a_plain_env(tmp_path):
    args = rllib_train.parse_args(
        [
            "--env=CiliaWalker2D-v0",  # the entry's levels, decisions and episode length
            "--iterations=1",
            "--num-envs-per-env-runner=2",
            "--train-batch-size=32",
            "--minibatch-size=16",
            "--num-epochs=1",
            "--num-cpus=1",
            f"--out={tmp_path}",
        ]
    )
    summary = rllib_train.train_from_args(args)
    (step,) = summary["progress"]
    assert step["env_steps"] == step["agent_steps"] == 32  # 32 decisions of 1 s
    assert step["episodes"] == 0  # an episode is 600 decisions:
    assert step["episode_return_mean"] is None  # RLlib's NaN, written as null
    assert strict_loads((tmp_path / "progress.json").read_text()) == summary["progress"]
    recorded = strict_loads((tmp_path / "args.json").read_text())
    assert recorded["env_kwargs"] == RECIPE_2D
    assert recorded["hyperparams"]["rllib"]["gamma"] == ENTRY_2D["gamma"]
    assert strict_loads((tmp_path / "versions.json").read_text())["ray"] == "2.60.0"

    algo = summary["algo"]
    sampler = algo.env_runner_group.local_env_runner.env.unwrapped
    assert type(sampler).__name__ == "CiliaWalker2DVectorEnv"  # one compiled call for both
    module = algo.get_module(rllib_train.MODULE_ID)
    restored = rllib_common.restore_module(summary["checkpoint"], rllib_train.MODULE_ID)
    assert hasattr(restored.encoder, "critic_encoder")  # SB3's separate value network

    env = gym.make("CiliaWalker2D-v0", **RECIPE_2D)
    obs, _ = env.reset(seed=0)
    for _ in range(10):
        action = rllib_train.deterministic_action(module, obs)
        assert isinstance(action, int)
        assert env.action_space.contains(action)
        # the checkpoint holds the same policy; the deterministic action is its argmax
        assert rllib_train.deterministic_action(restored, obs) == action
        assert rllib_train.deterministic_action(module, obs) == action
        obs, reward, terminated, truncated, _ = env.step(action)
        assert np.isfinite(reward)
        assert not terminated
        assert not truncated
    env.close()
