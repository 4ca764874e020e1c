"""What the figure scripts share: walker runs at several Gammas, reductions, matplotlib panels.

## Simulations
:func:`run_walkers` runs the envs' walkers (``CiliaWalker1D-v0``'s 15 cm track,
``CiliaWalker2D-v0``'s 16 cm arena, the design's vibration preset) with the SI's engine,
:data:`~cilia_envs.envs.walker_config.SI_ENGINE` (Euler–Maruyama at ``dt = 0.01 t0``, 5 ms:
the paper's simulations and the envs' engine until they moved to Heun at 10 ms, so the
committed figures still reproduce) *passively*: each system at one constant Gamma, set
through the vibration map (:mod:`cilia_envs.physics.vibration`) as a per-system drive and
noise, all Gammas and repeats in one batch of the engine. The pose is recorded every 0.1 s
(the envs' control interval).

## Velocities
Poses go through the paper's tracking pipeline
(:func:`cilia_envs.analysis.kinematics.body_frame_velocities`: central differences of the
sampled pose, body-frame components from the orientation, no extra smoothing), one system at
a time, then the samples are pooled. Physical units (cm, s, rad) for the walker runs; the
SI's dimensionless units for the rigid-solid figures.

## Peaks
:func:`mode_peaks` applies :func:`~cilia_envs.analysis.peaks.cruise_speed_peak` and
:func:`~cilia_envs.analysis.peaks.rotation_peaks` with the rule of ``cilia-envs stats``
(:func:`cilia_envs.stats.summarize`): histogram ranges padded by 25% beyond the largest sample,
a translational peak must lie beyond a quarter of the noiseless cruise speed and a rotational
one beyond a quarter of the noiseless vortex rate, both scaled by the drive at that Gamma.

## Figures
Results hold histograms, not samples, so that ``plot`` draws from the JSON alone. The panel
helpers draw on a given matplotlib ``Axes``; :func:`save_figure` writes PNG and PDF.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cilia_envs.analysis.kinematics import BodyVelocities, body_frame_velocities
from cilia_envs.analysis.pdfs import pdf_1d, pdf_2d
from cilia_envs.analysis.peaks import (
    DEFAULT_BINS,
    DEFAULT_SMOOTHING_BINS,
    Peak,
    cruise_speed_peak,
    rotation_peaks,
    smoothed_pdf,
)
from cilia_envs.physics.active_solid import (
    ActiveSolid,
    Records,
    vortex_rotation_rate,
)
from cilia_envs.physics.designs import Design, UnitKind, get_design
from cilia_envs.physics.vibration import VibrationMap
from cilia_envs.stats import SceneConfig, chunk_sizes, join_records, progress_bar

#: Scenes of :func:`run_walkers`.
WALKER_SCENES = ("track", "arena")
#: Largest float64 record buffer per engine call (elements): bounds the memory of long runs.
MAX_BUFFER = 4_000_000
#: Fraction of the noiseless cruise speed (vortex rate) a peak must lie beyond.
PEAK_FLOOR = 0.25
#: Histogram ranges extend this factor beyond the largest sample.
RANGE_PAD = 1.25


# -- simulations -------------------------------------------------------------------------------
@dataclass(frozen=True)
class WalkerRuns:
    """Passive walkers, each at one constant Gamma, recorded after a transient.

    Attributes:
        scene: ``"track"`` or ``"arena"``.
        design: the walker's design.
        vibration: the Gamma map the walkers ran through.
        gamma: ``(B,)`` peak acceleration of each system.
        records: the engine's samples (model units, ``l0`` and ``t0``), ``(B, R)``.
        wall_limit: distance of the centre from the track's middle (arena's centre) at which
            the body meets the wall (``l0``).
    """

    scene: str
    design: Design
    vibration: VibrationMap
    gamma: NDArray[np.float64]
    records: Records
    wall_limit: float

    def rows(self, gamma: float) -> NDArray[np.int64]:
        """Indices of the systems run at ``gamma``."""
        rows = np.flatnonzero(np.isclose(self.gamma, gamma))
        if rows.size == 0:
            raise ValueError(f"no system ran at Gamma = {gamma}; ran {sorted(set(self.gamma))}")
        return rows

    @property
    def time_s(self) -> NDArray[np.float64]:
        """``(R,)`` sample times (s) from the end of the transient."""
        t = self.vibration.to_seconds(self.records.t)
        return t - t[0]

    def velocities(self, gamma: float) -> BodyVelocities:
        """Pooled velocities of the systems at ``gamma`` (cm/s and rad/s)."""
        rec, vib = self.records, self.vibration
        rows = self.rows(gamma)
        return pooled_velocities(
            self.time_s, vib.to_cm(rec.x[rows]), vib.to_cm(rec.y[rows]), rec.phi[rows]
        )

    def scales(self, gamma: float) -> tuple[float, float]:
        """Noiseless cruise speed (cm/s) and vortex rate (rad/s) at ``gamma``."""
        drive = float(self.vibration.drive(gamma))
        omega = vortex_rotation_rate(self.design, self.vibration.tau_n)
        return (
            float(self.vibration.to_cm_per_s(drive)),
            drive * omega / self.vibration.time_unit_s,
        )


def run_walkers(
    scene: str,
    design: str,
    gammas: Sequence[float],
    systems: int,
    duration_s: float,
    transient_s: float = 20.0,
    seed: int = 0,
    progress: bool | None = None,
) -> WalkerRuns:
    """Run ``systems`` walkers at each Gamma of ``gammas`` in one batch (module docstring).

    Args:
        scene: ``"track"`` (CiliaWalker1D-v0's scene) or ``"arena"`` (CiliaWalker2D-v0's).
        design: a named design; its vibration preset is the envs' (``default_map``).
        gammas: peak accelerations (>= 0), one group of systems each.
        systems: walkers per Gamma (>= 1).
        duration_s: recorded time per walker (s, > 0).
        transient_s: time run before recording (s, >= 0).
        seed: seed of the batch (system ``b`` draws from its own stream).
        progress: show a tqdm bar over the engine calls on stderr (None: as
            :func:`cilia_envs.stats.progress_wanted` says, so ``cilia-envs figure`` decides).
    """
    from cilia_envs.envs.walker1d import Walker1DConfig, Walker1DCore
    from cilia_envs.envs.walker2d import Walker2DConfig, Walker2DCore
    from cilia_envs.envs.walker_config import SI_ENGINE

    if scene not in WALKER_SCENES:
        raise ValueError(f"scene must be one of {WALKER_SCENES}, got {scene!r}")
    if not isinstance(systems, int) or systems < 1:
        raise ValueError(f"systems must be a positive integer, got {systems!r}")
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ValueError(f"duration_s must be finite and > 0, got {duration_s!r}")
    if scene == "track":
        config = Walker1DConfig(design=design, task="none", **SI_ENGINE)
        core = Walker1DCore(config, 1)
    else:
        config = Walker2DConfig(design=design, task="none", **SI_ENGINE)
        core = Walker2DCore(config, 1)
    vibration = core.maps[0]
    gamma = np.repeat(np.asarray(gammas, dtype=np.float64), systems)
    drive, noise = vibration.controls(gamma)
    solid = ActiveSolid(core.design, core.solid.params, core.boundary, n_systems=gamma.size)
    state = solid.initial_state(seed, config.init)
    every = config.n_substeps
    chunk = max(every, MAX_BUFFER // gamma.size // every * every)
    warm = chunk_sizes(round(transient_s / config.physics_dt), chunk)
    n_total = round(duration_s / config.physics_dt) // every * every
    recorded = chunk_sizes(n_total, chunk)
    desc = f"{scene} {design}, {len(gammas)} Gamma x {systems}"
    with progress_bar(len(warm) + len(recorded), desc, progress) as advanced:
        for size in warm:
            solid.advance(state, size, drive=drive, noise=noise)
            advanced()
        pieces: list[Records] = []
        for size in recorded:
            pieces.append(solid.advance(state, size, drive=drive, noise=noise, record_every=every))
            advanced()
    records = join_records(pieces)
    return WalkerRuns(scene, core.design, vibration, gamma, records, float(core.position_limit))


# -- reductions --------------------------------------------------------------------------------
def pooled_velocities(t: ArrayLike, x: ArrayLike, y: ArrayLike, phi: ArrayLike) -> BodyVelocities:
    """Velocities of ``(B, R)`` pose arrays sampled at times ``t`` ``(R,)``, pooled over B."""
    rows = zip(np.atleast_2d(x), np.atleast_2d(y), np.atleast_2d(phi), strict=True)
    per_system = [body_frame_velocities(t, xb, yb, pb) for xb, yb, pb in rows]
    return BodyVelocities(
        *(np.concatenate([getattr(v, f.name) for v in per_system]) for f in fields(BodyVelocities))
    )


def top_of(samples: ArrayLike, quantile: float = 0.999) -> float:
    """A plotting range for ``|samples|``: 10% beyond their ``quantile`` (1 if all are 0)."""
    top = float(np.quantile(np.abs(np.asarray(samples)), quantile))
    return 1.1 * top if top > 0 else 1.0


def pdf_1d_record(samples: ArrayLike, bins: int, range: tuple[float, float]) -> dict[str, list]:
    """``{"x": centres, "density": ...}`` of :func:`~cilia_envs.analysis.pdfs.pdf_1d`."""
    centers, density = pdf_1d(samples, bins, range)
    return {"x": centers.tolist(), "density": density.tolist()}


def pdf_2d_record(
    a: ArrayLike, b: ArrayLike, bins: int, range: tuple[tuple[float, float], tuple[float, float]]
) -> dict[str, list]:
    """``{"x", "y", "density"}`` of :func:`~cilia_envs.analysis.pdfs.pdf_2d` (density[i][j])."""
    x, y, density = pdf_2d(a, b, bins, range)
    return {"x": x.tolist(), "y": y.tolist(), "density": density.tolist()}


def velocity_maps(v: BodyVelocities, bins: int = 80) -> dict[str, dict[str, list]]:
    """The two planes of the paper's 2D figures: ``par_perp`` (V_par-V_perp), ``speed_omega``."""
    vmax = top_of(v.speed)
    wmax = top_of(v.omega)
    return {
        "par_perp": pdf_2d_record(v.v_par, v.v_perp, bins, ((-vmax, vmax), (-vmax, vmax))),
        "speed_omega": pdf_2d_record(v.speed, v.omega, bins, ((0.0, vmax), (-wmax, wmax))),
    }


