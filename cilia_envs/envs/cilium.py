"""CiliaSingleCilium-v0: one vibrated cilium carrying its share of the walker (SI section 2).

The Gymnasium env and its native vector env over :class:`~cilia_envs.envs.cilium_core.CiliumCore`.
"""

from __future__ import annotations

from cilia_envs.envs.adapters import CoreEnv, CoreVectorEnv
from cilia_envs.envs.cilium_config import CiliumConfig
from cilia_envs.envs.cilium_core import CiliumCore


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
