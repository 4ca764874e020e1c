"""What CiliaSwarm-v0 observes of an arena: the names of its entries and the arena's summary.

:func:`plate_summary` reduces the W walkers of each arena to the permutation-invariant entries
0–9 of the observation (:data:`SUMMARY`); :class:`~cilia_envs.envs.plate.PlateCore` appends
Gamma, the task's entries (:data:`TASK_OBS`) and, with ``observe_mode``, the task's reward state
(:data:`BAND_OBS`). The env docstring (:class:`~cilia_envs.envs.plate.CiliaSwarmEnv`) has the
table.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import Mode

#: Per-walker motion scores are clipped at this before they are averaged (observation 4, 5).
SCORE_CAP = 3.0
#: Names of the summary entries of the observation, in order (the task's entries follow).
SUMMARY = (
    "spin_fraction",
    "translate_fraction",
    "static_fraction",
    "chirality",
    "mean_omega_score",
    "mean_speed_score",
    "polar_order",
    "radius_mean",
    "radius_std",
    "contact_fraction",
    "gamma",
)
#: Names of the "spin_fraction" task's observation entries.
TASK_OBS = ("commanded_fraction", "time_since_command")
#: Names of the entries ``observe_mode`` appends (the task's reward state, after TASK_OBS).
BAND_OBS = ("driven_spin_fraction", "in_band", "band_clock", "spin_fraction_1s", "spin_fraction_5s")


def plate_summary(
    modes: NDArray[np.int8],
    speed_score: NDArray[np.float64],
    omega_score: NDArray[np.float64],
    velocity: NDArray[np.float64],
    position: NDArray[np.float64],
    radius: float,
    contact: NDArray[np.bool_],
) -> NDArray[np.float64]:
    """``(B, 10)``: the permutation-invariant entries 0–9 of the observation (:data:`SUMMARY`).

    Args:
        modes: ``(B, W)`` :class:`~cilia_envs.analysis.modes.Mode` of each walker.
        speed_score: ``(B, W)`` the classifier's translation score ``|V| / v_ref``
            (:func:`~cilia_envs.analysis.modes.motion_scores`).
        omega_score: ``(B, W)`` its spin score ``omega / (v_ref omega_v)``.
        velocity: ``(B, W, 3)`` interval-mean ``V_x, V_y, omega`` (``V_ref``, rad per ``t0``).
        position: ``(B, W, 2)`` centres (``l0``, arena centre at the origin).
        radius: the ring's radius R (``l0``).
        contact: ``(B, W)`` wall or walker force during the interval.

    Returns:
        Per arena: fractions spinning (either sense), translating, static; chirality
        ``(n_ccw - n_cw) / W``; means of ``min(|omega score|, SCORE_CAP)`` and of
        ``min(speed score, SCORE_CAP)``; the polar order ``|mean_i V_i / |V_i||`` (walkers at
        rest count as zero vectors); the mean and the standard deviation of ``r_i / R``; the
        fraction in contact.
    """
    cw = modes == Mode.ROTATION_CW
    ccw = modes == Mode.ROTATION_CCW
    speed = np.hypot(velocity[..., 0], velocity[..., 1])
    safe = np.where(speed > 0.0, speed, 1.0)
    heading = np.where((speed > 0.0)[..., None], velocity[..., :2] / safe[..., None], 0.0)
    radial = np.hypot(position[..., 0], position[..., 1]) / radius
    return np.stack(
        [
            (cw | ccw).mean(axis=1),
            (modes == Mode.TRANSLATION).mean(axis=1),
            (modes == Mode.STATIC).mean(axis=1),
            ccw.mean(axis=1) - cw.mean(axis=1),
            np.minimum(np.abs(omega_score), SCORE_CAP).mean(axis=1),
            np.minimum(speed_score, SCORE_CAP).mean(axis=1),
            np.hypot(*heading.mean(axis=1).T),
            radial.mean(axis=1),
            radial.std(axis=1),
            contact.mean(axis=1),
        ],
        axis=1,
    )
