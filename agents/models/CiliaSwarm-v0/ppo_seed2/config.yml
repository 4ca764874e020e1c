CiliaSwarm-v0:
  batch_size: 256
  clip_range: 0.2
  ent_coef: 0.0
  gae_lambda: 0.95
  gamma: 0.98
  learning_rate: 0.0003
  n_envs: 8
  n_epochs: 10
  n_steps: 64
  n_timesteps: 200000
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 64
    - 64
  vec_env_wrapper:
    agents.wrappers.ActionRepeat:
      repeat: 10
