"""cilia_envs/envs/trails.py: one ring-buffer convention for the walker, cilium and swarm trails."""

import gymnasium as gym
import numpy as np

import cilia_envs  # noqa: F401 (registers the envs)
from cilia_envs.envs import trails


def test_in_order_returns_the_set_rows_oldest_first():
    ring = np.full((4, 1), np.nan)
    ring[0], ring[1] = 1.0, 2.0  # two samples, latest at slot 1
    np.testing.assert_array_equal(trails.trail_in_order(ring, 1)[:, 0], [1.0, 2.0])
    np.testing.assert_array_equal(trails.trail_in_order(np.zeros((0, 2)), 5), np.zeros((0, 2)))


def test_record_keeps_the_last_length_positions_of_each_system_against_a_list():
    rng = np.random.default_rng(0)
    trail = np.full((3, 2, 4, 2), np.nan)  # 3 systems of 2 trackers, length 4
    trails.restart(trail, np.arange(3), np.zeros((3, 2, 2)))
    history = [[np.zeros((2, 2))] for _ in range(3)]
    steps = np.zeros(3, dtype=np.int64)
    for _ in range(9):
        moving = rng.random(3) < 0.7  # systems step at their own pace, as after resets
        positions = rng.normal(size=(3, 2, 2))
        steps = steps + moving
        keep = trail.copy()
        trails.record(trail, positions, steps)
        trail[~moving] = keep[~moving]  # only the systems that stepped wrote
        for b in np.flatnonzero(moving):
            history[b].append(positions[b])
    for b in range(3):
        expected = np.array(history[b][-4:])  # (k, 2 trackers, 2)
        got = trails.ordered(trail[b], int(steps[b]))
        got = got[:, np.all(np.isfinite(got), axis=(0, 2))]
        np.testing.assert_array_equal(got.transpose(1, 0, 2), expected)


def test_no_trail_costs_nothing_and_records_nothing():
    trail = np.zeros((2, 0, 2))
    trails.restart(trail, [0], np.ones((1, 2)))
    trails.record(trail, np.ones((2, 2)), np.array([3, 4]))
    assert trail.size == 0


def test_the_cilium_render_draws_the_last_positions_in_order():
    env = gym.make("CiliaSingleCilium-v0", render_mode="rgb_array", trail_length=3).unwrapped
    env.reset(seed=0)
    seen = [float(env.core.position[0, 0])]
    for _ in range(5):
        env.step(np.array([1.0], np.float32))
        seen.append(float(env.core.position[0, 0]))
    core = env.core
    drawn = trails.trail_in_order(core.trail[0], int(core.steps[0]))[:, 0]
    np.testing.assert_array_equal(drawn, seen[-3:])
