"""Record the bit-for-bit replay scenarios of ``tests/envs/test_replay.py``.

Every scenario is one entry of :data:`SCENARIOS`: which env, its kwargs (with ``vibration``
and ``task`` always given explicitly, so that a change of the envs' defaults does not change
what a recording replays), the seeds, the steps, where to reset and which frames to hash.
:func:`run_scenario` plays a scenario and returns everything it produced as flat arrays
(observations, rewards, terminations, truncations, infos, rendered frames' SHA-256, the final
engine state); the test replays the recorded actions and asks for the same bytes.

Re-record (only when a behaviour change is intended; say so in the commit)::

    PYTHONPATH=. NUMBA_NUM_THREADS=1 python tests/envs/record_replay.py

which rewrites ``tests/envs/data/replay.npz`` (compressed, about 0.3 MB). Recording with
``--check`` instead replays against the stored file and prints the scenarios that differ.
A task renamed by a later change is renamed here (the ``task=`` strings), not re-recorded.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import cilia_envs  # noqa: F401 (registers the envs)
from cilia_envs.envs.tasks import ModeSwitchTask, ShuttleTask, Task
from cilia_envs.physics.vibration import VibrationMap

DATA = Path(__file__).parent / "data" / "replay.npz"


@dataclass
class NumpyShuttle(Task):
    """The shuttle rule (no dwell) written in NumPy, as a user's task would be (Python path)."""

    name = "numpy-shuttle"
    dims = (1,)
    n_obs = 1
    charged = True

    def reset(self, b, rng, core):
        """Draw the commanded end."""
        self.state[b] = (1.0 if rng.random() < 0.5 else -1.0), 0.0

    def step(self, core, active):
        """Progress towards the commanded end, +1 and a flip on arrival."""
        target = self.state[:, 0]
        reward = target * core.displacement[:, 0] / core.position_limit
        met = active & (target * core.position[:, 0] >= 0.9 * core.position_limit)
        self.state[:, 0] = np.where(met, -target, target)
        return np.where(active, reward + met, 0.0), np.zeros(len(active), dtype=bool)

    def observe(self, n_envs):
        """The commanded end."""
        return self.state[:, :1].copy()

    def obs_bounds(self):
        """``[-1, 1]``."""
        return np.array([-1.0]), np.array([1.0])

    def info(self):
        """``target_end``."""
        return {"target_end": self.state[:, 0].astype(np.int64)}


@dataclass(frozen=True)
class WrappedMap:
    """A GammaMap that is not a VibrationMap (the core applies it in Python)."""

    inner: VibrationMap

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def controls(self, gamma):
        """The wrapped map's controls."""
        return self.inner.controls(gamma)


ISO = VibrationMap.isotropic()
BIDI = VibrationMap.bidirectional()
W1, W2, CIL = "CiliaWalker1D-v0", "CiliaWalker2D-v0", "CiliaSingleCilium-v0"
#: The single cilium's step when the scenarios were recorded (the env's default then; the
#: default became 5e-5 s, issue 15): pinned, so they still replay the same numerics.
CIL_DT = 1.25e-5
#: The swarm's engine when its scenarios were recorded (now symplectic Euler at 5 ms).
SWARM_ENGINE = {"scheme": "euler", "physics_dt": 0.001}
#: The swarm's engine since 0.2 (its default): pinned, as the walkers' HEUN_ENGINE is.
SWARM_SYMPLECTIC = {"scheme": "symplectic", "physics_dt": 0.005}
#: The swarm scenarios recorded before 0.3 pin ``observe_mode=False`` (the default since
#: puts the mode block before the task's one-hot), so their observations replay the same bytes.
#: The walker envs' engine when their scenarios were recorded (the default until Heun at 10 ms,
#: issue 15): pinned, so they still replay the same numerics.
WALKER_ENGINE = {"scheme": "euler", "physics_dt": 0.005}
#: The walker scenarios recorded before 0.3 pin ``observe_mode=False`` (the default since
#: appends the mode block), so their observations replay the same bytes.
#: The walker envs' engine since: Heun at the default step rule (10 ms, finer within the
#: arena's contact limit; ``envs/stability.default_physics_dt``).
HEUN_ENGINE = {"scheme": "heun"}
#: Gamma levels of the scenarios with a Discrete action (the 2D recipe's, agents/hyperparams).
LEVELS = (0.0, 1.1, 2.0, 3.0, 4.5, 6.0)

