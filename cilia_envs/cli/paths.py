"""File-system paths of the command line: one-line errors instead of an ``OSError``'s trace.

Every subcommand that reads or writes files checks its paths with these helpers before any
simulation starts, and each problem becomes a ``ValueError`` whose message names the option,
the path and what is wrong with it; :func:`cilia_envs.cli.main` prints it as one line and exits
with status 2 (``--debug`` shows the traceback). The scripts of ``agents/`` use the same checks
(``agents/script_errors.py``), so this module is public; it imports nothing beyond the standard
library.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["check_output_folder", "os_error_reason", "read_json"]

#: What an ``OSError``'s errno means for a path a user gave (other errnos: the OS's words).
_REASONS = {
    errno.ENOENT: "no such file",
    errno.EACCES: "permission denied",
    errno.EPERM: "permission denied",
    errno.EISDIR: "it is a folder, not a file",
    errno.ENOTDIR: "a part of the path is a file, not a folder",
    errno.ELOOP: "too many symbolic links",
    errno.ENAMETOOLONG: "the name is too long",
}


def os_error_reason(exc: OSError) -> str:
    """A few words saying why ``exc`` happened (``"no such file"``, ``"permission denied"``)."""
    return _REASONS.get(exc.errno, (exc.strerror or str(exc)).lower())


def _nearest_existing(path: Path) -> Path:
    """``path`` itself, or its nearest ancestor that exists (a broken link counts as one)."""
    current = path
    while not os.path.lexists(current) and current.parent != current:
        current = current.parent
    return current


def check_output_folder(path: Path, option: str = "--out") -> None:
    """Check that ``path`` is, or can be created as, a folder this process can write in.

    Nothing is left behind: the nearest existing ancestor of ``path`` (``path`` itself if it
    exists) must be a folder, searchable and writable by this user (``os.access``; root passes)
    and not on a read-only file system, and it must take a new folder: one is made in it and
    removed again (some file systems, ``/proc``, refuse one whatever the permission bits and
    ``os.access`` say, even to root).

    Args:
        path: the output folder.
        option: how the message names it (``"--out"``, ``"--checkpoint"``).

    Raises:
        ValueError: one line, ``"<option> <path>: <what is wrong>"``: a file (or a broken
            link) stands where a folder is needed, a folder is not writable, the file
            system is read-only, or it refuses a new folder (``"cannot be made"``).
    """
    existing = _nearest_existing(path)
    where = f"{option} {path}"
    here = "it" if existing == path else str(existing)
    if not existing.is_dir():
        if not existing.exists():
            what = "a broken symbolic link, not a folder"
        elif existing.is_file():
            what = "a file, not a folder"
        else:
            what = "not a folder"
        raise ValueError(f"{where}: {here} is {what}")
    with_write = os.W_OK | os.X_OK
    read_only = getattr(os, "ST_RDONLY", 0)
    if read_only and os.statvfs(existing).f_flag & read_only:
        raise ValueError(f"{where}: {here} is on a read-only file system")
    if not os.access(existing, with_write):
        raise ValueError(f"{where}: permission denied, this user cannot write in {existing}")
    try:
        probe = tempfile.mkdtemp(prefix=".cilia-envs-probe-", dir=existing)
    except OSError as exc:
        # ENOENT for a folder that exists: its file system allows no new entry there (/proc)
        why = "its file system allows none" if exc.errno == errno.ENOENT else os_error_reason(exc)
        if existing == path:
            raise ValueError(f"{where}: cannot write in it ({why})") from exc
        refused = f"{where}: cannot be made: {existing} refuses a new folder ({why})"
        raise ValueError(refused) from exc
    with contextlib.suppress(OSError):
        os.rmdir(probe)


def read_json(path: Path, option: str) -> Any:
    """Read and parse the JSON file ``path`` that ``option`` names.

    Raises:
        ValueError: one line naming ``option`` and ``path``: the file cannot be read (no such
            file, a folder, permission denied), is not UTF-8 text, or is not JSON (with the
            line and column where parsing failed).
    """
    where = f"{option} {path}"
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ValueError(f"{where}: cannot read it: {os_error_reason(exc)}") from exc
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"{where}: not a JSON file (not UTF-8 text: byte {exc.object[exc.start]:#04x} at "
            f"offset {exc.start})"
        ) from exc
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(
            f"{where}: not a JSON file (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from exc
