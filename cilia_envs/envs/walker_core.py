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
import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import MODE_ENTER, MODE_LEAVE, MODE_SCALE_FLOOR, Mode
from cilia_envs.envs import walker_interval
from cilia_envs.envs.arguments import check_whole_multiple
from cilia_envs.envs.decisions import (
    check_decision,
    check_gamma_levels,
    hold_decision,
)
from cilia_envs.envs.interface import EnvCore
from cilia_envs.envs.mode_observation import ModeObserver
from cilia_envs.envs.stability import (
    check_contact_stability,
    checked_map_controls,
    default_physics_dt,
)
from cilia_envs.envs.tasks import PYTHON_TASK, Task, make_task
from cilia_envs.envs.trails import trail_in_order
from cilia_envs.envs.walker_interval import (
    MAP_PARAMS,
    N_PER_ENV,
    ROTATION_RATE,
    SCALARS,
    Columns,
    interval_functions,
    make_constants,
)
from cilia_envs.physics import compile_ahead
from cilia_envs.physics.active_solid import (
    INITIAL_CONDITIONS,
    ActiveSolid,
    ActiveSolidParams,
    unit_forces,
)
from cilia_envs.physics.boundaries import DiskArena, Track
from cilia_envs.physics.designs import Design, get_design
from cilia_envs.physics.schemes import scheme_code
from cilia_envs.physics.vibration import GammaMap, VibrationMap, check_gamma_map, default_map
from cilia_envs.validation import check_positive

#: The SI's scheme and step as walker-env kwargs (Euler–Maruyama at ``dt = 0.01 t0``, 5 ms): the
#: paper's simulations.
SI_ENGINE = {"scheme": "euler", "physics_dt": 0.005}


