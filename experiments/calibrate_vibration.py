"""Check the Gamma map's regimes with the engine: the 1D track (Fig 2) and the 2D arena (Fig 4B).

For each Gamma of a grid, B walkers run at constant Gamma through the same vibration map and
scene geometry as the envs (``CiliaWalker1D-v0``: bidirectional 5x5 on the 15 cm track;
``CiliaWalker2D-v0``: isotropic 5x5 in the 16 cm arena), with the SI's engine the map was
calibrated with (:data:`cilia_envs.envs.walker_config.SI_ENGINE`, Euler–Maruyama at 5 ms),
sampled every control interval (0.1 s). Measured:

* 1D: the trapped fraction (``|V_x| < 0.25 a(Gamma)`` within ``WALL_ZONE`` of a wall, the
  statistical weight of S8H), the rate of reversals at the walls and of *spontaneous*
  reversals (direction changes with the centre more than ``MIDTRACK_MARGIN`` from where the
  body meets a wall), ``<V_x^2>``. A direction is the sign of ``V_x`` once
  ``|V_x| > 0.5 V_rms`` (``V_rms^2 = <V_x^2>``), kept until the other sign passes it.
* 2D: the fractions of time in translation and rotation by the envs' mode rule, and the
  switching rate between locomotion modes.

Regimes (1D): static if ``a = 0``; trapped if the trapped fraction exceeds one half;
erratic if spontaneous reversals happen at least ``ERRATIC_RATE`` times per 100 s; else
reversing. Rates are per 100 s of physical time and per walker.

    PYTHONPATH=. python experiments/calibrate_vibration.py --out docs/figures
    PYTHONPATH=. python experiments/calibrate_vibration.py --smoke --out /tmp/cal
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from cilia_envs.analysis.modes import MODE_ENTER, MODE_LEAVE, Mode, classify_2d, mode_fractions
from cilia_envs.envs.walker1d import Walker1DConfig, Walker1DCore
from cilia_envs.envs.walker2d import Walker2DConfig, Walker2DCore
from cilia_envs.envs.walker_config import SI_ENGINE
from cilia_envs.physics.active_solid import ActiveSolid, vortex_rotation_rate
from cilia_envs.physics.vibration import GammaMap, VibrationMap

#: Direction threshold, as a fraction of the noiseless cruise speed a(Gamma).
DIRECTION_THRESHOLD = 0.25
#: A reversal farther than this (l0) from the wall-contact position is spontaneous.
MIDTRACK_MARGIN = 3.0
#: A slow walker this close (l0) to its wall-contact position is trapped.
WALL_ZONE = 1.0
#: Spontaneous reversals per 100 s and walker above which the 1D regime is erratic.
ERRATIC_RATE = 0.5


@dataclass(frozen=True)
class CalibrationConfig:
    """What to run: Gamma grid, walkers per Gamma, duration per walker, seed."""

    gammas: tuple[float, ...] = tuple(np.round(np.arange(0.5, 6.01, 0.25), 2))
    systems_1d: int = 16
    systems_2d: int = 8
    duration_s: float = 500.0
    seed: int = 0
    transient_s: float = 20.0


@dataclass
class Results:
    """Per-Gamma statistics of the two scenes (lists aligned with ``gammas``)."""

    config: dict
    gammas: list[float]
    paper_inertia_1d: list[float] = field(default_factory=list)
    paper_noise_1d: list[float] = field(default_factory=list)
    trapped_fraction: list[float] = field(default_factory=list)
    wall_reversals: list[float] = field(default_factory=list)
    spontaneous_reversals: list[float] = field(default_factory=list)
    vx2_cm2_s2: list[float] = field(default_factory=list)
    regime_1d: list[str] = field(default_factory=list)
    paper_inertia_2d: list[float] = field(default_factory=list)
    paper_noise_2d: list[float] = field(default_factory=list)
    translation: list[float] = field(default_factory=list)
    rotation: list[float] = field(default_factory=list)
    switches: list[float] = field(default_factory=list)
    wall_seconds: float = 0.0


def _simulate(core_class, config, gamma: float, n_systems: int, duration_s: float, seed: int):
    core = core_class(config, n_systems)
    gamma_map: GammaMap = core.maps[0]
    solid = ActiveSolid(core.design, core.solid.params, core.boundary, n_systems=n_systems)
    state = solid.initial_state(seed, config.init)
    drive, noise = (float(v) for v in gamma_map.controls(gamma))
    n_steps = round(duration_s / config.physics_dt)
    records = solid.advance(
        state, n_steps, drive=drive, noise=noise, record_every=config.n_substeps
    )
    return core, gamma_map, drive, records


def directions(vx: np.ndarray, threshold: float) -> np.ndarray:
    """``(B, R)`` direction (+1/-1, 0 before the first) with hysteresis at ``+-threshold``."""
    sign = np.where(vx > threshold, 1, np.where(vx < -threshold, -1, 0))
    idx = np.where(sign != 0, np.arange(vx.shape[1]), 0)
    np.maximum.accumulate(idx, axis=1, out=idx)
    filled = np.take_along_axis(sign, idx, axis=1)
    return np.where(np.cumsum(sign != 0, axis=1) > 0, filled, 0)


def track_statistics(gamma: float, cfg: CalibrationConfig, config=None) -> dict:
    """1D statistics at constant ``gamma`` (see the module docstring)."""
    config = config or Walker1DConfig(**SI_ENGINE)
    core, gamma_map, drive, rec = _simulate(
        Walker1DCore, config, gamma, cfg.systems_1d, cfg.duration_s, cfg.seed
    )
    skip = round(cfg.transient_s / config.control_dt)
    vx, x = rec.vx[:, skip:], rec.x[:, skip:]
    total_100s = vx.size * config.control_dt / 100.0
    out = {
        "paper_inertia": float(np.asarray(gamma_map.paper_inertia(gamma))),
        "paper_noise": float(np.asarray(gamma_map.paper_noise(gamma))),
        "vx2_cm2_s2": float(np.mean(gamma_map.to_cm_per_s(vx) ** 2)),
    }
    if drive == 0:
        return {
            **out,
            "trapped_fraction": 0.0,
            "wall_reversals": 0.0,
            "spontaneous_reversals": 0.0,
            "regime": "static",
        }
    d = directions(vx, 0.5 * np.sqrt(np.mean(vx**2)))
    flips = (d[:, 1:] * d[:, :-1]) < 0
    mid = np.abs(x[:, 1:]) < core.position_limit - MIDTRACK_MARGIN
    spontaneous = np.sum(flips & mid) / total_100s
    at_wall = np.abs(x) > core.position_limit - WALL_ZONE
    trapped = float(np.mean((np.abs(vx) < DIRECTION_THRESHOLD * drive) & at_wall))
    if trapped > 0.5:
        regime = "trapped"
    elif spontaneous >= ERRATIC_RATE:
        regime = "erratic"
    else:
        regime = "reversing"
    return {
        **out,
        "trapped_fraction": trapped,
        "wall_reversals": float(np.sum(flips & ~mid) / total_100s),
        "spontaneous_reversals": float(spontaneous),
        "regime": regime,
    }


def arena_statistics(gamma: float, cfg: CalibrationConfig, config=None) -> dict:
    """2D mode fractions and switching rate at constant ``gamma``."""
    # the isotropic law's own calibration (the erratic preset differs only above Gamma 4.5)
    config = config or Walker2DConfig(task="none", vibration=VibrationMap.isotropic(), **SI_ENGINE)
    core, gamma_map, drive, rec = _simulate(
        Walker2DCore, config, gamma, cfg.systems_2d, cfg.duration_s, cfg.seed
    )
    out = {
        "paper_inertia": float(np.asarray(gamma_map.paper_inertia(gamma))),
        "paper_noise": float(np.asarray(gamma_map.paper_noise(gamma))),
    }
    if drive == 0:
        return {**out, "translation": 0.0, "rotation": 0.0, "switches": 0.0}
    skip = round(cfg.transient_s / config.control_dt)
    omega_ref = drive * vortex_rotation_rate(core.design, gamma_map.tau_n)
    fractions, n_switches = [], 0
    for b in range(rec.x.shape[0]):
        modes = classify_2d(
            rec.speed[b, skip:],
            rec.omega[b, skip:],
            drive,
            omega_ref,
            enter=MODE_ENTER,
            leave=MODE_LEAVE,
        )
        fractions.append(mode_fractions(modes))
        moving = modes[modes != Mode.STATIC]
        n_switches += int(np.sum(moving[1:] != moving[:-1]))
    total_100s = rec.x[:, skip:].size * config.control_dt / 100.0
    return {
        **out,
        "translation": float(np.mean([f["translation"] for f in fractions])),
        "rotation": float(np.mean([f["rotation"] for f in fractions])),
        "switches": n_switches / total_100s,
    }


def run(cfg: CalibrationConfig) -> Results:
    """Sweep the Gamma grid in both scenes."""
    res = Results(config=asdict(cfg), gammas=list(map(float, cfg.gammas)))
    start = time.perf_counter()
    for gamma in cfg.gammas:
        s1 = track_statistics(gamma, cfg)
        res.paper_inertia_1d.append(s1["paper_inertia"])
        res.paper_noise_1d.append(s1["paper_noise"])
        res.trapped_fraction.append(s1["trapped_fraction"])
        res.wall_reversals.append(s1["wall_reversals"])
        res.spontaneous_reversals.append(s1["spontaneous_reversals"])
        res.vx2_cm2_s2.append(s1["vx2_cm2_s2"])
        res.regime_1d.append(s1["regime"])
        s2 = arena_statistics(gamma, cfg)
        res.paper_inertia_2d.append(s2["paper_inertia"])
        res.paper_noise_2d.append(s2["paper_noise"])
        res.translation.append(s2["translation"])
        res.rotation.append(s2["rotation"])
        res.switches.append(s2["switches"])
        line_1d = (
            f"1D {s1['regime']:9s} trapped {s1['trapped_fraction']:.2f} "
            f"spont {s1['spontaneous_reversals']:6.2f}/100s"
        )
        line_2d = (
            f"2D trans {s2['translation']:.2f} rot {s2['rotation']:.2f} "
            f"switches {s2['switches']:.2f}/100s"
        )
        print(f"Gamma {gamma:4.2f}  {line_1d}  {line_2d}", flush=True)
    res.wall_seconds = time.perf_counter() - start
    return res


def plot(res: Results, out_dir: Path) -> Path:
    """Draw the regime figure (``vibration_regimes.png``) into ``out_dir``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = np.asarray(res.gammas)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4), constrained_layout=True)
    colours = {"static": "0.85", "trapped": "#fde0c5", "reversing": "#d5f0d5", "erratic": "#e3d5f0"}
    for ax in axes[:2]:
        for gamma, regime in zip(g, res.regime_1d, strict=True):
            ax.axvspan(gamma - 0.125, gamma + 0.125, color=colours[regime], lw=0)
    ax = axes[0]
    ax.plot(g, res.trapped_fraction, "o-", color="tab:orange", label="trapped fraction")
    ax.set_ylabel("trapped fraction")
    ax2 = ax.twinx()
    ax2.plot(g, res.vx2_cm2_s2, "s-", color="tab:blue", ms=3, label=r"$\langle V_x^2\rangle$")
    ax2.set_ylabel(r"$\langle V_x^2\rangle$ (cm$^2$/s$^2$)")
    ax.set_title("1D bidirectional walker, 15 cm track")
    ax = axes[1]
    ax.plot(g, res.wall_reversals, "o-", label="at the walls")
    ax.plot(g, res.spontaneous_reversals, "s-", label="spontaneous (mid-track)")
    ax.set_ylabel("reversals per 100 s")
    ax.legend(fontsize=8)
    ax.set_title("1D regimes: " + ", ".join(f"{k}" for k in colours))
    ax = axes[2]
    ax.plot(g, res.translation, "o-", label="translation")
    ax.plot(g, res.rotation, "s-", label="rotation")
    ax.set_ylabel("fraction of time")
    ax3 = ax.twinx()
    ax3.plot(g, res.switches, "^--", color="0.4", ms=3)
    ax3.set_ylabel("switches per 100 s (dashed)")
    ax.legend(fontsize=8)
    ax.set_title("2D isotropic walker, 16 cm arena")
    for ax in axes:
        ax.set_xlabel(r"$\Gamma$")
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "vibration_regimes.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/figures"))
    parser.add_argument("--smoke", action="store_true", help="tiny run (seconds) for tests")
    args = parser.parse_args()
    cfg = CalibrationConfig()
    if args.smoke:
        cfg = CalibrationConfig(
            gammas=(0.5, 1.5, 2.5, 3.5),
            systems_1d=2,
            systems_2d=2,
            duration_s=30.0,
            transient_s=5.0,
        )
    res = run(cfg)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "vibration_regimes.json").write_text(json.dumps(asdict(res), indent=1))
    print(f"wrote {plot(res, args.out)} ({res.wall_seconds:.0f} s of simulation)")


if __name__ == "__main__":
    main()
