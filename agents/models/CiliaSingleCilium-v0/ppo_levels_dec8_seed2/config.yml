CiliaSingleCilium-v0:
  batch_size: 512
  clip_range: 0.2
  ent_coef: 0.01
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
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.0003
  n_envs: 16
  n_epochs: 5
  n_steps: 128
  n_timesteps: 800000
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 64
    - 64
