"""Per-walker agents on ``swarm_v0``: one PPO policy shared by every walker (SuperSuit + SB3).

Usage (from the repository root; needs the ``rl`` extra, which includes SuperSuit)::

    # train: every walker of every arena is one sub-env of one SB3 VecEnv
    PYTHONPATH=. python agents/train_swarm.py train [--n-timesteps 200000] [--arenas 4] \
        [--env-kwargs n_walkers:6 force_max:0.2] [--seed 0] [--out runs/swarm/ppo_seed0]
    # score trained policies (--model is repeatable) beside the two baselines (no nudges; the
    # local rule), or alone with --skip-baselines
    PYTHONPATH=. python agents/train_swarm.py evaluate --model runs/swarm/ppo_seed0/model.zip \
        [--skip-baselines] [--episodes 100] [--seed 1000000] \
        [--plot docs/figures/swarm_v0_protocol.png]

This is the usual PettingZoo route into SB3. SuperSuit's ``pettingzoo_env_to_vec_env_v1``
turns one ``swarm_v0.parallel_env`` (n walkers) into a vector env of n sub-envs, one per
agent. ``concat_vec_envs_v1`` stacks ``--arenas`` copies of it into one SB3 ``VecEnv`` of
``n x arenas`` sub-envs. PPO's one network then acts for, and learns from, every walker
(parameter sharing). The env (:data:`DEFAULT_ENV_KWARGS`) is swarm_v0 on one shared plate, with
nudges: each walker's action is its own body force and torque (the paper's "imposed twist").
Its Gamma action enters the one plate's Gamma as the mean over the walkers. The reward is
swarm_v0's cooperative ``"mode"`` reward: every walker gets the fraction of walkers in the
commanded mode (translation or rotation, drawn per episode), minus its own Gamma and nudge
costs.

Two fixes sit between SuperSuit 3.11 and SB3 2.x (:class:`SeededSuperSuitVecEnv`). SuperSuit's
SB3 wrapper has no working ``seed`` (SB3 calls it when a model is given a seed), so the seed is
passed to the first reset instead: arena i gets ``seed + i``. SuperSuit also reports a time
limit as a plain ``done``; swarm_v0 ends an episode early only on a divergence
(``info["diverged"]``), so any other end is marked ``TimeLimit.truncated`` and PPO bootstraps it.

The run folder holds ``model.zip``, ``args.json``, ``versions.json`` and ``timing.json``
(wall time and agent steps per second).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np
from numpy.typing import NDArray

from agents.protocol import summarize
from agents.run_spec import parse_env_kwargs
from cilia_envs.errors import DependencyNotInstalled

#: swarm_v0's arguments for the per-walker problem (each overridable by ``--env-kwargs``).
DEFAULT_ENV_KWARGS: dict[str, Any] = {"n_walkers": 4, "shared_plate": True, "nudges": True}
#: Gamma every baseline holds (and the rule's walkers ask for): the paper's Fig 6 setting.
BASELINE_GAMMA = 1.5
#: PPO's settings (SB3 names); ``n_steps`` is per sub-env, i.e. per walker.
PPO_KWARGS: dict[str, Any] = {
    "n_steps": 256,
    "batch_size": 256,
    "n_epochs": 5,
    "learning_rate": 3e-4,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "ent_coef": 0.0,
}
#: Packages whose versions a run folder records.
VERSIONED = ("numpy", "numba", "gymnasium", "pettingzoo", "supersuit", "torch", "stable-baselines3")
#: A batched per-walker policy: ``(n, obs_dim)`` observations -> ``(n, 4)`` actions.
WalkerPolicy = Callable[[NDArray[np.float32]], NDArray[np.float32]]


def _sb3_and_supersuit() -> tuple[Any, Any]:
    try:
        import stable_baselines3
        import supersuit
    except ImportError as err:
        raise DependencyNotInstalled(err.name or "supersuit", "rl") from err
    return stable_baselines3, supersuit


def seeded_vec_env_class() -> type:
    """:class:`SeededSuperSuitVecEnv`, built on SB3's ``VecEnvWrapper`` (imported on demand)."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class SeededSuperSuitVecEnv(VecEnvWrapper):
        """SuperSuit's SB3 vector env with seeding and time-limit truncation (module docstring)."""

        def __init__(self, venv: Any) -> None:
            super().__init__(venv)
            self._next_seed: int | None = None

        def seed(self, seed: int | None = None) -> list[int | None]:
            """Seed the next reset: arena i gets ``seed + i``."""
            self._next_seed = seed
            return [seed] * self.num_envs

        def reset(self) -> NDArray[np.float32]:
            """Reset every arena (seeded once, if :meth:`seed` was called)."""
            obs, infos = self.venv.venv.reset(seed=self._next_seed)  # SuperSuit's ConcatVecEnv
            self._next_seed = None
            self.reset_infos = infos
            return obs

        def step_wait(self) -> tuple[Any, ...]:
            """Step; a done without a divergence is a time limit (``TimeLimit.truncated``)."""
            obs, rewards, dones, infos = self.venv.step_wait()
            for b in np.flatnonzero(dones):
                infos[b]["TimeLimit.truncated"] = not infos[b].get("diverged", False)
            return obs, rewards, dones, infos

    return SeededSuperSuitVecEnv


