"""The evaluation protocol: every policy, learned or not, is scored the same way, on every env.

A :class:`EvalProtocol` fixes the episodes: ``n_episodes`` episodes of the env's registered
length (or ``max_steps``), episode ``i`` reset with seed ``seed + i`` (disjoint from the
training seeds, which start at 0), ``batch`` of them side by side. A policy is anything with
``policy(obs, info) -> actions`` on batched arrays and an optional ``reset(seeds)`` called with
the episodes' seeds before they start (policies with their own randomness seed it from these,
so a rerun gives the same numbers bit for bit).

One loop (:func:`run_episodes`) serves every env; what differs is behind two small interfaces:

* an **episode batch** steps B episodes and hands out batched arrays: :class:`VectorEpisodes`
  for a registered Gymnasium id (the native vector env, autoreset off: the walkers
  CiliaWalker1D-v0/CiliaWalker2D-v0, the single cilium CiliaSingleCilium-v0, the plate env
  CiliaSwarm-v0), :class:`ParallelEpisodes` for a PettingZoo parallel env of
  :data:`PARALLEL_ENVS` (``swarm_v0``: B arenas stepped in lockstep, arrays ``(B, W, ...)``
  over the W walkers);
* a **meter** (:class:`Meter`) accumulates the measures of the B episodes one control interval
  at a time. The env's task chooses it (:func:`meter_for`) by its type (:data:`TASK_METERS`,
  looked up along the type's MRO, so a subclass of a task is metered as its base): every core
  has a ``task``, the walker, cilium and plate envs' a :class:`~cilia_envs.envs.tasks.Task`,
  swarm_v0's a :mod:`~cilia_envs.envs.swarm_task` type.

Measures per episode, by meter:

* walker and cilium tasks (:data:`MEASURES`; :class:`ModesMeter`, :class:`MotionMeter`,
  :class:`ShuttleMeter`, :class:`NoTaskMeter`):

  - ``return``: the sum of the env's rewards;
  - ``commanded_fraction``: the fraction of control intervals spent doing what the task
    commands: for the mode-switching tasks (2D) the credited mode (the classifier's mode over
    an interval the plate drove, ``info["driven"]``: a coasting walker below the map's onset
    does not count, :func:`~cilia_envs.envs.task_rules.credited_mode`) does the commanded mode or
    motion of that interval (this is the task's reward without its costs); for the shuttle
    task (1D) the credited mode is a translation towards the commanded end;
  - ``switches``: successful switches: for the mode-switching task, command changes after which
    the walker is in the newly commanded mode for at least ``success_hold_s`` seconds in a row
    before the command changes again; for the shuttle task, arrivals at the commanded end (each
    reverses the command);
  - ``commands``: command changes in the episode (what ``switches`` can at most reach);
  - ``switch_success``: for the mode tasks, ``switches / commands`` (NaN without a command
    change, and for the shuttle task, whose command changes on each success);
  - ``switch_time``: for the mode tasks, the median over the episode's command changes of the
    time (s) from a change to the start of the first stretch of ``success_hold_s`` in the newly
    commanded mode; a change never met before the next one counts with the time it lasted (a
    lower bound), one still unmet when the episode ends is left out; NaN without such changes
    (and for the shuttle task);
  - ``gamma_energy``: ``sum_t Gamma_t^2 control_dt`` (s): at a fixed frequency the plate's
    kinetic energy per cycle grows as ``(A omega)^2 ~ Gamma^2``, so this is the vibration
    energy up to a constant factor;
  - ``mean_gamma``: the time average of Gamma;

* CiliaSwarm-v0's ``"spin_fraction"`` task (:data:`PLATE_MEASURES`, :class:`BandMeter`):
  ``time_in_band``, the fraction of intervals with ``|f - c| <= band`` (``info["in_band"]``,
  ``f`` the fraction of walkers spinning, ``c`` the command in force during the interval);
  ``mean_error``, the time average of ``|f - c|``; ``return``, ``mean_gamma`` and
  ``gamma_energy`` as above;

* swarm_v0's ``"mode"`` task (:data:`SWARM_MEASURES`, :class:`SwarmModeMeter`):
  ``commanded_fraction``, the time average of the fraction of walkers in the commanded mode
  (the shared reward without its costs; rotation in either sense); ``return``, the mean over
  walkers of their summed rewards; ``commanded_fraction_translation`` and
  ``commanded_fraction_rotation``, the same fraction on the episodes that command that mode
  and NaN on the others (so their summaries are the per-mode scores). Episode ``i`` commands
  :data:`~cilia_envs.envs.swarm_task.TARGET_MODES` ``[i % 2]`` (even: translation, odd:
  rotation), so both modes are scored equally often (:meth:`Meter.reset_options`).

:func:`summarize` gives the mean, the standard deviation and the half-width of the 95% Student-t
interval of the mean over episodes for each measure (a NaN entry left out).
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, ClassVar
from typing import Protocol as TypingProtocol

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray
from scipy import stats

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.plate_task import SpinFractionTask
from cilia_envs.envs.swarm_task import TARGET_MODES, SwarmModeTask
from cilia_envs.envs.task_rules import credited_modes
from cilia_envs.envs.tasks import (
    ModeSwitchTask,
    MotionSwitchTask,
    ShuttleTask,
    Task,
    motion_matches,
)
from cilia_envs.validation import check_positive

#: Per-episode measures of the walker and cilium tasks, in the order tables list them.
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
#: Per-episode measures of CiliaSwarm-v0's spin_fraction task, in the order tables list them.
PLATE_MEASURES = ("time_in_band", "mean_error", "return", "mean_gamma", "gamma_energy")
#: Per-episode measures of swarm_v0's mode task, in the order tables list them.
SWARM_MEASURES = (
    "commanded_fraction",
    "commanded_fraction_translation",
    "commanded_fraction_rotation",
    "return",
)
#: PettingZoo parallel envs the protocol runs (:class:`ParallelEpisodes`): name ->
#: ``"module:function"`` of the ``parallel_env`` constructor. Every other id is a Gymnasium id.
PARALLEL_ENVS = {"swarm_v0": "cilia_envs.swarm_v0:parallel_env"}


class Policy(TypingProtocol):
    """A batched policy: ``(B, ...)`` observations and the info dict -> ``(B, ...)`` actions.

    On a Gymnasium vector env the arrays are ``(B, obs_dim)`` and ``(B, A)`` (or ``(B,)`` level
    indices); on a PettingZoo env (:class:`ParallelEpisodes`) ``(B, W, obs_dim)`` and
    ``(B, W, A)``, W the agents.
    """

    def __call__(self, obs: NDArray[np.float32], info: Mapping[str, Any]) -> NDArray[Any]:
        """Actions for the next control interval."""
        ...


#: Builds the policy for one batch of episodes from its env: the Gymnasium vector env, or the
#: :class:`ParallelEpisodes` of a PettingZoo env.
PolicyFactory = Callable[[Any], Policy]


@dataclass(frozen=True)
class EvalProtocol:
    """Which episodes a policy is scored on.

    Attributes:
        n_episodes: number of episodes (the issue asks for at least 100).
        seed: seed of episode 0; episode i uses ``seed + i``.
        batch: episodes run side by side (one vector env, or that many PettingZoo envs).
        success_hold_s: time (s) in the new mode that makes a command change a successful switch.
        max_steps: control intervals per episode; None: the env's registered length (a
            Gymnasium env's ``max_episode_steps``, swarm_v0's ``max_cycles``).
    """

    n_episodes: int = 100
    seed: int = 1_000_000
    batch: int = 100
    success_hold_s: float = 1.0
    max_steps: int | None = None

    def __post_init__(self) -> None:
        for name in ("n_episodes", "batch"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        check_positive("success_hold_s", self.success_hold_s)
        if self.max_steps is not None and (
            not isinstance(self.max_steps, int)
            or isinstance(self.max_steps, bool)
            or self.max_steps < 1
        ):
            raise ValueError(
                f"max_steps must be a positive integer or None, got {self.max_steps!r}"
            )

    def to_dict(self) -> dict[str, Any]:
        """The fields as a dict; ``max_steps`` only when set (files before it had none)."""
        out = asdict(self)
        if out["max_steps"] is None:
            del out["max_steps"]
        return out


def gamma_controls(venv: Any) -> tuple[float, float, int]:
    """``(gamma_max, control_dt, action size)`` of a walker env: what a Gamma policy is built on."""
    return (
        float(venv.unwrapped.gamma_max),
        float(venv.unwrapped.control_dt),
        venv.single_action_space.shape[0],
    )


def credited(info: Mapping[str, Any]) -> NDArray[np.int64]:
    """The modes the tasks credit (:func:`~cilia_envs.envs.task_rules.credited_modes`).

    The walker envs' ``info["driven"]`` says whether the plate drove the interval; the single
    cilium has no drive threshold (its mode is classified from its own motion) and no such key.
    """
    if "driven" not in info:
        return np.asarray(info["mode"], dtype=np.int64)
    return credited_modes(info["mode"], info["driven"])


# -- traces -----------------------------------------------------------------------------------
@dataclass
class Trace:
    """One walker or cilium episode's time series, for plotting a protocol (Gamma(t), modes).

    ``command`` holds the info entry ``command_name`` (the task's command; -1 without a task)
    after each step; ``position`` is ``obs[0]`` after each step (``x / (L_track / 2)`` on a
    track, ``x / R`` in the arena).
    """

    command_name: str = ""
    time: list[float] = field(default_factory=list)
    gamma: list[float] = field(default_factory=list)
    mode: list[int] = field(default_factory=list)
    command: list[int] = field(default_factory=list)
    actions: list[list[float]] = field(default_factory=list)
    position: list[float] = field(default_factory=list)


@dataclass
class PlateTrace(Trace):
    """A CiliaSwarm-v0 episode (:func:`agents.plots.plot_protocols` draws it).

    ``command`` is the commanded fraction in force during each interval, ``mode`` the fraction
    of walkers spinning at its end, ``band`` the env's at-level tolerance; no ``position``.
    """

    command_name: str = "commanded_fraction"
    command: list[float] = field(default_factory=list)
    mode: list[float] = field(default_factory=list)
    band: float = 0.0


@dataclass
class SwarmTrace:
    """A swarm_v0 episode (:func:`agents.plots.plot_walker_protocols` draws it).

    ``time`` (s, the end of each control interval), ``gamma`` (the mean of the walkers'
    Gamma), ``actions`` ``(T, W, A)`` (Gamma entry, force x, force y, torque), ``in_target``
    ``(T, W)`` bool, the commanded mode ``target`` and the episode's ``commanded_fraction``.
    """

    target: str = ""
    time: list[float] = field(default_factory=list)
    gamma: list[float] = field(default_factory=list)
    actions: list[list[list[float]]] = field(default_factory=list)
    in_target: list[list[bool]] = field(default_factory=list)
    commanded_fraction: float = math.nan


# -- meters -----------------------------------------------------------------------------------
class Meter:
    """Accumulates the measures of B parallel episodes, one control interval at a time.

    The contract the loop (:func:`run_episodes`) relies on: the meter is built from the reset
    ``obs`` and ``info``; per step, :meth:`record` (for traced episodes) and then
    :meth:`update` see the arrays after the step, with ``active`` the episodes not yet ended
    before it (an ended episode's entries are ignored); :meth:`results` gives one value per
    episode for every name of :attr:`measures`.

    Class attributes:
        measures: the per-episode measures, in table order.
        command_key: the info entry holding the task's command ("" without one).
    """

    measures: ClassVar[tuple[str, ...]] = ()
    command_key: ClassVar[str] = ""

    def __init__(
        self,
        n: int,
        control_dt: float,
        obs: NDArray[Any],
        info: Mapping[str, Any],
        protocol: EvalProtocol,
    ) -> None:
        self.n = n
        self.control_dt = control_dt
        self.protocol = protocol
        self.start(obs, info)

    def start(self, obs: NDArray[Any], info: Mapping[str, Any]) -> None:
        """Set up the accumulators from the reset ``obs`` and ``info`` (subclasses extend)."""

    @classmethod
    def reset_options(cls, episode: int) -> dict[str, Any] | None:
        """The reset options of the protocol's episode ``episode`` (None: the env's draw)."""
        return None

    def update(
        self, obs: NDArray, reward: NDArray, info: Mapping[str, Any], active: NDArray[np.bool_]
    ) -> None:
        """Add one interval of the episodes still running (``active``)."""
        raise NotImplementedError

    def results(self) -> dict[str, NDArray[np.float64]]:
        """Per-episode measures, ``(B,)`` each, keyed as :attr:`measures`."""
        raise NotImplementedError

    def new_trace(self, b: int, config: Any) -> Any:
        """An empty trace of episode ``b`` (``config``: the env's config)."""
        return Trace(command_name=self.command_key)

    def record(
        self, trace: Any, b: int, obs: NDArray, info: Mapping[str, Any], actions: NDArray
    ) -> None:
        """Append episode ``b``'s step (called before :meth:`update` of the same step)."""

    def finish_trace(self, trace: Any, b: int) -> None:
        """Complete episode ``b``'s trace once the batch has ended."""


class WalkerMeter(Meter):
    """Base of the walker and cilium meters: the measures of :data:`MEASURES`.

    ``command`` is the task's command in force during the interval (the info of the step
    before); subclasses say what "doing what is commanded" means and count successes.
    """

    measures = MEASURES

    def start(self, obs: NDArray[Any], info: Mapping[str, Any]) -> None:
        """The accumulators of :attr:`measures` (see :meth:`Meter.start`)."""
        super().start(obs, info)
        n = self.n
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

    def record(
        self, trace: Trace, b: int, obs: NDArray, info: Mapping[str, Any], actions: NDArray
    ) -> None:
        """Time, Gamma, mode, the command after the step, the actions and ``obs[b, 0]``.

        The mode is -1 for an env whose ``info`` has none (the plate's passive task).
        """
        trace.time.append(float(info["time"][b]))
        trace.gamma.append(float(info["gamma"][b]))
        trace.mode.append(int(info["mode"][b]) if "mode" in info else -1)
        trace.command.append(int(info[self.command_key][b]) if self.command_key else -1)
        trace.actions.append([float(a) for a in np.atleast_1d(actions[b])])
        trace.position.append(float(obs[b, 0]))


class NoTaskMeter(WalkerMeter):
    """A task without a command (``task="none"``, or a user's task): return and vibration."""


class ModesMeter(WalkerMeter):
    """The handed mode-switching task (:class:`~cilia_envs.envs.tasks.ModeSwitchTask`).

    The credited mode equals the commanded one.
    """

    command_key = "commanded_mode"

    def start(self, obs: NDArray[Any], info: Mapping[str, Any]) -> None:
        """The accumulators of :attr:`measures` (see :meth:`Meter.start`)."""
        super().start(obs, info)
        n = self.n
        self.hold_steps = max(1, round(self.protocol.success_hold_s / self.control_dt))
        self.run = np.zeros(n, dtype=np.int64)
        self.after_change = np.zeros(n, dtype=bool)
        self.counted = np.zeros(n, dtype=bool)
        self.since_change = np.zeros(n, dtype=np.int64)
        self.delays: list[list[float]] = [[] for _ in range(n)]

    def on_target(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.bool_]:
        """The credited mode is the command in force."""
        return credited(info) == self.command

    def count(self, on_target: NDArray[np.bool_], changed: NDArray[np.bool_]) -> NDArray:
        """A command change met for ``hold_steps`` in a row; the delays on the way."""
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
        """:class:`WalkerMeter`'s, with ``switch_time`` and ``switch_success``."""
        out = super().results()
        out["switch_time"] = np.array([np.median(d) if d else np.nan for d in self.delays])
        commands = out["commands"]
        out["switch_success"] = np.where(
            commands > 0, out["switches"] / np.maximum(commands, 1), np.nan
        )
        return out


class MotionMeter(ModesMeter):
    """The translate-or-spin task (:class:`~cilia_envs.envs.tasks.MotionSwitchTask`)."""

    command_key = "commanded_motion"

    def on_target(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.bool_]:
        """The credited mode does the commanded motion (:func:`motion_matches`)."""
        return motion_matches(credited(info), self.command)


class ShuttleMeter(WalkerMeter):
    """The shuttle task (:class:`~cilia_envs.envs.tasks.ShuttleTask`: 1D walker, single cilium).

    ``obs[:, 0]`` is ``x / (L_track / 2)`` in both track envs; the direction of motion is the
    sign of its change over the interval (their velocity entries sit at different indices).
    """

    command_key = "target_end"

    def start(self, obs: NDArray[Any], info: Mapping[str, Any]) -> None:
        """The accumulators of :attr:`measures` (see :meth:`Meter.start`)."""
        super().start(obs, info)
        self.position = np.asarray(obs[:, 0], dtype=np.float64).copy()

    def on_target(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.bool_]:
        """A credited translation towards the commanded end."""
        position = np.asarray(obs[:, 0], dtype=np.float64)
        direction = np.sign(position - self.position)
        self.position = position.copy()
        moving = credited(info) == Mode.TRANSLATION
        return moving & (direction == self.command)

    def count(self, on_target: NDArray[np.bool_], changed: NDArray[np.bool_]) -> NDArray:
        """An arrival reverses the command: each change is one."""
        return changed.astype(np.float64)


class BandMeter(Meter):
    """CiliaSwarm-v0's ``"spin_fraction"`` task: :data:`PLATE_MEASURES`.

    The command in force during an interval is the ``info["commanded_fraction"]`` of the step
    before; ``time_in_band`` reads the env's ``info["in_band"]``, ``mean_error`` is
    ``|info["spin_fraction"] - command|``.
    """

    measures = PLATE_MEASURES
    command_key = "commanded_fraction"

    def start(self, obs: NDArray[Any], info: Mapping[str, Any]) -> None:
        """The accumulators of :attr:`measures` (see :meth:`Meter.start`)."""
        super().start(obs, info)
        n = self.n
        self.command = np.asarray(info[self.command_key], dtype=np.float64).copy()
        self.sums = {k: np.zeros(n) for k in ("in_band", "error", "return", "gamma", "gamma2")}
        self.steps = np.zeros(n)

    def update(
        self, obs: NDArray, reward: NDArray, info: Mapping[str, Any], active: NDArray[np.bool_]
    ) -> None:
        """Add one interval of the episodes still running (``active``)."""
        gamma = np.asarray(info["gamma"])
        error = np.abs(np.asarray(info["spin_fraction"]) - self.command)
        for key, value in (
            ("in_band", np.asarray(info["in_band"], dtype=float)),
            ("error", error),
            ("return", np.asarray(reward)),
            ("gamma", gamma),
            ("gamma2", gamma**2 * self.control_dt),
        ):
            self.sums[key] += np.where(active, value, 0.0)
        self.steps += active
        self.command = np.where(active, np.asarray(info[self.command_key]), self.command)

    def results(self) -> dict[str, NDArray[np.float64]]:
        """Time averages (``time_in_band``, ``mean_error``, ``mean_gamma``) and sums."""
        steps = np.maximum(self.steps, 1)
        s = self.sums
        return {
            "time_in_band": s["in_band"] / steps,
            "mean_error": s["error"] / steps,
            "return": s["return"].copy(),
            "mean_gamma": s["gamma"] / steps,
            "gamma_energy": s["gamma2"].copy(),
        }

    def new_trace(self, b: int, config: Any) -> PlateTrace:
        """An empty trace with the env's band."""
        return PlateTrace(band=float(config.band))

    def record(
        self, trace: PlateTrace, b: int, obs: NDArray, info: Mapping[str, Any], actions: NDArray
    ) -> None:
        """Time, Gamma, actions, the command in force and the fraction spinning."""
        trace.time.append(float(info["time"][b]))
        trace.gamma.append(float(info["gamma"][b]))
        trace.actions.append([float(a) for a in np.atleast_1d(actions[b])])
        trace.command.append(float(self.command[b]))
        trace.mode.append(float(info["spin_fraction"][b]))


class SwarmModeMeter(Meter):
    """swarm_v0's ``"mode"`` task: :data:`SWARM_MEASURES` (episodes alternate the command).

    Reads ``info["in_target"]`` ``(B, W)`` (whether each walker is in its arena's commanded
    mode, :meth:`~cilia_envs.envs.swarm_core.SwarmCore.in_target`), ``info["target"]`` ``(B,)``
    (the command's index in :data:`~cilia_envs.envs.swarm_task.TARGET_MODES`) and the
    ``(B, W)`` rewards.
    """

    measures = SWARM_MEASURES
    command_key = "target"

    def start(self, obs: NDArray[Any], info: Mapping[str, Any]) -> None:
        """The accumulators of :attr:`measures` (see :meth:`Meter.start`)."""
        super().start(obs, info)
        n = self.n
        self.targets = np.asarray(info["target"], dtype=np.int64).copy()
        self.fractions: list[list[float]] = [[] for _ in range(n)]
        self.returns = np.zeros(n)

    @classmethod
    def reset_options(cls, episode: int) -> dict[str, Any]:
        """Even episodes command translation, odd ones rotation."""
        return {"target_mode": TARGET_MODES[episode % len(TARGET_MODES)]}

    def update(
        self, obs: NDArray, reward: NDArray, info: Mapping[str, Any], active: NDArray[np.bool_]
    ) -> None:
        """Add one interval of the episodes still running (``active``)."""
        hit = np.asarray(info["in_target"])
        for b in np.flatnonzero(active):
            self.fractions[b].append(float(hit[b].mean()))
        self.returns += np.where(active, np.asarray(reward).mean(axis=1), 0.0)

    def results(self) -> dict[str, NDArray[np.float64]]:
        """Time-averaged fraction in the commanded mode, overall and per commanded mode."""
        fraction = np.array([np.mean(f) if f else np.nan for f in self.fractions])
        out = {"commanded_fraction": fraction}
        for k, mode in enumerate(TARGET_MODES):
            out[f"commanded_fraction_{mode}"] = np.where(self.targets == k, fraction, np.nan)
        out["return"] = self.returns.copy()
        return {name: out[name] for name in self.measures}

    def new_trace(self, b: int, config: Any) -> SwarmTrace:
        """An empty trace naming the episode's commanded mode."""
        return SwarmTrace(target=TARGET_MODES[int(self.targets[b])])

    def record(
        self, trace: SwarmTrace, b: int, obs: NDArray, info: Mapping[str, Any], actions: NDArray
    ) -> None:
        """Time, the walkers' mean Gamma, every walker's actions and whether it is in the mode."""
        trace.time.append(float(info["time"][b, 0]))
        trace.gamma.append(float(np.asarray(info["gamma"][b]).mean()))
        trace.actions.append(np.asarray(actions[b], dtype=np.float64).tolist())
        trace.in_target.append([bool(x) for x in info["in_target"][b]])

    def finish_trace(self, trace: SwarmTrace, b: int) -> None:
        """The episode's commanded fraction, as :meth:`results` scores it."""
        trace.commanded_fraction = float(np.mean(self.fractions[b]))


#: Meter of each task type (the walker, cilium and plate envs' :class:`~cilia_envs.envs.tasks.Task`
#: types, swarm_v0's :mod:`~cilia_envs.envs.swarm_task` types); a task is metered by the first
#: type of its MRO listed here (a user's :class:`~cilia_envs.envs.tasks.Task` gets return and
#: vibration measures). A new task type adds an entry.
TASK_METERS: dict[type, type[Meter]] = {
    Task: NoTaskMeter,
    ShuttleTask: ShuttleMeter,
    ModeSwitchTask: ModesMeter,
    MotionSwitchTask: MotionMeter,
    SpinFractionTask: BandMeter,
    SwarmModeTask: SwarmModeMeter,
}


def meter_for(core: Any) -> type[Meter]:
    """The meter of an env core's task (see the module docstring).

    Args:
        core: the env's core; its ``task`` (every core has one) picks the meter by type.

    Raises:
        ValueError: the env's task has no meter (swarm_v0's passive task).
    """
    task = core.task
    meter = next((TASK_METERS[t] for t in type(task).__mro__ if t in TASK_METERS), None)
    if meter is None:
        scored = sorted(t.__name__ for t in TASK_METERS)
        raise ValueError(
            f"no meter for task {task.name!r} ({type(task).__name__}); the evaluation scores "
            f"the task types {scored} and their subclasses"
        )
    return meter


# -- episode batches --------------------------------------------------------------------------
class EpisodeBatch(TypingProtocol):
    """B episodes stepped together: what :func:`run_episodes` needs of an env.

    Attributes:
        num_envs: B.
        control_dt: the control interval (s).
        max_steps: steps after which every episode is truncated.
        config: the env's config (the meter's trace reads it).
        meter: the meter class of the env's task (:func:`meter_for`).
        policy_env: what a :data:`PolicyFactory` is called with.
    """

    num_envs: int
    control_dt: float
    max_steps: int
    config: Any
    meter: type[Meter]
    policy_env: Any

    def reset(
        self, seeds: Sequence[int], options: Sequence[dict[str, Any] | None]
    ) -> tuple[NDArray, dict[str, Any]]:
        """Reset episode b with ``seeds[b]`` and ``options[b]``; batched obs and info."""
        ...

    def as_actions(self, actions: Any) -> NDArray:
        """A policy's output as the array :meth:`step` takes."""
        ...

    def step(self, actions: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray, dict]:
        """``obs, reward, terminated, truncated, info`` of one interval, batched."""
        ...

    def close(self) -> None:
        """Release the envs."""
        ...


def _with_length(kwargs: dict[str, Any], key: str, max_steps: int | None) -> dict[str, Any]:
    """``kwargs`` with ``key = max_steps`` (when set); a different value there is an error."""
    if max_steps is None:
        return kwargs
    if kwargs.get(key, max_steps) != max_steps:
        raise ValueError(
            f"the protocol's max_steps={max_steps} and the env argument {key}={kwargs[key]} "
            "disagree; give the episode length once"
        )
    return {**kwargs, key: max_steps}


def make_eval_env(env_id: str, n: int, env_kwargs: Mapping[str, Any]) -> gym.vector.VectorEnv:
    """The native vector env the protocol runs on (no autoreset: one episode per sub-env)."""
    return gym.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode="Disabled",
        **dict(env_kwargs),
    )


class VectorEpisodes:
    """A registered Gymnasium id's native vector env (autoreset off) as an :class:`EpisodeBatch`.

    The policy factory gets the vector env; actions are cast to float32 (level indices
    included, as the env accepts them).
    """

    def __init__(
        self, env_id: str, n: int, env_kwargs: Mapping[str, Any], max_steps: int | None = None
    ) -> None:
        kwargs = _with_length(dict(env_kwargs), "max_episode_steps", max_steps)
        self.env = make_eval_env(env_id, n, kwargs)
        base = self.env.unwrapped
        self.num_envs = n
        self.control_dt = float(base.control_dt)
        self.max_steps = int(base.max_episode_steps)
        self.config = base.config
        self.meter = meter_for(base.core)
        self.policy_env = self.env

    def reset(
        self, seeds: Sequence[int], options: Sequence[dict[str, Any] | None]
    ) -> tuple[NDArray, dict[str, Any]]:
        """Reset sub-env b with ``seeds[b]`` (a vector env takes no per-episode options)."""
        if any(o is not None for o in options):
            raise ValueError("a vector env's episodes take no per-episode reset options")
        return self.env.reset(seed=list(seeds))

    def as_actions(self, actions: Any) -> NDArray[np.float32]:
        """``(B, A)`` float32 (or ``(B,)`` level indices as float32)."""
        return np.asarray(actions, dtype=np.float32)

    def step(self, actions: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray, dict]:
        """One interval of every sub-env."""
        obs, reward, terminated, truncated, info = self.env.step(actions)
        return obs, np.asarray(reward), terminated, truncated, info

    def close(self) -> None:
        """Close the vector env."""
        self.env.close()


class ParallelEpisodes:
    """B PettingZoo parallel envs of :data:`PARALLEL_ENVS`, stepped in lockstep.

    Arrays are ``(B, W, ...)`` in ``possible_agents`` order: observations, actions, rewards and
    every per-agent info entry; ``terminated``/``truncated`` are ``(B,)`` (any agent's). An
    arena whose episode ended is not stepped again (its last arrays are repeated). For swarm_v0
    the info also gets the core's ``in_target`` ``(B, W)`` and ``target`` ``(B,)`` (the
    commanded mode's index), which its per-agent info does not carry. The policy factory gets
    this object (``envs``, ``possible_agents``, ``config``).
    """

    def __init__(
        self, env_id: str, n: int, env_kwargs: Mapping[str, Any], max_steps: int | None = None
    ) -> None:
        module, _, name = PARALLEL_ENVS[env_id].partition(":")
        make = getattr(importlib.import_module(module), name)
        kwargs = _with_length(dict(env_kwargs), "max_cycles", max_steps)
        self.envs = [make(**kwargs) for _ in range(n)]
        first = self.envs[0]
        self.possible_agents = list(first.possible_agents)
        self.num_envs = n
        self.config = first.config
        self.control_dt = float(first.config.control_dt)
        self.max_steps = int(first.max_cycles)
        self.meter = meter_for(first.core)
        self.policy_env = self
        self._last: list[tuple[dict, dict]] = []

    def _batched(self, obs: list[dict], infos: list[dict]) -> tuple[NDArray, dict[str, NDArray]]:
        agents = self.possible_agents
        stacked = np.stack([np.stack([o[a] for a in agents]) for o in obs])
        keys = infos[0][agents[0]].keys()
        info = {k: np.array([[i[a][k] for a in agents] for i in infos]) for k in keys}
        info["in_target"] = np.stack([env.core.in_target()[0] for env in self.envs])
        info["target"] = np.array([int(env.core.target[0]) for env in self.envs])
        return stacked, info

    def reset(
        self, seeds: Sequence[int], options: Sequence[dict[str, Any] | None]
    ) -> tuple[NDArray, dict[str, NDArray]]:
        """Reset arena b with ``seeds[b]`` and ``options[b]``."""
        results = [
            env.reset(seed=int(s), options=o)
            for env, s, o in zip(self.envs, seeds, options, strict=True)
        ]
        self._last = [(obs, info) for obs, info in results]
        return self._batched([r[0] for r in results], [r[1] for r in results])

    def as_actions(self, actions: Any) -> NDArray:
        """``(B, W, A)`` as the policy gave them."""
        return np.asarray(actions)

    def step(self, actions: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray, dict]:
        """One interval of every arena still running."""
        B, W = self.num_envs, len(self.possible_agents)
        rewards = np.zeros((B, W))
        terminated = np.ones(B, dtype=bool)
        truncated = np.ones(B, dtype=bool)
        obs, infos = [], []
        for b, env in enumerate(self.envs):
            if not env.agents:  # ended: keep its last arrays
                obs.append(self._last[b][0])
                infos.append(self._last[b][1])
                continue
            o, r, term, trunc, info = env.step(
                dict(zip(self.possible_agents, actions[b], strict=True))
            )
            rewards[b] = [r[a] for a in self.possible_agents]
            terminated[b] = any(term.values())
            truncated[b] = any(trunc.values())
            obs.append(o)
            infos.append(info)
            self._last[b] = (o, info)
        stacked, info = self._batched(obs, infos)
        return stacked, rewards, terminated, truncated, info

    def close(self) -> None:
        """Close every env."""
        for env in self.envs:
            env.close()


def open_episodes(
    env_id: str, n: int, env_kwargs: Mapping[str, Any], max_steps: int | None = None
) -> VectorEpisodes | ParallelEpisodes:
    """The :class:`EpisodeBatch` of ``n`` episodes of ``env_id`` (see :data:`PARALLEL_ENVS`)."""
    cls = ParallelEpisodes if env_id in PARALLEL_ENVS else VectorEpisodes
    return cls(env_id, n, env_kwargs, max_steps)


# -- the loop ---------------------------------------------------------------------------------
def _run(
    make_policy: PolicyFactory,
    env_id: str,
    env_kwargs: Mapping[str, Any] | None,
    protocol: EvalProtocol,
    traced: Sequence[int],
) -> tuple[dict[str, NDArray[np.float64]], dict[int, Any]]:
    """The protocol's per-episode measures and the traces of the episodes ``traced``."""
    env_kwargs = dict(env_kwargs or {})
    parts: list[dict[str, NDArray[np.float64]]] = []
    traces: dict[int, Any] = {}
    measures: tuple[str, ...] = ()
    for start in range(0, protocol.n_episodes, protocol.batch):
        n = min(protocol.batch, protocol.n_episodes - start)
        episodes = open_episodes(env_id, n, env_kwargs, protocol.max_steps)
        policy = make_policy(episodes.policy_env)
        seeds = [protocol.seed + start + b for b in range(n)]
        if hasattr(policy, "reset"):
            policy.reset(seeds)
        wanted = [i - start for i in traced if start <= i < start + n]
        part, batch_traces = _run_batch(episodes, policy, start, seeds, protocol, wanted)
        parts.append(part)
        traces.update({start + b: t for b, t in batch_traces.items()})
        measures = episodes.meter.measures
        episodes.close()
    return {k: np.concatenate([p[k] for p in parts]) for k in measures}, traces


def _run_batch(
    episodes: EpisodeBatch,
    policy: Policy,
    start: int,
    seeds: Sequence[int],
    protocol: EvalProtocol,
    traced: Sequence[int],
) -> tuple[dict[str, NDArray[np.float64]], dict[int, Any]]:
    """Step one batch to its episodes' ends; its measures and the traces of ``traced``."""
    options = [episodes.meter.reset_options(start + b) for b in range(len(seeds))]
    obs, info = episodes.reset(seeds, options)
    meter = episodes.meter(len(seeds), episodes.control_dt, obs, info, protocol)
    traces = {b: meter.new_trace(b, episodes.config) for b in traced}
    active = np.ones(len(seeds), dtype=bool)
    for _ in range(episodes.max_steps):
        actions = episodes.as_actions(policy(obs, info))
        obs, reward, terminated, truncated, info = episodes.step(actions)
        for b, trace in traces.items():
            if active[b]:
                meter.record(trace, b, obs, info, actions)
        meter.update(obs, reward, info, active)
        active &= ~(np.asarray(terminated) | np.asarray(truncated))
        if not active.any():
            break
    for b, trace in traces.items():
        meter.finish_trace(trace, b)
    return meter.results(), traces


def run_episodes(
    make_policy: PolicyFactory,
    env_id: str,
    env_kwargs: Mapping[str, Any] | None = None,
    protocol: EvalProtocol | None = None,
) -> tuple[dict[str, NDArray[np.float64]], Any]:
    """Run the protocol's episodes; return the per-episode measures and episode 0's trace.

    Args:
        make_policy: called with each batch's env (:attr:`EpisodeBatch.policy_env`), returns
            the policy for it.
        env_id: a registered Gymnasium id or a name of :data:`PARALLEL_ENVS`.
        env_kwargs: env arguments.
        protocol: the episodes (default :class:`EvalProtocol`).

    Returns:
        The measures of the task's meter (:func:`meter_for`), ``(n_episodes,)`` each, and the
        meter's trace of episode 0 (:class:`Trace`, :class:`PlateTrace` or
        :class:`SwarmTrace`).
    """
    protocol = protocol or EvalProtocol()
    episodes, traces = _run(make_policy, env_id, env_kwargs, protocol, (0,))
    return episodes, traces[0]


def trace_episodes(
    make_policy: PolicyFactory,
    env_id: str,
    env_kwargs: Mapping[str, Any] | None,
    protocol: EvalProtocol,
    episodes: Sequence[int],
) -> list[Any]:
    """The traces of the protocol's episodes ``episodes`` (indices below ``n_episodes``).

    The protocol's first ``max(episodes) + 1`` episodes are run (the same episodes it scores:
    a batch replays its episodes whatever its size).

    Raises:
        ValueError: an index is not one of the protocol's episodes.
    """
    if not episodes or min(episodes) < 0 or max(episodes) >= protocol.n_episodes:
        raise ValueError(f"episodes must lie in [0, {protocol.n_episodes}), got {list(episodes)!r}")
    first = EvalProtocol(
        n_episodes=max(episodes) + 1,
        seed=protocol.seed,
        batch=protocol.batch,
        success_hold_s=protocol.success_hold_s,
        max_steps=protocol.max_steps,
    )
    _, traces = _run(make_policy, env_id, env_kwargs, first, episodes)
    return [traces[i] for i in episodes]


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


@dataclass
class EvalResult:
    """Per-episode measures, their summary and the trace of episode 0.

    Attributes:
        name: the policy's label.
        env_id: the env scored on.
        env_kwargs: its arguments.
        protocol: the episodes.
        episodes: per-episode values of each measure of the task's meter.
        summary: :func:`summarize` of ``episodes``.
        trace: the meter's trace of episode 0.
        kind: ``"open-loop"``, ``"feedback"`` or ``"learned"`` (set by :mod:`agents.evaluation`).
        from_scratch: for a learned policy, whether it was trained without a warm start (no
            teacher in its run record); None for a baseline (nothing was trained).
        teacher: the warm start's teacher (``agents/train.py --warm-start``), else None.
    """

    name: str
    env_id: str
    env_kwargs: dict[str, Any]
    protocol: EvalProtocol
    episodes: dict[str, list[float]]
    summary: dict[str, dict[str, float]]
    trace: Any
    kind: str = ""
    from_scratch: bool | None = None
    teacher: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict: name, kind, from_scratch, teacher first."""
        out = asdict(self)
        out["protocol"] = self.protocol.to_dict()
        head = ("name", "kind", "from_scratch", "teacher")
        return {**{k: out[k] for k in head}, **{k: v for k, v in out.items() if k not in head}}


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
    :mod:`agents.evaluation`) scored under the same protocol (same seeds, same count), so the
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
