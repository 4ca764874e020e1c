"""cilia-envs: fast, validated environments for vibrated ciliary walkers.

Importing the package is cheap: it registers the Gymnasium environments by string entry point
and imports nothing heavy (no numba compilation, no matplotlib). The physics lives in
:mod:`cilia_envs.physics`, the statistics in :mod:`cilia_envs.analysis`.

It first points numba's cache at a per-user folder (:mod:`cilia_envs._cache`), before any
submodule defines a cached kernel; importing a submodule runs this file first, so that holds for
``import cilia_envs.physics.kernels`` too.
"""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _installed_version

from gymnasium.envs.registration import register  # neither import loads numba

from cilia_envs._cache import configure_numba_cache
from cilia_envs.errors import DependencyNotInstalled, SimulationDiverged

configure_numba_cache()

try:  # one source: pyproject.toml's version, as installed (docs/versioning.md)
    __version__ = _installed_version("cilia-envs")
except PackageNotFoundError:  # a checkout on sys.path that was never installed
    __version__ = "0+unknown"

#: Environment ids registered with Gymnasium by importing the package: every suite that
#: iterates them (the checkers, saving and restoring, the fuzz and soak runs, the env
#: benchmark) covers all four.
ENV_IDS = ("CiliaWalker1D-v0", "CiliaWalker2D-v0", "CiliaSingleCilium-v0", "CiliaSwarm-v0")
#: Gymnasium ids of the swarm layer (``cilia_envs.envs.plate``; also in :data:`ENV_IDS`).
SWARM_ENV_IDS = ("CiliaSwarm-v0",)

register(
    id="CiliaWalker1D-v0",
    entry_point="cilia_envs.envs.walker1d:CiliaWalker1DEnv",
    vector_entry_point="cilia_envs.envs.walker1d:CiliaWalker1DVectorEnv",
    max_episode_steps=1000,
)
register(
    id="CiliaWalker2D-v0",
    entry_point="cilia_envs.envs.walker2d:CiliaWalker2DEnv",
    vector_entry_point="cilia_envs.envs.walker2d:CiliaWalker2DVectorEnv",
    # 600 s: about three command changes of the default task (hold times 150-300 s)
    max_episode_steps=6000,
)
register(
    id="CiliaSingleCilium-v0",
    entry_point="cilia_envs.envs.cilium:CiliaSingleCiliumEnv",
    vector_entry_point="cilia_envs.envs.cilium:CiliaSingleCiliumVectorEnv",
    max_episode_steps=1000,
)

register(
    id="CiliaSwarm-v0",
    entry_point="cilia_envs.envs.plate:CiliaSwarmEnv",
    vector_entry_point="cilia_envs.envs.plate:CiliaSwarmVectorEnv",
    max_episode_steps=2000,  # 200 s: two to three commands (holds of 50-100 s)
)

__all__ = [
    "ENV_IDS",
    "SWARM_ENV_IDS",
    "DependencyNotInstalled",
    "SimulationDiverged",
    "__version__",
]
