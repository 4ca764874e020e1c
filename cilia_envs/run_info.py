"""What a result file records about the run that made it: versions, machine, source commit.

One helper for every writer of results (sweeps, figures, training runs, benchmarks), so that
they record the same things under the same names:

* :func:`package_versions`: ``cilia_envs``, ``python`` and the installed version of each
  package asked for (None when it is not installed);
* :func:`machine`: platform, processor, CPU count, load average and numba's thread count;
* :func:`git_commit`: the commit of the source tree the package was imported from (None for an
  installed copy outside a git checkout);
* :func:`config_fingerprint`: a short hash of a configuration (an env id and its keyword
  arguments, a study's parameters), equal for equal configurations whatever their key order;
* :func:`provenance`: what every result file cites, ``{"cilia_envs_version", "git_commit",
  "config_fingerprint"}`` (the versioning policy, ``docs/versioning.md``);
* :func:`write_record`: a result as JSON with all three (the experiment scripts' ``--json``).
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import json
import os
import platform
import subprocess
from pathlib import Path
from typing import Any

#: Packages every result records; callers may ask for more.
CORE_PACKAGES: tuple[str, ...] = ("numpy", "scipy", "numba", "gymnasium")


@functools.cache
def package_versions(packages: tuple[str, ...] = CORE_PACKAGES) -> dict[str, str | None]:
    """``{"cilia_envs": .., "python": .., package: version or None, ...}``."""
    import cilia_envs

    versions: dict[str, str | None] = {
        "cilia_envs": cilia_envs.__version__,
        "python": platform.python_version(),
    }
    for package in packages:
        try:
            versions[package] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            versions[package] = None
    return versions


def _numba_threads(numba: Any) -> int:
    """The thread count of numba, without starting its pool (which fixes the pool's wait policy).

    The current count (:func:`numba.get_num_threads`) once the pool runs, else the pool's size.
    """
    from numba.np.ufunc import parallel

    started = getattr(parallel, "_is_initialized", True)
    return numba.get_num_threads() if started else numba.config.NUMBA_NUM_THREADS


def machine() -> dict[str, Any]:
    """Platform, processor, CPU count, load average (1, 5, 15 min) and numba's threads."""
    import numba

    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "numba_threads": _numba_threads(numba),
    }


@functools.cache
def git_commit(short: bool = False) -> str | None:
    """The commit of the checkout this package lives in, or None outside one."""
    command = ["git", "rev-parse", *(["--short"] if short else []), "HEAD"]
    try:
        done = subprocess.run(
            command, cwd=Path(__file__).parent, capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.SubprocessError):
        return None
    commit = done.stdout.strip()
    return commit if done.returncode == 0 and commit else None


def config_fingerprint(config: Any) -> str:
    """The first 16 hex digits of the SHA-256 of ``config`` as canonical JSON.

    ``config`` is anything JSON can encode once tuples become lists and NumPy scalars, arrays
    and other objects their ``str`` (dataclasses: pass ``dataclasses.asdict``); keys are
    sorted, so ``{"a": 1, "b": 2}`` and ``{"b": 2, "a": 1}`` give the same fingerprint.
    """
    canonical = json.dumps(config, sort_keys=True, separators=(",", ":"), default=_plain)
    return hashlib.sha256(canonical.encode()).hexdigest()[:16]


def _plain(value: Any) -> Any:
    """JSON's fallback for :func:`config_fingerprint`: arrays as lists, the rest as ``str``."""
    tolist = getattr(value, "tolist", None)
    return tolist() if callable(tolist) else str(value)


def provenance(config: Any) -> dict[str, str | None]:
    """What a result cites: the package version, the source commit, the config's fingerprint.

    Every result writer (``agents/evaluate.py``, ``agents/train.py``, ``stats --json``, sweeps,
    ``accuracy``) adds these three keys, so a score says what it was measured on.
    """
    import cilia_envs

    return {
        "cilia_envs_version": cilia_envs.__version__,
        "git_commit": git_commit(),
        "config_fingerprint": config_fingerprint(config),
    }


def write_record(path: str | Path, **fields: Any) -> Path:
    """Write ``fields`` with the run's ``git_commit``, ``machine`` and ``versions`` as JSON.

    The experiment scripts' ``--json`` output: the parent folders are created, values JSON
    cannot encode are written as their ``str``. Returns the path.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    record = {
        **fields,
        "git_commit": git_commit(),
        "machine": machine(),
        "versions": package_versions(),
    }
    path.write_text(json.dumps(record, indent=1, default=str))
    return path
