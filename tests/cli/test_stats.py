import json

import pytest

from cilia_envs.cli import main
from cilia_envs.stats import SceneConfig, scene_statistics


def test_stats_json_has_the_documented_keys(capsys):
    code = main(["stats", "--scene", "arena", "--design", "square5", "--arena-radius", "10",
                 "--duration", "200", "--transient", "10", "--systems", "2", "--init",
                 "aligned", "--json"])  # fmt: skip
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("v0", "omega0", "mode_fractions", "switches_per_1000", "integration_steps",
                "wall_seconds", "trapped_fraction"):  # fmt: skip
        assert key in out
    assert out["integration_steps"] == 2 * round(210 / 0.01)
    assert out["mode_fractions"]["translation"] > 0.9  # an aligned start translates
    assert 0.6 < out["v0"] <= 1.0  # |V| <= |mean n_i| <= 1 away from the wall
    assert out["trapped_fraction"] is None
    assert out["contact_fraction"] > 0


def test_vortex_start_spins_just_below_the_noiseless_vortex_rate():
    out = scene_statistics(scene="arena", design="square10", noise=0.05, duration=300.0,
                           transient=20.0, init="vortex", systems=1)  # fmt: skip
    assert out["mode_fractions"]["rotation_ccw"] == pytest.approx(1.0)
    # weak noise disorders the vortex a little: just below the noiseless rate
    assert 0.9 * out["omega_vortex"] < out["omega0"][-1] <= out["omega_vortex"]
    assert out["switches"] == 0


def test_track_reports_trapped_weight_and_second_moment():
    out = scene_statistics(scene="track-bidirectional", design="square5", inertia=0.5,
                           noise=1e-3, duration=300.0, track_length=12.0)  # fmt: skip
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
