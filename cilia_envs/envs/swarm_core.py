"""The swarm's batched core: B vibrated disk arenas of W colliding ciliary walkers (Fig 6).

:class:`SwarmCore` is the arena core (:class:`~cilia_envs.envs.arena_core.ArenaCore`, the 2D
walker's) at W walkers per arena, with what the swarm envs add: its task descriptions
(:mod:`~cilia_envs.envs.swarm_task`), its observation (the base class
:class:`~cilia_envs.envs.swarm_observation.SwarmObservation`), ``step((B, W, A)) -> (B, W)``
rewards, and the interval's three calls fused into one compiled call where it can
(:mod:`cilia_envs.envs.swarm_interval`). Its frozen, validated configuration is
:class:`~cilia_envs.envs.swarm_config.SwarmConfig`. The PettingZoo env over one arena is
:class:`cilia_envs.envs.swarm_env.SwarmParallelEnv` (``swarm_v0``); the one-plate Gymnasium
env is :mod:`cilia_envs.envs.plate` (``CiliaSwarm-v0``).

It reuses the single-walker envs' pieces: the Gamma map (the 10x10 walker's
``VibrationMap.isotropic(spacing_cm=0.3)`` by default), the disk scene
(:class:`~cilia_envs.envs.arena.DiskScene`), the step-by-step mode classifier
(:func:`~cilia_envs.analysis.modes.next_mode`), the unit forces and the drawing
(:func:`~cilia_envs.rendering.draw_swarm`). The env docstring (:class:`SwarmParallelEnv`)
documents the spaces, rewards and physics.
"""

from __future__ import annotations

import functools
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.envs import swarm_interval as swarm_calls
from cilia_envs.envs.arena import DiskScene
from cilia_envs.envs.arena_core import ArenaCore
from cilia_envs.envs.interval_controls import prepare_function
from cilia_envs.envs.swarm_config import SwarmConfig
from cilia_envs.envs.swarm_interval import FusedInputs, in_target_rows, swarm_interval
from cilia_envs.envs.swarm_observation import SwarmObservation
from cilia_envs.envs.swarm_task import SWARM_TASKS, TARGET_MODES, SwarmNoTask
from cilia_envs.envs.walker_interval import IntervalFunctions, swarm_finish_function
from cilia_envs.physics.active_solid import PARALLEL_MIN_SYSTEMS
from cilia_envs.physics.vibration import GammaMap, default_map


