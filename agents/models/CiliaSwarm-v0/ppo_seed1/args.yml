algo: ppo
env: CiliaSwarm-v0
seed: 1
n_timesteps: 200000
env_kwargs: {}
threads: 1
numba_threads: 1
warm_start: null
