"""The swarm's batched core: B vibrated disk arenas of W colliding ciliary walkers (Fig 6).

:class:`SwarmCore` holds B arenas of W walkers as the batch of one
:class:`~cilia_envs.physics.active_solid.ActiveSolid` (walker ``w`` of arena ``b`` in row
``b W + w``) and runs each control interval through the walker envs' pipeline at W walkers
per arena: the one prepare, the engine kernel and the one finish
(:class:`~cilia_envs.envs.interval_binding.BoundInterval`, the swarm's copies of the
templates), fused into one compiled call where it can (:mod:`cilia_envs.envs.swarm_interval`).
Its frozen, validated configuration is :class:`~cilia_envs.envs.swarm_config.SwarmConfig`;
what is observed and drawn of it, its base class
:class:`~cilia_envs.envs.swarm_observation.SwarmObservation`. The PettingZoo env over
one arena is :class:`cilia_envs.envs.swarm_env.SwarmParallelEnv` (``swarm_v0``); the
one-plate Gymnasium env is :mod:`cilia_envs.envs.plate` (``CiliaSwarm-v0``).

It reuses the single-walker envs' pieces: the Gamma map (the 10x10 walker's
``VibrationMap.isotropic(spacing_cm=0.3)`` by default), the step-by-step mode classifier
(:func:`~cilia_envs.analysis.modes.next_mode`), the unit forces and the drawing
(:func:`~cilia_envs.rendering.draw_swarm`). The env docstring (:class:`SwarmParallelEnv`)
documents the spaces, rewards and physics.
"""

from __future__ import annotations

import functools
import math
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import MODE_ENTER, MODE_LEAVE, MODE_SCALE_FLOOR, Mode
from cilia_envs.envs import trails
from cilia_envs.envs.arena import disk_arena
from cilia_envs.envs.arguments import scene_argument
from cilia_envs.envs.decisions import actions_of_levels, hold_decision
from cilia_envs.envs.interval_binding import BoundInterval
from cilia_envs.envs.interval_controls import prepare_function
from cilia_envs.envs.mode_observation import observer_for
from cilia_envs.envs.rebinding import Rebinding
from cilia_envs.envs.stability import ControlLimits
from cilia_envs.envs.swarm_config import SwarmConfig
from cilia_envs.envs.swarm_interval import CONSTANTS, FusedInputs, in_target_rows, swarm_interval
from cilia_envs.envs.swarm_observation import SwarmObservation
from cilia_envs.envs.swarm_task import ARENA_STATE, SWARM_TASKS, TARGET_MODES
from cilia_envs.envs.walker_interval import (
    IntervalFunctions,
    make_constants,
    outputs,
    swarm_finish_function,
)
from cilia_envs.physics.active_solid import (
    PARALLEL_MIN_SYSTEMS,
    ActiveSolid,
    ActiveSolidParams,
    vortex_rotation_rate,
)
from cilia_envs.physics.boundaries import WalkerContact
from cilia_envs.physics.designs import get_design
from cilia_envs.physics.vibration import VibrationMap, default_map