#: name -> scenario. ``kind``: ``single`` (gym.make), ``vector`` (the native vector env,
#: ``num_envs`` etc. in ``vector``), ``swarm`` (swarm_v0.parallel_env). ``resets``: step ->
#: seed of an extra reset before that step (``"mask"`` in a disabled-autoreset vector env:
#: reset the sub-envs that ended). ``frames``: steps after which ``render()`` is hashed
#: (step 0: after the reset). ``action_range``: the uniform actions' range (default -1.2..1.2,
#: clipping included). The single-cilium env has no ``vibration`` argument.
SCENARIOS: dict[str, dict[str, Any]] = {
    "w1d_shuttle": dict(
        kind="single",
        id=W1,
        seed=1,
        steps=80,
        resets={50: 7, 65: None},
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=BIDI,
            task="shuttle",
            **WALKER_ENGINE,
        ),
    ),
    "w1d_nudges_cilia": dict(
        kind="single",
        id=W1,
        seed=2,
        steps=60,
        action_range=(0.2, 1.2),
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=BIDI,
            task="shuttle",
            nudges=True,
            observe_cilia=True,
            init="aligned",
            track_length_cm=8.0,
            **WALKER_ENGINE,
        ),
    ),
    "w1d_none_polar": dict(
        kind="single",
        id=W1,
        seed=3,
        steps=40,
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=ISO,
            task="none",
            design="square5",
            gamma_cost=0.0,
            **WALKER_ENGINE,
        ),
    ),
    "w1d_python_task_map": dict(
        kind="single",
        id=W1,
        seed=4,
        steps=60,
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=WrappedMap(BIDI),
            task=NumpyShuttle(),
            nudges=True,
            observe_cilia=True,
            **WALKER_ENGINE,
        ),
    ),
    "w1d_dwell": dict(
        kind="single",
        id=W1,
        seed=5,
        steps=120,
        action_range=(0.0, 1.2),
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=BIDI,
            task=ShuttleTask(dwell_s=0.3, reach=0.5),
            track_length_cm=5.0,
            **WALKER_ENGINE,
        ),
    ),
    "w2d_modes": dict(
        kind="single",
        id=W2,
        seed=1,
        steps=60,
        resets={40: 11},
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=ISO,
            task="modes_handed",
            **WALKER_ENGINE,
        ),
    ),
    "w2d_modes_fast_switch": dict(
        kind="single",
        id=W2,
        seed=2,
        steps=80,
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=ISO,
            nudges=True,
            task=ModeSwitchTask(hold_min_s=0.5, hold_max_s=1.5),
            **WALKER_ENGINE,
        ),
    ),
    "w2d_nudges_cilia": dict(
        kind="single",
        id=W2,
        seed=3,
        steps=80,
        action_range=(0.3, 1.2),
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=ISO,
            task="modes_handed",
            nudges=True,
            observe_cilia=True,
            init="vortex",
            arena_radius_cm=2.5,
            scheme=WALKER_ENGINE["scheme"],
            physics_dt=0.0008,  # the arena's impact limit at this size (envs/stability.py)
        ),
    ),
    "w2d_none_bistable": dict(
        kind="single",
        id=W2,
        seed=4,
        steps=40,
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=BIDI,
            task="none",
            design="bidirectional5",
            observe_cilia=True,
            **WALKER_ENGINE,
        ),
    ),
    "w2d_square10": dict(
        kind="single",
        id=W2,
        seed=5,
        steps=20,
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=VibrationMap.isotropic(spacing_cm=0.3),
            task="modes_handed",
            design="square10",
            init="aligned",
            **WALKER_ENGINE,
        ),
    ),
    "w2d_python_map": dict(
        kind="single",
        id=W2,
        seed=6,
        steps=40,
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=WrappedMap(ISO),
            task="modes_handed",
            nudges=True,
            **WALKER_ENGINE,
        ),
    ),
    "w1d_shuttle_heun": dict(
        kind="single",
        id=W1,
        seed=13,
        steps=60,
        resets={40: 17},
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=BIDI,
            task="shuttle",
            nudges=True,
            **HEUN_ENGINE,
        ),
    ),
    "w2d_motion_heun": dict(
        kind="single",
        id=W2,
        seed=13,
        steps=60,
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=VibrationMap.isotropic_erratic(),
            task="modes",
            **HEUN_ENGINE,
        ),
    ),
    "vec_w2d_heun_nudges": dict(
        kind="vector",
        id=W2,
        seed=14,
        steps=30,
        vector=dict(num_envs=3, max_episode_steps=12, autoreset_mode="NextStep"),
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=ISO,
            task="modes_handed",
            nudges=True,
            **HEUN_ENGINE,
        ),
    ),
    "cilium_shuttle": dict(
        kind="single",
        id=CIL,
        seed=1,
        steps=30,
        resets={20: 3},
        kwargs=dict(task="shuttle", physics_dt=CIL_DT),
    ),
    "cilium_dwell_none": dict(
        kind="single",
        id=CIL,
        seed=2,
        steps=20,
        kwargs=dict(task=ShuttleTask(dwell_s=0.05), init="aligned", physics_dt=CIL_DT),
    ),
    "render_w1d": dict(
        kind="single",
        id=W1,
        seed=7,
        steps=12,
        frames=(0, 5, 12),
        render_mode="rgb_array",
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=BIDI,
            task="shuttle",
            trail_length=8,
            **WALKER_ENGINE,
        ),
    ),
    "render_w2d": dict(
        kind="single",
        id=W2,
        seed=7,
        steps=12,
        frames=(0, 5, 12),
        render_mode="rgb_array",
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=ISO,
            task="modes_handed",
            nudges=True,
            trail_length=8,
            **WALKER_ENGINE,
        ),
    ),
    "render_cilium": dict(
        kind="single",
        id=CIL,
        seed=7,
        steps=6,
        frames=(0, 6),
        render_mode="rgb_array",
        kwargs=dict(task="shuttle", physics_dt=CIL_DT),
    ),
    "vec_w1d_next_step": dict(
        kind="vector",
        id=W1,
        seed=10,
        steps=30,
        vector=dict(num_envs=3, max_episode_steps=7, autoreset_mode="NextStep"),
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=[BIDI, VibrationMap.bidirectional(), BIDI],
            task="shuttle",
            nudges=True,
            **WALKER_ENGINE,
        ),
    ),
    "vec_w1d_same_step_parallel": dict(
        kind="vector",
        id=W1,
        seed=11,
        steps=25,
        vector=dict(num_envs=5, max_episode_steps=6, autoreset_mode="SameStep"),
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=BIDI,
            task="shuttle",
            observe_cilia=True,
            **WALKER_ENGINE,
        ),
    ),
    "vec_w2d_next_step_parallel": dict(
        kind="vector",
        id=W2,
        seed=12,
        steps=25,
        vector=dict(num_envs=4, max_episode_steps=9, autoreset_mode="NextStep"),
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=ISO,
            task="modes_handed",
            nudges=True,
            observe_cilia=True,
            **WALKER_ENGINE,
        ),
    ),
    "vec_w2d_same_step": dict(
        kind="vector",
        id=W2,
        seed=13,
        steps=25,
        vector=dict(num_envs=2, max_episode_steps=5, autoreset_mode="SameStep"),
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=ISO,
            task="modes_handed",
            **WALKER_ENGINE,
        ),
    ),
    "vec_w2d_disabled": dict(
        kind="vector",
        id=W2,
        seed=14,
        steps=20,
        resets={8: "mask", 16: "mask"},
        vector=dict(num_envs=3, max_episode_steps=4, autoreset_mode="Disabled"),
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=WrappedMap(ISO),
            task="none",
            **WALKER_ENGINE,
        ),
    ),
    "vec_w2d_render": dict(
        kind="vector",
        id=W2,
        seed=15,
        steps=6,
        frames=(0, 6),
        render_mode="rgb_array",
        vector=dict(num_envs=2, max_episode_steps=4, autoreset_mode="NextStep"),
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=ISO,
            task="modes_handed",
            trail_length=5,
            **WALKER_ENGINE,
        ),
    ),
    "vec_cilium_next_step": dict(
        kind="vector",
        id=CIL,
        seed=16,
        steps=12,
        vector=dict(num_envs=2, max_episode_steps=5, autoreset_mode="NextStep"),
        kwargs=dict(task="shuttle", physics_dt=CIL_DT),
    ),
    "vec_cilium_same_step": dict(
        kind="vector",
        id=CIL,
        seed=17,
        steps=10,
        vector=dict(num_envs=2, max_episode_steps=4, autoreset_mode="SameStep"),
        kwargs=dict(task="none", physics_dt=CIL_DT),
    ),
    "w2d_motion_observed": dict(
        kind="single",
        id=W2,
        seed=22,
        steps=60,
        kwargs=dict(vibration=VibrationMap.isotropic_erratic(), task="modes", **HEUN_ENGINE),
    ),
    "w2d_levels_decisions": dict(
        kind="single",
        id=W2,
        seed=23,
        steps=20,
        resets={12: 5},
        kwargs=dict(
            vibration=VibrationMap.isotropic_erratic(),
            task="modes",
            gamma_levels=LEVELS,
            decision_steps=5,
            **HEUN_ENGINE,
        ),
    ),
    "w2d_handed_nudges_decisions": dict(
        kind="single",
        id=W2,
        seed=24,
        steps=20,
        kwargs=dict(
            vibration=ISO,
            task="modes_handed",
            nudges=True,
            decision_steps=3,
            decision_reward="sum",
            **HEUN_ENGINE,
        ),
    ),
    "vec_w2d_decisions_next_step": dict(
        kind="vector",
        id=W2,
        seed=25,
        steps=15,
        vector=dict(num_envs=3, max_episode_steps=6, autoreset_mode="NextStep"),
        kwargs=dict(
            vibration=VibrationMap.isotropic_erratic(),
            task="modes",
            gamma_levels=LEVELS,
            decision_steps=4,
            **HEUN_ENGINE,
        ),
    ),
    "swarm": dict(
        kind="swarm",
        seed=20,
        steps=40,
        action_range=(0.2, 1.2),
        frames=(0, 40),
        render_mode="rgb_array",
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3
            vibration=ISO,
            task="mode",
            design="square5",
            n_walkers=3,
            k_neighbors=2,
            nudges=True,
            arena_radius_cm=6.0,
            trail_length=10,
            **SWARM_ENGINE,
        ),
    ),
    "swarm_shared_none": dict(
        kind="swarm",
        seed=21,
        steps=15,
        kwargs=dict(
            observe_mode=False,  # the observation recorded before 0.3 (no block for "none")
            vibration=VibrationMap.isotropic(spacing_cm=0.3),
            task="none",
            n_walkers=2,
            shared_plate=True,
            **SWARM_ENGINE,
        ),
    ),
    # 0.3's swarm defaults: the mode block, per-walker Discrete levels (0 parks a walker: its
    # label kept, no credit) held for 4 intervals; two episodes truncated at 5 decisions
    "swarm_levels_decisions": dict(
        kind="swarm",
        seed=27,
        steps=10,
        resets={5: 23},
        frames=(0, 10),
        render_mode="rgb_array",
        kwargs=dict(
            vibration=ISO,
            task="mode",
            design="square5",
            n_walkers=3,
            k_neighbors=2,
            arena_radius_cm=6.0,
            init="aligned",
            trail_length=10,
            gamma_levels=LEVELS,
            decision_steps=4,
            max_cycles=5,
            **SWARM_SYMPLECTIC,
        ),
    ),
    # the Box action with nudges on one plate, the mode block with its nudge entries, decisions
    # of 3 intervals with the summed reward
    "swarm_shared_nudges_decisions_sum": dict(
        kind="swarm",
        seed=24,
        steps=12,
        action_range=(-1.2, 1.2),
        kwargs=dict(
            vibration=ISO,
            task="mode",
            design="square5",
            n_walkers=3,
            k_neighbors=1,
            nudges=True,
            shared_plate=True,
            arena_radius_cm=6.0,
            decision_steps=3,
            decision_reward="sum",
            **SWARM_SYMPLECTIC,
        ),
    ),
}


