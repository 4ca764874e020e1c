"""A cold start with the compile helper gives the same steps as one without it.

The walkers start theirs early (``compile_ahead.spawn`` at construction, the jobs handed over
once the arguments exist); the cilium starts its own once it has them.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from cilia_envs.physics import compile_ahead

_SCRIPT = """
import json, sys
import numpy as np, gymnasium as gym
import cilia_envs
from cilia_envs.physics import compile_ahead
started = []
original = compile_ahead.start
compile_ahead.start = lambda *args: started.append(original(*args)) or started[-1]
env = gym.make(sys.argv[1])
obs = [env.reset(seed=3)[0].tolist()]
for k in range(3):
    obs.append(env.step(np.full(env.action_space.shape, 0.5 - 0.3 * k, np.float32))[0].tolist())
print(json.dumps({"helper": any(p is not None for p in started), "obs": obs}))
"""


def _cold_run(env_id: str, tmp_path, enable: str) -> dict:
    cache = tmp_path / f"cache-{enable}"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), compile_ahead.ENABLE_VARIABLE: enable}
    out = subprocess.check_output(
        [sys.executable, "-c", _SCRIPT, env_id], env=env, text=True, timeout=600
    )
    return json.loads(out.splitlines()[-1])


@pytest.mark.parametrize("env_id", ["CiliaWalker1D-v0", "CiliaSingleCilium-v0"])
def test_a_cold_start_with_the_helper_steps_exactly_as_without(env_id, tmp_path):
    if not compile_ahead.enabled():
        pytest.skip("one core: no helper is started")
    with_helper = _cold_run(env_id, tmp_path, "1")
    without = _cold_run(env_id, tmp_path, "0")
    assert with_helper["helper"]  # the cold cache made it start one
    assert not without["helper"]
    assert with_helper["obs"] == without["obs"]
