"""Env steps per second: gym.make, the native vector env, the raw engine and CartPole-v1.

All in one run, on one machine state: for each registered id,

* ``gym.make(id)`` (TimeLimit, OrderEnforcing, PassiveEnvChecker included), one step = one
  control interval of ``control_dt / physics_dt`` engine steps;
* the raw engine doing the same physics per step (``ActiveSolid.advance`` with the same
  controls, records and batch size; for the single cilium its ``advance`` with the env's
  steps and wall-check records), which the env's overhead is measured against;
* the compiled kernel alone: the same physics through
  :meth:`~cilia_envs.physics.active_solid.ActiveSolid.bound_kernel` (no per-call checks), the
  floor any env built on the engine pays per step (the walker envs call it this way); for the
  single cilium the chain's kernel with its arrays built once;
* the native vector env at B = 1, 16, 256 (env-steps/s = B x calls/s) beside the raw engine
  at the same B;
* ``gym.make("CartPole-v1")`` as the yardstick of a cheap Python env step;
* the first step from a fresh interpreter (import, ``gym.make``, reset, step), with an empty
  numba cache and with a filled one.

The timed runs are interleaved: each of ``--repeats`` rounds times every runner of a comparison
once, in turn (``time.perf_counter``, after one warm-up each), so the overheads and ratios are
medians over rounds of quantities measured side by side on this shared, noisy machine.
Writes ``bench_envs.json`` and ``bench_envs.csv`` (machine, versions, commit) to ``--out``.

    PYTHONPATH=. python experiments/bench_envs.py --out /tmp/bench

``--threads`` runs only the threads comparison (issue 27 §3, :func:`run_threads`): the 2D
walker's native vector env at B = 1, 16, 64, 256 with numba's threads under the package's
policy (:mod:`cilia_envs.physics.threads`) against one thread (``NUMBA_NUM_THREADS=1``), and
with ``--numba-default`` against numba's own defaults too (``CILIA_ENVS_THREADS=numba``),
each in a process of its own, timed in the same rounds over a pipe.
``--busy N`` keeps N busy loops running beside it for the duration (processes of NumPy matrix
products on its BLAS threads, or with ``--busy-kind python`` empty Python loops; each in a
session of its own like another user's job, at ``--busy-nice``; the measured process is never
reniced). Writes ``bench_threads.json``.

    PYTHONPATH=. python experiments/bench_envs.py --threads --numba-default --busy 2
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import functools
import json
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import cilia_envs
from cilia_envs.physics.active_solid import ActiveSolid
from cilia_envs.physics.cilium import advance, initial_state
from cilia_envs.physics.cilium.kernels import advance as chain_kernel
from cilia_envs.physics.cilium.kernels import chain_consts
from cilia_envs.run_info import git_commit, machine, package_versions

Runner = Callable[[int], None]


def cartpole_runner() -> Runner:
    """``run(k)``: k steps of ``gym.make("CartPole-v1")`` (resets when an episode ends)."""
    env = gym.make("CartPole-v1")
    env.reset(seed=0)

    def run(k):
        for _ in range(k):
            _, _, term, trunc, _ = env.step(1)
            if term or trunc:
                env.reset()

    return run


def single_runner(env_id: str, set_up: Callable[[Any], None] | None = None) -> Runner:
    """``run(k)``: k steps of ``gym.make(env_id)`` at Gamma = gamma_max / 2.

    ``set_up``: called with the env's core after the first reset.
    """
    env = gym.make(env_id)
    env.reset(seed=0)
    if set_up is not None:
        set_up(env.unwrapped.core)
    action = np.zeros(env.action_space.shape, np.float32)

    def run(k):
        for _ in range(k):
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                env.reset()

    return run


def vector_runner(env_id: str, num_envs: int, **env_kwargs: Any) -> Runner:
    """``run(k)``: k steps of the native vector env (B = num_envs) made with ``env_kwargs``."""
    vec = gym.make_vec(
        env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **env_kwargs
    )
    vec.reset(seed=0)
    actions = np.zeros((num_envs, *vec.single_action_space.shape), np.float32)

    def run(k):
        for _ in range(k):
            vec.step(actions)

    return run


def _engine_setup(env_id: str, num_envs: int):
    vec = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    core = vec.unwrapped.core
    solid = ActiveSolid(core.design, core.solid.params, core.boundary, n_systems=num_envs)
    drive, noise = core.maps[0].controls(np.full(num_envs, 3.0))
    return core, solid, solid.initial_state(0), drive, noise


def engine_runner(env_id: str, num_envs: int) -> Runner:
    """The same physics as one env step: ``ActiveSolid.advance`` with the env's controls."""
    core, solid, state, drive, noise = _engine_setup(env_id, num_envs)
    sub = core.config.n_substeps

    def run(k):
        for _ in range(k):
            solid.advance(
                state, sub, drive=drive, noise=noise, record_every=sub, on_divergence="flag"
            )

    return run


