"""Construction-time contact check of the walker envs (issue 14 §2).

Rejected configurations name the bound and the largest values allowed; what passes does not
diverge in a stress run at extreme actions.
"""

import re

import gymnasium as gym
import numpy as np
import pytest

import cilia_envs  # noqa: F401 (registers the envs)
from cilia_envs.envs.stability import ENV_PHYSICS_DT
from cilia_envs.envs.walker2d import Walker2DConfig
from experiments import swarm_stability


def _rejection(**kwargs) -> str:
    with pytest.raises(ValueError, match="would diverge") as info:
        gym.make("CiliaWalker2D-v0", **kwargs)
    return str(info.value)


def _largest(message: str, name: str) -> float:
    return float(re.search(rf"{name} <= ([0-9.e-]+)", message).group(1))


def _stress_divergences(steps: int = 250, n_envs: int = 8, **kwargs) -> int:
    """Diverged sub-envs over ``steps`` intervals of extreme actions (full Gamma, random +-1)."""
    env = gym.make_vec(
        "CiliaWalker2D-v0", num_envs=n_envs, vectorization_mode="vector_entry_point", **kwargs
    )
    env.reset(seed=0)
    rng, space = np.random.default_rng(0), env.single_action_space
    diverged = 0
    for t in range(steps):
        extreme = rng.random((n_envs, *space.shape)) < 0.8
        actions = np.where(extreme | bool(t % 2), space.high, space.low).astype(space.dtype)
        diverged += int(np.sum(env.step(actions)[4]["diverged"]))
    env.close()
    return diverged


@pytest.mark.parametrize(
    "kwargs",
    [
        {"physics_dt": 0.02},
        {"physics_dt": 0.05},
        {"physics_dt": 0.1},
        {"gamma_max": 100.0, "physics_dt": 0.005},
    ],
)
def test_configurations_that_diverged_are_rejected_with_the_bound(kwargs):
    message = _rejection(**kwargs)
    assert "arena ring" in message
    assert _largest(message, "physics_dt") > 0
    assert "gamma_max <=" in message


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"physics_dt": 0.02}, "physics_dt"),
        ({"gamma_max": 100.0, "physics_dt": 0.005}, "gamma_max"),
    ],
)
@pytest.mark.parametrize("fraction", [1.0, 0.9])
def test_at_and_inside_the_bound_nothing_diverges(kwargs, name, fraction):
    value = fraction * _largest(_rejection(**kwargs), name)
    config = {**kwargs, name: value}
    if name == "physics_dt":  # the control interval must stay a whole number of steps
        config["control_dt"] = 10 * value
    assert _stress_divergences(**config) == 0
    if fraction == 1.0:  # just beyond the largest value printed, the check rejects
        beyond = dict(config, **{name: 1.02 * value})
        if name == "physics_dt":
            beyond["control_dt"] = 10 * beyond[name]
        _rejection(**beyond)


def _fewest_steps_within(control_dt: float, largest: float) -> int:
    """The smallest whole k with control_dt / k <= largest, counted up from 1 (no formula)."""
    k = 1
    while control_dt / k > largest * (1 + 1e-12):
        k += 1
    return k


@pytest.mark.parametrize(
    "kwargs",
    [
        {"id": "CiliaWalker1D-v0"},
        {"id": "CiliaWalker2D-v0"},
        {"id": "CiliaWalker2D-v0", "nudges": True},
        {"id": "CiliaWalker2D-v0", "gamma_max": 20.0},
        {"id": "CiliaWalker1D-v0", "control_dt": 0.0123},
        {"id": "CiliaWalker2D-v0", "control_dt": 0.25, "nudges": True},
    ],
)
def test_the_default_step_is_the_fewest_within_10_ms_and_the_contact_limit(kwargs):
    kwargs = dict(kwargs)
    core = gym.make(kwargs.pop("id"), **kwargs).unwrapped.core
    cfg = core.config
    nudge = core.limits.max_force
    speeds = [float(np.max(m.controls(cfg.gamma_max)[0])) + nudge for m in core.maps]
    limit_s = core.solid.contact_step_limit(speeds)[0] * core.time_unit_s
    k = _fewest_steps_within(cfg.control_dt, min(ENV_PHYSICS_DT, limit_s))
    assert cfg.physics_dt == pytest.approx(cfg.control_dt / k, rel=1e-12)
    assert cfg.n_substeps == k
    assert core.dt == pytest.approx(cfg.physics_dt / core.time_unit_s)
    assert cfg.scheme == "heun"
    if kwargs.get("nudges") and cfg.control_dt == 0.1:  # the impact, not the 10 ms cap, binds
        assert k == 13


