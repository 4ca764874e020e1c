"""Resumable parameter sweeps, on local processes or a Dask cluster.

A sweep evaluates a *point function* (any importable callable, named ``"module:callable"``) at
every point of a grid or list of parameters, for every seed. The function takes the point's
parameters as keyword arguments (plus ``seed``) and returns a JSON-serialisable dict (NumPy
scalars and arrays are converted). The sweep's YAML config::

    function: "cilia_envs.stats:scene_statistics"
    seeds: [0, 1, 2]          # or a count: 3 means [0, 1, 2]
    fixed:                    # optional: the same for every point
      duration: 2000.0
    grid:                     # cartesian product, in this order ...
      noise: [0.1, 0.2]
      design: [square5, ring16]
    # ... or instead of grid, an explicit list:
    # points: [{noise: 0.1, design: square5}, {noise: 0.2, design: ring16}]

(``docs/sweeps/example.yaml`` is a complete one.) Every point is checked against the point
function before the first one runs (:func:`check_points`).

Each finished point is written, as soon as it finishes, to its own file
``OUT/points/<point id>.json`` (write to a temporary file, then ``os.replace``: a file is
either complete or absent) holding the point, the seed, the result, the config hash, the
package versions, a timestamp and the keys of ``cilia_envs.run_info.provenance`` of the
point's call ``{"function", "kwargs"}`` (``cilia_envs_version``, ``git_commit``: the worker's;
``config_fingerprint``: a hash of the call, the same as the point id). The point id hashes
the function's name and the keyword arguments, so a rerun of a killed sweep skips the points
already on disk, never recomputes or overwrites them, and a grid extended later reuses the
points it shares with the old one.
Points whose function raised are written to ``OUT/failed/<point id>.json`` with the traceback
and are retried by the next run. One sweep at a time writes to an output directory: it holds
an ``fcntl.flock`` lock on ``OUT/.sweep.lock`` (:func:`lock_folder`), and a second one raises
:class:`~cilia_envs.errors.OutputLocked` naming the first's PID and start time. Files are
written with the mode the umask gives (``0o666 & ~umask``).

Results files are written by the process that runs the sweep, never by the workers, so a Dask
cluster needs no shared file system; its workers need the package and the point function's
module installed.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import functools
import hashlib
import importlib
import importlib.metadata
import inspect
import itertools
import json
import multiprocessing
import os
import secrets
import signal
import socket
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cilia_envs.errors import DependencyNotInstalled, OutputLocked
from cilia_envs.run_info import git_commit, package_versions, provenance

try:
    import fcntl
except ImportError:  # pragma: no cover (Windows: sweeps do not lock their folder)
    fcntl = None

#: Keys a sweep config may have.
CONFIG_KEYS: tuple[str, ...] = ("function", "seeds", "fixed", "grid", "points")


def _canonical_json(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _digest(value: Any) -> str:
    return hashlib.sha256(_canonical_json(value).encode()).hexdigest()[:16]


def _check_json(where: str, value: Any) -> None:
    try:
        _canonical_json(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{where} must hold plain numbers, strings, lists or maps ({exc})"
        ) from exc


def _check_names(where: str, names: Iterable[str]) -> None:
    for name in names:
        if not isinstance(name, str) or not name.isidentifier():
            raise ValueError(f"{where}: parameter name {name!r} is not a Python identifier")
        if name == "seed":
            raise ValueError(f"{where}: 'seed' is set by the seeds key, not as a parameter")


@dataclass(frozen=True)
class SweepPoint:
    """One evaluation of a sweep: the function, the point's parameters and the seed.

    Attributes:
        function: the point function, ``"module:callable"``.
        params: the parameters that vary across the sweep (from ``grid`` or ``points``).
        seed: the seed passed as ``seed=``.
        fixed: the parameters shared by every point.
    """

    function: str
    params: Mapping[str, Any]
    seed: int
    fixed: Mapping[str, Any] = field(default_factory=dict)

    @property
    def kwargs(self) -> dict[str, Any]:
        """The keyword arguments of the call: ``fixed``, then ``params``, then ``seed``."""
        return {**self.fixed, **self.params, "seed": self.seed}

    @property
    def point_id(self) -> str:
        """16 hex digits hashing ``function`` and ``kwargs``: the point's file name."""
        return _digest({"function": self.function, "kwargs": self.kwargs})


