import numpy as np
import pytest

from cilia_envs.analysis.modes import (
    RECOMMENDED_DEFINITION,
    Mode,
    ModeDefinition,
    classify_1d,
    classify_2d,
    mode_fractions,
)

S, T, CW, CCW, TR = (int(m) for m in Mode)


def reference_2d(speed, omega, v_ref, omega_ref, enter, leave):
    """The docstring's rule, sample by sample, in plain Python."""
    modes, current = [], Mode.STATIC
    for v, w in zip(speed, omega, strict=True):
        scores = {Mode.TRANSLATION: v / v_ref, Mode.ROTATION_CW: -w / omega_ref}
        scores[Mode.ROTATION_CCW] = w / omega_ref
        top = max(scores.values())
        leaders = [m for m, s in scores.items() if s == top]
        entered = leaders[0] if len(leaders) == 1 and top >= enter else None
        if current == Mode.STATIC:
            current = entered or Mode.STATIC
        else:
            own = scores[current]
            takeover = entered not in (None, current) and own < enter
            if own < leave or takeover:
                current = entered or Mode.STATIC
        modes.append(int(current))
    return np.array(modes)


def test_a_hand_built_sequence_visits_every_mode():
    speed = np.array([0.0, 0.6, 1.0, 0.4, 0.1, 0.1, 0.1, 0.1, 0.0, 0.2, 1.0])
    omega = np.array([0.0, 0.0, 0.1, 0.0, 0.0, 0.7, 1.0, 0.4, -0.6, -1.0, 0.0])
    modes = classify_2d(speed, omega, v_ref=1.0, omega_ref=1.0, enter=0.5, leave=0.25)
    # 0.4 >= leave keeps translation; 0.1 < leave ends it; omega 0.4 keeps ccw; omega -0.6
    # enters cw directly (ccw's score -0.6 < leave); speed 1.0 takes over from cw (b_cw = 0)
    np.testing.assert_array_equal(modes, [S, T, T, T, S, CCW, CCW, CCW, CW, CW, T])
    assert modes.dtype == np.int8


def test_hysteresis_kills_the_flicker_a_plain_threshold_counts():
    # cruising at v0 = 1, then speed noise uniform in [0.35, 0.65]: a plain threshold at 0.5
    # switches at about every other sample, the Schmitt trigger (enter 0.6, leave 0.3) never
    # sees the score below leave and stays in translation.
    rng = np.random.default_rng(10)
    speed = np.concatenate([np.ones(10), rng.uniform(0.35, 0.65, 500)])
    omega = np.zeros_like(speed)
    plain = classify_2d(speed, omega, 1.0, 1.0, enter=0.5, leave=0.5)
    schmitt = classify_2d(speed, omega, 1.0, 1.0, enter=0.6, leave=0.3)
    assert np.count_nonzero(np.diff(plain)) > 100
    assert np.count_nonzero(np.diff(schmitt)) == 0
    assert np.all(schmitt == T)


def test_no_takeover_while_the_current_score_stays_above_enter():
    speed = np.array([1.0, 0.9, 0.9, 0.4])
    omega = np.array([0.0, 1.2, 1.2, 1.2])
    modes = classify_2d(speed, omega, 1.0, 1.0, enter=0.5, leave=0.25)
    np.testing.assert_array_equal(modes, [T, T, T, CCW])


def test_ties_enter_nothing():
    modes = classify_2d([0.8, 0.8], [0.8, -0.1], 1.0, 1.0)
    np.testing.assert_array_equal(modes, [S, T])


@pytest.mark.parametrize(("enter", "leave"), [(0.5, 0.25), (0.6, 0.6), (0.4, 0.1)])
def test_the_compiled_kernel_matches_the_reference_rule(enter, leave):
    rng = np.random.default_rng(11)
    n = 3_000
    # slowly varying scores with noise, crossing every threshold many times
    speed = np.abs(np.cumsum(rng.normal(0, 0.05, n)) % 2.0 - 1.0) + 0.05 * rng.random(n)
    omega = np.sin(np.linspace(0, 40, n)) * 1.5 + 0.1 * rng.standard_normal(n)
    got = classify_2d(speed, omega, 0.8, 1.1, enter=enter, leave=leave)
    np.testing.assert_array_equal(got, reference_2d(speed, omega, 0.8, 1.1, enter, leave))
    assert len(set(got.tolist())) == 4


def test_min_dwell_relabels_short_runs_with_the_previous_mode():
    # T x4, S x1, T x3, CCW x2, S x5; the first run (CCW x1) is too short and takes the
    # mode of the first long run
    speed = np.array([0.0] + [1.0] * 4 + [0.0] + [1.0] * 3 + [0.0] * 2 + [0.0] * 5)
    omega = np.array([1.0] + [0.0] * 4 + [0.0] + [0.0] * 3 + [1.0] * 2 + [0.0] * 5)
    raw = classify_2d(speed, omega, 1.0, 1.0)
    np.testing.assert_array_equal(raw, [CCW] + [T] * 4 + [S] + [T] * 3 + [CCW] * 2 + [S] * 5)
    kept = classify_2d(speed, omega, 1.0, 1.0, min_dwell=3)
    np.testing.assert_array_equal(kept, [T] * 11 + [S] * 5)
    # nothing is long enough: unchanged
    np.testing.assert_array_equal(classify_2d(speed, omega, 1.0, 1.0, min_dwell=100), raw)


