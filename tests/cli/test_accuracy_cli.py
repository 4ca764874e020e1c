import json

import pytest

from cilia_envs.accuracy.scenes import get_scene
from cilia_envs.cli import main
from cilia_envs.cli.accuracy import SCENES


def test_the_parser_lists_the_package_scenes():
    from cilia_envs.accuracy.scenes import SCENES as PACKAGE_SCENES

    assert SCENES == PACKAGE_SCENES


@pytest.mark.parametrize("scene", SCENES)
def test_every_scene_runs_at_smoke_size_and_prints_the_documented_json(scene, capsys):
    assert main(["accuracy", scene, "--smoke", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    names = get_scene(scene)
    assert out["scene"] == scene
    assert [s["scheme"] for s in out["schemes"]] == list(names.schemes)
    for scheme in out["schemes"]:
        assert scheme["expected_order"] > 0
        assert set(scheme["reference"]) == {*names.observables, *names.categorical}
        dts = [step["dt"] for step in scheme["steps"]]
        assert dts == sorted(dts, reverse=True)
        assert len(dts) == 3
        for step in scheme["steps"]:
            assert step["wall_seconds"] is None or step["wall_seconds"] > 0
            for obs in step["observables"].values():
                assert {"value", "stat_error", "bias", "bias_error"} <= set(obs)
        finest = scheme["steps"][-1]["observables"]
        for name, ref in scheme["reference"].items():  # no extrapolation: the finest is its own
            if ref["method"] == "finest" and ref["value"] is not None:
                assert finest[name]["bias"] == 0.0


def test_out_writes_the_json_and_the_figure_and_options_override_the_size(tmp_path, capsys):
    code = main(
        [
            "accuracy",
            "track",
            "--smoke",
            "--schemes",
            "euler",
            "--dts",
            "0.02",
            "0.01",
            "--systems",
            "3",
            "--duration",
            "10",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "== euler (expected weak order 1)" in text
    assert "trapped_weight" in text
    data = json.loads((tmp_path / "accuracy_track.json").read_text())
    assert data["size"] == {"dts": [0.02, 0.01], "systems": 3, "duration": 10.0}
    assert {"cilia_envs_version", "git_commit", "config_fingerprint"} <= set(data)
    assert (tmp_path / "accuracy_track.png").stat().st_size > 1000


def test_a_bad_scheme_is_a_one_line_error(capsys):
    with pytest.raises(SystemExit):
        main(["accuracy", "track", "--smoke", "--schemes", "rk4"])
    assert "schemes must be among" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--dts", "0.01"], "--dts 0.01: dts must hold at least two steps, coarse to fine"),
        (["--dts", "0.01", "0.02"], "--dts 0.01 0.02: dts must decrease strictly"),
        (["--systems", "1"], "--systems 1: systems must be an integer >= 2, got 1"),
    ],
)
def test_a_bad_size_is_one_line_naming_the_option_before_any_run(
    monkeypatch, capsys, argv, expected
):
    import cilia_envs.accuracy.study as study

    def never(*args, **kwargs):
        raise AssertionError("ran a refused study")

    monkeypatch.setattr(study, "run_study", never)
    with pytest.raises(SystemExit) as info:
        main(["accuracy", "track", "--smoke", *argv])
    err = capsys.readouterr().err
    assert info.value.code == 2
    assert err.count("\n") == 1, err
    assert err.startswith(f"cilia-envs accuracy: error: {expected}")
