# PPO hyperparameters in rl-baselines3-zoo's format, keyed by env id:
#   python -m rl_zoo3.train --gym-packages cilia_envs --env CiliaWalker2D-v0 --algo ppo \
#       --conf-file agents/hyperparams/ppo.yml [--env-kwargs nudges:True]
#   PYTHONPATH=. python agents/train.py --algo ppo --env CiliaWalker2D-v0 [--env-kwargs nudges:True]
# agents/train.py reads the same file (keys: see agents/run_spec.py). n_timesteps is the budget
# of the runs in docs/agents.md (under 30 minutes each on the shared 2-core machine).
# A new env (e.g. CiliaSingleCilium-v0) is one more entry.

# Translate or spin (task="modes", Gamma only), learned from scratch (no teacher, no warm start).
# The env gives the learner what the trial of issue 26 found it needs:
# * the observation shows what the reward reads (observe_mode, the default since 0.3: the
#   classified mode, how long it has held, the last Gamma, 1 s / 5 s speed and rotation);
# * Gamma is one of six levels (a Discrete action: stop, the vortex hold 1.1, 2, the
#   translation hold 3, 4.5, the shake 6): a Gaussian head cannot represent the stop/shake mix
#   a memoryless policy needs, and its noise on a continuous Gamma every 0.1 s averages away;
# * each decision holds its level for 10 control intervals (1 s) inside one env call, rewarded
#   by the mean of its intervals (a sum stalls PPO: ~100x the value loss, clipped gradients);
#   600 decisions = the registered 600 s (max_episode_steps counts env steps, i.e. decisions).
# gamma 0.995 per 1 s decision: a ~200 s horizon, the command's hold (0.98's ~50 s left the worst
# of three seeds 0.03-0.06 below the rule; docs/agents.md); ent_coef 0.01 keeps the shake
# explored (without it the walker waits for a spontaneous switch). n_timesteps counts decisions.
CiliaWalker2D-v0:
  n_envs: 32
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  env_kwargs:
    gamma_levels: [0.0, 1.1, 2.0, 3.0, 4.5, 6.0]
    decision_steps: 10
    max_episode_steps: 600
  n_steps: 64
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 5e-4
  ent_coef: 0.01
  clip_range: 0.2
  policy_kwargs:
    net_arch: [64, 64]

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

# Single cilium, shuttle with a 2 s dwell (Gamma only), learned from scratch with the 2D recipe:
# six Gamma levels (stop, the trap 1, 1.5, the rule's travel values 2.4 and 3, 4), each held for
# 8 intervals of 25 ms (0.2 s decisions) inside one env call, rewarded by the mean of its
# intervals; 125 decisions = the registered 25 s. gamma 0.99 per 0.2 s decision (a ~20 s
# horizon: a crossing takes ~4 s, a dwell 2 s); ent_coef 0.01 keeps the levels explored. The
# cilium's chain (2000 physics steps per interval) makes a decision ~50x a walker's, so 8e5
# decisions (6.4e6 intervals) take 19-38 min on this 2-core machine (quiet to loaded); 0.1 s
# decisions and 4e5 of them left every seed short of the rule (docs/agents.md).
CiliaSingleCilium-v0:
  n_envs: 16
  n_timesteps: !!float 8e5
  policy: 'MlpPolicy'
  env_kwargs:
    gamma_levels: [0.0, 1.0, 1.5, 2.4, 3.0, 4.0]
    decision_steps: 8
    max_episode_steps: 125
  n_steps: 128
  batch_size: 512
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.01
  clip_range: 0.2
  policy_kwargs:
    net_arch: [64, 64]