def make_vec_env(env_kwargs: Mapping[str, Any], arenas: int = 1, seed: int | None = None) -> Any:
    """SB3 ``VecEnv`` of ``n_walkers x arenas`` sub-envs, one per walker, in SB3's ``VecMonitor``.

    Sub-env ``a n + i`` is walker ``i`` of arena ``a``; arena ``a`` is reset with ``seed + a``.
    Episode returns in the monitor are per walker.
    """
    _, ss = _sb3_and_supersuit()
    from stable_baselines3.common.vec_env import VecMonitor

    from cilia_envs import swarm_v0

    if arenas < 1:
        raise ValueError(f"arenas must be >= 1, got {arenas!r}")
    per_walker = ss.pettingzoo_env_to_vec_env_v1(swarm_v0.parallel_env(**env_kwargs))
    stacked = ss.concat_vec_envs_v1(per_walker, arenas, num_cpus=0, base_class="stable_baselines3")
    venv = seeded_vec_env_class()(stacked)
    venv.seed(seed)
    return VecMonitor(venv)


# -- baselines -------------------------------------------------------------------------------
def _gamma_action(gamma: float, gamma_max: float) -> float:
    return 2.0 * gamma / gamma_max - 1.0


def no_nudges(gamma: float = BASELINE_GAMMA, gamma_max: float = 6.0) -> WalkerPolicy:
    """Every walker asks for ``gamma`` and pushes nothing: the passive plate of Fig 6."""

    def policy(obs: NDArray[np.float32]) -> NDArray[np.float32]:
        actions = np.zeros((obs.shape[0], 4), np.float32)
        actions[:, 0] = _gamma_action(gamma, gamma_max)
        return actions

    return policy


def local_rule(
    gamma: float = BASELINE_GAMMA, gamma_max: float = 6.0, gain: float = 1.0
) -> WalkerPolicy:
    """Each walker pushes its own motion towards the commanded mode, from its own observation.

    Commanded rotation (task one-hot, the last two entries, = (0, 1)): torque ``+1`` along the
    walker's own spin sign (``omega``, entry 6; counter-clockwise from rest), no force.
    Commanded translation: force ``(V_x, V_y) / |V|`` along its own velocity (entries 4, 5;
    along its heading ``(cos phi, sin phi)``, entries 2, 3, from rest), and torque
    ``-clip(gain omega, -1, 1)`` against its spin. Gamma: ``gamma`` for every walker.
    """

    def policy(obs: NDArray[np.float32]) -> NDArray[np.float32]:
        n = obs.shape[0]
        rotate = obs[:, -1] > 0.5
        omega = obs[:, 6]
        velocity = obs[:, 4:6]
        speed = np.hypot(velocity[:, 0], velocity[:, 1])
        direction = np.where(
            (speed > 1e-6)[:, None], velocity / np.maximum(speed, 1e-6)[:, None], obs[:, 2:4]
        )
        actions = np.zeros((n, 4), np.float32)
        actions[:, 0] = _gamma_action(gamma, gamma_max)
        actions[:, 1:3] = np.where(rotate[:, None], 0.0, direction)
        spin = np.where(omega >= 0.0, 1.0, -1.0)
        actions[:, 3] = np.where(rotate, spin, -np.clip(gain * omega, -1.0, 1.0))
        return actions

    return policy


def sb3_policy(model: Any) -> WalkerPolicy:
    """A trained SB3 model's deterministic action for each walker's observation."""

    def policy(obs: NDArray[np.float32]) -> NDArray[np.float32]:
        return model.predict(obs, deterministic=True)[0]

    return policy


