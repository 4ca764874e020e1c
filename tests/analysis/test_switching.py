import math

import numpy as np
import pytest

from cilia_envs.analysis.modes import Mode
from cilia_envs.analysis.switching import (
    SwitchEvents,
    dwell_times,
    near_collision_fraction,
    switching_events,
    switching_rate,
)

S, T, CW, CCW, TR = (int(m) for m in Mode)

# sampled every 0.5 T; runs: T x3 | S x2 | CCW x4 | CW x2 | S x6 | T x2 | S x1 | T x3 | CCW x2
RUNS = [(T, 3), (S, 2), (CCW, 4), (CW, 2), (S, 6), (T, 2), (S, 1), (T, 3), (CCW, 2)]
SEQUENCE = np.repeat([mode for mode, _ in RUNS], [length for _, length in RUNS]).astype(np.int8)
TIMES = 0.5 * np.arange(SEQUENCE.size)


def test_switches_of_a_hand_built_sequence():
    events = switching_events(SEQUENCE, TIMES)
    # T->CCW across 1.0 T of static, CCW->CW direct, CW->T across 3.0 T of static; the
    # T->S->T reversal is not a switch; T->CCW direct at the end
    assert isinstance(events, SwitchEvents)
    assert len(events) == 4
    np.testing.assert_array_equal(events.from_mode, [T, CCW, CW, T])
    np.testing.assert_array_equal(events.to_mode, [CCW, CW, T, CCW])
    np.testing.assert_allclose(events.time, [2.5, 4.5, 8.5, 11.5])
    np.testing.assert_allclose(events.gap, [1.0, 0.0, 3.0, 0.0])


def test_max_gap_drops_switches_across_long_stops():
    events = switching_events(SEQUENCE, TIMES, max_gap=2.0)
    np.testing.assert_array_equal(events.to_mode, [CCW, CW, CCW])
    assert len(switching_events(SEQUENCE, TIMES, max_gap=0.0)) == 2


def test_trapped_spells_are_crossed_like_static_ones():
    events = switching_events([T, T, TR, TR, CCW], [0.0, 1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(events.gap, [2.0])


def test_no_switch_in_a_single_mode_or_without_locomotion():
    assert len(switching_events([T, S, S, T], [0, 1, 2, 3])) == 0
    assert len(switching_events([S, S, TR], [0, 1, 2])) == 0


def test_switching_rate_is_per_thousand_time_units_by_default():
    events = switching_events(SEQUENCE, TIMES)  # 4 switches
    assert switching_rate(events, total_time=40.0) == pytest.approx(100.0)
    assert switching_rate(events, total_time=40.0, per=1.0) == pytest.approx(0.1)


def test_dwell_times_leave_out_the_censored_first_and_last_runs():
    dwell = dwell_times(SEQUENCE, TIMES)
    assert set(dwell) == set(Mode)
    np.testing.assert_allclose(dwell[Mode.TRANSLATION], [1.0, 1.5])
    np.testing.assert_allclose(dwell[Mode.STATIC], [1.0, 3.0, 0.5])
    np.testing.assert_allclose(dwell[Mode.ROTATION_CCW], [2.0])
    np.testing.assert_allclose(dwell[Mode.ROTATION_CW], [1.0])
    assert dwell[Mode.TRAPPED].size == 0
    full = dwell_times(SEQUENCE, TIMES, include_censored=True)
    np.testing.assert_allclose(full[Mode.TRANSLATION], [1.5, 1.0, 1.5])
    np.testing.assert_allclose(full[Mode.ROTATION_CCW], [2.0, 1.0])
    total = sum(float(d.sum()) for d in full.values())
    assert total == pytest.approx(SEQUENCE.size * 0.5)


def test_near_collision_fraction_counts_contacts_on_both_sides_inclusively():
    t = np.arange(0.0, 100.0, 1.0)
    contact = np.zeros(t.size, dtype=bool)
    contact[[10, 50]] = True
    # 12 is 2 after a contact, 47 is 3 before one, 30 is 20 from both, 90 far from all
    events = np.array([12.0, 47.0, 30.0, 90.0])
    assert near_collision_fraction(events, contact, t, window=3.0) == pytest.approx(0.5)
    assert near_collision_fraction(events, contact, t, window=2.0) == pytest.approx(0.25)
    assert near_collision_fraction(events, contact.astype(int), t, window=0.0) == 0.0
    assert math.isnan(near_collision_fraction([], contact, t, window=1.0))
    assert near_collision_fraction(events, np.zeros(t.size, bool), t, window=5.0) == 0.0


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: switching_events([T, S], [0.0, 1.0, 2.0]), "modes: 2, t: 3"),
        (lambda: switching_events([T, S], [1.0, 1.0]), "strictly increasing"),
        (lambda: switching_events([T], [0.0]), "at least 2"),
        (lambda: switching_events([T, 9], [0.0, 1.0]), "not a Mode"),
        (lambda: switching_events([T, S], [0.0, 1.0], max_gap=-1.0), "max_gap"),
        (lambda: switching_rate(SwitchEvents(*[np.zeros(0)] * 4), 0.0), "total_time"),
        (lambda: switching_rate(SwitchEvents(*[np.zeros(0)] * 4), 1.0, per=-1), "per"),
        (lambda: dwell_times([T, S], [0.0, np.nan]), "finite"),
        (lambda: near_collision_fraction([1.0], [0, 2], [0.0, 1.0], 1.0), "booleans"),
        (lambda: near_collision_fraction([1.0], [True], [0.0, 1.0], 1.0), "contact: 1, t: 2"),
        (lambda: near_collision_fraction([1.0], [True], [0.0], -1.0), "window"),
        (lambda: near_collision_fraction([np.nan], [True], [0.0], 1.0), "event_times"),
    ],
)
def test_invalid_inputs_say_what_is_allowed(call, message):
    with pytest.raises(ValueError, match=message):
        call()
