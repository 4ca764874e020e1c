import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from cilia_envs.cli import main
from cilia_envs.figures import (
    EXPERIMENTS_ENV,
    FigureSpec,
    discover,
    experiments_dir,
    get_figure,
    read_spec,
    replot,
    run_figure,
    script_main,
)
from cilia_envs.stats import PROGRESS_ENV, progress_default, progress_wanted

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
OURS = {
    "fig2_regimes",
    "fig4_isotropic",
    "fig5_designs",
    "figS7H_S8H",
    "figS9_arena",
    "figS10_peaks",
    "figS11_designs_vs_gamma",
}
FIGURES = sorted(discover(EXPERIMENTS))

FAKE = '''
"""A fake figure for the registry's tests."""
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cilia_envs.figures import FigureSpec

{spec}


@dataclass(frozen=True)
class Config:
    n: int = 5

    @classmethod
    def smoke(cls):
        return cls(n=2)


def run(config):
    return {{"values": np.arange(config.n)}}


def plot(results, out_dir):
    path = Path(out_dir) / "fake.txt"
    path.write_text(",".join(str(v) for v in results["values"]))
    return [path]
'''


FAKE_SPEC = "FIGURE = FigureSpec(name='fake', title='Fake')"


def write_fake(folder: Path, stem: str, spec: str = "") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{stem}.py"
    path.write_text(textwrap.dedent(FAKE.format(spec=spec)))
    return path


def test_list_prints_every_figure_name_first(capsys):
    assert main(["figure", "--list", "--experiments", str(EXPERIMENTS)]) == 0
    lines = capsys.readouterr().out.splitlines()
    names = [line.split()[0] for line in lines]
    assert set(names) >= OURS
    # every fig*.py script (ours, and the others' by the file-stem convention) is listed
    assert {p.stem for p in EXPERIMENTS.glob("fig*.py")} <= set(names)
    assert len(names) == len(set(names))


@pytest.mark.parametrize("name", FIGURES)
def test_figure_smoke_run_writes_data_and_figures(name, tmp_path):
    done = run_figure(get_figure(name, EXPERIMENTS), tmp_path, smoke=True, command=["test"])
    record = json.loads(done.data.read_text())
    assert record["figure"] == name
    assert record["smoke"] is True
    assert record["results"]
    assert record["run_seconds"] == pytest.approx(done.run_seconds)
    suffixes = {p.suffix for p in done.files}
    assert {".png", ".pdf"} <= suffixes
    for path in done.files:
        assert path.parent == tmp_path
        assert path.stat().st_size > 1000


def test_our_figures_name_themselves_after_their_file():
    for name in OURS:
        entry = get_figure(name, EXPERIMENTS)
        assert entry.path.stem == name
        assert entry.spec.paper


def test_figure_spec_literal_and_file_stem_conventions(tmp_path):
    folder = tmp_path / "figs_conventions"
    write_fake(
        folder, "fig9_named", 'FIGURE = FigureSpec(name="ninth", title="Nine", paper="Fig 9")'
    )
    write_fake(folder, "fig8_unnamed")  # no FIGURE: listed by its stem and docstring
    (folder / "helper.py").write_text("def run(config):\n    return {}\n")
    found = discover(folder)
    assert sorted(found) == ["fig8_unnamed", "ninth"]
    assert found["ninth"].spec == FigureSpec("ninth", "Nine", "Fig 9")
    assert found["fig8_unnamed"].spec.title == "A fake figure for the registry's tests."
    assert found["ninth"].describe().startswith("ninth  [Fig 9] Nine")


def test_malformed_and_duplicate_specs_are_errors(tmp_path):
    folder = tmp_path / "figs_bad"
    bad = write_fake(folder, "fig1", "FIGURE = FigureSpec(name=str(1), title='x')")
    with pytest.raises(ValueError, match="literal arguments"):
        read_spec(bad)
    bad.write_text("FIGURE = dict(name='x')\n")
    with pytest.raises(ValueError, match="FigureSpec"):
        read_spec(bad)
    bad.write_text("FIGURE = FigureSpec(name='no spaces allowed', title='x')\n")
    with pytest.raises(ValueError, match="figure name"):
        read_spec(bad)
    bad.unlink()
    write_fake(folder, "fig2", "FIGURE = FigureSpec(name='same', title='a')")
    write_fake(folder, "fig3", "FIGURE = FigureSpec(name='same', title='b')")
    with pytest.raises(ValueError, match=r"claimed by fig2\.py and fig3\.py"):
        discover(folder)


def test_run_replot_and_script_entry_point(tmp_path, capsys):
    folder = tmp_path / "figs_run"
    path = write_fake(folder, "fig7", "FIGURE = FigureSpec(name='fake', title='Fake')")
    entry = get_figure("fake", folder)
    done = run_figure(entry, tmp_path / "out", smoke=True, command=["x"])
    record = json.loads(done.data.read_text())
    assert record["config"] == {"n": 2}
    assert record["results"] == {"values": [0, 1]}
    assert record["command"] == ["x"]
    assert done.files[0].read_text() == "0,1"
    redrawn = replot(entry, done.data, tmp_path / "again")
    assert redrawn[0].read_text() == "0,1"
    assert script_main(str(path), ["--out", str(tmp_path / "script")]) == 0
    assert (tmp_path / "script" / "fake.txt").read_text() == "0,1,2,3,4"
    assert "wrote" in capsys.readouterr().out


