"""The walker cores: B walkers of one scene advanced together on arrays.

:class:`WalkerCore` is the arena core (:class:`~cilia_envs.envs.arena_core.ArenaCore`) at one
walker per sub-env, with what the Gymnasium envs add: the walker tasks
(:mod:`~cilia_envs.envs.tasks`), the observation the compiled finish writes (and, in NumPy,
the mode block, a NumPy task's entries and the cilia), the infos, and
``step((B, A)) -> (reward, terminated)`` of decisions of ``decision_steps`` intervals. Scene
specifics (boundary, pose observation, drawing) are the hooks that
:mod:`~cilia_envs.envs.walker1d` and :mod:`~cilia_envs.envs.walker2d` implement; the
Gymnasium adapters (:mod:`~cilia_envs.envs.adapters`) drive it through
:class:`~cilia_envs.envs.interface.EnvCore`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.envs import walker_interval
from cilia_envs.envs.arena_core import ArenaCore
from cilia_envs.envs.arguments import resolve_maps
from cilia_envs.envs.interface import EnvCore
from cilia_envs.envs.task_rules import PYTHON_TASK
from cilia_envs.envs.tasks import Task, make_task
from cilia_envs.envs.trails import trail_in_order
from cilia_envs.envs.walker_config import WalkerConfig
from cilia_envs.envs.walker_interval import IntervalFunctions, interval_functions
from cilia_envs.physics import compile_ahead
from cilia_envs.physics.active_solid import unit_forces
from cilia_envs.physics.vibration import GammaMap, VibrationMap, default_map


class WalkerCore(ArenaCore, EnvCore):
    """B walkers of one scene advanced together; arrays in, arrays out.

    The arena core at W = 1 (:class:`~cilia_envs.envs.arena_core.ArenaCore`: the engine,
    outputs, modes, trail and the three calls of an interval). Subclasses set ``dim`` and
    implement :meth:`make_boundary`, :meth:`pose_bounds`, :attr:`position_limit`,
    :attr:`position_scale`, :attr:`near_wall_distance` and :meth:`draw`. A vibration map that
    is not a :class:`~cilia_envs.physics.vibration.VibrationMap`, a task with ``code =
    PYTHON_TASK`` and ``observe_cilia`` add NumPy work around the compiled calls.

    Args:
        config: the env's config.
        n_envs: number of sub-envs B.
        render: keep the trail :meth:`draw` shows (the envs pass ``render_mode is not None``;
            without it no trail is written).

    Attributes (updated in place by :meth:`step`):
        outputs: ``(B,)`` records of the last interval
            (:func:`~cilia_envs.envs.walker_interval.outputs_dtype`), each field also a
            ``(B, ...)`` view on the core: ``position``, ``displacement`` (l0), ``velocity``
            (``V_x`` in 1D; ``V_x, V_y, omega`` in 2D, in ``V_ref`` and rad per ``t0``),
            ``gamma``, ``drive``, ``time_s``, ``steps`` (int64), ``wall_contact``,
            ``diverged`` (bool), ``gamma_cost``, ``nudge_cost``, ``reward``, ``due``,
            ``task_info``.
        modes: ``(B,)`` int8 locomotion modes.
    """

    #: What a saved state holds (:mod:`~cilia_envs.envs.state`): the arena core's (engine
    #: state, task, mode observer, output records, modes, trail, met intervals), the sub-envs'
    #: generators and the observation. Not the constants, the per-env and task tables, the
    #: controls and records buffers each interval writes first.
    STATE_FIELDS: ClassVar[tuple[str, ...]] = (*ArenaCore.STATE_FIELDS, "rngs", "_obs")

    default_task: ClassVar[str] = "none"

    def __init__(self, config: WalkerConfig, n_envs: int, render: bool = True) -> None:
        super().__init__(config, n_envs, trail_length=config.trail_length if render else 0)

    def _make_task(self, n_envs: int) -> Task:
        """The config's task for ``n_envs`` sub-envs; a cold start's helper starts here.

        The helper compiles the interval's calls while the scene is built
        (:meth:`~cilia_envs.envs.interval_binding.BoundInterval.start_helper`).
        """
        task = make_task(self.config.task, self.dim, self.default_task).spawn(n_envs)
        self._early_helper = compile_ahead.spawn_if_cold(
            interval_functions(self.dim, task.code).finish, (walker_interval.__name__,)
        )
        return task

    def _scene_maps(self, n_envs: int) -> list[GammaMap]:
        """The config's ``vibration`` (one map, or one per sub-env), else :meth:`preset_map`."""
        return resolve_maps(self.config.vibration, self.preset_map(), n_envs)

    def _set_up(self) -> None:
        """The generators, and the flags of the NumPy work around the compiled calls."""
        n = self.n_envs
        self.rngs: list[np.random.Generator] = [np.random.default_rng(0)] * n
        self._python_task = self.task.code == PYTHON_TASK
        self._n_pose = self.pose_bounds()[0].size
        self._all = np.arange(n)
        self._python_observation = (
            self._python_task or self.config.observe_cilia or self.mode_observer is not None
        )

    def _interval_calls(self) -> tuple[IntervalFunctions, tuple[int, int]]:
        """The copies compiled for this dimension and task (:func:`interval_functions`)."""
        key = (self.dim, self.task.code)
        return interval_functions(*key), key

    def _not_finite(self, bad: int, actions: NDArray[Any]) -> ValueError:
        """The entry the controls' call found not finite, by flat index, and the actions."""
        return ValueError(
            f"action must be finite, got {actions.reshape(-1)[bad]!r} at flat "
            f"index {bad} of {actions.tolist()}"
        )

    # -- scene hooks ---------------------------------------------------------------------------
    @property
    def position_limit(self) -> float:
        """Largest ``|X|`` (1D) or ``|X|`` radius scale (2D) used to normalise positions (l0)."""
        raise NotImplementedError

    def pose_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(low, high)`` of the pose and velocity entries of the observation."""
        raise NotImplementedError

    def preset_map(self) -> VibrationMap:
        """The vibration map used when ``vibration`` is not given: the design's preset."""
        return default_map(self.design)

    # -- spaces --------------------------------------------------------------------------------
    def observation_bounds(self) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """``(low, high)`` of the full single-env observation."""
        low, high = self.pose_bounds()
        t_low, t_high = self.task.obs_bounds()
        parts_low, parts_high = [low, t_low], [high, t_high]
        if self.mode_observer is not None:
            m_low, m_high = self.mode_observer.bounds()
            parts_low.append(m_low)
            parts_high.append(m_high)
        if self.config.observe_cilia:
            k = self.design.n_units * self.dim
            parts_low.append(-np.ones(k))
            parts_high.append(np.ones(k))
        return (
            np.concatenate(parts_low).astype(np.float32),
            np.concatenate(parts_high).astype(np.float32),
        )

    # -- episodes ------------------------------------------------------------------------------
    def reset_envs(self, indices: NDArray[np.intp], rngs: Sequence[np.random.Generator]) -> None:
        """Start new episodes for the sub-envs ``indices``, drawing from ``rngs`` (one each)."""
        indices = np.asarray(indices, dtype=np.intp)
        for b, rng in zip(indices, rngs, strict=True):
            self.rngs[b] = rng  # the task's draws of the episode come from it
        self._restart(indices, rngs)
        self._write_observation(indices)

    def _write_observation(self, indices: NDArray[np.intp]) -> None:
        """The observation of ``indices`` from the current outputs (after a reset or restore)."""
        self._await_helper()
        self._bound.observe(indices)
        self._write_python_observation(indices)

    def _write_python_observation(self, indices: NDArray[np.intp]) -> None:
        """The entries the compiled calls leave: a NumPy task's inputs and the cilia."""
        if self.mode_observer is not None and not (self._python_task or self.config.observe_cilia):
            start = self._n_pose + self.task.n_obs
            self.mode_observer.write(self._obs, start, self._obs_table)  # every row: current
            return
        parts = []
        if self._python_task:
            parts.append(self.task.observe(self.n_envs)[indices])
        if self.mode_observer is not None:
            parts.append(self.mode_observer.observation()[indices])
        if self.config.observe_cilia:
            parts.append(self._cilia_observation()[indices])
        if parts:
            start = self._n_pose + (0 if self._python_task else self.task.n_obs)
            low, high = self._bounds[0][start:], self._bounds[1][start:]
            block = np.nan_to_num(np.concatenate(parts, axis=1))
            self._obs[indices, start:] = np.clip(block, low, high)

    def step(
        self, actions: NDArray[np.float64], active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Advance every sub-env by one decision (``decision_steps`` control intervals).

        Args:
            actions: ``(B, n_actions)`` float64; non-finite entries raise ``ValueError``,
                values outside [-1, 1] are clipped.
            active: ``(B,)`` the sub-envs that step; the others are held
                (:meth:`EnvCore.step <cilia_envs.envs.interface.EnvCore.step>`).

        Returns:
            ``(reward, terminated)``, views overwritten by the next call (copy to keep them):
            the interval's reward, or the mean (sum) over the decision's intervals
            (:mod:`~cilia_envs.envs.decisions`); a sub-env that terminates ends its decision.
        """
        if self._helper is not None:
            self._await_helper()
        reward, terminated = self._decide(actions, active)
        if self._python_observation:
            self._write_python_observation(self._all)
        return reward, terminated

    def _interval(
        self, actions: NDArray[np.float64], active: NDArray[np.bool_], count_met: bool = False
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_] | None]:
        """One control interval: the arena core's three calls, then the task's Python work.

        Returns ``(reward, terminated, met)`` (:data:`.decisions.Interval`).
        ``met`` (with ``count_met``) is the task's :meth:`~cilia_envs.envs.tasks.Task.met`,
        taken before a due command changes: the interval's own command.
        """
        n_due = self._run_interval(actions, active)
        interval = self._bound
        met = self.task.met(self.modes, self.drive > 0.0) if count_met else None
        if n_due:
            due = np.flatnonzero(self.due)
            for b in due:
                self.task.on_due(int(b), self.rngs[b])
            interval.observe(due)
        if self._python_task:
            reward, terminated = self.task.step(self, active)
            self.reward += np.where(active, reward, 0.0)
            interval.terminated |= terminated & active
        if self.mode_observer is not None:
            self._observe_mode(actions, active)
        return self.reward, interval.terminated, met

    def observe(self) -> NDArray[np.float32]:
        """``(B, obs_dim)`` float32 observations (a copy)."""
        return self._obs.copy()

    def _cilia_observation(self) -> NDArray[np.float64]:
        return self.unit_forces()[..., : self.dim].reshape(self.n_envs, -1)

    def unit_forces(self) -> NDArray[np.float64]:
        """``(B, N, 2)`` lab-frame active force of each unit (``n_i`` or ``m_i e_i(phi)``)."""
        forces = unit_forces(self.design, self.state)
        if self.dim == 1:
            forces[..., 1] = 0.0
        return forces

    def infos(self) -> dict[str, NDArray[Any]]:
        """Per-sub-env info arrays (the keys of the single env's ``info``)."""
        return {
            **self.interval_infos(),
            "driven": self.drive > 0.0,
            **self._decision_info(),
            **self.task.info(),
        }

    def _decision_info(self) -> dict[str, NDArray[np.int64]]:
        """``met_intervals`` of a decision of several intervals (mode tasks), else nothing."""
        if self.config.decision_steps > 1 and self.task.mode_classes:
            return {"met_intervals": self._met_intervals.copy()}
        return {}

    def info(self, b: int) -> dict[str, Any]:
        """Info of sub-env ``b`` with plain Python scalars (the keys of :meth:`infos`)."""
        info = {
            "gamma": float(self.gamma[b]),
            "mode": int(self.modes[b]),
            "time": float(self.time_s[b]),
            "wall_contact": bool(self.wall_contact[b]),
            "diverged": bool(self.diverged[b]),
            "driven": bool(self.drive[b] > 0.0),
            **{k: v[b].item() for k, v in self._decision_info().items()},
        }
        if self._python_task:
            info.update(self.task.info_of(b))
        elif self.task.info_key is not None:
            info[self.task.info_key] = int(self.task_info[b])
        return info

    def observation(self, b: int) -> NDArray[np.float32]:
        """Sub-env ``b``'s observation (a copy)."""
        return self._obs[b].copy()

    def trail_of(self, b: int) -> NDArray[np.float64]:
        """Past centre positions of sub-env ``b`` (oldest first, without the unfilled)."""
        return trail_in_order(self.trail[b], int(self.steps[b]))
