import io
import json
import math
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace

import numpy as np
import pytest

from cilia_envs.analysis.modes import classify_2d, mode_fractions
from cilia_envs.analysis.switching import switching_events
from cilia_envs.cli import main
from cilia_envs.physics.active_solid import vortex_rotation_rate
from cilia_envs.stats import (
    SceneConfig,
    SceneInterrupted,
    classify_rows,
    contacts_begun,
    scene_statistics,
    simulate,
    summarize,
)
from tests.processes import default_sigint


def test_stats_json_has_the_documented_keys(capsys):
    code = main(
        [
            "stats",
            "--scene",
            "arena",
            "--design",
            "square5",
            "--arena-radius",
            "10",
            "--duration",
            "200",
            "--transient",
            "10",
            "--systems",
            "2",
            "--init",
            "aligned",
            "--json",
        ]
    )
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    for key in (
        "v0",
        "omega0",
        "mode_fractions",
        "switches_per_1000",
        "integration_steps",
        "wall_seconds",
        "trapped_fraction",
        "mode_definition",
    ):
        assert key in out
    assert "enter 0.5, leave 0.25" in out["mode_definition"]
    assert "shorter than 1 time units" in out["mode_definition"]
    assert out["integration_steps"] == 2 * round(210 / 0.01)
    assert out["mode_fractions"]["translation"] > 0.9  # an aligned start translates
    assert 0.6 < out["v0"] <= 1.0  # |V| <= |mean n_i| <= 1 away from the wall
    assert out["trapped_fraction"] is None
    assert out["contact_fraction"] > 0


def test_vortex_start_spins_just_below_the_noiseless_vortex_rate():
    out = scene_statistics(
        scene="arena",
        design="square10",
        noise=0.05,
        duration=300.0,
        transient=20.0,
        init="vortex",
        systems=1,
    )
    assert out["mode_fractions"]["rotation_ccw"] == pytest.approx(1.0)
    # weak noise disorders the vortex a little: just below the noiseless rate
    assert 0.9 * out["omega_vortex"] < out["omega0"][-1] <= out["omega_vortex"]
    assert out["switches"] == 0


def test_noiseless_vortex_peak_is_the_vortex_rate():
    # the bin-quantised parabola reported 0.2256 here (the rate sits on a bin edge of the
    # stats range); the KDE refinement finds the rate itself
    out = scene_statistics(
        scene="arena", design="square10", noise=0.0, duration=100.0, transient=50.0, init="vortex"
    )
    assert out["omega0"] == [pytest.approx(out["omega_vortex"], rel=1e-6)]


def test_text_output_names_the_mode_definition(capsys):
    code = main(
        [
            "stats",
            "--scene",
            "track",
            "--design",
            "square5",
            "--duration",
            "20",
            "--transient",
            "1",
            "--min-dwell",
            "2.5",
        ]
    )
    assert code == 0
    lines = [x for x in capsys.readouterr().out.splitlines() if "mode_definition" in x]
    assert len(lines) == 1
    assert "enter 0.5, leave 0.25; runs shorter than 2.5 time units" in lines[0]
    assert "|V_x| / 1" in lines[0]


def test_track_reports_trapped_weight_and_second_moment():
    out = scene_statistics(
        scene="track-bidirectional",
        design="square5",
        inertia=0.5,
        noise=1e-3,
        duration=300.0,
        track_length=12.0,
    )
    assert 0.0 <= out["trapped_fraction"] <= 1.0
    # small inertia: the solid ends pressed against a wall (the trapped regime)
    assert out["trapped_fraction"] > 0.5
    assert out["vx2"] < 0.5


def test_bad_options_are_reported(capsys):
    with pytest.raises(SystemExit):
        main(["stats", "--scene", "moon"])
    assert "invalid choice" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["stats", "--noise", "-1"])
    assert "noise" in capsys.readouterr().err
    with pytest.raises(TypeError, match="unknown"):
        scene_statistics(nosie=0.1)
    with pytest.raises(ValueError, match="duration"):
        SceneConfig(duration=0.0)


