r"""Cold and cached first steps of the envs, this checkout against an earlier commit, side by side.

``bench_envs.py`` reports the first step from a fresh interpreter (import, ``gym.make``, reset,
one step) with an empty numba cache and with a filled one, for this checkout. Compilation time
on a shared machine moves with its load, so a change to what the envs compile is judged here
against the commit before it in the same run: each of ``--rounds`` rounds measures, for each
env, this checkout then the ``--against`` commit (a detached worktree,
:func:`checkout_runner.checkout`), each in its own subprocess and empty cache
(:func:`bench_envs.first_call_seconds`). Prints the medians over rounds and their ratio, and
writes ``bench_cold_start.json`` to ``--out``. With ``--steps N`` it also times N steady-state
steps per round of each env and checkout, each in a warmed-up worker process
(:class:`checkout_runner.CheckoutRunner`, random actions), interleaved: what a change to the
compiled code costs or saves per step.

    PYTHONPATH=. python experiments/bench_cold_start.py --against dee3ea2 --rounds 3 --steps 3000
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from experiments.bench_envs import first_call_seconds
from experiments.checkout_runner import REPO, CheckoutRunner, checkout

Measure = Callable[[str, Path], dict[str, float]]


def compare(
    env_ids: Sequence[str],
    roots: dict[str, Path],
    rounds: int,
    measure: Measure = first_call_seconds,
) -> dict[str, dict[str, dict[str, list[float]]]]:
    """``times[env][label][kind]``: the ``rounds`` cold and cached seconds of each checkout.

    Args:
        env_ids: Gymnasium ids to start.
        roots: checkout label -> its folder (the package is imported from there).
        rounds: interleaved rounds (>= 1): env by env, checkout by checkout.
        measure: ``measure(env_id, root) -> {"cold": s, "cached": s}``.
    """
    if rounds < 1:
        raise ValueError(f"rounds must be >= 1, got {rounds}")
    times = {e: {label: {"cold": [], "cached": []} for label in roots} for e in env_ids}
    for _ in range(rounds):
        for env_id in env_ids:
            for label, root in roots.items():
                for kind, seconds in measure(env_id, root).items():
                    times[env_id][label][kind].append(seconds)
    return times


def steady_state(
    env_ids: Sequence[str], roots: dict[str, Path], rounds: int, steps: int
) -> dict[str, dict[str, list[float]]]:
    """``seconds[env][label]``: seconds per step over ``steps`` steps, in each of ``rounds``."""
    seconds: dict[str, dict[str, list[float]]] = {
        e: {label: [] for label in roots} for e in env_ids
    }
    for env_id in env_ids:
        runners = {label: CheckoutRunner(root, env_id, {}) for label, root in roots.items()}
        try:
            for runner in runners.values():
                runner(min(steps, 200))  # warm-up (the cache is filled by then)
            for _ in range(rounds):
                for label, runner in runners.items():
                    start = time.perf_counter()
                    runner(steps)
                    seconds[env_id][label].append((time.perf_counter() - start) / steps)
        finally:
            for runner in runners.values():
                runner.close()
    return seconds


def summary(times: dict[str, dict[str, dict[str, list[float]]]], base: str) -> list[str]:
    """Median seconds per env and checkout, and each checkout's ratio to ``base``."""
    lines = []
    for env_id, by_label in times.items():
        for kind in ("cold", "cached"):
            ref = statistics.median(by_label[base][kind])
            cells = []
            for label, kinds in by_label.items():
                value = statistics.median(kinds[kind])
                cells.append(f"{label} {value:.2f} s ({ref / value:.2f}x)")
            lines.append(f"{env_id} {kind}: " + ", ".join(cells))
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", required=True, help="commit to compare with")
    parser.add_argument("--envs", nargs="+", default=["CiliaWalker1D-v0", "CiliaWalker2D-v0"])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=0, help="steady-state steps per round")
    parser.add_argument("--out", type=Path, default=Path("bench_out"))
    args = parser.parse_args(argv)
    with checkout(args.against) as old:
        roots = {"now": REPO, args.against: old}
        times = compare(args.envs, roots, args.rounds)
        steady = steady_state(args.envs, roots, args.rounds, args.steps) if args.steps else {}
    args.out.mkdir(parents=True, exist_ok=True)
    result = {
        "against": args.against,
        "load_average": os.getloadavg(),
        "seconds": times,
        "seconds_per_step": steady,
    }
    (args.out / "bench_cold_start.json").write_text(json.dumps(result, indent=1))
    print("\n".join(summary(times, base=args.against)))
    for env_id, by_label in steady.items():
        ref = statistics.median(by_label[args.against])
        cells = [
            f"{label} {statistics.median(v) * 1e6:.1f} us ({ref / statistics.median(v):.2f}x)"
            for label, v in by_label.items()
        ]
        print(f"{env_id} steady step: " + ", ".join(cells))
    print(f"load average {result['load_average']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
