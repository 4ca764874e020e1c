"""The walker envs' arguments: :class:`WalkerConfig`, one frozen, validated field per env kwarg.

Shared by ``CiliaWalker1D-v0`` and ``CiliaWalker2D-v0`` (:mod:`~cilia_envs.envs.walker1d`,
:mod:`~cilia_envs.envs.walker2d`); the core (:mod:`~cilia_envs.envs.walker_core`) resolves
what the config leaves open (the default engine step).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from cilia_envs.envs.arguments import check_whole_multiple
from cilia_envs.envs.decisions import check_decision, check_gamma_levels
from cilia_envs.envs.tasks import Task
from cilia_envs.physics.active_solid import INITIAL_CONDITIONS
from cilia_envs.physics.designs import Design, get_design
from cilia_envs.physics.schemes import scheme_code
from cilia_envs.physics.vibration import GammaMap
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
