"""How the engine's threaded kernels wait for work: numba's thread pool, started once.

The batched kernels (:func:`~cilia_envs.physics.kernels.compiled_kernel` with ``parallel=True``)
split the systems evenly over numba's threads at every call (one call per env step) and return
when the last thread is done. Under numba's defaults on Linux (the ``omp`` threading layer:
GNU OpenMP) a thread out of work *spins* for ``GOMP_SPINCOUNT`` = 300 000 iterations (a few
milliseconds) before it sleeps: the calling thread at the end of a call while it waits for the
worker, the worker between calls while the calling thread runs the Python part of the step.
On an idle machine that saves a wake-up per call. On a machine whose cores run other jobs, the
thread that has to act next is often the one the scheduler has taken off its core, while the
other spins away its share; every hand-off then waits for a scheduler time slice
(`docs/benchmarks.md`, "Threads", has the measurements: per-thread counters and the tables).

:func:`apply` starts numba's thread pool with the *passive* wait policy (``OMP_WAIT_POLICY=
PASSIVE``: a thread out of work sleeps at once, and is woken when work comes): libgomp reads
the variable when it is loaded, so :func:`apply` sets it, makes numba load its threading layer,
and restores the environment (child processes and libraries loaded later, such as torch's own
OpenMP, do not see it). The kernels call :func:`apply` before their first threaded compilation
or call (:func:`~cilia_envs.physics.kernels.compiled_kernel`); ``import cilia_envs`` does
not import numba.

Beside busy cores the threaded kernel then runs at about the speed of one thread instead of a
fraction of it; on an idle machine it keeps most of the two threads' gain (a wake-up or two per
call is the cost, most at small batches; `docs/benchmarks.md`, "Threads").

What :func:`apply` leaves alone (:func:`state` says what happened):

* a wait policy the user chose: ``OMP_WAIT_POLICY``, ``GOMP_SPINCOUNT`` or ``KMP_BLOCKTIME``
  set in the environment;
* the threading layer: numba's choice (``NUMBA_THREADING_LAYER``, tbb > omp > workqueue); the
  variable is read by OpenMP runtimes only (tbb and workqueue are left as they are);
* the number of threads: numba's (``NUMBA_NUM_THREADS``, by default the cores this process may
  run on, ``len(os.sched_getaffinity(0))``), and :func:`numba.set_num_threads`;
* everything, with ``CILIA_ENVS_THREADS=numba`` in the environment (numba's own defaults: the
  old behaviour, for comparisons);
* a pool that was already started (by :func:`numba.set_num_threads`,
  :func:`numba.get_num_threads` or another parallel function before the first threaded kernel):
  its wait policy is the one it was started with. Call :func:`apply` first to avoid that.

Threads never change results: every system's arithmetic and random stream are its own
(:mod:`cilia_envs.physics.rng`), so a batch gives the same bits with 1 or 2 threads and serial
(`tests/physics/test_threads.py`).
"""

from __future__ import annotations

import os
from typing import Any

#: Set to ``"numba"`` to leave numba's threading untouched (its own defaults).
ENV = "CILIA_ENVS_THREADS"
#: The variables that choose an OpenMP runtime's wait policy; one set by the user is kept.
WAIT_VARIABLES = ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT", "KMP_BLOCKTIME")
#: The wait policy :func:`apply` starts the pool with.
WAIT_POLICY = "PASSIVE"

_STATE: dict[str, Any] | None = None


def _libgomp_loaded() -> bool:
    """Whether the system's GNU OpenMP (``libgomp.so*``) is mapped into this process (Linux).

    Copies bundled under another name (torch's ``libgomp-<hash>.so.1``) are separate runtimes
    with their own settings and do not count. False where ``/proc/self/maps`` is missing.
    """
    try:
        with open("/proc/self/maps") as maps:
            return any(os.path.basename(line.split()[-1]).startswith("libgomp.so") for line in maps)
    except OSError:
        return False


def apply() -> dict[str, Any]:
    """Start numba's thread pool with the package's wait policy (once per process); see module.

    Returns :func:`state`. Cheap after the first call. The pool is started with
    :func:`numba.get_num_threads` (which starts it when it has not started); whether it had
    started before is numba's ``numba.np.ufunc.parallel._is_initialized`` (when a numba
    version lacks it, the pool is taken as not started).
    """
    global _STATE
    if _STATE is not None:
        return _STATE
    import numba
    from numba.np.ufunc import parallel

    state: dict[str, Any] = {"wait_policy": None}
    user_wait = {name: os.environ[name] for name in WAIT_VARIABLES if name in os.environ}
    if getattr(parallel, "_is_initialized", False):
        state["applied"] = False
        state["reason"] = "numba's thread pool was started before the policy could be applied"
    elif os.environ.get(ENV, "").strip().lower() == "numba":
        state["applied"] = False
        state["reason"] = f"{ENV}=numba"
    elif user_wait:
        state["applied"] = False
        state["reason"] = "the environment sets the wait policy: " + ", ".join(
            f"{k}={v}" for k, v in user_wait.items()
        )
        state["wait_policy"] = user_wait
    else:
        gomp_before = _libgomp_loaded()
        os.environ["OMP_WAIT_POLICY"] = WAIT_POLICY
        try:
            numba.get_num_threads()  # loads the threading layer: its runtime reads the variable
        finally:
            del os.environ["OMP_WAIT_POLICY"]
        state["applied"] = True
        state["wait_policy"] = {"OMP_WAIT_POLICY": WAIT_POLICY}
        if gomp_before:
            # the runtime read its variables when something else loaded it
            state["applied"] = False
            state["reason"] = "GNU OpenMP was loaded before: its wait policy is the one it read"
    state["threads"] = numba.get_num_threads()
    state["layer"] = numba.threading_layer()
    state["max_threads"] = _max_threads()
    _STATE = state
    return state


def _max_threads() -> int:
    from numba import config

    return int(config.NUMBA_NUM_THREADS)


def state() -> dict[str, Any] | None:
    """What :func:`apply` did (None before it ran).

    Keys: ``applied`` (bool), ``reason`` (why not, when not), ``wait_policy`` (the variables in
    effect as far as known, or None), ``layer`` (``numba.threading_layer()``), ``threads``
    (numba's thread count then) and ``max_threads`` (``NUMBA_NUM_THREADS``).
    """
    return _STATE
