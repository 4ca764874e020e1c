"""Write ``docs/envs/<id>.md`` for the swarm layer's Gymnasium envs (``cilia_envs.SWARM_ENV_IDS``).

The walker envs' generator (:mod:`build_env_pages`) does the work: the same frame (150 steps at
Gamma = 2.5 from ``init="aligned"``) and the same page layout from the env docstring.

PYTHONPATH=. python docs/build_swarm_pages.py
"""

from __future__ import annotations

from build_env_pages import build

import cilia_envs

if __name__ == "__main__":
    for env_id in cilia_envs.SWARM_ENV_IDS:
        print("wrote", build(env_id))
