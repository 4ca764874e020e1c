"""CiliaSwarm-v0's configuration: :class:`SwarmPlateConfig`, frozen and validated.

Each env kwarg of ``CiliaSwarm-v0`` is a field; the scene's fields are swarm_v0's
(:class:`~cilia_envs.envs.swarm_config.SwarmConfig`, built by
:meth:`SwarmPlateConfig.swarm_config` and checked by it), the others set the task. The core
and the envs are :mod:`~cilia_envs.envs.plate`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from cilia_envs.envs.decisions import check_decision, check_gamma_levels
from cilia_envs.envs.plate_task import SpinFractionTask, check_command_levels
from cilia_envs.envs.swarm_config import SwarmConfig
from cilia_envs.envs.tasks import NoTask, Task
from cilia_envs.physics.designs import Design
from cilia_envs.physics.vibration import GammaMap
from cilia_envs.validation import check_positive

#: Tasks: "spin_fraction" (the commanded spinning fraction) and "none" (passive, zero reward).
PLATE_TASKS = ("spin_fraction", "none")


@dataclass(frozen=True)
class SwarmPlateConfig:
    """Arguments of CiliaSwarm-v0 (each env kwarg is one field; see :class:`.plate.CiliaSwarmEnv`).

    The scene's fields (``n_walkers`` to ``vibration``) are
    :class:`~cilia_envs.envs.swarm_config.SwarmConfig`'s
    and are checked by it; the others set the task.

    Attributes:
        n_walkers: walkers W on the plate (>= 1; default 10, the paper's Fig 6 setting).
        design: named design or :class:`~cilia_envs.physics.designs.Design` (``"square10"``).
        arena_radius_cm: radius of the arena's wall (cm; paper 18, a 36 cm disk).
        gamma_max: Gamma at action 1 (> 0).
        nudges: add a global nudge (one body force (x, y) and torque, the same on every walker).
        force_max: largest nudge force per component (``gamma V_ref``, > 0).
        torque_max: largest nudge torque over the moment of inertia (rad per ``t0``, > 0).
        control_dt: control interval (s, > 0).
        physics_dt: engine step (s, > 0; swarm_v0's 5 ms); ``control_dt / physics_dt`` an integer.
        scheme: the engine's scheme (swarm_v0's ``"symplectic"``).
        init: initial cilia, ``"random"`` (paper), ``"aligned"`` or ``"vortex"``.
        vibration: the Gamma map; None: the design's preset (swarm_v0's).
        trail_length: past centre positions drawn per walker (>= 0; kept only when rendering).
        task: ``"spin_fraction"`` (default) or ``"none"`` (passive).
        command_levels: the commanded spinning fractions drawn from (each in [0, 1], at least
            one; a change draws another level than the current one when there are several).
        hold_min_s / hold_max_s: a command lasts a time drawn uniformly in this range (s,
            ``control_dt <= hold_min_s <= hold_max_s``).
        band: the fraction is "at the command" while ``|f - c| <= band`` (``info["in_band"]``,
            the evaluation's time-at-level; in [0, 1)).
        gamma_cost: reward cost per interval of ``Gamma / gamma_max`` (>= 0).
        nudge_cost: reward cost per interval of the mean squared nudge action (>= 0).
        reward: ``"band"`` (default since 0.3): 1 per interval in the band, the measure the
            evaluation reports; ``"distance"``: ``-|f - c|`` (0.2's).
        observe_mode: append the task's reward state
            (:data:`~cilia_envs.envs.plate_summary.BAND_OBS`; the spin_fraction task only).
            False gives the observation of 0.2.
        gamma_levels / decision_steps / decision_reward: a ``Discrete`` Gamma action and
            decisions of several intervals, as the walker envs'
            (:mod:`~cilia_envs.envs.decisions`).
    """

    n_walkers: int = 10
    design: str | Design = "square10"
    arena_radius_cm: float = 18.0
    gamma_max: float = 6.0
    nudges: bool = False
    force_max: float = 0.5
    torque_max: float = 1.0
    control_dt: float = 0.1
    physics_dt: float = 0.005
    scheme: str = "symplectic"
    init: str = "random"
    vibration: GammaMap | None = None
    trail_length: int = 50
    task: str = "spin_fraction"
    command_levels: tuple[float, ...] = (0.1, 0.3, 0.5)
    hold_min_s: float = 50.0
    hold_max_s: float = 100.0
    band: float = 0.1
    gamma_cost: float = 0.01
    nudge_cost: float = 0.05
    reward: str = "band"
    observe_mode: bool = True
    gamma_levels: Sequence[float] | None = None
    decision_steps: int = 1
    decision_reward: str = "mean"

    def __post_init__(self) -> None:
        self.swarm_config()  # the scene's fields: SwarmConfig's checks and messages
        if self.task not in PLATE_TASKS:
            raise ValueError(f"task must be one of {PLATE_TASKS}, got {self.task!r}")
        if not isinstance(self.observe_mode, bool):
            raise ValueError(f"observe_mode must be a bool, got {self.observe_mode!r}")
        levels = check_gamma_levels(self.gamma_levels, self.gamma_max, self.nudges)
        object.__setattr__(self, "gamma_levels", levels)  # a tuple, however given
        check_decision(self.decision_steps, self.decision_reward)
        object.__setattr__(self, "command_levels", check_command_levels(self.command_levels))
        check_positive("hold_min_s", self.hold_min_s)
        check_positive("hold_max_s", self.hold_max_s)
        if self.hold_min_s < self.control_dt:
            raise ValueError(
                f"hold_min_s must be >= control_dt = {self.control_dt} s, got {self.hold_min_s!r}"
            )
        if self.hold_max_s < self.hold_min_s:
            raise ValueError(
                f"hold_max_s must be >= hold_min_s = {self.hold_min_s} s, got {self.hold_max_s!r}"
            )
        self.spin_fraction_task()  # band and reward: the task's checks and messages
        check_positive("gamma_cost", self.gamma_cost, allow_zero=True)
        check_positive("nudge_cost", self.nudge_cost, allow_zero=True)

    def swarm_config(self, render: bool = True) -> SwarmConfig:
        """The scene as swarm_v0's config: passive task, one plate, no neighbour observation."""
        return SwarmConfig(
            n_walkers=self.n_walkers,
            design=self.design,
            arena_radius_cm=self.arena_radius_cm,
            gamma_max=self.gamma_max,
            shared_plate=True,
            nudges=self.nudges,
            force_max=self.force_max,
            torque_max=self.torque_max,
            k_neighbors=0,
            control_dt=self.control_dt,
            physics_dt=self.physics_dt,
            scheme=self.scheme,
            task="none",
            gamma_cost=0.0,
            nudge_cost=0.0,
            init=self.init,
            trail_length=self.trail_length if render else 0,
            vibration=self.vibration,
        )

    def spin_fraction_task(self) -> SpinFractionTask:
        """The spin_fraction task of these fields (levels, holds, band, reward)."""
        return SpinFractionTask(
            command_levels=self.command_levels,
            hold_min_s=self.hold_min_s,
            hold_max_s=self.hold_max_s,
            band=self.band,
            reward=self.reward,
        )

    def make_task(self) -> Task:
        """The task ``task`` names: :meth:`spin_fraction_task`, or a :class:`.tasks.NoTask`."""
        return self.spin_fraction_task() if self.task == "spin_fraction" else NoTask()
