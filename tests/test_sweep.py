import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from cilia_envs.cli import COMMANDS
from cilia_envs.cli import sweep as sweep_cli
from cilia_envs.errors import DependencyNotInstalled, OutputLocked
from cilia_envs.sweep import (
    LOCK_FILE,
    SweepConfig,
    check_points,
    evaluate_point,
    load_results,
    lock_folder,
    run_sweep,
)

TESTS = Path(__file__).resolve().parent
CHEAP = "tests.sweep_points:cheap"


def grid_config(tmp_path, xs=(1.0, 2.0, 3.0), seeds=(0, 1), **fixed):
    return SweepConfig(
        function=CHEAP,
        seeds=seeds,
        fixed={"y": 2.0, "log": str(tmp_path / "calls.log"), **fixed},
        grid={"x": list(xs)},
    )


def calls(tmp_path):
    """The (x, seed) of every call of the point function, from its log."""
    path = tmp_path / "calls.log"
    lines = path.read_text().splitlines() if path.exists() else []
    return [(float(x), int(seed)) for x, _, seed, _ in (line.split(",") for line in lines)]


def results_by_id(out):
    return {record["point_id"]: record["result"] for record in load_results(out)}


def test_grid_expands_to_the_cartesian_product_times_the_seeds():
    config = SweepConfig.from_mapping(
        {"function": CHEAP, "seeds": 2, "grid": {"x": [1, 2, 3], "y": ["a", "b"]}}
    )
    points = config.expand()
    assert len(points) == 12
    assert [p.kwargs for p in points[:3]] == [
        {"x": 1, "y": "a", "seed": 0},
        {"x": 1, "y": "a", "seed": 1},
        {"x": 1, "y": "b", "seed": 0},
    ]
    assert len({p.point_id for p in points}) == 12


def test_points_list_and_fixed_parameters():
    config = SweepConfig.from_mapping(
        {"function": CHEAP, "seeds": [5], "fixed": {"y": 3}, "points": [{"x": 1}, {"x": 4}]}
    )
    assert [p.kwargs for p in config.expand()] == [
        {"y": 3, "x": 1, "seed": 5},
        {"y": 3, "x": 4, "seed": 5},
    ]


def test_hashes_do_not_depend_on_key_order_and_follow_the_function():
    a = SweepConfig.from_mapping({"function": CHEAP, "seeds": [0], "grid": {"x": [1], "y": [2]}})
    b = SweepConfig.from_mapping({"grid": {"y": [2], "x": [1]}, "seeds": [0], "function": CHEAP})
    assert a.expand()[0].point_id == b.expand()[0].point_id
    c = SweepConfig.from_mapping(
        {"function": "m:other", "seeds": [0], "grid": {"x": [1], "y": [2]}}
    )
    assert c.expand()[0].point_id != a.expand()[0].point_id
    assert a.config_hash != c.config_hash
    assert SweepConfig.from_mapping(a.to_mapping()) == a


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"function": CHEAP, "seeds": [0], "grid": {"x": [1]}, "grdi": {}}, "unknown .* grdi"),
        ({"function": CHEAP, "grid": {"x": [1]}}, "needs 'seeds'"),
        ({"function": "no_colon", "seeds": [0], "grid": {"x": [1]}}, "module:callable"),
        ({"function": CHEAP, "seeds": [0]}, "exactly one of 'grid' and 'points'"),
        ({"function": CHEAP, "seeds": [0], "grid": {"x": [1]}, "points": [{}]}, "exactly one"),
        ({"function": CHEAP, "seeds": [0], "grid": {"x": 1}}, "grid.x must be a non-empty list"),
        ({"function": CHEAP, "seeds": [0], "grid": {"seed": [1]}}, "'seed' is set by"),
        ({"function": CHEAP, "seeds": [0], "grid": {"x-y": [1]}}, "not a Python identifier"),
        ({"function": CHEAP, "seeds": [-1], "grid": {"x": [1]}}, "non-negative integers"),
        ({"function": CHEAP, "seeds": [0, 0], "grid": {"x": [1]}}, "distinct"),
        ({"function": CHEAP, "seeds": 0, "grid": {"x": [1]}}, "count must be >= 1"),
        ({"function": CHEAP, "seeds": [0], "grid": {"x": [1, 1]}}, "same point twice"),
        ({"function": CHEAP, "seeds": [0], "fixed": {"x": 1}, "grid": {"x": [1]}}, "both fixed"),
        ({"function": CHEAP, "seeds": [0], "points": [3]}, r"points\[0\] must be a map"),
        ({"function": CHEAP, "seeds": [0], "grid": {"x": [float("nan")]}}, "plain numbers"),
    ],
)
def test_invalid_configs_say_what_is_wrong(data, message):
    with pytest.raises(ValueError, match=message):
        SweepConfig.from_mapping(data)


