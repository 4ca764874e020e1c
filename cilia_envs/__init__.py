"""cilia-envs: fast, validated environments for vibrated ciliary walkers.

Importing the package is cheap: it registers the Gymnasium environments by string entry point
and imports nothing heavy (no numba compilation, no matplotlib). The physics lives in
:mod:`cilia_envs.physics`, the statistics in :mod:`cilia_envs.analysis`.
"""

from cilia_envs.errors import DependencyNotInstalled, SimulationDiverged

__version__ = "0.1.0"

__all__ = ["DependencyNotInstalled", "SimulationDiverged", "__version__"]
