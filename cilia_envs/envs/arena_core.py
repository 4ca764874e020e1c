"""The one arena core: B arenas of W walkers, advanced by the one interval pipeline.

:class:`ArenaCore` is what every walker scene is built on. Arena ``b``'s walker ``w`` is row
``b W + w`` of one :class:`~cilia_envs.physics.active_solid.ActiveSolid` batch, and one control
interval is three named calls of its
:class:`~cilia_envs.envs.interval_binding.BoundInterval`: prepare the controls, run the engine,
finish the interval. The core holds what every scene shares:

* the scene: the Gamma map of each arena, the boundary, the engine and its stability checks
  (:class:`~cilia_envs.envs.stability.ControlLimits`);
* the outputs: one :func:`~cilia_envs.envs.walker_interval.outputs_dtype` record per walker,
  with a named view per field (``core.gamma``...);
* the modes, the trail, the mode observer;
* the restart of an arena, and the interval itself, with the map applied in NumPy where it
  is not a :class:`~cilia_envs.physics.vibration.VibrationMap`.

Its subclasses add what their envs see and how they are driven:

* :class:`~cilia_envs.envs.walker_core.WalkerCore` (W = 1, the 1D track and the 2D arena of
  the Gymnasium envs): the walker tasks (:mod:`~cilia_envs.envs.tasks`), the observation the
  finish writes, ``step((B, A)) -> (reward, terminated)``;
* :class:`~cilia_envs.envs.swarm_core.SwarmCore` (W walkers per arena, ``swarm_v0`` and
  ``CiliaSwarm-v0``): the swarm's task descriptions (:mod:`~cilia_envs.envs.swarm_task`), the
  observation of :mod:`~cilia_envs.envs.swarm_observation`,
  ``step((B, W, A)) -> (B, W)`` rewards.

The defaults (map, scheme, step) are each env's config's, not the core's
(``docs/development.md``, "One arena core").
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from collections.abc import Sequence
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import MODE_ENTER, MODE_LEAVE, MODE_SCALE_FLOOR, Mode
from cilia_envs.envs import trails, walker_interval
from cilia_envs.envs.arguments import group_maps, scene_argument
from cilia_envs.envs.decisions import LevelActions, hold_decision
from cilia_envs.envs.interval_binding import BoundInterval
from cilia_envs.envs.mode_observation import observer_for
from cilia_envs.envs.rebinding import Rebinding
from cilia_envs.envs.stability import ControlLimits, default_physics_dt
from cilia_envs.envs.walker_interval import IntervalFunctions, make_constants, outputs
from cilia_envs.physics.active_solid import ActiveSolid, ActiveSolidParams, vortex_rotation_rate
from cilia_envs.physics.boundaries import DiskArena, Track, WalkerContact
from cilia_envs.physics.compile_ahead import Pending
from cilia_envs.physics.designs import get_design
from cilia_envs.physics.vibration import GammaMap, VibrationMap


@runtime_checkable
class ArenaTask(Protocol):
    """What the arena core reads of its task: the walker tasks' and the swarm's protocol.

    :class:`~cilia_envs.envs.tasks.Task` (the walker envs') and the swarm tasks of
    :mod:`~cilia_envs.envs.swarm_task` both satisfy it; the walker envs' tasks add their NumPy
    ``step``, ``observe`` and ``info`` on top.

    Attributes:
        n_obs: the task's entries in one walker's observation.
        mode_classes: the classes of the observed mode (empty: the task reads no mode, and
            the core observes none).
        state: the per-sub-env state the compiled finish reads and writes (saved with the
            env, :attr:`STATE_FIELDS`).
    """

    n_obs: int
    mode_classes: tuple[str, ...]
    state: np.ndarray
    STATE_FIELDS: ClassVar[tuple[str, ...]]

    def spawn(self, n_envs: int) -> ArenaTask:
        """A copy with a fresh state for ``n_envs`` sub-envs."""

    def reset(self, b: int, rng: np.random.Generator, core: Any) -> None:
        """Sub-env ``b``'s new episode, drawing from ``rng`` (after its engine rows restart)."""

    def kernel_params(self, core: Any) -> np.ndarray:
        """The compiled finish's parameter record (:data:`~.task_rules.TASK_PARAMS`)."""

    def mode_class(self, modes: NDArray[np.integer]) -> NDArray[np.int64]:
        """The class in :attr:`mode_classes` of each classified mode."""


class ArenaCore(LevelActions, Rebinding):
    """B arenas of W walkers (engine row ``b W + w``) advanced together; arrays in, arrays out.

    The constructor builds the scene from ``config`` (the walker envs'
    :class:`~cilia_envs.envs.walker_config.WalkerConfig` or the swarm's
    :class:`~cilia_envs.envs.swarm_config.SwarmConfig`; it reads ``design``, ``gamma_max``,
    ``nudges``, ``force_max``, ``torque_max``, ``gamma_cost``, ``nudge_cost``, ``control_dt``,
    ``physics_dt``, ``scheme``, ``init``, ``observe_mode`` and ``gamma_levels``), then binds the
    interval. Its task is an :class:`ArenaTask`. A subclass sets :attr:`dim` and the scene's
    hooks: :meth:`_make_task`, :meth:`_scene_maps`, :meth:`make_boundary`,
    :attr:`position_scale`, :meth:`observation_bounds`, :meth:`_interval_calls`,
    :meth:`_interval` and :meth:`_not_finite`.

    Args:
        config: the env's config.
        n_envs: arenas (sub-envs) B, a positive integer.
        n_walkers: walkers W per arena.
        trail_length: past centre positions kept per walker (0: none).

    Attributes:
        outputs: ``(B W,)`` records of the last interval, one per walker
            (:func:`~cilia_envs.envs.walker_interval.outputs_dtype`); every field is also a
            view on the core shaped :attr:`walker_shape` + the field's own (``position``,
            ``velocity``, ``gamma``, ``drive``, ``reward``...).
        modes: locomotion modes (int8 :class:`~cilia_envs.analysis.modes.Mode`),
            :attr:`walker_shape`.
        trail: :attr:`walker_shape` + ``(trail_length, dim)`` past positions
            (:mod:`~cilia_envs.envs.trails`).
        maps: the Gamma map of each arena; limits: their :class:`ControlLimits`;
        speed_bound, rate_bound: the observed velocities' bounds.
        solid, state: the engine and its state; boundary: its wall.
        mode_observer: the :class:`~cilia_envs.envs.mode_observation.ModeObserver` of the
            ``B W`` walkers with ``observe_mode`` and a task that reads a mode, else None.
    """

    #: What a saved state holds of every arena core (:mod:`~cilia_envs.envs.state`): the
    #: engine state, the task and the mode observer (by their own ``STATE_FIELDS``), the
    #: output records (the named views read them), modes, trail and the last decision's met
    #: intervals.
    STATE_FIELDS: ClassVar[tuple[str, ...]] = (
        "state",
        "task",
        "mode_observer",
        "outputs",
        "modes",
        "trail",
        "_met_intervals",
    )
    #: The scene's dimension, 1 (track) or 2 (disk arena).
    dim: ClassVar[int] = 2
    #: Per-walker arrays have a walker axis, ``(B, W, ...)``; False: ``(B, ...)`` (W = 1).
    walker_axis: ClassVar[bool] = False
    #: The config field a scene too small for the design is reported as (None: not named).
    scene_size: ClassVar[str | None] = None
    #: The record of the compiled calls' constants (:meth:`_scene_constants` adds its fields).
    CONSTANTS: ClassVar[np.dtype] = walker_interval.CONSTANTS
    #: A cold start's compile helper started while the scene is built, or None.
    _early_helper: Pending | None = None

    def __init__(self, config: Any, n_envs: int, n_walkers: int = 1, trail_length: int = 0) -> None:
        if not isinstance(n_envs, (int, np.integer)) or n_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {n_envs!r}")
        self.config = config  # the scene hooks read it; the step is resolved below
        self.n_envs = B = int(n_envs)
        self.n_walkers = W = int(n_walkers)
        self.task = self._make_task(B)
        self.design = get_design(config.design)
        self.maps = self._scene_maps(B)
        self.time_unit_s = self.maps[0].time_unit_s
        self._map_rows = [(m, self._rows_of(idx)) for m, idx in group_maps(self.maps)]
        #: the largest controls, and the checks and bounds they set (one map per engine row)
        self.limits = ControlLimits.of([m for m in self.maps for _ in range(W)], config, self.dim)
        #: Observed velocities are clipped at twice the largest the controls can sustain.
        self.speed_bound, self.rate_bound = self.limits.velocity_bounds(self.design)
        self.boundary = self.make_boundary()
        if config.physics_dt is None:
            self.config = config = self._with_default_step(config)
        self.dt = config.physics_dt / self.time_unit_s
        params = [p for p in self._engine_params(config, self.dt) for _ in range(W)]
        contact = WalkerContact() if W > 1 else None
        with self._scene_errors():
            self.solid = ActiveSolid(
                self.design, params, self.boundary, walkers=W, walker_contact=contact
            )
        self._template = ActiveSolid(
            self.design, params[0], self.boundary, walkers=W, walker_contact=contact
        )
        if W > 1:
            self._template.initial_state(0)  # raises now if W walkers cannot be placed apart
        self.limits.check(self.solid, self.time_unit_s)  # the bound kernel checks nothing
        self.state = self.solid.initial_state(0, config.init)
        self.n_nudges = (self.dim + (self.dim == 2)) if config.nudges else 0
        self.n_actions = 1 + self.n_nudges
        self.gamma_levels = np.array(config.gamma_levels or (), dtype=np.float64)
        rate_bound = self.rate_bound if self.dim == 2 else self.speed_bound
        self.mode_observer = (
            observer_for(
                self.task, B * W, self.n_actions, config.control_dt, self.speed_bound, rate_bound
            )
            if config.observe_mode
            else None
        )
        self.outputs = outputs(B * W, self.dim)
        self._view_outputs()  # the scene's set-up reads them; _bind makes them again
        self.modes = np.full(self.walker_shape, Mode.STATIC, dtype=np.int8)
        self.rotation_rates = np.array([self._vortex_rate(m.tau_n) for m in self.maps])
        self.trail = np.full((*self.walker_shape, trail_length, self.dim), np.nan)
        self._met_intervals = np.zeros(self.walker_shape, dtype=np.int64)
        self._set_up()
        self._bounds = self.observation_bounds()
        self._obs_table = np.stack(self._bounds)
        self._obs = np.zeros((*self.walker_shape, self._bounds[0].size), dtype=np.float32)
        self._bind()

    @property
    def walker_shape(self) -> tuple[int, ...]:
        """The leading shape of a per-walker array: ``(B, W)``, or ``(B,)`` with no walker axis."""
        return (self.n_envs, self.n_walkers) if self.walker_axis else (self.n_envs,)

    def _rows_of(self, indices: NDArray[np.intp]) -> NDArray[np.intp]:
        """The engine rows of arenas ``indices``: ``b W + w`` for every walker, arena by arena."""
        W = self.n_walkers
        return (np.asarray(indices, dtype=np.intp)[:, None] * W + np.arange(W)).reshape(-1)

    def _row_mask(self, active: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """``(B W,)`` the rows of the ``active`` ``(B,)`` arenas."""
        return active if self.n_walkers == 1 else np.repeat(active, self.n_walkers)

    # -- scene hooks ---------------------------------------------------------------------------
    def _make_task(self, n_envs: int) -> ArenaTask:
        """The task of the config, spawned for ``n_envs`` arenas."""
        raise NotImplementedError

    def _scene_maps(self, n_envs: int) -> list[GammaMap]:
        """The Gamma map of each of the ``n_envs`` arenas."""
        raise NotImplementedError

    def make_boundary(self) -> Track | DiskArena:
        """The engine boundary of the scene, in model units."""
        raise NotImplementedError

    @property
    def position_scale(self) -> float:
        """What ``obs[0]`` (and in 2D ``obs[1]``) divides the position by (l0)."""
        raise NotImplementedError

    @property
    def near_wall_distance(self) -> float:
        """``|X|`` from which a resting 1D walker counts as TRAPPED (l0; ``inf`` in 2D)."""
        return math.inf

    def observation_bounds(self) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """``(low, high)`` of one walker's observation (the finish clips to them)."""
        raise NotImplementedError

    def _set_up(self) -> None:
        """The subclass's arrays and flags, before the bounds and the binding (none by default)."""

    def _interval_calls(self) -> tuple[IntervalFunctions, tuple[int, int] | None]:
        """The scene's compiled calls and their key for a cold start's helper (None: none).

        The key is the :func:`~.walker_interval.interval_functions` arguments the calls came
        from.
        """
        raise NotImplementedError

    def _scene_constants(self) -> dict[str, Any]:
        """The subclass's own fields of :attr:`CONSTANTS` (none by default)."""
        return {}

    def _interval(
        self, actions: NDArray[Any], active: NDArray[np.bool_], count_met: bool = False
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_] | None]:
        """One control interval of the ``active`` arenas (:data:`.decisions.Interval`).

        The subclass's step on :meth:`_run_interval`: ``(reward, terminated, met)``, ``met``
        (with ``count_met``) what did what the task commands in it, or None.
        """
        raise NotImplementedError

    def _not_finite(self, bad: int, actions: NDArray[np.float64]) -> ValueError:
        """The error of a non-finite entry at flat index ``bad`` of the ``(B W, A)`` actions."""
        raise NotImplementedError

    # -- set-up helpers ------------------------------------------------------------------------
    def _scene_errors(self) -> contextlib.AbstractContextManager[None]:
        """Engine errors about the scene's size re-raised naming :attr:`scene_size`."""
        if self.scene_size is None:
            return contextlib.nullcontext()
        return scene_argument(self.scene_size, getattr(self.config, self.scene_size), self.design)

    def _with_default_step(self, config: Any) -> Any:
        """``config`` with the scene's default step (:func:`default_physics_dt`).

        For a config that leaves ``physics_dt`` None (the walker envs'); the contact limit
        does not depend on the probe's step, any small one will do.
        """
        probe = ActiveSolid(self.design, self._engine_params(config, 1e-6), self.boundary)
        step = default_physics_dt(
            probe, self.time_unit_s, config.control_dt, config.gamma_max, self.limits.speed_at
        )
        return dataclasses.replace(config, physics_dt=step)

    def _engine_params(self, config: Any, dt: float) -> list[ActiveSolidParams]:
        """The engine's parameters of every arena's map at step ``dt`` (model time units)."""
        return [
            ActiveSolidParams(
                inertia=m.inertia, tau_n=m.tau_n, noise=0.0, dt=dt, scheme=config.scheme
            )
            for m in self.maps
        ]

    def _vortex_rate(self, tau_n: float) -> float:
        """The vortex rotation rate ``omega_v`` of the mode scores (1 on a track)."""
        return vortex_rotation_rate(self.design, tau_n) if self.dim == 2 else 1.0

    # -- binding -------------------------------------------------------------------------------
    def _constants(self) -> np.ndarray:
        """The compiled calls' constants (:attr:`CONSTANTS`)."""
        cfg = self.config
        return make_constants(
            self.CONSTANTS,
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
            **self._scene_constants(),
        )

    def _view_outputs(self) -> None:
        """``core.position``, ``core.gamma``...: one view per field of :attr:`outputs`."""
        for name in self.outputs.dtype.names:
            values = self.outputs[name]
            setattr(self, name, values.reshape(*self.walker_shape, *values.shape[1:]))

    def _bind(self) -> None:
        """The views, and the interval bound to this core's arrays (:mod:`.interval_binding`)."""
        self._view_outputs()
        self._consts = self._constants()
        calls, helper_key = self._interval_calls()
        self._bound = BoundInterval(
            self,
            calls,
            self._consts,
            self.task.kernel_params(self),
            self.task.state,
            self._obs,
            self._obs_table,
            n_walkers=self.n_walkers,
            helper_key=helper_key,
        )
        self._helper = self._bound.start_helper(self._early_helper)
        self._early_helper = None
        #: the three calls fused into one, where a subclass binds one (None: three calls)
        self._fused: Any = None
        #: the mode observer's per-row inputs: modes, Gamma, velocity
        self._observed_rows = (
            self.modes.reshape(-1),
            self.outputs["gamma"],
            self.outputs["velocity"],
        )

    def unbound_names(self) -> tuple[str, ...]:
        """What :meth:`_bind` makes: the bound interval, its helper, constants and views."""
        return (
            "_bound",
            "_helper",
            "_fused",
            "_consts",
            "_observed_rows",
            *self.outputs.dtype.names,
            *self.UNBOUND,
        )

    # -- episodes ------------------------------------------------------------------------------
    def _restart(self, indices: NDArray[np.intp], rngs: Sequence[np.random.Generator]) -> None:
        """New episodes in arenas ``indices``, each drawing from its generator.

        Per arena, in order: the engine's seed from its generator, the restart of its rows
        (placement and cilia, ``config.init``), the task's draws (:meth:`ArenaTask.reset`); then
        the outputs as at the start of an episode (zero, at the state's position), the modes,
        trails and the mode observer's rows.
        """
        W = self.n_walkers
        for b, rng in zip(indices, rngs, strict=True):
            seed = int(rng.integers(2**63 - 1))
            self._template.restart(self.state, slice(b * W, (b + 1) * W), seed, self.config.init)
            self.task.reset(int(b), rng, self)
        self.outputs.reshape(self.n_envs, W)[indices] = 0
        self.position[indices] = self.state.position.reshape(self.position.shape)[indices]
        self.modes[indices] = Mode.STATIC
        trails.restart(self.trail, indices, self.position[indices])
        if self.mode_observer is not None:
            self.mode_observer.reset(self._rows_of(indices))

    # -- one decision, one interval -----------------------------------------------------------
    def _decide(
        self, actions: NDArray[Any], active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """One decision: ``decision_steps`` intervals of the same ``actions``.

        :func:`~cilia_envs.envs.decisions.hold_decision` over :meth:`_interval`: an arena that
        ends (terminates, or its engine diverges) is held for the rest of the decision, whose
        reward is the mean (``decision_reward="sum"``: sum) of its live intervals' rewards;
        the decision's met intervals are kept. Returns ``(reward, terminated)``; one interval's
        are the core's own arrays, overwritten by the next call.
        """
        cfg = self.config
        if cfg.decision_steps == 1:
            reward, terminated, _ = self._interval(actions, active)
            return reward, terminated
        reward, terminated, self._met_intervals = hold_decision(
            lambda live: self._interval(actions, live, count_met=True),
            active,
            cfg.decision_steps,
            cfg.decision_reward,
        )
        return reward, terminated

    def _run_interval(self, actions: NDArray[Any], active: NDArray[np.bool_]) -> int:
        """Prepare, engine, finish for the ``active`` ``(B,)`` arenas; ``(B W, A)`` actions.

        A non-finite action raises :meth:`_not_finite` before anything is written. Returns
        how many arenas' tasks the finish found due (0 from a fused call).
        """
        bound = self._bound
        if self._fused is not None:
            bad = self._fused(actions, active)
            if bad >= 0:
                raise self._not_finite(bad, actions)
            return 0
        bad = bound.prepare(actions, active)
        if bad >= 0:
            raise self._not_finite(bad, actions)
        if not bound.vibration_table:
            self._python_controls(active)
        bound.run_engine()
        return bound.finish(active)

    def _python_controls(self, active: NDArray[np.bool_]) -> None:
        """Drive and noise from maps that are not a VibrationMap, checked like the engine's."""
        bound, gamma = self._bound, self.outputs["gamma"]
        for gamma_map, rows in self._map_rows:
            drive, noise = self.limits.checked_map_controls(gamma_map, gamma[rows], self.solid)
            bound.kernel_drive[rows, 0] = drive
            bound.kernel_noise[rows] = noise
        live = self._row_mask(active)  # a held row keeps its outputs
        self.outputs["drive"][live] = bound.kernel_drive[live, 0]

    def _observe_mode(self, actions: NDArray[Any], active: NDArray[np.bool_]) -> None:
        """Add the interval of the ``active`` arenas to the mode observer (a row per walker)."""
        if self.mode_observer is None:
            return
        modes, gamma, velocity = self._observed_rows
        self.mode_observer.record(
            modes, gamma, self.config.gamma_max, actions, velocity, self._row_mask(active)
        )
