"""swarm_v0's configuration: :class:`SwarmConfig`, frozen and validated.

Each env kwarg of ``swarm_v0`` is a field of :class:`SwarmConfig`, checked at construction;
CiliaSwarm-v0's :class:`~cilia_envs.envs.plate_config.SwarmPlateConfig` builds one for its
scene. The tasks ``task`` names are :mod:`~cilia_envs.envs.swarm_task`'s.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from cilia_envs.envs.arguments import check_whole_multiple
from cilia_envs.envs.decisions import check_decision, check_gamma_levels
from cilia_envs.envs.swarm_task import SWARM_TASKS
from cilia_envs.physics.active_solid import INITIAL_CONDITIONS
from cilia_envs.physics.designs import Design, get_design
from cilia_envs.physics.schemes import scheme_code
from cilia_envs.physics.vibration import GammaMap, check_gamma_map
from cilia_envs.validation import check_int, check_positive

#: The keys of ``reset(options=...)`` that swarm_v0 reads.
RESET_OPTIONS = ("target_mode",)


@dataclass(frozen=True)
class SwarmConfig:
    """Arguments of swarm_v0 (each env kwarg is a field; see :class:`.swarm_env.SwarmParallelEnv`).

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
            5 ms diverges when walkers meet corner to corner at Gamma >= 4; ``"euler"`` needs
            ``physics_dt=0.001``.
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
        check_int("n_walkers", self.n_walkers, at_least=1)
        check_int("k_neighbors", self.k_neighbors, at_least=0)
        check_int("max_cycles", self.max_cycles, at_least=1)
        check_int("trail_length", self.trail_length, at_least=0)
        for name in ("arena_radius_cm", "gamma_max", "force_max", "torque_max", "control_dt"):
            check_positive(name, getattr(self, name))
        check_positive("physics_dt", self.physics_dt)
        for name in ("gamma_cost", "nudge_cost"):
            check_positive(name, getattr(self, name), allow_zero=True)
        for name in ("shared_plate", "nudges", "observe_mode"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be a bool, got {getattr(self, name)!r}")
        levels = check_gamma_levels(self.gamma_levels, self.gamma_max, self.nudges)
        object.__setattr__(self, "gamma_levels", levels)  # a tuple, however given
        check_decision(self.decision_steps, self.decision_reward)
        if self.task not in SWARM_TASKS:
            raise ValueError(f"task must be one of {tuple(SWARM_TASKS)}, got {self.task!r}")
        scheme_code(self.scheme)
        if self.init not in INITIAL_CONDITIONS:
            raise ValueError(f"init must be one of {INITIAL_CONDITIONS}, got {self.init!r}")
        check_whole_multiple(self.control_dt, self.physics_dt, "physics_dt")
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
