"""cilia_envs/run_info.py: one record of versions, machine and commit for every result writer."""

import importlib.metadata
import re

import numpy as np

import cilia_envs
from cilia_envs import run_info


def test_versions_name_the_package_python_and_each_dependency():
    versions = run_info.package_versions(("numpy", "no-such-package-xyz"))
    assert versions["cilia_envs"] == cilia_envs.__version__
    assert versions["numpy"] == importlib.metadata.version("numpy") == np.__version__
    assert versions["no-such-package-xyz"] is None
    assert re.fullmatch(r"3\.\d+\.\d+", versions["python"])


def test_the_version_is_pyprojects_and_the_changelog_has_its_section():
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    declared = tomllib.loads((root / "pyproject.toml").read_text())["project"]["version"]
    assert cilia_envs.__version__ == declared  # single-sourced through the installed metadata
    assert f"## {declared}" in (root / "CHANGELOG.md").read_text()


def test_the_commit_is_this_checkouts_head_or_none():
    commit = run_info.git_commit()
    assert commit is None or re.fullmatch(r"[0-9a-f]{40}", commit)
    short = run_info.git_commit(short=True)
    assert (commit is None) == (short is None)
    if commit:
        assert commit.startswith(short)


def test_machine_records_the_cpus_and_the_threads():
    import numba

    info = run_info.machine()
    assert info["cpus"] >= 1
    assert info["numba_threads"] == numba.get_num_threads()
    assert info["load_average"] is None or len(info["load_average"]) == 3


def test_sweeps_and_training_runs_record_the_same_versions():
    from agents import train
    from cilia_envs import sweep

    point = sweep.evaluate_point("tests.sweep_points:cheap", {"x": 1.0})
    assert point["versions"] == run_info.package_versions()
    recorded = train.versions()
    assert recorded["git_commit"] == run_info.git_commit()
    assert recorded["cilia_envs"] == cilia_envs.__version__


def test_write_record_adds_the_commit_machine_and_versions(tmp_path):
    import json

    path = run_info.write_record(tmp_path / "deep" / "out.json", rows=[1, 2], where=tmp_path)
    saved = json.loads(path.read_text())
    assert saved["rows"] == [1, 2]
    assert saved["where"] == str(tmp_path)  # what JSON cannot encode is written as str
    assert saved["git_commit"] == run_info.git_commit()
    assert saved["versions"] == run_info.package_versions()
    assert saved["machine"]["cpus"] == run_info.machine()["cpus"]


def test_the_fingerprint_ignores_key_order_and_sees_every_value():
    a = {"env_id": "CiliaWalker2D-v0", "kwargs": {"gamma_max": 6.0, "levels": (0, 1.5)}}
    b = {"kwargs": {"levels": [0, 1.5], "gamma_max": 6.0}, "env_id": "CiliaWalker2D-v0"}
    assert run_info.config_fingerprint(a) == run_info.config_fingerprint(b)
    changed = {**a, "kwargs": {"gamma_max": 6.0, "levels": (0, 1.6)}}
    assert run_info.config_fingerprint(changed) != run_info.config_fingerprint(a)
    assert run_info.config_fingerprint(np.arange(3)) == run_info.config_fingerprint([0, 1, 2])
    assert re.fullmatch(r"[0-9a-f]{16}", run_info.config_fingerprint(a))


def test_provenance_cites_the_version_the_commit_and_the_fingerprint():
    cited = run_info.provenance({"x": 1})
    assert cited == {
        "cilia_envs_version": cilia_envs.__version__,
        "git_commit": run_info.git_commit(),
        "config_fingerprint": run_info.config_fingerprint({"x": 1}),
    }


def test_machine_does_not_start_numbas_thread_pool():
    """Starting the pool would fix its wait policy before the kernels could choose it."""
    import subprocess
    import sys

    code = (
        "from cilia_envs import run_info\n"
        "from numba.np.ufunc import parallel\n"
        "threads = run_info.machine()['numba_threads']\n"
        "import numba\n"
        "print(parallel._is_initialized, threads == numba.config.NUMBA_NUM_THREADS)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "True"]
