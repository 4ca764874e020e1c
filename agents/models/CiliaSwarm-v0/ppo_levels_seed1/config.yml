CiliaSwarm-v0:
  batch_size: 256
  clip_range: 0.2
  ent_coef: 0.01
  env_kwargs:
    gamma_levels:
    - 0.0
    - 1.5
    - 2.5
    - 4.0
    - 6.0
    decision_steps: 10
    max_episode_steps: 200
  gae_lambda: 0.95
  gamma: 0.98
  learning_rate: 0.0003
  n_envs: 8
  n_epochs: 10
  n_steps: 64
  n_timesteps: 250000
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 64
    - 64
