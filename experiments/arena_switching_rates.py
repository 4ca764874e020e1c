"""Converged switching rates of the arena at D = 0.3 and 0.4 (issue 15 section 2's target).

The arena scene of ``cilia-envs accuracy`` (Eqs. rigid_2D, 10x10, ``R = 30``, ``M = 1``), run at
each noise with Heun at a ladder of steps and Euler-Maruyama at the SI's step, enough
independent systems that the seed error resolves a bias well below the seed error of a
16 x 5000 run. Each run is reduced by the package's statistics (``cilia-envs stats``'s
classifier) to the switches translation -> rotation, rotation -> translation and their sum, per
1000 time units, in every system.

* **Reference** (the converged value): Heun at the finest step. Heun is weak order 2, so its
  residual bias at the finest step is ``(h_K / h_0)^2`` of the coarsest step's: 1/16 for
  0.0025 against 0.01, left in the reference and stated with it.
* **Bias** of every (scheme, step): ``value - reference``, error ``sqrt(e^2 + e_ref^2)``
  (independent systems: the steps share the initial states, not the noise).
* **The target** for the statistics' default (Heun, ``dt = 0.01``): the bias below the seed
  error of a 16 x 5000 run, ``e_16x5000 = e sqrt(systems duration / (16 * 5000))`` (the
  measured error scaled by the simulated time), and the bias within 10 % of the reference;
  each judged on the bias itself and on its two-sigma bound ``|bias| + 2 bias_error``.

Every finished run is kept under ``OUT/runs`` (:mod:`cilia_envs.accuracy.checkpoint`): run the
same command again after an interrupt and it goes on where it stopped.

Usage: ``PYTHONPATH=. python experiments/arena_switching_rates.py [--smoke] [--noises D ...]
[--systems N ...] [--duration T] [--seeds S ...] [--heun-dts DT ...] [--euler-dts DT ...]
[--out DIR]``. Writes
``arena_switching_rates.json`` and ``.png`` under ``--out`` and prints a Markdown table.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from cilia_envs.accuracy.checkpoint import RunRequest, checkpointed_run
from cilia_envs.accuracy.estimates import standard_error
from cilia_envs.accuracy.scenes import Run, get_scene
from cilia_envs.figures.common import pyplot, save_figure

#: The rates reported, per 1000 time units.
RATES = ("rate_t_to_r", "rate_r_to_t", "rate_total")
#: The size the issue's target is stated for: systems x time units.
TARGET_SIZE = (16, 5000.0)
#: The relative bias the issue asks the default to stay within.
TARGET_FRACTION = 0.10


@dataclasses.dataclass(frozen=True)
class Config:
    """The noises, the sizes and the ladder (times in ``l0 / V0``).

    Attributes:
        noises: the noise strengths D.
        systems: independent systems per run, one entry per noise.
        duration: simulated time per system after the transient.
        heun_dts: Heun's ladder, coarse to fine; the finest step is the reference.
        euler_dts: Euler-Maruyama's steps (the SI's scheme), compared with the same reference.
        default: the scheme and step whose bias the target is about (``cilia-envs stats``'s).
        seeds: one batch of ``systems`` per seed, pooled (their systems are independent:
            :func:`~cilia_envs.physics.rng.seed_states` spawns each system's stream from its
            batch's seed); every (scheme, step) runs the same batches.
    """

    noises: tuple[float, ...] = (0.3, 0.4)
    systems: tuple[int, ...] = (128, 64)
    duration: float = 10000.0
    heun_dts: tuple[float, ...] = (0.01, 0.0025)
    euler_dts: tuple[float, ...] = (0.01,)
    default: tuple[str, float] = ("heun", 0.01)
    seeds: tuple[int, ...] = (0,)

    def __post_init__(self) -> None:
        if not self.noises or any(not (math.isfinite(d) and d > 0) for d in self.noises):
            raise ValueError(f"noises must be finite and > 0, got {self.noises!r}")
        if len(self.systems) != len(self.noises) or any(
            not isinstance(n, int) or n < 2 for n in self.systems
        ):
            raise ValueError(
                f"systems needs one integer >= 2 per noise ({len(self.noises)}), "
                f"got {self.systems!r}"
            )
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration must be finite and > 0, got {self.duration!r}")
        for name in ("heun_dts", "euler_dts"):
            dts = getattr(self, name)
            if any(not (math.isfinite(d) and d > 0) for d in dts) or list(dts) != sorted(
                set(dts), reverse=True
            ):
                raise ValueError(f"{name} must be steps > 0, coarse to fine, got {dts!r}")
        if not self.heun_dts:
            raise ValueError("heun_dts must hold at least the reference step")
        if not self.seeds or len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds must be distinct integers, at least one, got {self.seeds!r}")
        scheme, dt = self.default
        if dt not in {"heun": self.heun_dts, "euler": self.euler_dts}.get(scheme, ()):
            raise ValueError(f"default {self.default!r} must be one of the runs' (scheme, dt)")

    @classmethod
    def smoke(cls) -> Config:
        """A seconds-long size (tests)."""
        return cls(
            noises=(0.4,),
            systems=(2,),
            duration=40.0,
            heun_dts=(0.02, 0.01),
            euler_dts=(0.02,),
            default=("heun", 0.02),
        )

    def runs(self) -> list[tuple[str, float]]:
        """The (scheme, dt) pairs of one noise, Heun's ladder first."""
        return [("heun", dt) for dt in self.heun_dts] + [("euler", dt) for dt in self.euler_dts]


def rate_groups(run: Run) -> dict[str, np.ndarray]:
    """Per system: the two switching rates and their sum (switches per 1000 time units)."""
    t_to_r = np.asarray(run.groups["rate_t_to_r"], dtype=float)
    r_to_t = np.asarray(run.groups["rate_r_to_t"], dtype=float)
    return {"rate_t_to_r": t_to_r, "rate_r_to_t": r_to_t, "rate_total": t_to_r + r_to_t}


def measure(values: np.ndarray) -> tuple[float, float]:
    """The mean over systems (all run for the same time: the pooled rate) and its error."""
    error = standard_error(values)
    if error is None:
        raise ValueError(f"a rate needs two or more finite system values, got {values!r}")
    return float(np.nanmean(values)), error


def compare(
    measured: dict[tuple[str, float], dict[str, tuple[float, float]]],
    reference_run: tuple[str, float],
    simulated_time: float,
) -> dict[str, dict[str, dict[str, float | bool | None]]]:
    """Each run's rates against the reference run's: bias, its error, 16 x 5000 error.

    Args:
        measured: ``(scheme, dt) -> rate -> (value, error)``.
        reference_run: the key of the reference.
        simulated_time: systems x duration of each run (what its error was measured over).

    Returns:
        ``"scheme dt" -> rate -> {value, stat_error, bias, bias_error, bias_bound,
        relative_bias, relative_bias_error, stat_error_16x5000, below_16x5000,
        below_16x5000_2sigma, within_10_percent, within_10_percent_2sigma}``:
        ``bias_bound = |bias| + 2 bias_error``; each target is judged on the bias itself and,
        ``_2sigma``, on its bound (None for the reference, whose bias is 0 by construction);
        the relative bias is None when the reference rate is 0 (no switch seen).
    """
    scale = math.sqrt(simulated_time / (TARGET_SIZE[0] * TARGET_SIZE[1]))
    out: dict[str, dict[str, dict[str, float | bool | None]]] = {}
    for key, rates in measured.items():
        row: dict[str, dict[str, float | bool | None]] = {}
        for name, (value, error) in rates.items():
            ref, ref_error = measured[reference_run][name]
            bias = value - ref
            bias_error = ref_error if key == reference_run else math.hypot(error, ref_error)
            e16 = error * scale
            bound = abs(bias) + 2.0 * bias_error
            is_ref = key == reference_run
            row[name] = {
                "value": value,
                "stat_error": error,
                "bias": bias,
                "bias_error": bias_error,
                "bias_bound": bound,
                "relative_bias": bias / ref if ref > 0 else None,
                "relative_bias_error": bias_error / ref if ref > 0 else None,
                "stat_error_16x5000": e16,
                "below_16x5000": None if is_ref else abs(bias) < e16,
                "below_16x5000_2sigma": None if is_ref else bound < e16,
                "within_10_percent": None if is_ref else abs(bias) < TARGET_FRACTION * ref,
                "within_10_percent_2sigma": None if is_ref else bound < TARGET_FRACTION * ref,
            }
        out[f"{key[0]} {key[1]:g}"] = row
    return out


def run_noise(
    config: Config, noise: float, systems: int, directory: Path | None
) -> dict[str, object]:
    """All runs of one noise (every seed's batch), compared with the reference; the cost."""
    scene = get_scene("arena", noise=noise)
    measured: dict[tuple[str, float], dict[str, tuple[float, float]]] = {}
    walls: dict[str, float | None] = {}
    total = systems * len(config.seeds)
    for scheme, dt in config.runs():
        groups: dict[str, list[np.ndarray]] = {k: [] for k in RATES}
        seconds = 0.0
        for seed in config.seeds:
            t0 = time.perf_counter()
            request = RunRequest(scene, scheme, dt, systems, config.duration, seed)
            run, loaded = checkpointed_run(request, directory)
            state = "loaded" if loaded else f"ran in {time.perf_counter() - t0:.0f} s"
            where = f"D={noise:g} {scheme} dt={dt:g} seed {seed}"
            print(f"{where}: {state}", file=sys.stderr, flush=True)
            if run.diverged:
                raise RuntimeError(f"{where} diverged: {run.message}")
            for k, v in rate_groups(run).items():
                groups[k].append(v)
            seconds += run.wall_seconds
        measured[(scheme, dt)] = {k: measure(np.concatenate(v)) for k, v in groups.items()}
        cost = seconds / (total * config.duration) * 1e6
        walls[f"{scheme} {dt:g}"] = None if math.isnan(cost) else cost
    reference_run = ("heun", config.heun_dts[-1])
    return {
        "noise": noise,
        "systems": total,
        "reference": f"heun {reference_run[1]:g}",
        "rows": compare(measured, reference_run, total * config.duration),
        "wall_us_per_time_unit": walls,
        "classifier": {k: scene.parameters()[k] for k in ("min_dwell", "sample_every")},
    }


def run_all(config: Config, out: Path | None) -> dict:
    """Every noise; runs kept under ``out/runs`` when ``out`` is given."""
    directory = None if out is None else out / "runs"
    return {
        "config": dataclasses.asdict(config),
        "target_size": list(TARGET_SIZE),
        "target_fraction": TARGET_FRACTION,
        "noises": [
            run_noise(config, d, n, directory)
            for d, n in zip(config.noises, config.systems, strict=True)
        ],
    }


def _pm(value: float, error: float, digits: int = 3) -> str:
    return f"{value:.{digits}f} ± {error:.{digits}f}"


def _percent(x: float, ref: float) -> str:
    return f"{100 * x / ref:.1f}" if ref > 0 else "-"


def _verdict(row: dict, name: str) -> str:
    point, bound = row[name], row[f"{name}_2sigma"]
    if point is None:
        return "-"
    return f"{'yes' if point else 'no'} / {'yes' if bound else 'no'}"


def table(result: dict) -> str:
    """One Markdown table: each run's rates, the total's bias and the targets (point / 2 sigma)."""
    lines = [
        "| D | scheme, dt | T->R | R->T | total | bias (%) | 2-sigma bound (%) | "
        "e 16x5000 (%) | bias < e 16x5000 | bias < 10 % | us / time unit |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for block in result["noises"]:
        for key, row in block["rows"].items():
            t = row["rate_total"]
            ref = t["value"] - t["bias"]
            rel = (
                "-"
                if t["relative_bias"] is None
                else f"{100 * t['relative_bias']:+.1f} ± {100 * t['relative_bias_error']:.1f}"
            )
            cost = block["wall_us_per_time_unit"][key]
            marker = " (reference)" if key == block["reference"] else ""
            lines.append(
                f"| {block['noise']:g} | {key}{marker} | "
                f"{_pm(row['rate_t_to_r']['value'], row['rate_t_to_r']['stat_error'])} | "
                f"{_pm(row['rate_r_to_t']['value'], row['rate_r_to_t']['stat_error'])} | "
                f"{_pm(t['value'], t['stat_error'])} | {rel} | {_percent(t['bias_bound'], ref)} | "
                f"{_percent(t['stat_error_16x5000'], ref)} | {_verdict(t, 'below_16x5000')} | "
                f"{_verdict(t, 'within_10_percent')} | "
                f"{'-' if cost is None else f'{cost:.0f}'} |"
            )
    return "\n".join(lines)


def plot(result: dict, out_dir: Path) -> list[Path]:
    """Total switching rate against the step, per noise and scheme, the reference +-10 %."""
    plt = pyplot()
    blocks = result["noises"]
    fig, axes = plt.subplots(1, len(blocks), figsize=(4.2 * len(blocks), 3.4), squeeze=False)
    for ax, block in zip(axes[0], blocks, strict=True):
        ref = block["rows"][block["reference"]]["rate_total"]
        ax.axhspan(
            ref["value"] * (1 - TARGET_FRACTION),
            ref["value"] * (1 + TARGET_FRACTION),
            color="0.85",
            label="reference ± 10 %",
        )
        for scheme, marker in (("heun", "o"), ("euler", "s")):
            keys = [k for k in block["rows"] if k.split()[0] == scheme]
            if not keys:
                continue
            dts = [float(k.split()[1]) for k in keys]
            vals = [block["rows"][k]["rate_total"]["value"] for k in keys]
            errs = [block["rows"][k]["rate_total"]["stat_error"] for k in keys]
            ax.errorbar(dts, vals, yerr=errs, marker=marker, capsize=3, ls="-", label=scheme)
        ax.set_xscale("log")
        ax.set_xlabel("dt (l0 / V0)")
        ax.set_ylabel("switches per 1000 time units")
        ax.set_title(f"D = {block['noise']:g}, {block['systems']} systems")
        ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, out_dir, "arena_switching_rates", dpi=110)


def main(argv: list[str] | None = None) -> int:
    """Run the study, print the table, write the JSON and the figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="a seconds-long size (tests)")
    parser.add_argument("--noises", type=float, nargs="+", default=None, help="noise D values")
    parser.add_argument("--systems", type=int, nargs="+", default=None, help="one per noise")
    parser.add_argument("--duration", type=float, default=None, help="time units per system")
    parser.add_argument("--seeds", type=int, nargs="+", default=None, help="one batch per seed")
    parser.add_argument("--heun-dts", type=float, nargs="+", default=None, help="coarse to fine")
    parser.add_argument("--euler-dts", type=float, nargs="+", default=None, help="coarse to fine")
    parser.add_argument("--out", type=Path, default=Path("results/arena_switching_rates"))
    args = parser.parse_args(argv)
    config = Config.smoke() if args.smoke else Config()
    changes = {
        "noises": args.noises,
        "systems": args.systems,
        "seeds": args.seeds,
        "heun_dts": args.heun_dts,
        "euler_dts": args.euler_dts,
    }
    changes = {k: tuple(v) for k, v in changes.items() if v is not None}
    if args.duration is not None:
        changes["duration"] = args.duration
    config = dataclasses.replace(config, **changes)
    result = run_all(config, args.out)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "arena_switching_rates.json").write_text(json.dumps(result, indent=1))
    plot(result, args.out)
    print(table(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
