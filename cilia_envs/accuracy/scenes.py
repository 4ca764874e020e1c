"""The scenes of ``cilia-envs accuracy``: one run of a scheme at one step, reduced to observables.

Each scene runs ``systems`` independent systems with the package's own simulators and reduces
them with the package's own statistics, once per *group* (an independent system: a track, an
arena, an arena of walkers, a cilium) and once pooled:

* ``track`` / ``track-bidirectional`` (Eqs. rigid_1D / rigid_1D_bidirectional, the 10x10 solid
  on a 40 ``l0`` track, :mod:`cilia_envs.stats`; ``M = 4`` / ``M = 2``, ``D = 0.01``, where
  the trapped weight is near one half, Figs S7H / S8H): the trapped weight (fraction of samples with
  ``|V_x| < 0.1``) and ``<V_x^2>``.
* ``arena`` (Eqs. rigid_2D, 10x10, ``R = 30``, ``M = 1``, ``D = 0.3``, the switching case of
  issue 15): the peaks ``v0`` and ``omega0+`` / ``omega0-``
  (the positive and negative rotational peak; undefined in a system that never spins that way),
  the mode fractions (translation, rotation, static) and the switching rates translation ->
  rotation and rotation -> translation per 1000 time units.
* ``swarm`` (Fig 6: ``walkers`` walkers per arena of radius 60 ``l0`` colliding through
  :class:`~cilia_envs.physics.boundaries.WalkerContact`, run as ``cilia-envs stats`` runs it,
  the setting "switching" of ``experiments/fig6_density.py``, ``M = 4``, ``D = 0.3``, four
  walkers): the fraction of walker-time
  spent spinning and the switches per walker per 1000 time units. The PettingZoo env
  (:mod:`cilia_envs.envs.swarm_core`) steps the same engine with its fixed Euler scheme; the
  engine's scene is used here because it takes the scheme as a parameter.
* ``cilium`` (SI 2, :mod:`cilia_envs.physics.cilium`): the cruise speed (cm/s), ``<V_x^2>``
  (cm^2/s^2) and the regime of each cilium, a categorical observable. The cilium is
  deterministic; its systems differ in the seed of the initial bow.

Units: the rigid scenes in ``l0`` and ``l0 / V0``; the cilium in s, cm.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from cilia_envs.errors import SimulationDiverged
from cilia_envs.physics.schemes import ORDER
from cilia_envs.stats import SceneConfig, simulate, summarize, warm_up

#: Weak order of the engine's schemes for its additive noise (Euler 1, Heun 2, symplectic 1; the
#: deterministic orders of :data:`~cilia_envs.physics.schemes.ORDER`).
WEAK_ORDER: dict[str, float] = {k: float(v) for k, v in ORDER.items()}
#: Weak order of the cilium's semi-implicit scheme (first order, ``docs/cilium.md``).
CILIUM_ORDER = 1.0


@dataclass(frozen=True)
class Run:
    """One scheme at one step, reduced.

    Attributes:
        groups: per numeric observable, its value in each independent group (NaN where the
            group does not define it).
        pooled: per numeric observable, its value from all groups pooled (None if undefined).
        labels: per categorical observable, its label in each group.
        wall_seconds: integration time (compilation and analysis excluded), s.
        diverged: the run stopped with :class:`~cilia_envs.errors.SimulationDiverged`; then
            ``groups`` and ``pooled`` are empty and ``message`` says where.
        message: the divergence message, or ``""``.
    """

    groups: dict[str, list[float]]
    pooled: dict[str, float | None]
    labels: dict[str, list[str]]
    wall_seconds: float
    diverged: bool = False
    message: str = ""


class Scene(Protocol):
    """What a study needs from a scene."""

    name: str
    #: scheme name -> its expected weak order
    schemes: dict[str, float]
    #: numeric observables, in print order
    observables: tuple[str, ...]
    #: categorical observables (compared with the finest step system by system)
    categorical: tuple[str, ...]

    def parameters(self) -> dict:
        """The scene's fixed parameters (JSON-able)."""
        ...

    def run(self, scheme: str, dt: float, systems: int, duration: float, seed: int) -> Run:
        """Run ``systems`` groups for ``duration`` at step ``dt`` (the same ``seed`` each step)."""
        ...