# -- evaluation ------------------------------------------------------------------------------
def _play(
    env: Any, policy: WalkerPolicy, seed: int, target: str, trace: dict[str, list] | None = None
) -> tuple[float, float]:
    """One episode; returns its commanded fraction and mean-over-walkers return.

    With ``trace``, each step appends the Gamma the plate got (``"gamma"``), the ``(W, 4)``
    actions (``"actions"``) and which walkers were in the commanded mode (``"in_target"``).
    """
    obs, _ = env.reset(seed=seed, options={"target_mode": target})
    in_target, total = [], 0.0
    while env.agents:
        acts = policy(np.stack([obs[a] for a in env.possible_agents]))
        obs, rewards, *_ = env.step(dict(zip(env.possible_agents, acts, strict=True)))
        hit = env.core.in_target()[0]
        in_target.append(float(hit.mean()))
        total += float(np.mean(list(rewards.values())))
        if trace is not None:
            trace["gamma"].append(float(env.core.gamma[0].mean()))
            trace["actions"].append(np.asarray(acts, np.float64))
            trace["in_target"].append(hit.copy())
    return float(np.mean(in_target)), total


def _episode_env(env_kwargs: Mapping[str, Any], max_cycles: int | None) -> Any:
    from cilia_envs import swarm_v0

    kwargs = dict(env_kwargs)
    if max_cycles is not None:
        kwargs["max_cycles"] = max_cycles
    return swarm_v0.parallel_env(**kwargs)


def evaluate(
    policy: WalkerPolicy,
    env_kwargs: Mapping[str, Any],
    episodes: int,
    seed: int,
    max_cycles: int | None = None,
) -> dict[str, Any]:
    """Score ``policy`` on ``episodes`` episodes of swarm_v0, episode ``i`` seeded ``seed + i``.

    Per episode: ``commanded_fraction``, the time average of the fraction of walkers in the
    commanded mode (the shared reward without its costs), and ``return``, the mean over walkers
    of the summed rewards. The commanded mode alternates with the episode index (even:
    translation, odd: rotation), so both modes are scored equally often. Returns the per-episode
    values and :func:`~agents.protocol.summarize`'s mean, std and 95% CI, over all episodes and
    over each commanded mode's (``"summary_by_mode"``).
    """
    from cilia_envs.swarm import TARGET_MODES

    env = _episode_env(env_kwargs, max_cycles)
    fractions, returns = [], []
    for i in range(episodes):
        fraction, total = _play(env, policy, seed + i, TARGET_MODES[i % len(TARGET_MODES)])
        fractions.append(fraction)
        returns.append(total)
    episodes_out = {"commanded_fraction": np.array(fractions), "return": np.array(returns)}
    by_mode = {
        mode: summarize({k: v[k_mode :: len(TARGET_MODES)] for k, v in episodes_out.items()})
        for k_mode, mode in enumerate(TARGET_MODES)
        if episodes > k_mode
    }
    return {
        "episodes": {k: v.tolist() for k, v in episodes_out.items()},
        "summary": summarize(episodes_out),
        "summary_by_mode": by_mode,
    }


def trace_episode(
    policy: WalkerPolicy,
    env_kwargs: Mapping[str, Any],
    seed: int,
    target: str,
    max_cycles: int | None = None,
) -> dict[str, Any]:
    """One episode's per-step record for :func:`agents.plots.plot_walker_protocols`.

    ``time`` (s, the end of each control interval), ``gamma`` (the plate's), ``actions``
    ``(T, W, 4)`` (Gamma entry, force x, force y, torque, each in ``[-1, 1]``), ``in_target``
    ``(T, W)`` bool, ``target`` and ``commanded_fraction`` (as :func:`evaluate` scores it).
    """
    env = _episode_env(env_kwargs, max_cycles)
    trace: dict[str, list] = {"gamma": [], "actions": [], "in_target": []}
    fraction, _ = _play(env, policy, seed, target, trace)
    steps = len(trace["gamma"])
    return {
        "time": env.core.config.control_dt * np.arange(1, steps + 1),
        "gamma": np.asarray(trace["gamma"]),
        "actions": np.stack(trace["actions"]),
        "in_target": np.stack(trace["in_target"]),
        "target": target,
        "commanded_fraction": fraction,
    }