@dataclass(frozen=True)
class SweepConfig:
    """A sweep: the point function, the points (a grid or a list), the seeds.

    Attributes:
        function: ``"module:callable"`` of the point function.
        seeds: the seeds (non-negative integers, distinct); each point runs once per seed.
        fixed: keyword arguments shared by every point.
        grid: parameter name -> non-empty list of values; the points are their cartesian
            product (first key varies slowest). Exactly one of ``grid`` and ``points``.
        points: explicit list of parameter maps.
    """

    function: str
    seeds: tuple[int, ...]
    fixed: Mapping[str, Any] = field(default_factory=dict)
    grid: Mapping[str, tuple[Any, ...]] | None = None
    points: tuple[Mapping[str, Any], ...] | None = None

    def __post_init__(self) -> None:
        module, _, name = self.function.partition(":")
        if not (module and name and all(p.isidentifier() for p in module.split("."))):
            raise ValueError(
                f"function must be 'module:callable' (e.g. 'cilia_envs.stats:scene_statistics'), "
                f"got {self.function!r}"
            )
        seeds = tuple(self.seeds)
        if not seeds or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in seeds):
            raise ValueError(f"seeds must be non-negative integers (at least one), got {seeds!r}")
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"seeds must be distinct, got {seeds!r}")
        object.__setattr__(self, "seeds", seeds)
        if not isinstance(self.fixed, Mapping):
            raise ValueError(f"fixed must be a map of parameters, got {self.fixed!r}")
        _check_names("fixed", self.fixed)
        _check_json("fixed", dict(self.fixed))
        if (self.grid is None) == (self.points is None):
            raise ValueError("a sweep needs exactly one of 'grid' and 'points'")
        if self.grid is not None:
            self._check_grid()
        else:
            self._check_points()
        ids = [point.point_id for point in self.expand()]
        if len(set(ids)) != len(ids):
            raise ValueError(
                "the sweep lists the same point twice (a repeated grid value or point)"
            )

    def _check_grid(self) -> None:
        if not isinstance(self.grid, Mapping) or not self.grid:
            raise ValueError(f"grid must be a non-empty map name -> list, got {self.grid!r}")
        _check_names("grid", self.grid)
        grid = {}
        for name, values in self.grid.items():
            if not isinstance(values, list | tuple) or not values:
                raise ValueError(f"grid.{name} must be a non-empty list, got {values!r}")
            grid[name] = tuple(values)
        _check_json("grid", {name: list(values) for name, values in grid.items()})
        self._check_disjoint(grid)
        object.__setattr__(self, "grid", grid)

    def _check_points(self) -> None:
        if not isinstance(self.points, list | tuple) or not self.points:
            raise ValueError(f"points must be a non-empty list of maps, got {self.points!r}")
        for i, point in enumerate(self.points):
            if not isinstance(point, Mapping):
                raise ValueError(f"points[{i}] must be a map of parameters, got {point!r}")
            _check_names(f"points[{i}]", point)
            self._check_disjoint(point)
        _check_json("points", [dict(point) for point in self.points])
        object.__setattr__(self, "points", tuple(dict(point) for point in self.points))

    def _check_disjoint(self, params: Mapping[str, Any]) -> None:
        shared = sorted(set(params) & set(self.fixed))
        if shared:
            raise ValueError(f"parameter(s) {', '.join(shared)} are both fixed and swept")

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> SweepConfig:
        """Build a config from a parsed YAML map (``seeds`` may be a count)."""
        if not isinstance(data, Mapping):
            raise ValueError(f"a sweep config must be a map with keys {', '.join(CONFIG_KEYS)}")
        unknown = sorted(set(data) - set(CONFIG_KEYS))
        if unknown:
            raise ValueError(
                f"unknown sweep config key(s) {', '.join(map(str, unknown))}; "
                f"allowed: {', '.join(CONFIG_KEYS)}"
            )
        for key in ("function", "seeds"):
            if key not in data:
                raise ValueError(f"a sweep config needs '{key}'")
        seeds = data["seeds"]
        if isinstance(seeds, int) and not isinstance(seeds, bool):
            if seeds < 1:
                raise ValueError(f"seeds as a count must be >= 1, got {seeds}")
            seeds = range(seeds)
        elif not isinstance(seeds, list | tuple):
            raise ValueError(f"seeds must be a list of integers or a count, got {seeds!r}")
        function = data["function"]
        if not isinstance(function, str):
            raise ValueError(f"function must be a string 'module:callable', got {function!r}")
        return cls(
            function=function,
            seeds=tuple(seeds),
            fixed=data.get("fixed") or {},
            grid=data.get("grid"),
            points=data.get("points"),
        )

    @classmethod
    def from_yaml(cls, path: str | os.PathLike[str]) -> SweepConfig:
        """Read a config file (see the module docstring for its format)."""
        with open(path) as handle:
            try:
                data = yaml.safe_load(handle)
            except yaml.YAMLError as exc:
                raise ValueError(f"{path}: not valid YAML ({exc})") from exc
        try:
            return cls.from_mapping(data)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from exc

    def to_mapping(self) -> dict[str, Any]:
        """The config as plain data (what :meth:`from_mapping` reads back)."""
        data: dict[str, Any] = {
            "function": self.function,
            "seeds": list(self.seeds),
            "fixed": dict(self.fixed),
        }
        if self.grid is not None:
            data["grid"] = {name: list(values) for name, values in self.grid.items()}
        else:
            data["points"] = [dict(point) for point in self.points]
        return data

    @property
    def config_hash(self) -> str:
        """16 hex digits hashing the whole config (recorded with every point)."""
        return _digest(self.to_mapping())

    def expand(self) -> list[SweepPoint]:
        """All points of the sweep, each point once per seed (seeds vary fastest)."""
        if self.grid is not None:
            names = list(self.grid)
            combos = itertools.product(*self.grid.values())
            params = [dict(zip(names, combo, strict=True)) for combo in combos]
        else:
            params = [dict(point) for point in self.points]
        return [
            SweepPoint(function=self.function, params=p, seed=seed, fixed=dict(self.fixed))
            for p in params
            for seed in self.seeds
        ]