def _rate(summary: dict, pairs: tuple[tuple[str, str], ...], walker_time: float) -> float:
    count = sum(summary["switch_types"].get(f"{a}->{b}", 0) for a, b in pairs)
    return 1000.0 * count / walker_time


_SPIN = ("rotation_cw", "rotation_ccw")
_T_TO_R = tuple(("translation", s) for s in _SPIN)
_R_TO_T = tuple((s, "translation") for s in _SPIN)


def _track_observables(s: dict, walker_time: float) -> dict[str, float | None]:
    return {"trapped_weight": s["trapped_fraction"], "vx2": s["vx2"]}


def _arena_observables(s: dict, walker_time: float) -> dict[str, float | None]:
    omega = s["omega0"]
    f = s["mode_fractions"]
    return {
        "v0": s["v0"],
        "omega0_plus": max((w for w in omega if w > 0), default=None),
        "omega0_minus": min((w for w in omega if w < 0), default=None),
        "fraction_translation": f["translation"],
        "fraction_rotation": f["rotation"],
        "fraction_static": f["static"],
        "rate_t_to_r": _rate(s, _T_TO_R, walker_time),
        "rate_r_to_t": _rate(s, _R_TO_T, walker_time),
    }


def _swarm_observables(s: dict, walker_time: float) -> dict[str, float | None]:
    return {
        "spinning_fraction": s["mode_fractions"]["rotation"],
        "switching_rate": s["switches_per_1000"],
    }


