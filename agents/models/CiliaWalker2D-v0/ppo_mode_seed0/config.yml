CiliaWalker2D-v0:
  batch_size: 512
  clip_range: 0.2
  ent_coef: 0.0
  gae_lambda: 0.95
  gamma: 0.98
  learning_rate: 0.0005
  n_envs: 32
  n_epochs: 10
  n_steps: 64
  n_timesteps: 1000000
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 64
    - 64
    log_std_init: 0.0
  vec_env_wrapper:
    agents.wrappers.ActionRepeat:
      repeat: 10
      observe_mode: true
