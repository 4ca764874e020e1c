"""The 2D scenes' arena (cilia_envs/envs/arena.py): one ring, one set of bounds."""

from __future__ import annotations

import math

import gymnasium as gym
import pytest

from cilia_envs import swarm_v0
from cilia_envs.envs.arena import disk_arena, velocity_bounds
from cilia_envs.physics.boundaries import DiskArena
from cilia_envs.physics.designs import get_design
from cilia_envs.rendering import BODY_MARGIN

SQUARE5 = get_design("square5")


def test_the_body_meets_the_wall_at_the_radius_in_cm():
    arena = disk_arena(8.0, 0.54, SQUARE5)
    assert arena.radius == pytest.approx(8.0 / 0.54 + DiskArena().sigma - BODY_MARGIN)
    assert arena.n_pinned == 200


@pytest.mark.parametrize("radius_cm", [8.0, 18.0, 40.0])
def test_pinned_particles_keep_the_sis_spacing_at_any_size(radius_cm):
    arena = disk_arena(radius_cm, 0.54, SQUARE5)
    spacing = 2.0 * math.pi * arena.radius / arena.n_pinned
    si_spacing = 2.0 * math.pi * 30.0 / 200  # the SI: 200 on a ring of 30 l0
    assert spacing <= si_spacing + 1e-9
    assert arena.n_pinned >= 200


def test_a_ring_too_small_for_the_design_names_the_argument():
    with pytest.raises(ValueError, match=r"arena_radius_cm = 1\.0 is too small for design"):
        disk_arena(1.0, 0.54, SQUARE5)


def test_the_walker_and_the_swarm_build_the_same_arena():
    for radius_cm in (8.0, 20.0):
        walker = gym.make("CiliaWalker2D-v0", arena_radius_cm=radius_cm).unwrapped.core
        swarm = swarm_v0.parallel_env(
            n_walkers=1, design="square5", arena_radius_cm=radius_cm, vibration=walker.maps[0]
        ).core
        assert walker.boundary == swarm.boundary
        assert walker.speed_bound == swarm.speed_bound
        assert walker.rate_bound == swarm.rate_bound


def test_velocity_bounds_are_twice_what_the_controls_sustain():
    v_b, w_b = velocity_bounds(1.5, 0.7, 0.2, SQUARE5)
    assert v_b == pytest.approx(2 * (1.5 + 0.7))
    assert w_b == pytest.approx(2 * (1.5 * SQUARE5.max_rotation_rate + 0.2))
