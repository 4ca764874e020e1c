"""CiliaSwarm-v0: one vibrated plate under many walkers, one agent setting its Gamma (Fig 6).

The single-agent counterpart of ``swarm_v0``: the arena of the paper's Fig 6, where every
walker stands on the same plate and one Gamma drives them all. :class:`PlateCore` is an
:class:`~cilia_envs.envs.interface.EnvCore` over a
:class:`~cilia_envs.envs.swarm_core.SwarmCore` of B arenas (the physics, the mode classifier
and the drawing are the swarm's, not copied): it broadcasts the one action to every walker of
an arena, summarises the arena into a fixed-size, permutation-invariant observation and runs
its task (:class:`~cilia_envs.envs.plate_task.SpinFractionTask`, the commanded spinning
fraction, or none) as the walker cores run theirs. The single env
(:class:`CiliaSwarmEnv`) and the native vector env (:class:`CiliaSwarmVectorEnv`) are the
walker envs' adapters (:mod:`~cilia_envs.envs.adapters`) over that core, so the SB3 adapter
(:func:`~cilia_envs.envs.sb3.make_sb3_vec_env`) takes ``"CiliaSwarm-v0"`` as it takes the
walker envs. The configuration is :class:`~cilia_envs.envs.plate_config.SwarmPlateConfig`, the
arena's summary :func:`~cilia_envs.envs.plate_summary.plate_summary`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import MODE_SCALE_FLOOR, motion_scores_rows
from cilia_envs.envs.adapters import CoreEnv, CoreVectorEnv
from cilia_envs.envs.controls import gamma_cost, nudge_cost
from cilia_envs.envs.decisions import hold_decision
from cilia_envs.envs.interface import EnvCore
from cilia_envs.envs.mode_observation import AVERAGE_TAUS_S, CLOCK_CAP_S
from cilia_envs.envs.motions import Motion, motion_of
from cilia_envs.envs.plate_config import SwarmPlateConfig
from cilia_envs.envs.plate_summary import BAND_OBS, SCORE_CAP, SUMMARY, plate_summary
from cilia_envs.envs.plate_task import SpinFractionTask
from cilia_envs.envs.swarm_core import SwarmCore
from cilia_envs.envs.task_rules import credited_modes


class PlateCore(EnvCore):
    """B arenas of W walkers on B plates (one Gamma per arena): the EnvCore of CiliaSwarm-v0.

    Attributes (besides :class:`~cilia_envs.envs.interface.EnvCore`'s; ``(B,)`` unless noted):
        swarm: the :class:`~cilia_envs.envs.swarm_core.SwarmCore` that owns the physics and the
            modes.
        summary: ``(B, 10)`` the last interval's :func:`plate_summary`.
        task: the config's :meth:`~.plate_config.SwarmPlateConfig.make_task`, spawned for B
            arenas (the command, its clocks and the band flag are its state).
        spin_fraction: the last interval's credited spinning fraction (the task's ``f``).
        band_held_s, spin_average: the observed band clock and 1 s / 5 s averages of ``f``.
    """

    #: What a saved state holds (:mod:`~cilia_envs.envs.state`): the swarm core and the task
    #: (by their own ``STATE_FIELDS``), the arenas' generators, the last interval's outputs and
    #: summary, the band clock, the spin averages and the last decision's reward and met
    #: intervals. Not the constants, nor ``displacement``, ``modes`` and ``wall_contact``,
    #: which this core never writes.
    STATE_FIELDS: ClassVar[tuple[str, ...]] = (
        "swarm",
        "task",
        "rngs",
        "position",
        "gamma",
        "time_s",
        "steps",
        "diverged",
        "summary",
        "spin_fraction",
        "reward",
        "driven",
        "band_held_s",
        "spin_average",
        "met_intervals",
    )

    def __init__(self, config: SwarmPlateConfig, n_envs: int = 1, render: bool = False) -> None:
        self.config = cfg = config
        self.n_envs = B = int(n_envs)
        if B < 1:
            raise ValueError(f"num_envs must be >= 1, got {n_envs!r}")
        self.swarm = SwarmCore(cfg.swarm_config(render), B)
        self.n_walkers = cfg.n_walkers
        self.n_actions = 4 if cfg.nudges else 1
        self.gamma_levels = np.array(cfg.gamma_levels or (), dtype=np.float64)
        self.task = cfg.make_task().spawn(B)
        commanded = isinstance(self.task, SpinFractionTask)
        self.observes_band = commanded and cfg.observe_mode
        self.n_task_obs = self.task.n_obs + len(BAND_OBS) * self.observes_band
        self._allocate_outputs(B, 2)
        self.summary = np.zeros((B, len(SUMMARY) - 1))
        self.spin_fraction = np.zeros(B)
        self.reward = np.zeros(B)
        self.driven = np.zeros(B, dtype=bool)
        self.band_held_s = np.zeros(B)
        self.spin_average = np.zeros((B, len(AVERAGE_TAUS_S)))
        self.met_intervals = np.zeros(B, dtype=np.int64)
        self._alpha = np.array([1.0 - math.exp(-cfg.control_dt / tau) for tau in AVERAGE_TAUS_S])
        self._bounds = self._make_bounds()

    # -- EnvCore interface ---------------------------------------------------------------------
    @property
    def position_limit(self) -> float:
        """The ring's radius (``l0``)."""
        return self.swarm.boundary.radius

    def _make_bounds(self) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        low = [0.0, 0.0, 0.0, -1.0] + [0.0] * 7 + [0.0] * self.n_task_obs
        high = [1.0] * 4 + [SCORE_CAP, SCORE_CAP] + [1.0] * 5 + [1.0] * self.n_task_obs
        return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)

    def observation_bounds(self) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """``(low, high)`` of one arena's observation (the env docstring's table)."""
        return self._bounds

    def reset_envs(self, indices: NDArray[np.intp], rngs: Sequence[np.random.Generator]) -> None:
        """New episodes in ``indices``: placement and noise (the swarm's), then the task."""
        indices = np.asarray(indices, dtype=np.intp)
        self.swarm.reset_arenas(indices, list(rngs), None)
        for b, rng in zip(indices, rngs, strict=True):
            self.rngs[b] = rng
            self.task.reset(int(b), rng, self)
        self.steps[indices] = 0
        self.time_s[indices] = 0.0
        self.gamma[indices] = 0.0
        self.diverged[indices] = False
        self.reward[indices] = 0.0
        self.band_held_s[indices] = 0.0
        self.spin_average[indices] = 0.0
        self.met_intervals[indices] = 0
        self._summarise(indices)

    def step(
        self, actions: NDArray[np.float64], active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """One decision (``decision_steps`` intervals) of every arena; rewards and terminations.

        Each interval is rewarded by the task (the command in force during it; a due command
        changes after it, only in ``active`` arenas, which alone draw from their generators),
        less the Gamma and nudge costs if the task is ``charged``. A decision's reward is the
        mean (or the sum) of its intervals'; an arena whose engine diverges ends its decision.
        """
        actions = np.asarray(actions, dtype=np.float64)
        if not np.all(np.isfinite(actions)):
            raise ValueError(f"action must be finite, got {actions.tolist()}")
        actions = np.clip(actions, -1.0, 1.0)
        cfg = self.config
        self.reward, terminated, self.met_intervals = hold_decision(
            lambda live: self._interval(actions, live),
            np.asarray(active, dtype=bool),
            cfg.decision_steps,
            cfg.decision_reward,
        )
        return self.reward, terminated

    def _interval(
        self, actions: NDArray[np.float64], active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        """One control interval of the ``active`` arenas (:data:`.decisions.Interval`).

        The actions are checked and clipped; ``met`` is the task's ``in_band`` (None without a
        command). The other arenas are held
        (:meth:`SwarmCore.step <cilia_envs.envs.swarm_core.SwarmCore.step>`): what is computed
        here from the swarm's outputs is unchanged for them, the clocks and averages are kept.
        """
        cfg = self.config
        W = self.n_walkers
        self.swarm.step(np.repeat(actions[:, None, :], W, axis=1), active)
        self.steps = self.swarm.steps.copy()
        self.time_s = self.steps * cfg.control_dt
        self.gamma = self.swarm.gamma[:, 0].copy()
        self.diverged = self.swarm.diverged.copy()
        self._summarise(np.flatnonzero(active))
        sample = np.nan_to_num(self.spin_fraction)[:, None]
        self.spin_average += np.where(
            active[:, None], self._alpha * (sample - self.spin_average), 0.0
        )
        was_in_band = self._in_band()
        gain, _ = self.task.step(self, active)
        in_band = self._in_band()
        dt = cfg.control_dt
        held = np.where(in_band == was_in_band, self.band_held_s + dt, dt)
        self.band_held_s = np.where(active, held, self.band_held_s)
        reward = gain
        if self.task.charged:
            cost = gamma_cost(self.gamma, cfg.gamma_max, cfg.gamma_cost)
            if cfg.nudges:
                cost = cost + nudge_cost(np.sum(actions[:, 1:] ** 2, axis=1), 3, cfg.nudge_cost)
            reward = np.where(active, gain - cost, 0.0)
        met = in_band if isinstance(self.task, SpinFractionTask) else None
        return reward, self.diverged.copy(), met

    def _in_band(self) -> NDArray[np.bool_]:
        """``(B,)`` the task's band flag (False without a command)."""
        task = self.task
        return task.in_band if isinstance(task, SpinFractionTask) else np.zeros(self.n_envs, bool)

    def _summarise(self, indices: NDArray[np.intp]) -> None:
        """Recompute the summary of arenas ``indices`` from the swarm's current outputs."""
        swarm = self.swarm
        speed, omega = motion_scores_rows(
            swarm.velocity.reshape(-1, 3),
            swarm.drive.reshape(-1).astype(np.float64),
            float(swarm.omega_v),
            MODE_SCALE_FLOOR,
        )
        shape = (self.n_envs, self.n_walkers)
        summary = plate_summary(
            swarm.modes,
            speed.reshape(shape),
            omega.reshape(shape),
            swarm.velocity,
            swarm.position,
            swarm.boundary.radius,
            swarm.contact,
        )
        self.summary[indices] = summary[indices]
        driven = swarm.drive[indices] > 0.0
        credited = credited_modes(swarm.modes[indices], driven)
        spinning = motion_of(credited) == Motion.SPIN
        self.spin_fraction[indices] = spinning.mean(axis=1)
        self.driven[indices] = driven.any(axis=1)
        self.position[indices] = swarm.position[indices].mean(axis=1)

    def observe(self) -> NDArray[np.float32]:
        """``(B, 11 + task)`` float32: :data:`SUMMARY`, then the task's :data:`TASK_OBS`."""
        cfg = self.config
        parts = [
            self.summary,
            (self.gamma / cfg.gamma_max)[:, None],
            self.task.observe(self.n_envs),
        ]
        if self.observes_band:
            clock = np.minimum(self.band_held_s, CLOCK_CAP_S) / CLOCK_CAP_S
            parts += [
                self.spin_fraction[:, None],
                self._in_band()[:, None].astype(np.float64),
                clock[:, None],
                self.spin_average,
            ]
        low, high = self._bounds
        obs = np.concatenate(parts, axis=1)
        return np.clip(np.nan_to_num(obs), low, high).astype(np.float32)

    def infos(self) -> dict[str, NDArray[Any]]:
        """Per-arena info arrays: the env docstring's ``info`` keys."""
        out = {
            "gamma": self.gamma.copy(),
            "spin_fraction": self.spin_fraction.copy(),
            "time": self.time_s.astype(np.float64),
            "diverged": self.diverged.copy(),
            "driven": self.driven.copy(),
        }
        out.update(self.task.info())
        if isinstance(self.task, SpinFractionTask) and self.config.decision_steps > 1:
            out["met_intervals"] = self.met_intervals.copy()
        return out

    def draw(self, b: int) -> NDArray[np.uint8]:
        """RGB frame of arena ``b``: swarm_v0's drawing and HUD, with this task's command.

        The HUD's command is the commanded spinning fraction (``spin fraction 0.30``) with
        the spin_fraction task, none with ``task="none"``
        (:meth:`~cilia_envs.envs.swarm_observation.SwarmObservation.draw`).
        """
        commanded = None
        if isinstance(self.task, SpinFractionTask):
            commanded = f"spin fraction {self.task.command[b]:.2f}"
        return self.swarm.draw(b, commanded=commanded)


class CiliaSwarmEnv(CoreEnv):
    """Many ciliary walkers on one vibrated plate; the agent sets the plate's Gamma.

    ## Description
    The experiment of the paper's Fig 6 (Mohanty, Baconnier et al., *Multimodal motion and
    behavior switching of multistable ciliary walkers*) as a single-agent control problem:
    ``n_walkers`` (default 10) isotropic 10x10 walkers in a 36 cm disk arena all stand on
    **the same plate**, so one Gamma drives them all; what differs between walkers is what
    collisions with the wall and with each other do to them. The agent sets the plate's Gamma
    every control interval (with ``nudges=True`` also one gentle body force and torque, the
    same for every walker: a plate tilt and twist) to hold the **fraction of walkers
    spinning** at a commanded level that changes during the episode. The physics, the mode
    classifier and the drawing are swarm_v0's (:class:`~cilia_envs.envs.swarm_core.SwarmCore`,
    built with ``shared_plate=True``); this env only maps the action, summarises the arena and
    runs the task.

    ## Action Space
    ``Box(-1, 1, (1,) or (4,), float32)``; values outside [-1, 1] are clipped, NaN or a wrong
    shape raise ``ValueError``. Every walker gets the same controls. With
    ``gamma_levels=(g_1, ..., g_k)`` the action is ``Discrete(k)`` (Gamma ``g_i``; not with
    nudges) and ``decision_steps=k`` holds each action k intervals in one call, rewarded by the
    mean (``decision_reward="sum"``: the sum) of theirs (:mod:`~cilia_envs.envs.decisions`;
    ``max_episode_steps`` then counts decisions: 200 for the registered 200 s at k = 10).

    | Index | Action                    | Mapping                           | Unit               |
    |-------|---------------------------|-----------------------------------|--------------------|
    | 0     | the plate's Gamma         | ``Gamma = gamma_max (a + 1) / 2`` | -                  |
    | 1, 2  | global force x, y (nudges)| ``F = force_max a``               | ``gamma V_ref``    |
    | 3     | global torque (nudges)    | ``T_ext = torque_max I a``        | ``gamma V_ref l0`` |

    ## Observation Space
    ``Box(float32)`` of fixed size, whatever ``n_walkers``: summaries over the walkers of the
    last control interval (what a camera over the plate gives), each invariant under a
    permutation of the walkers.

    | Index | Observation                                                          | Min | Max |
    |-------|----------------------------------------------------------------------|-----|-----|
    | 0     | fraction of walkers spinning (ROTATION_CW or ROTATION_CCW)           | 0   | 1   |
    | 1     | fraction translating                                                 | 0   | 1   |
    | 2     | fraction static                                                      | 0   | 1   |
    | 3     | chirality ``(n_ccw - n_cw) / n``                                     | -1  | 1   |
    | 4     | mean of ``min(|omega| / (v_ref omega_v), 3)`` (the classifier's spin score) | 0 | 3 |
    | 5     | mean of ``min(|V| / v_ref, 3)`` (its translation score)              | 0   | 3   |
    | 6     | polar order ``|mean_i V_i / |V_i||``                                 | 0   | 1   |
    | 7     | mean ``r_i / R`` (R: the arena's ring)                               | 0   | 1   |
    | 8     | standard deviation of ``r_i / R``                                    | 0   | 1   |
    | 9     | fraction of walkers touching the wall or another walker             | 0   | 1   |
    | 10    | the last interval's ``Gamma / gamma_max``                            | 0   | 1   |
    | 11    | spin_fraction task: commanded fraction                               | 0   | 1   |
    | 12    | spin_fraction task: time since the command changed / ``hold_max_s`` (capped) | 0 | 1 |
    | 13    | ``observe_mode``: the *driven* spinning fraction ``f`` the reward reads  | 0   | 1   |
    | 14    | ``observe_mode``: in the band, ``|f - c| <= band`` (0 or 1)              | 0   | 1   |
    | 15    | ``observe_mode``: how long entry 14 has held, / 30 s (capped)           | 0   | 1   |
    | 16, 17 | ``observe_mode``: ``f`` averaged over the last 1 s and 5 s (exponential) | 0 | 1   |

    ``v_ref = max(a(Gamma), 0.1)`` and ``omega_v`` (the vortex rate) are the mode classifier's
    scales. Why summaries and not a sorted or padded list of poses: the task is a function of
    the count of spinning walkers, one Gamma acts on all walkers alike, and a walker's mode
    changes at collisions, so the fractions (0–3), the scores they are thresholded from (4, 5)
    and the collision-rate proxies (order 6, radial distribution 7–8, contacts 9) are what the
    controller can use; they are exactly permutation-invariant and continuous, whereas a list
    sorted by any key jumps when two walkers swap rank and a padded list ties the policy to
    one ``n``. A policy trained here runs at any ``n_walkers``.

    ## Rewards
    ``task="spin_fraction"`` (default): a commanded fraction ``c`` is drawn from
    ``command_levels`` (default 0.1, 0.3, 0.5) at reset and changes to another level after
    ``hold_min_s``–``hold_max_s`` (default 50–100 s, uniform). Each interval gives
    ``1[|f - c| <= band] - gamma_cost Gamma / gamma_max - nudge_cost mean(a_nudge^2)``
    (``reward="band"``, the default since 0.3: the time-at-level the evaluation counts,
    ``info["in_band"]``, band 0.1 = one walker of ten) or ``-|f - c|`` minus the costs
    (``reward="distance"``, 0.2's: on it the shake-while-off-band rule ties a constant Gamma,
    0.181 against 0.183 mean ``|f - c|``, although it leads in the band 0.547 against 0.465).
    ``f`` is the fraction of walkers spinning at the end of the interval *while driven*
    (``info["spin_fraction"]``, observation 13; below the map's onset, Gamma <= 1, the walkers
    only coast and none counts, :func:`~cilia_envs.envs.task_rules.credited_mode`; observation 0 is
    the classifier's label, which a pause keeps), ``c`` the command in force during it (the
    command drawn at the end of an interval is observed before the next).
    ``task="none"``: 0 (passive runs, for statistics).

    ## Starting State
    swarm_v0's: walkers at rest on random sites of a lattice inside the arena, ``phi = 0``,
    cilia angles uniform in [0, 2 pi) (``init="aligned"`` / ``"vortex"``: all translating /
    spinning), Gamma = 0. Too many walkers for the arena raise ``ValueError``.

    ## Episode End
    Truncation after 2000 steps (200 s; registered ``max_episode_steps``), about two to three
    commands. Termination only if the engine detects a numerical divergence
    (``info["diverged"]``).

    ## Arguments
    ``gym.make("CiliaSwarm-v0", **kwargs)``; each kwarg is a field of
    :class:`SwarmPlateConfig`, an unknown name raises ``TypeError`` and an out-of-range value
    ``ValueError`` naming the field:

    | Argument | Default | Meaning |
    |----------|---------|---------|
    | ``n_walkers`` | 10 | walkers on the plate |
    | ``design`` | ``"square10"`` | walker design |
    | ``arena_radius_cm`` | 18.0 | arena radius (cm) |
    | ``gamma_max`` | 6.0 | Gamma at ``action[0] = 1`` |
    | ``nudges`` | False | add a global force and torque |
    | ``force_max`` / ``torque_max`` | 0.5 / 1.0 | nudge bounds |
    | ``control_dt`` / ``physics_dt`` | 0.1 s / 0.005 s | control interval / engine step |
    | ``scheme`` | ``"symplectic"`` | engine scheme (``"euler"``, ``"heun"``, ``"symplectic"``) |
    | ``init`` | ``"random"`` | ``"random"``, ``"aligned"``, ``"vortex"`` |
    | ``vibration`` | ``VibrationMap.isotropic(0.3)`` | the Gamma map |
    | ``trail_length`` | 50 | rendered trail (steps; kept only with a ``render_mode``) |
    | ``task`` | ``"spin_fraction"`` | ``"spin_fraction"`` or ``"none"`` |
    | ``command_levels`` | (0.1, 0.3, 0.5) | commanded fractions |
    | ``hold_min_s`` / ``hold_max_s`` | 50 / 100 | command duration range (s) |
    | ``band`` | 0.1 | at-level tolerance on the fraction |
    | ``gamma_cost`` / ``nudge_cost`` | 0.01 / 0.05 | reward costs |

    | ``reward`` | ``"band"`` | ``"band"`` or ``"distance"`` (the Rewards) |
    | ``observe_mode`` | True | append entries 13-17 |
    | ``gamma_levels`` | None | Gamma values of a ``Discrete`` action |
    | ``decision_steps`` / ``decision_reward`` | 1 / ``"mean"`` | intervals per step, their reward |

    ``info``: ``gamma``, ``spin_fraction``, ``time`` (s), ``diverged``, ``driven``, and for the
    spin_fraction task ``commanded_fraction``, ``in_band`` (with ``decision_steps > 1`` also
    ``met_intervals``, the decision's intervals in the band). ``env.unwrapped.core.swarm`` is
    the :class:`~cilia_envs.envs.swarm_core.SwarmCore` (each walker's ``modes``, ``position``,
    ``velocity``).

    ## Vectorized environment
    ``gym.make_vec("CiliaSwarm-v0", num_envs=8, vectorization_mode="vector_entry_point")``
    gives :class:`CiliaSwarmVectorEnv`: the 8 arenas are the batch of one swarm core, so all
    80 walkers advance in one compiled engine call per step; autoreset modes next-step
    (default), same-step and disabled, as the walker envs. Sub-env b seeded ``s`` replays this
    env seeded ``s + b``. ``cilia_envs.envs.sb3.make_sb3_vec_env("CiliaSwarm-v0", ...)`` is the
    SB3 ``VecEnv``. From 4 arenas the engine runs them on numba's threads, which sleep when out
    of work (:mod:`cilia_envs.physics.threads`; the same bits with one thread or several).

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` returns a 500 x 500 RGB frame of the arena from
    above, swarm_v0's (the walkers' bodies, their cilia as arrows coloured by the force's
    direction, the trails); ``"human"`` shows the same frames in a matplotlib window after
    each ``reset`` and ``step``; the vector env renders ``rgb_array`` only, one frame per
    sub-env. A HUD in the top-left corner gives the plate's ``Gamma``, ``t`` (simulated s),
    one ``mode`` line per mode present with its walker count (``6 translation``,
    ``3 rotation ccw``) and, for the spin_fraction task, the ``command``
    (``spin fraction 0.30``). Without a ``render_mode`` nothing is drawn (no trail is kept)
    and ``render()`` warns and returns None.

    ## Saving and restoring
    ``get_state()`` gives a picklable, versioned ``EnvState`` (the swarm core and its engine
    state with the walkers' noise streams, the plate's command and outputs, the seeded
    generators; the vector env's autoreset flags too); ``set_state(state)`` restores it into an
    env made with the same arguments, and the same actions then replay bit for bit
    (``docs/saving.md``).

    ## Physics
    swarm_v0's (:class:`~cilia_envs.envs.swarm_env.SwarmParallelEnv`): Eqs. (rigid_2D) of the SI per
    walker with the ring's pinned WCA particles and WCA contacts between units of different
    walkers, symplectic Euler at ``dt = physics_dt / t0`` (5 ms = 0.018 ``t0``), every walker
    driven by the same ``a(Gamma)`` and noise ``D_e(Gamma)`` of the isotropic Gamma map. The
    mode of each walker is CiliaWalker2D-v0's step-by-step classifier on its interval
    velocities.

    ## Deviations from the paper
    - The paper's Fig 6 is passive (Gamma fixed at 1.5); the commanded spinning fraction is a
      control task built on it.
    - The global nudge has no counterpart in the experiment (a tilted or twisted plate).
    - swarm_v0's: no measured walker-walker law (units repel by the ring's WCA law), and the
      Gamma map is the envs' calibrated power law.

    ## Version History
    - v0 (0.3, later): the command is the one scheduler's of every commanding task
      (:class:`~cilia_envs.envs.commands.CommandSchedule`): a hold is drawn in seconds and the
      next change falls a hold after the last one was due (was: a whole number of intervals,
      counted from the interval that made the change), and a change to another level is the
      cyclic shift (was: the others in order); the same distributions, other episodes for a
      seed.
    - v0 (0.3): the spinning fraction counts driven walkers only; ``reward="band"`` by default
      (was ``-|f - c|``, now ``reward="distance"``); entries 13-17 (``observe_mode``);
      ``gamma_levels``, ``decision_steps``, ``decision_reward``, ``info["driven"]``.
    - v0: initial version (before 0.2.0 released: Euler–Maruyama at 1 ms; now symplectic
      Euler at 5 ms, the old engine by ``scheme="euler", physics_dt=0.001``).
    """

    core_class = PlateCore
    config_class = SwarmPlateConfig


class CiliaSwarmVectorEnv(CoreVectorEnv):
    """Native vector version of :class:`CiliaSwarmEnv`: B arenas in one swarm core."""

    core_class = PlateCore
    config_class = SwarmPlateConfig
