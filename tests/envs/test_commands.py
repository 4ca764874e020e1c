"""The one command scheduler (cilia_envs/envs/commands.py) against the draws written out."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cilia_envs.envs.commands import CommandSchedule


def test_first_is_one_integer_then_one_uniform_draw():
    schedule = CommandSchedule(3, (2.0, 5.0))
    for seed in range(20):
        by_hand = np.random.default_rng(seed)
        want = (int(by_hand.integers(3)), float(by_hand.uniform(2.0, 5.0)))
        assert schedule.first(np.random.default_rng(seed)) == want


def test_following_is_a_cyclic_shift_to_another_command_due_a_hold_later():
    schedule = CommandSchedule(4, (1.0, 3.0))
    seen = set()
    for seed in range(200):
        by_hand = np.random.default_rng(seed)
        command, due = seed % 4, 10.0 + seed
        shift = 1 + int(by_hand.integers(3))
        want = ((command + shift) % 4, due + float(by_hand.uniform(1.0, 3.0)))
        got = schedule.following(command, due, np.random.default_rng(seed))
        assert got == want
        assert got[0] != command
        assert 1.0 <= got[1] - due < 3.0  # a hold after the due time, not after "now"
        seen.add((command, got[0]))
    assert len(seen) == 12  # every (from, to) pair of 4 commands, none to itself


def test_two_commands_alternate_without_an_integer_draw():
    schedule = CommandSchedule(2, (1.0, 2.0))
    rng, by_hand = np.random.default_rng(5), np.random.default_rng(5)
    command, due = 0, 0.0
    for _ in range(6):
        command_before = command
        command, due_next = schedule.following(command, due, rng)
        assert command == 1 - command_before
        assert due_next == due + float(by_hand.uniform(1.0, 2.0))  # the only draw
        due = due_next


def test_a_held_command_never_changes_and_draws_only_the_command():
    schedule = CommandSchedule(2, None)
    rng, by_hand = np.random.default_rng(9), np.random.default_rng(9)
    command, due = schedule.first(rng)
    assert command == int(by_hand.integers(2))
    assert due == math.inf
    assert rng.random() == by_hand.random()  # no hold was drawn


def test_long_run_frequencies_and_holds():
    """Commands uniform over the others, holds uniform in the range (means within 5 sigma)."""
    schedule = CommandSchedule(3, (2.0, 4.0))
    rng = np.random.default_rng(0)
    command, due = schedule.first(rng)
    counts, holds = np.zeros(3), []
    for _ in range(6000):
        new, next_due = schedule.following(command, due, rng)
        counts[new] += 1
        holds.append(next_due - due)
        command, due = new, next_due
    n = counts.sum()
    assert np.all(np.abs(counts / n - 1 / 3) < 5 * math.sqrt(2 / 9 / n))
    holds = np.asarray(holds)
    assert holds.min() >= 2.0
    assert holds.max() < 4.0
    assert abs(holds.mean() - 3.0) < 5 * (2.0 / math.sqrt(12)) / math.sqrt(holds.size)


@pytest.mark.parametrize(
    ("n", "hold", "match"),
    [
        (0, None, "n_commands must be a positive integer, got 0"),
        (2.5, None, "n_commands must be a positive integer"),
        (2, (0.0, 1.0), "hold_min_s must be a finite number > 0"),
        (2, (2.0, 1.0), "hold_max_s must be a finite number >= 2"),
        (2, (1.0, float("nan")), "hold_max_s"),
    ],
)
def test_bad_schedules_say_what_is_allowed(n, hold, match):
    with pytest.raises(ValueError, match=match):
        CommandSchedule(n, hold)
