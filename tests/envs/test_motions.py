"""What a classified mode does (cilia_envs/envs/motions.py), written out mode by mode."""

import numpy as np

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.motions import Motion, motion_matches, motion_of

ALL_MODES = list(Mode)


def test_motion_matches_translation_and_either_rotation_sense():
    for mode in ALL_MODES:
        assert motion_matches(mode, Motion.TRANSLATE) == (mode == Mode.TRANSLATION)
        spins = mode in (Mode.ROTATION_CW, Mode.ROTATION_CCW)
        assert motion_matches(mode, Motion.SPIN) == spins
    got = motion_matches(np.array(ALL_MODES), np.array([Motion.SPIN] * len(ALL_MODES)))
    assert got.tolist() == [m in (Mode.ROTATION_CW, Mode.ROTATION_CCW) for m in ALL_MODES]


def test_motion_of_names_the_motion_or_minus_one():
    expected = {Mode.TRANSLATION: 0, Mode.ROTATION_CW: 1, Mode.ROTATION_CCW: 1}
    assert motion_of(np.array(ALL_MODES)).tolist() == [expected.get(m, -1) for m in ALL_MODES]
