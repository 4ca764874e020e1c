"""The paper's figures: where their scripts live, how they are found, how one is run.

Every figure reproduction is one script in the repository's ``experiments/`` folder
(``docs/reproducing.md`` lists them). This package holds what they share: the registry and
driver here, the simulation, reduction and plotting helpers in
:mod:`cilia_envs.figures.common`. ``cilia-envs figure`` (:mod:`cilia_envs.cli.figure`) is the
command line of this module.

## The convention a figure script follows
A script ``experiments/<stem>.py`` is a figure when it defines, at module level,

* ``Config``: a class whose ``Config()`` gives the full-size run and ``Config.smoke()`` a run
  of a few seconds on the same code path (a frozen dataclass, so that it can be recorded);
* ``run(config) -> dict``: the simulations and reductions; the dict must be JSON-serialisable
  (NumPy scalars and arrays are converted) and hold everything ``plot`` needs;
* ``plot(results, out_dir) -> list[Path]``: draws the figure files (PNG and PDF) from
  ``results`` alone and returns their paths;

and it names itself with a module-level ``FIGURE = FigureSpec(name=..., title=..., paper=...)``
whose arguments are literals. Scripts are *read*, not imported, to build the list (``ast``),
so ``cilia-envs figure --list`` is fast and runs no code. A ``fig*.py`` script that has the
three definitions but no ``FIGURE`` is listed too, named after its file stem and titled by the
first line of its docstring: an existing script plugs in without an edit.

## Where the scripts are found
``experiments/`` is not part of the installed package. :func:`experiments_dir` takes, in this
order: an explicit folder (``cilia-envs figure --experiments DIR``), the environment variable
``CILIA_ENVS_EXPERIMENTS``, the nearest ``experiments/`` folder at or above the current
directory, and the ``experiments/`` folder next to this package's source tree (a checkout used
with ``PYTHONPATH=.`` or an editable install). A script is imported as
``<folder name>.<stem>`` with the folder's parent on ``sys.path``, as ``PYTHONPATH=. python
experiments/<stem>.py`` would, so a figure script may import its sibling scripts.

## What a run writes
:func:`run_figure` writes ``OUT/<name>.json``: ``figure``, ``title``, ``smoke``, ``config``,
``command``, the keys of :func:`cilia_envs.run_info.provenance` of the config
(``cilia_envs_version``, ``git_commit``, ``config_fingerprint``), ``versions``, ``cpu_count``,
``load_average`` (1-minute load before and after), ``run_seconds`` (the ``run`` call) and
``results``; then it calls ``plot``. The command line's default ``OUT`` is
:func:`default_out_dir`: ``results/<name>``, and ``results/<name>-smoke`` for a smoke run,
which so never replaces a full run's files.

## Progress
``run(config)`` runs inside :func:`cilia_envs.stats.progress_default`: with ``progress=True``
every simulation it makes through :func:`cilia_envs.stats.simulate` or
:func:`cilia_envs.figures.common.run_walkers` shows a tqdm bar of its engine calls on stderr
(also in the worker processes it starts), with ``progress=False`` none does. A script's own
loops and other simulators (the single cilium's) show none.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import json
import os
import re
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

#: Environment variable naming the folder of the figure scripts.
EXPERIMENTS_ENV = "CILIA_ENVS_EXPERIMENTS"
#: Allowed figure names.
NAME_PATTERN = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class FigureSpec:
    """How a figure script names itself (the module-level ``FIGURE``).

    Attributes:
        name: the name ``cilia-envs figure NAME`` takes (letters, digits, underscores; by
            convention the file stem).
        title: one line saying what the figure shows.
        paper: the paper's panels it reproduces, e.g. ``"Fig 2B-E"`` (may be empty).
    """

    name: str
    title: str
    paper: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not NAME_PATTERN.match(self.name):
            raise ValueError(f"figure name must match {NAME_PATTERN.pattern}, got {self.name!r}")
        for field in ("title", "paper"):
            if not isinstance(getattr(self, field), str):
                raise ValueError(f"figure {field} must be a string, got {getattr(self, field)!r}")


@dataclass(frozen=True)
class FigureEntry:
    """A figure found in a folder: its spec and its script."""

    spec: FigureSpec
    path: Path

    @property
    def name(self) -> str:
        """The figure's name."""
        return self.spec.name

    def describe(self) -> str:
        """One line: the name first, then the paper's panels, the title and the script."""
        paper = f"[{self.spec.paper}] " if self.spec.paper else ""
        return f"{self.name}  {paper}{self.spec.title}  ({self.path.name})"

    def load(self) -> ModuleType:
        """Import the script as ``<folder>.<stem>`` and check it follows the convention.

        Raises:
            ValueError: if another module of that name is already imported from elsewhere, or
                the script lacks ``Config`` (with ``smoke``), ``run`` or ``plot``.
        """
        folder = self.path.parent
        root = str(folder.parent)
        if root not in sys.path:
            sys.path.insert(0, root)
        module_name = f"{folder.name}.{self.path.stem}"
        module = importlib.import_module(module_name)
        loaded = Path(getattr(module, "__file__", "") or "").resolve()
        if loaded != self.path.resolve():
            raise ValueError(
                f"module {module_name!r} is already imported from {loaded}, not {self.path}"
            )
        missing = [n for n in ("Config", "run", "plot") if not hasattr(module, n)]
        if not missing and not callable(getattr(module.Config, "smoke", None)):
            missing.append("Config.smoke")
        if missing:
            raise ValueError(f"{self.path} does not define {', '.join(missing)}")
        return module