def peak_dict(peak: Peak) -> dict[str, float]:
    """A peak as ``{"position", "low", "high", "height"}``."""
    return {"position": peak.position, "low": peak.low, "high": peak.high, "height": peak.height}


def mode_peaks(
    speed: ArrayLike, omega: ArrayLike, v_scale: float, omega_scale: float
) -> dict[str, Any]:
    """v0 and omega0+- (with FWHM crossings) by the rule of the module docstring.

    Returns:
        ``v0`` (a :func:`peak_dict` or None), ``omega0`` (list, by position), and the
        histogram ranges used, ``speed_range`` and ``omega_range``.
    """
    speed = np.asarray(speed)
    omega = np.asarray(omega)
    top = RANGE_PAD * float(speed.max())
    spin = RANGE_PAD * float(np.abs(omega).max())
    v0 = (
        cruise_speed_peak(speed, range=(0.0, top), min_speed=PEAK_FLOOR * v_scale)
        if top > 0
        else None
    )
    omega0 = (
        rotation_peaks(omega, range=(-spin, spin), min_rate=PEAK_FLOOR * omega_scale)
        if spin > 0
        else []
    )
    return {
        "v0": peak_dict(v0) if v0 else None,
        "omega0": [peak_dict(p) for p in omega0],
        "speed_range": [0.0, top],
        "omega_range": [-spin, spin],
    }


