"""The documentation site's sources agree with each other (cheap checks, no mkdocs needed).

``mkdocs build --strict`` (in ``.ci/run``) checks links and references fully; these catch in the
default suite what a docs edit most often breaks: a page left out of the nav, an image that is
not there, a figure missing from the gallery, an API page naming a module that does not exist.
"""

import importlib.util
import re
from pathlib import Path

import pytest
import yaml

import cilia_envs

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
#: ``[text](target)`` and ``![alt](target)``, target without a scheme (external links are left out).
LINK = re.compile(r"(!?)\[[^\]]*\]\((?![a-z]+:)([^)\s#]+)(?:#[^)]*)?\)")


def nav_pages(entries: list) -> list[str]:
    """The page paths of a mkdocs ``nav`` (nested lists of ``{title: path or list}``)."""
    pages = []
    for entry in entries:
        value = next(iter(entry.values())) if isinstance(entry, dict) else entry
        pages += nav_pages(value) if isinstance(value, list) else [value]
    return pages


def links(page: Path) -> list[tuple[bool, str]]:
    """``(is_image, target)`` of each relative link in ``page``, code blocks and spans left out."""
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    text = re.sub(r"`[^`\n]*`", "", text)
    return [(bang == "!", target) for bang, target in LINK.findall(text)]


NAV = nav_pages(yaml.safe_load((ROOT / "mkdocs.yml").read_text())["nav"])
PAGES = sorted(DOCS.rglob("*.md"))


def test_the_link_pattern_finds_pages_and_images_but_not_code_or_urls(tmp_path):
    page = tmp_path / "p.md"
    page.write_text(
        "[a](x.md#part) ![b](figures/y.png) [c](https://e.org/z.md) `[d](code.md)`\n"
        "```\n[e](block.md)\n```\n"
    )
    assert links(page) == [(False, "x.md"), (True, "figures/y.png")]


def test_every_page_is_in_the_nav_and_every_nav_entry_is_a_page():
    on_disk = {p.relative_to(DOCS).as_posix() for p in PAGES}
    assert set(NAV) == on_disk
    assert len(NAV) == len(set(NAV)), "a page is listed twice in the nav"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(DOCS).as_posix())
def test_relative_links_and_images_exist(page):
    missing = [t for _, t in links(page) if not (page.parent / t).resolve().is_file()]
    assert missing == [], f"{page.relative_to(ROOT)} links to missing files"


def test_every_figure_is_in_the_gallery():
    shown = {(DOCS / target).resolve() for image, target in links(DOCS / "gallery.md") if image}
    figures = set((DOCS / "figures").resolve().glob("*.png"))
    assert sorted(p.name for p in figures - shown) == []


def test_api_pages_name_modules_that_exist():
    names = [
        name
        for page in sorted((DOCS / "api").glob("*.md"))
        for name in re.findall(r"^::: ([\w.]+)", page.read_text(), flags=re.M)
    ]
    assert names, "no mkdocstrings directive found"
    assert [n for n in names if importlib.util.find_spec(n) is None] == []


