"""CiliaSingleCilium-v0: one vibrated cilium carrying its share of the walker (SI section 2)."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs import trails
from cilia_envs.envs.adapters import CoreEnv, CoreVectorEnv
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


class CiliumCore(EnvCore):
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

    _BOUND = ("_prepare_args", "_chain_args", "_finish_args", "_observe_args")
    _CALLS = ("_prepare", "_run_chain", "_finish", "_observe")

    def __getstate__(self) -> dict[str, Any]:
        """Pickle without the bound calls and bundles (:meth:`_bind` rebuilds them)."""
        state = self.__dict__.copy()
        for name in (*self._BOUND, *self._CALLS, "_helper"):
            state.pop(name, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind()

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
        return {
            "gamma": self.gamma.copy(),
            "mode": self.modes.astype(np.int64),
            "time": self.time_s.copy(),
            "wall_contact": self.wall_contact.copy(),
            "diverged": self.diverged.copy(),
            **self.task.info(),
        }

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


class CiliaSingleCiliumEnv(CoreEnv):
    """One vibrated cilium between two walls; the agent sets the plate's vibration.

    ## Description
    The second model of Mohanty, Baconnier et al. (*Multimodal motion and behavior switching
    of multistable ciliary walkers*, SI section 2): a single 6 mm tapered cilium, a chain of 12
    nodes joined by axial and torsional springs, stands on a plate vibrating at f = 40 Hz and
    carries on its vertical top segment one cilium's share of the walker (0.84 g). Shaking
    buckles it and it walks along its buckling direction at cm/s between two walls 20 cm
    apart; depending on Gamma it is trapped at a wall, reverses at the walls or moves
    erratically (regime table in ``docs/cilium.md``). Every control interval the agent chooses
    the peak plate acceleration Gamma for the next interval.

    ## Action Space
    ``Box(-1, 1, (1,), float32)``; values outside [-1, 1] are clipped, NaN or a wrong shape
    raise ``ValueError``. ``gamma_levels=(g_1, ..., g_k)`` makes it ``Discrete(k)`` (Gamma
    ``g_i``) and ``decision_steps=k`` holds each action k intervals in one call, rewarded by the
    mean (``decision_reward="sum"``: the sum) of theirs (:mod:`~cilia_envs.envs.decisions`;
    ``max_episode_steps`` then counts decisions). The shuttle reward reads progress, not a
    classified mode, so the env has no mode block to observe.

    | Index | Action             | Mapping                           | Unit |
    |-------|--------------------|-----------------------------------|------|
    | 0     | vibration strength | ``Gamma = gamma_max (a + 1) / 2`` | g    |

    Gamma holds for one control interval, a whole number of half plate periods starting at
    ``t = 0``: it changes only where the plate ``z_g = A sin(2 pi f t) + z0`` crosses ``z0``,
    so the plate never jumps (its velocity does, as in any amplitude change).

    ## Observation Space
    ``Box(float32)``, all entries clipped to the bounds:

    | Index | Observation                                                   | Min | Max |
    |-------|---------------------------------------------------------------|-----|-----|
    | 0     | ``x / (L_track / 2)``, top body (walker) along the track       | -1  | 1   |
    | 1     | ``(z - z0) / L``, top-body height over the cilium length       | 0   | 2   |
    | 2     | mean ``V_x`` over the last interval / ``SPEED_SCALE``          | -5  | 5   |
    | 3, 4  | top-body ``v_x``, ``v_z`` now / ``SPEED_SCALE``                | -5  | 5   |
    | 5, 6  | plate phase ``cos``, ``sin`` of ``2 pi f t``                   | -1  | 1   |
    | 7     | shuttle task: commanded end ``s`` (+1 right)                   | -1  | 1   |

    ``SPEED_SCALE`` = 10 cm/s (the fastest cruise in the regime table). ``task="none"`` drops
    index 7. With whole-period intervals (the default) the observation is stroboscopic: the
    phase is always (1, 0); with odd half periods it alternates between (1, 0) and (-1, 0).

    ## Rewards
    Default task, ``ShuttleTask(dwell_s=2.0)``: ``s dx / (L_track / 2)`` per interval plus
    ``arrival_bonus`` (1) once the top body has stayed beyond 90% of the way to the commanded
    end for 2 s, after which the command flips; minus ``gamma_cost Gamma / gamma_max``. The
    cilium walks wherever it buckled, so the agent has to steer the regime: reach the end,
    lower Gamma to stay trapped there through the dwell, raise it to reverse. ``task="shuttle"``
    flips on arrival (no dwell); ``task="none"``: 0.

    ## Starting State
    Straight and at rest in the middle of the track, tip on the plate (SI S5), with the small
    bow ``x_i = 1e-3 L u sin(pi s_i / L)`` that lets it buckle: ``u`` uniform in [-1, 1] from
    the seed (``init="random"``) or ``u = 1`` (``init="aligned"``). ``t = 0``, Gamma = 0; the
    commanded end is drawn from the seed.

    ## Episode End
    Truncation after 1000 steps (25 s; registered ``max_episode_steps``). Termination only if
    the chain diverges (a non-finite value or a segment outside [1/20, 20] rest lengths): the
    interval is undone, ``info["diverged"]`` is True and the episode ends; the task never ends
    an episode. Configurations the stability bounds reject never get that far: a
    ``gamma_max`` at or above the crushing Gamma ``L (2 pi f)^2 / g`` (38.7) or a
    ``physics_dt`` above the chain's step limit at that ``gamma_max`` (6.6e-5 s at 6) raise
    ``ValueError`` at construction with the bound and the largest values allowed
    (:mod:`cilia_envs.physics.cilium.stability`).

    ## Arguments
    ``gym.make("CiliaSingleCilium-v0", **kwargs)``; each kwarg is a field of
    :class:`CiliumConfig`, an unknown name raises ``TypeError`` and an out-of-range value
    ``ValueError``:

    | Argument | Default | Meaning |
    |----------|---------|---------|
    | ``params`` | ``CiliumParams()`` | the model and its reading of the paper |
    | ``gamma_max`` | 6.0 | Gamma at ``action[0] = 1`` |
    | ``control_dt`` | 0.025 s | control interval, whole half periods (one period) |
    | ``physics_dt`` | None | chain step: 5e-5 s (500 per interval), finer if ``gamma_max`` needs |
    | ``task`` | ``"default"`` | shuttle with a 2 s dwell, ``"shuttle"``, ``"none"`` or a Task |
    | ``gamma_cost`` | 0.0025 | reward cost per interval at ``gamma_max`` (0.1 per second) |
    | ``init`` | ``"random"`` | ``"random"`` or ``"aligned"`` initial bow |
    | ``trail_length`` | 400 | rendered trail (steps) |

    ``info``: ``gamma``, ``mode`` (a :class:`~cilia_envs.analysis.modes.Mode`: TRANSLATION,
    TRAPPED at a wall, STATIC elsewhere; from the statistics' Schmitt trigger on the mean
    speed over the last 0.5 s, entering at 0.6 cm/s and leaving at 0.3 cm/s), ``time`` (s),
    ``wall_contact`` (the top body beyond a wall at any of 20 checks per period),
    ``diverged``, ``target_end`` (shuttle).

    ## Vectorized environment
    ``gym.make_vec("CiliaSingleCilium-v0", num_envs=64, vectorization_mode="vector_entry_point")``
    gives :class:`CiliaSingleCiliumVectorEnv`: all cilia advance in one compiled kernel call
    per step; autoreset modes next-step (default), same-step and disabled; one ``params`` for
    all sub-envs. Sub-env b seeded ``s`` replays this env seeded ``s + b``.

    ## Saving and restoring
    ``get_state()`` gives a picklable, versioned ``EnvState`` with the chains (``X``, ``V``,
    ``t``), the 0.5 s mode window, the shuttle state, the outputs and the seeded generators
    (the vector env's: every sub-env and the autoreset flags); ``set_state(state)`` restores
    it into an env with the same arguments, and the same actions replay bit for bit. Another
    env's state, version or configuration is a ``ValueError`` (``docs/saving.md``).

    ## Physics
    SI Eq. (motion) for every node, with the top segment kept vertical (nodes 0 and 1 move as
    one top body of mass ``m_0 + m_1 + m_load``):

        m_i r_i'' = F_lin,i + F_tor,i + F_ground,i + F_wall,i - m_i g e_z - c_damp r_i'
        z_g(t) = A sin(2 pi f t) + z0,   A = Gamma g / (2 pi f)^2

    axial springs ``k_s = E A / L_seg``, torsional springs ``k_b = E I / L_seg`` (exact
    gradient of the bending energy), penalty ground ``k_N`` with regularised Coulomb friction,
    penalty walls on the top body at ``+-L_track / 2``, integrated by the compiled
    semi-implicit scheme of :func:`cilia_envs.physics.cilium.advance` (symplectic Euler,
    backward-Euler friction and damping; within 0.3% of the paper's RK45 on ``<V_x^2>``).
    Every reading, its evidence and the regime table are in ``docs/cilium.md``.

    ## Deviations from the paper
    - The load W_body = 8.2e-3 is read as a weight in N carried with its mass (0.84 g); other
      readings are ``params=CiliumParams.load_as_mass()`` / ``load_as_weight()``.
    - With that reading the trapped-to-reversing threshold lies between Gamma 1.2 and 1.5,
      not between 1.8 and 2.4, and the cilium creeps (0.7 cm/s) below Gamma = 1 instead of
      standing still (``docs/cilium.md``).
    - The paper's cilium is simulated at a constant Gamma; switching Gamma during a run is
      this env's addition, done at the plate's zero crossings.

    ## Version History
    - v0 (0.3): ``gamma_levels``, ``decision_steps``, ``decision_reward``.
    - v0: initial version.
    """

    core_class = CiliumCore
    config_class = CiliumConfig


class CiliaSingleCiliumVectorEnv(CoreVectorEnv):
    """Native vector version of :class:`CiliaSingleCiliumEnv` (see its docstring)."""

    core_class = CiliumCore
    config_class = CiliumConfig
