"""The import graph goes one way: no module imports from a layer above its own.

Layers, bottom up (``docs/development.md``, "Layers"):

0. the package root (``cilia_envs/__init__.py``: registrations by string), ``errors``, ``_cache``,
   ``run_info``, ``validation``;
1. ``physics`` and ``analysis``, which do not import each other;
2. ``envs`` (the swarm's core, interval and envs included) and ``rendering``;
3. ``swarm_v0`` (PettingZoo's entry module), ``stats``, ``sweep``, ``schedules``, ``accuracy``;
4. ``figures``, ``cli`` (and ``__main__``);
5. ``agents`` and ``experiments``.

Every ``import`` and ``from ... import`` is read with :mod:`ast`, at module level and inside
functions (and under ``if TYPE_CHECKING:``) alike, relative imports resolved against the
importing module's package.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Module-name prefix -> layer; the longest matching prefix wins.
LAYERS = {
    "cilia_envs": 0,
    "cilia_envs.errors": 0,
    "cilia_envs._cache": 0,
    "cilia_envs.run_info": 0,
    "cilia_envs.validation": 0,
    "cilia_envs.physics": 1,
    "cilia_envs.analysis": 1,
    "cilia_envs.envs": 2,
    "cilia_envs.rendering": 2,
    "cilia_envs.swarm_v0": 3,
    "cilia_envs.stats": 3,
    "cilia_envs.sweep": 3,
    "cilia_envs.schedules": 3,
    "cilia_envs.accuracy": 3,
    "cilia_envs.figures": 4,
    "cilia_envs.cli": 4,
    "cilia_envs.__main__": 4,
    "agents": 5,
    "experiments": 5,
}
#: Pairs of one layer that must not import each other.
INDEPENDENT = (("cilia_envs.physics", "cilia_envs.analysis"),)
PACKAGES = ("cilia_envs", "agents", "experiments")


def _matches(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


def layer_of(module: str) -> tuple[str, int] | None:
    """``(prefix, layer)`` of a project module, or None for a third-party one."""
    hits = [p for p in LAYERS if _matches(module, p)]
    if not hits:
        return None
    prefix = max(hits, key=len)
    return prefix, LAYERS[prefix]


def module_name(path: Path, root: Path) -> str:
    """Dotted name of a source file under ``root`` (``pkg/__init__.py`` -> ``pkg``)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(path: Path, root: Path) -> list[tuple[int, str]]:
    """``(line, module)`` for every import in the file.

    ``from a import b`` gives ``a.b`` when ``a/b`` is a module or package under ``root``,
    else ``a``.
    """
    name = module_name(path, root)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                as_path = root.joinpath(*sub.split("."))
                is_module = as_path.with_suffix(".py").exists() or as_path.is_dir()
                found.append((node.lineno, sub if is_module else base))
    return found


def violations(root: Path, packages: tuple[str, ...] = PACKAGES) -> list[str]:
    """Every import of a layer above the importer's, or across an independent pair."""
    problems = []
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            importer = module_name(path, root)
            own = layer_of(importer)
            if own is None:
                continue
            for line, target in imported_modules(path, root):
                theirs = layer_of(target)
                if theirs is None:
                    continue
                where = f"{path.relative_to(root)}:{line}: {importer} imports {target}"
                if theirs[1] > own[1]:
                    problems.append(f"{where} (layer {theirs[1]} above {own[1]})")
                for a, b in INDEPENDENT:
                    for x, y in ((a, b), (b, a)):
                        if _matches(importer, x) and _matches(target, y):
                            problems.append(f"{where} ({x} and {y} are independent)")
    return problems


def test_no_module_imports_from_a_layer_above_its_own():
    """The project's import graph respects the layers of the module docstring."""
    assert violations(ROOT) == []


def test_every_project_module_has_a_layer():
    """A new top-level module or package gets a layer here before it lands."""
    unplaced = [
        module_name(p, ROOT)
        for package in PACKAGES
        for p in (ROOT / package).rglob("*.py")
        if layer_of(module_name(p, ROOT)) in (None, ("cilia_envs", 0))
        and module_name(p, ROOT) != "cilia_envs"
    ]
    assert unplaced == []


@pytest.mark.parametrize(
    ("path", "source", "expected"),
    [
        ("cilia_envs/physics/bad.py", "def f():\n    from cilia_envs.envs import core\n", 1),
        ("cilia_envs/physics/bad.py", "from cilia_envs.analysis.modes import Mode\n", 1),
        ("cilia_envs/analysis/bad.py", "import cilia_envs.physics.designs\n", 1),
        ("cilia_envs/envs/bad.py", "from ..stats import mode_statistics\n", 1),
        ("cilia_envs/envs/bad.py", "from . import core\nfrom ..physics import designs\n", 0),
        ("cilia_envs/stats.py", "from agents import train\nimport numpy\n", 1),
        ("agents/bad.py", "from cilia_envs.cli import main\n", 0),
    ],
)
def test_the_check_finds_an_upward_import(tmp_path, path, source, expected):
    """On a synthetic tree: upward and cross imports are found, downward ones pass."""
    for package in ("cilia_envs/physics", "cilia_envs/analysis", "cilia_envs/envs", "agents"):
        (tmp_path / package).mkdir(parents=True, exist_ok=True)
        (tmp_path / package / "__init__.py").write_text("")
    for module in ("cilia_envs/envs/interface.py", "cilia_envs/stats.py", "cilia_envs/cli.py"):
        (tmp_path / module).touch()
    (tmp_path / "cilia_envs/physics/designs.py").touch()
    (tmp_path / path).write_text(source)
    assert len(violations(tmp_path, ("cilia_envs", "agents"))) == expected


def import_cycles(root: Path, package: str) -> list[list[str]]:
    """The import circles among ``package``'s modules (every import, lazy ones included).

    Each circle is listed once, as the modules of one strongly connected component of the
    import graph (Tarjan's algorithm), sorted.
    """
    graph: dict[str, set[str]] = {}
    for path in sorted((root / package).rglob("*.py")):
        importer = module_name(path, root)
        graph[importer] = {
            target for _, target in imported_modules(path, root) if _matches(target, package)
        }
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for target in graph.get(node, ()):
            if target not in graph:
                continue
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                component.append(member)
                if member == node:
                    break
            if len(component) > 1 or node in graph[node]:
                cycles.append(sorted(component))

    for node in graph:
        if node not in index:
            visit(node)
    return cycles


def test_the_cycle_finder_finds_a_lazy_circle(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from pkg import b\n")
    (pkg / "b.py").write_text("def f():\n    from pkg.c import x\n")
    (pkg / "c.py").write_text("import pkg.a\nx = 1\n")
    (pkg / "d.py").write_text("from pkg import a\n")
    assert import_cycles(tmp_path, "pkg") == [["pkg.a", "pkg.b", "pkg.c"]]


@pytest.mark.parametrize("package", ["agents", "cilia_envs"])
def test_no_import_circle(package):
    """agents/ is a library with thin scripts over it: no module reaches back to its importer."""
    assert import_cycles(ROOT, package) == []