def peaks_vs_gamma(runs: WalkerRuns, gammas: Sequence[float]) -> list[dict[str, Any]]:
    """Per Gamma, the peaks of Figs 4B and S11 and what goes with them.

    Each row holds the paper-unit M and D, v0 and omega0+- (:func:`mode_peaks`, cm/s and
    rad/s), the rotational weight (the fraction of samples turning faster than half the
    noiseless vortex rate) and the fraction of samples touching the wall.
    """
    rows = []
    for g in gammas:
        v = runs.velocities(g)
        v_scale, omega_scale = runs.scales(g)
        peaks = mode_peaks(v.speed, v.omega, v_scale, omega_scale) if v_scale > 0 else None
        rows.append(
            {
                "gamma": float(g),
                "paper_inertia": float(runs.vibration.paper_inertia(g)),
                "paper_noise": float(runs.vibration.paper_noise(g)),
                "v0": peaks["v0"] if peaks else None,
                "omega0": peaks["omega0"] if peaks else [],
                "rotation_weight": float(np.mean(np.abs(v.omega) > 0.5 * omega_scale))
                if peaks
                else 0.0,
                "wall_contact": float(np.mean(runs.records.contact[runs.rows(g)])),
            }
        )
    return rows


def rigid_solid_scene(duration: float, systems: int, seed: int = 1) -> SceneConfig:
    """The SI's 2D scene of Figs 4C and S9, the paper reading of ``validate_active_solid.py``.

    The 10x10 solid with ``D = 0.2``, ``M = 1``, ``tau_n = 0.5`` in a disk of radius 30 ``l0``.
    """
    return SceneConfig.fig_s9(duration=duration, systems=systems, seed=seed)


