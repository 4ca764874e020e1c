"""Train PPO with RLlib on any of the package's Gymnasium envs, locally or on a Ray cluster.

Usage (from the repository root; needs the extra ``pip install -e ".[distributed-rl]"``)::

    PYTHONPATH=. python agents/rllib_train.py --env CiliaWalker2D-v0 [--iterations 489] \
        [--env-kwargs nudges:True] [--conf-file agents/hyperparams/ppo.yml] \
        [--num-env-runners 2] [--num-envs-per-env-runner 16] [--seed 0] \
        [--address auto | --address ray://HEAD:10001] [--out results/rllib_train/ENV_seed0]

The recipe of ``agents/train.py`` (Stable-Baselines3 on one machine) for users who outgrow one:
the env id is any of ``CiliaWalker1D-v0``, ``CiliaWalker2D-v0``, ``CiliaSingleCilium-v0`` and
``CiliaSwarm-v0``, and its env options and PPO hyperparameters come from the same entry of
``agents/hyperparams/ppo.yml`` (``ppo_swarm.yml`` for ``CiliaSwarm-v0``; ``--conf-file`` reads
another file of that format). ``--env-kwargs name:value`` updates the entry's ``env_kwargs``
(parsed by :func:`agents.run_spec.parse_env_kwargs`, the zoo's syntax). For the 2D walker that
is the from-scratch recipe: six Gamma levels (a ``Discrete(6)`` action), ``decision_steps: 10``
(1 s decisions) and ``max_episode_steps: 600``. ``max_episode_steps`` is ``gym.make``'s (and
the native vector env's) argument, not a field of the env's config: :func:`make_env` passes it
there.

Without ``--address`` a local Ray instance is started (``--num-cpus`` caps it) and shut down at
the end; ``--address`` joins a running cluster (``auto``, or ``ray://HEAD:10001`` through Ray
Client) and ``--num-env-runners`` spreads the sampling over its nodes. Each EnvRunner steps its
sub-envs as the package's native vector env (one compiled call for all of them; RLlib's
``gym_env_vectorize_mode="vector_entry_point"``); ``--vectorize sync`` makes RLlib step one
``gym.make`` env per sub-env instead. RLlib's new API stack (RLModule, Learner, EnvRunner) is
used, as RLlib 2.60 defaults to.

## Hyperparameters: what maps and what does not

| SB3 key of the entry | RLlib (``PPOConfig``) | note |
|---|---|---|
| ``gamma`` | ``gamma`` | |
| ``gae_lambda`` | ``lambda_`` | |
| ``learning_rate`` | ``lr`` | numbers only (run_spec refuses schedule strings) |
| ``ent_coef`` | ``entropy_coeff`` | |
| ``clip_range`` | ``clip_param`` | |
| ``batch_size`` | ``minibatch_size`` | |
| ``n_epochs`` | ``num_epochs`` | |
| ``vf_coef`` | ``vf_loss_coeff`` | |
| ``max_grad_norm`` | ``grad_clip`` | by global norm, as SB3 |
| ``n_steps`` x ``n_envs`` | ``train_batch_size_per_learner`` | env steps per iteration |
| ``n_envs`` | ``num_envs_per_env_runner`` | split over the EnvRunners |
| ``n_timesteps`` | the default ``--iterations`` | budget / batch, rounded up |
| ``policy_kwargs.net_arch`` | ``DefaultModelConfig.fcnet_hiddens`` | e.g. the 64x64 MLP |

A key the entry leaves out takes Stable-Baselines3's default (``vf_coef`` 0.5,
``max_grad_norm`` 0.5, ...: :data:`SB3_DEFAULTS`), so both trainers run the same numbers, and
RLlib's own PPO extras are set to what SB3's PPO does: no KL penalty (``use_kl_loss=False``),
no clipping of the value loss (``vf_clip_param=inf``), separate tanh MLPs for the policy and
the value function (``vf_share_layers=False``, ``fcnet_activation="tanh"``).

Not carried over (recorded in ``args.json`` under ``hyperparams.unmapped`` and printed):
``policy_kwargs.log_std_init`` (RLlib 2.60's default model has no initial log-std: a Box
policy's std is an output of its network and starts near 1, where the 1D and cilium entries
start at exp(-1)), ``policy_kwargs.ortho_init`` (RLlib initialises its layers its own way),
``normalize_advantage`` (RLlib always standardises the advantages, over the whole train batch
rather than per minibatch), ``target_kl`` (SB3 stops an update's epochs early; RLlib has only
the KL penalty, kept off), ``clip_range_vf`` (RLlib's ``vf_clip_param`` clips the loss, not the
value), ``use_sde`` / ``sde_sample_freq``, and the bookkeeping keys ``stats_window_size``,
``verbose``, ``device``, ``tensorboard_log``. Two fixed choices of SB3's PPO differ too: its
orthogonal initialisation and Adam's epsilon (1e-5 there, torch's 1e-8 in RLlib). A key outside
these lists raises ``ValueError`` (a typo must not pass silently), as does an entry with a
``vec_env_wrapper`` or a policy other than ``MlpPolicy``.

## Run folder

``args.json`` (the arguments, the env's arguments as trained, the hyperparameters as mapped),
``versions.json`` (packages, git commit), ``progress.json`` (strict JSON, per iteration: env
steps sampled, agent steps, episodes finished, mean episode return or ``null`` in an iteration
where none ended, wall time) and ``checkpoint/`` (``Algorithm.save_to_path``;
``agents.rllib_common.restore_module(path, "default_policy")`` gives the policy back without
the env, :func:`deterministic_action` acts with it in a plain ``gym.make`` env).
"""

