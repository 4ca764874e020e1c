"""The command scheduler of every commanding task: which command is in force, and until when.

One rule for the walker's mode commands (:class:`~cilia_envs.envs.tasks.CommandTask`), the
plate's commanded spinning fraction (:class:`~cilia_envs.envs.plate_task.SpinFractionTask`)
and swarm_v0's commanded mode (drawn once, held for the episode):

* at reset the first command is drawn uniformly among the ``n`` (one ``rng.integers(n)``)
  and, for a command that changes, the time of its first change uniformly in
  ``[hold_min_s, hold_max_s)`` seconds (one ``rng.uniform``);
* at a change the next command is drawn uniformly among the ``n - 1`` others, as the cyclic
  shift ``(c + 1 + j) mod n`` with ``j = rng.integers(n - 1)`` (no draw for ``n <= 2``), and
  the change after it is scheduled a new hold after this one was *due* (not after the interval
  that noticed it), so the schedule does not drift with the control interval.

A task keeps the command's index and the due time in its own state and asks the schedule for
the draws; the schedule itself holds no per-episode state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cilia_envs.validation import check_positive, check_real


@dataclass(frozen=True)
class CommandSchedule:
    """Draws of a command among ``n_commands`` and of its hold times.

    Attributes:
        n_commands: how many commands there are (>= 1).
        hold_s: ``(hold_min_s, hold_max_s)``, the range a hold is drawn from (s,
            ``0 < hold_min_s <= hold_max_s``), or None for a command held for the whole
            episode (its due time is ``inf``: no change, no hold draw).
    """

    n_commands: int
    hold_s: tuple[float, float] | None

    def __post_init__(self) -> None:
        if not isinstance(self.n_commands, (int, np.integer)) or self.n_commands < 1:
            raise ValueError(f"n_commands must be a positive integer, got {self.n_commands!r}")
        if self.hold_s is not None:
            least, most = self.hold_s
            check_real("hold_max_s", most, at_least=check_positive("hold_min_s", least))

    def hold(self, rng: np.random.Generator) -> float:
        """One hold time (s): uniform in ``[hold_min_s, hold_max_s)``; ``inf`` if held."""
        if self.hold_s is None:
            return math.inf
        return float(rng.uniform(*self.hold_s))

    def first(self, rng: np.random.Generator) -> tuple[int, float]:
        """``(command, due_s)``: an episode's first command and the time of its first change."""
        command = int(rng.integers(self.n_commands))
        return command, self.hold(rng)

    def following(self, command: int, due_s: float, rng: np.random.Generator) -> tuple[int, float]:
        """``(command, due_s)`` after ``command``, due at ``due_s``, has changed.

        The new command is one of the others (itself if it is the only one); the new due
        time is ``due_s`` plus a fresh hold.
        """
        others = self.n_commands - 1
        shift = 1 + (int(rng.integers(others)) if others > 1 else 0)
        return (int(command) + shift) % self.n_commands, due_s + self.hold(rng)