class SwarmCore(Rebinding, SwarmObservation):
    """B arenas of W walkers advanced together; arrays in, arrays out.

    Attributes (``(B, W, ...)`` arrays unless noted, updated by :meth:`step`):
        outputs: ``(B W,)`` records of the last interval, one per walker (row ``b W + w``), the
            walker envs' (:func:`~cilia_envs.envs.walker_interval.outputs_dtype`); the
            arrays below named after a field are views of it.
        position: centre positions (``l0``); velocity: mean ``V_x, V_y, omega`` over the last
        interval (``V_ref``, rad per ``t0``); gamma, drive; modes (:class:`Mode` int8);
        contact (wall or walker force during the interval, the records' ``wall_contact``);
        diverged ``(B,)``; steps ``(B,)`` control intervals; decisions ``(B,)`` calls of
        :meth:`step` (env steps) since the reset; target ``(B,)`` commanded mode index into
        :data:`TARGET_MODES` ("mode" task); target_fraction ``(B,)`` the last interval's
        fraction of walkers credited in the commanded mode (both views of
        :attr:`task_state`, the ``(B,)`` :data:`~cilia_envs.envs.swarm_task.ARENA_STATE`
        records); reward ``(B, W)`` of the last interval.
        mode_observer: the :class:`~cilia_envs.envs.mode_observation.ModeObserver` of the
        ``B W`` walkers (row ``b W + w``) with ``observe_mode`` and ``task="mode"``, else None.

    The arrays are updated in place (the compiled interval and the bound engine kernel hold
    them), so code that keeps one across steps must copy it.
    """

    #: What a saved state holds (:mod:`~cilia_envs.envs.state`): the engine state and the
    #: mode observer (by their own ``STATE_FIELDS``), the last interval's output records (the
    #: views ``position``, ``gamma``... read them), the modes, the decision count, the task's
    #: per-arena state (the views ``target``, ``target_fraction`` read it),
    #: trail and the last decision's met intervals. Not the constants and tables, nor the
    #: buffers each interval writes before it reads them (the engine's controls, records, the
    #: pose at its start) or the observation :meth:`observe` recomputes.
    STATE_FIELDS: ClassVar[tuple[str, ...]] = (
        "state",
        "mode_observer",
        "outputs",
        "modes",
        "decisions",
        "task_state",
        "trail",
        "_met_intervals",
    )
    #: The ``(B, W, ...)`` views of :attr:`outputs` (``(B,)`` for the arena's own), by field.
    VIEWS: ClassVar[dict[str, str]] = {
        "position": "position",
        "velocity": "velocity",
        "gamma": "gamma",
        "drive": "drive",
        "contact": "wall_contact",
        "reward": "reward",
    }
    #: The arena's dimension (the swarm's scenes are 2D).
    dim: ClassVar[int] = 2
    #: What :meth:`_bind` makes: the bound engine kernel, the interval's calls and the views.
    UNBOUND: ClassVar[tuple[str, ...]] = (
        "_bound",
        "_fused",
        *VIEWS,
        "diverged",
        "steps",
        "target",
        "target_fraction",
    )

    def __init__(self, config: SwarmConfig, n_arenas: int = 1) -> None:
        self.config = cfg = config
        self.n_arenas = B = int(n_arenas)
        self.n_walkers = W = cfg.n_walkers
        self.design = get_design(cfg.design)
        self.vibration = cfg.vibration if cfg.vibration is not None else default_map(self.design)
        vib = self.vibration
        self.dt = cfg.physics_dt / vib.time_unit_s
        self.boundary = disk_arena(cfg.arena_radius_cm, vib.length_unit_cm, self.design)
        params = ActiveSolidParams(
            inertia=vib.inertia, tau_n=vib.tau_n, noise=0.0, dt=self.dt, scheme=cfg.scheme
        )
        with scene_argument("arena_radius_cm", cfg.arena_radius_cm, self.design):
            self.solid = ActiveSolid(
                self.design,
                params,
                self.boundary,
                n_systems=B,
                walkers=W,
                walker_contact=WalkerContact(),
            )
        self._template = ActiveSolid(
            self.design, params, self.boundary, walkers=W, walker_contact=WalkerContact()
        )
        self._template.initial_state(0)  # raises now if W walkers cannot be placed apart
        #: the largest controls, and the checks and bounds they set (the walker cores' rule)
        self.limits = ControlLimits.of((vib,), cfg, self.dim)
        self.limits.check(self.solid, vib.time_unit_s)  # the bound kernel checks nothing
        #: observed velocities are clipped at twice the largest the controls can sustain
        self.speed_bound, self.rate_bound = self.limits.velocity_bounds(self.design)
        self.omega_v = vortex_rotation_rate(self.design, vib.tau_n)
        self.n_actions = 4 if cfg.nudges else 1
        #: the task's description (:mod:`~cilia_envs.envs.swarm_task`)
        self.task = SWARM_TASKS[cfg.task]()
        self.n_task_obs = self.task.n_obs
        self.n_levels = len(cfg.gamma_levels or ())
        self._levels = np.array(cfg.gamma_levels or (), dtype=np.float64)
        self.mode_observer = (
            observer_for(
                self.task, B * W, self.n_actions, cfg.control_dt, self.speed_bound, self.rate_bound
            )
            if cfg.observe_mode
            else None
        )
        #: entries of the mode block: the observer's, then the arena's credited fraction
        self.n_mode_obs = self.mode_observer.n_obs + 1 if self.mode_observer is not None else 0
        self._mode_start = 8 + 4 * cfg.neighbors
        self._obs_bounds = self.obs_bounds()
        self.state = self.solid.initial_state(0, cfg.init)
        self.outputs = outputs(B * W, 2)
        self.modes = np.full((B, W), Mode.STATIC, dtype=np.int8)
        self.decisions = np.zeros(B, dtype=np.int64)
        #: per arena: the commanded mode and the credited fraction (``ARENA_STATE``)
        self.task_state = np.zeros(B, dtype=ARENA_STATE)
        self.trail = np.full((B, W, cfg.trail_length, 2), np.nan)
        self._met_intervals = np.zeros((B, W), dtype=np.int64)
        self._every_arena = np.ones(B, dtype=bool)
        self._set_up_compiled()

    def _set_up_compiled(self) -> None:
        """Arrays and constants of the interval (:mod:`~cilia_envs.envs.swarm_interval`).

        Every array is the core's own and is updated in place, so a saved state restores into
        the arrays the bound kernel holds (:mod:`~cilia_envs.envs.state`).
        """
        cfg, B, W = self.config, self.n_arenas, self.n_walkers
        self._use_table = type(self.vibration) is VibrationMap
        self._consts = make_constants(
            CONSTANTS,
            gamma_max=cfg.gamma_max,
            force_max=cfg.force_max,
            torque_scale=cfg.torque_max * self.design.inertia,
            gamma_cost=cfg.gamma_cost,
            nudge_cost=cfg.nudge_cost,
            n_nudges=self.n_actions - 1,
            n_walkers=W,
            shared_plate=cfg.shared_plate,
            use_table=self._use_table,
            span=cfg.n_substeps * self.dt,
            control_dt=cfg.control_dt,
            score_floor=MODE_SCALE_FLOOR,
            enter=MODE_ENTER,
            leave=MODE_LEAVE,
            position_scale=self.boundary.radius,
            near_wall=math.inf,
            dim=self.dim,
            n_mode_obs=self.n_mode_obs,
            n_task_obs=self.n_task_obs,
            neighbors=cfg.neighbors,
        )
        self._obs = np.zeros((B, W, self._obs_bounds[0].size), dtype=np.float32)
        self._obs_table = np.stack(self._obs_bounds)
        self._bind()

    def _view_outputs(self) -> None:
        """The ``(B, W, ...)`` views of :attr:`outputs` (:attr:`VIEWS`), ``(B,)`` for the arena's.

        ``diverged`` and ``steps`` are every arena's first row (the finish writes the arena's
        value on each of its rows); ``target`` and ``target_fraction`` the fields of
        :attr:`task_state`.
        """
        B, W = self.n_arenas, self.n_walkers
        for name, field in self.VIEWS.items():
            values = self.outputs[field]
            setattr(self, name, values.reshape(B, W, *values.shape[1:]))
        self.diverged = self.outputs["diverged"].reshape(B, W)[:, 0]
        self.steps = self.outputs["steps"].reshape(B, W)[:, 0]
        self.target = self.task_state["target"]
        self.target_fraction = self.task_state["fraction"]

    def _bind(self) -> None:
        """The views, and the interval bound to the core's arrays (:mod:`.interval_binding`).

        The walker envs' :class:`~cilia_envs.envs.interval_binding.BoundInterval` with the
        swarm's copies of the prepare and the finish, W walkers per arena; with a
        :class:`~cilia_envs.physics.vibration.VibrationMap` and a serial kernel the three
        calls also run as one (:attr:`_fused`, :func:`~.swarm_interval.swarm_interval`).
        """
        self._view_outputs()
        calls = IntervalFunctions(prepare_function(2, swarm=True), swarm_finish_function(), None)
        self._bound = bound = BoundInterval(
            self,
            calls,
            self._consts,
            self.task.kernel_params(),
            self.task_state,
            self._obs,
            self._obs_table,
            n_walkers=self.n_walkers,
        )
        self._fused = None
        if self._use_table and self.n_arenas < PARALLEL_MIN_SYSTEMS:
            fused = swarm_interval(self.solid.params.scheme, self.solid.unit_mix)
            own = [getattr(bound.finish_args, name) for name in FusedInputs._fields]
            self._fused = functools.partial(fused, *own, *bound.kernel_args)

    @property
    def n_envs(self) -> int:
        """Sub-envs of the core: its arenas (:attr:`n_arenas`)."""
        return self.n_arenas

    @property
    def maps(self) -> list[VibrationMap]:
        """The Gamma map of each arena (one map for all: :attr:`vibration`)."""
        return [self.vibration] * self.n_arenas

    @property
    def rotation_rates(self) -> NDArray[np.float64]:
        """``(B,)`` each arena's vortex rotation rate ``omega_v`` (the mode scores' scale)."""
        return np.full(self.n_arenas, self.omega_v)

    # -- episodes ------------------------------------------------------------------------------
    def reset_arenas(
        self, indices: NDArray[np.intp], rngs: list[np.random.Generator], target: str | None
    ) -> None:
        """New episodes in ``indices``, each drawing from its generator (placement, noise, task).

        ``target`` fixes the commanded mode (a :data:`TARGET_MODES` name); None draws it.
        """
        W = self.n_walkers
        indices = np.asarray(indices, dtype=np.intp)
        for b, rng in zip(indices, rngs, strict=True):
            seed = int(rng.integers(2**63 - 1))
            self._template.restart(self.state, slice(b * W, (b + 1) * W), seed, self.config.init)
            drawn, _ = self.task.schedule.first(rng)
            self.target[b] = TARGET_MODES.index(target) if target is not None else drawn
        pose = self.state.y.reshape(self.n_arenas, W, -1)
        self.outputs.reshape(self.n_arenas, W)[indices] = 0
        self.position[indices] = pose[indices, :, :2]
        self.decisions[indices] = 0
        self.target_fraction[indices] = 0.0
        self._met_intervals[indices] = 0
        self.modes[indices] = Mode.STATIC
        trails.restart(self.trail, indices, self.position[indices])
        if self.mode_observer is not None:
            self.mode_observer.reset((indices[:, None] * W + np.arange(W)).reshape(-1))

    def step(
        self, actions: NDArray[np.float64], active: NDArray[np.bool_] | None = None
    ) -> NDArray[np.float64]:
        """Advance every arena (or the ``active`` ones) by one decision; the ``(B, W)`` rewards.

        A decision is ``decision_steps`` control intervals with the same ``actions`` (one
        interval by default, and always for CiliaSwarm-v0's plate core). ``actions``:
        ``(B, W, A)``, clipped to [-1, 1] here; a non-finite entry is a ``ValueError`` and
        nothing is advanced. The controls (see the env docstring):
        ``Gamma_i = gamma_max (a_i0 + 1) / 2`` (its mean over the arena with
        ``shared_plate``), the map's drive and noise at Gamma, ``F = force_max (a_i1, a_i2)``,
        ``T = torque_max I a_i3``. One compiled call per interval for a serial batch with a
        :class:`~cilia_envs.physics.vibration.VibrationMap`; else the same three steps
        (prepare, kernel, finish of :attr:`_bound`), with the map applied in Python where it
        is not a ``VibrationMap`` (:mod:`cilia_envs.envs.swarm_interval`). An arena not
        ``active`` (``(B,)`` bool; None: every arena) is held: nothing of it changes and its
        rewards are 0 (CiliaSwarm-v0's next-step autoreset holds the arenas it has just reset).

        Returns:
            The interval's rewards (the core's :attr:`reward`), or with ``decision_steps =
            k > 1`` their mean (``decision_reward="sum"``: sum) over the decision's
            intervals, summed in interval order. An arena whose engine diverges ends its
            decision there: later intervals neither add to its reward nor count. The array
            is the core's, overwritten by the next step.
        """
        actions = np.ascontiguousarray(actions, dtype=np.float64)
        if actions.shape != (self.n_arenas, self.n_walkers, self.n_actions):
            raise ValueError(
                f"actions must have shape {(self.n_arenas, self.n_walkers, self.n_actions)}, "
                f"got {actions.shape}"
            )
        live = self._every_arena if active is None else np.asarray(active, dtype=bool)
        k = self.config.decision_steps
        reward = self._interval(actions, live) if k == 1 else self._decision(actions, live, k)
        self.decisions[live] += 1
        return reward

    def _decision(
        self, actions: NDArray[np.float64], active: NDArray[np.bool_], k: int
    ) -> NDArray[np.float64]:
        """``k`` intervals with the same actions; the decision's ``(B, W)`` rewards.

        :func:`~cilia_envs.envs.decisions.hold_decision`; also counts, per walker, the
        decision's intervals credited in the commanded mode (:attr:`met_intervals`). An arena
        whose engine diverges ends its decision.
        """
        total, _, self._met_intervals = hold_decision(
            lambda live: (
                self._interval(actions, live),
                self._bound.terminated.copy(),  # the finish's: diverged, where it stepped
                self.in_target(),
            ),
            active,
            k,
            self.config.decision_reward,
        )
        return total

    @property
    def met_intervals(self) -> NDArray[np.int64]:
        """``(B, W)`` intervals of the last decision each walker was credited in (a copy).

        Credited in the commanded mode, :meth:`in_target`; counted with ``decision_steps >
        1`` (the env's ``info["met_intervals"]``).
        """
        return self._met_intervals.copy()

    def _interval(
        self, actions: NDArray[np.float64], active: NDArray[np.bool_]
    ) -> NDArray[np.float64]:
        """One control interval of the ``active`` arenas (checked ``(B, W, A)`` actions)."""
        by_row = actions.reshape(-1, self.n_actions)  # the prepare's (B W, A) rows
        if self._fused is not None:
            self._raise_if_not_finite(self._fused(by_row, active), actions)
            self._observe_mode(actions, active)
            return self.reward
        interval = self._bound
        self._raise_if_not_finite(interval.prepare(by_row, active), actions)
        if not self._use_table:
            drive, noise = self.limits.checked_map_controls(self.vibration, self.gamma, self.solid)
            rows = np.repeat(active, self.n_walkers)  # a held arena keeps its drive
            interval.kernel_drive[rows, 0] = drive.reshape(-1)[rows]
            interval.kernel_noise[rows] = noise.reshape(-1)[rows]
            self.outputs["drive"][rows] = interval.kernel_drive[rows, 0]
        interval.run_engine()
        interval.finish(active)
        self._observe_mode(actions, active)
        return self.reward

    def _observe_mode(self, actions: NDArray[np.float64], active: NDArray[np.bool_]) -> None:
        """Add the interval of the ``active`` arenas to the mode observer (a row per walker)."""
        observer = self.mode_observer
        if observer is None:
            return
        rows = self.n_arenas * self.n_walkers
        observer.record(
            self.modes.reshape(rows),
            self.gamma.reshape(rows),
            self.config.gamma_max,
            actions.reshape(rows, -1),
            self.velocity.reshape(rows, 3),
            np.repeat(active, self.n_walkers),
        )

    def actions_of_levels(self, indices: NDArray[np.int64]) -> NDArray[np.float64]:
        """``(n, 1)`` Box actions ``2 g_i / gamma_max - 1`` of ``gamma_levels`` indices ``(n,)``.

        The continuous action each level stands for (:mod:`~cilia_envs.envs.decisions`), so a
        level run is the Box run with these actions, bit for bit.
        """
        return actions_of_levels(indices, self._levels, self.config.gamma_max)

    def _raise_if_not_finite(self, bad: int, actions: NDArray[np.float64]) -> None:
        if bad >= 0:
            b, w = divmod(bad // self.n_actions, self.n_walkers)
            raise ValueError(
                f"action of walker_{w} (arena {b}) must be finite, got {actions[b, w].tolist()}"
            )

    def in_target(self) -> NDArray[np.bool_]:
        """``(B, W)`` walkers credited in their arena's commanded mode (rotation: either sense).

        The reward's rule: the classified mode counts only over an interval its plate drove
        (``drive > 0``, :func:`~cilia_envs.envs.task_rules.credited_mode`); its mean over an arena
        is :attr:`target_fraction`.
        """
        out = np.empty(self.modes.shape, dtype=bool)
        in_target_rows(self.modes, self.drive, self.target, out)
        return out
