"""Exceptions shared by every layer of the package."""

from __future__ import annotations


class SimulationDiverged(RuntimeError):
    """A simulated state became non-finite or left its physical bounds.

    Attributes:
        system: index of the first diverged system in the batch.
        step: integration step (counted from the start of the call) at which it was detected.
        details: a human-readable description of the parameters of that system.
    """

    def __init__(self, system: int, step: int, details: str) -> None:
        self.system = system
        self.step = step
        self.details = details
        super().__init__(
            f"simulation diverged: system {system} at step {step} ({details}). "
            "Reduce dt, or check the parameters and controls of that system."
        )

    def __reduce__(self):
        """Pickle with the constructor's arguments (a worker process can raise it)."""
        return type(self), (self.system, self.step, self.details)


class DependencyNotInstalled(ImportError):
    """An optional dependency is missing; the message names the extra that installs it."""

    def __init__(self, package: str, extra: str) -> None:
        self.package = package
        self.extra = extra
        super().__init__(
            f'{package} is not installed; install it with: pip install "cilia-envs[{extra}]"'
        )

    def __reduce__(self):
        """Pickle with the constructor's arguments."""
        return type(self), (self.package, self.extra)


class OutputLocked(RuntimeError):
    """Another process holds the lock of an output folder: one sweep at a time writes there.

    Raised by :func:`cilia_envs.sweep.run_sweep` before it writes anything; the holder's
    details are what its lock file says (``None`` where that file could not be read).

    Attributes:
        path: the output folder.
        pid: process id of the sweep that holds it.
        host: host name of that process.
        started: when it took the lock (ISO 8601, UTC).
    """

    def __init__(
        self, path: str, pid: int | None = None, host: str | None = None, started: str | None = None
    ) -> None:
        self.path = path
        self.pid = pid
        self.host = host
        self.started = started
        holder = "holder unknown: its lock file is unreadable"
        if pid is not None:
            holder = f"PID {pid}" + (f" on {host}" if host else "")
            holder += f", started {started}" if started else ""
        super().__init__(
            f"{path} is in use by another sweep ({holder}); wait for it to end, or write to "
            "another output folder"
        )

    def __reduce__(self):
        """Pickle with the constructor's arguments."""
        return type(self), (self.path, self.pid, self.host, self.started)
