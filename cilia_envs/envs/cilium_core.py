"""The single cilium's batched core: B vibrated cilia on tracks, one compiled interval each step.

:class:`CiliumCore` is the :class:`~cilia_envs.envs.interface.EnvCore` of
``CiliaSingleCilium-v0`` (:mod:`~cilia_envs.envs.cilium`, the envs): the chains' state, the
task, the outputs and the observation of B cilia, and the calls of one control interval
(:mod:`~cilia_envs.envs.cilium_interval`) bound to them by name. The constants below set the
observation's units and the mode classifier of the cilium.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs import trails
from cilia_envs.envs.cilium_config import CiliumConfig
from cilia_envs.envs.cilium_interval import (
    CONSTANTS,
    ChainArgs,
    FinishArgs,
    ObserveArgs,
    PrepareArgs,
    cilium_functions,
    cilium_prepare,
)
from cilia_envs.envs.controls import gamma_cost
from cilia_envs.envs.decisions import hold_decision
from cilia_envs.envs.interface import EnvCore
from cilia_envs.envs.rebinding import Rebinding
from cilia_envs.envs.task_rules import PYTHON_TASK
from cilia_envs.envs.tasks import ShuttleTask, make_task
from cilia_envs.physics import compile_ahead
from cilia_envs.physics.cilium import initial_state
from cilia_envs.physics.cilium.kernels import advance as chain_kernel
from cilia_envs.physics.cilium.kernels import chain_consts
from cilia_envs.rendering import draw_cilium

#: Velocities are observed in units of this speed (m/s; the regime table's fastest cruise).
SPEED_SCALE = 0.1
#: Observed velocities are clipped to +- this many ``SPEED_SCALE``.
VELOCITY_BOUND = 5.0
#: The observed top-body height ``(z - z0) / L`` is clipped to [0, this].
HEIGHT_BOUND = 2.0
#: The mode classifier sees the top body's mean speed over this window (s).
MODE_WINDOW_S = 0.5
#: Reference speed of the mode classifier (m/s): translation starts above ``MODE_ENTER`` and
#: ends below ``MODE_LEAVE`` times it (0.6 and 0.3 cm/s); a cilium trapped at a wall jitters
#: by about a millimetre, under 0.2 cm/s over the window, and the slowest creep is 0.7 cm/s.
MODE_SPEED = 0.02
#: A resting top body this close to a wall (m) is TRAPPED there (the regimes' ``leave``).
WALL_ZONE = 0.01
#: The chain kernel, for a helper process to compile on a cold start.
CHAIN_KERNEL = compile_ahead.KernelSpec(chain_kernel.__module__, "advance")
#: Dwell at the commanded end of the default task (s).
DWELL_S = 2.0


class CiliumCore(Rebinding, EnvCore):
    """B cilia advanced together by one compiled kernel call per control interval.

    Positions are the top body's ``x`` in metres (the track's centre at 0); the tasks read
    :attr:`position` and :attr:`displacement` as ``(B, 1)`` arrays and normalise them by
    :attr:`position_limit`, the half track.

    ``render=False`` (what the envs pass without a ``render_mode``) keeps no trail.

    Attributes (``(B, ...)`` arrays, updated by :meth:`step`):
        state: the :class:`~cilia_envs.physics.cilium.CiliumState` of the B chains.
        position, displacement: top-body ``x`` and its change over the last interval (m).
        velocity: mean ``V_x`` over the last interval (m/s).
        gamma, modes, wall_contact, diverged, time_s, steps (control steps).
    """

    #: What a saved state holds (:mod:`~cilia_envs.envs.state`): the chains' state and the
    #: task (by their own ``STATE_FIELDS``), the sub-envs' generators, the last interval's
    #: outputs, the mode classifier's speed window, trail and observation. Not the constants,
    #: the task tables, nor what each interval writes before it reads it (the amplitude, the
    #: chains' copy at its start, the kernel's status, step counts and records, the reward).
    STATE_FIELDS: ClassVar[tuple[str, ...]] = (
        "state",
        "task",
        "rngs",
        "position",
        "displacement",
        "velocity",
        "gamma",
        "modes",
        "wall_contact",
        "diverged",
        "time_s",
        "steps",
        "window",
        "trail",
        "_obs",
    )

    def __init__(self, config: CiliumConfig, n_envs: int, render: bool = True) -> None:
        if not isinstance(n_envs, (int, np.integer)) or n_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {n_envs!r}")
        self.config = config
        self.params = p = config.params
        self.n_envs = n = int(n_envs)
        self.n_actions = 1
        self.gamma_levels = np.array(config.gamma_levels or (), dtype=np.float64)
        self.state = initial_state(p, n)
        self.task = make_task(config.task, 1, ShuttleTask(dwell_s=DWELL_S)).spawn(n)
        self._allocate_outputs(n, 1)
        self.window_steps = max(1, round(MODE_WINDOW_S / config.control_dt))
        self.velocity = np.zeros(n)
        self.window = np.zeros((n, self.window_steps + 1))
        self.trail = np.full((n, config.trail_length if render else 0, 1), np.nan)
        v, (t_low, t_high) = VELOCITY_BOUND, self.task.obs_bounds()
        low = np.concatenate([[-1.0, 0.0, -v, -v, -v, -1.0, -1.0], t_low])
        high = np.concatenate([[1.0, HEIGHT_BOUND, v, v, v, 1.0, 1.0], t_high])
        self._bounds = (low.astype(np.float32), high.astype(np.float32))
        self._allocate_interval(n)

    def _allocate_interval(self, n: int) -> None:
        """The arrays and constants of the compiled interval (:mod:`.cilium_interval`)."""
        cfg, p = self.config, self.params
        consts = np.zeros(1, dtype=CONSTANTS)
        for name, value in (
            ("gamma_max", cfg.gamma_max),
            ("gamma_cost", cfg.gamma_cost),
            ("g", p.g),
            ("omega_squared", (2.0 * math.pi * p.frequency) ** 2),
            ("two_pi_f", 2.0 * math.pi * p.frequency),
            ("control_dt", cfg.control_dt),
            ("position_limit", self.position_limit),
            ("wall_zone", WALL_ZONE),
            ("walls", p.walls),
            ("mode_speed", MODE_SPEED),
            ("speed_scale", SPEED_SCALE),
            ("z0", p.z0),
            ("length", p.length),
        ):
            consts[name] = value
        self._consts = consts
        self._chain = chain_consts(p)
        self._records = np.zeros((n, cfg.n_substeps // cfg.wall_stride, 4))
        self._no_chain = np.zeros((n, 0, p.n_nodes, 2))
        self._status = np.zeros(n, dtype=np.int64)
        self._steps_done = np.zeros(n, dtype=np.int64)
        self._saved = self.state.copy()
        self.amplitude = np.zeros(n)
        self._reward = np.zeros(n)
        self._due = np.zeros(n, dtype=bool)
        self._obs = np.zeros((n, len(self._bounds[0])), dtype=np.float32)
        self._obs_bounds = np.stack(self._bounds)
        self._all = np.arange(n)
        self._task_params = self.task.kernel_params(self)
        self._task_obs_params = self.task.observation_params()
        self._bind()
        # cold start: a helper process compiles the chain kernel while this one compiles the rest
        self._helper = compile_ahead.start([(CHAIN_KERNEL, tuple(self._chain_args))])
        if self._helper is not None:
            finish, observe = cilium_functions(self.task.code)
            every = np.ones(n, dtype=bool)
            compile_ahead.compile_now(
                cilium_prepare, (*self._prepare_args, np.zeros((n, 1)), every)
            )
            compile_ahead.compile_now(finish, (*self._finish_args, every))
            compile_ahead.compile_now(observe, (*self._observe_args, self._all))

    def _bind(self) -> None:
        """The interval's calls over named bundles of this core's arrays (:mod:`.cilium_interval`).

        ``_prepare(actions, active)``, ``_run_chain()``, ``_finish(active)`` and
        ``_observe(rows)``: each a partial of a compiled call over its bundle, rebuilt after
        unpickling (a pickled bundle would hold copies of the arrays).
        """
        state, saved, cfg = self.state, self._saved, self.config
        self._prepare_args = PrepareArgs(
            consts=self._consts,
            X=state.X,
            V=state.V,
            t=state.t,
            saved_X=saved.X,
            saved_V=saved.V,
            saved_t=saved.t,
            gamma=self.gamma,
            amplitude=self.amplitude,
            status=self._status,
        )
        self._chain_args = ChainArgs(
            X=state.X,
            V=state.V,
            t=state.t,
            amp=self.amplitude,
            c=self._chain,
            dt=cfg.physics_dt,
            n_steps=cfg.n_substeps,
            stride=cfg.wall_stride,
            rec_top=self._records,
            rec_chain=self._no_chain,
            status=self._status,
            steps_done=self._steps_done,
        )
        self._finish_args = FinishArgs(
            consts=self._consts,
            X=state.X,
            V=state.V,
            t=state.t,
            records=self._records,
            status=self._status,
            saved_X=saved.X,
            saved_V=saved.V,
            saved_t=saved.t,
            position=self.position,
            displacement=self.displacement,
            velocity=self.velocity,
            gamma=self.gamma,
            steps=self.steps,
            time_s=self.time_s,
            modes=self.modes,
            wall_contact=self.wall_contact,
            diverged=self.diverged,
            window=self.window,
            trail=self.trail,
            task_params=self._task_params,
            task_state=self.task.state,
            obs_params=self._task_obs_params,
            reward=self._reward,
            due=self._due,
            obs=self._obs,
            bounds=self._obs_bounds,
            all_rows=self._all,
        )
        self._observe_args = ObserveArgs(
            consts=self._consts,
            X=state.X,
            V=state.V,
            t=state.t,
            position=self.position,
            velocity=self.velocity,
            obs_params=self._task_obs_params,
            task_state=self.task.state,
            obs=self._obs,
            bounds=self._obs_bounds,
        )
        finish, observe = cilium_functions(self.task.code)
        self._prepare = functools.partial(cilium_prepare, *self._prepare_args)
        self._run_chain = functools.partial(chain_kernel, *self._chain_args)
        self._finish = functools.partial(finish, *self._finish_args)
        self._observe = functools.partial(observe, *self._observe_args)

    #: What :meth:`_bind` makes: the argument bundles, the calls over them, the helper.
    UNBOUND: ClassVar[tuple[str, ...]] = (
        "_prepare_args",
        "_chain_args",
        "_finish_args",
        "_observe_args",
        "_prepare",
        "_run_chain",
        "_finish",
        "_observe",
        "_helper",
    )

    @property
    def position_limit(self) -> float:
        """Half the track (m): where the top body meets a wall."""
        return 0.5 * self.params.track_length

    def observation_bounds(self) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """``(low, high)`` of one sub-env's observation (see the env's Observation Space)."""
        return self._bounds

    # -- episodes ------------------------------------------------------------------------------
    def reset_envs(self, indices: NDArray[np.intp], rngs: Sequence[np.random.Generator]) -> None:
        """Start new episodes (see the env's Starting State), drawing from ``rngs``."""
        for b, rng in zip(indices, rngs, strict=True):
            self.rngs[b] = rng
            fresh = initial_state(self.params, 1, rng=rng if self.config.init == "random" else None)
            self.state.X[b] = fresh.X[0]
            self.state.V[b] = fresh.V[0]
            self.state.t[b] = 0.0
            self.task.reset(int(b), rng, self)
        self._clear(np.asarray(indices, dtype=np.intp))

    def _clear(self, indices: NDArray[np.intp]) -> None:
        """Per-interval outputs of ``indices`` as at the start of an episode."""
        x = self.state.X[indices, 1, 0]
        self.position[indices, 0] = x
        self.displacement[indices] = 0.0
        for name in ("velocity", "gamma", "time_s", "steps"):
            getattr(self, name)[indices] = 0
        self.modes[indices] = Mode.STATIC
        self.wall_contact[indices] = False
        self.diverged[indices] = False
        self.window[indices] = x[:, None]
        trails.restart(self.trail, indices, x[:, None])
        self._observe_rows(indices)

    def _observe_rows(self, rows: NDArray[np.intp]) -> None:
        """Write the observation of ``rows`` (the compiled one; a NumPy task's entries here)."""
        self._observe(np.asarray(rows, dtype=np.int64))
        if self.task.code == PYTHON_TASK and self.task.n_obs:
            low, high = self._bounds[0][7:], self._bounds[1][7:]
            task_obs = self.task.observe(self.n_envs)[rows]
            self._obs[rows, 7:] = np.clip(task_obs, low, high).astype(np.float32)

    def step(
        self, actions: NDArray[np.float64], active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Advance every cilium by one decision (``decision_steps`` intervals).

        The decision's reward is the mean (or the sum) of its intervals'
        (:func:`~cilia_envs.envs.decisions.hold_decision`); see :meth:`_interval`.
        """
        cfg = self.config
        if cfg.decision_steps == 1:
            return self._interval(actions, active)[:2]
        reward, terminated, _ = hold_decision(
            lambda live: self._interval(actions, live),
            active,
            cfg.decision_steps,
            cfg.decision_reward,
        )
        return reward, terminated

    def _interval(
        self, actions: NDArray[np.float64], active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], None]:
        """One control interval (:data:`~cilia_envs.envs.decisions.Interval`; no ``met``).

        Three compiled calls (:mod:`~cilia_envs.envs.cilium_interval` lists the steps): the
        controls, the chain's kernel, the outputs. A cilium whose chain diverges (non-finite or
        over-stretched) is put back to its state at the start of the interval, flagged in
        :attr:`diverged`, and terminates. A task written in NumPy is stepped here, after it.
        """
        cfg, task = self.config, self.task
        actions = np.ascontiguousarray(actions, dtype=np.float64)
        bad = self._prepare(actions, active)
        if bad >= 0:
            raise ValueError(f"action must be finite, got {actions.tolist()}")
        if self._helper is not None:  # the first call: the helper's kernel is cached
            self._await_helper()
        self._run_chain()
        n_due = self._finish(active)
        if task.code != PYTHON_TASK:
            if n_due:
                for b in np.flatnonzero(self._due):
                    task.on_due(int(b), self.rngs[b])
            return self._reward.copy(), self.diverged.copy(), None
        reward, terminated = task.step(self, active)
        if task.charged:
            reward = reward - gamma_cost(self.gamma, cfg.gamma_max, cfg.gamma_cost)
        self._observe_rows(np.arange(self.n_envs))
        return np.where(active, reward, 0.0), terminated | self.diverged, None

    # -- outputs -------------------------------------------------------------------------------
    def observe(self) -> NDArray[np.float32]:
        """``(B, obs_dim)`` float32 observations (see the env's Observation Space; a copy)."""
        return self._obs.copy()

    def observation(self, b: int) -> NDArray[np.float32]:
        """Sub-env ``b``'s observation (a copy)."""
        return self._obs[b].copy()

    def infos(self) -> dict[str, NDArray[Any]]:
        """Per-sub-env info arrays (the keys of the single env's ``info``)."""
        return {**self.interval_infos(), **self.task.info()}

    def info(self, b: int) -> dict[str, Any]:
        """Info of sub-env ``b`` with plain Python scalars (the keys of :meth:`infos`)."""
        return {
            "gamma": float(self.gamma[b]),
            "mode": int(self.modes[b]),
            "time": float(self.time_s[b]),
            "wall_contact": bool(self.wall_contact[b]),
            "diverged": bool(self.diverged[b]),
            **self.task.info_of(b),
        }

    def draw(self, b: int) -> NDArray[np.uint8]:
        """RGB frame of sub-env ``b``: the chain, the plate, the walls and the top body's trail."""
        p = self.params
        t = float(self.state.t[b])
        plate = float(p.amplitude(self.gamma[b])) * math.sin(2.0 * math.pi * p.frequency * t)
        trail = trails.trail_in_order(self.trail[b], int(self.steps[b]))[:, 0]
        label = f"Gamma = {self.gamma[b]:.2f}   t = {self.time_s[b]:.2f} s"
        return draw_cilium(
            self.state.X[b],
            plate + p.z0,
            p.track_length,
            trail=trail,
            label=label,
            z0=p.z0,
        )
