"""The evaluation protocol: every policy, learned or not, is scored the same way.

A :class:`Protocol` fixes the episodes: ``n_episodes`` episodes of the env's registered length,
episode ``i`` reset with seed ``seed + i`` (disjoint from the training seeds, which start at 0),
run batched on the native vector env. A policy is anything with ``policy(obs, info) -> actions``
on ``(B, ...)`` arrays and an optional ``reset(seeds)`` called with the episodes' seeds before
they start (policies with their own randomness seed it from these, so a rerun gives the same
numbers bit for bit).

Per episode the protocol records (:data:`MEASURES`):

* ``return``: the sum of the env's rewards;
* ``commanded_fraction``: the fraction of control intervals spent doing what the task commands:
  for the mode-switching tasks (2D) the credited mode (the classifier's mode over an interval
  the plate drove, ``info["driven"]``: a coasting walker below the map's onset does not count,
  :func:`~cilia_envs.envs.tasks.credited_mode`) does the commanded mode or motion of that
  interval (this is the task's reward without its costs); for the shuttle task (1D) the
  credited mode is a translation towards the commanded end;
* ``switches``: successful switches: for the mode-switching task, command changes after which the
  walker is in the newly commanded mode for at least ``success_hold_s`` seconds in a row before the
  command changes again; for the shuttle task, arrivals at the commanded end (each reverses the
  command);
* ``commands``: command changes in the episode (what ``switches`` can at most reach);
* ``switch_success``: for the mode tasks, ``switches / commands`` (NaN without a command
  change, and for the shuttle task, whose command changes on each success);
* ``switch_time``: for the mode tasks, the median over the episode's command changes of the
  time (s) from a change to the start of the first stretch of ``success_hold_s`` in the newly
  commanded mode; a change never met before the next one counts with the time it lasted (a
  lower bound), one still unmet when the episode ends is left out; NaN without such changes
  (and for the shuttle task);
* ``gamma_energy``: ``sum_t Gamma_t^2 control_dt`` (s): at a fixed frequency the plate's kinetic
  energy per cycle grows as ``(A omega)^2 ~ Gamma^2``, so this is the vibration energy up to a
  constant factor;
* ``mean_gamma``: the time average of Gamma.

:func:`summarize` gives the mean, the standard deviation and the half-width of the 95% Student-t
interval of the mean over episodes for each measure.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any
from typing import Protocol as TypingProtocol

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray
from scipy import stats

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.tasks import credited_modes, motion_matches
from cilia_envs.validation import check_positive

#: Per-episode measures, in the order tables list them.
MEASURES = (
    "return",
    "commanded_fraction",
    "switches",
    "commands",
    "switch_success",
    "switch_time",
    "gamma_energy",
    "mean_gamma",
)


class Policy(TypingProtocol):
    """A batched policy: ``(B, obs_dim)`` observations and the info dict -> ``(B, A)`` actions."""

    def __call__(self, obs: NDArray[np.float32], info: Mapping[str, Any]) -> NDArray[Any]:
        """Actions for the next control interval."""
        ...


#: Builds the policy for one batch of episodes from its vector env.
PolicyFactory = Callable[[gym.vector.VectorEnv], Policy]


@dataclass(frozen=True)
class EvalProtocol:
    """Which episodes a policy is scored on.

    Attributes:
        n_episodes: number of episodes (the issue asks for at least 100).
        seed: seed of episode 0; episode i uses ``seed + i``.
        batch: episodes run side by side in one vector env.
        success_hold_s: time (s) in the new mode that makes a command change a successful switch.
    """

    n_episodes: int = 100
    seed: int = 1_000_000
    batch: int = 100
    success_hold_s: float = 1.0

    def __post_init__(self) -> None:
        for name in ("n_episodes", "batch"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        check_positive("success_hold_s", self.success_hold_s)


def credited(info: Mapping[str, Any]) -> NDArray[np.int64]:
    """The modes the tasks credit (:func:`~cilia_envs.envs.tasks.credited_modes`).

    The walker envs' ``info["driven"]`` says whether the plate drove the interval; the single
    cilium has no drive threshold (its mode is classified from its own motion) and no such key.
    """
    if "driven" not in info:
        return np.asarray(info["mode"], dtype=np.int64)
    return credited_modes(info["mode"], info["driven"])


class _Meter:
    """Accumulates the measures of B parallel episodes, one control interval at a time.

    ``command`` is the task's command in force during the interval (the info of the step
    before); subclasses say what "doing what is commanded" means and count successes.
    """

    command_key = ""

    def __init__(self, n: int, control_dt: float, info: Mapping[str, Any]) -> None:
        self.control_dt = control_dt
        self.values = {name: np.zeros(n) for name in MEASURES}
        self.steps = np.zeros(n, dtype=np.int64)
        self.command = np.asarray(info[self.command_key]).copy() if self.command_key else None

    def on_target(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.bool_]:
        """Whether each walker did what the task commanded during the interval."""
        return np.zeros(len(self.steps), dtype=bool)

    def count(self, on_target: NDArray[np.bool_], changed: NDArray[np.bool_]) -> NDArray:
        """Successes completed in this interval (``changed``: the command just changed)."""
        return np.zeros(len(self.steps))

    def update(
        self, obs: NDArray, reward: NDArray, info: Mapping[str, Any], active: NDArray[np.bool_]
    ) -> None:
        """Add one interval of the episodes still running (``active``)."""
        v = self.values
        gamma = np.asarray(info["gamma"], dtype=np.float64)
        on_target = self.on_target(obs, info) & active
        changed = np.zeros(len(self.steps), dtype=bool)
        if self.command is not None:
            new = np.asarray(info[self.command_key])
            changed = active & (new != self.command)
            self.command = np.where(active, new, self.command)
        v["return"] += np.where(active, reward, 0.0)
        v["commanded_fraction"] += on_target
        v["switches"] += np.where(active, self.count(on_target, changed), 0.0)
        v["commands"] += changed
        v["gamma_energy"] += np.where(active, gamma**2 * self.control_dt, 0.0)
        v["mean_gamma"] += np.where(active, gamma, 0.0)
        self.steps += active

    def results(self) -> dict[str, NDArray[np.float64]]:
        """Per-episode measures (fractions and averages normalised by the episode length)."""
        out = {k: v.copy() for k, v in self.values.items()}
        length = np.maximum(self.steps, 1)
        out["commanded_fraction"] /= length
        out["mean_gamma"] /= length
        out["switch_time"] = np.full(len(self.steps), np.nan)
        out["switch_success"] = np.full(len(self.steps), np.nan)
        return out


class _NoTaskMeter(_Meter):
    """``task="none"``: return and vibration measures only."""


class _ModesMeter(_Meter):
    """The handed mode-switching task (``task="modes_handed"``): the mode equals the command."""

    command_key = "commanded_mode"

    def __init__(self, n: int, control_dt: float, info: Mapping[str, Any], hold_s: float):
        super().__init__(n, control_dt, info)
        self.hold_steps = max(1, round(hold_s / control_dt))
        self.run = np.zeros(n, dtype=np.int64)
        self.after_change = np.zeros(n, dtype=bool)
        self.counted = np.zeros(n, dtype=bool)
        self.since_change = np.zeros(n, dtype=np.int64)
        self.delays: list[list[float]] = [[] for _ in range(n)]

    def on_target(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.bool_]:
        return credited(info) == self.command

    def count(self, on_target: NDArray[np.bool_], changed: NDArray[np.bool_]) -> NDArray:
        self.since_change += 1
        self.run = np.where(on_target, self.run + 1, 0)
        success = self.after_change & ~self.counted & (self.run >= self.hold_steps)
        for b in np.flatnonzero(success):
            self.delays[b].append((self.since_change[b] - self.hold_steps) * self.control_dt)
        for b in np.flatnonzero(changed & self.after_change & ~self.counted):
            self.delays[b].append(self.since_change[b] * self.control_dt)  # unmet
        self.counted |= success
        self.after_change |= changed
        self.counted &= ~changed
        self.run = np.where(changed, 0, self.run)
        self.since_change = np.where(changed, 0, self.since_change)
        return success.astype(np.float64)

    def results(self) -> dict[str, NDArray[np.float64]]:
        out = super().results()
        out["switch_time"] = np.array([np.median(d) if d else np.nan for d in self.delays])
        commands = out["commands"]
        out["switch_success"] = np.where(
            commands > 0, out["switches"] / np.maximum(commands, 1), np.nan
        )
        return out


class _MotionMeter(_ModesMeter):
    """The translate-or-spin task (``task="modes"``, :func:`motion_matches`)."""

    command_key = "commanded_motion"

    def on_target(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.bool_]:
        return motion_matches(credited(info), self.command)


class _ShuttleMeter(_Meter):
    """The shuttle task (1D walker and single cilium; ``obs[:, 0]`` is ``x / (L_track / 2)``).

    The direction of motion is the sign of the change of ``obs[:, 0]`` over the interval, which
    both track envs observe in the same place (their velocity entries sit at different indices).
    """

    command_key = "target_end"

    def __init__(self, n: int, control_dt: float, info: Mapping[str, Any], obs: NDArray) -> None:
        super().__init__(n, control_dt, info)
        self.position = np.asarray(obs[:, 0], dtype=np.float64).copy()

    def on_target(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.bool_]:
        position = np.asarray(obs[:, 0], dtype=np.float64)
        direction = np.sign(position - self.position)
        self.position = position.copy()
        moving = credited(info) == Mode.TRANSLATION
        return moving & (direction == self.command)

    def count(self, on_target: NDArray[np.bool_], changed: NDArray[np.bool_]) -> NDArray:
        return changed.astype(np.float64)


#: Meter factory per task name, called as ``(n, control_dt, reset obs, reset info, hold_s)``;
#: a new task adds an entry here.
METERS: dict[str, Callable[..., _Meter]] = {
    "none": lambda n, dt, obs, info, hold_s: _NoTaskMeter(n, dt, info),
    "modes": lambda n, dt, obs, info, hold_s: _MotionMeter(n, dt, info, hold_s),
    "modes_handed": lambda n, dt, obs, info, hold_s: _ModesMeter(n, dt, info, hold_s),
    "shuttle": lambda n, dt, obs, info, hold_s: _ShuttleMeter(n, dt, info, obs),
}


@dataclass
class Trace:
    """One episode's time series, for plotting a protocol (Gamma(t) with its modes).

    ``command`` holds the info entry ``command_name`` (the task's command; -1 without a task);
    ``position`` is ``obs[0]`` after each step (``x / (L_track / 2)`` on a track, ``x / R`` in
    the arena).
    """

    command_name: str = ""
    time: list[float] = field(default_factory=list)
    gamma: list[float] = field(default_factory=list)
    mode: list[int] = field(default_factory=list)
    command: list[int] = field(default_factory=list)
    actions: list[list[float]] = field(default_factory=list)
    position: list[float] = field(default_factory=list)


@dataclass
class EvalResult:
    """Per-episode measures, their summary and the trace of episode 0.

    ``kind``: ``"open-loop"``, ``"feedback"`` or ``"learned"`` (set by :mod:`agents.evaluate`).
    """

    name: str
    env_id: str
    env_kwargs: dict[str, Any]
    protocol: EvalProtocol
    episodes: dict[str, list[float]]
    summary: dict[str, dict[str, float]]
    trace: Trace
    kind: str = ""

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return asdict(self)


def make_eval_env(env_id: str, n: int, env_kwargs: Mapping[str, Any]) -> gym.vector.VectorEnv:
    """The native vector env the protocol runs on (no autoreset: one episode per sub-env)."""
    return gym.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode="Disabled",
        **dict(env_kwargs),
    )


def run_episodes(
    make_policy: PolicyFactory,
    env_id: str,
    env_kwargs: Mapping[str, Any] | None = None,
    protocol: EvalProtocol | None = None,
) -> tuple[dict[str, NDArray[np.float64]], Trace]:
    """Run the protocol's episodes; return the per-episode measures and episode 0's trace.

    Args:
        make_policy: called with each batch's vector env, returns the policy for it.
        env_id: a registered walker id.
        env_kwargs: env arguments.
        protocol: the episodes (default :class:`EvalProtocol`).
    """
    protocol = protocol or EvalProtocol()
    env_kwargs = dict(env_kwargs or {})
    parts: list[dict[str, NDArray[np.float64]]] = []
    trace = Trace()
    for start in range(0, protocol.n_episodes, protocol.batch):
        n = min(protocol.batch, protocol.n_episodes - start)
        venv = make_eval_env(env_id, n, env_kwargs)
        pol = make_policy(venv)
        seeds = [protocol.seed + start + b for b in range(n)]
        if hasattr(pol, "reset"):
            pol.reset(seeds)
        parts.append(_run_batch(venv, pol, seeds, protocol, trace if start == 0 else None))
        venv.close()
    return {k: np.concatenate([p[k] for p in parts]) for k in MEASURES}, trace


def _run_batch(
    venv: gym.vector.VectorEnv,
    policy: Policy,
    seeds: Sequence[int],
    protocol: EvalProtocol,
    trace: Trace | None,
) -> dict[str, NDArray[np.float64]]:
    core = venv.unwrapped
    obs, info = venv.reset(seed=list(seeds))
    meter = METERS[core.core.task.name](
        len(seeds), float(core.control_dt), obs, info, protocol.success_hold_s
    )
    active = np.ones(len(seeds), dtype=bool)
    if trace is not None:
        trace.command_name = meter.command_key
    for _ in range(int(core.max_episode_steps)):
        actions = np.asarray(policy(obs, info), dtype=np.float32)
        obs, reward, terminated, truncated, info = venv.step(actions)
        meter.update(obs, np.asarray(reward), info, active)
        if trace is not None and active[0]:
            trace.time.append(float(info["time"][0]))
            trace.gamma.append(float(info["gamma"][0]))
            trace.mode.append(int(info["mode"][0]))
            trace.command.append(int(info[meter.command_key][0]) if meter.command_key else -1)
            trace.actions.append([float(a) for a in np.atleast_1d(actions[0])])
            trace.position.append(float(obs[0, 0]))
        active &= ~(terminated | truncated)
        if not active.any():
            break
    return meter.results()


def summarize(episodes: Mapping[str, NDArray[np.float64]]) -> dict[str, dict[str, float]]:
    """Mean, standard deviation, 95% t-interval half-width and count of each measure.

    NaN entries (a measure an episode does not define, such as ``switch_time`` without a
    command change) are left out; a measure with no finite entry has a NaN mean.
    """
    out: dict[str, dict[str, float]] = {}
    for name, values in episodes.items():
        x = np.asarray(values, dtype=np.float64)
        x = x[np.isfinite(x)]
        n = x.size
        mean = float(x.mean()) if n else math.nan
        std = float(x.std(ddof=1)) if n > 1 else 0.0
        half = float(stats.t.ppf(0.975, n - 1) * std / math.sqrt(n)) if n > 1 else math.inf
        out[name] = {"mean": mean, "std": std, "ci95": half, "n": n}
    return out


def evaluate(
    name: str,
    make_policy: PolicyFactory,
    env_id: str,
    env_kwargs: Mapping[str, Any] | None = None,
    protocol: EvalProtocol | None = None,
) -> EvalResult:
    """Score a policy under ``protocol`` (see :func:`run_episodes`); ``name`` labels it."""
    protocol = protocol or EvalProtocol()
    episodes, trace = run_episodes(make_policy, env_id, env_kwargs, protocol)
    return EvalResult(
        name=name,
        env_id=env_id,
        env_kwargs=dict(env_kwargs or {}),
        protocol=protocol,
        episodes={k: v.tolist() for k, v in episodes.items()},
        summary=summarize(episodes),
        trace=trace,
    )


def beats(a: EvalResult, b: EvalResult, measure: str = "return") -> bool:
    """Whether ``a``'s mean exceeds ``b``'s by more than the sum of both 95% half-widths."""
    sa, sb = a.summary[measure], b.summary[measure]
    return sa["mean"] - sb["mean"] > sa["ci95"] + sb["ci95"]


def paired_difference(
    a: Mapping[str, Any], b: Mapping[str, Any], measure: str = "commanded_fraction"
) -> dict[str, float]:
    """``a - b`` on the same episodes: the mean per-episode difference and its 95% interval.

    ``a`` and ``b`` are :class:`EvalResult` dicts (``to_dict``, or the JSON of
    :mod:`agents.evaluate`) scored under the same protocol (same seeds, same count), so the
    episode-to-episode spread they share (the commands, the initial cilia) cancels: the
    interval is the paired Student-t one, ``t_{0.975, n-1} s_d / sqrt(n)``.

    Raises:
        ValueError: the two were scored on other episodes.
    """
    if a["protocol"] != b["protocol"]:
        raise ValueError(
            f"a paired difference needs the same episodes, got {a['protocol']} and {b['protocol']}"
        )
    diff = np.asarray(a["episodes"][measure]) - np.asarray(b["episodes"][measure])
    return summarize({measure: diff})[measure]
