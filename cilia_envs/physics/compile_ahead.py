"""Compile a scene's engine kernel in a helper process while this process compiles the rest.

A cold start (an empty numba cache) spends most of its seconds compiling: the engine kernel with
its random-number and drift helpers, and the env's own compiled calls. numba compiles one
function at a time under a process-wide lock, so the two take the sum of their times even on a
machine with idle cores. :func:`start` hands the kernel to a helper process (``python -m
cilia_envs.physics.compile_ahead``) that compiles it into the shared per-user cache
(:mod:`cilia_envs._cache`) while this process compiles its other functions; the kernel's first
call then waits for the helper (:meth:`Pending.wait`) and loads the kernel from the cache.

Nothing depends on the helper for correctness: it compiles the same function (the same
:func:`~cilia_envs.physics.kernels.compiled_kernel` copy) for the same argument types that this
process would compile, so the machine code and every result are the same. If the helper is
disabled, not worth starting, fails or takes longer than :data:`WAIT_SECONDS`, this process
compiles the kernel itself on its first call, as it would without this module.

No helper is started (the kernel compiles here on first use) when:

* ``CILIA_ENVS_COMPILE_AHEAD=0`` is set;
* the machine has a single core (the two processes would take turns);
* the kernel is compiled in this process already, or its cache has it (a warm start);
* the function is not cached (``cache=False``, or numba's JIT disabled).

The cache check reads numba's cache index (``Dispatcher._cache``, numba 0.68's layout); any
error there counts as "cached" and starts nothing.

A scene that knows early that its start is cold (:func:`likely_cold`: no cache index at all)
starts the helper with :func:`spawn` before it has built the arguments, and :func:`start` hands
it the jobs later: the helper's own start-up (Python, numba's set-up) then overlaps the
scene's construction instead of following it.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import pickle
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: Longest wait for a helper, s; past it the helper is stopped and this process compiles.
WAIT_SECONDS = 300.0
#: The variable that turns helpers off (``0``).
ENABLE_VARIABLE = "CILIA_ENVS_COMPILE_AHEAD"


@dataclass(frozen=True)
class KernelSpec:
    """Where a helper finds a compiled function.

    Attributes:
        module: the importable module that holds it.
        name: the dispatcher's name in ``module``, or the name of a factory that returns it.
        factory_args: the factory's arguments (picklable); None when ``name`` is the
            dispatcher itself.
        attribute: the attribute of what the factory returns that is the dispatcher (a
            factory that returns several), or None.
    """

    module: str
    name: str
    factory_args: tuple | None = None
    attribute: str | None = None

    def dispatcher(self) -> Any:
        """The dispatcher: ``module.name`` or ``module.name(*factory_args)`` (its ``attribute``)."""
        found = getattr(importlib.import_module(self.module), self.name)
        made = found if self.factory_args is None else found(*self.factory_args)
        return made if self.attribute is None else getattr(made, self.attribute)


@dataclass
class Pending:
    """A helper compiling one function; :meth:`wait` before the function's first call."""

    process: subprocess.Popen | None
    _done: bool = field(default=False, repr=False)

    def __getstate__(self) -> dict[str, Any]:
        """A copy in another process has no helper to wait for (it compiles on first call)."""
        return {"process": None, "_done": True}

    def wait(self, timeout: float = WAIT_SECONDS) -> bool:
        """Wait for the helper; True if it finished cleanly (the cache then has the function)."""
        if self._done or self.process is None:
            return self.process is not None and self.process.returncode == 0
        try:
            self.process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self._done = True
        return self.process.returncode == 0


#: Helpers started by this process, by their (spec, argument types) pairs.
_STARTED: dict[tuple[tuple[KernelSpec, tuple], ...], Pending] = {}


def argument_types(dispatcher: Any, args: Sequence[object]) -> tuple:
    """The numba types a call ``dispatcher(*args)`` compiles for."""
    from numba import typeof
    from numba.core.typing.typeof import Purpose

    return tuple(typeof(a, Purpose.argument) for a in args)


