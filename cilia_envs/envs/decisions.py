"""Gamma actions a learner can explore: discrete Gamma levels, decisions that hold k intervals.

A Gamma protocol acts on the scale of seconds (a re-draw shakes the cilia for 1–3 s) while the
walker envs' control interval is 0.1 s, and its good actions are a few distinct levels (stop,
hold at 1.1 or 3, shake at 6; ``docs/envs/control.md``). Two env options make that the
learner's action:

* ``gamma_levels=(g_1, ..., g_k)``: the action is ``Discrete(k)``, action ``i`` applies
  ``Gamma = g_i``. It is decoded to the continuous action ``a = 2 g_i / gamma_max - 1`` that
  the Box action space would take (:func:`actions_of_levels`), so a level run replays the Box
  run with those actions bit for bit. Levels do not combine with ``nudges=True`` (a nudge is
  a continuous force: use the Box action).
* ``decision_steps=k``: one ``step`` holds its action for k control intervals, in one env
  call (the core loops its compiled interval; no Python wrapper per interval). The reward is
  the mean over the k intervals (``decision_reward="mean"``, default) or their sum
  (``"sum"``); observation and ``info`` are those after the last interval, and
  ``info["met_intervals"]`` counts the decision's intervals in which the walker did what the
  task commands (mode tasks). A decision stops early for a sub-env whose engine diverged.
  ``max_episode_steps`` counts env steps (decisions), Gymnasium's rule: 600 s of the 2D env
  at ``decision_steps=10`` is ``max_episode_steps=600``.

Why the mean: a reward summed over 10 intervals makes PPO's value loss about 100x larger and
SB3's joint gradient clip shrinks the policy's steps (a trial: flat for 6e5 decisions).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: How a decision's reward combines its intervals' rewards.
DECISION_REWARDS = ("mean", "sum")


def check_gamma_levels(
    levels: Sequence[float] | None, gamma_max: float, nudges: bool
) -> tuple[float, ...] | None:
    """``levels`` as a tuple of floats, each in ``[0, gamma_max]``, distinct; None passes.

    Raises:
        ValueError: fewer than two levels, a non-finite or out-of-range level, a repeated
            level, or levels together with ``nudges``.
    """
    if levels is None:
        return None
    if isinstance(levels, (str, bytes)) or not isinstance(levels, Sequence):
        raise ValueError(f"gamma_levels must be a sequence of Gamma values, got {levels!r}")
    try:
        values = tuple(float(g) for g in levels)
    except (TypeError, ValueError):
        raise ValueError(f"gamma_levels must be real numbers, got {levels!r}") from None
    if len(values) < 2:
        raise ValueError(f"gamma_levels needs at least two levels, got {levels!r}")
    bad = [g for g in values if not (math.isfinite(g) and 0.0 <= g <= gamma_max)]
    if bad:
        raise ValueError(
            f"gamma_levels must lie in [0, gamma_max = {gamma_max:g}], got {bad} in {values}"
        )
    if len(set(values)) != len(values):
        raise ValueError(f"gamma_levels must be distinct, got {values}")
    if nudges:
        raise ValueError(
            "gamma_levels does not combine with nudges=True (a nudge is a continuous force "
            "and torque): use the Box action with nudges, or levels without them"
        )
    return values


def check_decision(decision_steps: Any, decision_reward: Any) -> None:
    """``ValueError`` unless ``decision_steps`` is an int >= 1 and the reward rule is known."""
    if (
        isinstance(decision_steps, bool)
        or not isinstance(decision_steps, (int, np.integer))
        or decision_steps < 1
    ):
        raise ValueError(f"decision_steps must be an integer >= 1, got {decision_steps!r}")
    if decision_reward not in DECISION_REWARDS:
        raise ValueError(
            f"decision_reward must be one of {DECISION_REWARDS}, got {decision_reward!r}"
        )


def actions_of_levels(
    indices: NDArray[np.int64], levels: NDArray[np.float64], gamma_max: float
) -> NDArray[np.float64]:
    """``(B, 1)`` continuous actions ``2 g_i / gamma_max - 1`` of the level indices ``(B,)``."""
    return (2.0 * levels[indices] / gamma_max - 1.0)[:, None]


class LevelActions:
    """Mixin of a core whose action may be a Gamma level: ``gamma_levels`` and their Box actions.

    The core sets :attr:`gamma_levels` from its config (``config.gamma_max`` is read too).
    """

    #: The Gamma of each action of a ``Discrete`` action space (the config's ``gamma_levels``);
    #: empty: the Box action.
    gamma_levels: NDArray[np.float64] = np.zeros(0)
    config: Any

    @property
    def n_levels(self) -> int:
        """Actions of the ``Discrete`` action space, 0 for the Box action."""
        return len(self.gamma_levels)

    def actions_of_levels(self, indices: NDArray[np.int64]) -> NDArray[np.float64]:
        """``(n, 1)`` Box actions ``2 g_i / gamma_max - 1`` of level ``indices`` ``(n,)``.

        The continuous action each level stands for (:func:`actions_of_levels`), so a level
        run is the Box run with these actions, bit for bit.
        """
        return actions_of_levels(indices, self.gamma_levels, self.config.gamma_max)


def checked_levels(action: Any, shape: tuple[int, ...], n_levels: int) -> NDArray[np.int64]:
    """``action`` as level indices of ``shape``; ``ValueError`` naming a bad entry.

    Integers (any integer dtype, or floats with integral values, as a policy's argmax may
    come) in ``[0, n_levels)`` pass; other values, shapes or dtypes raise.
    """
    arr = np.asarray(action)
    if arr.shape != shape:
        raise ValueError(f"action must have shape {shape} (level indices), got {arr.shape}")
    if arr.dtype.kind not in "iuf" or (
        arr.dtype.kind == "f" and not np.all(np.isfinite(arr) & (arr == np.round(arr)))
    ):
        raise ValueError(f"action must be integer level indices in [0, {n_levels}), got {action!r}")
    indices = arr.astype(np.int64)
    if np.any((indices < 0) | (indices >= n_levels)):
        raise ValueError(f"action must be level indices in [0, {n_levels}), got {action!r}")
    return indices


#: One control interval of a batched core: ``interval(live) -> (reward, ended, met)``; ``live``
#: and ``ended`` are ``(B,)`` (B arenas or sub-envs), ``reward`` is ``(B, ...)`` (one value per
#: sub-env, or per walker of an arena), ``met`` (bool, shaped like ``reward``, or None for a task
#: that does not say) marks what did what the task commands in that interval.
Interval = Callable[
    [NDArray[np.bool_]],
    tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_] | None],
]


def hold_decision(
    interval: Interval, active: NDArray[np.bool_], k: int, rule: str
) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.int64]]:
    """One decision: ``k`` intervals of the same action; the one loop of every core.

    A sub-env takes part (``live``) from the start if ``active`` and until it ends (terminates
    or its engine diverges), which ends its decision; the others are held for the rest of it
    (the core leaves them as they were, :meth:`EnvCore.step
    <cilia_envs.envs.interface.EnvCore.step>`), so a sub-env that ends shows where it ended.

    Returns:
        ``(reward, terminated, met_intervals)``: the mean (``rule="mean"``) or the sum of each
        sub-env's live intervals' rewards (shaped like one interval's), whether it ended, and
        how many of its live intervals were met (zeros where the task does not say).
    """
    live = np.asarray(active, dtype=bool).copy()
    terminated = np.zeros(live.shape, dtype=bool)
    counted = np.zeros(live.shape, dtype=np.int64)
    total = met_intervals = None
    for _ in range(k):
        reward, ended, met = interval(live)
        rows = live.reshape(live.shape + (1,) * (np.ndim(reward) - 1))
        if total is None:
            total = np.zeros(np.shape(reward))
            met_intervals = np.zeros(np.shape(reward), dtype=np.int64)
        total += np.where(rows, reward, 0.0)
        counted += live
        if met is not None:
            met_intervals += met & rows
        terminated |= ended & live
        live &= ~ended
        if not live.any():
            break
    if rule == "mean":
        total /= np.maximum(counted, 1).reshape(rows.shape)
    return total, terminated, met_intervals
