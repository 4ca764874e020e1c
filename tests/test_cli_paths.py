"""The command line's file-system paths: one-line errors (exit 2), smoke runs' own folder.

Issue 27: a missing sweep config, an ``--out`` that is a file (or under one) or not writable,
a ``stats`` run too large for the memory and a ``--from-json`` file that is not JSON each end
in one line on stderr and exit status 2, before any simulation; a ``figure --smoke`` run
writes to ``results/NAME-smoke`` unless ``--out`` says otherwise.
"""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from cilia_envs.cli import main
from cilia_envs.figures import default_out_dir, script_main
from cilia_envs.stats import SceneConfig, check_memory, run_memory, simulate, warm_up

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "experiments"
#: Address space of a subprocess that is expected to refuse a huge run (guards the machine if
#: a regression made it allocate instead: it then fails with a MemoryError, not swapping).
ADDRESS_SPACE = 4 << 30


def cli(*argv: str, cwd: Path, limit_memory: bool = False) -> subprocess.CompletedProcess:
    """``python -m cilia_envs ARGV`` in ``cwd``, its output captured."""

    def limit() -> None:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))

    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "cilia_envs", *argv],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        preexec_fn=limit if limit_memory else None,
    )


def assert_one_line_error(res: subprocess.CompletedProcess, command: str, expected: str) -> None:
    """Exit status 2 and exactly one line on stderr: ``cilia-envs COMMAND: error: ...``."""
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr
    assert res.stderr.count("\n") == 1, res.stderr
    assert res.stderr.startswith(f"cilia-envs {command}: error: "), res.stderr
    assert expected in res.stderr, res.stderr


def test_a_missing_sweep_config_is_one_line(tmp_path):
    res = cli("sweep", "missing.yaml", cwd=tmp_path)
    assert_one_line_error(res, "sweep", "cannot read the sweep config missing.yaml: no such file")
    (tmp_path / "folder.yaml").mkdir()
    res = cli("sweep", "folder.yaml", cwd=tmp_path)
    assert_one_line_error(res, "sweep", "folder.yaml: it is a folder, not a file")
    assert not (tmp_path / "runs").exists()


SWEEP = "function: 'tests.sweep_points:cheap'\nseeds: 1\ngrid:\n  x: [1.0]\n"
OUT_COMMANDS = {
    "sweep": ["sweep", "tiny.yaml", "--workers", "1", "--no-progress"],
    "demo": ["demo", "--duration", "10", "--systems", "1"],
    "accuracy": ["accuracy", "track", "--smoke"],
}


@pytest.mark.parametrize("command", sorted(OUT_COMMANDS))
@pytest.mark.parametrize(
    ("out", "expected"),
    [("taken", "--out taken: it is a file, not a folder"), ("taken/sub", "taken is a file")],
)
def test_an_out_that_is_not_a_folder_is_one_line_before_any_run(tmp_path, command, out, expected):
    (tmp_path / "taken").write_text("a file, not a folder")
    (tmp_path / "tiny.yaml").write_text(SWEEP)
    res = cli(*OUT_COMMANDS[command], "--out", out, cwd=tmp_path)
    assert_one_line_error(res, command, expected)
    assert res.stdout == ""  # nothing ran
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken", "tiny.yaml"]


def test_the_default_sweep_folder_is_named_as_the_default(tmp_path):
    (tmp_path / "tiny.yaml").write_text(SWEEP)
    (tmp_path / "runs").write_text("")
    res = cli("sweep", "tiny.yaml", cwd=tmp_path)
    assert_one_line_error(res, "sweep", "the default --out runs/sweeps/tiny: runs is a file")


def test_accuracy_checkpoint_is_checked_as_an_output_folder(tmp_path):
    (tmp_path / "taken").write_text("")
    res = cli("accuracy", "track", "--smoke", "--checkpoint", "taken/runs", cwd=tmp_path)
    assert_one_line_error(res, "accuracy", "--checkpoint taken/runs: taken is a file")


@pytest.mark.parametrize("argv", [["demo"], ["accuracy", "track", "--smoke"]])
def test_an_unwritable_out_is_one_line(tmp_path, monkeypatch, capsys, argv):
    """``os.access`` says no (as it does for a non-root user in a read-only folder)."""
    import cilia_envs.cli.paths as paths

    real = os.access

    def access(path, mode):
        return "locked" not in str(path) and real(path, mode)

    monkeypatch.setattr(paths.os, "access", access)
    (tmp_path / "locked").mkdir()
    with pytest.raises(SystemExit) as info:
        main([*argv, "--out", str(tmp_path / "locked" / "new")])
    err = capsys.readouterr().err
    assert info.value.code == 2
    assert err.count("\n") == 1
    assert f"permission denied, this user cannot write in {tmp_path / 'locked'}" in err
    assert not (tmp_path / "locked" / "new").exists()


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root writes anywhere")
def test_a_read_only_folder_is_one_line_for_a_real_user(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    try:
        res = cli("demo", "--out", "locked/new", cwd=tmp_path)
    finally:
        locked.chmod(0o755)
    assert_one_line_error(res, "demo", "permission denied, this user cannot write in locked")


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="no /proc file system")
@pytest.mark.parametrize("command", sorted(OUT_COMMANDS))
def test_an_out_the_file_system_refuses_is_one_line_even_for_root(tmp_path, command):
    """/proc takes no new folder, whatever its permission bits and ``os.access`` say."""
    (tmp_path / "tiny.yaml").write_text(SWEEP)
    res = cli(*OUT_COMMANDS[command], "--out", "/proc/cilia", cwd=tmp_path)
    assert_one_line_error(
        res, command, "--out /proc/cilia: cannot be made: /proc refuses a new folder"
    )
    assert res.stdout == ""  # refused before the run


