"""What a Gamma protocol can select on CiliaWalker2D-v0: the table behind ``docs/envs/control.md``.

Every run uses the env itself (its default walker, map, step and mode classifier,
``task="none"``), ``B`` walkers side by side, Gamma set per control interval (0.1 s). Measured:

1. **Persistence** at constant Gamma: the fractions of time translating, rotating and in
   neither mode, and the switching rates translation -> rotation and back (per 100 s and
   walker; a switch is a change between the two, whatever lies between).
2. **Re-draws**: from a walker settled at the hold Gamma, Gamma = 0 for ``stop`` seconds (no
   drive: the body coasts), ``gamma_max`` for ``shake`` seconds (the noise disorders the
   cilia), then the hold Gamma. The outcome is the mode 8 s after the shake; P(rotation) is
   split by the mode before the re-draw; the settle time is the time from the end of the shake
   until the mode last changed within those 8 s. Repeated ``cycles`` times per walker.
3. **Where it starts**: the same re-draw outcome split by the walker's distance from the
   centre at the start of the re-draw, and by whether it touched the wall in the interval
   before (timing Gamma with wall contacts).
4. **Handedness**: the share of clockwise among the rotations a re-draw makes (Gamma does not
   break mirror symmetry, so it must be 1/2 within its error).

Usage::

    PYTHONPATH=. python experiments/control_physics.py --out docs/figures
    PYTHONPATH=. python experiments/control_physics.py --smoke --out /tmp/control
"""

from __future__ import annotations

import argparse
import itertools
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.motions import motion_of
from cilia_envs.envs.walker2d import CiliaWalker2DVectorEnv

#: Seconds after a shake at which the re-draw's outcome is read.
OUTCOME_AFTER_S = 8.0
#: Seconds a walker settles at the hold Gamma before the first re-draw.
WARMUP_S = 30.0
#: Walker centre beyond this fraction of the wall ring's radius counts as "near the wall".
NEAR_WALL = 0.6


@dataclass(frozen=True)
class ControlConfig:
    """What to run.

    Attributes:
        walkers: walkers side by side (one vector env).
        persistence_s: duration per Gamma of the persistence runs (s).
        gammas: Gammas of the persistence runs.
        stops: stop durations of the re-draw grid (s).
        shakes: shake durations (s).
        holds: hold Gammas.
        cycles: re-draws per walker and grid point.
        seed: seed of the vector env.
    """

    walkers: int = 128
    persistence_s: float = 200.0
    gammas: tuple[float, ...] = (1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0)
    stops: tuple[float, ...] = (0.0, 3.0)
    shakes: tuple[float, ...] = (1.0, 3.0, 6.0)
    holds: tuple[float, ...] = (1.5, 3.0)
    cycles: int = 8
    seed: int = 0

    def __post_init__(self) -> None:
        if self.walkers < 1 or self.cycles < 1:
            raise ValueError("walkers and cycles must be >= 1")
        if self.persistence_s <= 0:
            raise ValueError(f"persistence_s must be > 0, got {self.persistence_s}")


SMOKE = ControlConfig(
    walkers=8,
    persistence_s=5.0,
    gammas=(1.5, 6.0),
    stops=(3.0,),
    shakes=(1.0,),
    holds=(1.5,),
    cycles=2,
)


def mode_class(modes: NDArray[Any]) -> NDArray[np.int64]:
    """0 translation, 1 rotation (either sense), 2 neither (static or disordered)."""
    motion = motion_of(modes)
    return np.where(motion < 0, 2, motion)


class Plate:
    """The vector env driven by a Gamma per walker; remembers the last observation and info."""

    def __init__(self, walkers: int, seed: int) -> None:
        self.env = CiliaWalker2DVectorEnv(num_envs=walkers, task="none")
        self.gamma_max = float(self.env.gamma_max)
        self.control_dt = float(self.env.control_dt)
        self.walkers = walkers
        self.obs, self.info = self.env.reset(seed=seed)

    def steps(self, seconds: float) -> int:
        """Control intervals in ``seconds``."""
        return round(seconds / self.control_dt)

    def run(self, gamma: float, seconds: float) -> NDArray[np.int64]:
        """Hold ``gamma`` for ``seconds``; return the ``(steps, B)`` modes."""
        action = np.full((self.walkers, 1), 2.0 * gamma / self.gamma_max - 1.0, np.float32)
        modes = np.empty((self.steps(seconds), self.walkers), dtype=np.int64)
        for k in range(modes.shape[0]):
            self.obs, _, _, _, self.info = self.env.step(action)
            modes[k] = self.info["mode"]
        return modes

    def radius(self) -> NDArray[np.float64]:
        """Distance of each walker's centre from the arena's centre, in wall-ring radii."""
        return np.hypot(self.obs[:, 0], self.obs[:, 1]).astype(np.float64)


