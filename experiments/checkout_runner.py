r"""Time an env of another checkout of the package, side by side with this one.

A benchmark that compares the code now against the code of an earlier commit (the engine an
issue was filed against, say) cannot import both packages into one interpreter. This module
runs the earlier one in a worker process: :func:`checkout` makes a detached ``git worktree`` of
the commit, :class:`CheckoutRunner` starts ``python checkout_runner.py --worker`` with that
worktree first on ``PYTHONPATH`` (and its own numba cache), and each call ``runner(k)`` asks the
worker to take ``k`` env steps and waits for it, so the caller times it like an in-process
runner (:func:`bench_envs.interleaved`). The pipe's round trip is about 0.1 ms per call, against
calls of 0.1 s and more.

The worker only uses the envs' public API of every version (``swarm_v0.parallel_env``,
``gym.make``), with uniform random actions from a fixed seed; an episode that ends is reset.

Usage (a worker by hand, reading step counts from stdin)::

    PYTHONPATH=/path/to/checkout python experiments/checkout_runner.py --worker swarm_v0 \
        --kwargs '{"n_walkers": 8}'
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]


def step_runner(env_id: str, kwargs: dict[str, Any]) -> Callable[[int], None]:
    """``run(k)``: k steps of ``env_id`` (``"swarm_v0"`` or a Gymnasium id) at random actions."""
    import numpy as np

    rng = np.random.default_rng(0)
    if env_id == "swarm_v0":
        from cilia_envs import swarm_v0

        env = swarm_v0.parallel_env(**kwargs)
        env.reset(seed=0)

        def run(k: int) -> None:
            for _ in range(k):
                shape = env.action_space(env.possible_agents[0]).shape
                env.step({a: rng.uniform(-1, 1, shape).astype(np.float32) for a in env.agents})
                if not env.agents:
                    env.reset()

        return run
    import gymnasium as gym

    import cilia_envs  # noqa: F401 (registers the envs)

    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)

    def run_gym(k: int) -> None:
        for _ in range(k):
            _, _, term, trunc, _ = env.step(env.action_space.sample())
            if term or trunc:
                env.reset()

    return run_gym


@contextlib.contextmanager
def checkout(commit: str) -> Iterator[Path]:
    """A detached worktree of ``commit`` of this repository, removed afterwards."""
    with tempfile.TemporaryDirectory(prefix="cilia-envs-checkout-") as tmp:
        path = Path(tmp) / commit.replace("/", "_")  # the folder's name says which commit
        subprocess.run(
            ["git", "-C", str(REPO), "worktree", "add", "--detach", "-q", str(path), commit],
            check=True,
        )
        try:
            yield path
        finally:
            subprocess.run(
                ["git", "-C", str(REPO), "worktree", "remove", "--force", str(path)], check=False
            )


class CheckoutRunner:
    """``runner(k)`` takes k steps of an env of the package at ``root``, in a worker process."""

    def __init__(self, root: Path, env_id: str, kwargs: dict[str, Any]) -> None:
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([str(root), env.get("PYTHONPATH", "")]).rstrip(
            os.pathsep
        )
        env["NUMBA_CACHE_DIR"] = str(Path(root) / ".numba-cache")  # not this checkout's cache
        env["XDG_CACHE_HOME"] = str(Path(root) / ".cache")
        command = [sys.executable, __file__, "--worker", env_id, "--kwargs", json.dumps(kwargs)]
        self._process = subprocess.Popen(
            command,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
            cwd=root,
        )
        self.package_file = self._ask("where")

    def _ask(self, line: str) -> str:
        assert self._process.stdin is not None
        assert self._process.stdout is not None
        self._process.stdin.write(line + "\n")
        self._process.stdin.flush()
        answer = self._process.stdout.readline().strip()
        if not answer or answer.startswith("error"):
            code = self._process.poll()
            raise RuntimeError(f"the worker failed (exit {code}): {answer or 'no answer'}")
        return answer

    def __call__(self, k: int) -> None:
        """Take ``k`` steps in the worker and wait for them."""
        self._ask(str(int(k)))

    def close(self) -> None:
        """Stop the worker."""
        if self._process.poll() is None:
            assert self._process.stdin is not None
            self._process.stdin.close()
            self._process.wait(timeout=60)


def worker(env_id: str, kwargs: dict[str, Any]) -> None:
    """Answer ``where`` with the package's file and ``k`` with ``done`` after k steps.

    A failure (making the env, a step) is answered ``error <type>: <message>``.
    """
    try:
        run = step_runner(env_id, kwargs)
    except Exception as error:  # reported to the caller, which raises
        print(f"error {type(error).__name__}: {error}", flush=True)
        return
    for line in sys.stdin:
        request = line.strip()
        try:
            if request == "where":
                import cilia_envs

                print(cilia_envs.__file__, flush=True)
            else:
                run(int(request))
                print("done", flush=True)
        except Exception as error:  # reported to the caller, which raises
            print(f"error {type(error).__name__}: {error}", flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    """The worker's command line (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker", required=True, help="env id: swarm_v0 or a Gymnasium id")
    parser.add_argument("--kwargs", default="{}", help="the env's arguments as JSON")
    args = parser.parse_args(argv)
    worker(args.worker, json.loads(args.kwargs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
