"""swarm_v0's configuration (cilia_envs/envs/swarm_config.py): every field checked, named."""

from __future__ import annotations

import numpy as np
import pytest

from cilia_envs.envs.swarm_config import SwarmConfig
from cilia_envs.envs.walker_config import WalkerConfig


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_walkers": 0}, "n_walkers must be an integer >= 1, got 0"),
        ({"n_walkers": True}, "n_walkers must be an integer >= 1, got True"),
        ({"k_neighbors": -1}, "k_neighbors must be an integer >= 0, got -1"),
        ({"max_cycles": 1.5}, "max_cycles must be an integer >= 1, got 1.5"),
        ({"trail_length": -2}, "trail_length must be an integer >= 0, got -2"),
        ({"arena_radius_cm": 0.0}, "arena_radius_cm must be a finite number > 0, got 0.0"),
        ({"gamma_max": float("nan")}, "gamma_max must be a finite number > 0, got nan"),
        ({"torque_max": True}, "torque_max must be a finite number > 0, got True"),
        ({"physics_dt": -0.005}, "physics_dt must be a finite number > 0"),
        ({"gamma_cost": -1}, "gamma_cost must be a finite number >= 0, got -1"),
        ({"nudges": 1}, "nudges must be a bool, got 1"),
        ({"task": "modes"}, r"task must be one of \('none', 'mode'\)"),
        ({"init": "spiral"}, "init must be one of"),
        ({"scheme": "rk4"}, "scheme must be one of"),
        ({"decision_steps": 0}, "decision_steps must be an integer >= 1"),
        ({"gamma_levels": (1.0, 9.0)}, r"gamma_levels must lie in \[0, gamma_max = 6\]"),
    ],
)
def test_a_bad_field_is_named_with_what_is_allowed(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SwarmConfig(**kwargs)


def test_the_engine_step_must_divide_the_control_interval_as_in_the_walker_envs():
    """One rule for both configs (``arguments.check_whole_multiple``), one message."""
    messages = []
    for config_class in (SwarmConfig, WalkerConfig):
        with pytest.raises(ValueError, match="positive whole multiple of the physics_dt") as err:
            config_class(physics_dt=0.03)
        messages.append(str(err.value))
    assert messages[0] == messages[1]
    assert SwarmConfig(control_dt=0.1, physics_dt=0.0125).n_substeps == 8


def test_numpy_numbers_pass_and_levels_become_a_tuple():
    config = SwarmConfig(n_walkers=np.int64(3), gamma_max=np.float64(5.0), gamma_levels=[0, 5])
    assert config.gamma_levels == (0.0, 5.0)
    assert config.neighbors == 2  # k_neighbors = 3, but only W - 1 others
