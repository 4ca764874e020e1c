CiliaWalker2D-v0:
  batch_size: 512
  clip_range: 0.2
  ent_coef: 0.01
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
  gae_lambda: 0.95
  gamma: 0.995
  learning_rate: 0.0005
  n_envs: 32
  n_epochs: 10
  n_steps: 64
  n_timesteps: 3000000
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 64
    - 64
