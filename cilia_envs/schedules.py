"""Open-loop vibration schedules Gamma(t): the baselines an agent must beat.

A schedule maps time since the episode start (seconds) to the peak plate acceleration Gamma.
:meth:`GammaSchedule.policy` turns it into a policy for any walker env, single or vector:
``policy(obs, info)`` reads ``info["time"]`` (the time at the start of the coming control
interval) and returns the action whose ``action[0]`` applies ``Gamma(t)``, i.e.
``action[0] = 2 Gamma / Gamma_max - 1`` with Gamma clipped to ``[0, Gamma_max]``, and zero
nudges. Example::

    env = gym.make("CiliaWalker1D-v0")
    policy = Ramp(0.0, 60.0, 0.5, 4.0).policy(env)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(policy(obs, info))
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cilia_envs.validation import check_real


class GammaSchedule:
    """Base class: subclasses implement :meth:`gamma`."""

    def gamma(self, t: ArrayLike) -> NDArray[np.float64]:
        """Gamma at times ``t`` (seconds since the episode start), same shape as ``t``."""
        raise NotImplementedError

    def __call__(self, t: ArrayLike) -> NDArray[np.float64]:
        """Alias of :meth:`gamma`."""
        return self.gamma(t)

    def policy(self, env: Any) -> SchedulePolicy:
        """A policy applying this schedule on ``env`` (a walker env, wrapped or not, or vector)."""
        base = getattr(env, "unwrapped", env)
        return SchedulePolicy(self, float(base.gamma_max), env.action_space.shape)


@dataclass(frozen=True)
class Constant(GammaSchedule):
    """``Gamma(t) = value``."""

    value: float

    def __post_init__(self) -> None:
        check_real("value", self.value, at_least=0.0)

    def gamma(self, t: ArrayLike) -> NDArray[np.float64]:
        """``value`` at every time ``t`` (s)."""
        return np.full(np.shape(t), float(self.value))


@dataclass(frozen=True)
class Steps(GammaSchedule):
    """Piecewise constant: ``values[k]`` on ``[times[k], times[k+1])``, ``values[0]`` before.

    Attributes:
        times: increasing switch times (s), same length as ``values``.
        values: Gamma on each step (>= 0).
    """

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        times = tuple(check_real("times", t) for t in self.times)
        values = tuple(check_real("values", v, at_least=0.0) for v in self.values)
        if not times or len(times) != len(values):
            raise ValueError("times and values must be non-empty and of equal length")
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise ValueError(f"times must be strictly increasing, got {times}")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)

    def gamma(self, t: ArrayLike) -> NDArray[np.float64]:
        """``values[k]`` for ``times[k] <= t < times[k+1]`` (``values[0]`` before ``times[0]``)."""
        k = np.searchsorted(np.asarray(self.times), np.asarray(t, dtype=np.float64), "right")
        return np.asarray(self.values)[np.clip(k - 1, 0, None)]


@dataclass(frozen=True)
class Ramp(GammaSchedule):
    """Linear from ``start_value`` at ``start`` to ``end_value`` at ``end`` (s), flat outside."""

    start: float
    end: float
    start_value: float
    end_value: float

    def __post_init__(self) -> None:
        if check_real("end", self.end) <= check_real("start", self.start):
            raise ValueError(f"end must exceed start, got start={self.start}, end={self.end}")
        check_real("start_value", self.start_value, at_least=0.0)
        check_real("end_value", self.end_value, at_least=0.0)

    def gamma(self, t: ArrayLike) -> NDArray[np.float64]:
        """``start_value`` before ``start``, ``end_value`` after ``end``, linear between."""
        s = np.clip((np.asarray(t, dtype=np.float64) - self.start) / (self.end - self.start), 0, 1)
        return self.start_value + s * (self.end_value - self.start_value)


@dataclass(frozen=True)
class PulseTrain(GammaSchedule):
    """``peak`` for ``width`` seconds every ``period`` seconds from ``start``, else ``base``."""

    base: float
    peak: float
    period: float
    width: float
    start: float = 0.0

    def __post_init__(self) -> None:
        check_real("base", self.base, at_least=0.0)
        check_real("peak", self.peak, at_least=0.0)
        if (
            not 0
            < check_real("width", self.width, at_least=0.0)
            <= check_real("period", self.period, at_least=0.0)
        ):
            raise ValueError(f"need 0 < width <= period, got {self.width}, {self.period}")
        check_real("start", self.start)

    def gamma(self, t: ArrayLike) -> NDArray[np.float64]:
        """``peak`` while ``(t - start) mod period < width`` (``t >= start``), else ``base``."""
        s = np.asarray(t, dtype=np.float64) - self.start
        on = (s >= 0) & (np.mod(s, self.period) < self.width)
        return np.where(on, float(self.peak), float(self.base))


@dataclass(frozen=True)
class QuenchTrain(GammaSchedule):
    """Repeated quenches: 0, then ``peak``, then ``hold``, every ``period`` seconds.

    Each period from ``start``: 0 for ``stop_s``, ``peak`` for ``shake_s``, ``hold`` for the
    rest (before ``start``: ``hold``).

    The open-loop form of the Gamma-only re-draw (``docs/envs/control.md``): the stop lets the
    body coast to rest, the shake disorders the cilia, the hold lets them re-order into a mode.
    """

    hold: float
    peak: float
    period: float
    stop_s: float
    shake_s: float
    start: float = 0.0

    def __post_init__(self) -> None:
        check_real("hold", self.hold, at_least=0.0)
        check_real("peak", self.peak, at_least=0.0)
        busy = check_real("stop_s", self.stop_s, at_least=0.0) + check_real(
            "shake_s", self.shake_s, at_least=0.0
        )
        if not 0 < busy <= check_real("period", self.period, at_least=0.0):
            raise ValueError(
                f"need 0 < stop_s + shake_s <= period, got {self.stop_s} + {self.shake_s} and "
                f"{self.period}"
            )
        check_real("start", self.start)

    def gamma(self, t: ArrayLike) -> NDArray[np.float64]:
        """Gamma at times ``t`` (s)."""
        s = np.asarray(t, dtype=np.float64) - self.start
        phase = np.mod(s, self.period)
        quench = np.where(
            phase < self.stop_s,
            0.0,
            np.where(phase < self.stop_s + self.shake_s, float(self.peak), float(self.hold)),
        )
        return np.where(s >= 0, quench, float(self.hold))


@dataclass(frozen=True)
class FromCallable(GammaSchedule):
    """Any function of time: ``Gamma(t) = fn(t)``, evaluated element-wise on floats."""

    fn: Callable[[float], float]

    def __post_init__(self) -> None:
        if not callable(self.fn):
            raise TypeError(f"fn must be callable, got {type(self.fn).__name__}")

    def gamma(self, t: ArrayLike) -> NDArray[np.float64]:
        """``fn(t)`` element by element; ``ValueError`` if a value is not finite."""
        arr = np.asarray(t, dtype=np.float64)
        out = np.array([float(self.fn(float(v))) for v in arr.ravel()]).reshape(arr.shape)
        if not np.all(np.isfinite(out)):
            raise ValueError(f"schedule function returned a non-finite Gamma at t={arr}")
        return out


def as_schedule(spec: GammaSchedule | float | Callable[[float], float]) -> GammaSchedule:
    """A schedule from a schedule, a constant Gamma, or a function of time (s)."""
    if isinstance(spec, GammaSchedule):
        return spec
    if isinstance(spec, (int, float)) and not isinstance(spec, bool):
        return Constant(float(spec))
    return FromCallable(spec)


class SchedulePolicy:
    """``policy(obs, info) -> action`` applying a schedule (see the module docstring).

    Args:
        schedule: the schedule.
        gamma_max: the env's ``gamma_max``.
        action_shape: the env's action-space shape, ``(A,)`` or ``(B, A)`` for vector envs.
    """

    def __init__(
        self, schedule: GammaSchedule, gamma_max: float, action_shape: Sequence[int]
    ) -> None:
        self.schedule = schedule
        self.gamma_max = check_real("gamma_max", gamma_max, at_least=0.0)
        self.action_shape = tuple(action_shape)

    def action_for(self, t: ArrayLike) -> NDArray[np.float32]:
        """The action applying ``Gamma(t)`` (``t`` scalar or ``(B,)``, seconds)."""
        g = np.clip(self.schedule.gamma(np.asarray(t, dtype=np.float64)), 0.0, self.gamma_max)
        action = np.zeros(self.action_shape, dtype=np.float32)
        action[..., 0] = 2.0 * g / self.gamma_max - 1.0
        return action

    def __call__(self, obs: Any, info: Mapping[str, Any]) -> NDArray[np.float32]:
        """Action for the interval starting at ``info["time"]``."""
        return self.action_for(info["time"])
