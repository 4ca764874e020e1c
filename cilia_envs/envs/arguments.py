"""The env arguments: building and checking the frozen configs, the one action check.

Every env takes its keyword arguments into a frozen config dataclass (:func:`make_config`);
these are the checks several configs and cores share, and the per-sub-env Gamma maps a
``vibration`` argument stands for (:func:`resolve_maps`, :func:`group_maps`).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence
from dataclasses import fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cilia_envs.physics.designs import Design
from cilia_envs.physics.vibration import GammaMap, check_gamma_map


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


def resolve_maps(spec: Any, default_map: GammaMap, n_envs: int) -> list[GammaMap]:
    """One Gamma map per sub-env from an env's ``vibration`` argument.

    ``spec`` is None (every sub-env gets ``default_map``), one
    :class:`~cilia_envs.physics.vibration.GammaMap` (shared) or a sequence of ``n_envs`` of
    them; anything else, or maps of different time or length units (they set the engine step
    and the scene size), raises ``ValueError``.
    """
    if spec is None:
        maps = [default_map] * n_envs
    elif isinstance(spec, GammaMap):
        maps = [check_gamma_map(spec)] * n_envs
    elif isinstance(spec, Sequence) and len(spec) == n_envs:
        maps = [check_gamma_map(m) for m in spec]
    else:
        raise ValueError(
            f"vibration must be a GammaMap or a sequence of {n_envs} of them, got "
            f"{type(spec).__name__}"
            + (f" of length {len(spec)}" if isinstance(spec, Sequence) else "")
        )
    units = {(float(m.time_unit_s), float(m.length_unit_cm)) for m in maps}
    if len(units) != 1:
        raise ValueError(
            "all sub-envs' vibration maps must share time_unit_s and length_unit_cm (they "
            f"set the engine step and the scene size), got {sorted(units)}"
        )
    return maps


def group_maps(maps: Sequence[GammaMap]) -> list[tuple[GammaMap, NDArray[np.intp]]]:
    """The distinct maps (by identity) and the sub-envs each one drives, in first-use order."""
    groups: dict[int, tuple[GammaMap, list[int]]] = {}
    for b, m in enumerate(maps):
        groups.setdefault(id(m), (m, []))[1].append(b)
    return [(m, np.asarray(idx)) for m, idx in groups.values()]
