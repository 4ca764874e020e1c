algo: ppo
env: CiliaWalker2D-v0
seed: 2
n_timesteps: 3000000
env_kwargs:
  gamma_levels:
  - 0.0
  - 1.1
  - 2.0
  - 3.0
  - 4.5
  - 6.0
  decision_steps: 10
  max_episode_steps: 600
threads: 1
numba_threads: 1
warm_start: null
save_freq: 1000000
