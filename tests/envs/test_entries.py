"""The one finiteness rule of the compiled observations, against NumPy."""

from __future__ import annotations

import numpy as np
import pytest

from cilia_envs.envs.entries import clip_entry, nan_to_num_value

BOUNDS = np.array([[-1.0, 0.0], [1.0, 2.0]], dtype=np.float32)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, 0.3, -7.0, 1.5, 1e300])
def test_clip_entry_reads_nan_as_zero_then_clips_as_float32(value):
    for j in range(2):
        expected = np.float32(np.clip(0.0 if np.isnan(value) else value, *BOUNDS[:, j]))
        assert clip_entry(value, BOUNDS, j) == expected


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, 2.5])
def test_nan_to_num_value_is_numpys(value):
    assert nan_to_num_value(value) == np.nan_to_num(value)


def test_every_envs_observation_stays_finite_for_a_nan_state():
    """The cilium's compiled observation reads NaN as 0 too (it clipped NaN through before)."""
    import gymnasium as gym

    import cilia_envs  # noqa: F401 (registers the envs)

    env = gym.make("CiliaSingleCilium-v0")
    env.reset(seed=0)
    core = env.unwrapped.core
    core.state.V[:] = np.nan
    core._observe(np.arange(1))
    assert np.all(np.isfinite(core.observe()))
