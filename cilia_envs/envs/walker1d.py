"""CiliaWalker1D-v0: the bidirectional ciliary walker of Figs 1–2 on a vibrated 1D track."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.adapters import CoreEnv, CoreVectorEnv
from cilia_envs.envs.arguments import scene_argument
from cilia_envs.envs.walker_config import WalkerConfig
from cilia_envs.envs.walker_core import WalkerCore
from cilia_envs.physics.boundaries import Track
from cilia_envs.physics.designs import Design
from cilia_envs.rendering import BODY_MARGIN, draw_track, walker_label
from cilia_envs.validation import check_positive

#: Distance (``l0``) from a wall within which a stopped walker counts as trapped there.
TRAPPED_DISTANCE = 0.25
#: The HUD's command of the shuttle task: its ``info["target_end"]`` as the frame writes it.
END_NAMES = {1: "right end", -1: "left end"}


@dataclass(frozen=True)
class Walker1DConfig(WalkerConfig):
    """Arguments of CiliaWalker1D-v0: :class:`WalkerConfig`'s plus the track.

    Attributes:
        track_length_cm: distance between the track's end walls (cm, paper 15).
    """

    design: str | Design = "bidirectional5"
    track_length_cm: float = 15.0

    def __post_init__(self) -> None:
        super().__post_init__()
        check_positive("track_length_cm", self.track_length_cm)


class Walker1DCore(WalkerCore):
    """The track scene, walls where the body meets the track's ends.

    The body reaches half a spacing beyond its units, so the engine's track (whose walls the
    outermost units touch) is ``L_cm / l0 - 2 * BODY_MARGIN`` spacings long.
    """

    dim: ClassVar[int] = 1
    default_task: ClassVar[str] = "shuttle"

    def make_boundary(self) -> Track:
        """The track between the end walls, shortened by the body's margin (the class docstring)."""
        length = self.config.track_length_cm / self.maps[0].length_unit_cm - 2 * BODY_MARGIN
        with scene_argument("track_length_cm", self.config.track_length_cm, self.design):
            track = Track(length)
            track.free_half_length(self.design.half_length_x)
        return track

    @property
    def position_limit(self) -> float:
        """Largest ``|X|`` before the body touches a wall (l0)."""
        return self.boundary.free_half_length(self.design.half_length_x)

    @property
    def position_scale(self) -> float:
        """``obs[0] = x / (L_track / 2)``."""
        return 0.5 * self.boundary.length

    @property
    def near_wall_distance(self) -> float:
        """A resting walker this close to a wall (``TRAPPED_DISTANCE``) is TRAPPED, else STATIC."""
        return self.position_limit - TRAPPED_DISTANCE

    def pose_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(low, high)`` of ``x / (L / 2)`` and ``V_x``."""
        return np.array([-1.0, -self.speed_bound]), np.array([1.0, self.speed_bound])

    def draw(self, b: int) -> NDArray[np.uint8]:
        """RGB frame of sub-env ``b``: the track, the walker, its units' forces, trail and HUD.

        The HUD (:func:`~cilia_envs.rendering.walker_label`, the 2D frame's) reads
        :meth:`info`: Gamma, time, mode and, with the shuttle task, the commanded end
        (:data:`END_NAMES`).
        """
        info = self.info(b)
        end = info.get("target_end")
        commanded = END_NAMES.get(end, f"end {end}") if end is not None else None
        label = walker_label(info["gamma"], info["time"], Mode(info["mode"]).name, commanded)
        return draw_track(
            float(self.position[b, 0]),
            self.design.positions,
            self.unit_forces()[b],
            self.boundary.length,
            trail=self.trail_of(b)[:, 0],
            label=label,
        )


class CiliaWalker1DEnv(CoreEnv):
    """A bidirectional ciliary walker on a vibrated 1D track; the agent sets the vibration.

    ## Description
    The walker of Figs 1–2 of Mohanty, Baconnier et al. (*Multimodal motion and behavior
    switching of multistable ciliary walkers*): a 27 mm body on a 5x5 array of rectangular
    cilia that buckle along ``+e_par`` or ``-e_par``, confined to a 15 cm track. Shaking the
    plate makes it walk along its buckling direction; depending on the peak acceleration
    Gamma it stays static (Gamma < 1), gets trapped at the walls (1–2), reverses at the walls
    (2–3) or moves erratically with spontaneous reversals (> 3). The agent chooses Gamma every
    control interval (and, with ``nudges=True``, pushes the body gently along the track).

    ## Action Space
    ``Box(-1, 1, (1,) or (2,), float32)``; values outside [-1, 1] are clipped, NaN or a wrong
    shape raise ``ValueError``. ``gamma_levels=(g_1, ..., g_k)`` makes it ``Discrete(k)``
    (Gamma ``g_i``; not with nudges) and ``decision_steps=k`` holds each action k intervals,
    rewarded by the mean (or, ``decision_reward="sum"``, the sum) of theirs
    (:mod:`~cilia_envs.envs.decisions`; ``max_episode_steps`` then counts decisions). The
    shuttle reward reads no classified mode, so ``observe_mode`` adds nothing here.

    | Index | Action              | Mapping                           | Unit            |
    |-------|---------------------|-----------------------------------|-----------------|
    | 0     | vibration strength  | ``Gamma = gamma_max (a + 1) / 2`` | -               |
    | 1     | body force (nudges) | ``F = force_max a``               | ``gamma V_ref`` |

    ## Observation Space
    ``Box(float32)``:

    | Index   | Observation                                      | Min  | Max |
    |---------|--------------------------------------------------|------|-----|
    | 0       | ``X / (L/2)``, centre over half the track        | -1   | 1   |
    | 1       | ``V_x`` over the last interval (``V_ref``)        | -v_b | v_b |
    | 2       | shuttle task: commanded end ``s`` (+1 right)      | -1   | 1   |
    | 3..     | ``observe_cilia``: each unit's force ``m_i`` along the track | -1 | 1 |

    ``task="none"`` drops index 2. ``v_b = 2 (a(gamma_max) + force_max)`` (``force_max`` only
    with nudges), twice the largest speed the controls sustain; observations are clipped to
    the bounds.

    ## Rewards
    ``task="shuttle"`` (default): ``s dX / X_max`` per interval plus ``arrival_bonus`` (1)
    when the walker reaches 90% of the way to the commanded end, which then flips; minus
    ``gamma_cost Gamma / gamma_max + nudge_cost mean(a_nudge^2)``. ``task="none"``: 0.

    ## Starting State
    At rest at the centre of the track, polarizations ``m_i`` uniform in [-1, 1] (the SI's
    initial condition; ``init="aligned"`` polarizes them all to +1), Gamma = 0.

    ## Episode End
    Truncation after 1000 steps (100 s; registered ``max_episode_steps``). Termination only if
    the engine detects a numerical divergence (``info["diverged"]``); the shuttle task itself
    never ends.

    ## Arguments
    ``gym.make("CiliaWalker1D-v0", **kwargs)``; each kwarg is a field of
    :class:`Walker1DConfig`, an unknown name raises ``TypeError`` and an out-of-range value
    ``ValueError``:

    | Argument | Default | Meaning |
    |----------|---------|---------|
    | ``design`` | ``"bidirectional5"`` | any design of :mod:`cilia_envs.physics.designs` |
    | ``gamma_max`` | 6.0 | Gamma at ``action[0] = 1`` |
    | ``nudges`` | False | add the body-force action |
    | ``force_max`` | 0.5 | nudge force bound (``gamma V_ref``) |
    | ``control_dt`` / ``physics_dt`` | 0.1 s / None (10 ms) | control interval / engine step |
    | ``scheme`` | ``"heun"`` | engine scheme: ``"heun"``, ``"euler"`` or ``"symplectic"`` |
    | ``observe_cilia`` | False | append the units' forces |
    | ``task`` | ``"default"`` (shuttle) | ``"shuttle"``, ``"none"`` or a Task |
    | ``gamma_cost`` / ``nudge_cost`` | 0.01 / 0.05 | reward costs |
    | ``init`` | ``"random"`` | ``"random"``, ``"aligned"``, ``"vortex"`` |
    | ``vibration`` | ``VibrationMap.bidirectional()`` | the Gamma map |
    | ``track_length_cm`` | 15.0 | track length |
    | ``trail_length`` | 100 | rendered trail (steps; kept only with a ``render_mode``) |

    ``info``: ``gamma``, ``mode`` (a :class:`~cilia_envs.analysis.modes.Mode`: TRANSLATION,
    TRAPPED at a wall, STATIC elsewhere), ``time`` (s), ``wall_contact``, ``diverged``,
    ``driven`` (the map's drive ``a(Gamma) > 0``), ``target_end`` (shuttle).

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` returns a 600 x 200 RGB frame of the track from
    above (the walls, the body, its cilia as arrows coloured by the force's direction, the
    trail); ``"human"`` shows the same frames in a matplotlib window after each ``reset`` and
    ``step``; the vector env renders ``rgb_array`` only, one frame per sub-env. A HUD in the
    top-left corner, CiliaWalker2D-v0's, gives ``Gamma``, ``t`` (simulated s), the ``mode``
    (translation, trapped, static) and, for the shuttle task, the ``command`` (``right end``
    or ``left end``). Without a ``render_mode`` nothing is drawn (no trail is kept) and
    ``render()`` warns and returns None.

    ## Vectorized environment
    ``gym.make_vec("CiliaWalker1D-v0", num_envs=256, vectorization_mode="vector_entry_point")``
    gives :class:`CiliaWalker1DVectorEnv`: all sub-envs advance in one compiled engine call,
    between two compiled calls that map the actions to the controls and compute the outputs,
    modes, rewards and observations (no per-sub-env Python for the built-in tasks and maps);
    autoreset modes next-step (default), same-step and disabled; ``vibration`` may be one map
    per sub-env. Sub-env b seeded ``s`` replays this env seeded ``s + b``. From 4 sub-envs the
    engine runs on numba's threads, which sleep when out of work
    (:mod:`cilia_envs.physics.threads`; ``NUMBA_NUM_THREADS=1`` for one thread, the same bits
    either way; ``docs/benchmarks.md``, "Threads").

    ## Saving and restoring
    ``env.unwrapped.get_state()`` returns a picklable, versioned ``EnvState`` holding the walker
    (state and noise-generator rows), the shuttle target, the outputs, the counters and the
    generators (the vector env's: every sub-env's and its autoreset flags), and
    ``set_state(state)`` puts an env made with the same arguments back to it: the same actions
    then replay bit for bit. A state of another env, version or configuration raises
    ``ValueError`` (``docs/saving.md``).

    ## Physics
    Eqs. (rigid_1D_bidirectional) of the SI with the vibration map's controls (model units
    ``l0`` = 5.4 mm, ``t0 = l0 / V_ref`` = 0.5 s):

        M V' + V = a(Gamma) (1/N) sum_i m_i + F_ext
        m_i'     = (1/tau_n) V (1 - m_i^2) + sqrt(2 D_e(Gamma) / tau_n) xi_i

    with elastic walls (``V -> -V``) where the body meets the track's ends, stochastic Heun at
    ``dt = physics_dt / t0`` (0.02 by default; the SI's Euler–Maruyama at 0.01 is
    ``scheme="euler", physics_dt=0.005``, the envs' engine before 0.2). On the bidirectional
    track neither biases the trapped weight beyond its error (Heun at 0.02: +0.012 ± 0.016,
    Euler at 0.01: +0.003 ± 0.014; ``docs/accuracy.md``).
    ``a(Gamma)``, ``D_e(Gamma)`` and ``M`` come from
    :class:`~cilia_envs.physics.vibration.VibrationMap`: in the paper's units
    ``M(Gamma) = 2 (Gamma - 1)`` and ``D(Gamma) = 0.05 (Gamma - 1)^2``, which puts the
    trapped/reversing transition near Gamma = 2 and spontaneous reversals above 3
    (``docs/envs/vibration.md``).

    ## Deviations from the paper
    - The paper has no map from Gamma to the model; ours is a calibrated power law.
    - The walker is the rigid active solid of the SI, not the single-cilium chain; its
      trapped state is the model's (polarization frozen towards the wall), the experiment's is
      a stick-slip cilium pinned at the wall.
    - Body-force nudges have no experimental counterpart beyond the paper's "gentle nudges" by
      hand.

    ## Version History
    - v0 (0.3): ``gamma_levels``, ``decision_steps``, ``decision_reward``, ``info["driven"]``.
    - v0: initial version.
    """

    core_class = Walker1DCore
    config_class = Walker1DConfig


class CiliaWalker1DVectorEnv(CoreVectorEnv):
    """Native vector version of :class:`CiliaWalker1DEnv` (see its docstring)."""

    core_class = Walker1DCore
    config_class = Walker1DConfig