def test_yaml_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("function: [unclosed\n")
    with pytest.raises(ValueError, match=r"bad\.yaml: not valid YAML"):
        SweepConfig.from_yaml(path)


def test_a_sweep_writes_every_point_once_and_a_rerun_recomputes_nothing(tmp_path):
    config = grid_config(tmp_path)
    out = tmp_path / "out"
    report = run_sweep(config, out, workers=2, progress=False)
    assert (report.total, report.skipped, report.completed, report.failed) == (6, 0, 6, ())
    records = load_results(out)
    assert len(records) == 6
    for record in records:
        x, seed = record["params"]["x"], record["seed"]
        assert record["result"]["value"] == x * 2.0 + seed
        assert record["result"]["draw"] == np.random.default_rng(seed).random()
        assert record["result"]["array"] == [0.0, x, 2 * x]
        assert record["config_hash"] == config.config_hash
        assert record["versions"]["numpy"] == np.__version__
        assert record["fixed"]["y"] == 2.0
        assert record["elapsed_s"] >= 0
    assert (out / f"manifest-{config.config_hash}.json").exists()
    assert sorted(calls(tmp_path)) == sorted((x, s) for x in (1.0, 2.0, 3.0) for s in (0, 1))

    again = run_sweep(config, out, workers=2, progress=False)
    assert (again.skipped, again.completed) == (6, 0)
    assert len(calls(tmp_path)) == 6

    extended = grid_config(tmp_path, xs=(1.0, 2.0, 3.0, 4.0))  # reuses the shared points
    assert run_sweep(extended, out, workers=2, progress=False).completed == 2
    assert len(calls(tmp_path)) == 8


def test_every_point_record_cites_the_version_commit_and_a_fingerprint_of_its_call(tmp_path):
    import cilia_envs
    from cilia_envs.run_info import config_fingerprint, git_commit

    config = grid_config(tmp_path, xs=(1.0, 2.0), seeds=(0,))
    run_sweep(config, tmp_path / "out", workers=1, progress=False)
    records = load_results(tmp_path / "out")
    assert len(records) == 2
    for record in records:
        call = {"function": CHEAP, "kwargs": {**record["fixed"], **record["params"], "seed": 0}}
        assert record["cilia_envs_version"] == cilia_envs.__version__
        assert record["git_commit"] == git_commit()
        assert record["config_fingerprint"] == config_fingerprint(call)
    assert records[0]["config_fingerprint"] != records[1]["config_fingerprint"]  # x differs
    same = evaluate_point(CHEAP, {"x": 1.0, "y": 2.0})
    assert (
        same["config_fingerprint"]
        == evaluate_point(CHEAP, {"y": 2.0, "x": 1.0})["config_fingerprint"]
    )
    assert (
        same["config_fingerprint"]
        != evaluate_point(CHEAP, {"x": 1.0, "y": 3.0})["config_fingerprint"]
    )


def test_failed_points_are_recorded_and_retried_without_recomputing_the_others(tmp_path):
    flag = tmp_path / "fail"
    flag.touch()
    config = grid_config(tmp_path, fail_on=2.0, flag=str(flag))
    out = tmp_path / "out"
    first = run_sweep(config, out, workers=1, progress=False)
    assert (first.completed, len(first.failed)) == (4, 2)
    failures = [json.loads(p.read_text()) for p in (out / "failed").glob("*.json")]
    assert all("point x=2.0 fails on purpose" in f["error"] for f in failures)
    assert {f["params"]["x"] for f in failures} == {2.0}

    flag.unlink()
    second = run_sweep(config, out, workers=1, progress=False)
    assert (second.skipped, second.completed, second.failed) == (4, 2, ())
    assert not list((out / "failed").glob("*.json"))
    assert sorted(calls(tmp_path)).count((1.0, 0)) == 1  # finished points ran once
    assert sorted(calls(tmp_path)).count((2.0, 0)) == 2  # the failed one ran again


