from cilia_envs.cli import main


def test_demo_prints_statistics_and_writes_plots(tmp_path, capsys):
    code = main(["demo", "--out", str(tmp_path), "--duration", "100", "--systems", "2"])
    assert code == 0
    out = capsys.readouterr().out
    assert "mode fractions" in out
    assert "switches" in out
    for name in ("speed_omega_map.png", "trajectory.png"):
        assert (tmp_path / name).stat().st_size > 1000
