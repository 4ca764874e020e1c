"""The swarm's batched core: B vibrated disk arenas of W colliding ciliary walkers (Fig 6).

:class:`SwarmCore` holds B arenas of W walkers as the batch of one
:class:`~cilia_envs.physics.active_solid.ActiveSolid` (walker ``w`` of arena ``b`` in row
``b W + w``) and runs each control interval as one compiled call
(:mod:`cilia_envs.envs.swarm_interval`: controls, engine, outputs, modes, rewards) on its
arrays. :class:`SwarmConfig` is its frozen, validated configuration. The PettingZoo env over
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
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import MODE_ENTER, MODE_LEAVE, MODE_SCALE_FLOOR, Mode
from cilia_envs.envs import trails
from cilia_envs.envs.arguments import scene_argument
from cilia_envs.envs.decisions import (
    actions_of_levels,
    check_decision,
    check_gamma_levels,
    hold_decision,
)
from cilia_envs.envs.mode_observation import ModeObserver
from cilia_envs.envs.stability import check_contact_stability, checked_map_controls
from cilia_envs.envs.swarm_interval import (
    CONSTANTS,
    finish_swarm,
    in_target_rows,
    observe_swarm,
    prepare_swarm,
    swarm_interval,
)
from cilia_envs.envs.tasks import motion_of
from cilia_envs.envs.walker_interval import make_constants
from cilia_envs.physics.active_solid import (
    INITIAL_CONDITIONS,
    PARALLEL_MIN_SYSTEMS,
    ActiveSolid,
    ActiveSolidParams,
    unit_forces,
    vortex_rotation_rate,
)
from cilia_envs.physics.boundaries import DiskArena, WalkerContact, si_pinned_count
from cilia_envs.physics.designs import Design, get_design
from cilia_envs.physics.schemes import scheme_code
from cilia_envs.physics.vibration import GammaMap, VibrationMap, check_gamma_map, default_map
from cilia_envs.rendering import BODY_MARGIN, draw_swarm, swarm_label

#: Tasks: "none" (passive, zero reward) and "mode" (cooperative, see the env docstring).
TASKS = ("none", "mode")
#: Commanded modes of the "mode" task, in the order of the observation's one-hot.
TARGET_MODES = ("translation", "rotation")
#: Classes of the observed mode (``observe_mode``): class 0 is any mode the task never
#: commands (static, erratic), then :data:`TARGET_MODES` (rotation in either sense).
MODE_CLASSES = ("other", *TARGET_MODES)
#: The keys of ``reset(options=...)`` that swarm_v0 reads.
RESET_OPTIONS = ("target_mode",)


def mode_class_of(modes: NDArray[np.integer]) -> NDArray[np.int64]:
    """Index in :data:`MODE_CLASSES` of each classified :class:`Mode`, elementwise.

    1 translation, 2 rotation (either sense), 0 any other mode
    (:func:`~cilia_envs.envs.tasks.motion_of` + 1).
    """
    return motion_of(modes) + 1


@dataclass(frozen=True)
class SwarmConfig:
    """Arguments of swarm_v0 (each env kwarg is one field; see :class:`SwarmParallelEnv`).

    Attributes:
        n_walkers: walkers W in the arena (>= 1).
        design: named design or :class:`~cilia_envs.physics.designs.Design` (paper:
            ``"square10"``).
        arena_radius_cm: radius of the arena's wall (cm; paper 18, a 36 cm disk).
        gamma_max: Gamma at action 1 (> 0).
        shared_plate: one plate for all: every walker gets the mean of the agents' Gamma.
        nudges: add body force (x, y) and torque components to each agent's action.
        force_max: largest nudge force per component (``gamma V_ref``, > 0).
        torque_max: largest nudge torque over the moment of inertia (rad per ``t0``, > 0).
        k_neighbors: nearest walkers in each observation (>= 0; at most W - 1 are used).
        control_dt: control interval (s, > 0).
        physics_dt: engine step (s, > 0); ``control_dt / physics_dt`` must be an integer.
            Default 5 ms (``dt = 0.018 t0``), the single-walker envs' step; checked at
            construction against the walker-collision bound of ``scheme``.
        scheme: the engine's scheme (:data:`~cilia_envs.physics.schemes.SCHEMES`); default
            ``"symplectic"`` (symplectic Euler: the pose moves with the updated velocity),
            whose contact bound is ``2 sqrt(M / k)`` instead of Euler's ``1 / k``. Euler at
            5 ms diverges when walkers meet corner to corner at Gamma >= 4; ``"euler"`` with
            ``physics_dt=0.001`` is the env before version 0.2.
        task: ``"mode"`` (cooperative) or ``"none"`` (passive).
        gamma_cost: reward cost per interval of ``Gamma_i / gamma_max`` (>= 0).
        nudge_cost: reward cost per interval of the mean squared nudge action (>= 0).
        init: initial cilia, ``"random"`` (paper), ``"aligned"`` or ``"vortex"``.
        max_cycles: truncation after this many env steps (>= 1): decisions, each
            ``decision_steps`` control intervals.
        trail_length: past centre positions drawn per walker (>= 0).
        vibration: the Gamma map (a :class:`~cilia_envs.physics.vibration.GammaMap`); None:
            the design's preset (``VibrationMap.isotropic(spacing_cm=0.3)`` for square10).
        observe_mode: add, per agent, what the "mode" task's reward reads (the walker's
            classified mode class and its clock, its last action, 1 s and 5 s averages of
            its speed and rotation: :mod:`~cilia_envs.envs.mode_observation`; then the
            arena's fraction credited in the commanded mode), a block after the neighbours
            and before the task's one-hot (which stays last); ``task="mode"`` only. False
            gives the observation of 0.2 (the policies trained then).
        gamma_levels: None (the Box action) or the Gamma values of a per-agent
            ``Discrete(k)`` action (:mod:`~cilia_envs.envs.decisions`; each in
            ``[0, gamma_max]``, distinct, at least two, not with nudges).
        decision_steps: control intervals one env step holds every agent's action for (>= 1).
        decision_reward: a decision's reward, the ``"mean"`` (default) or ``"sum"`` of its
            intervals' rewards.
    """

    n_walkers: int = 4
    design: str | Design = "square10"
    arena_radius_cm: float = 18.0
    gamma_max: float = 6.0
    shared_plate: bool = False
    nudges: bool = False
    force_max: float = 0.5
    torque_max: float = 1.0
    k_neighbors: int = 3
    control_dt: float = 0.1
    physics_dt: float = 0.005
    scheme: str = "symplectic"
    task: str = "mode"
    gamma_cost: float = 0.01
    nudge_cost: float = 0.05
    init: str = "random"
    max_cycles: int = 1000
    trail_length: int = 50
    vibration: GammaMap | None = None
    observe_mode: bool = True
    gamma_levels: Sequence[float] | None = None
    decision_steps: int = 1
    decision_reward: str = "mean"

    def __post_init__(self) -> None:
        get_design(self.design)
        for name in ("n_walkers", "k_neighbors", "max_cycles", "trail_length"):
            value = getattr(self, name)
            least = 1 if name in ("n_walkers", "max_cycles") else 0
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < least:
                raise ValueError(f"{name} must be an integer >= {least}, got {value!r}")
        for name in (
            "arena_radius_cm",
            "gamma_max",
            "force_max",
            "torque_max",
            "control_dt",
            "physics_dt",
            "gamma_cost",
            "nudge_cost",
        ):
            value = getattr(self, name)
            zero_ok = name.endswith("_cost")
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not ok or not math.isfinite(value) or value < 0 or (value == 0 and not zero_ok):
                raise ValueError(
                    f"{name} must be a finite number {'>=' if zero_ok else '>'} 0, got {value!r}"
                )
        for name in ("shared_plate", "nudges", "observe_mode"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be a bool, got {getattr(self, name)!r}")
        levels = check_gamma_levels(self.gamma_levels, self.gamma_max, self.nudges)
        object.__setattr__(self, "gamma_levels", levels)  # a tuple, however given
        check_decision(self.decision_steps, self.decision_reward)
        if self.task not in TASKS:
            raise ValueError(f"task must be one of {TASKS}, got {self.task!r}")
        scheme_code(self.scheme)
        if self.init not in INITIAL_CONDITIONS:
            raise ValueError(f"init must be one of {INITIAL_CONDITIONS}, got {self.init!r}")
        ratio = self.control_dt / self.physics_dt
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise ValueError(f"control_dt / physics_dt must be a positive integer, got {ratio}")
        if self.vibration is not None:
            check_gamma_map(self.vibration)

    @property
    def n_substeps(self) -> int:
        """Engine steps per control interval."""
        return round(self.control_dt / self.physics_dt)

    @property
    def neighbors(self) -> int:
        """Neighbours actually observed: ``min(k_neighbors, n_walkers - 1)``."""
        return min(self.k_neighbors, self.n_walkers - 1)


class SwarmCore:
    """B arenas of W walkers advanced together; arrays in, arrays out.

    Attributes (``(B, W, ...)`` arrays unless noted, updated by :meth:`step`):
        position: centre positions (``l0``); velocity: mean ``V_x, V_y, omega`` over the last
        interval (``V_ref``, rad per ``t0``); gamma, drive; modes (:class:`Mode` int8);
        contact (wall or walker force during the interval); diverged ``(B,)``; steps ``(B,)``
        control intervals; decisions ``(B,)`` calls of :meth:`step` (env steps) since the
        reset; target ``(B,)`` commanded mode index into :data:`TARGET_MODES` ("mode" task);
        target_fraction ``(B,)`` the last interval's fraction of walkers credited in the
        commanded mode; reward ``(B, W)`` of the last interval.
        mode_observer: the :class:`~cilia_envs.envs.mode_observation.ModeObserver` of the
        ``B W`` walkers (row ``b W + w``) with ``observe_mode`` and ``task="mode"``, else None.

    The arrays are updated in place (the compiled interval and the bound engine kernel hold
    them), so code that keeps one across steps must copy it.
    """

    #: What a saved state holds (:mod:`~cilia_envs.envs.state`): the engine state and the
    #: mode observer (by their own ``STATE_FIELDS``), the last interval's outputs, the
    #: decision count, the target, trail, the engine drive (:attr:`drive`, read after the
    #: interval) and the last decision's met intervals. Not the constants and tables, nor the
    #: buffers each interval writes before it reads them (noise, nudges, records, the pose at
    #: its start, costs) or the observation :meth:`observe` recomputes.
    STATE_FIELDS: ClassVar[tuple[str, ...]] = (
        "state",
        "mode_observer",
        "position",
        "velocity",
        "gamma",
        "modes",
        "contact",
        "diverged",
        "steps",
        "decisions",
        "target",
        "target_fraction",
        "trail",
        "reward",
        "_drive",
        "_met_intervals",
    )

    def __init__(self, config: SwarmConfig, n_arenas: int = 1) -> None:
        self.config = cfg = config
        self.n_arenas = B = int(n_arenas)
        self.n_walkers = W = cfg.n_walkers
        self.design = get_design(cfg.design)
        self.vibration = cfg.vibration if cfg.vibration is not None else default_map(self.design)
        vib = self.vibration
        self.dt = cfg.physics_dt / vib.time_unit_s
        sigma = DiskArena().sigma
        #: ring radius: the body's edge, BODY_MARGIN beyond its units, meets the wall
        ring = cfg.arena_radius_cm / vib.length_unit_cm + sigma - BODY_MARGIN
        self.boundary = DiskArena(ring, n_pinned=si_pinned_count(ring))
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
        nudge = cfg.force_max * math.sqrt(2) if cfg.nudges else 0.0
        self._max_drive, self._max_force = float(np.max(vib.controls(cfg.gamma_max)[0])), nudge
        self.solid.check_stability(self._max_drive + nudge)  # the bound kernel checks nothing
        check_contact_stability(
            self.solid,
            vib.time_unit_s,
            cfg.gamma_max,
            lambda g: [float(np.max(vib.controls(g)[0])) + nudge],
        )
        torque = cfg.torque_max if cfg.nudges else 0.0
        #: observed velocities are clipped at twice the largest the controls can sustain
        self.speed_bound = 2.0 * (self._max_drive + nudge)
        self.rate_bound = 2.0 * (self._max_drive * self.design.max_rotation_rate + torque)
        self.omega_v = vortex_rotation_rate(self.design, vib.tau_n)
        self.n_actions = 4 if cfg.nudges else 1
        self.n_task_obs = len(TARGET_MODES) if cfg.task == "mode" else 0
        self.n_levels = len(cfg.gamma_levels or ())
        self._levels = np.array(cfg.gamma_levels or (), dtype=np.float64)
        self.mode_observer = (
            ModeObserver(
                B * W,
                len(MODE_CLASSES),
                self.n_actions,
                cfg.control_dt,
                self.speed_bound,
                self.rate_bound,
                class_table=mode_class_of(np.arange(len(Mode))),
            )
            if cfg.observe_mode and cfg.task == "mode"
            else None
        )
        #: entries of the mode block: the observer's, then the arena's credited fraction
        self.n_mode_obs = self.mode_observer.n_obs + 1 if self.mode_observer is not None else 0
        self._mode_start = 8 + 4 * cfg.neighbors
        self._obs_bounds = self.obs_bounds()
        self.state = self.solid.initial_state(0, cfg.init)
        self.position = np.zeros((B, W, 2))
        self.velocity = np.zeros((B, W, 3))
        self.gamma = np.zeros((B, W))
        self.modes = np.full((B, W), Mode.STATIC, dtype=np.int8)
        self.contact = np.zeros((B, W), dtype=bool)
        self.diverged = np.zeros(B, dtype=bool)
        self.steps = np.zeros(B, dtype=np.int64)
        self.decisions = np.zeros(B, dtype=np.int64)
        self.target = np.zeros(B, dtype=np.int64)
        self.target_fraction = np.zeros(B)
        self.trail = np.full((B, W, cfg.trail_length, 2), np.nan)
        self.reward = np.zeros((B, W))
        self._met_intervals = np.zeros((B, W), dtype=np.int64)
        self._every_arena = np.ones(B, dtype=bool)
        self._set_up_compiled()

    def _set_up_compiled(self) -> None:
        """Arrays and constants of the interval (:mod:`~cilia_envs.envs.swarm_interval`).

        Every array is the core's own and is updated in place, so a saved state restores into
        the arrays the bound kernel holds (:mod:`~cilia_envs.envs.state`).
        """
        cfg, B, W = self.config, self.n_arenas, self.n_walkers
        rows = B * W
        self._use_table = type(self.vibration) is VibrationMap
        self._map_params = self.vibration.kernel_params() if self._use_table else np.zeros(6)
        self._consts = make_constants(
            CONSTANTS,
            gamma_max=cfg.gamma_max,
            force_max=cfg.force_max,
            torque_scale=cfg.torque_max * self.design.inertia,
            gamma_cost=cfg.gamma_cost,
            nudge_cost=cfg.nudge_cost,
            n_nudges=self.n_actions - 1,
            shared_plate=cfg.shared_plate,
            use_table=self._use_table,
            span=cfg.n_substeps * self.dt,
            rotation_rate=float(self.omega_v),
            score_floor=MODE_SCALE_FLOOR,
            enter=MODE_ENTER,
            leave=MODE_LEAVE,
            radius=self.boundary.radius,
            rewarded=cfg.task == "mode",
            n_mode_obs=self.n_mode_obs,
            n_task_obs=self.n_task_obs,
            neighbors=cfg.neighbors,
        )
        self._drive = np.zeros((rows, 1))
        self._noise = np.zeros(rows)
        self._force = np.zeros((rows, 2))
        self._torque = np.zeros(rows)
        self._records = np.zeros((rows, 1, 7))
        self._before = np.zeros((rows, 3))
        self._costs = np.zeros((B, W, 2))
        self._obs = np.zeros((B, W, self._obs_bounds[0].size), dtype=np.float32)
        self._obs_table = np.stack(self._obs_bounds)
        self._bind()

    def _bind(self) -> None:
        """The engine kernel bound to the core's arrays, and the fused interval if serial."""
        args = self.solid.bound_args(
            self.state,
            self.config.n_substeps,
            drive=self._drive,
            noise=self._noise,
            force=self._force,
            torque=self._torque,
            records=self._records,
        )
        self._kernel = functools.partial(self.solid.kernel, *args)
        #: the per-walker outputs, in the order finish_swarm and swarm_interval take them
        self._outputs = (
            self.position,
            self.velocity,
            self.modes,
            self.contact,
            self.diverged,
            self.steps,
            self.target,
            self.trail,
            self.reward,
            self.target_fraction,
        )
        self._fused = None
        if self._use_table and self.n_arenas < PARALLEL_MIN_SYSTEMS:
            self._fused = functools.partial(
                swarm_interval(self.solid.params.scheme, self.solid.unit_mix),
                self._consts,
                self._map_params,
                self._before,
                self.gamma,
                self._costs,
                self.state.time,
                *self._outputs,
                *args,
            )

    def __getstate__(self) -> dict[str, Any]:
        """Pickle without the bound calls and the outputs' tuple (rebuilt by :meth:`_bind`)."""
        state = self.__dict__.copy()
        del state["_kernel"], state["_fused"], state["_outputs"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind()

    @property
    def drive(self) -> NDArray[np.float64]:
        """``(B, W)`` drive amplitude ``a`` of the last interval (a view of the engine's)."""
        return self._drive.reshape(self.n_arenas, self.n_walkers)

    # -- sizes and bounds ----------------------------------------------------------------------
    def _own_bounds(self) -> tuple[list[float], list[float]]:
        v, w = self.speed_bound, self.rate_bound
        return [-1.0] * 4 + [-v, -v, -w], [1.0] * 4 + [v, v, w]

    def obs_bounds(self) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """``(low, high)`` of one agent's observation (velocities clipped at the bounds)."""
        k, v = self.config.neighbors, self.speed_bound
        low, high = self._own_bounds()
        low = low + [0.0] + [-2.0, -2.0, -2.0 * v, -2.0 * v] * k
        high = high + [1.0] + [2.0, 2.0, 2.0 * v, 2.0 * v] * k
        if self.mode_observer is not None:
            m_low, m_high = self.mode_observer.bounds()
            low, high = [*low, *m_low.tolist(), 0.0], [*high, *m_high.tolist(), 1.0]
        low = low + [0.0] * self.n_task_obs
        high = high + [1.0] * self.n_task_obs
        return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)

    def state_bounds(self) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """``(low, high)`` of :meth:`global_state`'s rows."""
        low, high = self._own_bounds()
        low = low * self.n_walkers + [0.0] * self.n_task_obs
        high = high * self.n_walkers + [1.0] * self.n_task_obs
        return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)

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
            fresh = self._template.initial_state(int(rng.integers(2**63 - 1)), self.config.init)
            rows = slice(b * W, (b + 1) * W)
            self.state.y[rows] = fresh.y
            self.state.rng[rows] = fresh.rng
            self.state.status[rows] = 0
            self.state.time[rows] = 0.0
            drawn = int(rng.integers(len(TARGET_MODES)))
            self.target[b] = TARGET_MODES.index(target) if target is not None else drawn
        pose = self.state.y.reshape(self.n_arenas, W, -1)
        self.position[indices] = pose[indices, :, :2]
        for name in ("velocity", "gamma", "drive", "steps", "decisions", "reward"):
            getattr(self, name)[indices] = 0
        self.target_fraction[indices] = 0.0
        self._met_intervals[indices] = 0
        self.modes[indices] = Mode.STATIC
        self.contact[indices] = False
        self.diverged[indices] = False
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
        :class:`~cilia_envs.physics.vibration.VibrationMap`; else the same three steps with
        the map applied in Python (:mod:`cilia_envs.envs.swarm_interval`). An arena not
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
            lambda live: (self._interval(actions, live), self.diverged.copy(), self.in_target()),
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
        if self._fused is not None:
            self._raise_if_not_finite(self._fused(active, actions), actions)
            self._observe_mode(actions, active)
            return self.reward
        bad = prepare_swarm(
            actions,
            self._consts,
            self._map_params,
            self.state.y,
            self._before,
            self.gamma,
            self._costs,
            self._drive,
            self._noise,
            self._force,
            self._torque,
            self.state.status,
            active,
        )
        self._raise_if_not_finite(bad, actions)
        if not self._use_table:
            drive, noise = checked_map_controls(
                self.vibration, self.gamma, self.solid, self._max_drive, self._max_force
            )
            rows = np.repeat(active, self.n_walkers)  # a held arena keeps its drive
            self._drive[rows, 0] = drive.reshape(-1)[rows]
            self._noise[rows] = noise.reshape(-1)[rows]
        self._kernel()
        finish_swarm(
            self.state.y,
            self.state.status,
            self.state.time,
            self._records,
            self._before,
            self._consts,
            self._drive,
            self._costs,
            *self._outputs,
            active,
        )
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
        (``drive > 0``, :func:`~cilia_envs.envs.tasks.credited_mode`); its mean over an arena
        is :attr:`target_fraction`.
        """
        out = np.empty(self.modes.shape, dtype=bool)
        in_target_rows(self.modes, self.drive, self.target, out)
        return out

    # -- observations --------------------------------------------------------------------------
    def task_obs(self) -> NDArray[np.float64]:
        """``(B, n_task_obs)`` one-hot commanded mode (empty for the passive task)."""
        return np.eye(len(TARGET_MODES))[self.target][:, : self.n_task_obs]

    def observe(self) -> NDArray[np.float32]:
        """``(B, W, 8 + 4 k + mode + task)`` float32: own, wall, k nearest, mode block, task.

        Computed from the current outputs (:func:`~cilia_envs.envs.swarm_interval.observe_swarm`)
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
            low, high = self._obs_bounds[0][start:stop], self._obs_bounds[1][start:stop]
            self._obs[..., start:stop] = np.clip(np.nan_to_num(self.mode_block()), low, high)
        return self._obs.copy()

    def mode_block(self) -> NDArray[np.float64]:
        """``(B, W, n_mode_obs)`` the mode block, unclipped (empty without ``observe_mode``).

        Per walker the :class:`~cilia_envs.envs.mode_observation.ModeObserver` entries (class
        one-hot over :data:`MODE_CLASSES`, class clock, last applied action, the 1 s / 5 s
        averages of ``|V|`` and ``omega``), then its arena's :attr:`target_fraction`.
        """
        B, W = self.n_arenas, self.n_walkers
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
        own = obs[..., :7].reshape(self.n_arenas, -1)
        task = obs[:, 0, obs.shape[-1] - self.n_task_obs :]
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
        if commanded is None and self.config.task == "mode":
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