def test_mode_definition_converts_its_dwell_to_samples_and_names_itself():
    definition = ModeDefinition(enter=0.6, leave=0.3, min_dwell=2.5)
    assert definition.dwell_samples(0.1) == 25
    assert definition.dwell_samples(1.0) == 2  # rounded to the nearest sample (half to even)
    assert definition.describe() == (
        "Schmitt trigger, enter 0.6, leave 0.3; runs shorter than 2.5 time units merged into "
        "their neighbours"
    )
    assert (RECOMMENDED_DEFINITION.enter, RECOMMENDED_DEFINITION.leave) == (0.5, 0.25)
    # a 3-sample excursion into rotation: two mode changes at min_dwell 0, none at a 1-unit
    # dwell sampled every 0.1 (10 samples)
    speed = np.array([0.9] * 20 + [0.1] * 3 + [0.9] * 20)
    omega = np.array([0.0] * 20 + [1.0] * 3 + [0.0] * 20)
    for dwell, changes in ((0.0, 2), (1.0, 0)):
        samples = ModeDefinition(min_dwell=dwell).dwell_samples(0.1)
        labels = classify_2d(speed, omega, 1.0, 1.0, min_dwell=samples)
        assert np.count_nonzero(np.diff(labels)) == changes


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"enter": float("nan")}, "enter must be a finite number"),
        ({"enter": 0.2, "leave": 0.3}, "0 < leave <= enter"),
        ({"min_dwell": -1.0}, "min_dwell must be >= 0"),
    ],
)
def test_mode_definition_rejects_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ModeDefinition(**kwargs)


def test_classify_1d_uses_speed_along_the_track_and_the_rest_mode():
    vx = np.array([0.0, -0.9, -1.0, -0.3, 0.1, 0.0, 0.8, 1.0])
    np.testing.assert_array_equal(classify_1d(vx, 1.0), [TR, T, T, T, TR, TR, T, T])
    np.testing.assert_array_equal(classify_1d(vx, 1.0, rest=Mode.STATIC), [S, T, T, T, S, S, T, T])


def test_mode_fractions_cover_every_mode_and_sum_to_one():
    fractions = mode_fractions(np.array([T, T, CW, CCW, CCW, S, S, S, TR, TR], dtype=np.int8))
    assert fractions == pytest.approx(
        {
            "translation": 0.2,
            "rotation": 0.3,
            "rotation_cw": 0.1,
            "rotation_ccw": 0.2,
            "static": 0.3,
            "trapped": 0.2,
        }
    )
    assert sum(v for k, v in fractions.items() if k != "rotation") == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: classify_2d([1.0], [0.0, 1.0], 1.0, 1.0), "speed: 1, omega: 2"),
        (lambda: classify_2d([-1.0], [0.0], 1.0, 1.0), "speed must be >= 0"),
        (lambda: classify_2d([np.nan], [0.0], 1.0, 1.0), "finite"),
        (lambda: classify_2d([], [], 1.0, 1.0), "at least 1"),
        (lambda: classify_2d([1.0], [0.0], 0.0, 1.0), "v_ref"),
        (lambda: classify_2d([1.0], [0.0], 1.0, -2.0), "omega_ref"),
        (lambda: classify_2d([1.0], [0.0], 1.0, 1.0, enter=0.3, leave=0.5), "leave <= enter"),
        (lambda: classify_2d([1.0], [0.0], 1.0, 1.0, leave=0.0), "leave"),
        (lambda: classify_2d([1.0], [0.0], 1.0, 1.0, min_dwell=-1), "min_dwell"),
        (lambda: classify_2d([1.0], [0.0], 1.0, 1.0, min_dwell=1.5), "min_dwell"),
        (lambda: classify_1d([1.0], 1.0, rest=Mode.TRANSLATION), "rest must be"),
        (lambda: mode_fractions([]), "non-empty"),
        (lambda: mode_fractions([0.5]), "integer"),
        (lambda: mode_fractions([1, 7]), r"modes\[1\] = 7 is not a Mode"),
    ],
)
def test_invalid_inputs_say_what_is_allowed(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_motion_scores_divide_by_the_floored_drive():
    from cilia_envs.analysis.modes import MODE_SCALE_FLOOR, motion_scores, motion_scores_rows

    speed, omega = motion_scores(3.0, 4.0, 0.6, 2.0, 0.3, MODE_SCALE_FLOOR)
    assert (speed, omega) == (5.0 / 2.0, 0.6 / (2.0 * 0.3))
    speed, _ = motion_scores(3.0, 4.0, 0.0, 0.0, 0.3, MODE_SCALE_FLOOR)  # no drive: the floor
    assert speed == 5.0 / MODE_SCALE_FLOOR
    rng = np.random.default_rng(0)
    velocity, drive = rng.normal(size=(7, 3)), rng.uniform(0, 3, 7)
    rows = motion_scores_rows(velocity, drive, 0.3, MODE_SCALE_FLOOR)
    for i in range(7):
        expected = motion_scores(*velocity[i], drive[i], 0.3, MODE_SCALE_FLOOR)
        assert (rows[0][i], rows[1][i]) == expected