from __future__ import annotations

import argparse
import functools
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from agents.rllib_common import (
    deterministic_action_batch,
    require_ray,
    train_iterations,
    write_run_files,
)
from agents.run_spec import HYPERPARAMS_DIR, RunSpec, load_hyperparams, parse_env_kwargs
from cilia_envs import ENV_IDS  # the Gymnasium ids this script trains: all the package's

#: Where an env's default entry is looked for, in order.
HYPERPARAM_FILES: tuple[Path, ...] = (
    HYPERPARAMS_DIR / "ppo.yml",
    HYPERPARAMS_DIR / "ppo_swarm.yml",
)
#: RLlib's single-agent module id (``ray.rllib.core.DEFAULT_MODULE_ID``; spelt out so that
#: this module imports without ray).
MODULE_ID = "default_policy"
#: Packages whose versions a run folder records.
VERSIONED = ("numpy", "numba", "gymnasium", "torch", "ray")
#: Ways an EnvRunner steps its sub-envs (RLlib's ``gym_env_vectorize_mode``).
VECTORIZE_MODES = ("vector_entry_point", "sync")
#: Env arguments that are ``gym.make``'s, not the env config's.
GYM_MAKE_KEYS = ("max_episode_steps",)
#: SB3 PPO key -> ``PPOConfig.training`` argument.
MAPPED = {
    "gamma": "gamma",
    "gae_lambda": "lambda_",
    "learning_rate": "lr",
    "ent_coef": "entropy_coeff",
    "clip_range": "clip_param",
    "batch_size": "minibatch_size",
    "n_epochs": "num_epochs",
    "vf_coef": "vf_loss_coeff",
    "max_grad_norm": "grad_clip",
}
#: Stable-Baselines3 PPO's defaults of the keys this script reads (2.x).
SB3_DEFAULTS: dict[str, Any] = {
    "n_steps": 2048,
    "batch_size": 64,
    "n_epochs": 10,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "learning_rate": 3e-4,
    "ent_coef": 0.0,
    "clip_range": 0.2,
    "vf_coef": 0.5,
    "max_grad_norm": 0.5,
}
#: SB3 keys with no RLlib equivalent: recorded as unmapped, not an error (module docstring).
UNMAPPED_KEYS = (
    "normalize_advantage",
    "target_kl",
    "clip_range_vf",
    "use_sde",
    "sde_sample_freq",
    "stats_window_size",
    "verbose",
    "device",
    "tensorboard_log",
)
#: ``policy_kwargs`` keys with no RLlib equivalent.
UNMAPPED_POLICY_KEYS = ("log_std_init", "ortho_init")