def experiments_dir(explicit: str | os.PathLike[str] | None = None) -> Path:
    """Return the folder of the figure scripts (the order is the module docstring's).

    Raises:
        FileNotFoundError: if the explicit or environment folder does not exist, or no
            ``experiments/`` folder is found.
    """
    for source, given in (
        ("--experiments", explicit),
        (EXPERIMENTS_ENV, os.environ.get(EXPERIMENTS_ENV)),
    ):
        if given:
            path = Path(given)
            if not path.is_dir():
                raise FileNotFoundError(f"{source}: {path} is not a folder")
            return path
    cwd = Path.cwd().resolve()
    for folder in (cwd, *cwd.parents):
        if (folder / "experiments").is_dir():
            return folder / "experiments"
    beside = Path(__file__).resolve().parents[2] / "experiments"
    if beside.is_dir():
        return beside
    raise FileNotFoundError(
        "no experiments/ folder found: run from the repository (or below it), pass "
        f"--experiments DIR or set {EXPERIMENTS_ENV}"
    )


def _literal_spec(path: Path, call: ast.Call) -> FigureSpec:
    try:
        args = [ast.literal_eval(a) for a in call.args]
        kwargs = {kw.arg: ast.literal_eval(kw.value) for kw in call.keywords if kw.arg}
    except ValueError as exc:
        raise ValueError(
            f"{path}:{call.lineno}: FIGURE = FigureSpec(...) must have literal arguments"
        ) from exc
    try:
        return FigureSpec(*args, **kwargs)
    except TypeError as exc:
        raise ValueError(f"{path}:{call.lineno}: {exc}") from exc


def read_spec(path: Path) -> FigureSpec | None:
    """Return the spec of the script at ``path``, or None if it is not a figure.

    Raises:
        ValueError: if ``FIGURE`` is not a ``FigureSpec(...)`` call with literal arguments.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    functions, classes = set(), {}
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else []
        if any(isinstance(t, ast.Name) and t.id == "FIGURE" for t in targets):
            call = node.value
            callee = getattr(call, "func", None)
            name = getattr(callee, "id", None) or getattr(callee, "attr", None)
            if not isinstance(call, ast.Call) or name != "FigureSpec":
                raise ValueError(f"{path}:{node.lineno}: FIGURE must be a FigureSpec(...) call")
            return _literal_spec(path, call)
        if isinstance(node, ast.FunctionDef):
            functions.add(node.name)
        elif isinstance(node, ast.ClassDef):
            classes[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
    follows = {"run", "plot"} <= functions and "smoke" in classes.get("Config", set())
    if path.stem.startswith("fig") and follows:
        docstring = ast.get_docstring(tree) or ""
        title = docstring.strip().splitlines()[0] if docstring.strip() else path.stem
        return FigureSpec(name=path.stem, title=title)
    return None


def discover(directory: str | os.PathLike[str] | None = None) -> dict[str, FigureEntry]:
    """Return the figures of ``directory`` (default :func:`experiments_dir`), by name.

    Raises:
        ValueError: if two scripts claim the same name, or a ``FIGURE`` is malformed.
    """
    folder = experiments_dir(directory)
    found: dict[str, FigureEntry] = {}
    for path in sorted(folder.glob("*.py")):
        spec = read_spec(path)
        if spec is None:
            continue
        if spec.name in found:
            raise ValueError(
                f"figure name {spec.name!r} is claimed by {found[spec.name].path.name} and "
                f"{path.name}"
            )
        found[spec.name] = FigureEntry(spec, path)
    return found


def get_figure(name: str, directory: str | os.PathLike[str] | None = None) -> FigureEntry:
    """Return the figure called ``name``.

    Raises:
        ValueError: if there is none (the message lists the names there are).
    """
    figures = discover(directory)
    if name not in figures:
        raise ValueError(f"unknown figure {name!r}; known: {', '.join(figures) or 'none'}")
    return figures[name]


def default_out_dir(name: str, smoke: bool = False) -> Path:
    """The folder a figure run writes to when none is given: ``results/NAME``.

    A smoke run gets its own, ``results/NAME-smoke``, so that it never replaces the files of
    a full run (a figure name cannot contain ``-``, so no figure's folder is another's).
    """
    return Path("results") / (f"{name}-smoke" if smoke else name)


def _plain(value: Any) -> Any:
    """``json.dumps`` hook: NumPy values as numbers and lists, dataclasses as dicts, paths."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    if isinstance(value, Path):
        return str(value)
    if hasattr(value, "tolist"):  # NumPy scalars and arrays
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON-serialisable")


