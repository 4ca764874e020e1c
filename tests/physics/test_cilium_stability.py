"""The cilium's stability bounds: analytic, against an independent Hessian, and in stress runs."""

import importlib.util
import math
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import cilia_envs  # noqa: F401 (registers the envs)
from cilia_envs.physics.cilium import CiliumParams, initial_state
from cilia_envs.physics.cilium import advance as advance_chain
from cilia_envs.physics.cilium.reference import full_positions, potential_energy
from cilia_envs.physics.cilium.stability import (
    IMPACT_MOMENTUM_SCALE,
    check_stability,
    crushing_gamma,
    linear_step_limit,
    step_limit,
)

CONTROL_DT = 0.025
#: experiments/cilium_stability.py: its stress run (8 sub-envs, half at full Gamma, half random).
_spec = importlib.util.spec_from_file_location(
    "cilium_stability", Path(__file__).resolve().parents[2] / "experiments" / "cilium_stability.py"
)
STRESS = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(STRESS)


def _hessian_step_limit(p: CiliumParams) -> float:
    """``2 / omega_max`` from second differences of the potential energy (not the forces)."""
    n_free = p.n_nodes - 1
    s = np.arange(1, p.n_nodes) * p.segment_length
    sink = p.total_weight / p.k_N
    q0 = np.column_stack([np.zeros(n_free), p.length - s - sink]).ravel()

    def energy(q: np.ndarray) -> float:
        return potential_energy(p, 0.0, 0.0, full_positions(p, q.reshape(-1, 2)))

    h, size = 1e-7, q0.size
    hessian = np.empty((size, size))
    for i in range(size):
        for j in range(i, size):
            e, f = np.eye(size)[i] * h, np.eye(size)[j] * h
            value = energy(q0 + e + f) - energy(q0 + e - f) - energy(q0 - e + f)
            hessian[i, j] = hessian[j, i] = (value + energy(q0 - e - f)) / (4 * h * h)
    masses = p.node_masses[1:].copy()
    masses[0] = p.top_mass
    omega_sq = np.linalg.eigvals(hessian / np.repeat(masses, 2)[:, None]).real.max()
    return 2.0 / math.sqrt(omega_sq)


def test_the_crushing_gamma_is_where_the_amplitude_equals_the_length():
    p = CiliumParams()
    assert float(p.amplitude(crushing_gamma(p))) == pytest.approx(p.length, rel=1e-12)
    assert crushing_gamma(p.scaled(2.0)) == pytest.approx(2 * crushing_gamma(p))


@pytest.mark.parametrize(
    "p", [CiliumParams(), CiliumParams.load_as_weight(), CiliumParams(n_nodes=8)]
)
def test_the_linear_limit_matches_an_independent_energy_hessian(p):
    assert linear_step_limit(p) == pytest.approx(_hessian_step_limit(p), rel=0.01)


def test_the_linear_limit_scales_as_the_square_root_of_the_masses():
    p = CiliumParams()
    heavier = CiliumParams(cilium_mass=4 * p.cilium_mass, load_mass=4 * p.load_mass)
    assert linear_step_limit(heavier) == pytest.approx(2 * linear_step_limit(p), rel=1e-3)


def test_the_step_limit_halves_where_the_top_body_brings_the_momentum_scale():
    p = CiliumParams()
    assert step_limit(p, 0.0) == linear_step_limit(p)
    halving = IMPACT_MOMENTUM_SCALE * 2 * math.pi * p.frequency / (p.top_mass * p.g)
    assert step_limit(p, halving) == pytest.approx(0.5 * linear_step_limit(p))


@pytest.mark.parametrize(("fraction", "diverges"), [(0.95, False), (1.15, True)])
def test_the_linear_limit_is_sharp(fraction, diverges):
    """Resting on a still plate (Gamma 0), the chain keeps its shape below the limit only."""
    p = CiliumParams()
    dt = fraction * linear_step_limit(p)
    state = initial_state(p, 4, rng=np.random.default_rng(0))
    status = np.zeros(4, dtype=np.int64)
    advance_chain(p, state, 0.0, round(0.05 / dt), dt, status=status)
    assert bool(status.any()) is diverges


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"gamma_max": 100.0}, r"crushes the chain; allowed: gamma_max < 38\.6"),
        ({"gamma_max": 40.0}, r"crushes the chain"),
        ({"physics_dt": 1e-4}, r"allowed: physics_dt <= 6\.\d+e-05 s"),
        ({"gamma_max": 30.0, "physics_dt": 6.25e-5}, r"gamma_max <= 7\.\d+ at this physics_dt"),
    ],
)
def test_the_env_rejects_what_would_diverge_at_construction(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        gym.make("CiliaSingleCilium-v0", **kwargs)


def _largest_dt_dividing(interval: float, limit: float) -> float:
    return interval / math.ceil(interval / limit)


@pytest.mark.parametrize(
    ("p", "gamma_fraction"),
    [
        (CiliumParams(), 0.15),
        (CiliumParams(), 0.99),
        (CiliumParams.load_as_mass(), 0.15),
        (CiliumParams.load_as_mass(), 0.5),
    ],
)
def test_at_the_bounds_nothing_diverges(p, gamma_fraction):
    """The largest Gamma and the largest step the check lets through survive a stress run."""
    gamma_max = gamma_fraction * crushing_gamma(p)
    physics_dt = _largest_dt_dividing(CONTROL_DT, step_limit(p, gamma_max))
    check_stability(p, gamma_max, physics_dt)
    assert STRESS.stays_bounded(p, gamma_max, physics_dt, seconds=3.0)  # no divergence


def test_the_cli_names_its_options():
    from cilia_envs.cli import main

    with pytest.raises(SystemExit) as info:
        main(["cilium", "--gamma", "50", "--duration", "0.1"])
    assert info.value.code == 2


def test_the_message_quotes_a_bound_that_passes():
    p = CiliumParams()
    with pytest.raises(ValueError, match="would diverge") as info:
        check_stability(p, 6.0, 1e-4)
    largest = float(re.search(r"allowed: dt <= ([0-9.e-]+)", str(info.value)).group(1))
    check_stability(p, 6.0, largest)
