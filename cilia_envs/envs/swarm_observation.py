"""What is seen of the swarm's core: the agents' observations, their bounds, the frame drawn.

:class:`SwarmObservation` is the base class of :class:`~cilia_envs.envs.swarm_core.SwarmCore`
that holds the core's read-only side: the bounds of an agent's observation and of the global
state, the observation (:func:`observe_swarm` and the mode
block), the global state and the RGB frame of an arena. It reads the core's arrays and
constants (``config``, ``task``, ``position``, ``velocity``, ``target``, ``mode_observer``...) and
changes nothing but the core's observation buffer.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs import trails
from cilia_envs.envs.entries import clip_entry, nan_to_num_value
from cilia_envs.envs.swarm_task import TARGET_MODES, SwarmModeTask
from cilia_envs.physics.active_solid import unit_forces
from cilia_envs.rendering import draw_swarm, swarm_label


@njit(cache=True)
def observe_swarm(
    y, position, velocity, target, consts, bounds, obs
):  # pragma: no cover (compiled; tests/envs/test_swarm_interval.py checks it against NumPy)
    """Every walker's float32 observation ``obs[b, w]`` (the env docstring's table).

    Positions are finite (a diverged walker keeps its last one), so the distances are too.

    ``X/R, Y/R, cos phi, sin phi, V_x, V_y, omega``; the wall distance ``1 - |X| / R``; for
    each of the ``neighbors`` nearest other walkers (by centre distance, ties to the lower
    index), its position and planar velocity relative to this walker's, positions ``/ R``;
    ``n_mode_obs`` entries left to the core (the mode block of ``observe_mode``); the
    commanded mode one-hot (``n_task_obs`` entries, the last). NaN reads as 0; every entry
    written is clipped to ``bounds`` ``(2, n_obs)``.
    """
    B, W = position.shape[0], position.shape[1]
    c = consts[0]
    R = c.position_scale
    k = c.neighbors
    best_d = np.empty(max(k, 1))
    best_j = np.empty(max(k, 1), dtype=np.int64)
    for b in range(B):
        for i in range(W):
            o = obs[b, i]
            phi = nan_to_num_value(y[b * W + i, 2])
            px, py = position[b, i, 0], position[b, i, 1]
            o[0] = clip_entry(px / R, bounds, 0)
            o[1] = clip_entry(py / R, bounds, 1)
            o[2] = clip_entry(math.cos(phi), bounds, 2)
            o[3] = clip_entry(math.sin(phi), bounds, 3)
            for j in range(3):
                o[4 + j] = clip_entry(velocity[b, i, j], bounds, 4 + j)
            o[7] = clip_entry(1.0 - math.hypot(px, py) / R, bounds, 7)
            filled = 0
            for j in range(W):
                if j == i:
                    continue
                d = math.hypot(position[b, j, 0] - px, position[b, j, 1] - py)
                slot = filled
                while slot > 0 and d < best_d[slot - 1]:  # stable: ties keep index order
                    slot -= 1
                if slot >= k:
                    continue
                last = min(filled, k - 1)
                for m in range(last, slot, -1):
                    best_d[m] = best_d[m - 1]
                    best_j[m] = best_j[m - 1]
                best_d[slot] = d
                best_j[slot] = j
                filled = min(filled + 1, k)
            for m in range(k):
                j = best_j[m]
                e = 8 + 4 * m
                o[e] = clip_entry((position[b, j, 0] - px) / R, bounds, e)
                o[e + 1] = clip_entry((position[b, j, 1] - py) / R, bounds, e + 1)
                o[e + 2] = clip_entry(velocity[b, j, 0] - velocity[b, i, 0], bounds, e + 2)
                o[e + 3] = clip_entry(velocity[b, j, 1] - velocity[b, i, 1], bounds, e + 3)
            e = 8 + 4 * k + c.n_mode_obs
            for m in range(c.n_task_obs):
                o[e + m] = clip_entry(1.0 if m == target[b] else 0.0, bounds, e + m)


class SwarmObservation:
    """The observations, bounds and frames of a :class:`~cilia_envs.envs.swarm_core.SwarmCore`.

    A base class of the core only (it reads the attributes the core sets in its constructor,
    :class:`~cilia_envs.envs.swarm_core.SwarmCore`'s).
    """

    # -- sizes and bounds ----------------------------------------------------------------------
    def observation_bounds(self) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """``(low, high)`` of one agent's observation (velocities clipped at the bounds)."""
        k, v = self.config.neighbors, self.speed_bound
        low, high = (bound.tolist() for bound in self.pose_bounds())
        low = low + [0.0] + [-2.0, -2.0, -2.0 * v, -2.0 * v] * k
        high = high + [1.0] + [2.0, 2.0, 2.0 * v, 2.0 * v] * k
        if self.mode_observer is not None:
            m_low, m_high = self.mode_observer.bounds()
            low, high = [*low, *m_low.tolist(), 0.0], [*high, *m_high.tolist(), 1.0]
        low = low + [0.0] * self.task.n_obs
        high = high + [1.0] * self.task.n_obs
        return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)

    def state_bounds(self) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """``(low, high)`` of :meth:`global_state`'s rows."""
        low, high = (bound.tolist() for bound in self.pose_bounds())
        low = low * self.n_walkers + [0.0] * self.task.n_obs
        high = high * self.n_walkers + [1.0] * self.task.n_obs
        return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)

    # -- observations --------------------------------------------------------------------------
    def task_obs(self) -> NDArray[np.float64]:
        """``(B, task.n_obs)`` one-hot commanded mode (empty for the passive task)."""
        return np.eye(len(TARGET_MODES))[self.target][:, : self.task.n_obs]

    def observe(self) -> NDArray[np.float32]:
        """``(B, W, 8 + 4 k + mode + task)`` float32: own, wall, k nearest, mode block, task.

        Computed from the current outputs (:func:`observe_swarm`)
        and, with ``observe_mode``, the mode observer (:meth:`mode_block`); the array
        returned is a new one.
        """
        observe_swarm(
            self.state.y,
            self.position,
            self.velocity,
            self.target,
            self._consts,
            self._obs_table,
            self._obs,
        )
        if self.n_mode_obs:
            start, stop = self._mode_start, self._mode_start + self.n_mode_obs
            low, high = self._bounds[0][start:stop], self._bounds[1][start:stop]
            self._obs[..., start:stop] = np.clip(np.nan_to_num(self.mode_block()), low, high)
        return self._obs.copy()

    def mode_block(self) -> NDArray[np.float64]:
        """``(B, W, n_mode_obs)`` the mode block, unclipped (empty without ``observe_mode``).

        Per walker the :class:`~cilia_envs.envs.mode_observation.ModeObserver` entries (class
        one-hot over :data:`MODE_CLASSES`, class clock, last applied action, the 1 s / 5 s
        averages of ``|V|`` and ``omega``), then its arena's ``target_fraction`` (the
        core's task state, :attr:`~cilia_envs.envs.swarm_task.SwarmNoTask.state`).
        """
        B, W = self.n_envs, self.n_walkers
        if self.mode_observer is None:
            return np.zeros((B, W, 0))
        own = self.mode_observer.observation().reshape(B, W, -1)
        shared = np.broadcast_to(self.target_fraction[:, None, None], (B, W, 1))
        return np.concatenate([own, shared], axis=2)

    def global_state(self) -> NDArray[np.float32]:
        """``(B, 7 W + task)`` float32: every walker's own entries, then the task's.

        The first seven entries and the task entries of the walkers' observations (the same
        values, clipped to the same bounds).
        """
        obs = self.observe()
        own = obs[..., :7].reshape(self.n_envs, -1)
        task = obs[:, 0, obs.shape[-1] - self.task.n_obs :]
        return np.concatenate([own, task], axis=1)

    def draw(self, b: int, size: int = 500, commanded: str | None = None) -> NDArray[np.uint8]:
        """RGB frame of arena ``b``: every walker, its cilia arrows, its trail and the HUD.

        The HUD (:func:`~cilia_envs.rendering.swarm_label`) reads the last interval: the
        walkers' Gamma (one value on a shared plate, else the range), the time
        (``steps * control_dt``), the count of walkers in each mode and the command:
        ``commanded`` where given (the plate env's), else the "mode" task's target mode
        (no command line for ``task="none"``).
        """
        W = self.n_walkers
        rows = slice(b * W, (b + 1) * W)
        forces = unit_forces(self.design, self.state)[rows]
        if commanded is None and isinstance(self.task, SwarmModeTask):
            commanded = TARGET_MODES[int(self.target[b])]
        label = swarm_label(
            self.gamma[b],
            float(self.steps[b]) * self.config.control_dt,
            [Mode(m).name for m in self.modes[b]],
            commanded,
        )
        return draw_swarm(
            self.position[b],
            np.nan_to_num(self.state.phi[rows]),
            self.design.positions,
            forces,
            self.boundary.radius,
            trails=trails.ordered(self.trail[b], int(self.steps[b])),
            size=size,
            label=label,
        )
