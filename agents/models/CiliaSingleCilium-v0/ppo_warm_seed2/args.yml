algo: ppo
env: CiliaSingleCilium-v0
seed: 2
n_timesteps: 50000
env_kwargs: {}
threads: 1
numba_threads: 1
warm_start: trap-at-target
