"""Baselines a learned policy must beat, as policy factories for :mod:`agents.protocol`.

Open loop (every schedule kind of :mod:`cilia_envs.schedules`, applied through its own
:class:`~cilia_envs.schedules.SchedulePolicy`):

* :func:`schedule_baseline` of a :class:`~cilia_envs.schedules.Constant` (the best one is picked
  by :func:`sweep`), a :class:`~cilia_envs.schedules.PulseTrain` (high-Gamma bursts that
  disorder the cilia, low Gamma to let them settle) or a :class:`~cilia_envs.schedules.Ramp`;
* :func:`random_gamma`: a random :class:`~cilia_envs.schedules.Steps` schedule per episode
  (Gamma uniform in ``[0, gamma_max]``, redrawn every ``hold_s`` seconds).

Feedback heuristics (they read the commanded and the current mode from ``info``):

* :class:`ShakeWhileWrong`: Gamma only, for ``task="modes"``: the top of the range while the
  walker does the other motion, the command's hold Gamma otherwise (memoryless);
* :class:`ShakeUntilMotion`: Gamma only, for ``task="modes"``: timed re-draws (stop, shake,
  settle) until the commanded motion appears;
* :class:`PulseUntilMode`: Gamma only; bursts and settles, as the pulse train, but only while the
  walker is not in the commanded mode, and holds a constant Gamma while it is;
* :class:`TrapAtTarget`: Gamma only, for a shuttle task with a dwell (the single cilium's
  default); a reversing-regime Gamma while the walker is away from the commanded end, a trapping
  one while it is there, so it stays through the dwell and reverses when the command flips;
* :class:`NudgeFeedback`: with ``nudges=True`` in 2D; a torque of the commanded handedness while
  a rotation is commanded and not achieved (the planning measurements: an angular impulse of about
  0.8 makes a vortex almost every time), a push towards the arena's centre and a braking torque
  while translation is commanded and not achieved, nothing otherwise;
* :class:`ShakeWhileOffBand`: Gamma only, for CiliaSwarm-v0: hold while the spinning fraction is
  in the band around the command, shake while it is off.

Per-walker policies of swarm_v0 (one policy shared by every walker, :class:`SharedPolicy`):

* :func:`no_nudges`: every walker asks for the same Gamma and pushes nothing (open loop);
* :func:`local_rule`: each walker pushes towards the commanded mode from its own observation.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from agents.protocol import EvalProtocol, EvalResult, Policy, PolicyFactory, evaluate
from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.motions import Motion, motion_matches, motion_of
from cilia_envs.schedules import GammaSchedule, SchedulePolicy, Steps

#: Gamma every swarm_v0 baseline holds (and the rule's walkers ask for): the paper's Fig 6 setting.
BASELINE_GAMMA = 1.5
#: A batched per-walker policy: ``(n, obs_dim)`` observations -> ``(n, A)`` actions.
WalkerPolicy = Callable[[NDArray[np.float32]], NDArray[np.float32]]


def schedule_baseline(schedule: GammaSchedule) -> PolicyFactory:
    """The open-loop policy applying ``schedule`` on every sub-env."""
    return schedule.policy


class PerEpisodeSchedules:
    """Applies its own schedule to each sub-env, drawn per episode from the episode's seed.

    Args:
        venv: the walker vector env.
        draw: ``draw(rng) -> GammaSchedule``; ``rng`` is seeded from the episode seed alone
            (with a stream key of its own, so it never replays the env's noise).
    """

    stream_key = 7

    def __init__(self, venv: gym.vector.VectorEnv, draw: Callable[..., GammaSchedule]) -> None:
        self.gamma_max = float(venv.unwrapped.gamma_max)
        self.shape = venv.single_action_space.shape
        self.draw = draw
        self.policies: list[SchedulePolicy] = []

    def reset(self, seeds: Sequence[int]) -> None:
        """Draw one schedule per episode."""
        rngs = [np.random.default_rng([int(s), self.stream_key]) for s in seeds]
        self.policies = [SchedulePolicy(self.draw(r), self.gamma_max, self.shape) for r in rngs]

    def __call__(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.float32]:
        """Each sub-env's schedule at its own time."""
        t = np.asarray(info["time"])
        return np.stack([p.action_for(t[b]) for b, p in enumerate(self.policies)])


def random_gamma(hold_s: float = 2.0) -> PolicyFactory:
    """Gamma uniform in ``[0, gamma_max]``, redrawn every ``hold_s`` s (a :class:`Steps` each)."""

    def make(venv: gym.vector.VectorEnv) -> PerEpisodeSchedules:
        base = venv.unwrapped
        duration = base.max_episode_steps * base.control_dt
        times = tuple(np.arange(0.0, duration, hold_s).tolist())
        gmax = float(base.gamma_max)
        return PerEpisodeSchedules(
            venv, lambda rng: Steps(times, tuple(rng.uniform(0.0, gmax, len(times)).tolist()))
        )

    return make


def _commanded_and_current(info: Mapping[str, Any]) -> tuple[NDArray, NDArray]:
    return np.asarray(info["commanded_mode"]), np.asarray(info["mode"])


def commanded_mode_met(info: Mapping[str, Any]) -> NDArray[np.bool_]:
    """Whether each walker does what its mode task commands (``modes`` or ``modes_handed``)."""
    mode = np.asarray(info["mode"])
    if "commanded_motion" in info:
        return motion_matches(mode, np.asarray(info["commanded_motion"]))
    return mode == np.asarray(info["commanded_mode"])


@dataclass
class GammaFeedback:
    """Base of the Gamma-only feedback heuristics: the env's ``gamma_max`` and action size."""

    gamma_max: float
    n_actions: int

    @classmethod
    def factory(cls, **kwargs: float) -> PolicyFactory:
        """A policy factory with these parameters."""
        return lambda venv: cls(
            float(venv.unwrapped.gamma_max), venv.single_action_space.shape[0], **kwargs
        )

    def actions(self, gamma: NDArray[np.float64]) -> NDArray[np.float32]:
        """Actions applying ``gamma`` (clipped to [0, gamma_max]) and no nudge."""
        out = np.zeros((len(gamma), self.n_actions), dtype=np.float32)
        out[:, 0] = 2.0 * np.clip(gamma, 0.0, self.gamma_max) / self.gamma_max - 1.0
        return out


@dataclass
class PulseUntilMode(GammaFeedback):
    """Gamma-only feedback: pulse until the commanded mode appears, then hold.

    While the walker is not in the commanded mode, Gamma follows a pulse train (``peak`` for
    ``burst_s``, then ``base`` for ``settle_s``, from the moment it left the mode); while it is,
    Gamma is ``hold``.
    """

    hold: float = 2.5
    peak: float = 6.0
    base: float = 1.5
    burst_s: float = 3.0
    settle_s: float = 7.0
    off_since: NDArray[np.float64] | None = None

    def reset(self, seeds: Sequence[int]) -> None:
        """Forget the pulse clocks."""
        self.off_since = np.zeros(len(seeds))

    def __call__(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.float32]:
        """The Gamma action of each sub-env."""
        t = np.asarray(info["time"], dtype=np.float64)
        on = commanded_mode_met(info)
        self.off_since = np.where(on, t, self.off_since)
        phase = np.mod(t - self.off_since, self.burst_s + self.settle_s)
        gamma = np.where(on, self.hold, np.where(phase < self.burst_s, self.peak, self.base))
        return self.actions(gamma)


@dataclass
class ShakeWhileWrong(GammaFeedback):
    """Gamma-only feedback for ``task="modes"`` without a clock: shake while the motion is wrong.

    Gamma is ``gamma_max`` (the disordering top of the range) while the walker translates when
    a spin is commanded or spins when a translation is, and the command's hold value
    (``hold_translate`` or ``hold_spin``) otherwise: while the commanded motion holds, and while
    the shaken cilia are disordered (neither motion), so that they re-order at the hold Gamma.
    A memoryless function of the classified mode and the command, both of which the policy's
    observation implies (velocity, rotation rate, one-hot command).
    """

    hold_translate: float = 3.0
    hold_spin: float = 1.1

    def __call__(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.float32]:
        """The Gamma action of each sub-env."""
        command = np.asarray(info["commanded_motion"])
        motion = motion_of(np.asarray(info["mode"]))
        wrong = (motion >= 0) & (motion != command)
        hold = np.where(command == Motion.SPIN, self.hold_spin, self.hold_translate)
        return self.actions(np.where(wrong, self.gamma_max, hold))


@dataclass
class ShakeUntilMotion(GammaFeedback):
    """Gamma-only feedback for ``task="modes"``: re-draw the mode until it is the commanded one.

    While the walker does what is commanded, Gamma is the hold value of the command
    (``hold_translate`` or ``hold_spin``: Gammas where that mode persists). Once it has not for
    ``patience_s``, a re-draw cycle starts and repeats until the command is met: Gamma = 0 for
    ``stop_s`` (no drive: the body coasts to rest, which erases the momentum that carries the
    old mode through a shake), ``gamma_max`` for ``shake_s`` (the noise disorders the cilia),
    then the hold value for ``settle_s`` (they re-order; a random state becomes a vortex about
    one time in four to three, ``docs/envs/control.md``).
    """

    hold_translate: float = 3.0
    hold_spin: float = 1.5
    patience_s: float = 1.0
    stop_s: float = 3.0
    shake_s: float = 3.0
    settle_s: float = 4.0
    met_at: NDArray[np.float64] | None = None

    def reset(self, seeds: Sequence[int]) -> None:
        """Forget the re-draw clocks."""
        self.met_at = np.zeros(len(seeds))

    def __call__(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.float32]:
        """The Gamma action of each sub-env."""
        t = np.asarray(info["time"], dtype=np.float64)
        self.met_at = np.where(commanded_mode_met(info), t, self.met_at)
        missing_s = t - self.met_at
        spin = np.asarray(info["commanded_motion"]) == Motion.SPIN
        hold = np.where(spin, self.hold_spin, self.hold_translate)
        phase = np.mod(missing_s - self.patience_s, self.stop_s + self.shake_s + self.settle_s)
        redraw = missing_s > self.patience_s
        gamma = np.where(redraw & (phase < self.stop_s), 0.0, hold)
        shaking = redraw & (phase >= self.stop_s) & (phase < self.stop_s + self.shake_s)
        return self.actions(np.where(shaking, self.gamma_max, gamma))


@dataclass
class TrapAtTarget(GammaFeedback):
    """Gamma-only feedback for the shuttle task with a dwell: travel, then trap at the target.

    Gamma is ``hold`` (a trapping regime) while ``s obs[:, 0] >= reach`` (the walker is at the
    commanded end ``s = info["target_end"]``; ``obs[:, 0] = x / (L_track / 2)``) and
    ``travel`` (a reversing regime: it leaves a wall and crosses the track) otherwise.
    """

    travel: float = 2.4
    hold: float = 1.0
    reach: float = 0.9

    def __call__(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.float32]:
        """The Gamma action of each sub-env."""
        there = np.asarray(info["target_end"]) * obs[:, 0] >= self.reach
        return self.actions(np.where(there, self.hold, self.travel))


@dataclass
class NudgeFeedback:
    """Nudge feedback for CiliaWalker2D-v0 with ``nudges=True`` (see the module docstring).

    Actions are ``[Gamma, F_x, F_y, T]`` in [-1, 1]; Gamma is ``hold`` throughout, the force
    and torque are ``push`` and ``twist`` of their bounds while the commanded mode is missing.
    """

    gamma_max: float
    hold: float = 2.5
    twist: float = 1.0
    push: float = 1.0

    @classmethod
    def factory(cls, **kwargs: float) -> PolicyFactory:
        """A policy factory with these parameters."""

        def make(venv: gym.vector.VectorEnv) -> NudgeFeedback:
            if venv.single_action_space.shape != (4,):
                raise ValueError("NudgeFeedback needs CiliaWalker2D-v0 with nudges=True")
            return cls(float(venv.unwrapped.gamma_max), **kwargs)

        return make

    def __call__(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.float32]:
        """Gamma, force and torque of each sub-env."""
        command, mode = _commanded_and_current(info)
        missing = command != mode
        actions = np.zeros((len(command), 4), dtype=np.float32)
        actions[:, 0] = 2.0 * min(self.hold, self.gamma_max) / self.gamma_max - 1.0
        spin = np.select([command == Mode.ROTATION_CCW, command == Mode.ROTATION_CW], [1.0, -1.0])
        translate = missing & (command == Mode.TRANSLATION)
        position = obs[:, 0:2]
        radius = np.maximum(np.hypot(position[:, 0], position[:, 1]), 1e-9)
        inward = -position / radius[:, None]
        actions[:, 1:3] = np.where(translate[:, None], self.push * inward, 0.0)
        brake = -np.sign(obs[:, 6])
        actions[:, 3] = np.where(missing, np.where(translate, brake, spin) * self.twist, 0.0)
        return actions


@dataclass
class ShakeWhileOffBand(GammaFeedback):
    """Gamma-only feedback for CiliaSwarm-v0: shake while the spinning fraction is off the command.

    ``Gamma = shake`` while the last interval was outside the band (``info["in_band"]`` False:
    too few or too many walkers spin), which re-draws the walkers' modes. ``Gamma = hold`` while
    it was inside, where the modes persist.
    """

    hold: float = 1.5
    shake: float = 6.0

    def __call__(self, obs: NDArray[np.float32], info: Mapping[str, Any]) -> NDArray[np.float32]:
        """The next interval's actions."""
        off = ~np.asarray(info["in_band"], dtype=bool)
        return self.actions(np.where(off, self.shake, self.hold))


class SharedPolicy:
    """One per-walker policy for every walker of a PettingZoo batch, asked once per arena.

    ``obs`` ``(B, W, obs_dim)`` -> ``(B, W, A)``: arena b's walkers get ``walker(obs[b])``, the
    call a single arena makes, so a batch of arenas gives the actions each would alone (a
    network's output does not depend on what else is in its batch).

    Args:
        walker: ``(W, obs_dim) -> (W, A)``.
    """

    def __init__(self, walker: WalkerPolicy) -> None:
        self.walker = walker

    def __call__(self, obs: NDArray[np.float32], info: Mapping[str, Any]) -> NDArray[Any]:
        """Every arena's actions."""
        return np.stack([np.asarray(self.walker(arena)) for arena in obs])


def shared(walker: WalkerPolicy) -> PolicyFactory:
    """The policy factory of :class:`SharedPolicy` around ``walker``."""
    policy: Policy = SharedPolicy(walker)
    return lambda env: policy


def _gamma_action(gamma: float, gamma_max: float) -> float:
    return 2.0 * gamma / gamma_max - 1.0


def no_nudges(
    gamma: float = BASELINE_GAMMA, gamma_max: float = 6.0, n_actions: int = 4
) -> WalkerPolicy:
    """Every walker asks for ``gamma`` and pushes nothing: the passive plate of Fig 6.

    ``n_actions``: 4 with nudges (Gamma, force x, force y, torque), 1 without.
    """

    def policy(obs: NDArray[np.float32]) -> NDArray[np.float32]:
        actions = np.zeros((obs.shape[0], n_actions), np.float32)
        actions[:, 0] = _gamma_action(gamma, gamma_max)
        return actions

    return policy


def local_rule(
    gamma: float = BASELINE_GAMMA, gamma_max: float = 6.0, gain: float = 1.0
) -> WalkerPolicy:
    """Each walker pushes its own motion towards the commanded mode, from its own observation.

    swarm_v0's observation with nudges: commanded rotation (task one-hot, the last two
    entries, = (0, 1)): torque ``+1`` along the walker's own spin sign (``omega``, entry 6;
    counter-clockwise from rest), no force. Commanded translation: force ``(V_x, V_y) / |V|``
    along its own velocity (entries 4, 5; along its heading ``(cos phi, sin phi)``, entries 2,
    3, from rest), and torque ``-clip(gain omega, -1, 1)`` against its spin. Gamma: ``gamma``
    for every walker.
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


def sweep(
    candidates: Mapping[str, PolicyFactory],
    env_id: str,
    env_kwargs: Mapping[str, Any] | None,
    protocol: EvalProtocol,
    measure: str = "return",
) -> tuple[str, list[EvalResult]]:
    """Evaluate every candidate; return the name of the best (largest mean ``measure``)."""
    results = [
        evaluate(name, make, env_id, env_kwargs, protocol) for name, make in candidates.items()
    ]
    best = max(results, key=lambda r: r.summary[measure]["mean"])
    return best.name, results