def switch_rates(classes: NDArray[np.int64], control_dt: float) -> tuple[float, float]:
    """Translation -> rotation and rotation -> translation switches per 100 s and walker."""
    to_rotation = to_translation = 0
    for column in classes.T:
        moving = column[column < 2]
        to_rotation += int(np.sum((moving[:-1] == 0) & (moving[1:] == 1)))
        to_translation += int(np.sum((moving[:-1] == 1) & (moving[1:] == 0)))
    per_100s = classes.size * control_dt / 100.0
    return to_rotation / per_100s, to_translation / per_100s


def persistence(cfg: ControlConfig) -> list[dict[str, float]]:
    """Section 1 of the module docstring, one row per Gamma."""
    rows = []
    for gamma in cfg.gammas:
        plate = Plate(cfg.walkers, cfg.seed)
        plate.run(gamma, min(WARMUP_S, cfg.persistence_s))
        classes = mode_class(plate.run(gamma, cfg.persistence_s))
        t_to_r, r_to_t = switch_rates(classes, plate.control_dt)
        rows.append(
            {
                "gamma": gamma,
                "translation": float(np.mean(classes == 0)),
                "rotation": float(np.mean(classes == 1)),
                "neither": float(np.mean(classes == 2)),
                "translation_to_rotation_per_100s": t_to_r,
                "rotation_to_translation_per_100s": r_to_t,
            }
        )
    return rows


def _share(hit: NDArray[np.bool_], where: NDArray[np.bool_]) -> tuple[float, int]:
    n = int(np.sum(where))
    return (float(np.mean(hit[where])) if n else float("nan")), n


def redraws(cfg: ControlConfig) -> list[dict[str, Any]]:
    """Sections 2–4 of the module docstring, one row per (stop, shake, hold)."""
    rows = []
    for stop, shake, hold in itertools.product(cfg.stops, cfg.shakes, cfg.holds):
        plate = Plate(cfg.walkers, cfg.seed + 1)
        plate.run(hold, WARMUP_S)
        before, after, radius, wall, settle, sense = [], [], [], [], [], []
        for _ in range(cfg.cycles):
            before.append(mode_class(plate.info["mode"]))
            radius.append(plate.radius())
            wall.append(np.asarray(plate.info["wall_contact"], dtype=bool))
            if stop > 0:
                plate.run(0.0, stop)
            plate.run(plate.gamma_max, shake)
            modes = plate.run(hold, OUTCOME_AFTER_S)
            classes = mode_class(modes)
            after.append(classes[-1])
            sense.append(modes[-1])
            changed = np.diff(classes, axis=0) != 0
            last = np.where(changed.any(axis=0), changed.shape[0] - np.argmax(changed[::-1], 0), 0)
            settle.append(last * plate.control_dt)
        pre, post, r, w, s, m = map(np.concatenate, (before, after, radius, wall, settle, sense))
        rotation = post == 1
        rows.append(
            {
                "stop_s": stop,
                "shake_s": shake,
                "hold_gamma": hold,
                "n": int(post.size),
                "p_rotation": float(np.mean(rotation)),
                "p_translation": float(np.mean(post == 0)),
                "p_rotation_from_translation": _share(rotation, pre == 0)[0],
                "p_translation_from_rotation": _share(post == 0, pre == 1)[0],
                "p_rotation_centre": _share(rotation, r < NEAR_WALL)[0],
                "p_rotation_near_wall": _share(rotation, r >= NEAR_WALL)[0],
                "p_rotation_at_wall_contact": _share(rotation, w)[0],
                "n_at_wall_contact": int(np.sum(w)),
                "cw_share_of_rotations": _share(m == Mode.ROTATION_CW, rotation)[0],
                "settle_median_s": float(np.median(s)),
                "settle_p90_s": float(np.percentile(s, 90)),
            }
        )
        print(_redraw_line(rows[-1]), flush=True)
    return rows


def _redraw_line(row: dict[str, Any]) -> str:
    return (
        f"stop {row['stop_s']:g} s, shake {row['shake_s']:g} s, hold {row['hold_gamma']:g}: "
        f"P(rot) {row['p_rotation']:.2f} (from T {row['p_rotation_from_translation']:.2f}), "
        f"P(T from rot) {row['p_translation_from_rotation']:.2f}, "
        f"settle {row['settle_median_s']:.1f} s"
    )