@dataclass(frozen=True)
class FigureRun:
    """What :func:`run_figure` did.

    Attributes:
        name: the figure.
        data: the JSON file written.
        files: the figure files ``plot`` wrote.
        run_seconds: wall time of ``run`` (s).
        load_average: 1-minute load average before and after ``run``.
    """

    name: str
    data: Path
    files: list[Path]
    run_seconds: float
    load_average: tuple[float, float]


def run_figure(
    entry: FigureEntry,
    out_dir: str | os.PathLike[str],
    smoke: bool = False,
    command: Sequence[str] | None = None,
    progress: bool | None = None,
) -> FigureRun:
    """Run a figure's ``run`` at its full (or smoke) size, save its data, draw it.

    Args:
        entry: from :func:`discover` or :func:`get_figure`.
        out_dir: folder for ``<name>.json`` and the figure files (created).
        smoke: run ``Config.smoke()`` instead of ``Config()``.
        command: the command line to record (default ``sys.argv``).
        progress: show the progress bars of the simulations (module docstring, "Progress");
            None leaves it to :data:`cilia_envs.stats.PROGRESS_ENV`.
    """
    from cilia_envs.run_info import package_versions, provenance
    from cilia_envs.stats import progress_default, progress_wanted

    module = entry.load()
    config = module.Config.smoke() if smoke else module.Config()
    plain_config = json.loads(json.dumps(config, default=_plain))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    load_before = os.getloadavg()[0]
    start = time.perf_counter()
    with progress_default(progress_wanted(progress)):
        results = module.run(config)
    seconds = time.perf_counter() - start
    load_after = os.getloadavg()[0]
    record = {
        "figure": entry.name,
        "title": entry.spec.title,
        "paper": entry.spec.paper,
        "smoke": smoke,
        "config": plain_config,
        "command": list(sys.argv if command is None else command),
        **provenance(plain_config),
        "versions": package_versions(),
        "cpu_count": os.cpu_count(),
        "load_average": [load_before, load_after],
        "run_seconds": seconds,
        "results": results,
    }
    data = out / f"{entry.name}.json"
    data.write_text(json.dumps(record, indent=1, default=_plain), encoding="utf-8")
    stored = json.loads(data.read_text(encoding="utf-8"))
    files = [Path(p) for p in module.plot(stored["results"], out)]
    return FigureRun(entry.name, data, files, seconds, (load_before, load_after))


def replot(
    entry: FigureEntry, data: str | os.PathLike[str], out_dir: str | os.PathLike[str]
) -> list[Path]:
    """Redraw a figure from the JSON a previous :func:`run_figure` wrote (no simulation)."""
    record: Mapping[str, Any] = json.loads(Path(data).read_text(encoding="utf-8"))
    if record.get("figure") != entry.name:
        raise ValueError(f"{data} holds figure {record.get('figure')!r}, not {entry.name!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [Path(p) for p in entry.load().plot(record["results"], out)]


def script_main(path: str, argv: Sequence[str] | None = None) -> int:
    """Command line of a figure script: ``python experiments/<stem>.py [--smoke] [--out DIR]``.

    ``--progress`` / ``--no-progress`` as for ``cilia-envs figure``. A script ends with ``raise
    SystemExit(script_main(__file__))``; it runs exactly what ``cilia-envs figure NAME`` runs.
    """
    import argparse

    from cilia_envs.cli._progress import add_progress_option, show_progress

    script = Path(path)
    spec = read_spec(script)
    if spec is None:
        raise ValueError(f"{script} does not follow the figure convention")
    entry = FigureEntry(spec, script)
    parser = argparse.ArgumentParser(prog=script.name, description=spec.title)
    parser.add_argument("--smoke", action="store_true", help="a few seconds, same code path")
    parser.add_argument(
        "--out", type=Path, default=None, help="output folder [results/NAME, or NAME-smoke]"
    )
    add_progress_option(parser, "the simulations")
    args = parser.parse_args(argv)
    out = args.out if args.out is not None else default_out_dir(spec.name, smoke=args.smoke)
    done = run_figure(entry, out, smoke=args.smoke, progress=show_progress(args.progress))
    report(done)
    return 0


def report(done: FigureRun) -> None:
    """Print what a run wrote and how long it took."""
    load = ", ".join(f"{x:.1f}" for x in done.load_average)
    print(
        f"{done.name}: run {done.run_seconds:.1f} s (load average {load}, {os.cpu_count()} cores)"
    )
    for path in (done.data, *done.files):
        print(f"  wrote {path}")
