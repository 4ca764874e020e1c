# PPO warm-started by behaviour cloning of a feedback baseline (agents/warm_start.py), rl-zoo
# format; only agents/train.py knows --warm-start (the zoo trains the same entry from scratch):
#   PYTHONPATH=. python agents/train.py --algo ppo --env CiliaWalker2D-v0 \
#       --conf-file agents/hyperparams/ppo_warm.yml --warm-start shake-while-wrong --seed 0
# The policy observes the classified motion (ActionRepeat observe_mode; the rule reads it) and
# decides every control interval, as the rule does. The clone starts at the rule's score, so
# the PPO phase is cautious: small steps (lr 1e-5, clip 0.05, 4 epochs) and little noise
# (log_std -2, Gamma +- 0.4): at lr 3e-5, clip 0.2, 10 epochs and a critic fitted at 1e-4 of
# its loss, 5e4 steps took the clone from 0.75 to 0.57 time in the commanded mode.
CiliaWalker2D-v0:
  n_envs: 32
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  vec_env_wrapper:
    agents.wrappers.ActionRepeat:
      repeat: 1
      observe_mode: true
  n_steps: 256
  batch_size: 1024
  n_epochs: 4
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 1e-5
  clip_range: 0.05
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -2.0

# Single cilium, shuttle with a 2 s dwell: a clone of trap-at-target (Gamma 3 away, 1 at the
# commanded end), then the same cautious PPO phase as above (16 sub-envs: the chain's 2000
# substeps make a cilium step ~100x a walker's).
CiliaSingleCilium-v0:
  n_envs: 16
  n_timesteps: !!float 5e4
  policy: 'MlpPolicy'
  n_steps: 256
  batch_size: 1024
  n_epochs: 4
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 1e-5
  clip_range: 0.05
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -2.0

# The plate controller, hold the fraction spinning at a command (issue 13 §1): a clone of
# shake-while-off-band (Gamma 1.5 while |f - c| <= 0.1, else 6; both read from the
# observation's entries 0 and 11), deciding every control interval as the rule does, then the
# same cautious PPO phase. From scratch (ppo_swarm.yml) PPO stayed below the best constant
# Gamma (docs/swarm.md).
CiliaSwarm-v0:
  n_envs: 8
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  n_steps: 256
  batch_size: 1024
  n_epochs: 4
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 1e-5
  clip_range: 0.05
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -2.0
