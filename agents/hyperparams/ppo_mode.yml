# PPO from scratch on translate-or-spin (Gamma only), observing the classified motion: the 2D
# entry of ppo.yml plus ActionRepeat observe_mode (what the shake-while-wrong rule reads; the
# rule on the bare observation scores 0.54, docs/agents.md). A diagnostic beside the warm start
# of ppo_warm.yml:
#   PYTHONPATH=. python agents/train.py --algo ppo --env CiliaWalker2D-v0 \
#       --conf-file agents/hyperparams/ppo_mode.yml --seed 0
CiliaWalker2D-v0:
  n_envs: 32
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  vec_env_wrapper:
    agents.wrappers.ActionRepeat:
      repeat: 10
      observe_mode: true
  n_steps: 64
  batch_size: 512
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: !!float 5e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: 0.0