@dataclass(frozen=True)
class RLlibRecipe:
    """One env's training recipe, translated from its hyperparameter entry to RLlib.

    Attributes:
        env_id: the Gymnasium id.
        env_kwargs: the env's arguments (``max_episode_steps`` included, see :func:`make_env`).
        training: ``PPOConfig.training`` arguments (:data:`MAPPED` and the batch size).
        hidden: hidden layer sizes of the policy's and the value function's MLPs.
        num_envs: sub-envs over all EnvRunners (the entry's ``n_envs``).
        n_timesteps: the entry's budget (env steps).
        unmapped: the entry's keys that RLlib does not get, with their values.
        source: the hyperparameter file read.
    """

    env_id: str
    env_kwargs: dict[str, Any]
    training: dict[str, Any]
    hidden: tuple[int, ...]
    num_envs: int
    n_timesteps: int
    unmapped: dict[str, Any] = field(default_factory=dict)
    source: str = ""

    @property
    def train_batch_size(self) -> int:
        """Env steps per iteration."""
        return int(self.training["train_batch_size_per_learner"])

    @property
    def iterations(self) -> int:
        """The budget in iterations: ``n_timesteps / train_batch_size``, rounded up."""
        return max(1, math.ceil(self.n_timesteps / self.train_batch_size))

    def to_json_dict(self) -> dict[str, Any]:
        """What ``args.json`` records under ``hyperparams``."""
        return {
            "source": self.source,
            "rllib": dict(self.training),
            "hidden": list(self.hidden),
            "num_envs": self.num_envs,
            "n_timesteps": self.n_timesteps,
            "unmapped": dict(self.unmapped),
        }


def default_hyperparams_file(env_id: str) -> Path:
    """The first of :data:`HYPERPARAM_FILES` with an entry for ``env_id``.

    Raises:
        KeyError: none has one.
    """
    from agents.run_spec import read_file

    for path in HYPERPARAM_FILES:
        if env_id in read_file(path):
            return path
    raise KeyError(f"no entry for {env_id!r} in {[p.name for p in HYPERPARAM_FILES]}")


def _hidden_layers(net_arch: Any) -> tuple[int, ...]:
    """SB3's ``net_arch`` (``[64, 64]`` or ``{"pi": [..], "vf": [..]}`` alike) as layer sizes."""
    if isinstance(net_arch, Mapping):
        pi, vf = net_arch.get("pi"), net_arch.get("vf")
        if set(net_arch) != {"pi", "vf"} or list(pi) != list(vf):
            raise ValueError(
                f"net_arch {dict(net_arch)!r}: RLlib's default model has one hidden-layer "
                "list for the policy and the value function; give pi == vf or a list"
            )
        net_arch = pi
    if not isinstance(net_arch, Sequence) or not all(
        isinstance(n, int) and n >= 1 for n in net_arch
    ):
        raise ValueError(f"net_arch must be a list of positive ints, got {net_arch!r}")
    return tuple(net_arch)


