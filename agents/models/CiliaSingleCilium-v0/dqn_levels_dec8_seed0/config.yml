CiliaSingleCilium-v0:
  batch_size: 64
  buffer_size: 100000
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
  exploration_final_eps: 0.05
  exploration_fraction: 0.2
  exploration_initial_eps: 1.0
  gamma: 0.99
  gradient_steps: 4
  learning_rate: 0.0001
  learning_starts: 10000
  n_envs: 16
  n_timesteps: 400000
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 64
    - 64
  target_update_interval: 5000
  train_freq: 1
