"""What the agents know of their learners: the SB3 algorithms by name, and the thread limits.

Stable-Baselines3 and torch (the ``rl`` extra) are imported inside the functions that need
them, so importing this module (and every module of ``agents/`` that scores baselines only)
works without them.

* :data:`ALGOS` and :func:`algorithm_class`: the algorithms ``agents/train.py`` trains, by the
  rl-baselines3-zoo's names;
* :func:`limit_threads`: torch's and numba's thread counts for a training or an evaluation.
"""

from __future__ import annotations

from cilia_envs.errors import DependencyNotInstalled

#: Algorithms the agents train and load, by the zoo's names (``dqn`` needs a Discrete action:
#: the 2D walker's ``gamma_levels``; its replay buffer is checkpointed as SAC's).
ALGOS = ("ppo", "sac", "dqn")


def algorithm_class(algo: str) -> type:
    """The SB3 class of ``algo``; :class:`DependencyNotInstalled` without the ``rl`` extra.

    Raises:
        ValueError: ``algo`` is not one of :data:`ALGOS`.
    """
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    try:
        import stable_baselines3
    except ImportError as err:
        raise DependencyNotInstalled("stable-baselines3", "rl") from err
    return getattr(stable_baselines3, algo.upper())


def limit_threads(torch_threads: int | None = None, numba_threads: int = 1) -> None:
    """Set torch's (when installed) and numba's thread counts.

    numba's parallel kernels wait for every worker thread at each call, so on a loaded shared
    machine a descheduled worker stalls the whole batch; the agents therefore default to one
    thread of each (``docs/agents.md``, ``docs/benchmarks.md``). ``numba_threads`` is capped
    at numba's pool size; ``torch_threads=None`` leaves torch as it is. numba's pool is
    started with the package's wait policy first (:func:`cilia_envs.physics.threads.apply`):
    setting the thread count starts it.
    """
    import numba

    from cilia_envs.physics import threads

    threads.apply()
    numba.set_num_threads(min(numba_threads, numba.config.NUMBA_NUM_THREADS))
    if torch_threads is None:
        return
    try:
        import torch
    except ImportError:  # baselines-only evaluation runs without the rl extra
        return
    torch.set_num_threads(torch_threads)
