"""agents/held_actions.py: a policy trained on held actions applied without SB3."""

import numpy as np
import pytest

from agents.held_actions import RepeatedActions, action_repeat_of, motion_one_hot


def test_repeated_actions_decide_every_repeat_calls():
    calls = []

    def act(obs, info):
        calls.append(obs.copy())
        return obs * 10

    policy = RepeatedActions(act, 3)
    policy.reset([0, 1])
    out = [policy(np.array([[float(k)]]), {})[0, 0] for k in range(7)]
    assert out == [0, 0, 0, 30, 30, 30, 60]
    assert len(calls) == 3
    policy.reset([0])
    assert policy(np.array([[9.0]]), {})[0, 0] == 90  # a new episode decides at once


def test_repeat_is_read_from_an_entry_and_validated():
    assert action_repeat_of({}) == (1, False, False)
    entry = {"vec_env_wrapper": {"agents.wrappers.ActionRepeat": {"repeat": 7}}}
    assert action_repeat_of(entry) == (7, False, False)
    entry["vec_env_wrapper"]["agents.wrappers.ActionRepeat"]["observe_action"] = True
    assert action_repeat_of(entry) == (7, True, False)
    entry["vec_env_wrapper"]["agents.wrappers.ActionRepeat"]["observe_mode"] = True
    assert action_repeat_of(entry) == (7, True, True)
    bare = {"vec_env_wrapper": "agents.wrappers.ActionRepeat"}
    assert action_repeat_of(bare) == (10, False, False)
    assert action_repeat_of({"vec_env_wrapper": "some.OtherWrapper"}) == (1, False, False)
    with pytest.raises(ValueError, match="repeat"):
        RepeatedActions(lambda o, i: o, 0)
    with pytest.raises(ValueError, match="repeat"):
        action_repeat_of({"vec_env_wrapper": {"agents.wrappers.ActionRepeat": {"repeat": 2.5}}})


def test_repeated_actions_feed_the_held_action_back_when_observed():
    seen = []

    def act(obs, info):
        seen.append(obs.copy())
        return np.full((len(obs), 1), 0.75)

    policy = RepeatedActions(act, 2, observe_action=True)
    policy.reset([0])
    for _ in range(3):
        policy(np.zeros((1, 3), np.float32), {})
    assert seen[0][0, -1] == 0.0
    assert seen[1][0, -1] == 0.75
    assert seen[1].shape == (1, 4)


def test_motion_one_hot_marks_neither_translate_or_spin():
    from cilia_envs.analysis.modes import Mode

    modes = np.array([Mode.STATIC, Mode.TRANSLATION, Mode.ROTATION_CW, Mode.ROTATION_CCW])
    np.testing.assert_array_equal(
        motion_one_hot(modes), [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1]]
    )


def test_repeated_actions_append_the_classified_motion_as_in_training():
    from cilia_envs.analysis.modes import Mode

    seen = []
    policy = RepeatedActions(lambda o, i: seen.append(o.copy()) or o[:, :1], 2, observe_mode=True)
    policy.reset([0])
    policy(np.array([[0.5]]), {"mode": np.array([Mode.ROTATION_CCW])})
    np.testing.assert_array_equal(seen[0], [[0.5, 0, 0, 1]])
