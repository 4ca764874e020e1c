"""agents/plots.py: merging result files, picking baselines, writing both figures."""

from __future__ import annotations

import json

import matplotlib.image
import numpy as np
import pytest

from agents.plots import (
    best_of,
    best_open_loop,
    kind_of,
    merge,
    motion_band,
    plot,
    plot_walker_protocols,
    read_curve,
    setting_label,
)
from cilia_envs.analysis.modes import Mode


def _result(name, mean, command_name="target_end", position=True):
    n = 20
    trace = {
        "command_name": command_name,
        "time": list(np.arange(n) * 0.1),
        "gamma": [2.0] * n,
        "mode": [int(Mode.TRAPPED)] * 5 + [int(Mode.TRANSLATION)] * 15,
        "command": [1] * n,
        "actions": [[0.0]] * n,
        "position": list(np.linspace(-1, 1, n)) if position else [],
    }
    summary = {
        m: {"mean": mean, "std": 1.0, "ci95": 0.5, "n": 100}
        for m in ("return", "commanded_fraction", "switches", "gamma_energy")
    }
    return {"name": name, "summary": summary, "trace": trace}


def _run_folder(tmp_path):
    run = tmp_path / "ppo" / "Env_seed0"
    run.mkdir(parents=True)
    (run / "progress.csv").write_text(
        "time/total_timesteps,rollout/ep_rew_mean\n1000,1.5\n2000,\n3000,4.0\n"
    )
    (run / "timing.json").write_text(json.dumps({"wall_s": 120.0}))
    return run


def test_merge_groups_files_by_setting_and_plots_both_figures(tmp_path):
    run = _run_folder(tmp_path)
    base = {"env_id": "CiliaSingleCilium-v0", "env_kwargs": {}}
    a = tmp_path / "a.json"
    b = tmp_path / "b.json"
    a.write_text(
        json.dumps(
            {
                **base,
                "results": [_result("constant Gamma = 1", 0.1), _result("pulse train 1.5/6", 2.0)],
            }
        )
    )
    b.write_text(
        json.dumps({**base, "runs": [str(run)], "results": [_result("PPO (1 steps, seed 0)", 9.0)]})
    )
    settings = merge([a, b])
    label = setting_label("CiliaSingleCilium-v0", {})
    assert list(settings) == [label]
    assert len(settings[label]["results"]) == 3
    assert best_open_loop(settings[label]["results"])["name"] == "pulse train 1.5/6"
    steps, returns = read_curve(run)
    np.testing.assert_array_equal(steps, [1000, 3000])  # rows without a return are skipped
    np.testing.assert_array_equal(returns, [1.5, 4.0])
    paths = plot(settings, tmp_path / "fig", prefix="cilium")
    assert [p.name for p in paths] == ["cilium_curves.png", "cilium_protocol.png"]
    for p in paths:
        image = matplotlib.image.imread(p)
        assert image.shape[0] > 100
        assert image.std() > 0.01  # something was drawn


@pytest.mark.parametrize("position", [True, False])
def test_a_shuttle_trace_is_drawn_only_with_positions(tmp_path, position):
    run = _run_folder(tmp_path)
    settings = {
        "x": {
            "runs": [str(run)],
            "results": [_result("constant Gamma = 1", 0.0), _result("PPO", 1.0, position=position)],
        }
    }
    paths = plot(settings, tmp_path, prefix="p")
    assert (tmp_path / "p_protocol.png" in paths) == position
    assert (tmp_path / "p_protocol.png").exists() == position


def test_kinds_come_from_the_result_or_else_from_the_name():
    def named(name):
        return {"name": name}

    assert kind_of(named("trap at the target (Gamma 3 away, 1 there)")) == "feedback"
    assert kind_of(named("torque pulse feedback (nudges)")) == "feedback"
    assert kind_of(named("constant Gamma = 2")) == "open-loop"
    assert kind_of(named("quench train: 0 for 3 s")) == "open-loop"
    assert kind_of(named("PPO (400,000 steps, seed 0)")) == "learned"
    assert kind_of({"name": "my rule", "kind": "open-loop"}) == "open-loop"
    assert best_of([_result("PPO", 1.0)], "feedback") is None


def test_a_motion_trace_is_drawn_beside_the_best_feedback_rule(tmp_path):
    run = _run_folder(tmp_path)
    learned = _result("PPO (1 steps, seed 0)", 3.0, command_name="commanded_motion")
    rule = {
        **_result("shake until the motion appears", 2.0, command_name="commanded_motion"),
        "kind": "feedback",
    }
    settings = {
        "2d": {"runs": [str(run)], "results": [_result("constant Gamma = 1", 1.0), rule, learned]}
    }
    (_, protocol) = plot(settings, tmp_path, prefix="m")
    image = matplotlib.image.imread(protocol)
    assert image.shape[0] > 1.5 * 2.6 * 120  # 2.6 inches at 120 dpi per protocol: two of them
    modes = np.array([Mode.TRANSLATION, Mode.ROTATION_CW, Mode.ROTATION_CCW, Mode.STATIC])
    np.testing.assert_array_equal(motion_band(modes), [0.0, 1.0, 1.0, 0.5])


def test_the_protocol_panel_shows_the_best_learned_policy(tmp_path, monkeypatch):
    import agents.plots

    drawn = {}
    monkeypatch.setattr(agents.plots, "plot_protocols", lambda traces, path: drawn.update(traces))
    clone = {
        **_result("behaviour clone of shake-while-wrong", 5.0, command_name="commanded_motion"),
        "kind": "learned",
    }
    weaker = _result("PPO (1 steps, seed 0)", 3.0, command_name="commanded_motion")
    settings = {"2d": {"runs": [], "results": [_result("constant Gamma = 1", 1.0), weaker, clone]}}
    plot(settings, tmp_path, prefix="b")
    assert list(drawn) == ["2d: behaviour clone of shake-while-wrong"]


def _walker_trace(target, steps=30, walkers=3):
    rng = np.random.default_rng(0)
    return {
        "time": 0.1 * np.arange(1, steps + 1),
        "gamma": np.full(steps, 1.5),
        "actions": rng.uniform(-1, 1, (steps, walkers, 4)),
        "in_target": rng.random((steps, walkers)) < 0.5,
        "target": target,
        "commanded_fraction": 0.5,
    }


def test_walker_protocols_get_two_rows_per_policy_and_a_column_per_mode(tmp_path):
    shapes = []
    for names in (["rule"], ["rule", "ppo"]):
        traces = {(n, m): _walker_trace(m) for n in names for m in ("translation", "rotation")}
        path = tmp_path / f"{len(names)}.png"
        plot_walker_protocols(traces, path)
        shapes.append(matplotlib.image.imread(path).shape)
    (h1, w1, _), (h2, w2, _) = shapes
    assert w1 == w2
    assert h2 == pytest.approx(2 * h1, rel=0.02)
    one_mode = {("rule", "rotation"): _walker_trace("rotation")}
    plot_walker_protocols(one_mode, tmp_path / "one.png")
    assert matplotlib.image.imread(tmp_path / "one.png").shape[1] == pytest.approx(w1 / 2, rel=0.02)