def smoothed_record(samples: ArrayLike, range: Sequence[float]) -> dict[str, list]:
    """Raw and Gaussian-filtered densities as the peak finder sees them (Fig S10B/C)."""
    pdf = smoothed_pdf(
        samples, DEFAULT_BINS, (float(range[0]), float(range[1])), DEFAULT_SMOOTHING_BINS
    )
    return {"x": pdf.centers.tolist(), "raw": pdf.raw.tolist(), "smoothed": pdf.smoothed.tolist()}


# -- plotting ----------------------------------------------------------------------------------
def pyplot():
    """matplotlib.pyplot on the Agg backend (imported on first use)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def blues(n: int) -> list:
    """``n`` colours from light to dark blue (the paper's Gamma colour code)."""
    plt = pyplot()
    return list(plt.cm.Blues(np.linspace(0.35, 1.0, n)))


def reds(n: int) -> list:
    """``n`` colours from light to dark red (the paper's noise colour code, Figs S7H/S8H)."""
    plt = pyplot()
    return list(plt.cm.Reds(np.linspace(0.35, 1.0, n)))


def panel_label(ax, label: str) -> None:
    """Write the paper's panel letter (bold, top left outside the axes)."""
    ax.text(
        -0.02,
        1.02,
        label,
        transform=ax.transAxes,
        fontweight="bold",
        ha="right",
        va="bottom",
        fontsize=11,
    )


def draw_pdf_2d(ax, record: dict[str, list], xlabel: str, ylabel: str, square: bool = False):
    """Draw a 2D density record with a log colour scale (empty bins blank); return the mesh."""
    from matplotlib.colors import LogNorm

    density = np.asarray(record["density"], dtype=np.float64)
    top = float(density.max())
    shown = np.where(density > 0, density, np.nan)
    norm = LogNorm(vmin=top * 1e-4, vmax=top) if top > 0 else None
    mesh = ax.pcolormesh(
        record["x"], record["y"], shown.T, shading="nearest", cmap="viridis", norm=norm
    )
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if square:
        ax.set_aspect("equal")
    return mesh


def draw_peak_bars(ax, peaks: Sequence[dict | None], xs: Sequence[float], **style) -> None:
    """Draw peak positions at ``xs`` with their FWHM crossings as asymmetric error bars."""
    kept = [(x, p) for x, p in zip(xs, peaks, strict=True) if p is not None]
    if not kept:
        return
    x = [k[0] for k in kept]
    pos = np.array([k[1]["position"] for k in kept])
    low = np.array([k[1]["low"] for k in kept])
    high = np.array([k[1]["high"] for k in kept])
    ax.errorbar(x, pos, yerr=[pos - low, high - pos], capsize=2, ms=4, **style)


def split_rotation_peaks(omega0: Sequence[Sequence[dict]]) -> tuple[list, list]:
    """Per Gamma, the outermost negative (omega0-) and positive (omega0+) rotational peaks."""
    minus = [
        min((p for p in peaks if p["position"] < 0), key=lambda p: p["position"], default=None)
        for peaks in omega0
    ]
    plus = [
        max((p for p in peaks if p["position"] > 0), key=lambda p: p["position"], default=None)
        for peaks in omega0
    ]
    return minus, plus


def draw_smoothed(ax, record: dict[str, list], peaks: Sequence[dict], xlabel: str) -> None:
    """Fig S10B/C: raw density in gray, filtered in black, peaks with their FWHM bars."""
    ax.plot(record["x"], record["raw"], color="0.65", lw=1, label="raw")
    ax.plot(record["x"], record["smoothed"], color="k", lw=1.3, label="Gaussian-filtered")
    for peak in peaks:
        ax.errorbar(
            peak["position"],
            peak["height"] / 2,
            xerr=[[peak["position"] - peak["low"]], [peak["high"] - peak["position"]]],
            fmt="o",
            color="tab:red",
            capsize=3,
            ms=4,
        )
        ax.axvline(peak["position"], color="tab:red", lw=0.8, ls="--")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("PDF")


def draw_design(ax, design: str | Design) -> None:
    """Schematic of a cilia array (panels (i) of Figs 5 and S11).

    Polar units (cylindrical cilia) are open circles; bistable units (rectangular cilia) are
    short bars along their buckling axis ``e_i``. The body frame's ``e_par`` points right.
    """
    d = get_design(design)
    pos, axes = d.positions, d.axis_vectors
    bistable = d.kinds == UnitKind.BISTABLE
    reach = d.radius + 1.0
    ax.add_patch(
        pyplot().Rectangle((-reach, -reach), 2 * reach, 2 * reach, fill=False, color="0.5", lw=1)
    )
    ax.scatter(pos[~bistable, 0], pos[~bistable, 1], s=18, facecolors="none", edgecolors="k")
    half = 0.35 * axes[bistable]
    for (px, py), (hx, hy) in zip(pos[bistable], half, strict=True):
        ax.plot([px - hx, px + hx], [py - hy, py + hy], color="k", lw=2.5, solid_capstyle="butt")
    ax.annotate(
        "",
        xy=(reach * 0.9, -reach * 1.15),
        xytext=(reach * 0.3, -reach * 1.15),
        arrowprops={"arrowstyle": "->", "lw": 1},
    )
    ax.text(reach * 0.95, -reach * 1.15, r"$e_\parallel$", va="center", fontsize=8)
    ax.set_xlim(-reach * 1.25, reach * 1.25)
    ax.set_ylim(-reach * 1.3, reach * 1.15)
    ax.set_aspect("equal")
    ax.axis("off")


def save_figure(fig, out_dir: str | Path, stem: str, dpi: int = 130) -> list[Path]:
    """Write ``stem.png`` and ``stem.pdf`` into ``out_dir``, close the figure, return the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{stem}.png", out / f"{stem}.pdf"]
    for path in paths:
        fig.savefig(path, dpi=dpi)
    pyplot().close(fig)
    return paths
