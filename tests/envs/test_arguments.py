"""The shared env-argument checks: configs, actions, scene sizes and per-sub-env Gamma maps."""

from __future__ import annotations

import numpy as np
import pytest

from cilia_envs.envs.arguments import (
    check_whole_multiple,
    checked_action,
    group_maps,
    make_config,
    resolve_maps,
    scene_argument,
)
from cilia_envs.envs.walker_config import WalkerConfig
from cilia_envs.physics.designs import get_design
from cilia_envs.physics.vibration import VibrationMap, default_map


def test_make_config_lists_the_allowed_names_of_an_unknown_one():
    with pytest.raises(
        TypeError, match=r"unknown argument\(s\) \['gama'\]; allowed: .*'gamma_max'"
    ):
        make_config(WalkerConfig, {"gama": 2.0})
    assert make_config(WalkerConfig, {"gamma_max": 2.0}).gamma_max == 2.0


def test_check_whole_multiple_accepts_multiples_only():
    check_whole_multiple(0.1, 0.01, "physics_dt")
    with pytest.raises(ValueError, match="positive whole multiple of the physics_dt"):
        check_whole_multiple(0.1, 0.03, "physics_dt")


def test_checked_action_converts_integers_and_refuses_other_kinds_and_shapes():
    assert checked_action(np.array([1]), (1,)).dtype == np.float64
    f32 = np.zeros(1, dtype=np.float32)
    assert checked_action(f32, (1,)) is f32  # no copy
    with pytest.raises(TypeError, match="real numbers"):
        checked_action(np.array(["a"]), (1,))
    with pytest.raises(ValueError, match=r"shape \(1,\)"):
        checked_action(np.zeros(2), (1,))


def test_scene_argument_names_the_env_argument():
    design = get_design("square5")
    with (
        pytest.raises(ValueError, match=r"arena_radius_cm = 1\.0 is too small for design"),
        scene_argument("arena_radius_cm", 1.0, design),
    ):
        raise ValueError("ring radius below the body")


def test_resolve_maps_shares_one_map_or_takes_one_per_sub_env():
    preset = default_map(get_design("square5"))
    assert resolve_maps(None, preset, 3) == [preset] * 3
    other = VibrationMap(**{**vars(preset), "gamma_onset": 1.5})  # same units, another onset
    maps = resolve_maps([preset, other], preset, 2)
    assert maps == [preset, other]
    assert [idx.tolist() for _, idx in group_maps([preset, other, preset])] == [[0, 2], [1]]
    coarse = VibrationMap.isotropic(spacing_cm=0.3)
    with pytest.raises(ValueError, match="must share time_unit_s and length_unit_cm"):
        resolve_maps([preset, coarse], preset, 2)
    with pytest.raises(ValueError, match="a sequence of 2 of them, got list of length 3"):
        resolve_maps([preset] * 3, preset, 2)