def map_hyperparams(spec: RunSpec, source: str = "") -> RLlibRecipe:
    """Translate a PPO :class:`~agents.run_spec.RunSpec` into an :class:`RLlibRecipe`.

    Args:
        spec: the entry (``load_hyperparams("ppo", env_id, ...)``).
        source: the file it came from, for the record.

    Raises:
        ValueError: the entry is not PPO with ``MlpPolicy``, has a ``vec_env_wrapper`` (an
            SB3 ``VecEnv`` wrapper RLlib cannot run), or a key that is neither mapped nor in
            :data:`UNMAPPED_KEYS` / :data:`UNMAPPED_POLICY_KEYS`.
    """
    where = f"{source or 'entry'}[{spec.env_id}]"
    if spec.algo != "ppo":
        raise ValueError(f"{where}: only PPO entries map to RLlib, got algo {spec.algo!r}")
    if spec.policy != "MlpPolicy":
        raise ValueError(f"{where}: policy {spec.policy!r}; RLlib's default MLP is MlpPolicy's")
    if spec.vec_env_wrapper is not None:
        raise ValueError(
            f"{where}: vec_env_wrapper {spec.vec_env_wrapper!r} is an SB3 VecEnv wrapper; "
            "train this entry with agents/train.py, or use the env's own options instead "
            "(gamma_levels, decision_steps)"
        )
    kwargs = dict(spec.algo_kwargs)
    policy_kwargs = dict(kwargs.pop("policy_kwargs", None) or {})
    known = set(MAPPED) | set(UNMAPPED_KEYS) | {"n_steps"}
    unknown = sorted(set(kwargs) - known)
    if unknown:
        raise ValueError(
            f"{where}: keys {unknown} are neither mapped to RLlib ({sorted(MAPPED)}, n_steps) "
            f"nor known to have no equivalent ({list(UNMAPPED_KEYS)})"
        )
    unknown = sorted(set(policy_kwargs) - {"net_arch", *UNMAPPED_POLICY_KEYS})
    if unknown:
        raise ValueError(
            f"{where}: policy_kwargs {unknown} have no RLlib mapping "
            f"(net_arch maps; {list(UNMAPPED_POLICY_KEYS)} are recorded as unmapped)"
        )
    values = {**SB3_DEFAULTS, **kwargs}
    training: dict[str, Any] = {rllib: values[sb3] for sb3, rllib in MAPPED.items()}
    for name in ("minibatch_size", "num_epochs"):
        training[name] = int(training[name])
    training["train_batch_size_per_learner"] = int(values["n_steps"]) * spec.n_envs
    unmapped = {k: kwargs[k] for k in UNMAPPED_KEYS if k in kwargs}
    unmapped |= {
        f"policy_kwargs.{k}": policy_kwargs[k] for k in UNMAPPED_POLICY_KEYS if k in policy_kwargs
    }
    return RLlibRecipe(
        env_id=spec.env_id,
        env_kwargs=dict(spec.env_kwargs),
        training=training,
        hidden=_hidden_layers(policy_kwargs.get("net_arch", [64, 64])),
        num_envs=spec.n_envs,
        n_timesteps=spec.n_timesteps,
        unmapped=unmapped,
        source=source,
    )


def load_recipe(
    env_id: str,
    conf_file: Path | str | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
) -> RLlibRecipe:
    """The :class:`RLlibRecipe` of ``env_id``'s PPO entry, its env arguments updated.

    Args:
        env_id: one of :data:`ENV_IDS`.
        conf_file: the hyperparameter file (default :func:`default_hyperparams_file`).
        env_kwargs: env arguments that update the entry's (``--env-kwargs``).
    """
    if env_id not in ENV_IDS:
        raise ValueError(f"env must be one of {ENV_IDS}, got {env_id!r}")
    path = Path(conf_file) if conf_file is not None else default_hyperparams_file(env_id)
    spec = load_hyperparams("ppo", env_id, path=path, env_kwargs=dict(env_kwargs or {}))
    try:
        source = str(path.resolve().relative_to(HYPERPARAMS_DIR.parent.parent))
    except ValueError:  # a file outside the repository
        source = str(path)
    return map_hyperparams(spec, source)


def check_env_kwargs(env_id: str, env_kwargs: Mapping[str, Any]) -> None:
    """Refuse env arguments ``env_id`` does not take, in the driver, before Ray starts.

    The names are the fields of the env's config class plus :data:`GYM_MAKE_KEYS` (an env
    without a ``config_class`` is not checked here; ``gym.make`` still refuses a wrong name).

    Raises:
        TypeError: naming the unknown arguments and the known ones.
    """
    import dataclasses

    import gymnasium as gym

    creator = gym.envs.registration.load_env_creator(gym.spec(env_id).entry_point)
    config_class = getattr(creator, "config_class", None)
    if config_class is None:
        return
    known = {f.name for f in dataclasses.fields(config_class)} | set(GYM_MAKE_KEYS)
    unknown = sorted(set(env_kwargs) - known)
    if unknown:
        raise TypeError(f"{env_id} takes no arguments {unknown}; it takes {sorted(known)}")


def make_env(env_id: str, env_config: Mapping[str, Any]) -> Any:
    """``env_id`` with ``env_config``: one env, or the native vector env of ``num_envs``.

    RLlib calls this on every EnvRunner with an ``EnvContext`` (a dict with extra attributes);
    only its items are passed on. With a ``num_envs`` item (RLlib's ``vector_entry_point``
    mode) it returns ``gym.make_vec(env_id, num_envs, vectorization_mode="vector_entry_point",
    ...)``, the package's batched env with Gymnasium's next-step autoreset (what RLlib's
    EnvRunner expects); without one, ``gym.make(env_id, max_episode_steps=..., ...)``. Either
    way ``max_episode_steps`` is the maker's argument (a time limit counting env steps, i.e.
    decisions with ``decision_steps``), never the env config's.
    """
    import gymnasium as gym

    import cilia_envs  # noqa: F401  (registers the ids in this, possibly remote, process)

    kwargs = dict(env_config)
    num_envs = kwargs.pop("num_envs", None)
    limits = {k: kwargs.pop(k) for k in GYM_MAKE_KEYS if k in kwargs}
    if num_envs is None:
        return gym.make(env_id, **limits, **kwargs)
    return gym.make_vec(
        env_id,
        num_envs=int(num_envs),
        vectorization_mode="vector_entry_point",
        **limits,
        **kwargs,
    )


