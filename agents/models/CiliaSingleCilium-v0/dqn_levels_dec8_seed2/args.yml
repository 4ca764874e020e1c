algo: dqn
env: CiliaSingleCilium-v0
seed: 2
n_timesteps: 400000
env_kwargs:
  gamma_levels:
  - 0.0
  - 1.0
  - 1.5
  - 2.4
  - 3.0
  - 4.0
  decision_steps: 8
  max_episode_steps: 125
threads: 1
numba_threads: 1
warm_start: null
save_freq: null
