"""Env steps per second: gym.make, the native vector env, the raw engine and CartPole-v1.

All in one run, on one machine state: for each registered id,

* ``gym.make(id)`` (TimeLimit, OrderEnforcing, PassiveEnvChecker included), one step = one
  control interval of ``control_dt / physics_dt`` engine steps;
* the raw engine doing the same physics per step (``ActiveSolid.advance`` with the same
  controls, records and batch size; for the single cilium its ``advance`` with the env's
  steps and wall-check records), which the env's overhead is measured against;
* the compiled kernel alone: the same physics through
  :meth:`~cilia_envs.physics.active_solid.ActiveSolid.bound_kernel` (no per-call checks), the
  floor any env built on the engine pays per step (the walker envs call it this way);
* the native vector env at B = 1, 16, 256 (env-steps/s = B x calls/s) beside the raw engine
  at the same B;
* ``gym.make("CartPole-v1")`` as the yardstick of a cheap Python env step.

Each figure is the median of ``--repeats`` timed runs after a warm-up (``time.perf_counter``).
Writes ``bench_envs.json`` and ``bench_envs.csv`` (machine, versions, commit) to ``--out``.

    PYTHONPATH=. python experiments/bench_envs.py --out /tmp/bench
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import subprocess
import time
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np

import cilia_envs
from cilia_envs.physics.active_solid import ActiveSolid
from cilia_envs.physics.cilium import advance, initial_state


def _median_rate(fn, n_calls: int, repeats: int, per_call: int = 1) -> float:
    fn(max(n_calls // 10, 1))  # warm-up (compilation, caches)
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn(n_calls)
        rates.append(per_call * n_calls / (time.perf_counter() - start))
    return float(np.median(rates))


def bench_cartpole(n: int, repeats: int) -> float:
    env = gym.make("CartPole-v1")
    env.reset(seed=0)

    def run(k):
        for _ in range(k):
            _, _, term, trunc, _ = env.step(1)
            if term or trunc:
                env.reset()

    return _median_rate(run, n, repeats)


def bench_single(env_id: str, n: int, repeats: int) -> float:
    env = gym.make(env_id)
    env.reset(seed=0)
    action = np.array([0.0], np.float32)

    def run(k):
        for _ in range(k):
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                env.reset()

    return _median_rate(run, n, repeats)


def bench_vector(env_id: str, num_envs: int, n: int, repeats: int) -> float:
    vec = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    vec.reset(seed=0)
    actions = np.zeros((num_envs, 1), np.float32)

    def run(k):
        for _ in range(k):
            vec.step(actions)

    return _median_rate(run, n, repeats, per_call=num_envs)


def bench_engine(env_id: str, num_envs: int, n: int, repeats: int) -> float:
    """The same physics as one env step: advance with the env's controls at Gamma = 3."""
    vec = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    core = vec.unwrapped.core
    solid = ActiveSolid(core.design, core.solid.params, core.boundary, n_systems=num_envs)
    state = solid.initial_state(0)
    drive, noise = core.maps[0].controls(np.full(num_envs, 3.0))
    sub = core.config.n_substeps

    def run(k):
        for _ in range(k):
            solid.advance(state, sub, drive=drive, noise=noise, record_every=sub,
                          on_divergence="flag")  # fmt: skip

    return _median_rate(run, n, repeats, per_call=num_envs)


def bench_kernel(env_id: str, num_envs: int, n: int, repeats: int) -> float:
    """The same physics as :func:`bench_engine` through the bound kernel (no checks per call)."""
    vec = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    core = vec.unwrapped.core
    solid = ActiveSolid(core.design, core.solid.params, core.boundary, n_systems=num_envs)
    state = solid.initial_state(0)
    drive, noise = core.maps[0].controls(np.full(num_envs, 3.0))
    columns = 3 if solid.dim == 1 else 7
    call = solid.bound_kernel(state, core.config.n_substeps, drive=drive[:, None].copy(),
                              noise=noise, force=np.zeros((num_envs, solid.dim)),
                              torque=np.zeros(num_envs),
                              records=np.zeros((num_envs, 1, columns)))  # fmt: skip

    def run(k):
        for _ in range(k):
            call()

    return _median_rate(run, n, repeats, per_call=num_envs)


def bench_cilium_engine(env_id: str, num_envs: int, n: int, repeats: int) -> float:
    """The same physics as one single-cilium env step: ``advance`` at Gamma = 3."""
    vec = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    cfg = vec.unwrapped.config
    state = initial_state(cfg.params, num_envs)
    status = np.zeros(num_envs, dtype=np.int64)

    def run(k):
        for _ in range(k):
            advance(cfg.params, state, 3.0, cfg.n_substeps, cfg.physics_dt,
                    stride=cfg.wall_stride, status=status)  # fmt: skip

    return _median_rate(run, n, repeats, per_call=num_envs)