def _frame_hash(frame: np.ndarray) -> str:
    frame = np.ascontiguousarray(frame)
    header = f"{frame.dtype.str}{frame.shape}".encode()
    return hashlib.sha256(header + frame.tobytes()).hexdigest()


def _as_array(value: Any) -> np.ndarray:
    """A value of an obs/info as an array (object arrays of observations: NaN where None)."""
    if isinstance(value, np.ndarray) and value.dtype == object:
        filled = [v for v in value if v is not None]
        shape = np.shape(filled[0]) if filled else ()
        rows = [np.full(shape, np.nan) if v is None else np.asarray(v, float) for v in value]
        return np.stack(rows) if rows else np.zeros(0)
    return np.asarray(value)


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    if isinstance(value, dict):
        for key in sorted(value):
            _flatten(f"{prefix}.{key}", value[key], out)
    elif isinstance(value, tuple):
        for k, item in enumerate(value):
            _flatten(f"{prefix}.{k}", item, out)
    else:
        out[prefix] = _as_array(value)


class _Series:
    """Per-step values keyed by name; a key missing at some steps keeps its step indices."""

    def __init__(self) -> None:
        self.values: dict[str, list[np.ndarray]] = {}
        self.steps: dict[str, list[int]] = {}

    def add(self, step: int, name: str, value: Any) -> None:
        flat: dict[str, np.ndarray] = {}
        _flatten(name, value, flat)
        for key, arr in flat.items():
            self.values.setdefault(key, []).append(arr)
            self.steps.setdefault(key, []).append(step)

    def arrays(self, n_steps: int) -> dict[str, np.ndarray]:
        out = {}
        for key, rows in self.values.items():
            shapes = {r.shape for r in rows}
            if len(shapes) == 1:
                out[key] = np.stack(rows)
            else:  # e.g. obs of different shape: keep one array per step
                for step, r in zip(self.steps[key], rows, strict=True):
                    out[f"{key}#{step}"] = r
            if len(self.steps[key]) != n_steps:
                out[f"{key}@steps"] = np.asarray(self.steps[key], dtype=np.int64)
        return out


