"""Baseline agents for the cilia-envs walkers: training, evaluation protocol, baselines.

This folder sits on top of the package (imports go ``cilia_envs`` <- ``agents``, never back) and
is not installed with it: run its scripts from a checkout, ``PYTHONPATH=. python
agents/train.py ...``. Modules:

* :mod:`agents.run_spec` reads a run's specification from the rl-baselines3-zoo YAML files in
  ``agents/hyperparams/``.
* :mod:`agents.protocol` is the evaluation protocol (fixed seeds, task measures, 95% intervals).
* :mod:`agents.baselines` holds the open-loop schedules and feedback heuristics it compares with.
* :mod:`agents.evaluation` is the one evaluation loop (every env, baselines and learned runs)
  and its tables.
* :mod:`agents.learners` names the SB3 algorithms and sets the thread limits;
  :mod:`agents.held_actions` applies a policy trained on held actions;
  :mod:`agents.wrappers` is the SB3 wrapper that trained them; :mod:`agents.warm_start` clones
  a baseline into a policy; :mod:`agents.plots` draws learning curves and a learned protocol.
* The command-line scripts are thin mains over those: :mod:`agents.train`,
  :mod:`agents.evaluate`, :mod:`agents.train_swarm`, :mod:`agents.plate_eval`,
  :mod:`agents.zoo_folder` and the RLlib trainers, with :mod:`agents.script_errors` their one
  error handler (one line, exit status 2, ``--debug``).

No module imports one above it in that list and there is no import circle
(``tests/test_layers.py``). Stable-Baselines3 and torch are the optional extra ``rl``; only
training and loading learned policies need them: the modules that score baselines import
without them (tested).
"""