#: The raw-engine benchmark of each id (the walkers share the active-solid engine).
ENGINES = {"CiliaSingleCilium-v0": bench_cilium_engine}


def _commit() -> str:
    try:
        return subprocess.check_output(["git", "rev-parse", "--short", "HEAD"], text=True).strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def run(n: int, repeats: int, sizes: tuple[int, ...]) -> dict:
    """All measurements; rates in env-steps (or system-steps of one control interval) per s."""
    rows = []
    cartpole = bench_cartpole(20 * n, repeats)
    rows.append({"what": "CartPole-v1 gym.make", "env": "CartPole-v1", "B": 1, "rate": cartpole})
    for env_id in cilia_envs.ENV_IDS:
        engine = ENGINES.get(env_id, bench_engine)
        single = bench_single(env_id, n, repeats)
        engine1 = engine(env_id, 1, n, repeats)
        rows.append({"what": "gym.make", "env": env_id, "B": 1, "rate": single})
        rows.append({"what": "raw engine", "env": env_id, "B": 1, "rate": engine1})
        if env_id not in ENGINES:  # the walkers: also the bare compiled kernel
            rows.append({"what": "kernel", "env": env_id, "B": 1,
                         "rate": bench_kernel(env_id, 1, n, repeats)})  # fmt: skip
        for b in sizes:
            calls = max(n // b, 20)
            rows.append({"what": "vector env", "env": env_id, "B": b,
                         "rate": bench_vector(env_id, b, calls, repeats)})  # fmt: skip
            rows.append({"what": "raw engine", "env": env_id, "B": b,
                         "rate": engine(env_id, b, calls, repeats)})  # fmt: skip
    return {
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                    "load_average": os.getloadavg(), "python": platform.python_version(),
                    "numpy": np.__version__, "numba": numba.__version__,
                    "gymnasium": gym.__version__, "threads": numba.get_num_threads()},
        "commit": _commit(),
        "repeats": repeats,
        "rows": rows,
    }  # fmt: skip


def summary(res: dict) -> list[str]:
    """Human-readable lines: rates, env overhead per step and vector/engine ratios."""
    rate = {(r["what"], r["env"], r["B"]): r["rate"] for r in res["rows"]}
    cartpole_us = 1e6 / rate[("CartPole-v1 gym.make", "CartPole-v1", 1)]
    lines = [f"CartPole-v1 (gym.make): {1e6 / cartpole_us:10.0f} steps/s ({cartpole_us:.1f} us)"]
    for env_id in cilia_envs.ENV_IDS:
        env_us = 1e6 / rate[("gym.make", env_id, 1)]
        eng_us = 1e6 / rate[("raw engine", env_id, 1)]
        lines.append(f"{env_id} gym.make: {1e6 / env_us:8.0f} steps/s ({env_us:.1f} us); engine "
                     f"{eng_us:.1f} us; overhead {env_us - eng_us:.1f} us = "
                     f"{(env_us - eng_us) / cartpole_us:.2f} CartPole steps")  # fmt: skip
        if ("kernel", env_id, 1) in rate:
            k_us = 1e6 / rate[("kernel", env_id, 1)]
            lines.append(f"  bare compiled kernel {k_us:.1f} us; overhead over it "
                         f"{env_us - k_us:.1f} us = {(env_us - k_us) / cartpole_us:.2f} CartPole "
                         "steps")  # fmt: skip
        for b in sorted({r["B"] for r in res["rows"] if r["what"] == "vector env"}):
            v, e = rate[("vector env", env_id, b)], rate[("raw engine", env_id, b)]
            lines.append(f"  B={b:4d}: vector {v:10.0f} env-steps/s, engine {e:10.0f}, "
                         f"vector/engine {v / e:.2f}")  # fmt: skip
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("bench_out"))
    parser.add_argument("--steps", type=int, default=2000, help="env steps per timed run")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--smoke", action="store_true", help="tiny run for tests")
    args = parser.parse_args()
    steps, repeats = (50, 1) if args.smoke else (args.steps, args.repeats)
    res = run(steps, repeats, (1, 4) if args.smoke else (1, 16, 256))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_envs.json").write_text(json.dumps(res, indent=1))
    with (args.out / "bench_envs.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=["what", "env", "B", "rate"])
        writer.writeheader()
        writer.writerows(res["rows"])
    print("\n".join(summary(res)))
    print(f"load average {res['machine']['load_average']}, commit {res['commit']}")


if __name__ == "__main__":
    main()
