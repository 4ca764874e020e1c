"""The protocol MDP counted on the env itself, refined by model-based policy iteration.

``docs/protocol_model.md``'s model of the Gamma protocol problem takes its probabilities from
``docs/envs/control.md``'s constant-Gamma tables, and its optimum is not reachable on the env
(its policies go where those tables are wrong). This module builds the model from
``CiliaWalker2D-v0``'s own transitions instead, counted under the policies the model proposes,
and iterates, checking the model against the env at every round (``docs/protocol_model.md``, "A
model counted on the env", has the results: the two did not come to agree):

1. run a behaviour policy on the env: a table over the observable state below, one Gamma level
   held for each 1 s decision, a random level instead with probability ``epsilon``
   (:class:`TablePolicy`), and count the transitions between observable states
   (:class:`Counts`);
2. fit the walker's per-decision transition probabilities and credit from all the counts so far
   (:func:`fit_walker`);
3. solve the fitted MDP for its best table (:func:`best_table`: discounted value iteration on
   :func:`~agents.protocol_model.build_mdp`'s MDP, where the command flips with probability
   ``1 s / 225 s`` per decision) and score it over the task's episodes
   (:func:`~agents.protocol_model.episode_value`: the exact 150-300 s holds, 600 s from the
   reset) beside the model's optimum (:func:`~agents.protocol_model.episode_optimum`, a
   controller that also knows the time and the command's age);
4. score that table on the env without exploration; go to 1 with it (:func:`iterate`).

**Observable state** ``z`` (what a table can read every 1 s from the env's ``info`` and
observation; the command ``c``, translate or spin, makes the model state ``(c, z)``):

* *motion*: the classified motion of the last interval, ``info["mode"]`` (translate, spin in
  either sense, or neither);
* *position*: ``centre`` if ``|obs[0:2]| < centre_radius`` (0.6 of the arena's position
  scale, as control.md splits it), else ``wall``;
* *age*: seconds since the motion last changed, sampled at the decisions, in the buckets
  ``[0, 2), [2, 8), [8, 30), [30, inf)`` s (``age_edges_s``);
* *last*: the level of the previous decision (the reset's state has last level 0).

**Actions**: the env's six Gamma levels, each held for ``decision_s`` = 1 s.
**Credit** of a decision for command ``c``: the fraction of its control intervals whose
credited mode (:func:`agents.protocol.credited`: classified and driven) does motion ``c``: the
task's reward and the meter's "time in the commanded mode". The walker's motion does not depend
on the command, so every decision gives the credit of both commands.

**Fit**: ``P[a, z, z'] = n(z, a, z') / n(z, a)`` and the mean credit per command, for the pairs
seen at least ``min_visits`` times; the rarer pairs are not allowed actions (a sparse count is
where an optimizer finds luck, not physics), except that a state seen less often under every
action keeps its most counted one. A state never left (seen only at an episode's end) allows
every action, leads to the reset's distribution and earns nothing.

Not a bound: the table sees less than a learned policy (no speed history, no clock inside a
decision) and the fitted chain is Markov only in the observable state. It is an estimate of the
best a memoryless 1 s table over that state can do, and a check of it: the model's value of its
optimal table against that table's score on the env.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.protocol_model import (
    MDP,
    ModelParams,
    build_mdp,
    episode_optimum,
    episode_value,
)
from cilia_envs.validation import check_int, fail

#: The env's Gamma levels (the PPO recipe's, ``agents/hyperparams/ppo.yml``).
LEVELS = (0.0, 1.1, 2.0, 3.0, 4.5, 6.0)
#: Motion classes of the observable state, in index order.
MOTION_CLASSES = ("translate", "spin", "neither")
#: Position classes, in index order.
POSITIONS = ("centre", "wall")
#: The env and task the model is counted on.
ENV_ID = "CiliaWalker2D-v0"


@dataclass(frozen=True)
class Abstraction:
    """The observable state ``z = (motion, position, age, last)`` and its index.

    Attributes:
        levels: the Gamma of each action (the env's ``gamma_levels``).
        age_edges_s: increasing bucket edges of the motion's age (s).
        centre_radius: ``|obs[0:2]|`` below which the walker is at the centre.
        decision_s: seconds each action is held.
    """

    levels: tuple[float, ...] = LEVELS
    age_edges_s: tuple[float, ...] = (2.0, 8.0, 30.0)
    centre_radius: float = 0.6
    decision_s: float = 1.0

    def __post_init__(self) -> None:
        levels = np.asarray(self.levels, dtype=float)
        if levels.ndim != 1 or levels.size < 2 or np.any(levels < 0):
            fail("levels", "at least two Gammas >= 0", self.levels)
        edges = np.asarray(self.age_edges_s, dtype=float)
        if edges.ndim != 1 or np.any(edges <= 0) or np.any(np.diff(edges) <= 0):
            fail("age_edges_s", "increasing positive seconds", self.age_edges_s)
        if not 0 < self.centre_radius < 1:
            fail("centre_radius", "a number in (0, 1)", self.centre_radius)
        if not self.decision_s > 0:
            fail("decision_s", "positive seconds", self.decision_s)

    @property
    def n_ages(self) -> int:
        """Number of age buckets."""
        return len(self.age_edges_s) + 1

    @property
    def n_levels(self) -> int:
        """Number of actions."""
        return len(self.levels)

    @property
    def n_states(self) -> int:
        """Number of observable states."""
        return len(MOTION_CLASSES) * len(POSITIONS) * self.n_ages * self.n_levels

    def index(
        self,
        motion: NDArray[np.integer],
        centre: NDArray[np.bool_],
        age_s: NDArray[np.floating],
        last: NDArray[np.integer],
    ) -> NDArray[np.int64]:
        """Index of each state: ``motion`` as :func:`~cilia_envs.envs.motions.motion_of` gives it.

        ``motion`` -1 (neither), 0 (translate) or 1 (spin); ``centre`` bool; ``age_s`` seconds;
        ``last`` a level index.
        """
        m = np.where(np.asarray(motion) < 0, 2, np.asarray(motion))
        p = np.where(np.asarray(centre), 0, 1)
        a = np.searchsorted(np.asarray(self.age_edges_s), np.asarray(age_s), side="right")
        return ((m * len(POSITIONS) + p) * self.n_ages + a) * self.n_levels + np.asarray(last)

    def names(self) -> tuple[str, ...]:
        """``"translate, centre, age 0-2 s, last 3"``... in index order."""
        edges = (0.0, *self.age_edges_s, np.inf)
        ages = [f"age {edges[i]:g}-{edges[i + 1]:g} s" for i in range(self.n_ages)]
        return tuple(
            f"{m}, {p}, {age}, last {g:g}"
            for m in MOTION_CLASSES
            for p in POSITIONS
            for age in ages
            for g in self.levels
        )


@dataclass
class Counts:
    """Transitions counted on the env (:class:`TablePolicy` adds to them).

    Attributes:
        abstraction: the observable state.
        transitions: ``(A, Z, Z)`` decisions from ``z`` with action ``a`` that ended in ``z'``.
        credit: ``(A, Z, 2)`` the sum of their credits for each command (translate, spin).
        starts: ``(Z,)`` the states of the episodes' first decisions.
    """

    abstraction: Abstraction = field(default_factory=Abstraction)
    transitions: NDArray[np.int64] = field(init=False)
    credit: NDArray[np.float64] = field(init=False)
    starts: NDArray[np.int64] = field(init=False)

    def __post_init__(self) -> None:
        a, z = self.abstraction.n_levels, self.abstraction.n_states
        self.transitions = np.zeros((a, z, z), dtype=np.int64)
        self.credit = np.zeros((a, z, 2))
        self.starts = np.zeros(z, dtype=np.int64)

    def add(
        self,
        state: NDArray[np.integer],
        action: NDArray[np.integer],
        credit: NDArray[np.floating],
        after: NDArray[np.integer],
    ) -> None:
        """Count decisions ``(n,)``: ``state`` under ``action`` to ``after``, ``credit (n, 2)``."""
        np.add.at(self.transitions, (action, state, after), 1)
        np.add.at(self.credit, (action, state), credit)

    def add_starts(self, state: NDArray[np.integer]) -> None:
        """Count the first decisions' states."""
        np.add.at(self.starts, state, 1)

    @property
    def visits(self) -> NDArray[np.int64]:
        """``(A, Z)`` decisions counted from each state under each action."""
        return self.transitions.sum(axis=2)

    def merged(self, other: Counts) -> Counts:
        """The sum of two counts of the same abstraction."""
        if other.abstraction != self.abstraction:
            fail("other", "counts of the same abstraction", other.abstraction)
        out = Counts(self.abstraction)
        out.transitions = self.transitions + other.transitions
        out.credit = self.credit + other.credit
        out.starts = self.starts + other.starts
        return out


@dataclass(frozen=True)
class FittedWalker:
    """The walker chain fitted from :class:`Counts` (a :class:`~agents.protocol_model.WalkerChain`).

    Attributes:
        transitions: ``(A, Z, Z)`` per-decision transition probabilities.
        credited: ``(A, Z, 2)`` mean credit per decision for each command.
        valid: ``(A, Z)`` the allowed actions (seen at least ``min_visits`` times).
        actions: ``"hold G"`` per level.
        states: the abstraction's state names.
        start: ``(Z,)`` the distribution of the episodes' first states.
        visits: ``(A, Z)`` the counts the fit used.
    """

    transitions: NDArray[np.float64]
    credited: NDArray[np.float64]
    valid: NDArray[np.bool_]
    actions: tuple[str, ...]
    states: tuple[str, ...]
    start: NDArray[np.float64]
    visits: NDArray[np.int64]


def fit_walker(counts: Counts, min_visits: int = 20) -> FittedWalker:
    """The maximum-likelihood chain of the pairs seen ``min_visits`` times (module docstring).

    Raises:
        ValueError: ``min_visits`` not a positive integer, or no episode start counted.
    """
    check_int("min_visits", min_visits, at_least=1)
    if counts.starts.sum() == 0:
        fail("counts", "counts with at least one episode start", "none")
    n = counts.visits
    start = counts.starts / counts.starts.sum()
    valid = n >= min_visits
    sparse = np.flatnonzero(~valid.any(axis=0) & (n.sum(axis=0) > 0))
    valid[np.argmax(n[:, sparse], axis=0), sparse] = True
    never_left = n.sum(axis=0) == 0
    valid[:, never_left] = True
    safe = np.maximum(n, 1)[:, :, None]
    transitions = np.where(n[:, :, None] > 0, counts.transitions / safe, start[None, None, :])
    transitions[:, never_left] = start
    credited = np.where(n[:, :, None] > 0, counts.credit / safe, 0.0)
    credited[:, never_left] = 0.0
    a = counts.abstraction
    return FittedWalker(
        transitions=transitions,
        credited=credited,
        valid=valid,
        actions=tuple(f"hold {g:g}" for g in a.levels),
        states=a.names(),
        start=start,
        visits=n,
    )


def rule_table(
    abstraction: Abstraction, hold_translate: float = 3.0, hold_spin: float = 1.1
) -> NDArray[np.int64]:
    """:class:`agents.baselines.ShakeWhileWrong` as a table: ``(2 Z,)`` level indices.

    The top level while the motion is the other one, the command's hold otherwise (the
    rule's levels must be among the abstraction's).
    """
    levels = list(abstraction.levels)
    for g in (hold_translate, hold_spin):
        if g not in levels:
            fail("hold", f"one of the levels {levels}", g)
    top = int(np.argmax(levels))
    motion = np.repeat(np.arange(len(MOTION_CLASSES)), abstraction.n_states // len(MOTION_CLASSES))
    table = []
    for c, hold in ((0, hold_translate), (1, hold_spin)):
        wrong = (motion < 2) & (motion != c)
        table.append(np.where(wrong, top, levels.index(hold)))
    return np.concatenate(table).astype(np.int64)


class TablePolicy:
    """Plays a table over ``(command, z)`` on ``CiliaWalker2D-v0``, counting what it sees.

    A policy for :mod:`agents.protocol` (called every control interval with the last
    interval's ``info``). At each decision (every ``decision_s``) it reads the command and
    ``z``, counts the transition of the decision just ended into ``counts`` (when given), and
    picks the table's level, or with probability ``epsilon`` a uniformly random one.

    Args:
        abstraction: the observable state.
        table: ``(2 Z,)`` level indices, command-major (translate first).
        gamma_max: the env's top Gamma; control_dt: its control interval (s); n_actions: its
            action size (Gamma first, the rest zero).
        epsilon: the probability of a random level at a decision.
        seed: seeds the random levels (with the episodes' seeds).
        counts: where to count the transitions, or None.
    """

    def __init__(
        self,
        abstraction: Abstraction,
        table: NDArray[np.integer],
        gamma_max: float,
        control_dt: float,
        n_actions: int = 1,
        epsilon: float = 0.0,
        seed: int = 0,
        counts: Counts | None = None,
    ) -> None:
        from agents.protocol import credited  # the env layer, only to drive the env
        from cilia_envs.envs.motions import motion_of

        table = np.asarray(table)
        if table.shape != (2 * abstraction.n_states,) or not np.all(
            (table >= 0) & (table < abstraction.n_levels)
        ):
            fail("table", f"{2 * abstraction.n_states} level indices", table.shape)
        if not 0 <= epsilon <= 1:
            fail("epsilon", "a probability in [0, 1]", epsilon)
        if max(abstraction.levels) > gamma_max:
            fail("levels", f"Gammas <= the env's gamma_max {gamma_max:g}", abstraction.levels)
        self.per_decision = round(abstraction.decision_s / control_dt)
        if (
            self.per_decision < 1
            or abs(self.per_decision * control_dt - abstraction.decision_s) > 1e-9
        ):
            fail("decision_s", f"a multiple of the env's control_dt {control_dt:g}", abstraction)
        self.abstraction, self.table, self.counts = abstraction, table, counts
        self.gamma_max, self.n_actions, self.epsilon, self.seed = (
            gamma_max,
            n_actions,
            epsilon,
            seed,
        )
        self._credited, self._motion_of = credited, motion_of
        self.rng = np.random.default_rng(seed)

    @classmethod
    def factory(
        cls, abstraction: Abstraction, table: NDArray[np.integer], **kwargs: Any
    ) -> Callable[[Any], TablePolicy]:
        """A policy factory (``venv -> policy``) for :func:`agents.protocol.run_episodes`."""
        from agents.protocol import gamma_controls

        return lambda venv: cls(abstraction, table, *gamma_controls(venv), **kwargs)

    def reset(self, seeds: Sequence[int]) -> None:
        """New episodes: no decision yet; random levels seeded by ``seed`` and the first seed."""
        n = len(seeds)
        self.rng = np.random.default_rng([self.seed, int(seeds[0])])
        self.calls = 0
        self.state = np.zeros(n, dtype=np.int64)
        self.level = np.zeros(n, dtype=np.int64)
        self.motion = np.full(n, -2)
        self.since = np.zeros(n)
        self.credit = np.zeros((n, 2))

    def __call__(self, obs: NDArray, info: Mapping[str, Any]) -> NDArray[np.float32]:
        """The Gamma action of each sub-env for the next control interval."""
        if self.calls > 0:
            motion_done = self._motion_of(self._credited(info))
            self.credit[:, 0] += motion_done == 0
            self.credit[:, 1] += motion_done == 1
        if self.calls % self.per_decision == 0:
            self._decide(obs, info)
        self.calls += 1
        out = np.zeros((len(self.level), self.n_actions), dtype=np.float32)
        gamma = np.asarray(self.abstraction.levels)[self.level]
        out[:, 0] = 2.0 * gamma / self.gamma_max - 1.0
        return out

    def _decide(self, obs: NDArray, info: Mapping[str, Any]) -> None:
        """Read ``z``, count the decision just ended, pick the next levels."""
        a = self.abstraction
        t = np.asarray(info["time"], dtype=np.float64)
        motion = self._motion_of(np.asarray(info["mode"]))
        self.since = np.where(motion != self.motion, t, self.since)
        self.motion = motion
        centre = np.hypot(obs[:, 0], obs[:, 1]) < a.centre_radius
        state = a.index(motion, centre, t - self.since, self.level)
        if self.counts is not None:
            if self.calls == 0:
                self.counts.add_starts(state)
            else:
                self.counts.add(self.state, self.level, self.credit / self.per_decision, state)
        command = np.asarray(info["commanded_motion"], dtype=np.int64)
        level = self.table[command * a.n_states + state]
        explore = self.rng.random(len(level)) < self.epsilon
        self.level = np.where(explore, self.rng.integers(a.n_levels, size=len(level)), level)
        self.state = state
        self.credit[:] = 0.0


def best_table(
    mdp: MDP, discount: float = 0.998, tol: float = 1e-9, max_iter: int = 100_000
) -> NDArray[np.int64]:
    """The greedy table of the discounted optimum: ``V = max_a [r_a + discount P_a V]``.

    Discounted rather than average-reward value iteration: a fitted MDP need not be
    communicating (a rare action's pairs are not allowed), and then relative value iteration
    need not converge. ``discount`` 0.998 per 1 s decision is a 500 s horizon, longer than the
    task's commands (150-300 s).

    Raises:
        ValueError: ``discount`` outside (0, 1), or no convergence to ``tol`` within
            ``max_iter`` iterations.
    """
    if not 0 < discount < 1:
        fail("discount", "a number in (0, 1)", discount)
    P, r = mdp.transitions, mdp.rewards
    mask = np.where(mdp.valid, 0.0, -np.inf)
    v = np.zeros(P.shape[1])
    for _ in range(max_iter):
        q = r + discount * (P @ v) + mask
        new = q.max(axis=0)
        if np.max(np.abs(new - v)) < tol * (1.0 - discount):
            return np.argmax(q >= new[None, :] - 1e-12, axis=0)
        v = new
    raise ValueError(f"max_iter must be large enough to converge to tol, got {max_iter!r}")


@dataclass(frozen=True)
class ModelValues:
    """A fitted model's episode numbers (fractions of the 600 s in the commanded motion).

    Attributes:
        optimum: the model's optimum over the task's episodes, for a controller that also
            knows the time and the command's age (:func:`~agents.protocol_model.episode_optimum`).
        best_table: the model's best table (:func:`best_table`) over the episodes.
        table: the table scored (the rule's, or the best one).
    """

    optimum: float
    best_table: float
    table: float


def solve_fitted(
    walker: FittedWalker, table: NDArray[np.integer], params: ModelParams | None = None
) -> tuple[NDArray[np.int64], ModelValues]:
    """The fitted MDP's best table and the model's values of it, and of ``table``.

    ``params`` gives the task's command holds, step and episode (default
    :class:`~agents.protocol_model.ModelParams`: 150-300 s, 1 s, 600 s). A ``table`` action
    the fit does not allow is replaced by the state's most counted one before it is scored.

    Returns:
        ``(best table, ModelValues)`` with ``table`` the given one's episode value.
    """
    params = params or ModelParams()
    mdp = build_mdp(params, walker)
    best = best_table(mdp)
    states = np.arange(mdp.valid.shape[1])
    table = np.asarray(table).copy()
    allowed = mdp.valid[table, states]
    most_counted = np.argmax(np.concatenate([walker.visits, walker.visits], axis=1), axis=0)
    table[~allowed] = most_counted[~allowed]
    values = ModelValues(
        optimum=episode_optimum(params, walker),
        best_table=episode_value(params, walker, best),
        table=episode_value(params, walker, table),
    )
    return best, values


@dataclass(frozen=True)
class Round:
    """One round of :func:`iterate`.

    Attributes:
        index: 0 for the rule's data.
        decisions: decisions counted so far.
        model: the fitted model's values (``table``: the rule's).
        env: the best table's score on the env (mean, 95% half-width; no exploration).
        table: the best table (level indices).
    """

    index: int
    decisions: int
    model: ModelValues
    env: tuple[float, float]
    table: tuple[int, ...]


def collect(
    table: NDArray[np.integer],
    abstraction: Abstraction,
    episodes: int,
    seed: int,
    epsilon: float,
    env_kwargs: Mapping[str, Any] | None = None,
    counts: Counts | None = None,
) -> tuple[Counts, float, float]:
    """Run ``table`` on ``episodes`` protocol episodes from ``seed``, counting; the score too.

    Returns:
        ``(counts, mean, 95% half-width)`` of the time in the commanded mode.
    """
    from agents.protocol import EvalProtocol, run_episodes, summarize

    counts = counts if counts is not None else Counts(abstraction)
    factory = TablePolicy.factory(abstraction, table, epsilon=epsilon, seed=seed, counts=counts)
    protocol = EvalProtocol(n_episodes=episodes, seed=seed, batch=min(episodes, 100))
    measures, _ = run_episodes(factory, ENV_ID, env_kwargs, protocol)
    summary = summarize(measures)["commanded_fraction"]
    return counts, summary["mean"], summary["ci95"]


def iterate(
    rounds: int = 4,
    episodes: int = 200,
    eval_episodes: int = 100,
    seed: int = 30_000_000,
    eval_seed: int = 40_000_000,
    epsilon: float = 0.2,
    min_visits: int = 20,
    window: int | None = None,
    abstraction: Abstraction | None = None,
    progress: Callable[[Round], None] | None = None,
) -> list[Round]:
    """Model-based policy iteration with the env as the check (module docstring).

    Round 0 counts the rule's table (with ``epsilon`` exploration). Each round fits the counts
    of the last ``window`` rounds (None: all), solves the model, scores its best table on
    ``eval_episodes`` from ``eval_seed`` (counted too: on-policy data) and, unless it is the
    last, counts that table's episodes (``episodes`` from ``seed + 1000 r``, with
    ``epsilon``) for the next round. The seeds default away from the 1e6 / 5e6 / 9e6
    evaluation sets.
    """
    for name, value in (
        ("rounds", rounds),
        ("episodes", episodes),
        ("eval_episodes", eval_episodes),
    ):
        check_int(name, value, at_least=1)
    if window is not None:
        check_int("window", window, at_least=1)
    if not 0 <= epsilon <= 1:
        fail("epsilon", "a probability in [0, 1]", epsilon)
    abstraction = abstraction or Abstraction()
    rule = rule_table(abstraction)
    per_round = [collect(rule, abstraction, episodes, seed, epsilon)[0]]
    out: list[Round] = []
    for r in range(rounds):
        kept = per_round[-window:] if window is not None else per_round
        counts = kept[0]
        for more in kept[1:]:
            counts = counts.merged(more)
        table, model = solve_fitted(fit_walker(counts, min_visits), rule)
        checked, mean, ci = collect(table, abstraction, eval_episodes, eval_seed, 0.0)
        result = Round(r, int(counts.visits.sum()), model, (mean, ci), tuple(int(x) for x in table))
        out.append(result)
        if progress is not None:
            progress(result)
        if r + 1 < rounds:
            per_round.append(
                collect(
                    table, abstraction, episodes, seed + 1000 * (r + 1), epsilon, counts=checked
                )[0]
            )
    return out


def on_policy_check(
    table: NDArray[np.integer],
    abstraction: Abstraction,
    episodes: int = 200,
    seed: int = 50_000_000,
    params: ModelParams | None = None,
) -> tuple[float, float, float]:
    """Is the chain over ``z`` Markov enough for ``table``? Its env score and its own model's.

    Runs ``table`` without exploration, fits the model to those episodes alone (every pair
    seen once allowed) and scores the same table in it. A Markov chain over ``z`` would give
    the env's score within its noise; a gap is state the abstraction hides and the table's
    episodes depend on.

    Returns:
        ``(env mean, its 95% half-width, the model's episode value)``.
    """
    counts, mean, ci = collect(table, abstraction, episodes, seed, 0.0)
    walker = fit_walker(counts, min_visits=1)
    return mean, ci, episode_value(params or ModelParams(), walker, np.asarray(table))


def score_against_rule(
    table: NDArray[np.integer], abstraction: Abstraction, seed: int, episodes: int = 100
) -> dict[str, tuple[float, float]]:
    """``table`` and :class:`~agents.baselines.ShakeWhileWrong` on the same protocol episodes.

    The rule acts every control interval, as ``docs/agents.md`` scores it.

    Returns:
        ``{"table": (mean, ci95), "rule": ..., "paired": ...}`` of the time in the commanded
        mode, ``paired`` the mean per-episode difference table - rule.
    """
    from agents.baselines import ShakeWhileWrong
    from agents.protocol import EvalProtocol, run_episodes, summarize

    protocol = EvalProtocol(n_episodes=episodes, seed=seed, batch=min(episodes, 100))
    key = "commanded_fraction"
    ours, _ = run_episodes(TablePolicy.factory(abstraction, table), ENV_ID, None, protocol)
    rule, _ = run_episodes(ShakeWhileWrong.factory(), ENV_ID, None, protocol)
    out = {}
    for name, values in (
        ("table", ours[key]),
        ("rule", rule[key]),
        ("paired", ours[key] - rule[key]),
    ):
        summary = summarize({key: values})[key]
        out[name] = (summary["mean"], summary["ci95"])
    return out


def save_table(path: Path, abstraction: Abstraction, table: Sequence[int]) -> None:
    """Write ``table`` and its abstraction as JSON (:func:`load_table` reads it)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    record = {"abstraction": asdict(abstraction), "table": [int(x) for x in table]}
    path.write_text(json.dumps(record, indent=1) + "\n")


def load_table(path: Path) -> tuple[Abstraction, NDArray[np.int64]]:
    """The abstraction and table :func:`save_table` wrote.

    Raises:
        ValueError: the file is not such a record, or its table does not fit its abstraction.
    """
    if not Path(path).is_file():
        fail("table", "a file written by save_table", str(path))
    record = json.loads(Path(path).read_text())
    try:
        fields = {
            k: tuple(v) if isinstance(v, list) else v for k, v in record["abstraction"].items()
        }
        abstraction = Abstraction(**fields)
        table = np.asarray(record["table"], dtype=np.int64)
    except (KeyError, TypeError, AttributeError) as error:
        fail(str(path), "a table written by save_table", repr(error))
    if table.shape != (2 * abstraction.n_states,):
        fail(str(path), f"a table of {2 * abstraction.n_states} levels", table.shape)
    return abstraction, table


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run :func:`iterate` and :func:`on_policy_check`; print them, write JSON (``--out``)."""
    from agents.script_errors import add_debug_option, check_output_file

    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    add_debug_option(parser)
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--episodes", type=int, default=200, help="counted episodes per round")
    parser.add_argument("--eval-episodes", type=int, default=100)
    parser.add_argument("--epsilon", type=float, default=0.2)
    parser.add_argument("--min-visits", type=int, default=20)
    parser.add_argument(
        "--window", type=int, default=None, help="fit the last N rounds' counts [all]"
    )
    parser.add_argument(
        "--age-edges",
        type=float,
        nargs="+",
        default=list(Abstraction.age_edges_s),
        help="bucket edges of the motion's age (s)",
    )
    parser.add_argument("--out", type=Path, default=None, help="write the rounds as JSON here")
    parser.add_argument("--save-table", type=Path, default=None, help="write the last table here")
    parser.add_argument(
        "--table", type=Path, default=None, help="score this saved table instead of iterating"
    )
    parser.add_argument(
        "--score-seeds",
        type=int,
        nargs="*",
        default=[],
        help="score the table against the rule, paired, on 100 episodes from each seed",
    )
    args = parser.parse_args(argv)
    for option, path in (("--out", args.out), ("--save-table", args.save_table)):
        if path is not None:
            check_output_file(path, option)  # before any episode runs
    if args.table is not None:
        abstraction, table = load_table(args.table)
        return {"scores": _print_scores(table, abstraction, args.score_seeds)}

    def show(r: Round) -> None:
        m = r.model
        print(
            f"round {r.index}: {r.decisions} decisions; model: optimum {m.optimum:.3f}, best "
            f"table {m.best_table:.3f}, rule {m.table:.3f}; the best table on the env "
            f"{r.env[0]:.3f} +- {r.env[1]:.3f}",
            flush=True,
        )

    rounds = iterate(
        args.rounds,
        args.episodes,
        args.eval_episodes,
        epsilon=args.epsilon,
        min_visits=args.min_visits,
        window=args.window,
        abstraction=Abstraction(age_edges_s=tuple(args.age_edges)),
        progress=show,
    )
    abstraction = Abstraction(age_edges_s=tuple(args.age_edges))
    checks = {}
    for name, table in (("rule", rule_table(abstraction)), ("last best table", rounds[-1].table)):
        checks[name] = on_policy_check(np.asarray(table), abstraction, args.eval_episodes)
        env, ci, model = checks[name]
        print(f"on-policy check, {name}: env {env:.3f} +- {ci:.3f}, its own model {model:.3f}")
    out = {
        "rounds": [asdict(r) for r in rounds],
        "on_policy_check": checks,
        "scores": _print_scores(np.asarray(rounds[-1].table), abstraction, args.score_seeds),
    }
    if args.save_table:
        save_table(args.save_table, abstraction, rounds[-1].table)
        print(f"wrote {args.save_table}")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(out, indent=1) + "\n")
        print(f"wrote {args.out}")
    return out


def _print_scores(
    table: NDArray[np.integer], abstraction: Abstraction, seeds: Sequence[int]
) -> dict[int, dict[str, tuple[float, float]]]:
    """:func:`score_against_rule` on each set of ``seeds``, printed."""
    scores = {}
    for seed in seeds:
        scores[seed] = score = score_against_rule(table, abstraction, seed)
        line = ", ".join(
            f"{k} {m:{'+' if k == 'paired' else ''}.3f} +- {c:.3f}" for k, (m, c) in score.items()
        )
        print(f"episodes from {seed}: {line}", flush=True)
    return scores


if __name__ == "__main__":
    from agents.script_errors import run_main

    sys.exit(run_main(main, "agents/fitted_model.py"))
