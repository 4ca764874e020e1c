"""The serial and parallel kernels must not share numba cache entries (they once did)."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cilia_envs.physics import kernels
from cilia_envs.physics.schemes import SCHEMES

ROOT = Path(__file__).resolve().parents[2]


def test_every_kernel_copy_has_its_own_cache_files():
    """Serial and parallel, each scheme and unit mix: own index files, one implementation."""
    for dim in (1, 2):
        copies = [
            kernels.compiled_kernel(dim, scheme, units, parallel)
            for scheme in SCHEMES
            for units in (kernels.POLAR, kernels.BISTABLE, kernels.MIXED)
            for parallel in (False, True)
        ]
        names = {k._cache._cache_file._index_name for k in copies}
        assert len(names) == len(copies)
        assert len({k.py_func.__code__ for k in copies}) == 1
        assert kernels.compiled_kernel(dim, "euler", kernels.POLAR, False) is copies[0]


def test_compiled_kernel_rejects_an_unknown_dimension_scheme_or_unit_mix():
    with pytest.raises(ValueError, match="dim must be 1 or 2"):
        kernels.compiled_kernel(3, "euler", kernels.MIXED, False)
    with pytest.raises(ValueError, match="scheme must be one of"):
        kernels.compiled_kernel(2, "rk4", kernels.MIXED, False)
    with pytest.raises(ValueError, match="units must be one of"):
        kernels.compiled_kernel(2, "euler", 7, False)


def test_unit_mix_names_a_pure_design_and_mixed_otherwise():
    assert kernels.unit_mix(np.zeros(4, np.int8)) == kernels.POLAR
    assert kernels.unit_mix(np.ones(4, np.int8)) == kernels.BISTABLE
    assert kernels.unit_mix(np.array([0, 1], np.int8)) == kernels.MIXED
    assert kernels.unit_mix(np.zeros(0, np.int8)) == kernels.MIXED


def test_a_single_env_runs_from_a_cache_a_vector_env_filled(tmp_path):
    """A vector env (parallel kernel) fills the cache; a single env (serial) then loads it."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), "PYTHONPATH": str(ROOT)}
    script = (
        "import sys, numpy as np, gymnasium as gym, cilia_envs\n"
        "if sys.argv[1] == 'vector':\n"
        "    e = gym.make_vec('CiliaWalker1D-v0', num_envs=8,\n"
        "                     vectorization_mode='vector_entry_point')\n"
        "    e.reset(seed=0); e.step(np.zeros((8, 1), np.float32))\n"
        "else:\n"
        "    e = gym.make('CiliaWalker1D-v0'); e.reset(seed=0)\n"
        "    for _ in range(5): e.step(np.zeros(1, np.float32))\n"
        "print('ok')\n"
    )
    for kind in ("vector", "single", "vector"):
        done = subprocess.run(
            [sys.executable, "-c", script, kind],
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert done.returncode == 0, (kind, done.returncode, done.stderr[-1500:])
        assert done.stdout.strip() == "ok"