# -- training --------------------------------------------------------------------------------
def train(
    env_kwargs: Mapping[str, Any],
    n_timesteps: int,
    arenas: int,
    seed: int,
    out: Path,
    ppo_kwargs: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Train the shared PPO policy for ``n_timesteps`` agent steps and write the run folder."""
    sb3, _ = _sb3_and_supersuit()
    from cilia_envs.run_info import git_commit, package_versions

    out.mkdir(parents=True, exist_ok=True)
    settings = {**PPO_KWARGS, **(ppo_kwargs or {})}
    venv = make_vec_env(env_kwargs, arenas, seed)
    model = sb3.PPO("MlpPolicy", venv, seed=seed, verbose=0, **settings)
    started = time.perf_counter()
    model.learn(n_timesteps)
    wall = time.perf_counter() - started
    model.save(out / "model.zip")
    timing = {
        "wall_s": wall,
        "agent_steps": int(model.num_timesteps),
        "agent_steps_per_s": model.num_timesteps / wall,
        "sub_envs": int(venv.num_envs),
    }
    (out / "timing.json").write_text(json.dumps(timing, indent=1))
    record = {"env_kwargs": dict(env_kwargs), "ppo": settings, "arenas": arenas, "seed": seed}
    (out / "args.json").write_text(json.dumps({**record, "n_timesteps": n_timesteps}, indent=1))
    versions = {**package_versions(VERSIONED), "git_commit": git_commit()}
    (out / "versions.json").write_text(json.dumps(versions, indent=1))
    venv.close()
    return {"model": model, "timing": timing}


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line (see the module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train the shared PPO policy")
    t.add_argument("-n", "--n-timesteps", type=int, default=200_000, help="agent steps")
    t.add_argument("--arenas", type=int, default=4, help="arenas stacked into the VecEnv")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--out", type=Path, default=None, help="run folder (runs/swarm/ppo_seed<s>)")
    e = sub.add_parser("evaluate", help="score a policy beside the baselines")
    e.add_argument(
        "--model", type=Path, action="append", default=[], help="a model.zip (repeatable)"
    )
    e.add_argument("--skip-baselines", action="store_true", help="score the models only")
    e.add_argument("--episodes", type=int, default=100)
    e.add_argument("--max-cycles", type=int, default=None, help="steps per episode")
    e.add_argument("--seed", type=int, default=1_000_000)
    e.add_argument("--out", type=Path, default=None, help="write the scores as JSON here")
    e.add_argument(
        "--plot",
        type=Path,
        default=None,
        help="draw each policy's first translation and rotation episodes into this PNG",
    )
    for q in (t, e):
        q.add_argument("--env-kwargs", nargs="*", default=[], help="swarm_v0 arguments, name:value")
    args = p.parse_args(argv)
    for name in ("n_timesteps", "arenas", "episodes"):
        if getattr(args, name, 1) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    """Train or evaluate (see the module docstring)."""
    args = parse_args(argv)
    env_kwargs = {**DEFAULT_ENV_KWARGS, **parse_env_kwargs(args.env_kwargs)}
    if args.command == "train":
        out = args.out or Path("runs/swarm") / f"ppo_seed{args.seed}"
        done = train(env_kwargs, args.n_timesteps, args.arenas, args.seed, out)
        print(json.dumps(done["timing"]))
        print(f"wrote {out}")
        return 0
    sb3, _ = _sb3_and_supersuit()
    gamma_max = float(env_kwargs.get("gamma_max", 6.0))
    policies: dict[str, WalkerPolicy] = {}
    if not args.skip_baselines:
        policies["no_nudges"] = no_nudges(gamma_max=gamma_max)
        policies["local_rule"] = local_rule(gamma_max=gamma_max)
    for k, path in enumerate(args.model):
        name = "ppo" if len(args.model) == 1 else f"ppo[{k}] {path.parent.name}"
        policies[name] = sb3_policy(sb3.PPO.load(path, device="cpu"))
    scores = {
        name: evaluate(policy, env_kwargs, args.episodes, args.seed, args.max_cycles)
        for name, policy in policies.items()
    }
    for name, score in scores.items():
        s = score["summary"]["commanded_fraction"]
        per_mode = ", ".join(
            f"{mode} {v['commanded_fraction']['mean']:.3f}"
            for mode, v in score["summary_by_mode"].items()
        )
        print(
            f"{name:12s} commanded fraction {s['mean']:.3f} +- {s['ci95']:.3f} "
            f"(n = {s['n']}; {per_mode})"
        )
    if args.plot is not None:
        from agents.plots import plot_walker_protocols
        from cilia_envs.swarm import TARGET_MODES

        traces = {
            (name, mode): trace_episode(policy, env_kwargs, args.seed + k, mode, args.max_cycles)
            for name, policy in policies.items()
            for k, mode in enumerate(TARGET_MODES)
        }
        args.plot.parent.mkdir(parents=True, exist_ok=True)
        plot_walker_protocols(traces, args.plot)
        print(f"wrote {args.plot}")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"env_kwargs": env_kwargs, "scores": scores}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