def kernel_runner(env_id: str, num_envs: int) -> Runner:
    """The same physics through the bound kernel (no checks per call)."""
    core, solid, state, drive, noise = _engine_setup(env_id, num_envs)
    columns = 3 if solid.dim == 1 else 7
    call = solid.bound_kernel(
        state,
        core.config.n_substeps,
        drive=drive[:, None].copy(),
        noise=noise,
        force=np.zeros((num_envs, solid.dim)),
        torque=np.zeros(num_envs),
        records=np.zeros((num_envs, 1, columns)),
    )

    def run(k):
        for _ in range(k):
            call()

    return run


def cilium_engine_runner(env_id: str, num_envs: int) -> Runner:
    """The same physics as one single-cilium env step: ``advance`` at Gamma = 3."""
    vec = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    cfg = vec.unwrapped.config
    state = initial_state(cfg.params, num_envs)
    status = np.zeros(num_envs, dtype=np.int64)

    def run(k):
        for _ in range(k):
            advance(
                cfg.params,
                state,
                3.0,
                cfg.n_substeps,
                cfg.physics_dt,
                stride=cfg.wall_stride,
                status=status,
            )

    return run


def interleaved(runners: dict[str, Runner], calls: dict[str, int], repeats: int):
    """Per-call seconds of each runner in each of ``repeats`` rounds.

    Every round times every runner once, in turn, so a change of the machine's speed (shared,
    noisy) hits all of them alike; ratios are taken within a round. One warm-up call each.
    """
    for name, fn in runners.items():
        fn(max(calls[name] // 10, 1))
    seconds: dict[str, list[float]] = {name: [] for name in runners}
    for _ in range(repeats):
        for name, fn in runners.items():
            start = time.perf_counter()
            fn(calls[name])
            seconds[name].append((time.perf_counter() - start) / calls[name])
    return seconds


_FIRST_CALL = """
import time
start = time.perf_counter()
import gymnasium as gym, numpy as np
import cilia_envs
env = gym.make({env_id!r})
env.reset(seed=0)
env.step(np.zeros(env.action_space.shape, np.float32))
print(time.perf_counter() - start)
"""


def first_call_seconds(env_id: str, root: Path | None = None) -> dict[str, float]:
    """Seconds from a fresh interpreter to the first step: empty numba cache, then filled.

    Each runs in a subprocess with its own ``NUMBA_CACHE_DIR`` (a temporary folder), so the
    package's own cache is neither used nor touched; "cached" is the second run on that folder.
    ``root``: a checkout whose package the subprocess imports (it runs there, with ``root``
    first on ``PYTHONPATH``: ``python -c`` puts its working folder first on ``sys.path``);
    the installed package by default.
    """
    import tempfile

    code = _FIRST_CALL.format(env_id=env_id)
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        if root is not None:
            env["PYTHONPATH"] = os.pathsep.join([str(root), env.get("PYTHONPATH", "")])
        times = [
            float(
                subprocess.check_output([sys.executable, "-c", code], env=env, text=True, cwd=root)
            )
            for _ in range(2)
        ]
    return {"cold": times[0], "cached": times[1]}


def cilium_kernel_runner(env_id: str, num_envs: int) -> Runner:
    """The chain's compiled kernel alone, arrays and constants built once, at Gamma = 3."""
    vec = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    cfg = vec.unwrapped.config
    p = cfg.params
    state = initial_state(p, num_envs)
    chain = chain_consts(p)
    amplitude = np.full(num_envs, float(p.amplitude(3.0)))
    n, stride = cfg.n_substeps, cfg.wall_stride
    records = np.zeros((num_envs, n // stride, 4))
    no_chain = np.zeros((num_envs, 0, p.n_nodes, 2))
    status, done = np.zeros(num_envs, dtype=np.int64), np.zeros(num_envs, dtype=np.int64)

    def run(k):
        for _ in range(k):
            chain_kernel(
                state.X,
                state.V,
                state.t,
                amplitude,
                chain,
                cfg.physics_dt,
                n,
                stride,
                records,
                no_chain,
                status,
                done,
            )

    return run


def cilium_no_physics_runner(env_id: str, num_envs: int) -> Runner:
    """``gym.make(id)`` steps whose chain call runs zero chain steps: the env's own cost.

    The chain kernel's cost depends on the chain's state (the friction solve in a stick or a
    slip phase), so the env step minus a separately run kernel is the difference of two
    numbers that drift apart by tens of us; with the chain call's step count set to 0 (the
    core's private bound chain call rebound with ``n_steps=0``, benchmark only) everything
    else the env does per step runs as usual, the kernel's dispatch included.
    """
    if num_envs != 1:
        raise ValueError("the no-physics runner times gym.make (num_envs 1)")
    return single_runner(env_id, no_chain_steps)


def no_chain_steps(core: Any) -> None:
    """Rebind a cilium core's chain call to zero steps (benchmark only: a private binding)."""
    core._run_chain = functools.partial(chain_kernel, *core._chain_args._replace(n_steps=0))


#: The raw-engine runner of each id (the walkers share the active-solid engine).
ENGINES = {"CiliaSingleCilium-v0": cilium_engine_runner}
#: The bare-kernel runner of each id.
KERNELS = {"CiliaSingleCilium-v0": cilium_kernel_runner}
#: The envs measured against their engine: the walkers and the single cilium (the plate env,
#: ``cilia_envs.SWARM_ENV_IDS``, is measured against its engine by ``bench_swarm.py``).
BENCHED_IDS = tuple(e for e in cilia_envs.ENV_IDS if e not in cilia_envs.SWARM_ENV_IDS)
#: The env step without its physics, where the kernel's cost depends on the state.
NO_PHYSICS = {"CiliaSingleCilium-v0": cilium_no_physics_runner}


def run(n: int, repeats: int, sizes: tuple[int, ...], first_call: bool = True) -> dict:
    """All measurements: per-call seconds per round and median rates (env-steps per s).

    ``first_call`` adds :func:`first_call_seconds` per env (a cold compilation each: ~1 min).
    """
    rows = []
    for env_id in BENCHED_IDS:
        engine = ENGINES.get(env_id, engine_runner)
        runners = {
            "gym.make": single_runner(env_id),
            "raw engine": engine(env_id, 1),
            "CartPole-v1 gym.make": cartpole_runner(),
        }
        runners["kernel"] = KERNELS.get(env_id, kernel_runner)(env_id, 1)
        if env_id in NO_PHYSICS:
            runners["no physics"] = NO_PHYSICS[env_id](env_id, 1)
        calls = {name: n for name in runners}
        calls["CartPole-v1 gym.make"] = 20 * n
        for name, secs in interleaved(runners, calls, repeats).items():
            rows.append({"what": name, "env": env_id, "B": 1, "seconds": secs})
        for b in sizes:
            k = max(n // b, 20)
            pair = {"vector env": vector_runner(env_id, b), "raw engine": engine(env_id, b)}
            for name, secs in interleaved(
                pair, {"vector env": k, "raw engine": k}, repeats
            ).items():
                rows.append({"what": name, "env": env_id, "B": b, "seconds": [x / b for x in secs]})
    for row in rows:
        row["rate"] = float(1.0 / np.median(row["seconds"]))
    first = {env_id: first_call_seconds(env_id) for env_id in BENCHED_IDS} if first_call else {}
    return {
        "machine": machine(),
        "versions": package_versions(),
        "commit": git_commit(short=True),
        "repeats": repeats,
        "rows": rows,
        "first_call_s": first,
    }


def summary(res: dict) -> list[str]:
    """Rates, env overhead per step (median over rounds) and vector/engine ratios."""
    secs = {(r["what"], r["env"], r["B"]): np.asarray(r["seconds"]) for r in res["rows"]}
    lines = []
    for env_id in BENCHED_IDS:
        env, cart = secs[("gym.make", env_id, 1)], secs[("CartPole-v1 gym.make", env_id, 1)]
        lines.append(
            f"{env_id} gym.make: {1 / np.median(env):8.0f} steps/s "
            f"({np.median(env) * 1e6:.1f} us); CartPole-v1 in the same rounds "
            f"{np.median(cart) * 1e6:.1f} us"
        )
        if env_id in res.get("first_call_s", {}):
            first = res["first_call_s"][env_id]
            lines.append(
                f"  first step from a fresh interpreter: {first['cold']:.1f} s with an "
                f"empty numba cache, {first['cached']:.1f} s cached"
            )
        for base, label in (
            (
                "raw engine",
                "ActiveSolid.advance" if env_id not in ENGINES else "the cilium's advance",
            ),
            ("kernel", "bare compiled kernel"),
        ):
            if (base, env_id, 1) not in secs:
                continue
            ref = secs[(base, env_id, 1)]
            over = env - ref
            lines.append(
                f"  {label}: {np.median(ref) * 1e6:.1f} us; overhead over it "
                f"{np.median(over) * 1e6:.1f} us = {np.median(over / cart):.2f} "
                "CartPole steps (median over rounds)"
            )
        if ("no physics", env_id, 1) in secs:
            own = secs[("no physics", env_id, 1)]
            lines.append(
                f"  the env step with zero chain steps (its own cost): {np.median(own) * 1e6:.1f}"
                f" us = {np.median(own / cart):.2f} CartPole steps (median over rounds)"
            )
        for b in sorted({r["B"] for r in res["rows"] if r["what"] == "vector env"}):
            v, e = secs[("vector env", env_id, b)], secs[("raw engine", env_id, b)]
            ratio = np.median(e / v)
            lines.append(
                f"  B={b:4d}: vector {1 / np.median(v):10.0f} env-steps/s, engine "
                f"{1 / np.median(e):10.0f}, vector/engine {ratio:.2f}"
            )
    return lines


# ----------------------------------------------------------------------------------------------
# Threads: numba's threads against one thread, idle or beside busy cores (issue 27 §3)
# ----------------------------------------------------------------------------------------------

#: The env and batch sizes of the threads comparison.
THREADS_ENV = "CiliaWalker2D-v0"
THREADS_SIZES = (1, 16, 64, 256)
#: Seconds between two timed runs of the threads comparison: threads that spin when out of
#: work (numba's defaults: up to ``GOMP_SPINCOUNT`` = 300 000 iterations) stop before the next
#: run starts, so they do not slow it down.
PAUSE = 0.05
#: The busy loops run beside the benchmark (``--busy``, ``--busy-kind``), one process per
#: core: ``numpy``, 256 x 256 matrix products back to back (NumPy's BLAS runs them on its own
#: threads, one per core, which wait for work by spinning a while, like the agents' torch in a
#: training run), or ``python``, an empty loop (one core each).
SPINS = {
    "numpy": (
        "import os, sys\nos.nice(int(sys.argv[1]))\nimport numpy as np\n"
        "a = np.random.default_rng(0).random((256, 256))\nwhile True:\n    a @ a\n"
    ),
    "python": "import os, sys\nos.nice(int(sys.argv[1]))\nwhile True:\n    pass\n",
}


@contextlib.contextmanager
def busy_cores(n: int, nice: int = 0, kind: str = "numpy"):
    """``n`` busy loops (:data:`SPINS` ``[kind]``) for the duration of the block, a process each.

    Each starts in a session of its own (``start_new_session``): the kernel's autogroups then
    schedule it as another user's job, not as a part of this one; ``nice`` renices the loops
    only (within their own group). Killed when the block ends, however it ends.
    """
    code = SPINS[kind]
    procs = [
        subprocess.Popen([sys.executable, "-c", code, str(nice)], start_new_session=True)
        for _ in range(n)
    ]
    try:
        if procs:
            time.sleep(1.0)  # let them start and take their cores
        yield procs
    finally:
        for proc in procs:
            proc.kill()
        for proc in procs:
            proc.wait()


#: The variants of the threads comparison: the environment variables each one's process
#: runs with, over this process's (None: removed).
THREAD_VARIANTS: dict[str, dict[str, str | None]] = {
    # what `import cilia_envs` gives in this environment: the package's threading policy
    "default threads": {},
    "one thread": {"NUMBA_NUM_THREADS": "1"},
    # numba's own defaults (GNU OpenMP spinning before it sleeps), as before the policy
    "numba default": {
        "CILIA_ENVS_THREADS": "numba",
        **{name: None for name in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT", "KMP_BLOCKTIME")},
    },
}


class EnvServer:
    """A process stepping the native vector env at each B, timed on request, over a pipe.

    Started with this process's environment changed by ``overrides`` (a variable set to None
    is removed) and the package this process imported first on its path, it builds the env at
    each B and steps it twice, then, for each request, times ``k`` steps and sends back the
    seconds. Every variant of the threads comparison runs in one of these, so none of them
    shares a process (numba's thread pool, the interpreter) with another or with the
    benchmark, which waits, asleep, while a server runs.
    """

    def __init__(self, env_id: str, sizes: tuple[int, ...], overrides: dict[str, str | None]):
        env = dict(os.environ)
        for name, value in overrides.items():
            if value is None:
                env.pop(name, None)
            else:
                env[name] = value
        root = str(Path(cilia_envs.__file__).resolve().parents[1])
        env["PYTHONPATH"] = os.pathsep.join([root, env.get("PYTHONPATH", "")])
        args = [sys.executable, __file__, "--serve", env_id, *map(str, sizes)]
        self.proc = subprocess.Popen(
            args, stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, text=True
        )
        self.info = json.loads(self._readline())

    def _readline(self) -> str:
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("an env server of the threads comparison ended")
        return line

    def seconds(self, num_envs: int, k: int) -> float:
        """Seconds of ``k`` steps at ``num_envs``, measured in the server."""
        self.proc.stdin.write(f"{num_envs} {k}\n")
        self.proc.stdin.flush()
        return float(self._readline())

    def close(self) -> None:
        """End the server (its stdin closes, its loop ends)."""
        with contextlib.suppress(OSError):
            self.proc.stdin.close()
        self.proc.wait(timeout=30)
        self.proc.stdout.close()


def serve(env_id: str, sizes: list[int]) -> None:
    """The loop of an :class:`EnvServer`'s process (``--serve``)."""
    import numba

    from cilia_envs.physics import threads

    runners = {b: vector_runner(env_id, b) for b in sizes}
    for run in runners.values():
        run(2)
    info = {
        "layer": numba.threading_layer(),
        "threads": numba.get_num_threads(),
        "policy": threads.state(),
        "pid": os.getpid(),
    }
    print(json.dumps(info), flush=True)
    for line in sys.stdin:
        b, k = map(int, line.split())
        start = time.perf_counter()
        runners[b](k)
        print(time.perf_counter() - start, flush=True)


def run_threads(
    n: int,
    repeats: int,
    sizes: tuple[int, ...] = THREADS_SIZES,
    env_id: str = THREADS_ENV,
    numba_default: bool = False,
    busy: int = 0,
    busy_nice: int = 0,
    busy_kind: str = "numpy",
) -> dict:
    """Env-steps/s of the native vector env: default threads, one thread (numba's defaults).

    Each variant of :data:`THREAD_VARIANTS` ("numba default" only with ``numba_default``)
    steps in a process of its own (:class:`EnvServer`). ``n`` env steps per timed run
    (``max(n // B, 20)`` calls); ``repeats`` interleaved rounds, each timing every variant at
    every B once, in turn (each round starting one run later, :data:`PAUSE` between runs), after
    one warm-up each. ``busy``, ``busy_nice``, ``busy_kind``: loops beside it
    (:func:`busy_cores`). The load average is read before the loops start and after the
    rounds. Rows: ``what`` (the variant), ``B``, ``seconds`` per env step in each round,
    ``rate`` (env-steps/s, from the median).
    """
    names = [v for v in THREAD_VARIANTS if numba_default or v != "numba default"]
    servers: dict[str, EnvServer] = {}
    try:
        for name in names:
            servers[name] = EnvServer(env_id, sizes, THREAD_VARIANTS[name])
        runs = [(name, b, max(n // b, 20)) for b in sizes for name in names]
        load_before = list(os.getloadavg())
        seconds: dict[tuple[str, int], list[float]] = {(name, b): [] for name, b, _ in runs}
        with busy_cores(busy, busy_nice, busy_kind):
            for name, b, k in runs:
                servers[name].seconds(b, max(k // 10, 2))
            for r in range(repeats):
                # each round starts one run later (no run always follows the same one)
                for name, b, k in runs[r % len(runs) :] + runs[: r % len(runs)]:
                    time.sleep(PAUSE)
                    seconds[(name, b)].append(servers[name].seconds(b, k) / k / b)
        load_after = list(os.getloadavg())
    finally:
        for server in servers.values():
            server.close()
    rows = [
        {"what": what, "B": b, "seconds": secs, "rate": float(1.0 / np.median(secs))}
        for (what, b), secs in seconds.items()
    ]
    return {
        "env": env_id,
        "commit": git_commit(short=True),
        "cpus": os.cpu_count(),
        "affinity": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "variants": {name: servers[name].info for name in names},
        "busy": busy,
        "busy_nice": busy_nice,
        "busy_kind": busy_kind,
        "load_before": load_before,
        "load_after": load_after,
        "repeats": repeats,
        "rows": rows,
    }


def _describe(info: dict) -> str:
    policy = info.get("policy") or {}
    if policy.get("applied"):
        how = f"policy {policy.get('wait_policy')}"
    else:
        how = f"policy not applied: {policy.get('reason', 'no threaded kernel')}"
    return f"layer {info['layer']}, {info['threads']} threads, {how}"


def threads_summary(res: dict) -> list[str]:
    """One line per B: rates and the per-round ratios' medians against one thread."""
    secs = {(r["what"], r["B"]): np.asarray(r["seconds"]) for r in res["rows"]}
    lines = [
        f"{res['env']}, native vector env, zero actions; {res['cpus']} cpus "
        f"({res['affinity']} usable); every variant in a process of its own:"
    ]
    lines += [f"  {name}: {_describe(info)}" for name, info in res["variants"].items()]
    lines.append(
        f"busy loops beside it: {res['busy']} ({res['busy_kind']}, nice {res['busy_nice']}); "
        f"load average {res['load_before'][0]:.2f} before them, "
        f"{res['load_after'][0]:.2f} after the rounds"
    )
    has_numba = "numba default" in res["variants"]
    head = f"{'B':>5} {'default':>10} {'one thread':>11} {'default/one':>12}"
    if has_numba:
        head += f" {'numba dflt':>11} {'numba/one':>10}"
    lines.append(head + "   (env-steps/s; ratios: medians of per-round ratios)")
    for b in sorted({b for _, b in secs}):
        d, o = secs[("default threads", b)], secs[("one thread", b)]
        line = f"{b:5d} {1 / np.median(d):10.0f} {1 / np.median(o):11.0f} {np.median(o / d):12.2f}"
        if has_numba:
            nd = secs[("numba default", b)]
            line += f" {1 / np.median(nd):11.0f} {np.median(o / nd):10.2f}"
        lines.append(line)
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("bench_out"))
    parser.add_argument("--steps", type=int, default=2000, help="env steps per timed run")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--smoke", action="store_true", help="tiny run for tests")
    parser.add_argument(
        "--threads", action="store_true", help="only the threads comparison (run_threads)"
    )
    parser.add_argument(
        "--sizes", type=int, nargs="+", default=list(THREADS_SIZES), help="B of --threads"
    )
    parser.add_argument(
        "--numba-default",
        action="store_true",
        help="--threads: also numba's own defaults, in a second process",
    )
    parser.add_argument("--busy", type=int, default=0, help="busy loops beside --threads")
    parser.add_argument("--busy-nice", type=int, default=0, help="the busy loops' nice")
    parser.add_argument("--busy-kind", choices=sorted(SPINS), default="numpy")
    parser.add_argument("--serve", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        serve(args.serve[0], [int(b) for b in args.serve[1:]])
        return
    steps, repeats = (50, 1) if args.smoke else (args.steps, args.repeats)
    if args.threads:
        res = run_threads(
            steps,
            repeats,
            tuple(args.sizes),
            numba_default=args.numba_default,
            busy=args.busy,
            busy_nice=args.busy_nice,
            busy_kind=args.busy_kind,
        )
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "bench_threads.json").write_text(json.dumps(res, indent=1))
        print("\n".join(threads_summary(res)))
        return
    res = run(steps, repeats, (1, 4) if args.smoke else (1, 16, 256), first_call=not args.smoke)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_envs.json").write_text(json.dumps(res, indent=1))
    with (args.out / "bench_envs.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=["what", "env", "B", "rate"])
        writer.writeheader()
        writer.writerows({k: r[k] for k in ("what", "env", "B", "rate")} for r in res["rows"])
    print("\n".join(summary(res)))
    print(f"load average {res['machine']['load_average']}, commit {res['commit']}")


if __name__ == "__main__":
    main()
