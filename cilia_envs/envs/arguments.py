"""The env arguments: building and checking the frozen configs, the one action check.

Every env takes its keyword arguments into a frozen config dataclass (:func:`make_config`);
these are the checks several configs and cores share.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cilia_envs.physics.designs import Design


def check_whole_multiple(control_dt: float, unit: float, name: str) -> None:
    """Raise ``ValueError`` unless ``control_dt`` is a positive whole multiple of ``unit`` (s)."""
    ratio = control_dt / unit
    if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
        raise ValueError(
            f"control_dt must be a positive whole multiple of the {name} ({unit:g} s), "
            f"got control_dt / {unit:g} = {ratio}"
        )


@contextlib.contextmanager
def scene_argument(name: str, value: float, design: Design) -> Iterator[None]:
    """Re-raise the engine's ``ValueError`` about the scene's size naming the env argument."""
    try:
        yield
    except ValueError as err:
        raise ValueError(
            f"{name} = {value} is too small for design {design.name!r} (engine: {err})"
        ) from err


def make_config(config_class: type[Any], kwargs: dict[str, Any]) -> Any:
    """Build the config from env kwargs; an unknown name raises ``TypeError`` listing them."""
    allowed = {f.name for f in fields(config_class)}
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise TypeError(f"unknown argument(s) {unknown}; allowed: {sorted(allowed)}")
    return config_class(**kwargs)


def checked_action(action: Any, shape: tuple[int, ...], name: str = "action") -> NDArray:
    """``action`` as a real array of ``shape``: the one type and shape check of every env's step.

    float32 (the action spaces' dtype) and float64 arrays pass without a copy; bool and integer
    arrays are converted to float64; any other dtype (complex, str, object) is a ``TypeError``
    and another shape a ``ValueError``, both naming ``name`` (e.g. ``"action of walker_0"``).
    Finiteness is checked where the actions are clipped (each core's compiled prepare).
    """
    arr = np.asarray(action)
    if arr.dtype.kind not in "biuf":
        raise TypeError(f"{name} must be real numbers, got dtype {arr.dtype}: {action!r}")
    if arr.dtype != np.float32:
        arr = arr.astype(np.float64)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    return arr
