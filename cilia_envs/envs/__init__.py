"""Gymnasium environments of the ciliary walkers (thin adapters over the batched engine).

* ``CiliaWalker1D-v0`` (:mod:`~cilia_envs.envs.walker1d`): the bidirectional walker on a track.
* ``CiliaWalker2D-v0`` (:mod:`~cilia_envs.envs.walker2d`): an isotropic walker in the arena.
* ``CiliaSingleCilium-v0`` (:mod:`~cilia_envs.envs.cilium`): one vibrated cilium on a track.
* ``CiliaSwarm-v0`` (:mod:`~cilia_envs.envs.plate`): many walkers on one plate, one Gamma.
* ``swarm_v0`` (:mod:`~cilia_envs.envs.swarm_env`, PettingZoo; entry module
  ``cilia_envs.swarm_v0``): the same arena with one agent per walker, over
  :mod:`~cilia_envs.envs.swarm_core`.

All are registered by ``import cilia_envs`` with string entry points, their native vector
envs as ``vector_entry_point``; :mod:`~cilia_envs.envs.sb3` adapts a vector env to
Stable-Baselines3.
"""