# --- docs/sphinx_roles.py: the docstrings' Sphinx roles as links --------------------------------
def sphinx_roles():
    """The extension module, loaded from its file (it lives beside the pages, not in a package)."""
    pytest.importorskip("griffe")  # installed with the docs extra
    spec = importlib.util.spec_from_file_location("sphinx_roles", DOCS / "sphinx_roles.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_roles_become_cross_references_or_code():
    convert = sphinx_roles().convert
    paths = {"Design": "pkg.designs.Design", "run": "pkg.run", ".kernels.rhs": "pkg.kernels.rhs"}
    text = (
        ":class:`~pkg.designs.Design`, :class:`Design`, :py:func:`run()`, "
        ":func:`.kernels.rhs`, :class:`numpy.ndarray`; ``:literal:`` stays"
    )
    assert convert(text, lambda t: paths.get(t, t if t.startswith("pkg.") else None)) == (
        "[`Design`][pkg.designs.Design], [`Design`][pkg.designs.Design], [`run`][pkg.run], "
        "[`kernels.rhs`][pkg.kernels.rhs], `numpy.ndarray`; ``:literal:`` stays"
    )


def test_roles_resolve_in_the_scope_of_the_documented_object(tmp_path):
    griffe = pytest.importorskip("griffe")
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text('"""See :mod:`.sub` and :func:`pkg.sub.nowhere`."""\n')
    (pkg / "base.py").write_text(
        '"""Base."""\n\n\nclass Base:\n    """Base."""\n\n'
        '    def draw(self):\n        """Draw."""\n'
    )
    (pkg / "sub.py").write_text(
        '"""Uses :class:`Base`, :func:`helper`, :func:`_private`, :class:`numpy.ndarray`."""\n\n'
        "import numpy\n\nfrom pkg.base import Base\n\n\n"
        'def helper():\n    """See :class:`~pkg.base.Base` and :meth:`unknown`."""\n\n\n'
        'def _private():\n    """Private."""\n\n\n'
        'class Child(Base):\n    """Draws with :meth:`draw`."""\n'
    )
    extensions = griffe.load_extensions(str(DOCS / "sphinx_roles.py"))
    loaded = griffe.load("pkg", search_paths=[str(tmp_path)], extensions=extensions)
    assert loaded.docstring.value == (
        "See [`sub`][pkg.sub] and [`pkg.sub.nowhere`][pkg.sub.nowhere]."  # kept: strict fails
    )
    sub = loaded["sub"]
    assert sub.docstring.value == (
        "Uses [`Base`][pkg.base.Base], [`helper`][pkg.sub.helper], `_private`, `numpy.ndarray`."
    )
    assert sub["helper"].docstring.value == "See [`Base`][pkg.base.Base] and `unknown`."
    assert sub["Child"].docstring.value == "Draws with [`draw`][pkg.base.Base.draw]."


def test_roles_on_pages_link_full_paths_only_and_leave_code_blocks():
    page = (
        ":class:`~cilia_envs.physics.designs.Design` of :class:`Walker1DConfig`\n"
        "```\n:class:`cilia_envs.kept`\n```\nshown as text: `` :func:`cilia_envs.kept` ``\n"
    )
    assert sphinx_roles().on_page_markdown(page) == (
        "[`Design`][cilia_envs.physics.designs.Design] of `Walker1DConfig`\n"
        "```\n:class:`cilia_envs.kept`\n```\nshown as text: `` :func:`cilia_envs.kept` ``\n"
    )


def _page_builders():
    """``docs/build_env_pages.py`` and ``docs/build_swarm_pages.py`` as modules."""
    import sys

    sys.path.insert(0, str(DOCS))
    try:
        import build_env_pages
        import build_swarm_pages
    finally:
        sys.path.remove(str(DOCS))
    return build_env_pages, build_swarm_pages


@pytest.mark.parametrize("env_id", cilia_envs.ENV_IDS)
def test_env_pages_are_their_env_docstrings(env_id):
    env_pages, _ = _page_builders()
    page = DOCS / "envs" / f"{env_id}.md"
    assert page.read_text() == env_pages.page_text(env_id), (
        f"{page.relative_to(ROOT)} is out of date: PYTHONPATH=. python docs/build_env_pages.py "
        "(or build_swarm_pages.py) rewrites it from the docstring"
    )


def test_the_swarm_v0_section_is_its_docstring():
    _, swarm_pages = _page_builders()
    assert swarm_pages.SWARM_PAGE.read_text() == swarm_pages.swarm_page_text(), (
        "docs/swarm.md's swarm_v0 section is out of date: PYTHONPATH=. python "
        "docs/build_swarm_pages.py rewrites it from "
        "cilia_envs.envs.swarm_env.SwarmParallelEnv's docstring"
    )