def env_name(env_id: str) -> str:
    """The name ``env_id``'s creator is registered under with Ray Tune's registry."""
    return f"cilia_{env_id}"


def build_config(
    recipe: RLlibRecipe,
    seed: int = 0,
    num_env_runners: int = 0,
    num_envs_per_env_runner: int | None = None,
    vectorize: str = "vector_entry_point",
) -> Any:
    """The PPO ``AlgorithmConfig`` of ``recipe`` (see the module docstring's table).

    Args:
        recipe: env, env arguments and mapped hyperparameters.
        seed: seed of RLlib's workers and of the envs' resets.
        num_env_runners: remote sampling workers (0: sample in the driver process).
        num_envs_per_env_runner: sub-envs per EnvRunner (default: ``recipe.num_envs`` split
            over the runners, rounded up); each collects ``train_batch_size / (runners x
            sub-envs)`` steps per iteration (RLlib's ``rollout_fragment_length="auto"``:
            the entry's ``n_steps`` at the default).
        vectorize: ``"vector_entry_point"`` (the package's native vector env) or ``"sync"``
            (one ``gym.make`` env per sub-env, stepped in turn).
    """
    require_ray()
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from ray.tune.registry import register_env

    if vectorize not in VECTORIZE_MODES:
        raise ValueError(f"vectorize must be one of {VECTORIZE_MODES}, got {vectorize!r}")
    if num_envs_per_env_runner is None:
        num_envs_per_env_runner = math.ceil(recipe.num_envs / max(1, num_env_runners))
    register_env(env_name(recipe.env_id), functools.partial(make_env, recipe.env_id))
    return (
        PPOConfig()
        .environment(env_name(recipe.env_id), env_config=dict(recipe.env_kwargs))
        .env_runners(
            num_env_runners=num_env_runners,
            num_envs_per_env_runner=num_envs_per_env_runner,
            rollout_fragment_length="auto",
            gym_env_vectorize_mode=vectorize,
        )
        .rl_module(
            model_config=DefaultModelConfig(
                fcnet_hiddens=list(recipe.hidden),
                fcnet_activation="tanh",
                vf_share_layers=False,
            )
        )
        .training(
            **recipe.training,
            grad_clip_by="global_norm",
            use_kl_loss=False,
            vf_clip_param=float("inf"),
        )
        .learners(num_learners=0)
        .debugging(seed=seed)
    )


def deterministic_action(module: Any, observation: np.ndarray) -> Any:
    """A trained module's deterministic action for one observation of a plain env.

    Args:
        module: ``algo.get_module("default_policy")`` or
            :func:`agents.rllib_common.restore_module`.
        observation: one observation as ``gym.make(env_id, ...)`` returns it.

    Returns:
        An ``int`` level index for a Discrete action (the most probable), a float32 array of
        the action's shape for a Box one (the Gaussian's mean; the envs clip).
    """
    (action,) = deterministic_action_batch(module, np.asarray(observation)[None])
    return int(action) if np.issubdtype(action.dtype, np.integer) else action


