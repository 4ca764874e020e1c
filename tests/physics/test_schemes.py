import math

import numpy as np
import pytest

from cilia_envs.physics.schemes import (
    ORDER,
    SCHEMES,
    check_step_stability,
    contact_step_limit,
    impact_step_limit,
    scheme_code,
    symplectic_step_matrix,
)


def test_scheme_codes_and_orders_cover_the_same_schemes():
    assert set(SCHEMES) == set(ORDER) == {"euler", "heun", "symplectic"}
    assert scheme_code("heun") == 1
    assert scheme_code("symplectic") == 2
    with pytest.raises(ValueError, match="one of"):
        scheme_code("rk4")


@pytest.mark.parametrize(
    ("dt", "inertia", "tau", "speed", "message"),
    [
        (0.05, 0.02, 0.5, 1.0, "2 M"),
        (0.5, 1.0, 0.1, 1.0, "tau_n"),
        (float("inf"), 0.0, 0.5, 0.0, "finite"),
    ],
)
def test_unstable_steps_are_rejected(dt, inertia, tau, speed, message):
    with pytest.raises(ValueError, match=message):
        check_step_stability(dt, inertia, tau, speed)


def test_limits_are_sharp():
    check_step_stability(0.0199, 0.01, 0.5, 1.0)
    with pytest.raises(ValueError, match="unstable"):
        check_step_stability(0.02, 0.01, 0.5, 1.0)
    check_step_stability(0.01, 0.0, 0.5, 1.0)  # overdamped: no velocity limit


@pytest.mark.parametrize(
    ("inertia", "k", "expected"),
    [
        (4.0, 50.0, 1.0 / 50.0),  # oscillating contact (4 M k > 1): dt k < 1
        (0.01, 1.0, 4 * 0.01 / (1 + math.sqrt(1 - 4 * 0.01))),  # real roots
        (0.0, 25.0, 2.0 / 25.0),  # overdamped: dt k < 2
    ],
)
def test_contact_step_limit_euler_closed_forms(inertia, k, expected):
    assert contact_step_limit(inertia, k, "euler") == pytest.approx(expected, rel=1e-9)


def test_contact_step_limit_heun_overdamped_and_oscillating():
    assert contact_step_limit(0.0, 25.0, "heun") == pytest.approx(2.0 / 25.0, rel=1e-9)
    # an oscillating contact: at the limit the largest |1 + z + z^2/2| over the roots is 1
    dt = contact_step_limit(4.0, 50.0, "heun")
    lam = np.roots([4.0, 1.0, 50.0])
    amp = np.abs(1 + dt * lam + 0.5 * (dt * lam) ** 2)
    assert np.max(amp) == pytest.approx(1.0, abs=1e-9)


def test_impact_step_limit_balances_the_bounce_gain_and_the_flight_loss():
    inertia, k, flight = 4.0, 400.0, 8.0  # omega = 10
    dt = impact_step_limit(inertia, k, flight)
    gain = math.pi * math.sqrt(k / inertia) * dt  # log energy gain of one contact
    assert gain == pytest.approx(0.5 * 2 * flight / inertia)  # half the flight's friction loss
    assert impact_step_limit(0.0, k, flight) == math.inf


@pytest.mark.parametrize(("inertia", "k"), [(4.0, 81.5), (1.0, 50.0), (4.0, 1.67e4), (0.5, 0.1)])
def test_symplectic_contact_limit_is_where_the_step_matrix_leaves_the_unit_circle(inertia, k):
    dt = contact_step_limit(inertia, k, "symplectic")

    def radius(step):
        return np.max(np.abs(np.linalg.eigvals(symplectic_step_matrix(inertia, k, step))))

    assert radius(0.999 * dt) < 1.0 < radius(1.001 * dt) or dt == 2 * inertia
    assert np.linalg.det(symplectic_step_matrix(inertia, k, dt)) == pytest.approx(1 - dt / inertia)
    # about 2 sqrt(M / k) for a stiff contact, 2 sqrt(M k) times Euler's 1 / k
    if 4 * inertia * k > 100:
        assert dt == pytest.approx(2 * math.sqrt(inertia / k), rel=0.1)
        assert dt / contact_step_limit(inertia, k, "euler") > math.sqrt(inertia * k)


def test_symplectic_overdamped_limit_is_eulers():
    assert contact_step_limit(0.0, 25.0, "symplectic") == contact_step_limit(0.0, 25.0, "euler")


def test_symplectic_step_matrix_matches_one_kernel_step():
    # the matrix is the kernel's update on the linear contact x'' = (-k x - v) / M
    inertia, k, dt, x, v = 2.0, 30.0, 0.05, 0.3, -0.7
    v_new = v + dt * (-k * x - v) / inertia
    expected = [x + dt * v_new, v_new]
    np.testing.assert_allclose(symplectic_step_matrix(inertia, k, dt) @ [x, v], expected)


def test_the_kernels_use_the_same_scheme_codes():
    from cilia_envs.physics import kernels

    codes = {"euler": kernels.EULER, "heun": kernels.HEUN, "symplectic": kernels.SYMPLECTIC}
    assert codes == SCHEMES