def test_a_killed_sweep_resumes_without_recomputing_or_losing_finished_points(tmp_path):
    config = grid_config(tmp_path, xs=tuple(float(x) for x in range(1, 9)), seeds=(0,), delay=0.3)
    config_path = tmp_path / "sweep.yaml"
    config_path.write_text(yaml.safe_dump(config.to_mapping()))
    out = tmp_path / "out"
    code = (
        "import sys\n"
        "from cilia_envs.sweep import SweepConfig, run_sweep\n"
        "run_sweep(SweepConfig.from_yaml(sys.argv[1]), sys.argv[2], workers=1, progress=False)\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS.parent), str(TESTS)])}
    process = subprocess.Popen(
        [sys.executable, "-c", code, str(config_path), str(out)],
        env=env,
        start_new_session=True,  # its own process group: the kill reaches its workers too
    )
    deadline = time.monotonic() + 120
    try:
        while len(list((out / "points").glob("*.json"))) < 2:
            assert process.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline, "the sweep wrote no points in 120 s"
            time.sleep(0.05)
    finally:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
    finished = {p.name: p.read_bytes() for p in (out / "points").glob("*.json")}
    assert 2 <= len(finished) < 8
    finished_x = {json.loads(data)["params"]["x"] for data in finished.values()}

    report = run_sweep(config, out, workers=2, progress=False)
    assert (report.skipped, report.completed) == (len(finished), 8 - len(finished))
    for name, data in finished.items():
        assert (out / "points" / name).read_bytes() == data
    log = calls(tmp_path)
    assert all(log.count((x, 0)) == 1 for x in finished_x)
    assert {x for x, _ in log} == {float(x) for x in range(1, 9)}
    assert sorted(r["value"] for r in results_by_id(out).values()) == [2.0 * x for x in range(1, 9)]


def test_a_point_function_must_return_a_dict(tmp_path):
    config = SweepConfig(function="tests.sweep_points:not_a_dict", seeds=(0,), grid={"x": [1]})
    report = run_sweep(config, tmp_path, workers=1, progress=False)
    assert len(report.failed) == 1
    error = json.loads(next((tmp_path / "failed").glob("*.json")).read_text())["error"]
    assert "must return a dict, got list" in error


def test_an_unimportable_function_fails_before_any_worker_starts(tmp_path):
    config = SweepConfig(function="tests.sweep_points:missing", seeds=(0,), grid={"x": [1]})
    with pytest.raises(ValueError, match="has no callable 'missing'"):
        run_sweep(config, tmp_path, progress=False)
    with pytest.raises(ValueError, match="workers must be an integer >= 1"):
        run_sweep(grid_config(tmp_path), tmp_path, workers=0, progress=False)


def test_dask_missing_raises_dependency_not_installed(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # makes `import distributed` fail
    with pytest.raises(DependencyNotInstalled, match=r"cilia-envs\[distributed\]"):
        run_sweep(grid_config(tmp_path), tmp_path / "out", dask="local", progress=False)


def test_a_dask_local_cluster_gives_the_process_pool_results(tmp_path):
    pytest.importorskip("distributed")
    config = grid_config(tmp_path, xs=(1.0, 2.0), seeds=(0, 1))
    run_sweep(config, tmp_path / "pool", workers=2, progress=False)
    report = run_sweep(config, tmp_path / "dask", workers=2, dask="local", progress=False)
    assert (report.completed, report.failed) == (4, ())
    assert results_by_id(tmp_path / "dask") == results_by_id(tmp_path / "pool")


def test_cli_runs_a_sweep_from_yaml_and_reports_failures(tmp_path, capsys):
    assert "sweep" in COMMANDS
    parser = argparse.ArgumentParser()
    sweep_cli.register(parser.add_subparsers())
    config_path = tmp_path / "tiny.yaml"
    config_path.write_text(
        f"function: {CHEAP}\nseeds: 1\nfixed: {{fail_on: 2}}\ngrid:\n  x: [1, 2]\n"
    )
    args = parser.parse_args(
        ["sweep", str(config_path), "--out", str(tmp_path / "o"), "--workers", "1", "--no-progress"]
    )
    assert args.func(args) == 1
    captured = capsys.readouterr()
    assert "2 points, 0 already done, 1 computed, 1 failed" in captured.out
    assert "rerun the command to retry" in captured.err
    assert len(load_results(tmp_path / "o")) == 1


SCENE = "cilia_envs.stats:scene_statistics"
DOCS = TESTS.parent / "docs"


@pytest.mark.parametrize(
    ("grid", "message"),
    [
        (
            {"noize": [0.1, 0.2]},
            r"2 of 2 sweep points are invalid.*unknown option\(s\) \['noize'\]",
        ),
        (
            {"design": ["square5", "sqare5"]},
            r"1 of 2 .*unknown design 'sqare5'; allowed: .*square5",
        ),
    ],
)
def test_a_typo_in_a_scene_point_stops_the_sweep_before_any_point_runs(tmp_path, grid, message):
    config = SweepConfig(function=SCENE, seeds=(0, 1), fixed={"duration": 10.0}, grid=grid)
    with pytest.raises(ValueError, match=message):
        run_sweep(config, tmp_path / "out", workers=1, progress=False)
    assert not list((tmp_path / "out").rglob("*.json"))


def test_points_of_a_plain_function_are_checked_against_its_signature(tmp_path):
    config = SweepConfig(
        function=CHEAP,
        seeds=(0,),
        fixed={"log": str(tmp_path / "calls.log")},
        grid={"x": [1.0], "z": [2.0]},
    )
    with pytest.raises(ValueError, match="unexpected keyword argument 'z'"):
        run_sweep(config, tmp_path / "out", workers=1, progress=False)
    assert calls(tmp_path) == []


def test_the_docs_example_is_the_file_and_runs_at_smoke_size(tmp_path):
    example = DOCS / "sweeps" / "example.yaml"
    assert f"```yaml\n{example.read_text()}```" in (DOCS / "sweeps.md").read_text()
    config = SweepConfig.from_yaml(example)
    assert len(config.expand()) == 32
    check_points(config)  # every one of the 32 points is valid
    first, last = (dict(config.expand()[i].params) for i in (0, -1))
    smoke = SweepConfig(
        function=config.function,
        seeds=config.seeds[:1],
        fixed={**config.fixed, "duration": 20.0, "transient": 0.0},
        points=[first, last],
    )
    report = run_sweep(smoke, tmp_path / "out", workers=1, progress=False)
    assert (report.completed, report.failed) == (2, ())
    assert all(r["result"]["integration_steps"] > 0 for r in load_results(tmp_path / "out"))


def _children(pid: int) -> set[int]:
    """Live (not zombie) processes whose parent is ``pid`` (Linux ``/proc``)."""
    found = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            found.add(int(stat.parent.name))
    return found


def _alive(pids: set[int]) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            alive.add(pid)
    return alive


def _start_cli_sweep(tmp_path, n_points=8):
    config = grid_config(
        tmp_path, xs=tuple(float(x) for x in range(1, n_points + 1)), seeds=(0,), delay=1.0
    )
    config_path = tmp_path / "sweep.yaml"
    config_path.write_text(yaml.safe_dump(config.to_mapping()))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS.parent), str(TESTS)])}
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "cilia_envs",
            "sweep",
            str(config_path),
            "--out",
            str(out),
            "--workers",
            "2",
            "--no-progress",
        ],
        env=env,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    deadline = time.monotonic() + 120
    while len(list((out / "points").glob("*.json"))) < 2 or len(_children(process.pid)) < 2:
        assert process.poll() is None, "the sweep ended before the signal"
        assert time.monotonic() < deadline, "the sweep wrote no points in 120 s"
        time.sleep(0.05)
    return process, out


