import numpy as np
import pytest

from cilia_envs.analysis.modes import Mode
from cilia_envs.physics.designs import get_design
from cilia_envs.rendering import (
    _arena_painter,
    draw_arena,
    draw_swarm,
    draw_track,
    stamp_label,
    swarm_label,
    walker_label,
)


def test_draw_arena_shape_and_content():
    d = get_design("square5")
    forces = np.column_stack([np.cos(np.arange(25)), np.sin(np.arange(25))])
    frame = draw_arena(
        (3.0, -2.0),
        0.4,
        d.positions,
        forces,
        15.0,
        trail=np.array([[0.0, 0.0], [3.0, -2.0]]),
        size=240,
    )
    assert frame.shape == (240, 240, 3)
    assert frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10  # arrows in several colours


def test_draw_track_shape():
    d = get_design("bidirectional5")
    forces = np.column_stack([np.linspace(-1, 1, 25), np.zeros(25)])
    frame = draw_track(
        4.0, d.positions, forces, 26.0, trail=np.linspace(0, 4, 10), width=300, height=100
    )
    assert frame.shape == (100, 300, 3)
    assert frame.std() > 0


def test_bad_shapes():
    d = get_design("square5")
    with pytest.raises(ValueError, match="forces"):
        draw_arena((0, 0), 0.0, d.positions, np.zeros((3, 2)), 10.0)
    with pytest.raises(ValueError, match="unit_positions"):
        draw_track(0.0, np.zeros(5), np.zeros(5), 10.0)


def test_record_video_wrapper_accepts_the_env(tmp_path):
    pytest.importorskip("moviepy")
    import gymnasium as gym
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(gym.make("CiliaWalker2D-v0", render_mode="rgb_array"), str(tmp_path))
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    env.close()
    assert list(tmp_path.glob("*.mp4"))


def test_draw_swarm_draws_every_walker_and_checks_shapes():
    d = get_design("square5")
    centres = np.array([[-6.0, 0.0], [6.0, 2.0], [0.0, -7.0]])
    forces = np.stack(
        [np.column_stack([np.cos(k + np.arange(25)), np.sin(k + np.arange(25))]) for k in range(3)]
    )
    frame = draw_swarm(
        centres,
        [0.0, 0.5, 1.0],
        d.positions,
        forces,
        15.0,
        trails=centres[:, None, :] + np.zeros((3, 4, 2)),
        size=240,
    )
    empty = draw_swarm(np.zeros((0, 2)), [], d.positions, np.zeros((0, 25, 2)), 15.0, size=240)
    assert frame.shape == empty.shape == (240, 240, 3)
    # three bodies of 5 x 5 l0 (out of a 31.5 l0 wide view) cover well over 1000 pixels
    assert np.count_nonzero(np.any(frame != empty, axis=-1)) > 1000
    with pytest.raises(ValueError, match="forces"):
        draw_swarm(centres, [0.0, 0.5, 1.0], d.positions, forces[:2], 15.0)


def _arena_frame(label="", colour_key=True, trail=None, phi=0.4):
    d = get_design("square5")
    forces = np.column_stack([np.cos(np.arange(25)), np.sin(np.arange(25))])
    return draw_arena(
        (3.0, -2.0),
        phi,
        d.positions,
        forces,
        15.0,
        trail=trail,
        size=240,
        label=label,
        colour_key=colour_key,
    )


def test_arena_label_and_colour_key_are_drawn_in_their_corners():
    plain = _arena_frame(colour_key=False)
    labelled = _arena_frame(
        label=walker_label(3.2, 12.3, "TRANSLATION", "ROTATION_CW"), colour_key=False
    )
    changed = np.any(labelled != plain, axis=-1)
    assert changed[:60, :120].sum() > 100  # text in the top-left corner ...
    assert not changed[120:].any()  # ... and nowhere else
    keyed = _arena_frame()
    key = np.any(keyed != plain, axis=-1)
    assert key[:40, -40:].sum() > 50  # the colour wheel, top right
    hues = keyed[:40, -40:].reshape(-1, 3)
    assert len(np.unique(hues[hues.max(axis=1) - hues.min(axis=1) > 100], axis=0)) > 20


def test_walker_label_names_gamma_time_and_both_modes():
    label = walker_label(3.2, 12.34, "ROTATION_CW", "TRANSLATION")
    assert label.splitlines() == [
        "Gamma   3.20",
        "t       12.3 s",
        "mode    rotation cw",
        "command translation",
    ]
    assert "command" not in walker_label(1.0, 0.0, "STATIC")


def test_a_kept_figure_draws_what_a_fresh_one_draws():
    trail = np.array([[0.0, 0.0], [3.0, -2.0]])
    _arena_frame(label="first frame", trail=trail, phi=1.0)  # leaves state in the kept figure
    kept = _arena_frame(label="t 1", phi=0.2)
    _arena_painter.cache_clear()
    fresh = _arena_frame(label="t 1", phi=0.2)
    np.testing.assert_array_equal(kept, fresh)


@pytest.mark.parametrize(("task", "command"), [("modes", "SPIN"), ("modes_handed", "ROTATION_CW")])
def test_the_2d_env_frame_carries_the_label(task, command):
    import gymnasium as gym

    import cilia_envs  # noqa: F401

    env = gym.make("CiliaWalker2D-v0", render_mode="rgb_array", task=task)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([0.5], np.float32))
    frame = env.render()
    core = env.unwrapped.core
    label = walker_label(info["gamma"], info["time"], Mode(info["mode"]).name, command)
    assert f"command {command.lower().replace('_', ' ')}" in label
    expected = draw_arena(
        core.position[0],
        float(core.state.phi[0]),
        core.design.positions,
        core.unit_forces()[0],
        core.boundary.radius,
        trail=core.trail_of(0),
        label=label,
    )
    np.testing.assert_array_equal(frame, expected)


