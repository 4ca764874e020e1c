"""Single vibrated cilium: a chain of axial and torsional springs on a vibrating plate (SI 2).

Import from here: :class:`CiliumParams` (parameters and the paper's readings),
:func:`initial_state`, :func:`advance` (the batched fast kernel), :func:`simulate` and
:func:`simulate_ivp` (fast and reference integration), and :func:`analyse` (regime, cruise
speed, <V_x^2>). The compression test lives in :mod:`.compression`.
"""

from cilia_envs.physics.cilium.params import CiliumParams
from cilia_envs.physics.cilium.simulate import (
    DEFAULT_DT,
    CiliumState,
    Trajectory,
    advance,
    initial_state,
    simulate,
    simulate_ivp,
)

__all__ = [
    "DEFAULT_DT",
    "CiliumParams",
    "CiliumState",
    "Trajectory",
    "advance",
    "initial_state",
    "simulate",
    "simulate_ivp",
]