def _wait_gone(pids: set[int], seconds: float) -> set[int]:
    deadline = time.monotonic() + seconds
    while _alive(pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    return _alive(pids)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_sigterm_or_sigint_stops_the_workers_and_keeps_the_finished_points(tmp_path, signum):
    process, out = _start_cli_sweep(tmp_path)
    workers = _children(process.pid)
    try:
        process.send_signal(signum)  # the sweep process only, not its group
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert process.returncode == 128 + signum
    assert "rerun the command to resume" in err
    assert _wait_gone(workers, 10.0) == set()
    finished = list((out / "points").glob("*.json"))
    assert 2 <= len(finished) < 8
    assert all(json.loads(p.read_text())["result"]["value"] > 0 for p in finished)
    assert not list((out / "failed").glob("*.json"))  # an interrupted point is not a failure
    report = run_sweep(
        SweepConfig.from_yaml(tmp_path / "sweep.yaml"), out, workers=2, progress=False
    )
    assert (report.skipped, report.completed) == (len(finished), 8 - len(finished))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_exit_by_themselves_after_sigkill_of_the_sweep_process(tmp_path):
    process, _ = _start_cli_sweep(tmp_path)
    workers = _children(process.pid)
    process.kill()  # the sweep process only: its workers are orphaned
    process.wait()
    try:
        assert _wait_gone(workers, 10.0) == set()
    finally:
        for pid in _alive(workers):
            os.kill(pid, signal.SIGKILL)


def _cli_sweep(config_path, out):
    return [
        sys.executable,
        "-m",
        "cilia_envs",
        "sweep",
        str(config_path),
        "--out",
        str(out),
        "--workers",
        "1",
        "--no-progress",
    ]


def test_a_second_sweep_on_the_same_folder_exits_2_naming_the_holder(tmp_path):
    config = grid_config(tmp_path, xs=(1.0,), seeds=(0,), delay=30.0)
    config_path = tmp_path / "sweep.yaml"
    config_path.write_text(yaml.safe_dump(config.to_mapping()))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS.parent), str(TESTS)])}
    first = subprocess.Popen(_cli_sweep(config_path, out), env=env, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while len(calls(tmp_path)) < 1:  # the first sweep holds the lock and computes
            assert first.poll() is None, "the first sweep ended early"
            assert time.monotonic() < deadline, "the first sweep started no point in 60 s"
            time.sleep(0.05)
        second = subprocess.run(
            _cli_sweep(config_path, out), env=env, capture_output=True, text=True, timeout=60
        )
        holder = json.loads((out / LOCK_FILE).read_text())
        assert second.returncode == 2, second.stderr
        assert second.stderr.count("\n") == 1, second.stderr
        assert "Traceback" not in second.stderr
        assert second.stderr.startswith(f"cilia-envs sweep: error: {out} is in use by another")
        named = f"(PID {first.pid} on {holder['host']}, started {holder['started']})"
        assert named in second.stderr
        assert holder["pid"] == first.pid
        assert len(calls(tmp_path)) == 1  # the second computed nothing
        first.kill()  # a crash of the holder (its workers die with it) releases the lock
        first.wait()
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
            first.wait()
    quick = grid_config(tmp_path, xs=(1.0,), seeds=(0,))
    assert run_sweep(quick, out, workers=1, progress=False).completed == 1


def test_the_lock_is_held_for_the_run_and_released_after_it(tmp_path):
    with lock_folder(tmp_path) as path:
        assert json.loads(path.read_text())["pid"] == os.getpid()
        with pytest.raises(OutputLocked, match=rf"PID {os.getpid()} on .*, started 20"):
            run_sweep(grid_config(tmp_path), tmp_path, workers=1, progress=False)
        assert not (tmp_path / "points").exists()  # nothing was written
    assert path.read_text() == ""  # a finished holder leaves no details behind
    assert run_sweep(grid_config(tmp_path), tmp_path, workers=1, progress=False).completed == 6
    with lock_folder(tmp_path):  # and the sweep let it go
        pass


@pytest.mark.parametrize("umask", [0o022, 0o002])
def test_result_files_get_the_mode_the_umask_gives(tmp_path, umask):
    out = tmp_path / "out"
    old = os.umask(umask)
    try:
        report = run_sweep(
            grid_config(tmp_path, xs=(1.0, 2.0), seeds=(0,), fail_on=2.0),
            out,
            workers=1,
            progress=False,
        )
    finally:
        os.umask(old)
    assert (report.completed, len(report.failed)) == (1, 1)
    files = [*out.glob("manifest-*.json"), *out.glob("*/*.json"), out / LOCK_FILE]
    assert len(files) == 4
    for path in files:
        assert path.stat().st_mode & 0o777 == 0o666 & ~umask, path
