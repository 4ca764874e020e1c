CiliaSwarm-v0:
  batch_size: 64
  buffer_size: 100000
  env_kwargs:
    gamma_levels:
    - 0.0
    - 1.5
    - 2.5
    - 4.0
    - 6.0
    decision_steps: 10
    max_episode_steps: 200
  exploration_final_eps: 0.05
  exploration_fraction: 0.2
  exploration_initial_eps: 1.0
  gamma: 0.98
  gradient_steps: 2
  learning_rate: 0.0001
  learning_starts: 10000
  n_envs: 8
  n_timesteps: 250000
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 64
    - 64
  target_update_interval: 5000
  train_freq: 1
