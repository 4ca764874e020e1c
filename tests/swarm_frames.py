"""What the swarm frame tests share: the frame drawn by hand, and "only the HUD changed"."""

import numpy as np

from cilia_envs.envs import trails
from cilia_envs.physics.active_solid import unit_forces
from cilia_envs.rendering import draw_swarm

#: Rows and columns of the frame's top-left corner that the HUD covers.
HUD_ROWS, HUD_COLS = 140, 200


def hud_only(frame: np.ndarray, other: np.ndarray) -> bool:
    """Whether ``frame`` differs from ``other`` in the HUD's corner, and nowhere else."""
    changed = np.any(frame != other, axis=-1)
    corner = np.zeros_like(changed)
    corner[:HUD_ROWS, :HUD_COLS] = True
    return changed[corner].sum() > 20 and not changed[~corner].any()


def drawn_by_hand(core, label: str) -> np.ndarray:
    """Arena 0 of a one-arena swarm core, drawn from its arrays with ``label`` as the HUD."""
    return draw_swarm(
        core.position[0],
        core.state.phi,  # one arena: rows 0 .. W - 1
        core.design.positions,
        unit_forces(core.design, core.state),
        core.boundary.radius,
        trails=trails.ordered(core.trail[0], int(core.steps[0])),
        label=label,
    )
