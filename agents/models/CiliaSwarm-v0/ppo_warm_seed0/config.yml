CiliaSwarm-v0:
  batch_size: 1024
  clip_range: 0.05
  ent_coef: 0.0
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 1.0e-05
  n_envs: 8
  n_epochs: 4
  n_steps: 256
  n_timesteps: 100000
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 64
    - 64
    log_std_init: -2.0
