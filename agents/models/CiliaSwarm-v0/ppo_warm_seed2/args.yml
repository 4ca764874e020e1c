algo: ppo
env: CiliaSwarm-v0
seed: 2
n_timesteps: 100000
env_kwargs: {}
threads: 1
numba_threads: 1
warm_start: shake-while-off-band
