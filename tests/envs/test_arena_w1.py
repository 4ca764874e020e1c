"""The swarm core at W = 1 is the 2D walker's scene, bit for bit (issue 25's one arena core).

Both are the arena core (``envs/arena_core.py``) running copies of the same prepare and
finish, the walker at one walker per sub-env with its tasks and observation, the swarm at W
walkers per arena with its own. Without a task they must compute the same walker: the engine
state, the costs, the mode, the wall contact and the pose entries of the observation. This
test pins that, so the two subclasses cannot drift apart. ``docs/development.md`` ("One arena
core") lists what each adds: the tasks, the observation past the pose, the defaults, the maps
and the step's shapes.
"""

from __future__ import annotations

import numpy as np
import pytest

from cilia_envs.envs.swarm_config import SwarmConfig
from cilia_envs.envs.swarm_core import SwarmCore
from cilia_envs.envs.walker2d import Walker2DConfig, Walker2DCore
from cilia_envs.physics.vibration import VibrationMap

B = 3
#: the 2D walker's default map (the swarm's default is the plain isotropic preset)
MAP = VibrationMap.isotropic_erratic(0.3)


def cores(scheme: str, physics_dt: float, nudges: bool) -> tuple[Walker2DCore, SwarmCore]:
    """A task-free walker core and a one-walker swarm core of the same scene, reset alike."""
    walker = Walker2DCore(
        Walker2DConfig(
            task="none",
            nudges=nudges,
            scheme=scheme,
            physics_dt=physics_dt,
            vibration=MAP,
            observe_mode=False,
        ),
        B,
        render=False,
    )
    swarm = SwarmCore(
        SwarmConfig(
            n_walkers=1,
            design=walker.config.design,
            arena_radius_cm=walker.config.arena_radius_cm,
            nudges=nudges,
            scheme=scheme,
            physics_dt=physics_dt,
            vibration=MAP,
            task="none",
            observe_mode=False,
        ),
        B,
    )
    indices = np.arange(B)
    walker.reset_envs(indices, [np.random.default_rng(10 + b) for b in range(B)])
    swarm.reset_arenas(indices, [np.random.default_rng(10 + b) for b in range(B)], None)
    return walker, swarm


@pytest.mark.parametrize(
    ("scheme", "physics_dt", "nudges"),
    [("heun", 0.01, False), ("symplectic", 0.005, False), ("heun", 0.005, True)],
)
def test_a_one_walker_swarm_steps_as_the_2d_walker(scheme, physics_dt, nudges):
    walker, swarm = cores(scheme, physics_dt, nudges)
    np.testing.assert_array_equal(walker.state.y, swarm.state.y)
    rng = np.random.default_rng(0)
    modes_seen = set()
    for _ in range(150):  # Gamma over the whole range, so the map's noise is drawn too
        actions = rng.uniform(-1.0, 1.0, size=(B, walker.n_actions))
        reward, _ = walker.step(actions, np.ones(B, dtype=bool))
        swarm_reward = swarm.step(actions.reshape(B, 1, -1))
        np.testing.assert_array_equal(walker.state.y, swarm.state.y)
        np.testing.assert_array_equal(reward, swarm_reward[:, 0])  # the costs
        np.testing.assert_array_equal(walker.modes, swarm.modes[:, 0])
        np.testing.assert_array_equal(walker.wall_contact, swarm.contact[:, 0])
        np.testing.assert_array_equal(walker.gamma, swarm.gamma[:, 0])
        np.testing.assert_array_equal(walker.velocity, swarm.velocity[:, 0])
        modes_seen.update(walker.modes.tolist())
    pose = walker.pose_bounds()[0].size
    np.testing.assert_array_equal(walker.observe()[:, :pose], swarm.observe()[:, 0, :pose])
    assert len(modes_seen) > 1  # the comparison saw the classifier change its mind