def markdown(results: dict[str, Any]) -> str:
    """The two tables of ``docs/envs/control.md``."""
    lines = [
        "| Gamma | translation | rotation | neither | T -> R /100 s | R -> T /100 s |",
        "|---|---|---|---|---|---|",
    ]
    for row in results["persistence"]:
        lines.append(
            f"| {row['gamma']:g} | {row['translation']:.2f} | {row['rotation']:.2f} | "
            f"{row['neither']:.2f} | {row['translation_to_rotation_per_100s']:.2f} | "
            f"{row['rotation_to_translation_per_100s']:.2f} |"
        )
    lines += [
        "",
        "| stop (s) | shake (s) | hold Gamma | P(rot) | P(rot), was T | "
        "P(T), was rot | P(rot), centre | P(rot), near wall | P(rot), at wall contact | "
        "cw share | settle median / p90 (s) |",
        "|---" * 11 + "|",
    ]
    for r in results["redraws"]:
        lines.append(
            f"| {r['stop_s']:g} | {r['shake_s']:g} | {r['hold_gamma']:g} | "
            f"{r['p_rotation']:.2f} | {r['p_rotation_from_translation']:.2f} | "
            f"{r['p_translation_from_rotation']:.2f} | {r['p_rotation_centre']:.2f} | "
            f"{r['p_rotation_near_wall']:.2f} | {r['p_rotation_at_wall_contact']:.2f} "
            f"(n={r['n_at_wall_contact']}) | {r['cw_share_of_rotations']:.2f} | "
            f"{r['settle_median_s']:.1f} / {r['settle_p90_s']:.1f} |"
        )
    return "\n".join(lines)


def plot(results: dict[str, Any], out_dir: Path) -> Path:
    """``control_physics.png``: persistence against Gamma, re-draw outcomes by duration."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.6), constrained_layout=True)
    rows = results["persistence"]
    g = [r["gamma"] for r in rows]
    for key, style in (("translation", "o-"), ("rotation", "s-"), ("neither", "^-")):
        ax1.plot(g, [r[key] for r in rows], style, label=key)
    ax1.set_xlabel(r"$\Gamma$")
    ax1.set_ylabel("fraction of time")
    twin = ax1.twinx()
    twin.plot(g, [r["translation_to_rotation_per_100s"] for r in rows], "k--", lw=1, label="T -> R")
    twin.plot(g, [r["rotation_to_translation_per_100s"] for r in rows], "k:", lw=1, label="R -> T")
    twin.set_ylabel("switches per 100 s (black)")
    twin.legend(loc="upper center", fontsize=8)
    ax1.legend(loc="center left", fontsize=8)
    ax1.set_title("constant Gamma: modes persist, switches are rare")
    for stop in sorted({r["stop_s"] for r in results["redraws"]}):
        for hold in sorted({r["hold_gamma"] for r in results["redraws"]}):
            sel = [r for r in results["redraws"] if r["stop_s"] == stop and r["hold_gamma"] == hold]
            ax2.plot(
                [r["shake_s"] for r in sel],
                [r["p_rotation_from_translation"] for r in sel],
                "o-",
                label=f"T -> R, stop {stop:g} s, hold {hold:g}",
            )
            ax2.plot(
                [r["shake_s"] for r in sel],
                [r["p_translation_from_rotation"] for r in sel],
                "s--",
                label=f"R -> T, stop {stop:g} s, hold {hold:g}",
            )
    ax2.set_xlabel(r"shake at $\Gamma_{max}$ (s)")
    ax2.set_ylabel("probability per re-draw")
    ax2.set_ylim(0, 1)
    ax2.legend(fontsize=7)
    ax2.set_title("one re-draw: stop, shake, hold")
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "control_physics.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def run(cfg: ControlConfig) -> dict[str, Any]:
    """Every section; a JSON-ready dict."""
    start = time.perf_counter()
    out = {"config": asdict(cfg), "persistence": persistence(cfg), "redraws": redraws(cfg)}
    out["wall_seconds"] = time.perf_counter() - start
    return out


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Parse the arguments, run, print the tables, write JSON and the figure."""
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--smoke", action="store_true", help="tiny sizes (seconds)")
    p.add_argument("--walkers", type=int, default=ControlConfig.walkers)
    p.add_argument("--cycles", type=int, default=ControlConfig.cycles)
    p.add_argument("--out", type=Path, default=Path("control_physics"))
    args = p.parse_args(argv)
    cfg = SMOKE if args.smoke else ControlConfig(walkers=args.walkers, cycles=args.cycles)
    results = run(cfg)
    print(markdown(results))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "control_physics.json").write_text(json.dumps(results, indent=1) + "\n")
    plot(results, args.out)
    print(f"{results['wall_seconds']:.0f} s; wrote {args.out}/control_physics.{{json,png}}")
    return results


if __name__ == "__main__":
    main()