def _engine_state(core: Any) -> dict[str, np.ndarray]:
    """Every array field of the core's physics state (``y``/``rng``... or ``X``/``V``...)."""
    state = core.state
    return {k: np.asarray(v) for k, v in sorted(vars(state).items()) if isinstance(v, np.ndarray)}


def _actions(spec: dict[str, Any], shape: tuple[int, ...]) -> np.ndarray:
    rng = np.random.default_rng(1000 + spec["seed"])
    if spec["kwargs"].get("gamma_levels"):  # a Discrete action: uniform level indices
        n = len(spec["kwargs"]["gamma_levels"])
        return rng.integers(0, n, (spec["steps"], *shape))
    low, high = spec.get("action_range", (-1.2, 1.2))
    return rng.uniform(low, high, (spec["steps"], *shape)).astype(np.float32)


def make(spec: dict[str, Any]) -> Any:
    """The env of a scenario."""
    mode = spec.get("render_mode")
    if spec["kind"] == "single":
        return gym.make(spec["id"], render_mode=mode, **spec["kwargs"])
    if spec["kind"] == "vector":
        return gym.make_vec(
            spec["id"],
            vectorization_mode="vector_entry_point",
            render_mode=mode,
            **spec["vector"],
            **spec["kwargs"],
        )
    from cilia_envs import swarm_v0

    return swarm_v0.parallel_env(render_mode=mode, **spec["kwargs"])