def run(
    recipe: RLlibRecipe,
    iterations: int | None,
    out: Path | None,
    address: str | None = None,
    num_cpus: int | None = None,
    **config_kwargs: Any,
) -> dict[str, Any]:
    """Train ``recipe`` for ``iterations`` PPO iterations (None: its budget).

    Starts a local Ray instance (``num_cpus`` of them) unless ``address`` names a cluster; with
    ``out`` the run folder's ``progress.json`` and ``checkpoint/`` are written.
    ``config_kwargs`` go to :func:`build_config`.

    Returns:
        :func:`agents.rllib_common.train_iterations`' summary: ``progress``, ``algo`` and,
        with ``out``, ``checkpoint``.
    """
    config = build_config(recipe, **config_kwargs)
    n = recipe.iterations if iterations is None else iterations
    return train_iterations(config, n, out, MODULE_ID, address, num_cpus)


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line (see the module docstring); its values are checked here."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", required=True, choices=ENV_IDS, help="Gymnasium id")
    p.add_argument("--conf-file", type=Path, default=None, help="hyperparameter file (zoo format)")
    p.add_argument("--env-kwargs", nargs="*", default=[], help="env arguments, name:value")
    p.add_argument("--iterations", type=int, default=None, help="default: the entry's budget")
    p.add_argument("--num-env-runners", type=int, default=0, help="remote sampling workers")
    p.add_argument("--num-envs-per-env-runner", type=int, default=None)
    p.add_argument("--vectorize", choices=VECTORIZE_MODES, default="vector_entry_point")
    p.add_argument("--train-batch-size", type=int, default=None, help="env steps per iteration")
    p.add_argument("--minibatch-size", type=int, default=None)
    p.add_argument("--num-epochs", type=int, default=None)
    p.add_argument("--lr", type=float, default=None)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--address", default=None, help="a Ray cluster (auto, ray://HEAD:10001)")
    p.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local Ray instance")
    p.add_argument("--out", type=Path, default=None, help="default results/rllib_train/ENV_seedS")
    args = p.parse_args(argv)
    positive = (
        "iterations",
        "num_envs_per_env_runner",
        "train_batch_size",
        "minibatch_size",
        "num_epochs",
        "num_cpus",
    )
    for name in positive:
        value = getattr(args, name)
        if value is not None and value < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    if args.num_env_runners < 0:
        p.error("--num-env-runners must be >= 0")
    if args.lr is not None and not args.lr > 0:
        p.error("--lr must be > 0")
    try:
        parse_env_kwargs(args.env_kwargs)
    except ValueError as err:
        p.error(f"--env-kwargs: {err}")
    if args.out is None:
        args.out = Path("results/rllib_train") / f"{args.env}_seed{args.seed}"
    return args


def recipe_from_args(args: argparse.Namespace) -> RLlibRecipe:
    """The entry's recipe with the command line's env arguments and overrides.

    Raises:
        ValueError: the minibatch is larger than the train batch.
        TypeError: an env argument the env does not take (:func:`check_env_kwargs`).
    """
    recipe = load_recipe(args.env, args.conf_file, parse_env_kwargs(args.env_kwargs))
    overrides = {
        "train_batch_size_per_learner": args.train_batch_size,
        "minibatch_size": args.minibatch_size,
        "num_epochs": args.num_epochs,
        "lr": args.lr,
    }
    training = {**recipe.training, **{k: v for k, v in overrides.items() if v is not None}}
    if training["minibatch_size"] > training["train_batch_size_per_learner"]:
        raise ValueError(
            f"minibatch_size {training['minibatch_size']} > train batch "
            f"{training['train_batch_size_per_learner']}"
        )
    check_env_kwargs(recipe.env_id, recipe.env_kwargs)
    return replace(recipe, training=training)


def train_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """Write ``args.json`` and ``versions.json`` into ``args.out``, then :func:`run`.

    ``args.json`` holds the arguments (``iterations`` resolved from the budget when not
    given), ``env_kwargs`` as trained and ``hyperparams`` (:meth:`RLlibRecipe.to_json_dict`).
    """
    recipe = recipe_from_args(args)
    if recipe.unmapped:
        print(f"not carried over to RLlib: {recipe.unmapped}", flush=True)
    iterations = recipe.iterations if args.iterations is None else args.iterations
    write_run_files(
        args.out,
        {**vars(args), "iterations": iterations},
        recipe.env_kwargs,
        VERSIONED,
        extra={"hyperparams": recipe.to_json_dict()},
    )
    return run(
        recipe,
        iterations,
        args.out,
        address=args.address,
        num_cpus=args.num_cpus,
        seed=args.seed,
        num_env_runners=args.num_env_runners,
        num_envs_per_env_runner=args.num_envs_per_env_runner,
        vectorize=args.vectorize,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Train and write the run folder (see the module docstring)."""
    args = parse_args(argv)
    train_from_args(args)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
