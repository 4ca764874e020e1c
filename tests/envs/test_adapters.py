"""The adapters' next-step autoreset holds the sub-envs it has just reset (no step and undo).

``CoreVectorEnv.step`` resets the sub-envs that ended on the previous step and steps the batch
with them inactive; every core then leaves an inactive row exactly as it was
(:meth:`~cilia_envs.envs.interface.EnvCore.step`). Checked on the saved state of every
registered env: each array of the held sub-env keeps its bytes, the stepped one's engine moves.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import cilia_envs

B = 2
KWARGS = {"CiliaSwarm-v0": {"n_walkers": 3}}


def _rows(array: np.ndarray, b: int) -> np.ndarray:
    """Sub-env ``b``'s part of a batched array: row ``b``, or its block of per-walker rows."""
    per_env = array.shape[0] // B
    return array[b * per_env : (b + 1) * per_env]


@pytest.mark.parametrize("env_id", cilia_envs.ENV_IDS)
def test_an_inactive_sub_env_is_left_as_it_was(env_id):
    vec = gym.make_vec(
        env_id, num_envs=B, vectorization_mode="vector_entry_point", **KWARGS.get(env_id, {})
    )
    vec.reset(seed=3)
    vec.step(vec.action_space.sample())
    vec.reset(options={"reset_mask": np.array([True, False])})  # as the autoreset does
    before = vec.get_state()
    actions = np.full((B, vec.single_action_space.shape[0]), 0.6)
    reward, _ = vec.core.step(actions, np.array([False, True]))
    after = vec.get_state()
    assert reward[0] == 0.0
    batched = [k for k, v in before.arrays.items() if v.ndim and v.shape[0] % B == 0]
    assert batched, "the state lists no per-sub-env array"
    for key in batched:
        assert _rows(after.arrays[key], 0).tobytes() == _rows(before.arrays[key], 0).tobytes(), key
    moved = [
        k
        for k in batched
        if not np.array_equal(_rows(after.arrays[k], 1), _rows(before.arrays[k], 1))
    ]
    assert moved, "the active sub-env did not step"
