"""swarm_v0: the versioned PettingZoo entry points of the multi-walker arena.

``parallel_env`` (primary), ``env`` and ``raw_env`` (turn-based, by ``parallel_to_aec``); see
:class:`cilia_envs.envs.swarm_env.SwarmParallelEnv` for the spaces, rewards and physics.
"""

from cilia_envs.envs.swarm_env import SwarmParallelEnv, env, parallel_env, raw_env

__all__ = ["SwarmParallelEnv", "env", "parallel_env", "raw_env"]