def run_scenario(spec: dict[str, Any], actions: np.ndarray | None = None) -> dict[str, Any]:
    """Play a scenario (with ``actions``, or fresh seeded ones) and return its flat arrays."""
    env = make(spec)
    series = _Series()
    frames: list[str] = []
    frame_steps = spec.get("frames", ())
    resets = spec.get("resets", {})
    swarm = spec["kind"] == "swarm"
    if swarm:
        agents = env.possible_agents
        shape = (len(agents), *env.action_space(agents[0]).shape)
    else:
        shape = env.action_space.shape
    if actions is None:
        actions = _actions(spec, shape)
    obs, info = env.reset(seed=spec["seed"])
    series.add(0, "obs", obs)
    series.add(0, "info", info)
    if swarm:
        series.add(0, "state", env.state())
    done = None

    def grab(step: int) -> None:
        if step in frame_steps:
            frame = env.render()
            for f in frame if isinstance(frame, tuple) else (frame,):
                frames.append(_frame_hash(f))

    grab(0)
    for t in range(spec["steps"]):
        if t and t in resets:
            seed = resets[t]
            if seed == "mask":
                obs, info = env.reset(options={"reset_mask": done})
            else:
                obs, info = env.reset(seed=seed)
            series.add(t, "reset_obs", obs)
            series.add(t, "reset_info", info)
        act = actions[t]
        if swarm:
            act = {a: act[i] for i, a in enumerate(env.possible_agents)}
        obs, reward, terminated, truncated, info = env.step(act)
        step = t + 1
        series.add(step, "obs", obs)
        series.add(step, "reward", reward)
        series.add(step, "terminated", terminated)
        series.add(step, "truncated", truncated)
        series.add(step, "info", info)
        if swarm:
            series.add(step, "state", env.state())
        done = np.logical_or(terminated, truncated)
        grab(step)
    result = series.arrays(spec["steps"] + 1)
    result["actions"] = actions
    result["frames"] = np.asarray(frames, dtype="<U64")
    for key, value in _engine_state(env.unwrapped.core if not swarm else env.core).items():
        result[f"engine.{key}"] = value
    env.close()
    return result