@dataclass(frozen=True)
class WalkerConfig:
    """Arguments shared by the walker envs (each env kwarg is one field; see the env docs).

    Attributes:
        design: named design or :class:`~cilia_envs.physics.designs.Design`.
        gamma_max: largest Gamma an action can apply (> 0, dimensionless).
        nudges: add body force (and, in 2D, torque) components to the action.
        force_max: largest nudge force per component, model units (a force of 1 alone drives
            the body at ``V_ref``; > 0).
        torque_max: largest nudge torque over the moment of inertia, ``T_ext / I`` (rad per
            ``t0``, > 0; 2D only).
        control_dt: control interval (s, > 0).
        physics_dt: engine step (s, > 0); ``control_dt / physics_dt`` must be an integer.
            None (default): ``control_dt / k`` for the fewest whole ``k`` that gives at most
            :data:`~cilia_envs.envs.stability.ENV_PHYSICS_DT` (10 ms, ``dt = 0.02 t0``) and
            lies within the arena contacts' step limit at ``gamma_max``
            (:func:`~cilia_envs.envs.stability.default_physics_dt`): 10 ms, except in 2D with
            nudges (``0.1 / 13`` s at the default ``force_max`` and ``gamma_max``). The core
            resolves it; its ``config`` holds the step it runs.
        scheme: the engine's scheme (:data:`~cilia_envs.physics.schemes.SCHEMES`): ``"heun"``
            (the default: weak order 2, two drift evaluations per step), ``"euler"``
            (Euler–Maruyama, the SI's, at ``physics_dt=0.005``: :data:`SI_ENGINE`) or
            ``"symplectic"``. In the arena Euler–Maruyama at 5 ms (``dt = 0.01 t0``) counts
            too many mode switches, Heun at 10 ms the converged rate within its error
            (``docs/accuracy.md``, "Arena, switching rates converged", has the figures).
        observe_cilia: append every unit's active force to the observation.
        observe_mode: append what a mode task's reward reads (the classified mode's class,
            how long it has held, the last action, 1 s and 5 s averages of the speed and
            rotation; :mod:`~cilia_envs.envs.mode_observation`); only tasks whose reward
            reads a mode (:attr:`~cilia_envs.envs.tasks.Task.mode_classes`) have it. False
            gives the observation of 0.2 (the policies trained then).
        gamma_levels: None (the Box action) or the Gamma values of a ``Discrete(k)`` action
            (:mod:`~cilia_envs.envs.decisions`; each in ``[0, gamma_max]``, not with nudges).
        decision_steps: control intervals one ``step`` holds its action for (>= 1).
        decision_reward: a decision's reward, the ``"mean"`` (default) or ``"sum"`` of its
            intervals' rewards.
        task: ``"default"``, a task name or a :class:`~cilia_envs.envs.tasks.Task`.
        gamma_cost: reward cost per interval of ``Gamma / gamma_max`` (>= 0).
        nudge_cost: reward cost per interval of the mean squared nudge action (>= 0).
        init: initial cilia state, ``"random"`` (paper), ``"aligned"`` or ``"vortex"``.
        vibration: the Gamma map (:class:`~cilia_envs.physics.vibration.GammaMap`); None uses
            the scene's preset. A vector env also takes one map per sub-env.
        trail_length: number of past centre positions drawn by ``render`` (>= 0).
    """

    design: str | Design = "square5"
    gamma_max: float = 6.0
    nudges: bool = False
    force_max: float = 0.5
    torque_max: float = 1.0
    control_dt: float = 0.1
    physics_dt: float | None = None
    scheme: str = "heun"
    observe_cilia: bool = False
    task: str | Task = "default"
    gamma_cost: float = 0.01
    nudge_cost: float = 0.05
    init: str = "random"
    vibration: GammaMap | Sequence[GammaMap] | None = None
    trail_length: int = 100
    observe_mode: bool = True
    gamma_levels: Sequence[float] | None = None
    decision_steps: int = 1
    decision_reward: str = "mean"

    def __post_init__(self) -> None:
        get_design(self.design)
        for name in ("gamma_max", "force_max", "torque_max", "control_dt"):
            check_positive(name, getattr(self, name))
        if self.physics_dt is not None:
            check_positive("physics_dt", self.physics_dt)
            check_whole_multiple(self.control_dt, self.physics_dt, "physics_dt")
        for name in ("gamma_cost", "nudge_cost"):
            check_positive(name, getattr(self, name), allow_zero=True)
        for name in ("nudges", "observe_cilia", "observe_mode"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be a bool, got {getattr(self, name)!r}")
        levels = check_gamma_levels(self.gamma_levels, self.gamma_max, self.nudges)
        object.__setattr__(self, "gamma_levels", levels)  # a tuple, however given
        check_decision(self.decision_steps, self.decision_reward)
        if self.init not in INITIAL_CONDITIONS:
            raise ValueError(f"init must be one of {INITIAL_CONDITIONS}, got {self.init!r}")
        if not isinstance(self.trail_length, int) or self.trail_length < 0:
            raise ValueError(f"trail_length must be an integer >= 0, got {self.trail_length!r}")
        scheme_code(self.scheme)

    @property
    def n_substeps(self) -> int:
        """Engine steps per control interval, ``control_dt / physics_dt`` (a resolved step)."""
        if self.physics_dt is None:
            raise ValueError(
                "physics_dt is None: the core picks the step; use the core's config "
                "(env.unwrapped.config) for the step it runs"
            )
        return round(self.control_dt / self.physics_dt)


class WalkerCore(EnvCore):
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

    Attributes (``(B, ...)`` views of the :attr:`out` array, updated by :meth:`step`):
        position, displacement: centre position and its change over the last interval (l0).
        velocity: ``(B, dim + (dim == 2))`` mean velocity over the last interval: ``V_x``
            (1D) or ``V_x, V_y, omega`` (2D), in ``V_ref`` and rad per ``t0``.
        gamma, drive, time_s, steps (control steps, as floats); modes (int8);
        wall_contact, diverged (bool copies).
    """

    #: What a saved state holds (:mod:`~cilia_envs.envs.state`): the engine state, the task
    #: and the mode observer (by their own ``STATE_FIELDS``), the sub-envs' generators, the
    #: outputs matrix :attr:`out` (the pose, velocity, Gamma, clock and flag views read it),
    #: modes, trail, observation and the last decision's met intervals. Not the constants, the
    #: per-env and task tables, the controls and records buffers each interval writes first.
    STATE_FIELDS: ClassVar[tuple[str, ...]] = (
        "state",
        "task",
        "mode_observer",
        "rngs",
        "out",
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
        # a cold start's helper starts up while the scene is built (_start_helper hands it the jobs)
        self._early_helper = compile_ahead.spawn_if_cold(
            interval_functions(self.dim, self.task.code).finish, (walker_interval.__name__,)
        )
        self.design = get_design(config.design)
        self.maps = self._resolve_maps(config.vibration, self.preset_map())
        self.time_unit_s = self.maps[0].time_unit_s
        self._map_groups = self._group_maps()
        max_drive = max(float(np.max(m.controls(config.gamma_max)[0])) for m in self.maps)
        max_force = config.force_max * math.sqrt(self.dim) if config.nudges else 0.0
        self._max_drive, self._max_force = max_drive, max_force
        torque = config.torque_max if config.nudges else 0.0
        #: Observed velocities are clipped at twice the largest the controls can sustain.
        self.speed_bound = 2.0 * (max_drive + max_force)
        self.rate_bound = 2.0 * (max_drive * self.design.max_rotation_rate + torque)
        self.boundary = self.make_boundary()

        def speed_at(gamma: float) -> list[float]:
            return [float(np.max(m.controls(gamma)[0])) + max_force for m in self.maps]

        if config.physics_dt is None:
            self.config = config = self._with_default_step(config, speed_at)
        self.dt = config.physics_dt / self.time_unit_s
        params = self._engine_params(config, self.dt)
        self.solid = ActiveSolid(self.design, params, self.boundary)
        self.solid.check_stability(max_drive + max_force)
        check_contact_stability(self.solid, self.time_unit_s, config.gamma_max, speed_at)
        self._template = ActiveSolid(self.design, params[0], self.boundary)
        self.state = self.solid.initial_state(0, config.init)
        self.n_nudges = (self.dim + (self.dim == 2)) if config.nudges else 0
        self.n_actions = 1 + self.n_nudges
        self.gamma_levels = np.array(config.gamma_levels or (), dtype=np.float64)
        self.mode_observer = (
            ModeObserver(
                n,
                len(self.task.mode_classes),
                self.n_actions,
                config.control_dt,
                self.speed_bound,
                self.rate_bound if self.dim == 2 else self.speed_bound,
                class_table=self.task.mode_class(np.arange(len(Mode))),
            )
            if config.observe_mode and self.task.mode_classes
            else None
        )
        self.rngs: list[np.random.Generator] = [np.random.default_rng(0)] * n
        self.columns = cols = Columns(self.dim)
        self.out = np.zeros((n, cols.size))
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
        """The tables and arrays of the compiled calls, and the bound engine kernel."""
        cfg, n = self.config, self.n_envs
        self._vibration_table = all(type(m) is VibrationMap for m in self.maps)
        self._per_env = np.zeros((n, N_PER_ENV))
        if self._vibration_table:
            self._per_env[:, MAP_PARAMS] = [m.kernel_params() for m in self.maps]
        self._per_env[:, ROTATION_RATE] = self.rotation_rates
        self._consts = make_constants(
            gamma_max=cfg.gamma_max,
            force_max=cfg.force_max,
            torque_scale=cfg.torque_max * self.design.inertia,
            gamma_cost=cfg.gamma_cost,
            nudge_cost=cfg.nudge_cost,
            n_nudges=self.n_nudges,
            use_table=self._vibration_table,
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
        self._task_params = self.task.kernel_params(self)
        self._python_task = self.task.code == PYTHON_TASK
        self._drive = np.zeros((n, 1))
        self._noise = np.zeros(n)
        self._force = np.zeros((n, self.dim))
        self._torque = np.zeros(n)
        self._records = np.zeros((n, 1, 3 if self.dim == 1 else 7))
        self._before = np.zeros((n, 3 if self.dim == 2 else 1))
        self._obs_bounds = np.stack(self._bounds)
        self._n_pose = self.pose_bounds()[0].size
        self._all = np.arange(n)
        self._scalar_index = {name: self.columns.scalar(name) for name in SCALARS}
        self._terminated = np.zeros(n, dtype=bool)
        self._met_intervals = np.zeros(n, dtype=np.int64)
        self._python_observation = (
            self._python_task or cfg.observe_cilia or self.mode_observer is not None
        )
        self._bind()

    def _bind(self) -> None:
        """The engine kernel bound to this core's arrays, the scene's compiled calls, the views."""
        self._calls = interval_functions(self.dim, self.task.code)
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
        self._reward = self.out[:, self.columns.scalar("reward")]
        self._start_helper(args)

    def _start_helper(self, kernel_args: tuple) -> None:
        """On a cold start, share the compilation with a helper process (``compile_ahead``).

        The helper compiles the interval's three calls, this process the kernel (here, at
        construction): in the arena the kernel is the larger share, so this split is the
        faster one (``docs/benchmarks.md``, "The kernel compiles in a helper process"). The
        calls are compiled for the types :meth:`step` passes (the actions as the action
        space's float32).
        """
        n = self.n_envs
        spec = functools.partial(
            compile_ahead.KernelSpec,
            walker_interval.__name__,
            "interval_functions",
            (self.dim, self.task.code),
        )
        calls = [
            (spec(attribute="observe"), self._observe_args(self._all)),
            (
                spec(attribute="prepare"),
                self._prepare_args(
                    np.zeros((n, self.n_actions), np.float32), np.ones(n, dtype=bool)
                ),
            ),
            (spec(attribute="finish"), self._finish_args(np.ones(n, dtype=bool))),
        ]
        self._helper = compile_ahead.start(calls, self._early_helper)
        self._early_helper = None
        if self._helper is not None:
            compile_ahead.compile_now(self.solid.kernel, kernel_args)

    def _prepare_args(self, actions: NDArray, active: NDArray[np.bool_]) -> tuple:
        return (
            actions,
            self.state.y,
            self._before,
            self._per_env,
            self._consts,
            self.out,
            self._drive,
            self._noise,
            self._force,
            self._torque,
            self.state.status,
            active,
        )

    def _finish_args(self, active: NDArray[np.bool_]) -> tuple:
        return (
            self.state.y,
            self.state.status,
            self.state.time,
            self._records,
            self._before,
            self.out,
            self.modes,
            self._per_env,
            self._consts,
            self._obs,
            self._obs_bounds,
            self.trail,
            self._task_params,
            self.task.state,
            active,
            self._terminated,
            self._all,
        )

    def _observe_args(self, indices: NDArray[np.intp]) -> tuple:
        return (
            indices,
            self.state.y,
            self.out,
            self._consts,
            self._obs,
            self._obs_bounds,
            self._task_params,
            self.task.state,
        )

    def __getstate__(self) -> dict[str, Any]:
        """Pickle without the bound kernel and the views (they would unpickle as copies)."""
        state = self.__dict__.copy()
        for name in ("_kernel", "_reward", "_calls", "_helper"):
            del state[name]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind()

    # -- views of the outputs ------------------------------------------------------------------
    def _column(self, name: str) -> NDArray[np.float64]:
        return self.out[:, self._scalar_index[name]]

    @property
    def position(self) -> NDArray[np.float64]:
        """``(B, dim)`` centre position after the last interval (l0); a view of :attr:`out`."""
        return self.out[:, self.columns.position]

    @property
    def displacement(self) -> NDArray[np.float64]:
        """``(B, dim)`` change of :attr:`position` over the last interval (l0); a view."""
        return self.out[:, self.columns.displacement]

    @property
    def velocity(self) -> NDArray[np.float64]:
        """``(B, 1)`` ``V_x`` (1D) or ``(B, 3)`` ``V_x, V_y, omega`` (2D), interval means."""
        return self.out[:, self.columns.velocity]

    @property
    def gamma(self) -> NDArray[np.float64]:
        """``(B,)`` Gamma applied over the last interval; a view."""
        return self._column("gamma")

    @property
    def drive(self) -> NDArray[np.float64]:
        """``(B,)`` engine drive ``a(Gamma)`` of the last interval (``V_ref``); a view."""
        return self._column("drive")

    @property
    def time_s(self) -> NDArray[np.float64]:
        """``(B,)`` episode time (s); a view."""
        return self._column("time_s")

    @property
    def steps(self) -> NDArray[np.float64]:
        """``(B,)`` control steps since the reset (floats); a view."""
        return self._column("steps")

    @property
    def wall_contact(self) -> NDArray[np.bool_]:
        """``(B,)`` whether a wall force acted at the end of the last interval (a copy)."""
        return self._column("wall_contact") > 0.5

    @property
    def diverged(self) -> NDArray[np.bool_]:
        """``(B,)`` whether the engine flagged a numerical divergence (a copy)."""
        return self._column("diverged") > 0.5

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

    def _resolve_maps(self, spec: Any, default_map: GammaMap) -> list[GammaMap]:
        if spec is None:
            maps = [default_map] * self.n_envs
        elif isinstance(spec, GammaMap):
            maps = [check_gamma_map(spec)] * self.n_envs
        elif isinstance(spec, Sequence) and len(spec) == self.n_envs:
            maps = [check_gamma_map(m) for m in spec]
        else:
            raise ValueError(
                f"vibration must be a GammaMap or a sequence of {self.n_envs} of them, got "
                f"{type(spec).__name__}"
                + (f" of length {len(spec)}" if isinstance(spec, Sequence) else "")
            )
        units = {(float(m.time_unit_s), float(m.length_unit_cm)) for m in maps}
        if len(units) != 1:
            raise ValueError(
                "all sub-envs' vibration maps must share time_unit_s and length_unit_cm (they "
                f"set the engine step and the scene size), got {sorted(units)}"
            )
        return maps

    def _group_maps(self) -> list[tuple[GammaMap, NDArray[np.intp]]]:
        groups: dict[int, tuple[GammaMap, list[int]]] = {}
        for b, m in enumerate(self.maps):
            groups.setdefault(id(m), (m, []))[1].append(b)
        return [(m, np.asarray(idx)) for m, idx in groups.values()]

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
            fresh = self._template.initial_state(int(rng.integers(2**63 - 1)), self.config.init)
            self.state.y[b] = fresh.y[0]
            self.state.rng[b] = fresh.rng[0]
            self.state.status[b] = 0
            self.state.time[b] = 0.0
            self.task.reset(int(b), rng, self)
        self._clear(np.asarray(indices, dtype=np.intp))
        self._write_observation(np.asarray(indices, dtype=np.intp))

    def _clear(self, indices: NDArray[np.intp]) -> None:
        """Outputs of ``indices`` as at the start of an episode (at the state's position)."""
        self.out[indices] = 0.0
        self.out[indices, self.columns.position] = self.state.position[indices]
        self.modes[indices] = Mode.STATIC
        self.trail[indices] = np.nan
        if self.trail.shape[1]:
            self.trail[indices, 0] = self.state.position[indices]
        if self.mode_observer is not None:
            self.mode_observer.reset(indices)

    def _write_observation(self, indices: NDArray[np.intp]) -> None:
        """The observation of ``indices`` from the current outputs (after a reset or restore)."""
        self._await_helper()
        self._calls.observe(*self._observe_args(indices))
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
        bad = self._calls.prepare(*self._prepare_args(actions, active))
        _raise_if_not_finite(bad, actions)
        if not self._vibration_table:
            self._python_controls(active)
        self._kernel()
        n_due = self._calls.finish(*self._finish_args(active))
        met = self.task.met(self.modes, self.drive > 0.0) if count_met else None
        if n_due:
            due = np.flatnonzero(self._column("due"))
            for b in due:
                self.task.on_due(int(b), self.rngs[b])
            self._calls.observe(*self._observe_args(due))
        if self._python_task:
            reward, terminated = self.task.step(self, active)
            self._reward += np.where(active, reward, 0.0)
            self._terminated |= terminated & active
        if self.mode_observer is not None:
            self._observe_mode(actions, active)
        return self._reward, self._terminated, met

    def _observe_mode(self, actions: NDArray[np.float64], active: NDArray[np.bool_]) -> None:
        """Add the interval just run to the mode observer (:mod:`.mode_observation`)."""
        self.mode_observer.record(
            self.modes, self.gamma, self.config.gamma_max, actions, self.velocity, active
        )

    def _python_controls(self, active: NDArray[np.bool_]) -> None:
        """Drive and noise from maps that are not a VibrationMap, checked like the engine's."""
        gamma = self.gamma
        for gamma_map, idx in self._map_groups:
            drive, noise = checked_map_controls(
                gamma_map, gamma[idx], self.solid, self._max_drive, self._max_force
            )
            self._drive[idx, 0] = drive
            self._noise[idx] = noise
        self.drive[active] = self._drive[active, 0]  # a held row keeps its outputs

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
            "gamma": self.gamma.copy(),
            "mode": self.modes.astype(np.int64),
            "time": self.time_s.copy(),
            "wall_contact": self.wall_contact,
            "diverged": self.diverged,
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
        row = self.out[b].tolist()
        at = self._scalar_index
        info = {
            "gamma": row[at["gamma"]],
            "mode": int(row[at["mode"]]),
            "time": row[at["time_s"]],
            "wall_contact": row[at["wall_contact"]] > 0.5,
            "diverged": row[at["diverged"]] > 0.5,
            "driven": row[at["drive"]] > 0.0,
            **{k: v[b].item() for k, v in self._decision_info().items()},
        }
        if self._python_task:
            info.update(self.task.info_of(b))
        elif self.task.info_key is not None:
            info[self.task.info_key] = int(row[at["task_info"]])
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
