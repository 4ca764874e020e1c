"""Rebinding (cilia_envs/envs/rebinding.py): a pickled core's calls write into its own arrays."""

from __future__ import annotations

import functools
import pickle

import gymnasium as gym
import numpy as np

from cilia_envs import swarm_v0
from cilia_envs.envs.rebinding import Rebinding


def _add_one(out):
    out += 1.0


class Counter(Rebinding):
    UNBOUND = ("_step",)

    def __init__(self):
        self.values = np.zeros(3)
        self._bind()

    def _bind(self):
        self._step = functools.partial(_add_one, self.values)


def test_an_unpickled_core_steps_its_own_arrays():
    again = pickle.loads(pickle.dumps(Counter()))
    again._step()
    np.testing.assert_array_equal(again.values, 1.0)


def test_the_bound_calls_are_not_pickled():
    counter = Counter()
    assert "_step" not in counter.__getstate__()
    assert "values" in counter.__getstate__()


def test_every_core_left_out_what_it_binds():
    cores = [
        gym.make("CiliaWalker2D-v0").unwrapped.core,
        gym.make("CiliaSingleCilium-v0").unwrapped.core,
        swarm_v0.parallel_env(n_walkers=2, design="square5", arena_radius_cm=6.0).core,
    ]
    for core in cores:
        kept = core.__getstate__()
        assert not set(core.unbound_names()) & set(kept), type(core).__name__
        again = pickle.loads(pickle.dumps(core))
        assert set(core.unbound_names()) <= set(vars(again)) | {"_helper"}
