"""swarm_v0: many ciliary walkers colliding in one vibrated disk arena (PettingZoo, Fig 6).

:class:`SwarmParallelEnv` is the PettingZoo ``ParallelEnv`` on one arena of the swarm core
(:class:`~cilia_envs.envs.swarm_core.SwarmCore`, B = 1); the turn-based form is derived from
it with ``parallel_to_aec`` (:func:`raw_env`, :func:`env`). PettingZoo is imported here only,
so ``import cilia_envs`` and ``CiliaSwarm-v0`` stay free of it. The class docstring documents
the spaces, rewards and physics.
"""

from __future__ import annotations

import warnings
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from numpy.typing import NDArray
from pettingzoo import ParallelEnv
from pettingzoo.utils import parallel_to_aec, wrappers

from cilia_envs.envs.arguments import checked_action, make_config
from cilia_envs.envs.decisions import (
    checked_levels,
)
from cilia_envs.envs.swarm_config import RESET_OPTIONS, SwarmConfig
from cilia_envs.envs.swarm_core import SwarmCore
from cilia_envs.envs.swarm_task import TARGET_MODES, SwarmModeTask
from cilia_envs.rendering import HumanRendering


class SwarmParallelEnv(HumanRendering, ParallelEnv):
    """Ciliary walkers that collide in one vibrated disk arena; each walker is an agent.

    ## Description
    The swarm of the paper's Fig 6 (Mohanty, Baconnier et al., *Multimodal motion and
    behavior switching of multistable ciliary walkers*): ``n_walkers`` isotropic walkers (27 mm
    bodies on 10x10 arrays of cylindrical cilia) in a disk arena 36 cm across. Each walker
    translates or spins and switches mode when it hits the wall or another walker; as the
    swarm grows, collisions make spinning rarer. Every walker is an agent that sets its own
    vibration strength Gamma (a per-walker vibration source) and, with ``nudges=True``, a
    gentle body force and torque. ``shared_plate=True`` is the paper's situation: one plate
    whose Gamma is the mean of the agents' Gamma actions.

    ## Agents
    ``walker_0 ... walker_{n-1}``; all act at every step (parallel API). The turn-based form is
    :func:`env` / :func:`raw_env` (``parallel_to_aec``).

    ## Action Space
    ``Box(-1, 1, (1,) or (4,), float32)`` per agent, the same object for all; values outside
    [-1, 1] are clipped, NaN or a wrong shape raise ``ValueError``.

    | Index | Action                   | Mapping                             | Unit               |
    |-------|--------------------------|-------------------------------------|--------------------|
    | 0     | vibration strength       | ``Gamma_i = gamma_max (a + 1) / 2`` | -                  |
    | 1, 2  | body force x, y (nudges) | ``F = force_max a``                 | ``gamma V_ref``    |
    | 3     | torque (nudges)          | ``T_ext = torque_max I a``          | ``gamma V_ref l0`` |

    With ``gamma_levels=(g_1, ..., g_k)`` each agent's action is ``Discrete(k)``: index ``i``
    applies ``Gamma_i = g_i``, decoded to the Box action ``2 g_i / gamma_max - 1`` (the same
    bits as the Box env given that action; not with nudges); an index outside ``[0, k)``, a
    non-integral value or a wrong shape raises ``ValueError`` naming the agent. With
    ``decision_steps=k`` one ``step`` holds every agent's action for k control intervals, in
    one env call (:mod:`~cilia_envs.envs.decisions`).

    ## Observation Space
    ``Box(float32)`` per agent, the same object for all (k = ``min(k_neighbors, n - 1)``):

    | Index        | Observation                                                       | Min | Max |
    |--------------|-------------------------------------------------------------------|-----|-----|
    | 0, 1         | own ``(X, Y) / R`` (R: the arena's ring)                          | -1  | 1   |
    | 2, 3         | own ``cos phi``, ``sin phi``                                      | -1  | 1   |
    | 4, 5         | own ``V_x, V_y`` over the last interval (``V_ref``)               | -v  | v   |
    | 6            | own ``omega`` over the last interval (rad per ``t0``)             | -w  | w   |
    | 7            | wall distance ``1 - |X| / R``                                     | 0   | 1   |
    | 8 + 4j, +1   | j-th nearest walker's ``(X_j - X) / R``, nearest first            | -2  | 2   |
    | 10 + 4j, +1  | its relative velocity ``V_j - V`` (``V_ref``)                     | -2v | 2v  |
    | m, +1, +2    | mode block: own mode class one-hot (other, translation, rotation) | 0   | 1   |
    | m + 3        | mode block: how long that class has held, ``min(t, 30 s) / 30 s`` | 0   | 1   |
    | m + 4        | mode block: own last ``Gamma_i / gamma_max`` as applied           | 0   | 1   |
    | m + 5 .. 7   | mode block (nudges): own last nudge action, clipped               | -1  | 1   |
    | n, n + 1     | mode block: own ``<|V|>`` over the last 1 s, 5 s (``V_ref``)      | 0   | v   |
    | n + 2, n + 3 | mode block: own ``<omega>`` over the last 1 s, 5 s                | -w  | w   |
    | n + 4        | mode block: the arena's fraction credited in the commanded mode   | 0   | 1   |
    | last two     | "mode" task: commanded mode one-hot (translation, rotation)       | 0   | 1   |

    ``m = 8 + 4 k``, ``n = m + 4 + A`` (A = 1, or 4 with nudges). The mode block (``task="mode"``
    with ``observe_mode=True``, the default; 10 entries, 13 with nudges) is what the reward
    reads: the walker's classified mode (the classifier, a Schmitt trigger, has memory: one
    interval's velocity does not tell it) and its clock, its last action, exponential averages
    of its speed and rotation (``1 - exp(-control_dt / tau)`` per interval, tau = 1 s, 5 s;
    :mod:`~cilia_envs.envs.mode_observation`, CiliaWalker2D-v0's block), and the fraction of
    the arena's walkers credited in the commanded mode over the last interval, the term of the
    reward every agent is paid (:attr:`SwarmCore.target_fraction`). After a reset the class is
    0 and every other entry 0; with ``shared_plate`` the applied Gamma is the plate's (the
    agents' mean). ``observe_mode=False`` (or ``task="none"``) drops the block: the
    observation of 0.2, where the one-hot sat at ``8 + 4k``; it is always the last two entries.

    Indices 0–6 are CiliaWalker2D-v0's layout. Velocities are clipped at twice the largest the
    controls sustain: ``v = 2 (a(gamma_max) + sqrt(2) force_max)``, ``w = 2 (a(gamma_max)
    omega_max + torque_max)`` (nudge terms only with ``nudges``; ``omega_max`` the design's
    fully azimuthal rate). ``state()`` (for centralised critics) is the
    7 own entries of every walker in agent order followed by the task's one-hot
    (``state_space``; the mode block is not in it).

    ## Rewards
    ``task="mode"`` (default, cooperative): a commanded mode (translation, or rotation in
    either sense) is drawn at reset (``reset(options={"target_mode": "rotation"})`` fixes it);
    every agent gets, per control interval, the fraction of walkers credited in that mode
    minus its own costs ``gamma_cost Gamma_i / gamma_max + nudge_cost mean(a_nudge^2)``. A
    walker's mode (``info["mode"]``: CiliaWalker2D-v0's classifier on its interval
    velocities) is credited only over an interval its plate drove (``info["driven"]``: the
    map's drive ``a(Gamma_i) > 0``, i.e. Gamma above the onset, 1 for the presets): below it
    the walker coasts to rest on its inertia while the classifier keeps the old label, and
    nothing is credited (:func:`~cilia_envs.envs.task_rules.credited_mode`, the walker envs'
    rule). With ``decision_steps=k`` a step's reward is the mean (``decision_reward="sum"``:
    the sum) of its intervals' rewards. ``task="none"``: 0 (passive, for statistics).

    ## Starting State
    Walkers at rest on a lattice of sites ``2 r_body + r_cut`` apart inside the arena, chosen
    at random, ``phi = 0``, cilia angles uniform in [0, 2 pi) (``init="aligned"`` /
    ``"vortex"``: all translating / spinning), Gamma = 0. Too many walkers raise ``ValueError``
    at construction.

    ## Episode End
    Truncation of every agent after ``max_cycles`` env steps (default 1000 = 100 s at
    ``decision_steps=1``). ``max_cycles`` counts env steps, i.e. decisions: with
    ``decision_steps=10`` pass ``max_cycles=100`` for 100 s (``info["time"]`` counts seconds).
    Termination of every agent only if the engine detects a numerical divergence
    (``info["diverged"]``); a decision ends at the interval that diverged. Agents leave
    ``agents`` when done; a ``step`` once none is left (or before the first ``reset``) raises
    ``gymnasium.error.ResetNeeded``: call ``reset()`` to start the next episode.

    ## Arguments
    ``swarm_v0.parallel_env(**kwargs)``; each kwarg is a field of :class:`SwarmConfig` (an
    unknown name raises ``TypeError``, an out-of-range value ``ValueError``), plus
    ``render_mode`` (``"rgb_array"`` or ``"human"``):

    | Argument | Default | Meaning |
    |----------|---------|---------|
    | ``n_walkers`` | 4 | walkers (agents) |
    | ``design`` | ``"square10"`` | walker design |
    | ``arena_radius_cm`` | 18.0 | arena radius (cm) |
    | ``gamma_max`` | 6.0 | Gamma at action 1 |
    | ``shared_plate`` | False | one Gamma (the agents' mean) for all |
    | ``nudges`` | False | add force and torque actions |
    | ``force_max`` / ``torque_max`` | 0.5 / 1.0 | nudge bounds |
    | ``k_neighbors`` | 3 | neighbours observed |
    | ``control_dt`` / ``physics_dt`` | 0.1 s / 0.005 s | control interval / engine step |
    | ``scheme`` | ``"symplectic"`` | engine scheme (``"euler"``, ``"heun"``, ``"symplectic"``) |
    | ``task`` | ``"mode"`` | ``"mode"`` or ``"none"`` |
    | ``gamma_cost`` / ``nudge_cost`` | 0.01 / 0.05 | reward costs |
    | ``init`` | ``"random"`` | ``"random"``, ``"aligned"``, ``"vortex"`` |
    | ``max_cycles`` | 1000 | truncation (env steps: decisions) |
    | ``trail_length`` | 50 | rendered trail (control intervals) |
    | ``vibration`` | ``VibrationMap.isotropic(0.3)`` | the Gamma map |
    | ``observe_mode`` | True | the mode block ("mode" task) |
    | ``gamma_levels`` | None | Gamma values of a ``Discrete`` action |
    | ``decision_steps`` / ``decision_reward`` | 1 / ``"mean"`` | intervals per step, their reward |

    ``info`` per agent: ``gamma``, ``mode`` (int, a :class:`~cilia_envs.analysis.modes.Mode`),
    ``contact`` (wall or walker force during the interval), ``time`` (s), ``diverged``,
    ``driven`` (the interval's drive ``a(Gamma_i) > 0``: the mode was credited); with
    ``decision_steps > 1`` and the "mode" task also ``met_intervals``, the decision's
    intervals in which the walker was credited in the commanded mode. All of the last
    interval of the step.

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` returns a 500 x 500 RGB frame of the arena from
    above (the walkers' bodies, their cilia as arrows coloured by the force's direction, the
    trails); ``"human"`` shows the same frames in a matplotlib window after each ``reset`` and
    ``step``. A HUD in the top-left corner gives CiliaWalker2D-v0's label for the whole arena:
    ``Gamma`` (one value on a shared plate, else the lowest and the highest walker's), ``t``
    (simulated s), one ``mode`` line per mode present with its walker count
    (``3 translation``, ``1 rotation cw``) and, for the "mode" task, the ``command``
    (``rotation``). Without a ``render_mode`` nothing is drawn and ``render()`` returns None
    (the trails are kept all the same: ``trail_length=0`` drops them).

    ## Saving and restoring
    ``get_state()`` returns a picklable, versioned :class:`~cilia_envs.envs.state.EnvState`
    (engine state with its noise generators, modes, target, the mode block's averages and
    clocks, the decision count, live agents, the seeded generator); ``set_state(state)``
    puts an env made with the same arguments back to it, and the same actions then
    reproduce the original continuation bit for bit. A state from another env or version
    raises ``ValueError`` (``docs/saving.md``).

    ## Physics
    Each walker obeys Eqs. (rigid_2D) of the SI in the vibration map's fixed units (``l0`` =
    3 mm, ``t0 = l0 / V_ref``), with the WCA force of the ring's pinned particles (the SI's
    spacing of 0.94 ``l0``: 403 particles on the 60.4 ``l0`` ring of the 36 cm disk) and the
    WCA force between units of different walkers (same law, ``sigma = 1 l0``):

        M V_i' + V_i       = a(Gamma_i) (1/N) sum_u n_u + (1/N) sum_u (F_u^wall + F_u^walkers)
                             + F_ext
        I (M w_i' + w_i)   = a(Gamma_i) sum_u r_u^perp . n_u + sum_u r_u^perp . (F_u^wall
                             + F_u^walkers) + T_ext
        theta_u'           = (1/tau_n) n_u^perp . (V_i + w_i r_u^perp)
                             + sqrt(2 D_e(Gamma_i) / tau_n) xi_u

    Symplectic Euler at ``dt = physics_dt / t0`` (0.018 by default): each step updates the
    velocities from the forces at the current pose, then moves the pose with the new
    velocities (the unit angles take the Euler step). The WCA core between two walkers' units
    is far stiffer than the ring's averaged push; Euler, which gains energy on every
    under-resolved contact, needs ``dt < 1 / k`` there (0.012 at Gamma = 6, and with
    ``M_e = 4`` a collision at Gamma = 4–6 blew up steps of 0.007–0.018 within 20–100 s), the
    symplectic step only ``dt < 2 sqrt(M / k)`` at the collision's deepest stiffness (0.031
    for two corners meeting head-on at Gamma = 6; ``docs/physics.md``). ``M = M_e = 4``
    and, by the isotropic Gamma map, ``a(Gamma) = u^0.5``, ``D_e = a min(0.1 u, 0.35)``,
    ``u = Gamma - 1``: in the paper's units ``M(Gamma) = 4 u^0.5`` and
    ``D(Gamma) = min(0.1 u, 0.35)`` (``M = 2.83``, ``D = 0.05`` at the paper's Gamma = 1.5).
    The walker-walker forces act on both walkers with opposite signs and are found through a
    broad phase on bounding circles (equal to the brute-force sum bit for bit). Arenas are the
    batch axis of the compiled kernel (:class:`SwarmCore` takes B arenas); one env is one
    arena.

    ## Deviations from the paper
    - The paper's walkers share one plate; per-walker Gamma (the default) is an RL extension,
      ``shared_plate=True`` restores one Gamma.
    - The paper gives no walker-walker law: units of different walkers repel with the ring's
      WCA law at ``sigma = 1 l0`` (half a unit plus half a unit); bodies are not modelled
      beyond their units, so corners can overlap by up to about half a spacing.
    - The Gamma map is the envs' calibrated power law, not a measured one.

    ## Version History
    - v0 (0.3): the "mode" task credits only driven intervals (a parked walker, Gamma at or
      below the onset, kept its label and earned reward); the observation holds the mode
      block before the task's one-hot (``observe_mode=False``: the observation of 0.2);
      ``gamma_levels``, ``decision_steps``, ``decision_reward``, ``info["driven"]``.
    - v0: initial version (before 0.2.0 released: Euler–Maruyama at 1 ms; now symplectic
      Euler at 5 ms, the old engine by ``scheme="euler", physics_dt=0.001``).
    """

    viewer_title = "swarm_v0"

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array", "human"],
        "name": "swarm_v0",
        "is_parallelizable": True,
        "render_fps": 10,
    }

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None")
        self.config = make_config(SwarmConfig, kwargs)
        self.render_mode = render_mode
        self.max_cycles = self.config.max_cycles
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / self.config.control_dt}
        self._core = SwarmCore(self.config, 1)
        self.possible_agents = [f"walker_{i}" for i in range(self.config.n_walkers)]
        self.agents: list[str] = []
        self._action_space: spaces.Space = (
            spaces.Discrete(self._core.n_levels)
            if self._core.n_levels
            else spaces.Box(-1.0, 1.0, (self._core.n_actions,), np.float32)
        )
        self._observation_space = spaces.Box(*self._core.observation_bounds(), dtype=np.float32)
        self.state_space = spaces.Box(*self._core.state_bounds(), dtype=np.float32)
        self._np_random, _ = seeding.np_random(None)

    @property
    def core(self) -> SwarmCore:
        """The batched core (B = 1): engine state, modes, task."""
        return self._core

    def observation_space(self, agent: str) -> spaces.Box:
        """The observation space of ``agent`` (one object shared by all agents)."""
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Space:
        """The action space of ``agent`` (one object shared by all agents).

        ``Discrete(k)`` with ``gamma_levels`` (k levels), else ``Box(-1, 1, (A,), float32)``.
        """
        return self._action_space

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, NDArray[np.float32]], dict[str, dict[str, Any]]]:
        """Start an episode; ``options["target_mode"]`` fixes the commanded mode.

        ``options`` is None or a dict (else ``ValueError``); a key other than
        :data:`RESET_OPTIONS` is ignored with a ``UserWarning`` naming it (PettingZoo's API
        tests pass ``{"options": 1}`` and expect a reset, so it is not an error); a
        ``target_mode`` outside :data:`TARGET_MODES` raises ``ValueError``.
        """
        options = _checked_options(options)
        if seed is not None:
            self._np_random, _ = seeding.np_random(seed)
        target = options.get("target_mode")
        if target is not None and target not in TARGET_MODES:
            raise ValueError(f"target_mode must be one of {TARGET_MODES}, got {target!r}")
        self._core.reset_arenas(np.array([0]), [self._np_random], target)
        self.agents = self.possible_agents[:]
        if self.render_mode == "human":
            self.render()
        return self._observations(), self._infos()

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Apply every agent's action for one decision (``decision_steps`` control intervals).

        Level indices (``gamma_levels``) become the Box actions of their Gamma
        (:meth:`SwarmCore.actions_of_levels`); a wrong index, shape or type raises
        ``ValueError`` naming the agent. Every live agent acts; once none is live (the
        episode ended, or ``reset`` was never called) ``gymnasium.error.ResetNeeded`` is
        raised, whatever ``actions`` holds.
        """
        if not self.agents:
            raise ResetNeeded(
                "step() called with no live agent: the episode is over (every agent was "
                "terminated or truncated) or was never started; call reset() first"
            )
        act = np.zeros((1, self.config.n_walkers, self._core.n_actions))
        shape = self._action_space.shape
        unknown = sorted(set(actions) - set(self.possible_agents), key=str)
        if unknown:
            raise ValueError(
                f"unknown agent(s) {unknown} in the action dict; the agents are "
                f"walker_0 .. walker_{self.config.n_walkers - 1}"
            )
        levels = np.zeros(self.config.n_walkers, dtype=np.int64)
        n_levels = self._core.n_levels
        for i, agent in enumerate(self.possible_agents):
            if agent not in actions:
                raise ValueError(f"missing action of {agent}; every live agent acts each step")
            if n_levels:
                try:
                    levels[i] = checked_levels(actions[agent], shape, n_levels)
                except ValueError as err:
                    raise ValueError(f"action of {agent}: {err}") from None
            else:
                act[0, i] = checked_action(actions[agent], shape, f"action of {agent}")
        if n_levels:
            act[0] = self._core.actions_of_levels(levels)
        reward = self._core.step(act)[0]  # checks finiteness, clips to [-1, 1]
        terminated = bool(self._core.diverged[0])
        truncated = bool(self._core.decisions[0] >= self.max_cycles)
        obs, infos = self._observations(), self._infos()
        rewards = {a: float(reward[i]) for i, a in enumerate(self.agents)}
        terminations = dict.fromkeys(self.agents, terminated)
        truncations = dict.fromkeys(self.agents, truncated)
        if terminated or truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminations, truncations, infos

    def _observations(self) -> dict[str, NDArray[np.float32]]:
        obs = self._core.observe()[0]
        return {a: obs[i] for i, a in enumerate(self.possible_agents)}

    def _infos(self) -> dict[str, dict[str, Any]]:
        core = self._core
        time_s = float(core.steps[0]) * self.config.control_dt
        infos = {
            a: {
                "gamma": float(core.gamma[0, i]),
                "mode": int(core.modes[0, i]),
                "contact": bool(core.contact[0, i]),
                "time": time_s,
                "diverged": bool(core.diverged[0]),
                "driven": bool(core.drive[0, i] > 0.0),
            }
            for i, a in enumerate(self.possible_agents)
        }
        if self.config.decision_steps > 1 and isinstance(self._core.task, SwarmModeTask):
            met = core.met_intervals[0].tolist()
            for i, a in enumerate(self.possible_agents):
                infos[a]["met_intervals"] = met[i]
        return infos

    def state(self) -> NDArray[np.float32]:
        """Global state for centralised critics (see the Observation Space section)."""
        return self._core.global_state()[0]

    def get_state(self) -> Any:
        """A picklable copy of the env's state (:mod:`~cilia_envs.envs.state`)."""
        from cilia_envs.envs import state

        return state.get_state(self, "swarm")

    def set_state(self, saved: Any) -> None:
        """Restore :meth:`get_state`'s ``saved`` (``ValueError`` if from another env)."""
        from cilia_envs.envs import state

        state.set_state(self, "swarm", saved)

    def render(self) -> NDArray[np.uint8] | None:
        """The arena's frame with its HUD (the Rendering section).

        ``rgb_array``: the ``(500, 500, 3)`` uint8 frame; ``human``: shows it in a matplotlib
        window and returns None; no ``render_mode``: draws nothing and returns None.
        """
        if self.render_mode is None:
            return None
        return self._present(self._core.draw(0))


