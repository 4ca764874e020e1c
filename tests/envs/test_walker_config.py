"""WalkerConfig: one validated field per walker-env kwarg; what it leaves to the core."""

from __future__ import annotations

import pytest

from cilia_envs.envs.walker_config import SI_ENGINE, WalkerConfig


def test_the_default_leaves_the_step_to_the_core():
    config = WalkerConfig()
    assert config.physics_dt is None
    with pytest.raises(ValueError, match="the core picks the step"):
        _ = config.n_substeps
    assert WalkerConfig(control_dt=0.1, physics_dt=0.005).n_substeps == 20


def test_gamma_levels_become_a_tuple_and_are_checked_against_gamma_max():
    assert WalkerConfig(gamma_levels=[0.0, 3.0]).gamma_levels == (0.0, 3.0)
    with pytest.raises(ValueError, match="gamma_levels"):
        WalkerConfig(gamma_levels=[7.0])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"gamma_max": 0.0}, "gamma_max"),
        ({"physics_dt": 0.03}, "whole multiple"),
        ({"nudges": 1}, "nudges must be a bool"),
        ({"init": "upright"}, "init must be one of"),
        ({"trail_length": -1}, "trail_length must be an integer >= 0"),
        ({"scheme": "rk4"}, "scheme"),
        ({"decision_steps": 0}, "decision_steps"),
    ],
)
def test_a_bad_field_is_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        WalkerConfig(**kwargs)


def test_the_si_engine_is_a_valid_pair_of_fields():
    assert WalkerConfig(**SI_ENGINE).n_substeps == 20
