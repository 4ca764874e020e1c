import re
from types import SimpleNamespace

import numpy as np
import pytest

from cilia_envs.cli import main


def test_demo_prints_statistics_and_writes_plots(tmp_path, capsys):
    code = main(["demo", "--out", str(tmp_path), "--duration", "100", "--systems", "2"])
    assert code == 0
    out = capsys.readouterr().out
    assert "mode fractions" in out
    assert "switches" in out
    for name in ("speed_omega_map.png", "trajectory.png"):
        assert (tmp_path / name).stat().st_size > 1000


def test_the_default_demo_shows_a_switch_and_labels_its_plots(tmp_path, capsys, monkeypatch):
    import cilia_envs.analysis.plots as plots

    seen = {}
    real = plots.plot_pdf_2d
    monkeypatch.setattr(plots, "plot_pdf_2d", lambda *a, **kw: seen.update(kw) or real(*a, **kw))
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    switches = int(re.search(r"switches: (\d+)", out).group(1))
    assert switches >= 1
    assert all("(" in label for label in seen["labels"])  # units on both axes


def _fake_run(n_walkers: int = 2, n: int = 50):
    """Records of ``n_walkers`` straight paths and their modes, for the plot's tests."""
    from cilia_envs.analysis.modes import Mode

    t = np.linspace(0, 1, n)
    angles = np.linspace(0.3, 2 * np.pi, n_walkers, endpoint=False)
    x = np.stack([20 * t * np.cos(a) for a in angles])  # straight out from the centre
    y = np.stack([20 * t * np.sin(a) for a in angles])
    rec = SimpleNamespace(x=x, y=y, t=100.0 + 50.0 * t)
    modes = [np.full(n, Mode.TRANSLATION, np.int8)]
    modes += [np.where(t < 0.5, Mode.TRANSLATION, Mode.ROTATION_CW).astype(np.int8)] * (
        n_walkers - 1
    )
    return rec, modes


def test_trajectory_plot_has_axes_a_scale_and_only_the_modes_that_occur():
    from cilia_envs.cli.demo import trajectory_figure

    rec, modes = _fake_run()
    fig = trajectory_figure(rec, modes, radius=30.0)
    legend = [text.get_text() for text in fig.legends[0].get_texts()]
    assert legend == ["translation", "rotation cw", "start", "end"]
    axes = [ax for ax in fig.axes if ax.get_title()]
    assert axes[0].get_xlabel() == "x (l0)"
    assert axes[0].get_ylabel() == "y (l0)"
    assert any(text.get_text() == "10 l0" for text in axes[0].texts)  # the scale bar


@pytest.mark.parametrize("n_walkers", [1, 2, 4, 6])
def test_trajectory_titles_fit_in_the_figure_and_the_path_is_coloured_by_time(n_walkers):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection

    from cilia_envs.cli.demo import trajectory_figure

    rec, modes = _fake_run(n_walkers)
    fig = trajectory_figure(rec, modes, radius=30.0)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    inside = fig.bbox
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert len(panels) == n_walkers
    for ax in panels:
        box = ax.title.get_window_extent(renderer)
        assert np.all(box.min >= inside.min), ax.get_title()
        assert np.all(box.max <= inside.max), ax.get_title()
    colour_bar = next(ax for ax in fig.axes if ax.get_ylabel() == "time (l0/V0)")
    for b, ax in enumerate(panels):
        (path,) = [
            c for c in ax.collections if isinstance(c, LineCollection) and c.get_array() is not None
        ]
        times = np.asarray(path.get_array())
        assert len(times) == len(rec.t) - 1  # one value per segment, in time order
        assert np.all(np.diff(times) > 0)
        assert rec.t[0] <= times[0]
        assert times[-1] <= rec.t[-1]
        np.testing.assert_allclose(path.get_segments()[0][0], [rec.x[b][0], rec.y[b][0]])
        colours = path.to_rgba(times)  # the colours drawn: light grey to black as time goes
        lightness = colours[:, :3].mean(axis=1)
        assert np.all(np.diff(lightness) <= 1e-12)
        assert lightness[0] - lightness[-1] > 0.4
    assert colour_bar.get_ylim()[0] <= rec.t[0] + 1e-9