@dataclass(frozen=True)
class SweepReport:
    """What a run of :func:`run_sweep` did.

    Attributes:
        out_dir: the output directory.
        total: number of points of the sweep.
        skipped: points already on disk, not recomputed.
        completed: points computed and written by this run.
        failed: ids of the points whose function raised (see ``out_dir/failed``).
    """

    out_dir: Path
    total: int
    skipped: int
    completed: int
    failed: tuple[str, ...]


def resolve_function(path: str) -> Callable[..., Any]:
    """Import ``"module:callable"`` and return the callable.

    Raises:
        ValueError: if the module cannot be imported or has no such callable.
    """
    module_name, _, name = path.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(
            f"cannot import the point function's module {module_name!r}: {exc}"
        ) from exc
    function = getattr(module, name, None)
    if not callable(function):
        raise ValueError(f"module {module_name!r} has no callable {name!r}")
    return function


#: Invalid points :func:`check_points` lists in its message (the count says how many in all).
SHOWN_INVALID = 5


def check_points(config: SweepConfig) -> None:
    """Raise ``ValueError`` unless every point's keyword arguments suit the point function.

    Runs in the sweep's process before any worker starts. A point function with a
    ``validate`` attribute (``cilia_envs.stats:scene_statistics`` has one) gets it called with
    each point's ``fixed``, ``params`` and ``seed``; its ``ValueError`` or ``TypeError`` names
    the bad parameter and what is allowed. Any other function gets the point's names checked
    against its signature (unless it takes ``**kwargs``).
    """
    function = resolve_function(config.function)
    validate = getattr(function, "validate", None)
    if validate is None:
        validate = functools.partial(_check_signature, inspect.signature(function))
    problems = []
    for point in config.expand():
        if point.seed != config.seeds[0]:
            continue  # the seed does not change what is valid
        try:
            validate(**point.kwargs)
        except (TypeError, ValueError) as exc:
            problems.append(f"{dict(point.params)}: {exc}")
    if problems:
        shown = "; ".join(problems[:SHOWN_INVALID])
        more = (
            f"; and {len(problems) - SHOWN_INVALID} more" if len(problems) > SHOWN_INVALID else ""
        )
        total = len(config.expand()) // len(config.seeds)
        raise ValueError(
            f"{len(problems)} of {total} sweep points are invalid, none was run: {shown}{more}"
        )


def _check_signature(signature: inspect.Signature, **kwargs: Any) -> None:
    signature.bind(**kwargs)  # TypeError naming the unexpected or missing argument


