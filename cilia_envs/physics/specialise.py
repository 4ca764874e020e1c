"""Copies of a compiled function's Python source with some of its globals fixed: specialisations.

numba freezes the global variables a function reads as compile-time constants, and its
dead-branch pruning drops the ``if`` branches they decide before anything is typed. A copy of a
template function whose globals say ``DIM = 1`` therefore compiles only the 1D code, and one whose
global ``task_interval`` is the shuttle task's function compiles only that task. That is how the
envs compile, for each scene, the code that scene runs and nothing else (most of a cold start is
numba typing and lowering code, so less code is a faster first step).

numba keys a cached compilation on the function's qualified name, first line and bytecode and on
the signature, not on its globals nor on the compile options: every copy needs a name of its own
(:func:`named_copy` takes it), which also gives it its own cache files.
"""

from __future__ import annotations

import types
from collections.abc import Callable
from typing import Any


def named_copy(func: Callable[..., Any], name: str, **constants: Any) -> Callable[..., Any]:
    """A copy of the Python function ``func`` named ``name``, reading ``constants`` as globals.

    Args:
        func: a module-level Python function (not a numba dispatcher).
        name: the copy's ``__name__`` and ``__qualname__``; must be a Python identifier, and
            unique among the copies compiled from one module (numba's cache keys on it).
        constants: globals of ``func`` to replace in the copy (they must exist in its module).
            The copy sees a snapshot of the module's globals plus these.

    Raises:
        TypeError: ``func`` is not a plain Python function.
        ValueError: ``name`` is not an identifier, or a constant names no global of ``func``.
    """
    if not isinstance(func, types.FunctionType):
        raise TypeError(f"func must be a plain Python function, got {type(func).__name__}")
    if not name.isidentifier():
        raise ValueError(f"name must be a Python identifier, got {name!r}")
    unknown = sorted(set(constants) - set(func.__globals__))
    if unknown:
        raise ValueError(f"{func.__name__} has no globals {unknown} to replace")
    copy = types.FunctionType(
        func.__code__, {**func.__globals__, **constants}, name, func.__defaults__, func.__closure__
    )
    copy.__qualname__ = name
    copy.__doc__ = func.__doc__
    copy.__module__ = func.__module__
    return copy