def _refused_before_simulating(monkeypatch, capsys, argv: list[str]) -> str:
    """The one line ``main(argv)`` ends in; asserts exit 2 and that nothing was simulated."""
    import cilia_envs.stats

    def never(*args, **kwargs):
        raise AssertionError("simulated a refused scene")

    monkeypatch.setattr(cilia_envs.stats, "scene_statistics", never)
    monkeypatch.setattr(cilia_envs.stats, "simulate", never)
    with pytest.raises(SystemExit) as info:
        main(argv)
    err = capsys.readouterr().err
    assert info.value.code == 2
    assert err.count("\n") == 1, err
    assert err.startswith("cilia-envs stats: error: ")
    return err


def test_a_negative_transient_is_refused_before_simulating(monkeypatch, capsys):
    err = _refused_before_simulating(monkeypatch, capsys, ["stats", "--transient", "-5"])
    assert "transient must be a finite number >= 0, got -5.0" in err


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--track-length", "-10"], "track_length must be a finite number > 0, got -10.0"),
        (["--scene", "track", "--track-length", "0"], "track_length must be a finite number > 0"),
        (["--scene", "track", "--arena-radius", "-1"], "arena_radius must be a finite number > 0"),
    ],
)
def test_a_length_that_is_not_positive_is_refused_whatever_the_scene(
    monkeypatch, capsys, argv, expected
):
    assert expected in _refused_before_simulating(monkeypatch, capsys, ["stats", *argv])


def test_scene_config_refuses_lengths_that_are_not_positive():
    for name in ("track_length", "arena_radius"):
        for value in (-10.0, 0.0, math.nan):
            with pytest.raises(ValueError, match=f"{name} must be a finite number > 0"):
                SceneConfig(**{name: value})


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--scene", "cube"], "argument --scene: invalid choice: 'cube'"),
        (["--systems", "two"], "argument --systems: invalid int value: 'two'"),
    ],
)
def test_a_refused_option_value_has_a_short_usage_above_its_line(capsys, argv, expected):
    # argparse's own usage lists every field's option: 14 lines above the one that matters
    with pytest.raises(SystemExit) as info:
        main(["stats", *argv])
    usage, line = capsys.readouterr().err.splitlines()
    assert info.value.code == 2
    assert usage == "usage: cilia-envs stats [options]"
    assert line.startswith(f"cilia-envs stats: error: {expected}")


# --- several walkers per arena ----------------------------------------------------------------
def test_stats_walkers_option_pools_statistics_per_walker(capsys):
    code = main(
        [
            "stats",
            "--design",
            "square5",
            "--arena-radius",
            "14",
            "--walkers",
            "3",
            "--systems",
            "2",
            "--duration",
            "200",
            "--transient",
            "10",
            "--init",
            "aligned",
            "--json",
        ]
    )
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["config"]["walkers"] == 3
    assert out["integration_steps"] == 2 * 3 * round(210 / 0.01)  # walker-steps
    # rates are per walker: count / (6 walkers x 200 time units) per 1000
    assert out["switches_per_1000"] == pytest.approx(1000.0 * out["switches"] / (6 * 200.0))
    assert out["contacts_per_1000"] > 0  # aligned walkers run into the wall and each other


def test_pooled_modes_are_those_of_each_walker_classified_alone():
    config = SceneConfig(
        design="square5", arena_radius=14.0, walkers=3, systems=2, duration=300.0, transient=10.0
    )
    rec, seconds, steps = simulate(config)
    assert rec.speed.shape == (6, round(300 / 0.1))
    out = summarize(config, rec, seconds, steps)
    omega_ref = vortex_rotation_rate("square5", config.tau_n)
    per_walker = [
        classify_2d(rec.speed[r], rec.omega[r], 1.0, omega_ref, min_dwell=10) for r in range(6)
    ]
    for mine, theirs in zip(per_walker, classify_rows(config, rec), strict=True):
        np.testing.assert_array_equal(mine, theirs)
    assert out["mode_fractions"] == mode_fractions(np.concatenate(per_walker))
    assert out["switches"] == sum(len(switching_events(m, rec.t)) for m in per_walker)


def test_contacts_begun_counts_rising_edges_only():
    # a table (rows: walkers, columns: samples); fmt: skip keeps its columns aligned
    contact = np.array([[True, True, False, True, True, False, True],
                        [False, False, False, False, False, False, False]])  # fmt: skip
    assert contacts_begun(contact) == 2  # the contact under way at the start is not counted


