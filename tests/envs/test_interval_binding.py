"""A core's interval is bound to its own arrays, by name, and rebound after pickling.

The walker cores (one walker per sub-env) and the swarm's (W walkers per arena) bind the same
class, :class:`~cilia_envs.envs.interval_binding.BoundInterval`, with their copies of the one
prepare and the one finish.
"""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np

import cilia_envs  # noqa: F401 (registers the envs)
from cilia_envs.envs.interval_binding import BoundInterval
from cilia_envs.envs.swarm_config import SwarmConfig
from cilia_envs.envs.swarm_core import SwarmCore


def test_a_core_binds_its_own_arrays_into_the_bundles():
    """The bundles hold the core's arrays, not copies (the calls write them in place)."""
    core = gym.make("CiliaWalker2D-v0").unwrapped.core
    bound = core._bound
    assert bound.finish_args.out is core.outputs
    assert bound.finish_args.task_state is core.task.state
    assert bound.prepare_args.status is core.state.status
    assert bound.observe_args.obs is core._obs
    pickled = pickle.loads(pickle.dumps(core))  # rebound to the copy's own arrays
    assert pickled._bound.observe_args.out is pickled.outputs
    assert np.shares_memory(pickled.position, pickled.outputs)  # the views are views again
    pickled.outputs["gamma"][0] = 2.5
    assert pickled.gamma[0] == 2.5


def test_the_bound_calls_run_one_interval_on_the_cores_arrays():
    env = gym.make("CiliaWalker2D-v0")
    env.reset(seed=1)
    core = env.unwrapped.core
    bound, every = core._bound, np.ones(1, dtype=bool)
    before = core.state.time.copy()
    assert bound.prepare(np.array([[0.5]]), every) == -1
    assert core.gamma[0] == 4.5  # Gamma = gamma_max (a + 1) / 2, written into the core's out
    bound.run_engine()
    assert core.state.time[0] == before[0]  # the finish advances the clock, not the kernel
    bound.finish(every)
    assert core.state.time[0] > before[0]


def test_prepare_names_a_non_finite_action_and_writes_nothing():
    core = gym.make("CiliaWalker2D-v0").unwrapped.core
    gamma = core.gamma.copy()
    assert core._bound.prepare(np.array([[np.nan]]), np.ones(1, dtype=bool)) == 0
    np.testing.assert_array_equal(core.gamma, gamma)


def test_the_swarm_binds_the_same_interval_with_a_row_per_walker():
    """W rows per arena: the per-row table repeats the arena's, the buffers have B W rows."""
    B, W = 3, 4
    swarm = SwarmCore(SwarmConfig(n_walkers=W, arena_radius_cm=9.0), B)
    walker = gym.make("CiliaWalker2D-v0").unwrapped.core
    assert type(swarm._bound) is type(walker._bound) is BoundInterval
    bound = swarm._bound
    assert bound.per_env.shape[0] == B * W
    np.testing.assert_array_equal(bound.per_env, np.repeat(bound.per_env[::W], W, axis=0))
    assert bound.kernel_drive.shape == (B * W, 1)
    assert bound.terminated.shape == (B,)
    assert np.shares_memory(bound.finish_args.modes, swarm.modes)
    assert np.shares_memory(bound.finish_args.trail, swarm.trail)
    assert bound.finish_args.task_state is swarm.task.state
    assert bound.observe is None  # the swarm observes on demand (observe_swarm)
    assert bound.start_helper(None) is None  # only the walker envs' calls have a helper key
    pickled = pickle.loads(pickle.dumps(swarm))
    assert pickled._bound.finish_args.out is pickled.outputs
    assert np.shares_memory(pickled._bound.finish_args.modes, pickled.modes)