def same_bytes(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal dtype, shape and bytes (bit for bit: -0.0 differs from 0.0, NaNs must match)."""
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def record(names: list[str]) -> dict[str, np.ndarray]:
    """``{scenario/key: array}`` of the scenarios ``names``."""
    data = {}
    for name in names:
        for key, value in run_scenario(SCENARIOS[name]).items():
            data[f"{name}/{key}"] = value
    return data


def main(argv: list[str] | None = None) -> int:
    """Record every scenario into :data:`DATA` (or ``--check`` against it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare, do not write")
    parser.add_argument("--out", type=Path, default=DATA)
    args = parser.parse_args(argv)
    if args.check:
        stored = np.load(args.out)
        bad = []
        for name, spec in SCENARIOS.items():
            prefix = f"{name}/"
            actions = stored[f"{prefix}actions"]
            got = run_scenario(spec, actions)
            want = {k[len(prefix) :]: stored[k] for k in stored.files if k.startswith(prefix)}
            same = set(got) == set(want) and all(same_bytes(got[k], want[k]) for k in want)
            print(f"{name}: {'same' if same else 'DIFFERS'}")
            if not same:
                bad.append(name)
        return 1 if bad else 0
    data = record(list(SCENARIOS))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(args.out, **data)
    print(f"wrote {args.out} ({args.out.stat().st_size / 1e3:.0f} kB, {len(SCENARIOS)} scenarios)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
