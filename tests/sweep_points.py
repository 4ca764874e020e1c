"""Cheap point functions for the sweep tests (imported by dotted path in the workers)."""

import os
import time

import numpy as np


def cheap(x, y=1.0, seed=0, log=None, fail_on=None, flag=None, delay=0.0):
    """Return a value known from the arguments; log every call; optionally wait.

    It raises when ``x == fail_on``, and, with ``flag``, only while that file exists.
    """
    if log is not None:
        with open(log, "a") as handle:  # one short O_APPEND write per call
            handle.write(f"{x},{y},{seed},{os.getpid()}\n")
    time.sleep(delay)
    if fail_on is not None and x == fail_on and (flag is None or os.path.exists(flag)):
        raise RuntimeError(f"point x={x} fails on purpose")
    rng = np.random.default_rng(seed)
    return {"value": x * y + seed, "draw": rng.random(), "array": np.arange(3) * x}


def not_a_dict(x, seed=0):
    """A broken point function."""
    return [x, seed]
