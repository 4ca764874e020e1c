import numpy as np
import pytest

from cilia_envs.analysis.kinematics import Trajectory, body_frame_velocities, load_tracking_csv


def test_straight_line_projects_on_the_body_frame_exactly():
    # Lab velocity of speed 2 at angle 0.3 rad, body axis fixed at 1.1 rad: a linear pose, so
    # central differences are exact and the body-frame components are v (cos, sin)(0.3 - 1.1).
    t = np.linspace(0.0, 5.0, 51)
    speed, heading, axis = 2.0, 0.3, 1.1
    x = 1.0 + speed * np.cos(heading) * t
    y = -2.0 + speed * np.sin(heading) * t
    v = body_frame_velocities(t, x, y, np.full_like(t, axis))
    np.testing.assert_allclose(v.vx, speed * np.cos(heading), rtol=1e-12)
    np.testing.assert_allclose(v.vy, speed * np.sin(heading), rtol=1e-12)
    np.testing.assert_allclose(v.v_par, speed * np.cos(heading - axis), rtol=1e-12)
    np.testing.assert_allclose(v.v_perp, speed * np.sin(heading - axis), rtol=1e-12)
    np.testing.assert_allclose(v.speed, speed, rtol=1e-12)
    np.testing.assert_allclose(v.omega, 0.0, atol=1e-12)


def test_circle_gives_tangential_velocity_and_constant_omega_through_wraps():
    # x = R cos(W t), y = R sin(W t), heading along the tangent, theta wrapped to (-pi, pi].
    # Central differences of cos/sin at step h are exact up to the factor sin(W h) / (W h).
    radius, rate, h = 3.0, 0.7, 0.05
    t = np.arange(400) * h
    theta = np.angle(np.exp(1j * (rate * t + np.pi / 2)))
    v = body_frame_velocities(t, radius * np.cos(rate * t), radius * np.sin(rate * t), theta)
    inner = slice(1, -1)
    factor = np.sin(rate * h) / (rate * h)
    np.testing.assert_allclose(v.v_par[inner], radius * rate * factor, rtol=1e-10)
    np.testing.assert_allclose(v.v_perp[inner], 0.0, atol=1e-10)
    np.testing.assert_allclose(v.speed[inner], radius * rate * factor, rtol=1e-10)
    np.testing.assert_allclose(v.omega, rate, rtol=1e-10)


def test_smoothing_keeps_a_linear_motion_and_damps_noise_as_predicted():
    # White noise of std eta on x (unit sample spacing): the central difference has variance
    # eta^2 / 2; after a Gaussian of width s samples, the derivative of the smoothed noise has
    # variance eta^2 / (4 sqrt(pi) s^3).
    rng = np.random.default_rng(1)
    n, eta, sigma = 20_000, 0.1, 3.0
    t = np.arange(n, dtype=float)
    clean = 0.5 * t
    zeros = np.zeros(n)
    exact = body_frame_velocities(t, clean, zeros, zeros, smoothing_sigma=sigma)
    inner = slice(int(5 * sigma), -int(5 * sigma))
    np.testing.assert_allclose(exact.vx[inner], 0.5, rtol=1e-9)  # round-off of t ~ 1e4

    noisy = clean + eta * rng.standard_normal(n)
    raw = body_frame_velocities(t, noisy, zeros, zeros).vx[inner]
    smooth = body_frame_velocities(t, noisy, zeros, zeros, smoothing_sigma=sigma).vx[inner]
    expected_ratio = np.sqrt((1 / (4 * np.sqrt(np.pi) * sigma**3)) / 0.5)
    ratio = np.std(smooth - 0.5) / np.std(raw - 0.5)
    # std estimates from ~2e4 correlated samples: a 20% band is many standard errors wide
    assert ratio == pytest.approx(expected_ratio, rel=0.2)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"t": [0, 1, 2], "x": [0, 1, 2, 3], "y": [0, 1, 2], "theta": [0, 0, 0]}, "x: 4"),
        ({"t": [0, 1, 2], "x": [0, np.nan, 2], "y": [0, 1, 2], "theta": [0, 0, 0]}, "finite"),
        ({"t": [0, 2, 1], "x": [0, 1, 2], "y": [0, 1, 2], "theta": [0, 0, 0]}, "increasing"),
        ({"t": [0, 1], "x": [0, 1], "y": [0, 1], "theta": [0, 0]}, "at least 3"),
        ({"t": [[0, 1, 2]], "x": [0, 1, 2], "y": [0, 1, 2], "theta": [0, 0, 0]}, "1D"),
    ],
)
def test_invalid_trajectories_are_rejected_with_the_reason(kwargs, message):
    with pytest.raises(ValueError, match=message):
        body_frame_velocities(**kwargs)


@pytest.mark.parametrize("sigma", [0.0, -1.0, np.nan])
def test_smoothing_width_must_be_positive(sigma):
    with pytest.raises(ValueError, match="smoothing_sigma"):
        body_frame_velocities([0, 1, 2], [0, 1, 2], [0, 0, 0], [0, 0, 0], smoothing_sigma=sigma)


def test_tracking_csv_round_trip_ignores_extra_columns_and_header_case(tmp_path):
    path = tmp_path / "track.csv"
    path.write_text(" Theta ,marker,Time,X,y\n0.1,7,0.0,1,2\n0.2,7,0.5,1.5,2.5\n\n0.3,7,1.0,2,3\n")
    trajectory = load_tracking_csv(path)
    assert isinstance(trajectory, Trajectory)
    np.testing.assert_array_equal(trajectory.t, [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(trajectory.x, [1.0, 1.5, 2.0])
    np.testing.assert_array_equal(trajectory.y, [2.0, 2.5, 3.0])
    np.testing.assert_array_equal(trajectory.theta, [0.1, 0.2, 0.3])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty file"),
        ("time,x,theta\n0,1,2\n", r"missing column\(s\) y; the header has time, x, theta"),
        ("time,x,y,theta\n0,0,0,0\n1,nan,0,0\n2,0,0,0\n", "line 3: missing, NaN"),
        ("time,x,y,theta\n0,0,0,0\n1,,0,0\n2,0,0,0\n", "line 3: missing, NaN"),
        ("time,x,y,theta\n0,0,0,0\n1,a,0,0\n2,0,0,0\n", "line 3: cannot read"),
        ("time,x,y,theta\n0,0,0,0\n1,0\n", "line 3: cannot read"),
        ("time,x,y,theta\n0,0,0,0\n1,0,0,0\n1,0,0,0\n", "line 4: time 1.0 does not exceed"),
        ("time,x,y,theta\n0,0,0,0\n1,0,0,0\n", "at least 3 data rows"),
    ],
)
def test_bad_tracking_csv_files_name_the_problem(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_tracking_csv(path)
