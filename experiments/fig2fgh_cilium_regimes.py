"""Fig 2F-H and S5 for the single-cilium model: V_x PDFs, <V_x^2> vs Gamma, tracks, regimes.

Every (Gamma, seed) pair is one system of a single batched run of the fast scheme, started
straight in the middle of the 20 cm track (SI Fig S5); the seed draws the initial bow, i.e. the
buckling side. ``run`` returns the regime table and the period-averaged V_x of every run;
``plot`` draws (F, G) the V_x PDFs at ``pdf_gammas``, (H) <V_x^2> against Gamma coloured by
regime, and (S5) the top-body tracks x(t) at ``pdf_gammas``.

Usage: ``python experiments/fig2fgh_cilium_regimes.py [--smoke] [--reading paper] [--out results/]
[--set FIELD=VALUE ...] [--tag NAME]``. Writes ``fig2fgh_<tag or reading>.png/.pdf/.json`` under
``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from cilia_envs.figures.common import save_figure
from cilia_envs.physics.cilium import DEFAULT_DT, CiliumParams, simulate
from cilia_envs.physics.cilium.regimes import REGIMES, analyse


@dataclasses.dataclass(frozen=True)
class Config:
    """Sweep settings (times in s)."""

    reading: str = "paper"
    overrides: tuple[str, ...] = ()
    tag: str = ""
    gammas: tuple[float, ...] = (0.6, 0.8, 1.0, 1.2, 1.5, 1.8, 2.1, 2.4, 2.7, 3.0, 3.5, 4.0)
    pdf_gammas: tuple[float, ...] = (1.2, 1.8, 2.4, 3.0)
    seeds: int = 4
    duration: float = 20.0
    dt: float = DEFAULT_DT

    @classmethod
    def smoke(cls) -> Config:
        """A few seconds in all."""
        return cls(gammas=(1.0, 2.4), pdf_gammas=(2.4,), seeds=1, duration=0.5)

    @property
    def name(self) -> str:
        """Stem of the output files."""
        return f"fig2fgh_{self.tag or self.reading}"

    @property
    def params(self) -> CiliumParams:
        """The parameters of the chosen reading with the overrides applied."""
        return CiliumParams.readings()[self.reading].with_overrides(list(self.overrides))


def run(cfg: Config) -> dict:
    """Simulate every (Gamma, seed); return the per-run observables and V_x series."""
    p = cfg.params
    gammas = sorted(set(cfg.gammas) | set(cfg.pdf_gammas))
    grid = np.repeat(gammas, cfg.seeds)
    seeds = np.tile(np.arange(cfg.seeds), len(gammas))
    start = time.perf_counter()
    tr = simulate(p, grid, cfg.duration, dt=cfg.dt, rng=np.random.default_rng(0))
    wall = time.perf_counter() - start
    per = round(1.0 / (p.frequency * (tr.t[1] - tr.t[0])))  # records per plate period
    runs = []
    for b, (g, s) in enumerate(zip(grid, seeds, strict=True)):
        res = analyse(tr.t, tr.top[b, :, 0], p.frequency, 0.5 * p.track_length)
        runs.append(
            {
                "gamma": float(g),
                "seed": int(s),
                **res.summary(),
                "vx_cm_s": (100 * res.vx).tolist(),
                "x_cm": (100 * tr.top[b, ::per, 0]).tolist(),
            }
        )
    return {
        "config": dataclasses.asdict(cfg),
        "params": dataclasses.asdict(p),
        "wall_seconds": wall,
        "track_dt": 1.0 / p.frequency,
        "runs": runs,
    }


def regime_table(results: dict) -> list[dict]:
    """Per Gamma: regime counts over seeds, mean cruise speed and mean <V_x^2>."""
    rows = []
    for g in sorted({r["gamma"] for r in results["runs"]}):
        rs = [r for r in results["runs"] if r["gamma"] == g]
        counts = {k: sum(r["regime"] == k for r in rs) for k in REGIMES}
        rows.append(
            {
                "gamma": g,
                "regimes": {k: v for k, v in counts.items() if v},
                "cruise_speed_cm_s": float(np.mean([r["cruise_speed_cm_s"] for r in rs])),
                "vx2_cm2_s2": float(np.mean([r["vx2_cm2_s2"] for r in rs])),
            }
        )
    return rows


def plot(results: dict, out_dir: Path) -> list[Path]:
    """Draw the figure; return the written files."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cfg = results["config"]
    runs = results["runs"]
    colors = dict(
        zip(REGIMES, ("0.5", "tab:purple", "tab:blue", "tab:red", "tab:green"), strict=True)
    )
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    ax = axes[0]
    for g in cfg["pdf_gammas"]:
        vx = np.concatenate([r["vx_cm_s"] for r in runs if r["gamma"] == g])
        ax.hist(vx, bins=60, density=True, histtype="step", label=f"$\\Gamma$ = {g:g}")
    ax.set(xlabel="$V_x$ (cm/s)", ylabel="PDF", title="F-G: $V_x$ PDFs", yscale="log")
    ax.legend(fontsize=8)
    ax = axes[1]
    for r in runs:
        ax.scatter(r["gamma"], r["vx2_cm2_s2"], color=colors[r["regime"]], s=14)
    for k in REGIMES:
        ax.scatter([], [], color=colors[k], label=k)
    ax.set(
        xlabel="$\\Gamma$",
        ylabel="$\\langle V_x^2 \\rangle$ (cm$^2$/s$^2$)",
        title="H: second moment",
        yscale="log",
    )
    ax.legend(fontsize=8)
    ax = axes[2]
    dt = results["track_dt"]
    for g in cfg["pdf_gammas"]:
        r = next(r for r in runs if r["gamma"] == g)
        ax.plot(dt * np.arange(len(r["x_cm"])), r["x_cm"], label=f"$\\Gamma$ = {g:g}")
    ax.axhline(10, color="k", lw=0.5)
    ax.axhline(-10, color="k", lw=0.5)
    ax.set(xlabel="t (s)", ylabel="top x (cm)", title="S5: tracks (seed 0)")
    ax.legend(fontsize=8)
    fig.suptitle(
        f"single cilium, reading '{cfg['reading']}' {' '.join(cfg['overrides'])}", fontsize=9
    )
    fig.tight_layout()
    stem = Config(**{k: v for k, v in cfg.items() if k in ("reading", "tag")}).name
    return save_figure(fig, out_dir, stem, dpi=110)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="tiny sizes, a few seconds")
    parser.add_argument("--reading", default="paper", choices=tuple(CiliumParams.readings()))
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    parser.add_argument("--seeds", type=int, default=None)
    parser.add_argument("--tag", default="", help="output name (default: the reading)")
    parser.add_argument("--out", type=Path, default=Path("results"))
    args = parser.parse_args(argv)
    cfg = Config.smoke() if args.smoke else Config()
    cfg = dataclasses.replace(
        cfg,
        reading=args.reading,
        overrides=tuple(args.overrides),
        seeds=args.seeds or cfg.seeds,
        tag=args.tag,
    )
    results = run(cfg)
    results["table"] = regime_table(results)
    args.out.mkdir(parents=True, exist_ok=True)
    slim = {k: v for k, v in results.items() if k != "runs"}
    slim["runs"] = [
        {k: v for k, v in r.items() if k not in ("vx_cm_s", "x_cm")} for r in results["runs"]
    ]
    (args.out / f"{cfg.name}.json").write_text(json.dumps(slim, indent=1))
    for row in results["table"]:
        print(
            f"Gamma={row['gamma']:<4g} {row['regimes']}  v0={row['cruise_speed_cm_s']:.2f} "
            f"cm/s  <V_x^2>={row['vx2_cm2_s2']:.2f} cm^2/s^2"
        )
    print(f"simulation wall time {results['wall_seconds']:.1f} s;", *plot(results, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
