# PPO for the plate controller CiliaSwarm-v0 (issue 13 §1), rl-baselines3-zoo format like ppo.yml:
#   PYTHONPATH=. python agents/train.py --algo ppo --env CiliaSwarm-v0 \
#       --conf-file agents/hyperparams/ppo_swarm.yml [-n 200000]
# A command holds 500-1000 control steps and a walker changes mode at collisions (seconds apart),
# so, as for CiliaWalker2D-v0, each action is held for 10 intervals (1 s, ActionRepeat) and
# gamma 0.98 per decision is a ~50 s horizon. n_envs arenas of ten walkers run in one engine call.
# The budget is a first setting, not a tuned one (three seeds of it are reported in docs/swarm.md).
CiliaSwarm-v0:
  n_envs: 8
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  vec_env_wrapper:
    agents.wrappers.ActionRepeat:
      repeat: 10
  n_steps: 64
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs:
    net_arch: [64, 64]
