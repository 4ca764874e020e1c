"""The walker cores: B walkers of one scene advanced together on arrays.

:class:`WalkerCore` holds B walkers of one scene (the 1D track or the 2D arena) and does all
the per-interval work on arrays: action -> (Gamma, nudges) -> the engine's controls through the
vibration map -> one compiled engine call of ``control_dt / physics_dt`` steps ->
observation, locomotion mode, task reward (:mod:`~cilia_envs.envs.walker_interval`). Scene specifics
(boundary, pose observation, mode rule, drawing) are the few abstract methods that
:mod:`~cilia_envs.envs.walker1d` and :mod:`~cilia_envs.envs.walker2d` implement; the
Gymnasium adapters (:mod:`~cilia_envs.envs.adapters`) drive it through
:class:`~cilia_envs.envs.interface.EnvCore`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import MODE_ENTER, MODE_LEAVE, MODE_SCALE_FLOOR, Mode
from cilia_envs.envs import walker_interval
from cilia_envs.envs.arguments import group_maps, resolve_maps
from cilia_envs.envs.decisions import (
    hold_decision,
)
from cilia_envs.envs.interface import EnvCore
from cilia_envs.envs.interval_binding import BoundInterval
from cilia_envs.envs.mode_observation import observer_for
from cilia_envs.envs.rebinding import Rebinding
from cilia_envs.envs.stability import ControlLimits, default_physics_dt
from cilia_envs.envs.task_rules import PYTHON_TASK
from cilia_envs.envs.tasks import make_task
from cilia_envs.envs.trails import trail_in_order
from cilia_envs.envs.walker_config import WalkerConfig
from cilia_envs.envs.walker_interval import (
    interval_functions,
    make_constants,
    outputs,
)
from cilia_envs.physics import compile_ahead
from cilia_envs.physics.active_solid import (
    ActiveSolid,
    ActiveSolidParams,
    unit_forces,
)
from cilia_envs.physics.boundaries import DiskArena, Track
from cilia_envs.physics.designs import get_design
from cilia_envs.physics.vibration import VibrationMap, default_map


class WalkerCore(Rebinding, EnvCore):
    """B walkers of one scene advanced together; arrays in, arrays out.

    Subclasses set ``dim`` and implement :meth:`make_boundary`, :meth:`pose_bounds`,
    :meth:`position_scale`, :meth:`near_wall_distance` and :meth:`draw`. One control interval
    is three compiled calls (:mod:`~cilia_envs.envs.walker_interval`): the controls from the
    actions, the engine's kernel bound once to the state (:meth:`ActiveSolid.bound_kernel`), and the
    outputs, mode, task reward and observation. A vibration map that is not a
    :class:`~cilia_envs.physics.vibration.VibrationMap`, a task with ``code = PYTHON_TASK`` and
    ``observe_cilia`` add NumPy work around them.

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

    #: What a saved state holds (:mod:`~cilia_envs.envs.state`): the engine state, the task
    #: and the mode observer (by their own ``STATE_FIELDS``), the sub-envs' generators, the
    #: last interval's output records (the named views ``position``, ``gamma``... read them), the
    #: modes, trail, observation and the last decision's met intervals. Not the constants, the
    #: per-env and task tables, the controls and records buffers each interval writes first.
    STATE_FIELDS: ClassVar[tuple[str, ...]] = (
        "state",
        "task",
        "mode_observer",
        "rngs",
        "outputs",
        "modes",
        "trail",
        "_obs",
        "_met_intervals",
    )

    dim: ClassVar[int] = 2

    def __init__(self, config: WalkerConfig, n_envs: int, render: bool = True) -> None:
        if not isinstance(n_envs, (int, np.integer)) or n_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {n_envs!r}")
        self.config = config  # the scene methods read it; the step is resolved below
        self.n_envs = n = int(n_envs)
        self.task = make_task(config.task, self.dim, self.default_task).spawn(n)
        # a cold start's helper starts while the scene is built (BoundInterval.start_helper: jobs)
        self._early_helper = compile_ahead.spawn_if_cold(
            interval_functions(self.dim, self.task.code).finish, (walker_interval.__name__,)
        )
        self.design = get_design(config.design)
        self.maps = resolve_maps(config.vibration, self.preset_map(), n)
        self.time_unit_s = self.maps[0].time_unit_s
        self._map_groups = group_maps(self.maps)
        #: the largest controls, and the checks and bounds they set
        self.limits = ControlLimits.of(self.maps, config, self.dim)
        #: Observed velocities are clipped at twice the largest the controls can sustain.
        self.speed_bound, self.rate_bound = self.limits.velocity_bounds(self.design)
        self.boundary = self.make_boundary()
        if config.physics_dt is None:
            self.config = config = self._with_default_step(config, self.limits.speed_at)
        self.dt = config.physics_dt / self.time_unit_s
        params = self._engine_params(config, self.dt)
        self.solid = ActiveSolid(self.design, params, self.boundary)
        self.limits.check(self.solid, self.time_unit_s)
        self._template = ActiveSolid(self.design, params[0], self.boundary)
        self.state = self.solid.initial_state(0, config.init)
        self.n_nudges = (self.dim + (self.dim == 2)) if config.nudges else 0
        self.n_actions = 1 + self.n_nudges
        self.gamma_levels = np.array(config.gamma_levels or (), dtype=np.float64)
        rate_bound = self.rate_bound if self.dim == 2 else self.speed_bound
        self.mode_observer = (
            observer_for(
                self.task, n, self.n_actions, config.control_dt, self.speed_bound, rate_bound
            )
            if config.observe_mode
            else None
        )
        self.rngs: list[np.random.Generator] = [np.random.default_rng(0)] * n
        self.outputs = outputs(n, self.dim)
        self._view_outputs()  # the scene's set-up reads them; _bind makes them again
        self.modes = np.full(n, Mode.STATIC, dtype=np.int8)
        self.rotation_rates = np.array([self._vortex_rate(m.tau_n) for m in self.maps])
        length = config.trail_length if render else 0
        self.trail = np.full((n, length, self.dim), np.nan)
        self._bounds = self.observation_bounds()
        self._obs = np.zeros((n, self._bounds[0].size), dtype=np.float32)
        self._set_up_compiled()

    def _with_default_step(
        self, config: WalkerConfig, speed_at: Callable[[float], list[float]]
    ) -> WalkerConfig:
        """``config`` with this scene's default step (:func:`default_physics_dt`)."""
        # the contact limit does not depend on the probe's step (any small one will do)
        probe = ActiveSolid(self.design, self._engine_params(config, 1e-6), self.boundary)
        step = default_physics_dt(
            probe, self.time_unit_s, config.control_dt, config.gamma_max, speed_at
        )
        return dataclasses.replace(config, physics_dt=step)

    def _engine_params(self, config: WalkerConfig, dt: float) -> list[ActiveSolidParams]:
        """The engine's parameters of every sub-env's map at step ``dt`` (model time units)."""
        return [
            ActiveSolidParams(
                inertia=m.inertia, tau_n=m.tau_n, noise=0.0, dt=dt, scheme=config.scheme
            )
            for m in self.maps
        ]

    def _set_up_compiled(self) -> None:
        """The compiled interval bound to this core's arrays, and the core's own tables."""
        cfg, n = self.config, self.n_envs
        self._python_task = self.task.code == PYTHON_TASK
        self._obs_bounds = np.stack(self._bounds)
        self._n_pose = self.pose_bounds()[0].size
        self._all = np.arange(n)
        self._met_intervals = np.zeros(n, dtype=np.int64)
        self._python_observation = (
            self._python_task or cfg.observe_cilia or self.mode_observer is not None
        )
        self._bind()

    def _bind(self) -> None:
        """The views, and the interval bound to this core's arrays (:mod:`.interval_binding`)."""
        self._view_outputs()
        key = (self.dim, self.task.code)
        self._bound = BoundInterval(
            self,
            interval_functions(*key),
            self._constants(),
            self.task.kernel_params(self),
            self.task.state,
            self._obs,
            self._obs_bounds,
            helper_key=key,
        )
        self._helper = self._bound.start_helper(self._early_helper)
        self._early_helper = None

    def _constants(self) -> np.ndarray:
        """The compiled calls' constants (:data:`~.walker_interval.CONSTANTS`)."""
        cfg = self.config
        return make_constants(
            gamma_max=cfg.gamma_max,
            force_max=cfg.force_max,
            torque_scale=cfg.torque_max * self.design.inertia,
            gamma_cost=cfg.gamma_cost,
            nudge_cost=cfg.nudge_cost,
            n_nudges=self.n_nudges,
            use_table=all(type(m) is VibrationMap for m in self.maps),
            span=cfg.n_substeps * self.dt,
            n_task_obs=self.task.n_obs,
            control_dt=cfg.control_dt,
            score_floor=MODE_SCALE_FLOOR,
            enter=MODE_ENTER,
            leave=MODE_LEAVE,
            position_scale=self.position_scale,
            near_wall=self.near_wall_distance,
            dim=self.dim,
        )

    def unbound_names(self) -> tuple[str, ...]:
        """The bound interval, its helper and the views of :attr:`outputs`."""
        return ("_bound", "_helper", *self.outputs.dtype.names)

    def _view_outputs(self) -> None:
        """``core.position``, ``core.gamma``...: one view per field of :attr:`outputs`."""
        for name in self.outputs.dtype.names:
            setattr(self, name, self.outputs[name])

    # -- scene hooks ---------------------------------------------------------------------------
    default_task: ClassVar[str] = "none"

    def make_boundary(self) -> Track | DiskArena:
        """The engine boundary of the scene, in model units."""
        raise NotImplementedError

    @property
    def position_limit(self) -> float:
        """Largest ``|X|`` (1D) or ``|X|`` radius scale (2D) used to normalise positions (l0)."""
        raise NotImplementedError

    @property
    def position_scale(self) -> float:
        """What ``obs[0]`` (and in 2D ``obs[1]``) divides the position by (l0)."""
        raise NotImplementedError

    @property
    def near_wall_distance(self) -> float:
        """``|X|`` from which a resting 1D walker counts as TRAPPED (l0; ``inf`` in 2D)."""
        return math.inf

    def pose_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(low, high)`` of the pose and velocity entries of the observation."""
        raise NotImplementedError

    # -- set-up helpers ------------------------------------------------------------------------
    def preset_map(self) -> VibrationMap:
        """The vibration map used when ``vibration`` is not given: the design's preset."""
        return default_map(self.design)

    def _vortex_rate(self, tau_n: float) -> float:
        from cilia_envs.physics.active_solid import vortex_rotation_rate

        return vortex_rotation_rate(self.design, tau_n) if self.dim == 2 else 1.0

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
        for b, rng in zip(indices, rngs, strict=True):
            self.rngs[b] = rng
            seed = int(rng.integers(2**63 - 1))
            self._template.restart(self.state, slice(b, b + 1), seed, self.config.init)
            self.task.reset(int(b), rng, self)
        self._clear(np.asarray(indices, dtype=np.intp))
        self._write_observation(np.asarray(indices, dtype=np.intp))

    def _clear(self, indices: NDArray[np.intp]) -> None:
        """Outputs of ``indices`` as at the start of an episode (at the state's position)."""
        self.outputs[indices] = 0
        self.position[indices] = self.state.position[indices]
        self.modes[indices] = Mode.STATIC
        self.trail[indices] = np.nan
        if self.trail.shape[1]:
            self.trail[indices, 0] = self.state.position[indices]
        if self.mode_observer is not None:
            self.mode_observer.reset(indices)

    def _write_observation(self, indices: NDArray[np.intp]) -> None:
        """The observation of ``indices`` from the current outputs (after a reset or restore)."""
        self._await_helper()
        self._bound.observe(indices)
        self._write_python_observation(indices)

    def _write_python_observation(self, indices: NDArray[np.intp]) -> None:
        """The entries the compiled calls leave: a NumPy task's inputs and the cilia."""
        if self.mode_observer is not None and not (self._python_task or self.config.observe_cilia):
            start = self._n_pose + self.task.n_obs
            self.mode_observer.write(self._obs, start, self._obs_bounds)  # every row: current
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
        cfg = self.config
        if cfg.decision_steps == 1:
            reward, terminated, _ = self._interval(actions, active)
        else:
            reward, terminated, self._met_intervals = hold_decision(
                lambda live: self._interval(actions, live, count_met=True),
                active,
                cfg.decision_steps,
                cfg.decision_reward,
            )
        if self._python_observation:
            self._write_python_observation(self._all)
        return reward, terminated

    def _interval(
        self, actions: NDArray[np.float64], active: NDArray[np.bool_], count_met: bool = False
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_] | None]:
        """One control interval: controls, engine, outputs, task (:data:`.decisions.Interval`).

        ``met`` (with ``count_met``) is the task's :meth:`~cilia_envs.envs.tasks.Task.met`,
        taken before a due command changes: the interval's own command.
        """
        interval = self._bound
        _raise_if_not_finite(interval.prepare(actions, active), actions)
        if not interval.vibration_table:
            self._python_controls(active)
        interval.run_engine()
        n_due = interval.finish(active)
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

    def _observe_mode(self, actions: NDArray[np.float64], active: NDArray[np.bool_]) -> None:
        """Add the interval just run to the mode observer (:mod:`.mode_observation`)."""
        self.mode_observer.record(
            self.modes, self.gamma, self.config.gamma_max, actions, self.velocity, active
        )

    def _python_controls(self, active: NDArray[np.bool_]) -> None:
        """Drive and noise from maps that are not a VibrationMap, checked like the engine's."""
        gamma = self.gamma
        for gamma_map, idx in self._map_groups:
            drive, noise = self.limits.checked_map_controls(gamma_map, gamma[idx], self.solid)
            self._bound.kernel_drive[idx, 0] = drive
            self._bound.kernel_noise[idx] = noise
        self.drive[active] = self._bound.kernel_drive[active, 0]  # a held row keeps its outputs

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


def _raise_if_not_finite(bad: int, actions: NDArray[Any]) -> None:
    """``ValueError`` naming the entry the controls' call found not finite (``bad >= 0``)."""
    if bad >= 0:
        raise ValueError(
            f"action must be finite, got {actions.reshape(-1)[bad]!r} at flat "
            f"index {bad} of {actions.tolist()}"
        )
