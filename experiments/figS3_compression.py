"""Fig S3B for the single-cilium model: force-displacement of the compressed x5 sample.

``run`` compresses the 30 mm sample quasi-statically (see
:mod:`cilia_envs.physics.cilium.compression`) for each bending-site reading; ``plot`` draws the
curves, marks the peak, and shows the chain at the displacement c = 10 mm (the figure's inset).

Usage: ``python experiments/figS3_compression.py [--smoke] [--out results/]``. Writes
``figS3_compression.png/.pdf/.json`` under ``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from cilia_envs.figures.common import save_figure
from cilia_envs.physics.cilium import CiliumParams
from cilia_envs.physics.cilium.compression import CompressionTest, run_compression


@dataclasses.dataclass(frozen=True)
class Config:
    """Which readings to compress and how finely."""

    sites: tuple[str, ...] = ("node", "midpoint")
    test: CompressionTest = dataclasses.field(default_factory=CompressionTest)
    inset_mm: float = 10.0

    @classmethod
    def smoke(cls) -> Config:
        """A few seconds."""
        return cls(sites=("node",), test=CompressionTest(n_points=21))


def run(cfg: Config) -> dict:
    """One curve per bending site: displacement (mm), force (N), shapes (mm), peak."""
    curves = {}
    for site in cfg.sites:
        res = run_compression(CiliumParams(bending_site=site), cfg.test)
        force, disp = res.peak
        k = int(np.abs(res.displacement * 1e3 - cfg.inset_mm).argmin())
        curves[site] = {
            "displacement_mm": (1e3 * res.displacement).tolist(),
            "force_N": res.force.tolist(),
            "peak_force_N": force,
            "peak_displacement_mm": 1e3 * disp,
            "inset_mm": float(1e3 * res.displacement[k]),
            "inset_shape_mm": (1e3 * res.shapes[k]).tolist(),
        }
    return {"config": {"sites": cfg.sites, "test": dataclasses.asdict(cfg.test)}, "curves": curves}


def plot(results: dict, out_dir: Path) -> list[Path]:
    """Draw curves and inset shapes; return the written files."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(8, 3.6), gridspec_kw={"width_ratios": [2, 1]})
    for site, c in results["curves"].items():
        (line,) = ax.plot(c["displacement_mm"], c["force_N"], label=f"k_b at {site}")
        ax.plot(c["peak_displacement_mm"], c["peak_force_N"], "o", color=line.get_color())
        shape = np.array(c["inset_shape_mm"])
        ax2.plot(shape[:, 0], shape[:, 1], ".-", color=line.get_color())
    ax.set(xlabel="displacement (mm)", ylabel="force (N)", title="S3B: compression, x5 sample")
    ax.legend(fontsize=8)
    ax2.axhline(0, color="k", lw=0.8)
    c = next(iter(results["curves"].values()))
    ax2.set(
        xlabel="x (mm)",
        ylabel="z (mm)",
        title=f"shape at c = {c['inset_mm']:.1f} mm",
        aspect="equal",
    )
    fig.tight_layout()
    return save_figure(fig, out_dir, "figS3_compression", dpi=110)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="tiny sizes, a few seconds")
    parser.add_argument("--out", type=Path, default=Path("results"))
    args = parser.parse_args(argv)
    results = run(Config.smoke() if args.smoke else Config())
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "figS3_compression.json").write_text(json.dumps(results))
    for site, c in results["curves"].items():
        print(
            f"k_b at {site}: peak {c['peak_force_N']:.3f} N at {c['peak_displacement_mm']:.2f} mm;"
            f" {c['force_N'][-1]:.3f} N at {c['displacement_mm'][-1]:.1f} mm"
        )
    print(*plot(results, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
