"""Body-frame velocities from pose trajectories, and the tracker's CSV format.

A pose trajectory is the centroid ``(x, y)`` and the body orientation ``theta`` sampled at times
``t``, as the paper's ArUco tracker exports it (SI "Tracking motion of ciliary walkers") or as a
simulation records it. From it we compute, as the paper does:

- the lab-frame velocity ``V = (V_x, V_y) = d(x, y)/dt`` and the rotation rate
  ``omega = d theta/dt`` (central differences, ``np.gradient`` with the sample times, one-sided
  at the two ends);
- the body-frame components ``V_par = V . e_par`` and ``V_perp = V . e_perp`` with
  ``e_par = (cos theta, sin theta)`` and ``e_perp = (-sin theta, cos theta)``;
- the speed ``|V| = sqrt(V_x^2 + V_y^2)``.

Units are those of the input: positions in length units L, ``theta`` in radians, ``t`` in time
units T give velocities in L/T and ``omega`` in rad/T; ``omega > 0`` is counter-clockwise.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from os import PathLike

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import gaussian_filter1d

from cilia_envs.validation import check_positive, finite_1d, increasing, same_size

#: Columns a tracking CSV must have (more are allowed and ignored).
TRACKING_COLUMNS: tuple[str, ...] = ("time", "x", "y", "theta")


@dataclass(frozen=True)
class Trajectory:
    """A pose trajectory: 1D float arrays of equal length, ``t`` strictly increasing.

    Attributes:
        t: sample times (T).
        x: centroid x (L).
        y: centroid y (L).
        theta: body orientation (rad), wrapped or not.
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    theta: NDArray[np.float64]

    def __post_init__(self) -> None:
        for name in ("t", "x", "y", "theta"):
            object.__setattr__(self, name, finite_1d(name, getattr(self, name), min_size=3))
        same_size(t=self.t, x=self.x, y=self.y, theta=self.theta)
        increasing("t", self.t)


@dataclass(frozen=True)
class BodyVelocities:
    """Velocities of a trajectory, one value per sample (see the module docstring).

    Attributes:
        vx: lab-frame V_x (L/T).
        vy: lab-frame V_y (L/T).
        v_par: V_par = V . e_par, along the body axis (L/T).
        v_perp: V_perp = V . e_perp, across the body axis (L/T).
        speed: |V| (L/T).
        omega: rotation rate d theta/dt (rad/T), > 0 counter-clockwise.
    """

    vx: NDArray[np.float64]
    vy: NDArray[np.float64]
    v_par: NDArray[np.float64]
    v_perp: NDArray[np.float64]
    speed: NDArray[np.float64]
    omega: NDArray[np.float64]


def body_frame_velocities(
    t: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    smoothing_sigma: float | None = None,
) -> BodyVelocities:
    """Return the lab- and body-frame velocities and the rotation rate of a pose trajectory.

    ``theta`` is unwrapped first (``np.unwrap``), so jumps of 2 pi between samples in a wrapped
    angle do not appear as spikes in ``omega``; a true rotation by more than pi between two
    samples cannot be told apart from a wrap and is read as the shorter way round.

    With ``smoothing_sigma``, ``x``, ``y`` and the unwrapped ``theta`` are convolved with a
    Gaussian of standard deviation ``smoothing_sigma`` samples
    (``scipy.ndimage.gaussian_filter1d``, ``mode="nearest"``) before differentiating. For
    evenly spaced samples this equals smoothing the velocities, the paper's procedure, since
    both operations are linear and commute away from the ends; ``e_par`` and ``e_perp`` then
    come from the smoothed orientation.

    Args:
        t: sample times, shape (N,), N >= 3, strictly increasing (T).
        x: centroid x, shape (N,) (L).
        y: centroid y, shape (N,) (L).
        theta: orientation, shape (N,) (rad).
        smoothing_sigma: Gaussian width in samples (> 0), or None for no smoothing.

    Returns:
        The velocities, each of shape (N,).

    Raises:
        ValueError: on arrays that are not 1D, of unequal length, shorter than 3, non-finite,
            on times that do not increase, or on a smoothing width that is not > 0.
    """
    trajectory = Trajectory(t=t, x=x, y=y, theta=theta)
    pose = [trajectory.x, trajectory.y, np.unwrap(trajectory.theta)]
    if smoothing_sigma is not None:
        sigma = check_positive("smoothing_sigma", smoothing_sigma)
        pose = [gaussian_filter1d(coordinate, sigma, mode="nearest") for coordinate in pose]
    vx, vy, omega = (np.gradient(coordinate, trajectory.t) for coordinate in pose)
    cos, sin = np.cos(pose[2]), np.sin(pose[2])
    return BodyVelocities(
        vx=vx,
        vy=vy,
        v_par=vx * cos + vy * sin,
        v_perp=-vx * sin + vy * cos,
        speed=np.hypot(vx, vy),
        omega=omega,
    )


def load_tracking_csv(path: str | PathLike[str]) -> Trajectory:
    """Read a tracker's CSV file into a :class:`Trajectory`.

    The file has a header row naming at least the columns ``time, x, y, theta`` (any order,
    case and surrounding spaces ignored; other columns are ignored), then one row per frame:
    time in T, position in L, orientation in radians.

    Args:
        path: the CSV file.

    Returns:
        The trajectory, in the file's units.

    Raises:
        ValueError: if the file is empty, lacks one of the columns (the message lists those it
            has), holds a value that is not a number, a row with NaN or a missing value (the
            message gives its line number), fewer than 3 rows, or times that do not strictly
            increase.
    """
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    rows = [row for row in rows if any(cell.strip() for cell in row)]
    expected = ", ".join(TRACKING_COLUMNS)
    if not rows:
        raise ValueError(f"{path}: empty file; expected a header with {expected}")
    header = [name.strip().lower() for name in rows[0]]
    missing = [name for name in TRACKING_COLUMNS if name not in header]
    if missing:
        raise ValueError(
            f"{path}: missing column(s) {', '.join(missing)}; the header has {', '.join(header)} "
            f"and must include {expected}"
        )
    index = [header.index(name) for name in TRACKING_COLUMNS]
    values = np.empty((len(rows) - 1, len(TRACKING_COLUMNS)))
    for r, row in enumerate(rows[1:]):
        line = r + 2  # 1-based, after the header
        try:
            values[r] = [float(row[i]) if row[i].strip() else np.nan for i in index]
        except (IndexError, ValueError) as exc:
            raise ValueError(f"{path}, line {line}: cannot read {row!r} ({exc})") from exc
        if not np.all(np.isfinite(values[r])):
            raise ValueError(f"{path}, line {line}: missing, NaN or infinite value in {row!r}")
    if len(values) < 3:
        raise ValueError(f"{path}: need at least 3 data rows, got {len(values)}")
    t, x, y, theta = values.T
    backwards = np.flatnonzero(np.diff(t) <= 0)
    if backwards.size:
        line = int(backwards[0]) + 3  # the row after the step, 1-based, after the header
        raise ValueError(
            f"{path}, line {line}: time {t[line - 2]} does not exceed the previous row's "
            f"{t[line - 3]}; times must strictly increase"
        )
    return Trajectory(t=t, x=x, y=y, theta=theta)
