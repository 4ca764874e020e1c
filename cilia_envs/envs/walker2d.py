"""CiliaWalker2D-v0: an isotropic ciliary walker (Figs 3–4) in a vibrated disk arena."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.adapters import CoreEnv, CoreVectorEnv
from cilia_envs.envs.arena import DiskScene
from cilia_envs.envs.motions import Motion
from cilia_envs.envs.walker_config import WalkerConfig
from cilia_envs.envs.walker_core import WalkerCore
from cilia_envs.physics.vibration import VibrationMap
from cilia_envs.rendering import draw_arena, walker_label
from cilia_envs.validation import check_positive


@dataclass(frozen=True)
class Walker2DConfig(WalkerConfig):
    """Arguments of CiliaWalker2D-v0: :class:`WalkerConfig`'s plus the arena.

    Attributes:
        arena_radius_cm: radius of the arena's wall (cm, paper 8: a 16 cm disk).
    """

    arena_radius_cm: float = 8.0

    def __post_init__(self) -> None:
        super().__post_init__()
        check_positive("arena_radius_cm", self.arena_radius_cm)


class Walker2DCore(DiskScene, WalkerCore):
    """The arena scene: the SI's ring of pinned WCA particles, swarm_v0's arena.

    The disk scene (:class:`~cilia_envs.envs.arena.DiskScene`, the swarm's too): a unit stops
    about ``sigma`` (0.9 l0) from the pinned particles while the body reaches half a spacing
    beyond its units, so the ring sits at ``R_cm / l0 + sigma - BODY_MARGIN`` for the body to
    meet the wall at ``R_cm`` (:func:`~cilia_envs.envs.arena.disk_arena`: 200 particles up to
    a ring of 30 l0, the SI's spacing beyond).
    """

    dim: ClassVar[int] = 2
    default_task: ClassVar[str] = "modes"

    def preset_map(self) -> VibrationMap:
        """:meth:`VibrationMap.isotropic_erratic` for isotropic designs, else their preset.

        The 2D default: it reaches the disordering end a Gamma protocol needs
        (``vibration=VibrationMap.isotropic()`` is the plain isotropic preset).
        """
        preset = super().preset_map()
        if preset == VibrationMap.isotropic(preset.spacing_cm):
            return VibrationMap.isotropic_erratic(preset.spacing_cm)
        return preset

    def draw(self, b: int) -> NDArray[np.uint8]:
        """RGB frame of sub-env ``b``: the arena, the walker, its units' forces, trail and label."""
        info = self.info(b)
        if "commanded_motion" in info:
            commanded = Motion(info["commanded_motion"]).name
        elif "commanded_mode" in info:
            commanded = Mode(info["commanded_mode"]).name
        else:
            commanded = None
        label = walker_label(info["gamma"], info["time"], Mode(info["mode"]).name, commanded)
        return draw_arena(
            self.position[b],
            float(np.nan_to_num(self.state.phi[b])),
            self.design.positions,
            self.unit_forces()[b],
            self.boundary.radius,
            trail=self.trail_of(b),
            label=label,
        )


class CiliaWalker2DEnv(CoreEnv):
    """An isotropic ciliary walker in a vibrated disk arena; the agent switches its mode.

    ## Description
    The walker of Figs 3–4 of Mohanty, Baconnier et al. (*Multimodal motion and behavior
    switching of multistable ciliary walkers*): a 27 mm body on a 5x5 array of cylindrical
    cilia that can buckle in any direction, in a 16 cm disk arena. On the vibrated plate it
    translates or spins clockwise or counter-clockwise, and switches between these modes
    mostly when it hits the wall. The agent sets the vibration strength Gamma every control
    interval (and, with ``nudges=True``, a gentle body force and torque, the paper's "imposed
    twist") to make the walker adopt a commanded mode. By default the command is *translate*
    or *spin* (either sense), which a Gamma protocol alone can achieve: hold a Gamma where the
    mode persists while it is the commanded one, and re-draw it (no drive, then a disordering
    shake at the top of the range, then the hold Gamma) until it is (``docs/envs/control.md``).
    ``design=`` selects any design of
    :mod:`cilia_envs.physics.designs`: ``"square5"`` (default), ``"square10"``,
    ``"bidirectional5"``, ``"ring16"`` or a custom :class:`~cilia_envs.physics.designs.Design`.

    ## Action Space
    ``Box(-1, 1, (1,) or (4,), float32)``; values outside [-1, 1] are clipped, NaN or a wrong
    shape raise ``ValueError``. With ``gamma_levels=(g_1, ..., g_k)`` the action is
    ``Discrete(k)``: action ``i`` applies ``Gamma = g_i`` (the Box action
    ``2 g_i / gamma_max - 1``, the same bits; not with nudges). With ``decision_steps=k`` one
    step holds its action for k control intervals (:mod:`~cilia_envs.envs.decisions`).

    | Index | Action                  | Mapping                               | Unit             |
    |-------|-------------------------|---------------------------------------|------------------|
    | 0     | vibration strength      | ``Gamma = gamma_max (a + 1) / 2``     | -                |
    | 1, 2  | body force x, y (nudges)| ``F = force_max a``                   | ``gamma V_ref``  |
    | 3     | torque (nudges)         | ``T_ext = torque_max I a``            | ``gamma V_ref l0`` |

    ## Observation Space
    ``Box(float32)``:

    | Index | Observation                                         | Min  | Max |
    |-------|-----------------------------------------------------|------|-----|
    | 0, 1  | ``(X, Y) / R`` (R: the arena's wall ring)           | -1   | 1   |
    | 2, 3  | ``cos phi``, ``sin phi`` (body orientation)          | -1   | 1   |
    | 4, 5  | ``V_x, V_y`` over the last interval (``V_ref``)      | -v_b | v_b |
    | 6     | ``omega`` over the last interval (rad per ``t0``)    | -w_b | w_b |
    | 7, 8  | modes task: commanded motion one-hot (translate, spin) | 0 | 1   |
    | 9     | modes task: time since the command was last met, / 30 s (capped) | 0 | 1 |
    | 10-12 | ``observe_mode``: the classified motion one-hot (neither, translate, spin) | 0 | 1 |
    | 13    | ``observe_mode``: how long that class has held, / 30 s (capped) | 0 | 1 |
    | 14    | ``observe_mode``: the last Gamma / ``gamma_max`` (then the nudges) | 0 | 1 |
    | 15-18 | ``observe_mode``: mean speed over 1 s and 5 s, mean ``omega`` over 1 s and 5 s | | |
    | ..    | ``observe_cilia``: each unit's lab-frame force ``(f_x, f_y)`` | -1 | 1 |

    ``task="modes_handed"`` has three entries at 7-9 (the one-hot translate, cw, ccw) and four
    classes (other, translation, cw, ccw), ``task="none"`` neither block. ``observe_mode``
    (default True; :mod:`~cilia_envs.envs.mode_observation`) shows what the reward reads: the
    classifier is a Schmitt trigger with memory, which one interval's velocity does not
    reveal; ``observe_mode=False`` gives the observation of 0.2 (entries 0-9). The bounds are
    twice the largest the controls sustain,
    ``v_b = 2 (a(gamma_max) + sqrt(2) force_max)``, ``w_b = 2 (a(gamma_max) omega_max +
    torque_max)`` (nudge terms only with nudges; ``omega_max = sum_i |r_i| / I``);
    observations are clipped to them.

    ## Rewards
    ``task="modes"`` (default): 1 per driven interval while the walker translates
    (``info["mode"]`` is TRANSLATION) or spins (ROTATION_CW or ROTATION_CCW), as
    ``info["commanded_motion"]`` (a :class:`~cilia_envs.envs.motions.Motion`) commands; the
    command flips after 150–300 s. *Driven* (``info["driven"]``): the map's drive
    ``a(Gamma) > 0``, Gamma above the onset 1; below it the walker only coasts to rest on its
    inertia while the classifier keeps the old label, and nothing is credited
    (:func:`~cilia_envs.envs.task_rules.credited_mode`). With ``decision_steps=k`` a step's
    reward is the mean (``decision_reward="sum"``: the sum) of its intervals'.
    ``task="modes_handed"``: 1 while ``info["mode"]`` equals ``info["commanded_mode"]``
    (translation, cw or ccw), which changes to another mode after 20–40 s; Gamma cannot choose
    a handedness, so this task needs ``nudges=True`` (or ``observe_cilia=True`` to time
    re-draws). Both minus ``gamma_cost Gamma / gamma_max + nudge_cost mean(a_nudge^2)``.
    ``task="none"``: 0.

    ## Starting State
    At rest at the centre, ``phi = 0``, cilia angles uniform in [0, 2 pi) (the SI's initial
    condition; ``init="aligned"`` or ``"vortex"`` start translating or spinning), Gamma = 0.

    ## Episode End
    Truncation after 6000 steps (600 s; registered ``max_episode_steps``; pass
    ``max_episode_steps=1000`` to ``gym.make`` for the earlier 100 s). ``max_episode_steps``
    counts env steps: with ``decision_steps=10`` pass ``max_episode_steps=600`` for 600 s.
    Termination only if the engine detects a numerical divergence (``info["diverged"]``).

    ## Arguments
    ``gym.make("CiliaWalker2D-v0", **kwargs)``; each kwarg is a field of
    :class:`Walker2DConfig`, an unknown name raises ``TypeError`` and an out-of-range value
    ``ValueError``:

    | Argument | Default | Meaning |
    |----------|---------|---------|
    | ``design`` | ``"square5"`` | walker design |
    | ``gamma_max`` | 6.0 | Gamma at ``action[0] = 1`` |
    | ``nudges`` | False | add force and torque actions |
    | ``force_max`` | 0.5 | nudge force bound (``gamma V_ref``) |
    | ``torque_max`` | 1.0 | nudge torque bound, ``T/I`` (rad per ``t0``) |
    | ``control_dt`` / ``physics_dt`` | 0.1 s / None (10 ms) | control interval / engine step |
    | ``scheme`` | ``"heun"`` | engine scheme: ``"heun"``, ``"euler"`` or ``"symplectic"`` |
    | ``observe_cilia`` | False | append the units' forces |
    | ``task`` | ``"default"`` (modes) | ``"modes"``, ``"modes_handed"``, ``"none"`` or a Task |
    | ``gamma_cost`` / ``nudge_cost`` | 0.01 / 0.05 | reward costs |
    | ``init`` | ``"random"`` | ``"random"``, ``"aligned"``, ``"vortex"`` |
    | ``vibration`` | ``VibrationMap.isotropic_erratic()`` | the Gamma map |
    | ``arena_radius_cm`` | 8.0 | arena radius |
    | ``trail_length`` | 100 | rendered trail (steps; kept only with a ``render_mode``) |
    | ``observe_mode`` | True | append the mode block (the Observation Space) |
    | ``gamma_levels`` | None | Gamma values of a ``Discrete`` action |
    | ``decision_steps`` / ``decision_reward`` | 1 / ``"mean"`` | intervals per step, their reward |

    ``info``: ``gamma``, ``mode`` (a :class:`~cilia_envs.analysis.modes.Mode`), ``time``
    (s), ``wall_contact``, ``diverged``, ``driven``, ``commanded_motion`` (modes task) or
    ``commanded_mode`` (modes_handed task); with ``decision_steps > 1`` also
    ``met_intervals``, the decision's intervals in the commanded mode.

    ## Vectorized environment
    ``gym.make_vec("CiliaWalker2D-v0", num_envs=256, vectorization_mode="vector_entry_point")``
    gives :class:`CiliaWalker2DVectorEnv`: all sub-envs advance in one compiled engine call,
    between two compiled calls that map the actions to the controls and compute the outputs,
    modes, rewards and observations (no per-sub-env Python for the built-in tasks and maps);
    autoreset modes next-step (default), same-step and disabled; ``vibration`` may be one map
    per sub-env. Sub-env b seeded ``s`` replays this env seeded ``s + b``. From 4 sub-envs the
    engine runs on numba's threads, which sleep when out of work
    (:mod:`cilia_envs.physics.threads`): faster than one thread on idle cores, about as fast
    beside busy ones; ``NUMBA_NUM_THREADS=1`` for one thread, the same bits either way
    (``docs/benchmarks.md``, "Threads", has the figures).

    ## Saving and restoring
    ``get_state()`` (on ``env.unwrapped`` or the vector env) returns a picklable, versioned
    ``EnvState``: the walker's state and noise-generator rows, mode and commanded mode, outputs,
    step counters, the generators a reset or a command change draws from (and, for the vector
    env, the autoreset flags). ``set_state(state)`` restores it into an env made with the same
    arguments, after which the same actions replay bit for bit; a state of another env, version
    or configuration raises ``ValueError`` (``docs/saving.md``).

    ## Physics
    Eqs. (rigid_2D) of the SI with the vibration map's controls (model units ``l0`` = 5.4 mm,
    3 mm for 10x10 walkers, ``t0 = l0 / V_ref`` = 0.5 s):

        M V' + V          = a(Gamma) (1/N) sum_i n_i + (1/N) sum_i F_i^wall + F_ext
        I (M w' + w)      = a(Gamma) sum_i r_i^perp . n_i + sum_i r_i^perp . F_i^wall + T_ext
        theta_i'          = (1/tau_n) n_i^perp . (V + w r_i^perp) + sqrt(2 D_e(Gamma) / tau_n) xi_i

    with the arena's pinned WCA particles (200, the SI's, up to a ring of 30 ``l0``, i.e.
    ``arena_radius_cm`` about 16 cm for the 5x5 walkers; beyond, as many as keep the SI's
    spacing, swarm_v0's rule), stochastic Heun at ``dt = physics_dt / t0``
    (0.02 by default, 0.0154 with nudges: the impact limit). Its switching rates are within
    their errors of the converged ones; the SI's Euler–Maruyama at 0.01
    (``scheme="euler", physics_dt=0.005``) counts too many switches (``docs/accuracy.md``).
    In the paper's units ``M(Gamma) = 4 (Gamma - 1)^0.5`` and ``D(Gamma) = min(0.1 (Gamma - 1),
    0.5)``: the noise reaches the order/disorder threshold ``D* = 0.5`` at Gamma = 6.
    The mode is the statistics' classifier
    (:func:`~cilia_envs.analysis.modes.classify_2d`, hysteresis included) applied to the
    interval's mean velocity, with scales the cruise speed ``a(Gamma)`` and the vortex rate
    ``a(Gamma) omega_v`` (floored at 10% of ``V_ref``).

    ## Deviations from the paper
    - The paper has no map from Gamma to the model; ours is a calibrated power law, and the
      measured 2D statistics of the model are weaker than the experiment's: spontaneous
      switches are rare at any constant Gamma (``docs/envs/vibration.md``); a mode is changed
      by disordering the cilia at the top of the range (``docs/envs/control.md``).
    - Bistable designs (``bidirectional5``, ``ring16``) in 2D extend the SI's polar model.
    - The nudge force and torque stand for the paper's hand "nudges" and "imposed twist".

    ## Version History
    - v0 (0.3, later): an arena larger than a ring of 30 ``l0`` keeps the SI's spacing of
      pinned particles (swarm_v0's arena; it had 200 at any size, with gaps a unit could slip
      through); the default arena is unchanged.
    - v0 (0.3): the mode tasks credit only driven intervals (a parked walker earned reward);
      the observation appends the mode block (``observe_mode=False``: 0.2's);
      ``gamma_levels``, ``decision_steps``, ``decision_reward``, ``info["driven"]``.
    - v0 (0.2): default task ``"modes"`` is translate-or-spin (was the handed three-mode task,
      now ``task="modes_handed"``), default map ``VibrationMap.isotropic_erratic()`` (was
      ``isotropic()``), episodes of 6000 steps (were 1000). The earlier dynamics are
      ``gym.make("CiliaWalker2D-v0", task="modes_handed", vibration=VibrationMap.isotropic(),
      max_episode_steps=1000)``.
    - v0 (0.1): initial version.
    """

    core_class = Walker2DCore
    config_class = Walker2DConfig


class CiliaWalker2DVectorEnv(CoreVectorEnv):
    """Native vector version of :class:`CiliaWalker2DEnv` (see its docstring)."""

    core_class = Walker2DCore
    config_class = Walker2DConfig