# --- the HUD: one label writer for every walker and swarm frame (issue 27) ---------------------
#: Rows and columns of a frame's top-left corner that a HUD of up to eight short lines covers.
HUD_ROWS, HUD_COLS = 140, 200


def _track_frame(label=""):
    d = get_design("bidirectional5")
    forces = np.column_stack([np.linspace(-1, 1, 25), np.zeros(25)])
    return draw_track(4.0, d.positions, forces, 26.0, trail=np.linspace(0, 4, 10), label=label)


def _swarm_frame(label=""):
    d = get_design("square5")
    centres = np.array([[-6.0, 0.0], [6.0, 2.0]])
    forces = np.stack(
        [np.column_stack([np.cos(k + np.arange(25)), np.sin(k + np.arange(25))]) for k in range(2)]
    )
    return draw_swarm(centres, [0.0, 0.5], d.positions, forces, 15.0, size=300, label=label)


def _only_in_the_corner(frame, other):
    changed = np.any(frame != other, axis=-1)
    corner = np.zeros_like(changed)
    corner[:HUD_ROWS, :HUD_COLS] = True
    return changed[corner].sum() > 20 and not changed[~corner].any()


@pytest.mark.parametrize("draw", [_track_frame, _swarm_frame])
def test_track_and_swarm_frames_write_the_hud_in_their_top_left_corner_only(draw):
    plain = draw()
    one = draw(walker_label(1.0, 12.3, "TRANSLATION", "right end"))
    assert _only_in_the_corner(one, plain)
    # a change of Gamma alone changes the frame there, and only there
    assert _only_in_the_corner(draw(walker_label(3.5, 12.3, "TRANSLATION", "right end")), one)


def test_every_frame_writes_its_hud_with_the_one_stamp():
    label = walker_label(3.2, 12.3, "TRANSLATION", "ROTATION_CW")
    np.testing.assert_array_equal(_arena_frame(label=label), stamp_label(_arena_frame(), label))
    np.testing.assert_array_equal(_track_frame(label), stamp_label(_track_frame(), label))
    np.testing.assert_array_equal(_swarm_frame(label), stamp_label(_swarm_frame(), label))
    plain = _track_frame()
    np.testing.assert_array_equal(stamp_label(plain, ""), plain)
    with pytest.raises(ValueError, match="shape"):
        stamp_label(np.zeros((4, 4)), "x")


def test_swarm_label_counts_the_modes_and_spans_the_gammas():
    modes = ["TRANSLATION", "ROTATION_CW", "TRANSLATION", "STATIC"]
    assert swarm_label([1.5, 1.5, 1.5, 1.5], 3.04, modes, "rotation").splitlines() == [
        "Gamma   1.50",
        "t       3.0 s",
        "mode    1 rotation cw",
        "        1 static",
        "        2 translation",
        "command rotation",
    ]
    two = swarm_label([0.0, 4.25], 0.0, ["STATIC", "STATIC"]).splitlines()
    assert two == ["Gamma   0.00 to 4.25", "t       0.0 s", "mode    2 static"]


def _env_1d(render_mode="rgb_array", **kwargs):
    import gymnasium as gym

    import cilia_envs  # noqa: F401

    return gym.make("CiliaWalker1D-v0", render_mode=render_mode, **kwargs)


@pytest.mark.parametrize(("task", "has_command"), [("shuttle", True), ("none", False)])
def test_the_1d_env_frame_carries_the_hud_of_the_2d_frame(task, has_command):
    from cilia_envs.envs.walker1d import END_NAMES

    env = _env_1d(task=task)
    env.reset(seed=0)
    for _ in range(3):
        _, _, _, _, info = env.step(np.array([0.2], np.float32))
    frame = env.render()
    core = env.unwrapped.core
    command = END_NAMES[info["target_end"]] if has_command else None
    label = walker_label(info["gamma"], info["time"], Mode(info["mode"]).name, command)
    assert ("command" in label) == has_command
    assert label.startswith(f"Gamma   {info['gamma']:.2f}\nt       0.3 s\nmode    ")
    expected = draw_track(
        float(core.position[0, 0]),
        core.design.positions,
        core.unit_forces()[0],
        core.boundary.length,
        trail=core.trail_of(0)[:, 0],
        label=label,
    )
    np.testing.assert_array_equal(frame, expected)


def test_the_1d_env_shows_its_hud_in_a_human_window_too(monkeypatch):
    from cilia_envs.rendering import HumanViewer

    shown = []
    monkeypatch.setattr(HumanViewer, "show", lambda self, frame: shown.append(frame))
    human, rgb = _env_1d("human"), _env_1d("rgb_array")
    for env in (human, rgb):
        env.reset(seed=3)
        env.step(np.array([0.5], np.float32))
    assert len(shown) == 2  # after the reset and after the step
    np.testing.assert_array_equal(shown[-1], rgb.render())
    assert human.render() is None


def test_the_1d_env_draws_nothing_without_a_render_mode(monkeypatch):
    from cilia_envs.envs import walker1d

    def refuse(*args, **kwargs):
        raise AssertionError("drew a frame without a render_mode")

    monkeypatch.setattr(walker1d, "draw_track", refuse)
    env = _env_1d(None)
    env.reset(seed=0)
    env.step(np.array([0.5], np.float32))
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None