def _is_compiled_or_cached(dispatcher: Any, types: tuple) -> bool:
    if types in dispatcher.overloads:
        return True
    try:
        cache = dispatcher._cache
        if not getattr(cache, "_enabled", False):
            return True  # not cached: a helper could not hand it over
        key = cache._index_key(types, dispatcher.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:  # numba's internals moved: start nothing
        return True


def enabled() -> bool:
    """Whether helpers may start: not turned off, more than one core, numba's JIT on."""
    from numba.core import config

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return (
        os.environ.get(ENABLE_VARIABLE, "1") != "0" and (cores or 1) > 1 and not config.DISABLE_JIT
    )


#: One function for a helper: where it is and the arguments whose types it compiles for.
Job = tuple[KernelSpec, Sequence[object]]


def likely_cold(dispatcher: Any) -> bool:
    """True when neither this process nor the cache holds any version of ``dispatcher``.

    A cheap early test (no argument types: whether the cache has an index file at all), for
    :func:`spawn` before the arguments exist; :func:`start` still checks the exact types.
    """
    if dispatcher.overloads:
        return False
    try:
        cache = dispatcher._cache
        if not getattr(cache, "_enabled", False):
            return False
        return not os.path.exists(cache._cache_file._index_path)
    except Exception:  # numba's internals moved: no early helper
        return False


def spawn(modules: Sequence[str] = (), warm_up: bool = True) -> subprocess.Popen | None:
    """Start a helper now, before its jobs are known; :func:`start` hands them to it.

    The helper imports ``modules`` and, with ``warm_up``, pays numba's one-time set-up (its
    typing and target contexts, LLVM: about half a second) on a throw-away function while
    this process goes on building the scene (without: its first job pays it, which is cheaper
    when the jobs follow at once). It waits for its jobs on stdin; a helper that gets none
    (``start`` found everything cached, or this process dropped it) exits. None when helpers
    are off (:func:`enabled`) or no process could start.
    """
    if not enabled():
        return None
    root = str(Path(__file__).resolve().parents[2])  # the folder this cilia_envs lives in
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH", "")) if p)
    try:
        return subprocess.Popen(
            [
                sys.executable,
                "-m",
                "cilia_envs.physics.compile_ahead",
                *(["--warm-up"] if warm_up else []),
                *modules,
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=env,
        )
    except OSError:  # no process could start: compile here
        return None


def spawn_if_cold(dispatcher: Any, modules: Sequence[str] = ()) -> subprocess.Popen | None:
    """:func:`spawn` a warmed-up helper if ``dispatcher`` is :func:`likely_cold`, else None.

    For a scene to call first thing, with one of the functions its helper will compile.
    """
    return spawn(modules) if likely_cold(dispatcher) else None


def _dismiss(process: subprocess.Popen | None) -> None:
    """Send a spawned helper no jobs: it exits."""
    if process is not None and process.stdin is not None:
        with contextlib.suppress(OSError):
            process.stdin.close()


def start(jobs: Sequence[Job], process: subprocess.Popen | None = None) -> Pending | None:
    """Have one helper compile, in order, every function of ``jobs`` not yet available.

    ``process``: a helper from :func:`spawn` to hand the jobs to (dismissed if none are
    needed); without one a helper is started here. Returns the helper (wait for it before the
    first call of any of them), or None when none was started (see the module docstring); the
    caller then simply calls the functions.
    """
    if not enabled():
        _dismiss(process)
        return None
    needed = []
    for spec, args in jobs:
        dispatcher = spec.dispatcher()
        types = argument_types(dispatcher, args)
        if not _is_compiled_or_cached(dispatcher, types):
            needed.append((spec, types))
    key = tuple(needed)
    if not needed or key in _STARTED:  # nothing to compile, or a helper has them already
        _dismiss(process)
        return _STARTED.get(key) if needed else None
    process = process if process is not None else spawn(warm_up=False)
    if process is None or process.stdin is None:
        return None
    try:
        process.stdin.write(pickle.dumps(needed))
        process.stdin.close()
    except OSError:  # the helper is gone: compile here
        return None
    pending = Pending(process)
    _STARTED[key] = pending
    return pending


def compile_now(dispatcher: Any, args: Sequence[object]) -> None:
    """Compile (or load from the cache) ``dispatcher`` for ``args``'s types, without calling."""
    dispatcher.compile(argument_types(dispatcher, args))


def _warm_up() -> None:
    """Pay numba's one-time set-up of a first compile on a throw-away function (not cached)."""
    from numba import njit

    njit(lambda x: x + 1)(1)


def _main(argv: Sequence[str]) -> int:
    for module in argv:
        if module != "--warm-up":
            importlib.import_module(module)
    if "--warm-up" in argv:
        _warm_up()
    data = sys.stdin.buffer.read()
    if not data:  # dismissed
        return 0
    for spec, types in pickle.loads(data):
        spec.dispatcher().compile(types)
    return 0


if __name__ == "__main__":
    raise SystemExit(_main(sys.argv[1:]))
