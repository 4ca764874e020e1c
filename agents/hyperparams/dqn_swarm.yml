# DQN for the plate controller CiliaSwarm-v0 (issue 26), rl-baselines3-zoo format like dqn.yml:
#   PYTHONPATH=. python agents/train.py --algo dqn --env CiliaSwarm-v0 \
#       --conf-file agents/hyperparams/dqn_swarm.yml --seed S
# The env's from-scratch recipe (issue 26; committed as agents/models/CiliaSwarm-v0/
# dqn_levels_seed{0,1,2}): the recipe that took the single cilium past its rule (dqn.yml) on
# ppo_swarm.yml's interface (five Gamma levels, 1 s decisions, 200 an episode, so n_timesteps
# counts decisions) and its budget (2.5e5 decisions, 16-20 min a run on the shared machine);
# all fixed before training:
# * a replay buffer of 1e5 decisions (500 episodes) and 1e4 random decisions before learning;
# * train_freq 1 vector step (8 decisions) with gradient_steps 2: 1 update per 4 decisions;
# * target net copied every 5e3 decisions; epsilon from 1 to 0.05 over the first 20 %;
# * gamma 0.98 per 1 s decision, PPO's (~50 s, the command's hold).
# Adopted if seeds 1 and 2 held up as seed 0 did: every seed is above Gamma 6 and the rule,
# paired, on both protocol sets (0.554-0.619 in band; docs/swarm.md).
CiliaSwarm-v0:
  n_envs: 8
  n_timesteps: !!float 2.5e5
  policy: 'MlpPolicy'
  env_kwargs:
    gamma_levels: [0.0, 1.5, 2.5, 4.0, 6.0]
    decision_steps: 10
    max_episode_steps: 200
  learning_rate: !!float 1e-4
  buffer_size: 100000
  learning_starts: 10000
  batch_size: 64
  train_freq: 1
  gradient_steps: 2
  target_update_interval: 5000
  exploration_fraction: 0.2
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.05
  gamma: 0.98
  policy_kwargs:
    net_arch: [64, 64]
