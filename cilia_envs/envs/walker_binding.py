"""A walker core's interval bound to its arrays: prepare the controls, run the engine, finish.

:class:`BoundInterval` is what :class:`~cilia_envs.envs.walker_core.WalkerCore` calls per
control interval. It holds the scene's compiled calls (:func:`.walker_interval.interval_functions`)
with the core's arrays bound by name (:class:`~.interval_controls.PrepareArgs`,
:class:`~.walker_interval.FinishArgs`, :class:`~.walker_interval.ObserveArgs`), the engine
kernel bound to the state and the control buffers, and the tables those calls read (the
constants, the per-sub-env map parameters, the task's parameters). The core owns the state,
the outputs, the observation and the trail; this object owns only what an interval writes
before it reads it, so it is rebuilt, not saved (:mod:`~cilia_envs.envs.state`, pickling).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from cilia_envs.analysis.modes import MODE_ENTER, MODE_LEAVE, MODE_SCALE_FLOOR
from cilia_envs.envs import walker_interval
from cilia_envs.envs.interval_controls import PrepareArgs
from cilia_envs.envs.walker_interval import (
    MAP_PARAMS,
    N_PER_ENV,
    ROTATION_RATE,
    FinishArgs,
    ObserveArgs,
    interval_functions,
    make_constants,
)
from cilia_envs.physics import compile_ahead
from cilia_envs.physics.compile_ahead import Pending
from cilia_envs.physics.vibration import VibrationMap


class BoundInterval:
    """The three compiled calls and the engine kernel of one walker core, bound to its arrays.

    Args:
        core: the :class:`~cilia_envs.envs.walker_core.WalkerCore` (its config, scene, maps,
            task, state and output arrays are read here, once).

    Attributes:
        calls: the scene's :class:`~.walker_interval.IntervalFunctions`.
        vibration_table: every map is a :class:`~cilia_envs.physics.vibration.VibrationMap`
            (the prepare computes drive and noise; else the core does, into :attr:`drive` and
            :attr:`noise`).
        consts, per_env, task_params: the tables of the calls (:data:`.walker_interval.CONSTANTS`,
            ``(B, N_PER_ENV)``, the task's :meth:`~cilia_envs.envs.tasks.Task.kernel_params`).
        kernel_drive, kernel_noise, kernel_force, kernel_torque, records, before: the engine's
            control buffers, its end-of-interval record and the pose at the start (written
            before they are read).
        terminated: ``(B,)`` bool, the finish's terminations (a diverged system).
        run_engine, prepare, finish, observe: the calls of one interval, in that order
            (the partials below say what each takes and returns); one Python call each.
    """

    def __init__(self, core: Any) -> None:
        cfg, n, dim = core.config, core.n_envs, core.dim
        self.calls = interval_functions(dim, core.task.code)
        self.vibration_table = all(type(m) is VibrationMap for m in core.maps)
        self.per_env = np.zeros((n, N_PER_ENV))
        if self.vibration_table:
            self.per_env[:, MAP_PARAMS] = [m.kernel_params() for m in core.maps]
        self.per_env[:, ROTATION_RATE] = core.rotation_rates
        self.consts = make_constants(
            gamma_max=cfg.gamma_max,
            force_max=cfg.force_max,
            torque_scale=cfg.torque_max * core.design.inertia,
            gamma_cost=cfg.gamma_cost,
            nudge_cost=cfg.nudge_cost,
            n_nudges=core.n_nudges,
            use_table=self.vibration_table,
            span=cfg.n_substeps * core.dt,
            n_task_obs=core.task.n_obs,
            control_dt=cfg.control_dt,
            score_floor=MODE_SCALE_FLOOR,
            enter=MODE_ENTER,
            leave=MODE_LEAVE,
            position_scale=core.position_scale,
            near_wall=core.near_wall_distance,
            dim=dim,
        )
        self.task_params = core.task.kernel_params(core)
        self.kernel_drive = np.zeros((n, 1))
        self.kernel_noise = np.zeros(n)
        self.kernel_force = np.zeros((n, dim))
        self.kernel_torque = np.zeros(n)
        self.records = np.zeros((n, 1, 3 if dim == 1 else 7))
        self.before = np.zeros((n, 3 if dim == 2 else 1))
        self.terminated = np.zeros(n, dtype=bool)
        state = core.state
        self._kernel_args = core.solid.bound_args(
            state,
            cfg.n_substeps,
            drive=self.kernel_drive,
            noise=self.kernel_noise,
            force=self.kernel_force,
            torque=self.kernel_torque,
            records=self.records,
        )
        #: Runs the engine's ``n_substeps`` steps on the core's state (no arguments).
        self.run_engine = functools.partial(core.solid.kernel, *self._kernel_args)
        self.prepare_args = PrepareArgs(
            y=state.y,
            before=self.before,
            per_env=self.per_env,
            consts=self.consts,
            out=core.outputs,
            kernel_drive=self.kernel_drive,
            kernel_noise=self.kernel_noise,
            kernel_force=self.kernel_force,
            kernel_torque=self.kernel_torque,
            status=state.status,
        )
        self.finish_args = FinishArgs(
            y=state.y,
            status=state.status,
            time=state.time,
            records=self.records,
            before=self.before,
            modes=core.modes,
            per_env=self.per_env,
            consts=self.consts,
            obs=core._obs,
            bounds=core._obs_bounds,
            trail=core.trail,
            task_params=self.task_params,
            task_state=core.task.state,
            terminated=self.terminated,
            all_rows=core._all,
            out=core.outputs,
        )
        self.observe_args = ObserveArgs(
            y=state.y,
            consts=self.consts,
            obs=core._obs,
            bounds=core._obs_bounds,
            task_params=self.task_params,
            task_state=core.task.state,
            out=core.outputs,
        )
        #: ``prepare(actions, active)``: the controls of the ``active`` rows; -1, or the flat
        #: index of a non-finite action entry (nothing is then written).
        self.prepare = functools.partial(self.calls.prepare, *self.prepare_args)
        #: ``finish(active)``: outputs, modes, trail, task and observation after the engine;
        #: returns how many sub-envs' tasks are due.
        self.finish = functools.partial(self.calls.finish, *self.finish_args)
        #: ``observe(rows)``: the compiled observation entries of ``rows`` (after a reset).
        self.observe = functools.partial(self.calls.observe, *self.observe_args)
        self._all = core._all
        self._n_actions = core.n_actions
        self._kernel = core.solid.kernel
        self._spec = functools.partial(
            compile_ahead.KernelSpec,
            walker_interval.__name__,
            "interval_functions",
            (dim, core.task.code),
        )

    def start_helper(self, early: Pending | None) -> Pending | None:
        """On a cold start, share the compilation with a helper process (``compile_ahead``).

        The helper (``early``, started while the scene was built) compiles the three calls,
        this process the kernel: in the arena the kernel is the larger share, so this split is
        the faster one (``docs/benchmarks.md``, "The kernel compiles in a helper process").
        The calls are compiled for the types a step passes (the actions as the action space's
        float32). Returns the helper to wait for before the first step, or None.
        """
        n = self._all.size
        every = np.ones(n, dtype=bool)
        actions = np.zeros((n, self._n_actions), np.float32)
        jobs = [
            (self._spec(attribute="observe"), (*self.observe_args, self._all)),
            (self._spec(attribute="prepare"), (*self.prepare_args, actions, every)),
            (self._spec(attribute="finish"), (*self.finish_args, every)),
        ]
        helper = compile_ahead.start(jobs, early)
        if helper is not None:
            compile_ahead.compile_now(self._kernel, self._kernel_args)
        return helper