def test_walkers_option_is_validated():
    with pytest.raises(ValueError, match="walkers"):
        SceneConfig(walkers=0)
    with pytest.raises(ValueError, match="arena"):
        SceneConfig(scene="track", walkers=2)
    with pytest.raises(ValueError, match="do not fit"):
        scene_statistics(design="square10", arena_radius=15.0, walkers=4, duration=1.0)


# --- Ctrl-C: partial statistics, one line, exit 130 (issue 27) -------------------------------
SMALL_ARENA = ["--design", "square5", "--arena-radius", "10", "--transient", "10"]


def _stop_on_chunk(monkeypatch, chunk: int) -> None:
    """Make the engine's ``chunk``-th recording call (1-based) end in a Ctrl-C.

    The one-step call of :func:`~cilia_envs.stats.warm_up` is not counted.
    """
    from cilia_envs.physics.active_solid import ActiveSolid

    real = ActiveSolid.advance
    calls = {"recording": 0}

    def advance(self, state, n_steps, *args, **kwargs):
        if kwargs.get("record_every") and n_steps > 1:
            calls["recording"] += 1
            if calls["recording"] == chunk:
                raise KeyboardInterrupt
        return real(self, state, n_steps, *args, **kwargs)

    monkeypatch.setattr(ActiveSolid, "advance", advance)


def test_an_interrupted_scene_keeps_the_statistics_of_the_chunks_done(monkeypatch):
    config = SceneConfig(design="square5", arena_radius=10.0, duration=5000.0, transient=10.0)
    shorter = replace(config, duration=2000.0)
    rec, _seconds, steps = simulate(shorter)
    _stop_on_chunk(monkeypatch, 3)  # two chunks of 1000 time units finish, the third is cut
    with pytest.raises(KeyboardInterrupt) as info:
        simulate(config)
    exc = info.value
    assert isinstance(exc, SceneInterrupted)
    assert exc.simulated == pytest.approx(2000.0)
    assert exc.records.speed.shape == (1, round(2000 / 0.1))
    np.testing.assert_array_equal(exc.records.x, rec.x)  # the same run, cut after two chunks
    assert exc.steps == steps
    partial = exc.statistics()
    assert partial["partial"] is True
    assert partial["simulated_duration"] == pytest.approx(2000.0)
    assert partial["config"]["duration"] == 5000.0  # what was asked, not what was done
    # rates per the time simulated: the numbers of a complete 2000-unit run
    complete = summarize(shorter, rec, 0.0, steps)
    assert complete["partial"] is False
    for key in ("switches_per_1000", "switches_per_1000_err", "contacts_per_1000"):
        assert partial[key] == pytest.approx(complete[key])
    assert "after 2000 of 5000 time units" in str(exc)


def test_an_interrupt_before_any_chunk_has_no_statistics(monkeypatch):
    _stop_on_chunk(monkeypatch, 1)
    with pytest.raises(KeyboardInterrupt) as info:  # not SceneInterrupted: a plain one fails
        simulate(SceneConfig(design="square5", arena_radius=10.0, duration=3000.0))
    assert isinstance(info.value, SceneInterrupted)
    assert info.value.records is None
    assert info.value.statistics() is None


def test_ctrl_c_in_the_command_prints_the_partial_json_and_exits_130(monkeypatch, capsys):
    _stop_on_chunk(monkeypatch, 2)
    argv = ["stats", *SMALL_ARENA, "--duration", "3000", "--json", "--no-progress"]
    assert main_catching_interrupts(argv) == 130
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert out["partial"] is True
    assert out["simulated_duration"] == pytest.approx(1000.0)
    assert captured.err == (
        "cilia-envs stats: interrupted after 1000 of 3000 time units per walker were simulated\n"
    )


def main_catching_interrupts(argv: list[str]) -> int:
    """``main(argv)``, failing the test (not ending the session) if a Ctrl-C escapes it."""
    try:
        return main(argv)
    except KeyboardInterrupt:
        pytest.fail("the KeyboardInterrupt escaped cilia_envs.cli.main")


def _read_into(stream, chunks: list[str]) -> threading.Thread:
    """Read ``stream`` a character at a time into ``chunks`` on a daemon thread."""

    def read() -> None:
        while character := stream.read(1):
            chunks.append(character)

    thread = threading.Thread(target=read, daemon=True)
    thread.start()
    return thread