def test_the_write_probe_leaves_nothing_and_names_what_the_os_says(tmp_path, monkeypatch):
    import errno
    import tempfile

    from cilia_envs.cli.paths import check_output_folder

    check_output_folder(tmp_path / "new" / "deeper", "--out")
    check_output_folder(tmp_path, "--out")
    assert list(tmp_path.iterdir()) == []  # the probe folders are gone again

    def refuse(code):
        def mkdtemp(*args, **kwargs):
            raise OSError(code, os.strerror(code))

        return mkdtemp

    monkeypatch.setattr(tempfile, "mkdtemp", refuse(errno.ENOENT))
    with pytest.raises(ValueError, match=r"refuses a new folder \(its file system allows none"):
        check_output_folder(tmp_path / "new", "--out")
    monkeypatch.setattr(tempfile, "mkdtemp", refuse(errno.EACCES))
    denied = r"^--checkpoint \S+: cannot write in it \(permission denied\)$"
    with pytest.raises(ValueError, match=denied):
        check_output_folder(tmp_path, "--checkpoint")


def test_stats_too_large_for_the_memory_is_refused_before_allocating(tmp_path):
    res = cli("stats", "--duration", "1e12", cwd=tmp_path, limit_memory=True)
    assert_one_line_error(res, "stats", "this run would need about 1.22 PB of memory")
    assert "--duration 1e+12 / --sample-every 0.1 = 1e+13 samples" in res.stderr
    assert "50% of this machine's" in res.stderr
    assert "of physical memory); shorten --duration, raise --sample-every or lower" in res.stderr


def test_the_memory_estimate_is_what_a_run_allocates():
    """Two chunks joined (the peak); the arena's 7 record columns were checked the same way."""
    import tracemalloc

    config = SceneConfig(scene="track", design="square5", duration=1100.0, systems=2)
    warm_up(config)  # compiled (or loaded) before: the measured run allocates only arrays
    tracemalloc.start()
    try:
        simulate(config)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert 0.95 * peak <= run_memory(config) <= 1.05 * peak, peak
    assert check_memory(config) == run_memory(config)


def test_figure_from_json_that_is_not_json_names_the_file_and_the_place(tmp_path):
    (tmp_path / "broken.json").write_text('{"figure": "fig2_regimes",\n  results: []}\n')
    res = cli(
        "figure",
        "fig2_regimes",
        "--experiments",
        str(EXPERIMENTS),
        "--from-json",
        "broken.json",
        cwd=tmp_path,
    )
    assert_one_line_error(
        res,
        "figure",
        "--from-json broken.json: not a JSON file (line 2, column 3: Expecting property name "
        "enclosed in double quotes)",
    )
    res = cli(
        "figure",
        "fig2_regimes",
        "--experiments",
        str(EXPERIMENTS),
        "--from-json",
        "none.json",
        cwd=tmp_path,
    )
    assert_one_line_error(res, "figure", "--from-json none.json: cannot read it: no such file")
    assert not (tmp_path / "results").exists()


FAKE = '''
"""A fake figure for the smoke-folder tests."""
from dataclasses import dataclass
from pathlib import Path

from cilia_envs.figures import FigureSpec

FIGURE = FigureSpec(name="fake_smoke", title="Fake")


@dataclass(frozen=True)
class Config:
    n: int = 5

    @classmethod
    def smoke(cls):
        return cls(n=2)


def run(config):
    return {"values": list(range(config.n))}


def plot(results, out_dir):
    path = Path(out_dir) / "fake.txt"
    path.write_text(",".join(str(v) for v in results["values"]))
    return [path]
'''


def test_a_smoke_figure_run_has_its_own_default_folder(tmp_path, monkeypatch, capsys):
    folder = tmp_path / "figs_smoke_folder"
    folder.mkdir()
    script = folder / "fig_fake.py"
    script.write_text(textwrap.dedent(FAKE))
    monkeypatch.chdir(tmp_path)
    figure = ["figure", "fake_smoke", "--experiments", str(folder)]
    assert main(figure) == 0
    full = tmp_path / "results" / "fake_smoke"
    assert (full / "fake.txt").read_text() == "0,1,2,3,4"
    before = (full / "fake_smoke.json").read_bytes()

    assert main([*figure, "--smoke"]) == 0
    smoke = tmp_path / "results" / "fake_smoke-smoke"
    assert (full / "fake_smoke.json").read_bytes() == before  # the full run is untouched
    assert (full / "fake.txt").read_text() == "0,1,2,3,4"
    assert json.loads((smoke / "fake_smoke.json").read_text())["smoke"] is True
    assert (smoke / "fake.txt").read_text() == "0,1"
    assert default_out_dir("fake_smoke", smoke=True) == Path("results", "fake_smoke-smoke")

    # redrawing a smoke run's JSON goes to the smoke folder too; --out is respected
    (smoke / "fake.txt").unlink()
    assert main([*figure, "--from-json", str(smoke / "fake_smoke.json")]) == 0
    assert (smoke / "fake.txt").read_text() == "0,1"
    assert (full / "fake.txt").read_text() == "0,1,2,3,4"
    assert main([*figure, "--smoke", "--out", "mine"]) == 0
    assert (tmp_path / "mine" / "fake.txt").read_text() == "0,1"

    # the script's own command line follows the same rule
    (smoke / "fake.txt").unlink()
    assert script_main(str(script), ["--smoke"]) == 0
    assert (smoke / "fake.txt").read_text() == "0,1"
    assert (full / "fake.txt").read_text() == "0,1,2,3,4"
    assert "wrote" in capsys.readouterr().out