def test_a_given_step_is_kept_and_an_unresolved_config_has_no_substeps():
    core = gym.make("CiliaWalker2D-v0", physics_dt=0.005, scheme="euler").unwrapped.core
    assert (core.config.physics_dt, core.config.n_substeps, core.dt) == (0.005, 20, 0.01)
    with pytest.raises(ValueError, match="the core picks the step"):
        _ = Walker2DConfig().n_substeps


def test_the_default_step_does_not_diverge_in_the_stress_run():
    assert _stress_divergences() == 0
    assert _stress_divergences(nudges=True) == 0


def _swarm_rejection(**kwargs) -> str:
    from cilia_envs import swarm_v0

    with pytest.raises(ValueError, match="would diverge") as info:
        swarm_v0.parallel_env(**kwargs)
    return str(info.value)


CROWD = {"n_walkers": 8, "arena_radius_cm": 9.0}


def test_walker_collisions_bound_the_swarm_but_not_a_lone_walker():
    from cilia_envs import swarm_v0

    message = _swarm_rejection(gamma_max=40.0, **CROWD)
    assert "collision of two walkers" in message
    swarm_v0.parallel_env(gamma_max=40.0, n_walkers=1)  # the ring alone admits it
    # Euler's bound (the bounce balance) is the stricter: it rejects Gamma = 100 for a lone
    # walker only at 5 ms, the symplectic step only beyond 53 there and 100 at 3.45 ms
    euler = {"scheme": "euler", "physics_dt": 0.001}
    assert "collision of two walkers" in _swarm_rejection(gamma_max=100.0, **CROWD, **euler)
    swarm_v0.parallel_env(gamma_max=100.0, n_walkers=1, **euler)


@pytest.mark.parametrize("scheme", [{}, {"scheme": "euler", "physics_dt": 0.001}])
@pytest.mark.parametrize("fraction", [1.0, 0.9])
def test_the_swarm_at_and_inside_its_bound_does_not_diverge(fraction, scheme):
    message = _swarm_rejection(gamma_max=100.0, **CROWD, **scheme)
    gamma_max = fraction * _largest(message, "gamma_max")
    assert swarm_stability.divergences(gamma_max=gamma_max, **CROWD, **scheme) == 0


def test_euler_diverges_at_the_symplectic_default_step():
    # Why the swarm steps with symplectic Euler: at its 5 ms default (Gamma = 6, crowded)
    # Euler-Maruyama blows up collisions (its bound is 2.9 at this step), the symplectic step
    # does not, even at Gamma = 40, three times beyond its own bound (13.65)
    with swarm_stability.unchecked():
        assert swarm_stability.divergences(gamma_max=6.0, scheme="euler", **CROWD) > 0
        assert swarm_stability.divergences(gamma_max=6.0, **CROWD) == 0
        assert swarm_stability.divergences(gamma_max=40.0, **CROWD) == 0
    assert swarm_stability.admitted_gamma("symplectic", 0.005, CROWD) == 13.65


@pytest.mark.parametrize(("nudges", "dim"), [(True, 1), (True, 2), (False, 2)])
def test_control_limits_are_the_largest_drive_force_and_torque_of_the_config(nudges, dim):
    """``ControlLimits.of``: drive a(gamma_max) over the maps, |F| = force_max sqrt(dim)."""
    from types import SimpleNamespace

    from cilia_envs.envs.stability import ControlLimits
    from cilia_envs.physics.vibration import VibrationMap

    maps = (VibrationMap.isotropic(0.3), VibrationMap.isotropic_erratic(0.3))
    cfg = SimpleNamespace(gamma_max=5.0, nudges=nudges, force_max=0.5, torque_max=0.75)
    limits = ControlLimits.of(maps, cfg, dim)
    drives = [float(np.max(m.controls(5.0)[0])) for m in maps]
    assert limits.max_drive == max(drives)
    assert limits.max_force == (0.5 * np.sqrt(dim) if nudges else 0.0)
    assert limits.max_torque == (0.75 if nudges else 0.0)
    at_3 = [float(np.max(m.controls(3.0)[0])) + limits.max_force for m in maps]
    assert limits.speed_at(3.0) == at_3


def test_the_walker_and_swarm_cores_read_one_rule_for_their_limits():
    """The same scene and controls give the same limits in both cores (one construction rule)."""
    from cilia_envs.envs.swarm_config import SwarmConfig
    from cilia_envs.envs.swarm_core import SwarmCore
    from cilia_envs.physics.vibration import VibrationMap

    vib = VibrationMap.isotropic_erratic(0.3)
    walker = gym.make("CiliaWalker2D-v0", nudges=True, vibration=vib).unwrapped.core
    swarm = SwarmCore(SwarmConfig(n_walkers=1, design="square5", nudges=True, vibration=vib))
    assert walker.limits == swarm.limits
    assert (walker.speed_bound, walker.rate_bound) == (swarm.speed_bound, swarm.rate_bound)
