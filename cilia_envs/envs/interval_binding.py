"""A core's interval bound to its arrays: prepare the controls, run the engine, finish.

:class:`BoundInterval` is what the arena core (:class:`~cilia_envs.envs.arena_core.ArenaCore`:
the walker cores at W = 1 walker per sub-env, the swarm's at W walkers per arena) binds and
calls per control interval: the pipeline every walker scene shares. It
holds the scene's compiled calls (:class:`~.walker_interval.IntervalFunctions`, copies of the
one prepare and the one finish) with the core's arrays bound by name
(:class:`~.interval_controls.PrepareArgs`, :class:`~.walker_interval.FinishArgs`,
:class:`~.walker_interval.ObserveArgs`), the engine kernel bound to the state and the control
buffers, and the tables those calls read (the constants, the per-row map parameters, the
task's parameters). The core owns the state, the outputs, the observation and the trail; this
object owns only what an interval writes before it reads it, so it is rebuilt, not saved
(:mod:`~cilia_envs.envs.state`, pickling).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from cilia_envs.envs import walker_interval
from cilia_envs.envs.interval_controls import PrepareArgs
from cilia_envs.envs.walker_interval import (
    MAP_PARAMS,
    N_PER_ENV,
    ROTATION_RATE,
    FinishArgs,
    IntervalFunctions,
    ObserveArgs,
)
from cilia_envs.physics import compile_ahead
from cilia_envs.physics.compile_ahead import Pending


class BoundInterval:
    """The compiled calls and the engine kernel of one core, bound to its arrays.

    Sub-env ``b`` is engine rows ``b W .. b W + W - 1`` (``W = n_walkers``); the core's
    ``outputs``, ``modes`` and ``trail`` have a row per walker (``modes`` and ``trail`` are
    read as ``(B W,)`` and ``(B W, L, dim)`` views).

    Args:
        core: the core; read once: ``n_envs``, ``dim``, ``maps`` and ``rotation_rates`` (one
            per sub-env), ``config.n_substeps``, ``state``, ``solid``, ``outputs``, ``modes``,
            ``trail``.
        calls: the scene's compiled calls (``observe`` None: the core observes on its own).
        consts: the calls' constants record (the walker's
            :data:`~.walker_interval.CONSTANTS`, or the swarm's).
        task_params, task_state: the task's parameter record and per-sub-env state.
        obs, bounds: the observation the finish writes and its ``(2, n)`` bounds.
        n_walkers: walkers per sub-env (the swarm's arenas; 1 for the walker envs).
        helper_key: the :func:`~.walker_interval.interval_functions` arguments ``calls`` came
            from, for :meth:`start_helper` (None: no helper).

    Attributes:
        vibration_table: the constants' ``use_table``, every map is a
            :class:`~cilia_envs.physics.vibration.VibrationMap` (the prepare computes drive
            and noise; else the core does, into :attr:`kernel_drive` and
            :attr:`kernel_noise`; the per-row map table is then left at 0).
        consts, per_env, task_params: the tables of the calls (``(B W, N_PER_ENV)`` per row).
        kernel_drive, kernel_noise, kernel_force, kernel_torque, records, before: the engine's
            control buffers, its end-of-interval record and the pose at the start (written
            before they are read).
        terminated: ``(B,)`` bool, the finish's terminations (a diverged system).
        kernel_args, prepare_args, finish_args, observe_args: the bound arguments (the
            kernel's ``Advance1DArgs`` / ``Advance2DArgs`` record and the bundles), for a
            core that fuses the calls (the swarm's one-call interval).
        run_engine, prepare, finish, observe: the calls of one interval (the partials below
            say what each takes and returns); one Python call each.
    """

    def __init__(
        self,
        core: Any,
        calls: IntervalFunctions,
        consts: np.ndarray,
        task_params: np.ndarray,
        task_state: np.ndarray,
        obs: np.ndarray,
        bounds: np.ndarray,
        n_walkers: int = 1,
        helper_key: tuple[int, int] | None = None,
    ) -> None:
        n, dim = core.n_envs, core.dim
        rows = n * n_walkers
        self.calls = calls
        self.consts = consts
        self.task_params = task_params
        self.vibration_table = bool(consts[0]["use_table"])
        per_env = np.zeros((n, N_PER_ENV))
        if self.vibration_table:
            per_env[:, MAP_PARAMS] = [m.kernel_params() for m in core.maps]
        per_env[:, ROTATION_RATE] = core.rotation_rates
        self.per_env = np.repeat(per_env, n_walkers, axis=0)
        self.kernel_drive = np.zeros((rows, 1))
        self.kernel_noise = np.zeros(rows)
        self.kernel_force = np.zeros((rows, dim))
        self.kernel_torque = np.zeros(rows)
        self.records = np.zeros((rows, 1, 3 if dim == 1 else 7))
        self.before = np.zeros((rows, 3 if dim == 2 else 1))
        self.terminated = np.zeros(n, dtype=bool)
        self._all = np.arange(n)
        state = core.state
        self.kernel_args = core.solid.bound_args(
            state,
            core.config.n_substeps,
            drive=self.kernel_drive,
            noise=self.kernel_noise,
            force=self.kernel_force,
            torque=self.kernel_torque,
            records=self.records,
        )
        #: Runs the engine's ``n_substeps`` steps on the core's state (no arguments).
        self.run_engine = functools.partial(core.solid.kernel, *self.kernel_args)
        self.prepare_args = PrepareArgs(
            y=state.y,
            before=self.before,
            per_env=self.per_env,
            consts=consts,
            out=core.outputs,
            kernel_drive=self.kernel_drive,
            kernel_noise=self.kernel_noise,
            kernel_force=self.kernel_force,
            kernel_torque=self.kernel_torque,
            status=state.status,
        )
        trail = core.trail
        self.finish_args = FinishArgs(
            y=state.y,
            status=state.status,
            time=state.time,
            records=self.records,
            before=self.before,
            modes=core.modes.reshape(rows),
            per_env=self.per_env,
            consts=consts,
            obs=obs,
            bounds=bounds,
            trail=trail.reshape(rows, *trail.shape[trail.ndim - 2 :]),
            task_params=task_params,
            task_state=task_state,
            terminated=self.terminated,
            all_rows=self._all,
            out=core.outputs,
        )
        #: ``prepare(actions, active)``: the controls of the ``active`` sub-envs (``(B W, A)``
        #: actions); -1, or the flat index of a non-finite action entry (nothing is written).
        self.prepare = functools.partial(calls.prepare, *self.prepare_args)
        #: ``finish(active)``: outputs, modes, trail, task and observation after the engine;
        #: returns how many sub-envs' tasks are due.
        self.finish = functools.partial(calls.finish, *self.finish_args)
        self.observe_args = ObserveArgs(
            y=state.y,
            consts=consts,
            obs=obs,
            bounds=bounds,
            task_params=task_params,
            task_state=task_state,
            out=core.outputs,
        )
        #: ``observe(rows)``: the compiled observation entries of ``rows`` (after a reset).
        self.observe = (
            None if calls.observe is None else functools.partial(calls.observe, *self.observe_args)
        )
        self._n_actions = core.n_actions
        self._kernel = core.solid.kernel
        self._spec = None
        if helper_key is not None:
            self._spec = functools.partial(
                compile_ahead.KernelSpec,
                walker_interval.__name__,
                "interval_functions",
                helper_key,
            )

    def start_helper(self, early: Pending | None) -> Pending | None:
        """On a cold start, share the compilation with a helper process (``compile_ahead``).

        The helper (``early``, started while the scene was built) compiles the three calls,
        this process the kernel: in the arena the kernel is the larger share, so this split is
        the faster one (``docs/benchmarks.md``, "The kernel compiles in a helper process").
        The calls are compiled for the types a step passes (the actions as the action space's
        float32). Returns the helper to wait for before the first step, or None (also without
        a ``helper_key``).
        """
        if self._spec is None:
            return None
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
            compile_ahead.compile_now(self._kernel, self.kernel_args)
        return helper
