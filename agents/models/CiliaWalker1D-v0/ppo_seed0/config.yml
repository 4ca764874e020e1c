CiliaWalker1D-v0:
  batch_size: 512
  clip_range: 0.2
  ent_coef: 0.0
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.0003
  n_envs: 32
  n_epochs: 5
  n_steps: 256
  n_timesteps: 800000
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 64
    - 64
    log_std_init: -1.0
