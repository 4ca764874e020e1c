# PPO hyperparameters in rl-baselines3-zoo's format, keyed by env id:
#   python -m rl_zoo3.train --gym-packages cilia_envs --env CiliaWalker2D-v0 --algo ppo \
#       --conf-file agents/hyperparams/ppo.yml [--env-kwargs nudges:True]
#   PYTHONPATH=. python agents/train.py --algo ppo --env CiliaWalker2D-v0 [--env-kwargs nudges:True]
# agents/train.py reads the same file (keys: see agents/run_spec.py). n_timesteps is the budget
# of the runs in docs/agents.md (under 30 minutes each on the shared 2-core machine).
# A new env (e.g. CiliaSingleCilium-v0) is one more entry.

# Translate or spin (task="modes", Gamma only). A command holds 1500-3000 control steps; a re-draw
# (shake the cilia at the top of the range while the motion is wrong) takes 1-3 s. Each action
# is held for 10 intervals (1 s, agents.wrappers.ActionRepeat): a new Gamma every 0.1 s averages
# the exploration noise away and the policy never shakes (2e6 steps of plain PPO, with or without
# gSDE, stayed at the open-loop level). gamma 0.98 per 1 s decision: a ~50 s horizon. n_timesteps
# counts decisions (1e6 = 1e7 control intervals); 3e5 of them still scored at the open-loop level.
CiliaWalker2D-v0:
  n_envs: 32
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  vec_env_wrapper:
    agents.wrappers.ActionRepeat:
      repeat: 10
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

# Shuttle between the ends of the track (Gamma only).
# A start with action noise of std 1 (Gamma +- 3) keeps the walker disordered and learns
# slowly (ep_rew_mean 2.4 after 2.5e5 steps vs 20 for Gamma = 2.5): start at std 0.37.
CiliaWalker1D-v0:
  n_envs: 32
  n_timesteps: !!float 8e5
  policy: 'MlpPolicy'
  n_steps: 256
  batch_size: 512
  n_epochs: 5
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  gamma: 0.99
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.0

# Single cilium, shuttle with a 2 s dwell (Gamma only). 2000 physics steps per control step make
# the env ~100x costlier than the walkers', hence fewer sub-envs and steps; an interval is 25 ms,
# a crossing ~4 s = 160 steps, hence gamma = 0.995.
CiliaSingleCilium-v0:
  n_envs: 16
  n_timesteps: !!float 4e5
  policy: 'MlpPolicy'
  n_steps: 256
  batch_size: 512
  n_epochs: 5
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.0
