algo: ppo
env: CiliaWalker1D-v0
seed: 2
n_timesteps: 800000
env_kwargs: {}
threads: 1
numba_threads: 1
warm_start: null
