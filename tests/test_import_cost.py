"""What a fresh interpreter loads for ``import cilia_envs`` and for the cilium env.

Each import runs in its own subprocess from the repository root (``python -c`` puts the working
directory first on ``sys.path``, so the tree under test is imported, not an installed copy).
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Modules that cost a second or more to import and that a plain ``import cilia_envs`` must not
#: load: the reference solver's scipy.integrate, the agents' torch, plotting, the swarm's
#: PettingZoo and the compiler.
HEAVY = ("scipy.integrate", "torch", "matplotlib", "pettingzoo", "numba")


def loaded_after(statement: str) -> set[str]:
    """The modules of ``HEAVY`` in ``sys.modules`` after ``statement`` in a fresh process."""
    report = f"print(json.dumps(sorted(set(sys.modules).intersection({HEAVY!r}))))"
    code = f"import json, sys\n{statement}\n{report}"
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    return set(json.loads(result.stdout))


def test_the_probe_sees_a_heavy_import():
    # the check itself can fail: importing the reference solver's module loads scipy.integrate
    assert "scipy.integrate" in loaded_after("import scipy.integrate")


def test_importing_the_package_loads_nothing_heavy():
    assert loaded_after("import cilia_envs") == set()


@pytest.mark.parametrize(
    "module", ["cilia_envs.envs.cilium", "cilia_envs.physics.cilium", "cilia_envs.cli"]
)
def test_the_cilium_model_does_not_import_the_reference_solver(module):
    # scipy.integrate is needed only by simulate_ivp (the rk45-paper method); it is imported there
    assert "scipy.integrate" not in loaded_after(f"import {module}")


def test_the_one_plate_swarm_env_does_not_import_pettingzoo():
    # CiliaSwarm-v0 is a Gymnasium env over the swarm core; only swarm_v0's module needs PettingZoo
    loaded = loaded_after("import gymnasium as gym, cilia_envs; gym.make('CiliaSwarm-v0')")
    assert "pettingzoo" not in loaded
    assert "pettingzoo" in loaded_after("import cilia_envs.swarm_v0")
