"""Baseline agents for the cilia-envs walkers: training, evaluation protocol, baselines.

This folder sits on top of the package (imports go ``cilia_envs`` <- ``agents``, never back) and
is not installed with it: run its scripts from a checkout, ``PYTHONPATH=. python
agents/train.py ...``. Modules:

* :mod:`agents.run_spec` reads a run's specification from the rl-baselines3-zoo YAML files in
  ``agents/hyperparams/``.
* :mod:`agents.protocol` is the evaluation protocol (fixed seeds, task measures, 95% intervals).
* :mod:`agents.baselines` holds the open-loop schedules and feedback heuristics it compares with.
* :mod:`agents.train` and :mod:`agents.evaluate` are the command-line scripts, with
  :mod:`agents.script_errors` their one error handler (one line, exit status 2, ``--debug``);
  :mod:`agents.plots` draws learning curves and a learned protocol; :mod:`agents.wrappers`
  holds actions for several intervals; :mod:`agents.warm_start` clones a baseline into a policy.

Stable-Baselines3 and torch are the optional extra ``rl``; only training and loading learned
policies need them.
"""