def _checked_options(options: dict[str, Any] | None) -> dict[str, Any]:
    """``options`` of :meth:`SwarmParallelEnv.reset` as a dict; warn of the keys it ignores."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict or None, got {type(options).__name__}")
    unknown = sorted(set(options) - set(RESET_OPTIONS), key=str)
    if unknown:
        warnings.warn(
            f"reset ignores unknown option(s) {unknown}; swarm_v0 reads {list(RESET_OPTIONS)}",
            UserWarning,
            stacklevel=3,
        )
    return options


def parallel_env(**kwargs: Any) -> SwarmParallelEnv:
    """The parallel env (the primary form): ``SwarmParallelEnv(**kwargs)``."""
    return SwarmParallelEnv(**kwargs)


def raw_env(**kwargs: Any):
    """The turn-based (AEC) form, derived with ``parallel_to_aec`` from the parallel env."""
    return parallel_to_aec(parallel_env(**kwargs))


def env(**kwargs: Any):
    """The AEC form, wrapped as PettingZoo's envs are for their action space.

    Box actions: out-of-bounds values clipped (``ClipOutOfBoundsWrapper``); ``gamma_levels``'
    ``Discrete`` actions: an out-of-range index is an error (``AssertOutOfBoundsWrapper``).
    """
    aec = raw_env(**kwargs)
    if isinstance(aec.action_space(aec.possible_agents[0]), spaces.Discrete):
        return wrappers.AssertOutOfBoundsWrapper(aec)
    return wrappers.ClipOutOfBoundsWrapper(aec)
