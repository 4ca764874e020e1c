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


class DependencyNotInstalled(ImportError):
    """An optional dependency is missing; the message names the extra that installs it."""

    def __init__(self, package: str, extra: str) -> None:
        self.package = package
        self.extra = extra
        super().__init__(
            f'{package} is not installed; install it with: pip install "cilia-envs[{extra}]"'
        )
