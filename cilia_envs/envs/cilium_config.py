"""CiliaSingleCilium-v0's configuration: :class:`CiliumConfig`, frozen and validated.

Each env kwarg of ``CiliaSingleCilium-v0`` is a field, checked at construction: the Gamma
range against the chain's crushing Gamma and step limit
(:mod:`cilia_envs.physics.cilium.stability`), the control interval against the plate's half
period. The core and the envs are :mod:`~cilia_envs.envs.cilium`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from cilia_envs.envs.arguments import check_whole_multiple
from cilia_envs.envs.decisions import check_decision, check_gamma_levels
from cilia_envs.envs.tasks import Task
from cilia_envs.physics.cilium import CiliumParams
from cilia_envs.physics.cilium.stability import check_stability, crushing_gamma, step_limit
from cilia_envs.validation import check_positive

#: Wall contact is checked this many times per plate period (a bounce is shorter than one).
WALL_CHECKS_PER_PERIOD = 20
#: Initial bows (``init``): random sign and size from the seed, or the same every episode.
INITIAL_CONDITIONS = ("random", "aligned")
#: The env's largest chain step (s): four times the physics' ``DEFAULT_DT`` (1.25e-5 s), 500
#: steps per control interval. From the work-precision study (``docs/cilium.md``): the regime
#: at every Gamma of the table is the same, the cruise speed within 0.1 % below Gamma 2 and
#: 0.6-0.8 % lower at Gamma 2.4-3 (a resolved first-order bias), <V_x^2> within 2-4 %; 4x fewer
#: chain steps per env step. ``physics_dt=1.25e-5`` gives the finer step.
ENV_PHYSICS_DT = 5e-5


@dataclass(frozen=True)
class CiliumConfig:
    """Arguments of CiliaSingleCilium-v0 (each env kwarg is one field; see the env docs).

    Attributes:
        params: the model (:class:`~cilia_envs.physics.cilium.CiliumParams`, its default
            reading or e.g. ``CiliumParams.load_as_mass()``); one for all sub-envs.
        gamma_max: largest Gamma an action can apply (> 0, in g; below the crushing Gamma
            ``L (2 pi f)^2 / g``, 38.7 for the default cilium, and with ``physics_dt`` inside
            the step limit, :mod:`cilia_envs.physics.cilium.stability`).
        control_dt: control interval (s): a positive whole number of half plate periods
            ``1 / (2 f)``, so Gamma changes only where the plate crosses zero.
        physics_dt: step of the semi-implicit scheme (s, > 0); ``control_dt / physics_dt``
            must be an integer. None (default): ``control_dt / k`` for the smallest whole
            ``k`` that gives at most :data:`ENV_PHYSICS_DT` and lies within the chain's step
            limit at ``gamma_max`` (5e-5 s for the default cilium at ``gamma_max`` 6; a
            heavier top body, ``CiliumParams.load_as_mass()``, gets a finer step).
        task: ``"default"`` (shuttle with a ``DWELL_S`` dwell), ``"shuttle"``, ``"none"`` or a
            :class:`~cilia_envs.envs.tasks.Task`.
        gamma_cost: reward cost per interval of ``Gamma / gamma_max`` (>= 0).
        init: initial bow, ``"random"`` (sign and size from the seed) or ``"aligned"`` (the
            same bow every episode).
        trail_length: number of past top-body positions drawn by ``render`` (>= 0).
        gamma_levels / decision_steps / decision_reward: a ``Discrete`` Gamma action and
            decisions of several intervals, as the walker envs'
            (:mod:`~cilia_envs.envs.decisions`).
    """

    params: CiliumParams = field(default_factory=CiliumParams)
    gamma_max: float = 6.0
    control_dt: float = 0.025
    physics_dt: float | None = None
    task: str | Task = "default"
    gamma_cost: float = 0.0025
    init: str = "random"
    trail_length: int = 400
    gamma_levels: Sequence[float] | None = None
    decision_steps: int = 1
    decision_reward: str = "mean"

    def __post_init__(self) -> None:
        if not isinstance(self.params, CiliumParams):
            raise ValueError(f"params must be a CiliumParams, got {type(self.params).__name__}")
        for name in ("gamma_max", "control_dt"):
            check_positive(name, getattr(self, name))
        levels = check_gamma_levels(self.gamma_levels, self.gamma_max, nudges=False)
        object.__setattr__(self, "gamma_levels", levels)  # a tuple, however given
        check_decision(self.decision_steps, self.decision_reward)
        if self.physics_dt is None:
            object.__setattr__(self, "physics_dt", self._default_physics_dt())
        check_positive("physics_dt", self.physics_dt)
        check_positive("gamma_cost", self.gamma_cost, allow_zero=True)
        if self.init not in INITIAL_CONDITIONS:
            raise ValueError(f"init must be one of {INITIAL_CONDITIONS}, got {self.init!r}")
        if not isinstance(self.trail_length, int) or self.trail_length < 0:
            raise ValueError(f"trail_length must be an integer >= 0, got {self.trail_length!r}")
        half_period = 0.5 / self.params.frequency
        for name, unit in (("half plate period", half_period), ("physics_dt", self.physics_dt)):
            check_whole_multiple(self.control_dt, unit, name)
        check_stability(self.params, self.gamma_max, self.physics_dt, ("gamma_max", "physics_dt"))

    def _default_physics_dt(self) -> float:
        """``control_dt / k``, ``k`` the fewest steps within ``ENV_PHYSICS_DT`` and the limit."""
        largest = ENV_PHYSICS_DT
        if self.gamma_max < crushing_gamma(self.params):  # else check_stability names Gamma
            largest = min(largest, step_limit(self.params, self.gamma_max))
        k = math.ceil(self.control_dt / largest * (1.0 - 1e-12))
        return self.control_dt / k

    @property
    def n_substeps(self) -> int:
        """Kernel steps per control interval, ``control_dt / physics_dt``."""
        return round(self.control_dt / self.physics_dt)

    @property
    def wall_stride(self) -> int:
        """Kernel steps between two wall-contact checks (about 1/20 of a plate period)."""
        per_period = 1.0 / (self.params.frequency * self.physics_dt)
        stride = max(1, round(per_period / WALL_CHECKS_PER_PERIOD))
        return min(stride, self.n_substeps)
