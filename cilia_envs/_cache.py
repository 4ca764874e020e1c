"""Where numba caches the package's compiled kernels: a per-user folder, never the package's.

A package must not write into its own install folder (it may be read-only, shared between users,
or reinstalled; numba's default ``__pycache__/*.nbi``, ``*.nbc`` next to the sources survive
``pip uninstall`` and the leftover folder shadows a later editable install). The package's
``__init__`` therefore points numba at, in order of precedence:

1. ``$NUMBA_CACHE_DIR`` when the user has set it (numba's own variable);
2. ``$XDG_CACHE_HOME/cilia-envs/numba`` when ``XDG_CACHE_HOME`` is set;
3. the platform's user cache folder + ``cilia-envs/numba``: ``~/.cache`` (Linux and other
   POSIX), ``~/Library/Caches`` (macOS), ``%LOCALAPPDATA%`` (Windows).

All three get a subfolder named by a fingerprint of the package's sources (each ``.py`` file's
path, size and modification time): numba keys a cache entry only on the kernel's own file, so a
kernel that inlines a function of another module (the env step inlines ``envs/task_rules.py``), or a
``named_copy`` that substitutes another module's globals, kept the old code after an edit of
that module. Any edit now gets fresh entries, also in a folder the user chose (where a CI or
cluster sets ``NUMBA_CACHE_DIR``, an edited reward once ran as the old one until the folder was
cleared). The variable is rewritten to that subfolder, so numba code of the user's own in the
same process caches there too. A folder already named by the current fingerprint is kept as it
is, so a child process that inherits the variable reuses its parent's entries. Old
fingerprints' folders stay until cleared (``rm -rf ~/.cache/cilia-envs/numba`` only costs one
recompilation). See ``docs/development.md``.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path


def numba_cache_dir() -> Path:
    """The per-user folder for compiled kernels (rules 2 and 3 of the module docstring)."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    if xdg and os.path.isabs(xdg):  # the XDG spec ignores relative paths
        base = Path(xdg)
    elif sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path.home() / ".cache"
    return base / "cilia-envs" / "numba"


def source_fingerprint() -> str:
    """16 hex digits from the path, size and modification time of every ``.py`` of the package."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha1()
    for path in sorted(root.rglob("*.py")):
        stat = path.stat()
        digest.update(f"{path.relative_to(root)}:{stat.st_size}:{stat.st_mtime_ns};".encode())
    return digest.hexdigest()[:16]


def configure_numba_cache() -> str:
    """Point ``NUMBA_CACHE_DIR`` at this source version's subfolder; return that folder.

    The base is the user's ``NUMBA_CACHE_DIR`` or :func:`numba_cache_dir`; the folder is
    ``base / source_fingerprint()``, or ``base`` itself when it is already named by the
    fingerprint (an inherited variable). Runs before any module of the package imports numba;
    if numba was imported earlier (by the user's own code) its config already read the
    variable, so the folder is set there too.
    """
    fingerprint = source_fingerprint()
    base = Path(os.environ.get("NUMBA_CACHE_DIR") or numba_cache_dir())
    path = str(base if base.name == fingerprint else base / fingerprint)
    os.environ["NUMBA_CACHE_DIR"] = path
    numba = sys.modules.get("numba")
    if numba is not None:
        numba.config.CACHE_DIR = path
    return path
