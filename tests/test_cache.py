"""The compiled-kernel cache lives in a per-user folder, never in the package's own folder."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import cilia_envs
from cilia_envs._cache import numba_cache_dir

PACKAGE = Path(cilia_envs.__file__).parent

# Import a submodule first (the package __init__ still runs before it) and compile a kernel.
COMPILE = (
    "{prelude}import numpy as np\n"
    "from cilia_envs.physics.boundaries import ring_force\n"
    "q = np.array([1.0, 0.0]); r = np.array([0.0, 1.0])\n"
    "print(ring_force(0.5, 0.5, q, r, 1.0, 1.0, 0.9, 1.01, False, False))\n"
)


def _cache_files(folder: Path, since: float) -> list[Path]:
    return [p for p in folder.rglob("*.nb[ic]") if p.stat().st_mtime >= since]


@pytest.mark.parametrize("prelude", ["", "import numba\n"], ids=["package-first", "numba-first"])
def test_kernels_cache_under_xdg_cache_home(tmp_path, prelude):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    start = time.time() - 1.0
    subprocess.run(
        [sys.executable, "-c", COMPILE.format(prelude=prelude)],
        env=env,
        check=True,
        capture_output=True,
        text=True,
    )
    landed = _cache_files(tmp_path / "cilia-envs" / "numba", start)
    assert any("boundaries" in p.name for p in landed), sorted(tmp_path.rglob("*"))
    assert _cache_files(PACKAGE, start) == []


@pytest.mark.parametrize("prelude", ["", "import numba; "], ids=["package-first", "numba-first"])
def test_a_users_numba_cache_dir_is_split_by_the_source_fingerprint(tmp_path, prelude):
    from cilia_envs._cache import source_fingerprint

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "mine"), XDG_CACHE_HOME=str(tmp_path))
    code = f"{prelude}import os, numba, cilia_envs; print(os.environ['NUMBA_CACHE_DIR']); "
    code += "print(numba.config.CACHE_DIR)"
    res = subprocess.run(
        [sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True
    )
    expected = str(tmp_path / "mine" / source_fingerprint())
    assert res.stdout.split() == [expected, expected]
    # a child that inherits the variable keeps its parent's folder instead of nesting another
    env["NUMBA_CACHE_DIR"] = expected
    res = subprocess.run(
        [sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True
    )
    assert res.stdout.split() == [expected, expected]


def test_platform_default_without_xdg(monkeypatch):
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    expected = {"win32": None, "darwin": Path.home() / "Library" / "Caches"}.get(
        sys.platform, Path.home() / ".cache"
    )
    if expected is not None:
        assert numba_cache_dir() == expected / "cilia-envs" / "numba"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/path")  # ignored, as the XDG spec says
    assert numba_cache_dir().is_absolute()


def test_an_edited_source_gets_a_fresh_cache_folder(tmp_path):
    from cilia_envs import _cache

    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "a.py").write_text("x = 1\n")
    fake = pkg / "_cache.py"
    fake.write_text("")
    original = _cache.__file__
    try:
        _cache.__file__ = str(fake)
        before = _cache.source_fingerprint()
        assert _cache.source_fingerprint() == before  # stable while nothing changes
        (pkg / "a.py").write_text("x = 22\n")
        assert _cache.source_fingerprint() != before
    finally:
        _cache.__file__ = original


STEP_REWARDS = (
    "import gymnasium as gym, numpy as np, cilia_envs\n"
    "assert cilia_envs.__file__.startswith({root!r}), cilia_envs.__file__\n"
    "env = gym.make('CiliaWalker1D-v0', gamma_cost=0.0, init='aligned')\n"
    "env.reset(seed=0)\n"
    "a = np.array([0.0], np.float32)\n"
    "print(repr(sum(float(env.step(a)[1]) for _ in range(20))))\n"
)


def test_an_edited_task_rule_is_compiled_afresh_in_a_users_numba_cache_dir(tmp_path):
    """An edit of a task rule is seen with the user's own cache folder.

    The issue-25 hazard: the env step inlines task_rules.py's rule into a named copy of a template
    of another file, and numba keys its cache on the template's file alone.
    """
    import shutil

    root = tmp_path / "copy"
    shutil.copytree(PACKAGE, root / "cilia_envs", ignore=shutil.ignore_patterns("__pycache__"))
    env = dict(os.environ, PYTHONPATH=str(root), NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    code = STEP_REWARDS.format(root=str(root))

    def rewards() -> float:
        done = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=tmp_path
        )
        assert done.returncode == 0, done.stderr
        return float(done.stdout.strip().splitlines()[-1])

    before = rewards()
    assert before != 0.0
    rules = root / "cilia_envs" / "envs" / "task_rules.py"
    rule = "    reward = target * dx / x_max\n"
    assert rule in rules.read_text()
    rules.write_text(rules.read_text().replace(rule, "    reward = 100.0 * target * dx / x_max\n"))
    assert rewards() == pytest.approx(100.0 * before, rel=1e-9)
