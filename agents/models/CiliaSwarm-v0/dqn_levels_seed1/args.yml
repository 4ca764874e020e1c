algo: dqn
env: CiliaSwarm-v0
seed: 1
n_timesteps: 250000
env_kwargs:
  gamma_levels:
  - 0.0
  - 1.5
  - 2.5
  - 4.0
  - 6.0
  decision_steps: 10
  max_episode_steps: 200
threads: 1
numba_threads: 1
warm_start: null
save_freq: null
