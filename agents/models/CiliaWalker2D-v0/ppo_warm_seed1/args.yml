algo: ppo
env: CiliaWalker2D-v0
seed: 1
n_timesteps: 300000
env_kwargs: {}
threads: 1
numba_threads: 1
warm_start: shake-while-wrong