@dataclass(frozen=True)
class RigidScene:
    """A scene of the rigid active solid, run by :mod:`cilia_envs.stats` at each scheme and step.

    Attributes:
        name: the scene's name.
        base: the :class:`~cilia_envs.stats.SceneConfig` whose ``scheme``, ``dt``, ``systems``,
            ``duration`` and ``seed`` the study sets.
        reduce: the summary of :func:`cilia_envs.stats.summarize` and the walker-time -> the
            observables.
        observables: their names, in the order ``reduce`` returns them.
    """

    name: str
    base: SceneConfig
    reduce: Callable[[dict, float], dict[str, float | None]]
    observables: tuple[str, ...]
    schemes: dict[str, float] = field(default_factory=lambda: dict(WEAK_ORDER))
    categorical: tuple[str, ...] = ()

    def parameters(self) -> dict:
        """The base configuration's physical fields."""
        skip = {"scheme", "dt", "systems", "duration", "seed"}
        return {k: v for k, v in self.base.__dict__.items() if k not in skip}

    def run(self, scheme: str, dt: float, systems: int, duration: float, seed: int) -> Run:
        """Run the scene; one group per arena (its ``walkers`` rows)."""
        config = replace(
            self.base, scheme=scheme, dt=dt, systems=systems, duration=duration, seed=seed
        )
        warm_up(config)
        try:
            rec, seconds, steps = simulate(config)
        except SimulationDiverged as exc:
            return Run({}, {}, {}, math.nan, diverged=True, message=str(exc))
        n = config.walkers
        pooled = self.reduce(summarize(config, rec, seconds, steps), duration * config.rows)
        groups: dict[str, list[float]] = {k: [] for k in self.observables}
        one = replace(config, systems=1)
        for b in range(systems):
            rows = slice(b * n, (b + 1) * n)
            sub = type(rec)(rec.t, *(getattr(rec, f)[rows] for f in _RECORD_ROWS))
            values = self.reduce(
                summarize(one, sub, seconds / systems, steps // systems), duration * n
            )
            for k in self.observables:
                groups[k].append(math.nan if values[k] is None else float(values[k]))
        return Run(groups, pooled, {}, seconds)


_RECORD_ROWS = ("x", "y", "phi", "vx", "vy", "omega", "contact")


@dataclass(frozen=True)
class CiliumScene:
    """The single cilium at one Gamma, each friction law as a scheme of its own.

    Attributes:
        gamma: peak plate acceleration, in g.
        reading: the reading of the load, a key of
            :meth:`~cilia_envs.physics.cilium.params.CiliumParams.readings`.
        name: ``"cilium"``.
    """

    gamma: float = 2.4
    reading: str = "paper"
    name: str = "cilium"
    observables: tuple[str, ...] = ("cruise_speed", "vx2")
    categorical: tuple[str, ...] = ("regime",)

    @property
    def schemes(self) -> dict[str, float]:
        """``semi-implicit`` (the default regularised friction) and ``semi-implicit+set-valued``."""
        return {"semi-implicit": CILIUM_ORDER, "semi-implicit+set-valued": CILIUM_ORDER}

    def parameters(self) -> dict:
        """Gamma and the reading."""
        return {"gamma": self.gamma, "reading": self.reading}

    def run(self, scheme: str, dt: float, systems: int, duration: float, seed: int) -> Run:
        """Simulate ``systems`` cilia (bows drawn from ``seed``) and analyse each."""
        from cilia_envs.physics.cilium import CiliumParams, advance, initial_state
        from cilia_envs.physics.cilium import simulate as simulate_cilium
        from cilia_envs.physics.cilium.regimes import analyse

        if scheme not in self.schemes:
            raise ValueError(f"scheme must be one of {sorted(self.schemes)}, got {scheme!r}")
        law = "set-valued" if scheme.endswith("set-valued") else "regularized"
        p = replace(CiliumParams.readings()[self.reading], friction_law=law)
        advance(p, initial_state(p), self.gamma, 1, dt)  # compile (or load) outside the timing
        start = time.perf_counter()
        try:
            tr = simulate_cilium(
                p, np.full(systems, self.gamma), duration, dt=dt, rng=np.random.default_rng(seed)
            )
        except SimulationDiverged as exc:
            return Run({}, {}, {}, time.perf_counter() - start, diverged=True, message=str(exc))
        results = [
            analyse(tr.t, tr.top[b, :, 0], p.frequency, 0.5 * p.track_length)
            for b in range(systems)
        ]
        groups = {
            "cruise_speed": [100.0 * r.cruise_speed for r in results],
            "vx2": [1e4 * r.vx2 for r in results],
        }
        pooled = {k: float(np.mean(v)) for k, v in groups.items()}
        return Run(groups, pooled, {"regime": [r.regime for r in results]}, tr.wall_seconds)


#: The arena's observables, in the order :func:`_arena_observables` returns them.
ARENA_OBSERVABLES = (
    "v0",
    "omega0_plus",
    "omega0_minus",
    "fraction_translation",
    "fraction_rotation",
    "fraction_static",
    "rate_t_to_r",
    "rate_r_to_t",
)


def get_scene(name: str, **changes: object) -> Scene:
    """The scene ``name`` (:data:`SCENES`) with its study parameters; ``changes`` override them.

    For the rigid scenes ``changes`` are :class:`~cilia_envs.stats.SceneConfig` fields, for the
    cilium :class:`CiliumScene` fields.

    Raises:
        ValueError: an unknown scene or field.
    """
    if name not in SCENES:
        raise ValueError(f"scene must be one of {SCENES}, got {name!r}")
    if name == "cilium":
        allowed = {"gamma", "reading"}
        if set(changes) - allowed:
            raise ValueError(f"cilium options are {sorted(allowed)}, got {sorted(changes)}")
        return CiliumScene(**changes)  # type: ignore[arg-type]
    base, reduce, observables = _RIGID[name]
    return RigidScene(name, replace(base, **changes), reduce, observables)


#: The rigid scenes: base configuration (study parameters), reduction, observables.
_RIGID: dict[str, tuple[SceneConfig, Callable, tuple[str, ...]]] = {
    "track": (
        SceneConfig(scene="track", inertia=4.0, noise=0.01),
        _track_observables,
        ("trapped_weight", "vx2"),
    ),
    "track-bidirectional": (
        SceneConfig(scene="track-bidirectional", inertia=2.0, noise=0.01),
        _track_observables,
        ("trapped_weight", "vx2"),
    ),
    "arena": (
        SceneConfig(scene="arena", inertia=1.0, noise=0.3),
        _arena_observables,
        ARENA_OBSERVABLES,
    ),
    "swarm": (
        SceneConfig(scene="arena", inertia=4.0, noise=0.3, arena_radius=60.0, walkers=4),
        _swarm_observables,
        ("spinning_fraction", "switching_rate"),
    ),
}
#: Scene names of ``cilia-envs accuracy``.
SCENES = ("track", "track-bidirectional", "arena", "swarm", "cilium")
