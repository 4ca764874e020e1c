"""Benchmark of many walkers in one arena: steps/s against n, culled vs brute force, one run.

Scene: n square10 walkers (paper parameters M = 1, D = 0.2) in one disk arena whose radius grows
as ``R(n) = 60 sqrt(n / 10)`` l0, so the density stays that of Fig 6 with ten walkers (about 9%
of the disk covered by the walkers' 10 x 10 l0 bodies): a dilute arena at every n. The ring
keeps the SI's pinned spacing (:func:`si_pinned_count`). For each n the walkers start apart
with random cilia, run 500 steps, and then one state is advanced both with the broad phase and
culling (``cull=True``) and with no culling at all (``cull=False``: every walker pair's N x N
unit pairs and every unit against every pinned particle): medians of repeats of arena-steps per
second, walker-steps per second and their ratio.

Reference check in the same run: the dilute scene rarely has a walker-walker contact, so the two
kernels are also compared in a crowded arena (the smallest radius the n walkers fit in, started
aligned so the walkers pile up against the wall and each other): the largest difference of
the states after 100 steps (they must agree bit for bit) and the number of contact samples.
Beside it, arenas batched (B = 4, the vector form) at n = 10 to show where the cores go: arenas
are the parallel axis, the walkers of one arena are looped on one core.

The envs, old engine against new (``--envs``): ``swarm_v0`` at n = 8 and ``CiliaSwarm-v0`` at
n = 10 (uniform random actions, default arena), each with the engine of before version 0.2
(Euler–Maruyama at 1 ms) and of now (symplectic Euler at 5 ms), timed in interleaved rounds
(:func:`bench_envs.interleaved`): env-steps and agent-steps per second and the ratio, medians
over rounds. ``--against COMMIT`` adds the envs of an earlier commit at that commit's own
defaults (a worktree of it, timed in a worker process in the same rounds,
:mod:`checkout_runner`) and takes it as the baseline: the side-by-side comparison with the
code an issue was filed against.

Usage::

    python experiments/bench_swarm.py [--quick] [--envs [--against COMMIT]] [--out results]

Writes ``bench_swarm.json`` and ``.csv`` into ``--out`` with the machine, versions and commit;
``docs/benchmarks.md`` (section "Swarm") quotes a run of it.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_active_solid import median_rate, metadata
from bench_envs import interleaved
from checkout_runner import CheckoutRunner, checkout, step_runner

from cilia_envs.physics.active_solid import ActiveSolid, ActiveSolidParams
from cilia_envs.physics.boundaries import DiskArena, si_pinned_count

WALKERS = (1, 2, 5, 10, 20, 30, 40, 50)
#: The swarm envs' engine before version 0.2 and now.
ENV_ENGINES = {
    "before (euler, 1 ms)": {"scheme": "euler", "physics_dt": 0.001},
    "now (symplectic, 5 ms)": {"scheme": "symplectic", "physics_dt": 0.005},
}
PARAMS = ActiveSolidParams(inertia=1.0, noise=0.2)


def arena_radius(n: int) -> float:
    """Radius (l0) keeping the Fig 6 density of ten walkers in 60 l0."""
    return 60.0 * math.sqrt(n / 10.0)


def _solid(n: int, cull: bool, n_systems: int = 1, radius: float | None = None) -> ActiveSolid:
    radius = arena_radius(n) if radius is None else radius
    arena = DiskArena(radius, n_pinned=si_pinned_count(radius))
    return ActiveSolid("square10", PARAMS, arena, n_systems=n_systems, walkers=n, cull=cull)


def crowded_radius(n: int) -> float:
    """Smallest radius (in steps of 1 l0) where ``n`` walkers can be placed apart."""
    radius = 10.0
    while True:
        try:
            _solid(n, True, radius=radius).initial_state(0)
            return radius
        except ValueError:
            radius += 1.0


def crowded_check(n: int, check: int = 100) -> dict:
    """Culled vs brute force over ``check`` steps of a crowded arena (see the module doc)."""
    radius = crowded_radius(n)
    culled, brute = _solid(n, True, radius=radius), _solid(n, False, radius=radius)
    start = culled.initial_state(0, init="aligned")
    culled.advance(start, 300)
    finals = []
    for solid in (culled, brute):
        state = start.copy()
        rec = solid.advance(state, check, record_every=1)
        finals.append((state.y, rec.contact))
    return {
        "crowded_radius": radius,
        "check_steps": check,
        "max_abs_diff": float(np.max(np.abs(finals[0][0] - finals[1][0]))),
        "contact_samples": int(np.count_nonzero(finals[0][1])),
    }


def _steps_for(solid: ActiveSolid, state, target_s: float) -> int:
    """Steps that take about ``target_s`` seconds (from a timed probe of 10 steps)."""
    probe = state.copy()
    t0 = time.perf_counter()
    solid.advance(probe, 10)
    per_step = (time.perf_counter() - t0) / 10
    return max(10, round(target_s / per_step))


def measure(n: int, repeats: int, target_s: float) -> dict:
    """Rates of the culled and brute-force kernels for ``n`` walkers in one arena."""
    culled, brute = _solid(n, True), _solid(n, False)
    start = culled.initial_state(0)
    culled.advance(start, 500)  # leave the start at rest: walkers translate or spin
    row: dict = {"n": n, "arena_radius": arena_radius(n)}
    for label, solid in (("culled", culled), ("brute", brute)):
        solid.advance(start.copy(), 1)  # compile or load outside the timing
        steps = _steps_for(solid, start, target_s)
        rate = median_rate(lambda s=solid, k=steps: s.advance(start.copy(), k), steps, repeats)
        row[f"{label}_steps"] = steps
        row[f"{label}_arena_steps_per_s"] = rate
        row[f"{label}_walker_steps_per_s"] = rate * n
    row.update(crowded_check(n))
    row["speedup"] = row["culled_arena_steps_per_s"] / row["brute_arena_steps_per_s"]
    return row


def batched(n: int, n_systems: int, repeats: int, target_s: float) -> float:
    """Walker-steps per second of ``n_systems`` arenas of ``n`` walkers in one call (culled)."""
    solid = _solid(n, True, n_systems)
    state = solid.initial_state(0)
    solid.advance(state, 500)
    steps = _steps_for(solid, state, target_s)
    return median_rate(lambda: solid.advance(state, steps), steps * n * n_systems, repeats)


def env_rates(repeats: int, calls: int, against: Path | None = None) -> list[dict]:
    """Env- and agent-steps/s of both swarm envs with each of :data:`ENV_ENGINES`, interleaved.

    With ``against`` (a checkout of an earlier commit, :func:`checkout_runner.checkout`), that
    code's env at its own defaults is timed in the same rounds, in a worker process, and is
    the baseline of the ratios; else the first of :data:`ENV_ENGINES` is.
    """
    rows = []
    for env_id, n in (("swarm_v0", 8), ("CiliaSwarm-v0", 10)):
        runners: dict = {}
        workers = []
        if against is not None:
            plate_modules = ("cilia_envs/swarm_plate.py", "cilia_envs/envs/plate.py")
            if env_id != "swarm_v0" and not any((against / m).exists() for m in plate_modules):
                continue  # the earlier commit has no such env (it had it under either name)
            worker = CheckoutRunner(against, env_id, {"n_walkers": n})
            workers.append(worker)
            runners[f"checkout {against.name} (its defaults)"] = worker
        for label, engine in ENV_ENGINES.items():
            runners[label] = step_runner(env_id, {"n_walkers": n, **engine})
        try:
            seconds = interleaved(runners, dict.fromkeys(runners, calls), repeats)
        finally:
            for worker in workers:
                worker.close()
        before = np.array(seconds[next(iter(runners))])
        for label in runners:
            rate = float(np.median(1.0 / np.array(seconds[label])))
            rows.append(
                {
                    "env": env_id,
                    "n_walkers": n,
                    "engine": label,
                    "env_steps_per_s": rate,
                    "agent_steps_per_s": rate * (n if env_id == "swarm_v0" else 1),
                    "ratio_to_before": float(np.median(before / np.array(seconds[label]))),
                }
            )
    return rows


def run(quick: bool = False) -> dict:
    """Every measurement; returns ``{"rows": [...], "scaling": {...}}``."""
    repeats = 3 if quick else 5
    target = 0.1 if quick else 0.4
    walkers = (1, 5, 20) if quick else WALKERS
    rows = [measure(n, repeats, target) for n in walkers]
    first, last = rows[0], rows[-1]
    # linear cost means constant walker-steps/s; the exponent of arena-step cost ~ n^p
    exponent = {
        label: math.log(first[f"{label}_arena_steps_per_s"] / last[f"{label}_arena_steps_per_s"])
        / math.log(last["n"] / first["n"])
        for label in ("culled", "brute")
    }
    scaling = {
        "cost_exponent_culled": exponent["culled"],
        "cost_exponent_brute": exponent["brute"],
        "walker_steps_per_s_B1_n10": next(
            (r["culled_walker_steps_per_s"] for r in rows if r["n"] == 10), None
        ),
        "walker_steps_per_s_B4_n10": batched(10, 4, repeats, target),
    }
    return {"rows": rows, "scaling": scaling}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="three sizes, shorter repeats")
    parser.add_argument("--envs", action="store_true", help="only the envs, old engine vs new")
    parser.add_argument(
        "--against",
        default=None,
        metavar="COMMIT",
        help="with --envs: also time the envs of this commit (its defaults), as the baseline",
    )
    parser.add_argument("--out", type=Path, default=Path("results"))
    args = parser.parse_args(argv)
    meta = metadata()
    args.out.mkdir(parents=True, exist_ok=True)
    if args.envs:
        with contextlib.ExitStack() as stack:
            against = stack.enter_context(checkout(args.against)) if args.against else None
            if against is not None:
                meta["against"] = args.against
            rows = env_rates(3 if args.quick else 5, 20 if args.quick else 200, against)
        (args.out / "bench_swarm_envs.json").write_text(
            json.dumps({"meta": meta, "rows": rows}, indent=2)
        )
        print(" | ".join(f"{k}={v}" for k, v in meta.items()))
        print("| env | n | engine | env-steps/s | agent-steps/s | ratio to before |")
        print("|---|---|---|---|---|---|")
        for r in rows:
            print(
                f"| {r['env']} | {r['n_walkers']} | {r['engine']} | {r['env_steps_per_s']:.4g} "
                f"| {r['agent_steps_per_s']:.4g} | {r['ratio_to_before']:.2f}x |"
            )
        return 0
    results = run(quick=args.quick)
    (args.out / "bench_swarm.json").write_text(json.dumps({"meta": meta, **results}, indent=2))
    keys = list(results["rows"][0])
    with open(args.out / "bench_swarm.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=keys)
        writer.writeheader()
        writer.writerows(results["rows"])
    print(" | ".join(f"{k}={v}" for k, v in meta.items()))
    print(
        "| n | R (l0) | culled arena-steps/s | culled walker-steps/s | brute arena-steps/s "
        "| speed-up | max diff | contact samples |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for r in results["rows"]:
        cells = (
            r["n"],
            f"{r['arena_radius']:.1f}",
            f"{r['culled_arena_steps_per_s']:.4g}",
            f"{r['culled_walker_steps_per_s']:.4g}",
            f"{r['brute_arena_steps_per_s']:.4g}",
            f"{r['speedup']:.3g}",
            f"{r['max_abs_diff']:.1g}",
            r["contact_samples"],
        )
        print("| " + " | ".join(map(str, cells)) + " |")
    for key, value in results["scaling"].items():
        print(f"{key}: {value:.4g}" if value is not None else f"{key}: -")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