def _plain(value: Any) -> Any:
    """``json.dumps`` hook: NumPy scalars and arrays as Python numbers and lists."""
    if isinstance(value, np.generic | np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON-serialisable")


def evaluate_point(function: str, kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Run one point (in a worker): call the function and describe where and how long it ran.

    Returns:
        ``result`` (JSON-compatible), ``elapsed_s``, ``host``, ``versions`` and the keys of
        ``cilia_envs.run_info.provenance`` of ``{"function": function, "kwargs": kwargs}``
        (version and commit of the worker's package).

    Raises:
        TypeError: if the function does not return a JSON-serialisable dict.
    """
    start = time.perf_counter()
    result = resolve_function(function)(**kwargs)
    elapsed = time.perf_counter() - start
    if not isinstance(result, Mapping):
        raise TypeError(f"{function} must return a dict, got {type(result).__name__}")
    try:
        plain = json.loads(json.dumps(dict(result), default=_plain))
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{function} returned a result JSON cannot store: {exc}") from exc
    return {
        "result": plain,
        "elapsed_s": elapsed,
        "host": socket.gethostname(),
        "versions": package_versions(),
        **provenance({"function": function, "kwargs": dict(kwargs)}),
    }


def _create_temporary(path: Path) -> tuple[int, str]:
    """Create a new file beside ``path`` (``.<name>.<random>.tmp``); return its descriptor, name.

    Unlike ``tempfile.mkstemp`` (always mode 0600) the file gets the mode the process's umask
    gives any new file, ``0o666 & ~umask`` (the kernel applies it, default ACLs included).
    """
    while True:
        temporary = str(path.parent / f".{path.name}.{secrets.token_hex(8)}.tmp")
        try:
            flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL
            return os.open(temporary, flags, 0o666), temporary
        except FileExistsError:  # pragma: no cover (a 64-bit random name taken)
            continue


def _write_atomically(path: Path, data: Mapping[str, Any]) -> None:
    """Write JSON to ``path`` so that it is either complete or absent, even if killed.

    The file's mode is ``0o666 & ~umask``, as for any file the process creates.
    """
    descriptor, temporary = _create_temporary(path)
    try:
        with os.fdopen(descriptor, "w") as handle:
            json.dump(data, handle, indent=2, sort_keys=True)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def finished_point_ids(out_dir: str | os.PathLike[str]) -> set[str]:
    """Ids of the points already written under ``out_dir/points``."""
    return {path.stem for path in (Path(out_dir) / "points").glob("*.json")}


def load_results(out_dir: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Return every finished point's record under ``out_dir``, sorted by point id."""
    paths = sorted((Path(out_dir) / "points").glob("*.json"))
    return [json.loads(path.read_text()) for path in paths]


#: Seconds between a worker's checks that the sweep process is still alive.
PARENT_POLL_S = 0.5
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _watch_parent(parent: int) -> None:
    """Worker initializer: exit when the sweep process ``parent`` dies; leave Ctrl-C to it.

    On Linux the kernel sends the worker SIGKILL when its parent dies (``prctl
    PR_SET_PDEATHSIG``), even inside a compiled kernel; everywhere a daemon thread also polls
    ``os.getppid()`` every :data:`PARENT_POLL_S` seconds (a worker's parent changes when it is
    orphaned). SIGINT is ignored: the sweep process handles it and ends the workers itself.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):  # a libc without prctl
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    if os.getppid() != parent:  # died before the watch began
        os._exit(1)
    threading.Thread(target=watch, name="watch-sweep-process", daemon=True).start()


class SweepInterrupted(BaseException):
    """SIGTERM or SIGINT stopped :func:`run_sweep`; the points finished before are on disk.

    A ``BaseException``, like ``KeyboardInterrupt``: no ``except Exception`` swallows it.

    Attributes:
        signum: the signal received.
        report: the :class:`SweepReport` of what was done (rerun the sweep to resume).
    """

    def __init__(self, signum: int, report: SweepReport | None = None) -> None:
        self.signum = signum
        self.report = report
        super().__init__(f"sweep interrupted by {signal.Signals(signum).name}")


def _interrupt(signum: int, frame: Any) -> None:
    raise SweepInterrupted(signum)


class _Pool:
    """The executor behind a sweep: a local process pool, or a Dask client."""

    def __init__(self, workers: int, dask: str | None) -> None:
        self._cluster = self._client = self._executor = None
        if dask is None:
            self._executor = concurrent.futures.ProcessPoolExecutor(
                max_workers=workers,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_watch_parent,
                initargs=(os.getpid(),),
            )
            return
        try:
            import distributed
        except ImportError as exc:
            raise DependencyNotInstalled("dask", "distributed") from exc
        self._distributed = distributed
        if dask == "local":
            self._cluster = distributed.LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
        self._client = distributed.Client(dask if self._cluster is None else self._cluster)

    def submit(self, point: SweepPoint) -> Any:
        """Start evaluating ``point``; return its future."""
        if self._client is None:
            return self._executor.submit(evaluate_point, point.function, point.kwargs)
        return self._client.submit(
            evaluate_point, point.function, point.kwargs, key=f"point-{point.point_id}", pure=False
        )

    def as_completed(self, futures: list[Any]) -> Iterator[Any]:
        """Yield ``futures`` as they finish."""
        if self._client is None:
            return concurrent.futures.as_completed(futures)
        return self._distributed.as_completed(futures)

    def close(self, terminate: bool = False) -> None:
        """Stop the workers (cancelling points not started) and the local cluster, if any.

        Args:
            terminate: end the local workers at once (SIGTERM) instead of letting their
                running points finish; what they were computing is lost, and rerun later.
        """
        if self._executor is not None:
            if terminate:  # the executor has no public way to stop running calls
                for process in list(self._executor._processes.values()):
                    process.terminate()
            self._executor.shutdown(wait=True, cancel_futures=True)
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def _records(
    pool: _Pool, todo: list[SweepPoint]
) -> Iterator[tuple[SweepPoint, dict[str, Any] | None, str | None]]:
    """Yield ``(point, worker output, None)`` or ``(point, None, traceback)`` as they finish."""
    futures = {pool.submit(point): point for point in todo}
    for future in pool.as_completed(list(futures)):
        point = futures[future]
        try:
            output = future.result()
        except Exception as exc:  # the point function's own error, reported per point
            yield point, None, "".join(traceback.format_exception(exc))
        else:
            yield point, output, None


#: The lock file of an output folder, written by the sweep that holds it (see :func:`lock_folder`).
LOCK_FILE = ".sweep.lock"
#: Seconds a sweep that finds the folder locked waits for the holder to write its details
#: (it writes them just after taking the lock, and clears them just before letting it go).
_HOLDER_WAIT_S = 1.0


def _acquire(descriptor: int, folder: str | os.PathLike[str]) -> None:
    """Take the lock on the open lock file ``descriptor``, or raise ``OutputLocked``."""
    deadline = time.monotonic() + _HOLDER_WAIT_S
    while True:
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return
        except BlockingIOError:
            holder: Any = None
            with contextlib.suppress(OSError, ValueError):
                holder = json.loads(os.pread(descriptor, 1 << 16, 0))
            if isinstance(holder, dict) or time.monotonic() > deadline:
                holder = holder if isinstance(holder, dict) else {}
                pid = holder.get("pid")
                raise OutputLocked(
                    str(folder),
                    pid if isinstance(pid, int) else None,
                    holder.get("host"),
                    holder.get("started"),
                ) from None
            time.sleep(0.05)  # the holder is starting or ending: look again


@contextlib.contextmanager
def lock_folder(folder: str | os.PathLike[str]) -> Iterator[Path]:
    """Hold the exclusive lock of a sweep's output folder for the duration of the block.

    The lock is an ``fcntl.flock`` on ``folder/.sweep.lock`` (:data:`LOCK_FILE`, created with
    mode ``0o666 & ~umask``), in which the holder writes its ``pid``, ``host``, ``started`` (ISO
    8601, UTC) and ``command`` as JSON. The kernel releases it when the block ends or the
    process dies in any way (a crash, SIGKILL), so a stale lock cannot block the next run;
    the file stays, and its content means something only while the file is locked. Worker
    processes do not inherit it. Where ``fcntl`` is missing (Windows) nothing is locked.

    Args:
        folder: the output folder; it must exist.

    Yields:
        The lock file's path.

    Raises:
        OutputLocked: if another process (or another open of the file in this one) holds it,
            naming the holder's PID, host and start time as its lock file says.
    """
    path = Path(folder) / LOCK_FILE
    if fcntl is None:  # pragma: no cover (not POSIX)
        yield path
        return
    descriptor = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        _acquire(descriptor, folder)
        details = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "started": datetime.now(UTC).isoformat(timespec="seconds"),
            "command": sys.argv,
        }
        os.ftruncate(descriptor, 0)
        os.pwrite(descriptor, json.dumps(details).encode(), 0)
        try:
            yield path
        finally:
            os.ftruncate(descriptor, 0)  # a finished sweep leaves no holder behind
    finally:
        os.close(descriptor)  # releases the lock


def run_sweep(
    config: SweepConfig,
    out_dir: str | os.PathLike[str],
    workers: int | None = None,
    dask: str | None = None,
    progress: bool = True,
) -> SweepReport:
    """Evaluate every point of ``config`` not yet under ``out_dir``, writing each as it finishes.

    One sweep at a time writes to an output folder: the run holds its lock
    (:func:`lock_folder`) from before it writes anything until it returns or dies, and a
    second sweep on the same folder raises :class:`~cilia_envs.errors.OutputLocked` at once.
    Every file it writes gets the mode ``0o666 & ~umask``.

    Args:
        config: the sweep.
        out_dir: output directory (created); holds ``manifest-<config hash>.json``,
            ``points/``, ``failed/`` and the lock file ``.sweep.lock``.
        workers: number of worker processes (local pool or ``dask="local"``); default: the
            CPU cores available to this process. Not used with a cluster address.
        dask: None for a local process pool, ``"local"`` for a Dask ``LocalCluster``, or the
            address of a Dask scheduler (``"tcp://host:8786"``).
        progress: show a tqdm progress bar with an ETA on stderr.

    Returns:
        The counts of skipped, completed and failed points.

    Raises:
        ValueError: if the point function cannot be imported, a point's parameters do not
            suit it (:func:`check_points`), or ``workers`` is not >= 1.
        OutputLocked: if another sweep is writing to ``out_dir``.
        DependencyNotInstalled: if ``dask`` is given and dask.distributed is missing.
    """
    if workers is None:
        workers = (
            len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
        )
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    check_points(config)  # fail before starting any worker
    root = Path(out_dir)
    root.mkdir(parents=True, exist_ok=True)
    with lock_folder(root):
        return _run_locked(config, root, workers, dask, progress)


def _run_locked(
    config: SweepConfig, root: Path, workers: int, dask: str | None, progress: bool
) -> SweepReport:
    """:func:`run_sweep` once it holds the lock of ``root``."""
    from tqdm import tqdm

    points_dir, failed_dir = root / "points", root / "failed"
    points_dir.mkdir(exist_ok=True)
    failed_dir.mkdir(exist_ok=True)
    for stale in points_dir.glob(".*.tmp"):  # left by a run killed while writing
        stale.unlink()
    _write_atomically(
        root / f"manifest-{config.config_hash}.json",
        {
            "config": config.to_mapping(),
            "config_hash": config.config_hash,
            "command": sys.argv,
            "git_commit": git_commit(),
            "versions": package_versions(),
            "started": datetime.now(UTC).isoformat(),
        },
    )
    points = config.expand()
    done = finished_point_ids(root)
    todo = [point for point in points if point.point_id not in done]
    failed: list[str] = []
    pool = _Pool(workers, dask) if todo else None
    done_before = len(points) - len(todo)
    bar = tqdm(total=len(points), initial=done_before, unit="point", disable=not progress)
    handlers = _install_interrupt_handlers()
    interrupted: SweepInterrupted | None = None
    completed = 0
    try:
        for point, output, error in _records(pool, todo) if pool is not None else ():
            base = {
                "point_id": point.point_id,
                "function": point.function,
                "params": dict(point.params),
                "fixed": dict(point.fixed),
                "seed": point.seed,
                "config_hash": config.config_hash,
                "timestamp": datetime.now(UTC).isoformat(),
            }
            if output is None:
                failed.append(point.point_id)
                _write_atomically(failed_dir / f"{point.point_id}.json", {**base, "error": error})
                bar.set_postfix(failed=len(failed))
            else:
                _write_atomically(points_dir / f"{point.point_id}.json", {**base, **output})
                (failed_dir / f"{point.point_id}.json").unlink(missing_ok=True)
                completed += 1
            bar.update()
    except SweepInterrupted as exc:
        interrupted = exc
    finally:
        for signum, handler in handlers.items():
            signal.signal(signum, handler)
        bar.close()
        if pool is not None:
            pool.close(terminate=interrupted is not None)
    report = SweepReport(
        out_dir=root,
        total=len(points),
        skipped=done_before,
        completed=completed,
        failed=tuple(failed),
    )
    if interrupted is not None:
        raise SweepInterrupted(interrupted.signum, report) from None
    return report


def _install_interrupt_handlers() -> dict[int, Any]:
    """Make SIGTERM and SIGINT raise :class:`SweepInterrupted` here; return the old handlers.

    Only in the main thread (the only one Python lets set handlers); elsewhere nothing changes.
    """
    if threading.current_thread() is not threading.main_thread():
        return {}
    return {signum: signal.signal(signum, _interrupt) for signum in (signal.SIGTERM, signal.SIGINT)}