class SwarmCore(DiskScene, SwarmObservation, ArenaCore):
    """B arenas of W walkers advanced together; arrays in, arrays out.

    Attributes (``(B, W, ...)`` arrays unless noted, updated by :meth:`step`):
        outputs: ``(B W,)`` records of the last interval, one per walker (row ``b W + w``), the
            walker envs' (:func:`~cilia_envs.envs.walker_interval.outputs_dtype`); every
            field is a ``(B, W, ...)`` view on the core, except:
        position: centre positions (``l0``); velocity: mean ``V_x, V_y, omega`` over the last
        interval (``V_ref``, rad per ``t0``); gamma, drive; modes (:class:`Mode` int8);
        contact (wall or walker force during the interval, the records' ``wall_contact``);
        diverged ``(B,)``; steps ``(B,)`` control intervals (both the arenas' first rows);
        decisions ``(B,)`` calls of :meth:`step` (env steps) since the reset; target ``(B,)``
        commanded mode index into :data:`TARGET_MODES` ("mode" task); target_fraction
        ``(B,)`` the last interval's fraction of walkers credited in the commanded mode (both
        views of the task's state, its ``(B,)``
        :data:`~cilia_envs.envs.swarm_task.ARENA_STATE` records); reward ``(B, W)`` of the
        last interval.
        task: the task (:mod:`~cilia_envs.envs.swarm_task`), spawned for the B arenas.
        mode_observer: the :class:`~cilia_envs.envs.mode_observation.ModeObserver` of the
        ``B W`` walkers (row ``b W + w``) with ``observe_mode`` and ``task="mode"``, else None.

    The arrays are updated in place (the compiled interval and the bound engine kernel hold
    them), so code that keeps one across steps must copy it.
    """

    #: What a saved state holds (:mod:`~cilia_envs.envs.state`): the arena core's (engine
    #: state, the task with its per-arena state that the views ``target``, ``target_fraction``
    #: read, mode observer, output records, modes, trail, met intervals) and the decision
    #: count. Not the constants and tables, nor the buffers each interval writes before it
    #: reads them (the engine's controls, records, the pose at its start) or the observation
    #: :meth:`observe` recomputes.
    STATE_FIELDS: ClassVar[tuple[str, ...]] = (*ArenaCore.STATE_FIELDS, "decisions")
    walker_axis: ClassVar[bool] = True
    CONSTANTS: ClassVar[np.dtype] = swarm_calls.CONSTANTS
    #: The views :meth:`_view_outputs` adds to the fields': of the records and the task state.
    UNBOUND: ClassVar[tuple[str, ...]] = ("contact", "target", "target_fraction")

    def __init__(self, config: SwarmConfig, n_arenas: int = 1) -> None:
        super().__init__(config, n_arenas, config.n_walkers, config.trail_length)

    def _make_task(self, n_envs: int) -> SwarmNoTask:
        """The config's task (:mod:`~cilia_envs.envs.swarm_task`), spawned for the arenas."""
        return SWARM_TASKS[self.config.task]().spawn(n_envs)

    def _scene_maps(self, n_envs: int) -> list[GammaMap]:
        """One map for every arena: the config's ``vibration``, else the design's preset."""
        cfg = self.config
        return [cfg.vibration if cfg.vibration is not None else default_map(self.design)] * n_envs

    def _set_up(self) -> None:
        """The swarm's own arrays: the decision count and the mode block's size."""
        #: entries of the mode block: the observer's, then the arena's credited fraction
        self.n_mode_obs = self.mode_observer.n_obs + 1 if self.mode_observer is not None else 0
        self._mode_start = 8 + 4 * self.config.neighbors
        self.decisions = np.zeros(self.n_envs, dtype=np.int64)
        self._every_arena = np.ones(self.n_envs, dtype=bool)

    def _interval_calls(self) -> tuple[IntervalFunctions, None]:
        """The swarm's copies of the one prepare and the one finish (no helper)."""
        return IntervalFunctions(
            prepare_function(2, swarm=True), swarm_finish_function(), None
        ), None

    def _scene_constants(self) -> dict[str, Any]:
        """The swarm's fields of its constants record (:data:`.swarm_interval.CONSTANTS`)."""
        cfg = self.config
        return {
            "n_walkers": self.n_walkers,
            "shared_plate": cfg.shared_plate,
            "n_mode_obs": self.n_mode_obs,
            "neighbors": cfg.neighbors,
        }

    def _view_outputs(self) -> None:
        """The fields' ``(B, W, ...)`` views, ``contact``, and ``(B,)`` ones for the arena's.

        ``diverged`` and ``steps`` are every arena's first row (the finish writes the arena's
        value on each of its rows); ``target`` and ``target_fraction`` the fields of the
        task's state.
        """
        super()._view_outputs()
        self.contact = self.wall_contact
        self.diverged = self.diverged[:, 0]
        self.steps = self.steps[:, 0]
        self.target = self.task.state["target"]
        self.target_fraction = self.task.state["fraction"]

    def _bind(self) -> None:
        """The arena core's binding; with a VibrationMap and a serial kernel, one fused call.

        The three calls then run as one (:attr:`_fused`,
        :func:`~.swarm_interval.swarm_interval`), which takes the bound finish's own arrays
        (:class:`~.swarm_interval.FusedInputs`), then the bound kernel's.
        """
        super()._bind()
        bound = self._bound
        if bound.vibration_table and self.n_envs < PARALLEL_MIN_SYSTEMS:
            fused = swarm_interval(self.solid.params.scheme, self.solid.unit_mix)
            own = [getattr(bound.finish_args, name) for name in FusedInputs._fields]
            self._fused = functools.partial(fused, *own, *bound.kernel_args)

    @property
    def n_arenas(self) -> int:
        """Arenas of the core: its sub-envs (:attr:`n_envs`)."""
        return self.n_envs

    @property
    def vibration(self) -> GammaMap:
        """The one Gamma map of every arena."""
        return self.maps[0]

    @property
    def omega_v(self) -> float:
        """The arenas' vortex rotation rate ``omega_v`` (the mode scores' scale, rad per t0)."""
        return float(self.rotation_rates[0])

    # -- episodes ------------------------------------------------------------------------------
    def reset_arenas(
        self, indices: NDArray[np.intp], rngs: list[np.random.Generator], target: str | None
    ) -> None:
        """New episodes in ``indices``, each drawing from its generator (placement, noise, task).

        ``target`` fixes the commanded mode (a :data:`TARGET_MODES` name); None keeps the one
        drawn (the task's reset draws it either way).
        """
        indices = np.asarray(indices, dtype=np.intp)
        self._restart(indices, rngs)
        if target is not None:
            self.target[indices] = TARGET_MODES.index(target)
        self.decisions[indices] = 0
        self._met_intervals[indices] = 0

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
        if actions.shape != (self.n_envs, self.n_walkers, self.n_actions):
            raise ValueError(
                f"actions must have shape {(self.n_envs, self.n_walkers, self.n_actions)}, "
                f"got {actions.shape}"
            )
        live = self._every_arena if active is None else np.asarray(active, dtype=bool)
        reward, _ = self._decide(actions, live)
        self.decisions[live] += 1
        return reward

    @property
    def met_intervals(self) -> NDArray[np.int64]:
        """``(B, W)`` intervals of the last decision each walker was credited in (a copy).

        Credited in the commanded mode, :meth:`in_target`; counted with ``decision_steps >
        1`` (the env's ``info["met_intervals"]``, :meth:`ArenaCore._decide
        <cilia_envs.envs.arena_core.ArenaCore._decide>`).
        """
        return self._met_intervals.copy()

    def _interval(
        self, actions: NDArray[np.float64], active: NDArray[np.bool_], count_met: bool = False
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_] | None]:
        """One control interval of the ``active`` arenas (checked ``(B, W, A)`` actions).

        ``(reward, terminated, met)``: the ``(B, W)`` rewards, the finish's ``(B,)``
        terminations (a diverged arena) and, with ``count_met``, :meth:`in_target`.
        """
        by_row = actions.reshape(-1, self.n_actions)  # the prepare's (B W, A) rows
        self._run_interval(by_row, active)
        self._observe_mode(by_row, active)
        return self.reward, self._bound.terminated, self.in_target() if count_met else None

    def _not_finite(self, bad: int, actions: NDArray[np.float64]) -> ValueError:
        """The walker (and arena) whose action has the non-finite entry ``bad``."""
        row = bad // self.n_actions
        b, w = divmod(row, self.n_walkers)
        return ValueError(
            f"action of walker_{w} (arena {b}) must be finite, got {actions[row].tolist()}"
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
