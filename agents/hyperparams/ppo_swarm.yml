# PPO for the plate controller CiliaSwarm-v0 (issue 13 §1), rl-baselines3-zoo format like ppo.yml:
#   PYTHONPATH=. python agents/train.py --algo ppo --env CiliaSwarm-v0 \
#       --conf-file agents/hyperparams/ppo_swarm.yml [-n 200000]
# From scratch since 0.3, as CiliaWalker2D-v0's entry: the Gamma is one of five levels (stop,
# the rule's hold 1.5, 2.5, 4, the shake 6; a Discrete action), each decision holds it 1 s (10
# intervals, one env call, the mean reward), an episode is the registered 200 s = 200 decisions,
# the reward is the time in the band (reward="band", the default since 0.3; the 0.2 reward
# -|f - c| ties the rule with a constant Gamma: 0.181 against 0.183) and the observation shows
# the band state (observe_mode). gamma 0.98 per 1 s decision: a ~50 s horizon, the command's
# hold; ent_coef 0.01 as for the walker. n_envs arenas of ten walkers run in one engine call;
# 2.5e5 decisions fit the 30 min budget of this env (its step costs ~20x a walker's).
CiliaSwarm-v0:
  n_envs: 8
  n_timesteps: !!float 2.5e5
  policy: 'MlpPolicy'
  env_kwargs:
    gamma_levels: [0.0, 1.5, 2.5, 4.0, 6.0]
    decision_steps: 10
    max_episode_steps: 200
  n_steps: 64
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.01
  clip_range: 0.2
  policy_kwargs:
    net_arch: [64, 64]