def test_sigint_to_a_running_stats_process_stops_it_cleanly_with_partial_json():
    """A real process, a real SIGINT: no traceback, exit 130, the JSON of what was simulated."""
    command = [sys.executable, "-m", "cilia_envs", "stats", *SMALL_ARENA]
    command += ["--duration", "200000", "--json", "--progress"]  # 200 chunks, minutes
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=default_sigint,
    )
    err: list[str] = []
    reader = _read_into(process.stderr, err)
    try:
        deadline = time.monotonic() + 300  # a cold numba cache compiles first
        while not re.search(r"\|\s*[1-9]\d*/200 ", "".join(err)):  # a chunk is done
            assert process.poll() is None, "".join(err)
            assert time.monotonic() < deadline, "no chunk finished in 300 s"
            time.sleep(0.05)
        process.send_signal(signal.SIGINT)
        out = process.stdout.read()
        process.wait(timeout=60)
        reader.join(timeout=10)
    finally:
        if process.poll() is None:
            process.kill()
    err_text = "".join(err)
    assert process.returncode == 130, err_text
    assert "Traceback" not in err_text
    last = err_text.strip().splitlines()[-1]
    assert last.startswith("cilia-envs stats: interrupted after ")
    result = json.loads(out)
    assert result["partial"] is True
    assert 1000.0 <= result["simulated_duration"] < 200000.0
    assert result["config"]["duration"] == 200000.0
    assert result["integration_steps"] == round((10 + result["simulated_duration"]) / 0.01)


# --- progress bar: on a terminal by default, never in a pipe unless asked ---------------------
def test_the_progress_bar_shows_when_asked_and_not_by_default_in_a_pipe(capsys):
    argv = ["stats", "--scene", "track", "--design", "square5", "--duration", "2000", "--json"]
    assert main([*argv, "--progress"]) == 0
    assert re.search(r"track square5: 100%.*\| 2/2 ", capsys.readouterr().err)
    assert main(argv) == 0  # captured streams are no terminal: no bar
    assert capsys.readouterr().err == ""


class Terminal(io.StringIO):
    """A captured stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize(
    ("argv", "tty_stdout", "bar"),
    [
        ([], False, True),  # text output, stderr a terminal: the bar
        (["--json"], True, True),  # JSON to the terminal: the bar
        (["--json"], False, False),  # JSON to a pipe: no bar beside it
        (["--json", "--progress"], False, True),  # unless asked
        (["--no-progress"], True, False),
    ],
)
def test_the_bar_is_on_by_default_on_a_terminal_and_off_for_json_to_a_pipe(
    argv, tty_stdout, bar, monkeypatch
):
    stderr = Terminal()
    stdout = Terminal() if tty_stdout else io.StringIO()
    monkeypatch.setattr(sys, "stderr", stderr)
    monkeypatch.setattr(sys, "stdout", stdout)
    scene = ["stats", "--scene", "track", "--design", "square5", "--duration", "2000"]
    assert main([*scene, *argv]) == 0
    assert ("track square5: 100%" in stderr.getvalue()) is bar


# --- provenance -----------------------------------------------------------------------------
def test_stats_json_cites_the_version_commit_and_a_fingerprint_of_the_scene(capsys):
    from cilia_envs.run_info import provenance

    argv = ["stats", "--scene", "track", "--design", "square5", "--duration", "20"]
    argv += ["--transient", "10", "--json"]  # the transient must be shorter than the run
    outputs = []
    for noise in ("0.2", "0.3"):
        assert main([*argv, "--noise", noise]) == 0
        outputs.append(json.loads(capsys.readouterr().out))
    for out in outputs:
        assert {k: out[k] for k in provenance({})} == provenance(out["config"])
        assert out["git_commit"] is None or re.fullmatch(r"[0-9a-f]{40}", out["git_commit"])
    assert outputs[0]["config_fingerprint"] != outputs[1]["config_fingerprint"]
    assert main([*argv, "--noise", "0.2"]) == 0  # the same scene, the same fingerprint
    again = json.loads(capsys.readouterr().out)
    assert again["config_fingerprint"] == outputs[0]["config_fingerprint"]
