import json
import math
from dataclasses import dataclass, field

import pytest

from cilia_envs.accuracy.checkpoint import RunRequest, checkpointed_run, load_run, save_run
from cilia_envs.accuracy.scenes import Run
from cilia_envs.accuracy.study import StudySize, run_study


@dataclass
class CountingScene:
    """A scene whose value is a function of its inputs; it counts how often it really ran."""

    name: str = "counting"
    offset: float = 0.0
    schemes: dict = field(default_factory=lambda: {"euler": 1.0})
    observables: tuple = ("x",)
    categorical: tuple = ()
    calls: int = 0

    def parameters(self) -> dict:
        return {"offset": self.offset}

    def run(self, scheme, dt, systems, duration, seed):
        self.calls += 1
        values = [self.offset + dt + seed + i for i in range(systems)]
        values[0] = math.nan  # a group that does not define the observable
        return Run({"x": values}, {"x": sum(values[1:])}, {}, 0.5)


def test_a_saved_run_reads_back_equal_nan_included(tmp_path):
    run = Run({"x": [1.0, math.nan]}, {"x": None, "y": 2.5}, {"regime": ["a", "b"]}, math.nan)
    save_run(tmp_path / "r.json", run)
    back = load_run(tmp_path / "r.json")
    assert back.groups["x"][0] == 1.0
    assert math.isnan(back.groups["x"][1])
    assert back.pooled == {"x": None, "y": 2.5}
    assert back.labels == {"regime": ["a", "b"]}
    assert math.isnan(back.wall_seconds)
    assert not back.diverged
    diverged = Run({}, {}, {}, math.nan, diverged=True, message="NaN at step 7")
    save_run(tmp_path / "d.json", diverged)
    assert load_run(tmp_path / "d.json").message == "NaN at step 7"
    assert not list(tmp_path.glob("*.tmp"))  # written under a temporary name, then renamed
    assert load_run(tmp_path / "missing.json") is None


def test_a_second_call_loads_instead_of_running(tmp_path):
    scene = CountingScene()
    first, loaded = checkpointed_run(RunRequest(scene, "euler", 0.01, 3, 10.0, 4), tmp_path)
    assert not loaded
    assert scene.calls == 1
    again, loaded = checkpointed_run(RunRequest(scene, "euler", 0.01, 3, 10.0, 4), tmp_path)
    assert loaded
    assert scene.calls == 1
    assert again.groups["x"][1:] == first.groups["x"][1:] == [4.01 + 1, 4.01 + 2]
    # any input that decides the result makes a new run
    checkpointed_run(RunRequest(scene, "euler", 0.01, 3, 10.0, 5), tmp_path)
    checkpointed_run(RunRequest(scene, "euler", 0.005, 3, 10.0, 4), tmp_path)
    checkpointed_run(RunRequest(CountingScene(offset=1.0), "euler", 0.01, 3, 10.0, 4), tmp_path)
    assert scene.calls == 3
    assert len(list(tmp_path.glob("counting-euler-*.json"))) == 4
    # without a directory nothing is kept
    checkpointed_run(RunRequest(scene, "euler", 0.01, 3, 10.0, 4), None)
    assert scene.calls == 4


def test_the_digest_depends_on_every_input():
    scene = CountingScene()
    base = ("euler", 0.01, 3, 10.0, 4)
    digests = {RunRequest(scene, *base).digest()}
    for i, changed in enumerate(("heun", 0.02, 4, 20.0, 5)):
        args = list(base)
        args[i] = changed
        digests.add(RunRequest(scene, *args).digest())
    digests.add(RunRequest(CountingScene(offset=2.0), *base).digest())
    assert len(digests) == 7


def test_an_unreadable_file_is_an_error_that_names_it(tmp_path):
    scene = CountingScene()
    path = RunRequest(scene, "euler", 0.01, 3, 10.0, 4).path(tmp_path)
    path.write_text("{not json")
    with pytest.raises(ValueError, match=r"counting-euler-dt0\.01-.*delete it"):
        checkpointed_run(RunRequest(scene, "euler", 0.01, 3, 10.0, 4), tmp_path)
    path.write_text(json.dumps({"format": 99}))
    with pytest.raises(ValueError, match="format 99"):
        load_run(path)


def test_a_study_started_again_loads_its_finished_runs(tmp_path):
    scene = CountingScene()
    size = StudySize((0.02, 0.01, 0.005), systems=3, duration=10.0)
    first = run_study(scene, size, checkpoint=tmp_path)
    assert scene.calls == 3
    second = run_study(scene, size, checkpoint=tmp_path)
    assert scene.calls == 3
    assert second == first