def test_unknown_figure_and_missing_name_are_command_line_errors(capsys):
    with pytest.raises(SystemExit):
        main(["figure", "no_such_figure", "--experiments", str(EXPERIMENTS)])
    assert "known: fig2_regimes" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["figure", "--experiments", str(EXPERIMENTS)])


def test_experiments_folder_resolution(tmp_path, monkeypatch):
    monkeypatch.delenv(EXPERIMENTS_ENV, raising=False)
    assert experiments_dir(tmp_path) == tmp_path
    monkeypatch.setenv(EXPERIMENTS_ENV, str(tmp_path))
    assert experiments_dir() == tmp_path
    monkeypatch.setenv(EXPERIMENTS_ENV, str(tmp_path / "missing"))
    with pytest.raises(FileNotFoundError, match=EXPERIMENTS_ENV):
        experiments_dir()
    monkeypatch.delenv(EXPERIMENTS_ENV)
    nested = tmp_path / "repo" / "docs"
    nested.mkdir(parents=True)
    (tmp_path / "repo" / "experiments").mkdir()
    monkeypatch.chdir(nested)
    assert experiments_dir() == tmp_path / "repo" / "experiments"


SIMULATING = '''
"""A fake figure that runs one short scene through cilia_envs.stats."""
from dataclasses import dataclass
from pathlib import Path

from cilia_envs.figures import FigureSpec
from cilia_envs.stats import SceneConfig, simulate

FIGURE = FigureSpec(name="simulating", title="Simulating")


@dataclass(frozen=True)
class Config:
    duration: float = 3000.0

    @classmethod
    def smoke(cls):
        return cls(duration=2000.0)


def run(config):
    records, _, _ = simulate(SceneConfig(scene="track", design="square5", duration=config.duration))
    return {"samples": records.t.size}


def plot(results, out_dir):
    path = Path(out_dir) / "simulating.txt"
    path.write_text(str(results["samples"]))
    return [path]
'''


@pytest.fixture
def simulating(tmp_path):
    folder = tmp_path / "figs_simulating"
    folder.mkdir()
    (folder / "simulating.py").write_text(SIMULATING)
    return folder


def test_a_figure_shows_the_bars_of_its_simulations_when_asked_and_not_in_a_pipe(
    simulating, tmp_path, capsys, monkeypatch
):
    monkeypatch.delenv(PROGRESS_ENV, raising=False)
    argv = ["figure", "simulating", "--smoke", "--experiments", str(simulating)]
    assert main([*argv, "--out", str(tmp_path / "a"), "--progress"]) == 0
    assert re.search(r"track square5: 100%.*\| 2/2 ", capsys.readouterr().err)
    assert main([*argv, "--out", str(tmp_path / "b")]) == 0  # stderr is no terminal here
    assert capsys.readouterr().err == ""
    assert main([*argv, "--out", str(tmp_path / "c"), "--no-progress"]) == 0
    assert capsys.readouterr().err == ""
    assert PROGRESS_ENV not in os.environ  # the choice does not outlive the run


def test_progress_default_reaches_processes_started_inside_and_is_restored(monkeypatch):
    monkeypatch.delenv(PROGRESS_ENV, raising=False)
    code = f"import os; print(os.environ.get({PROGRESS_ENV!r}))"
    with progress_default(True):
        assert progress_wanted(None)
        assert not progress_wanted(False)
        child = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        assert child.stdout.strip() == "1"
        with progress_default(False):
            assert not progress_wanted(None)
        assert progress_wanted(None)
    assert PROGRESS_ENV not in os.environ


def test_the_figure_json_cites_the_version_commit_and_the_config_fingerprint(tmp_path):
    import cilia_envs
    from cilia_envs.run_info import config_fingerprint, git_commit

    entry = get_figure("fake", write_fake(tmp_path / "figs_cite", "fig7", FAKE_SPEC).parent)
    smoke = json.loads(run_figure(entry, tmp_path / "s", smoke=True).data.read_text())
    full = json.loads(run_figure(entry, tmp_path / "f").data.read_text())
    for record in (smoke, full):
        assert record["cilia_envs_version"] == cilia_envs.__version__
        assert record["git_commit"] == git_commit()
        assert record["config_fingerprint"] == config_fingerprint(record["config"])
    assert smoke["config"] == {"n": 2}
    assert full["config"] == {"n": 5}
    assert smoke["config_fingerprint"] != full["config_fingerprint"]


def test_the_walker_runs_of_the_figures_show_a_bar_when_asked(capsys, monkeypatch):
    from cilia_envs.figures.common import run_walkers

    monkeypatch.delenv(PROGRESS_ENV, raising=False)
    runs = run_walkers("track", "square5", [2.0, 3.0], 1, 1.0, transient_s=0.5, progress=True)
    assert runs.records.x.shape[0] == 2
    assert re.search(r"track square5, 2 Gamma x 1: 100%", capsys.readouterr().err)
    run_walkers("track", "square5", [2.0], 1, 1.0, transient_s=0.5)  # None: the environment's
    assert capsys.readouterr().err == ""
