import math

import numpy as np
import pytest

from cilia_envs.physics.boundaries import (
    DiskArena,
    Track,
    WalkerContact,
    ring_force,
    si_pinned_count,
    wca_distance_at_work,
    wca_force,
    wca_stiffness,
    wca_work,
)
from tests.physics.reference import wca_ring_forces


@pytest.mark.parametrize("form", ["as_written", "gradient"])
def test_culled_ring_force_equals_brute_force_exactly(form):
    arena = DiskArena(radius=30.0, wca_form=form)
    args = arena.kernel_args()
    rng = np.random.default_rng(0)
    rho = rng.uniform(27.5, 30.5, 5000)
    ang = rng.uniform(-4, 4, 5000)
    hits = 0
    for r, a in zip(rho, ang, strict=True):
        px, py = r * np.cos(a), r * np.sin(a)
        culled = ring_force(px, py, *args, True)
        brute = ring_force(px, py, *args, False)
        assert culled == brute
        hits += culled != (0.0, 0.0)
    assert hits > 500


def test_ring_force_matches_the_printed_wca_formula():
    arena = DiskArena(radius=10.0)
    pinned = arena.pinned_positions()
    point = np.array([[9.2, 0.05]])
    expected = wca_ring_forces(point, pinned, 1.0, 0.9)[0]
    got = ring_force(9.2, 0.05, *arena.kernel_args(), True)
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert got[0] < 0  # pushes the unit back inside
    # direct check of one pair at r = sigma: 24 eps (2 - 1) = 24 along e_ij
    single = DiskArena(radius=10.0, n_pinned=3)
    fx, fy = ring_force(10.0 - 0.9, 0.0, *single.kernel_args(), False)
    assert fx == pytest.approx(-24.0)
    assert fy == pytest.approx(0.0, abs=1e-12)


def test_no_force_beyond_cutoff():
    arena = DiskArena(radius=10.0)
    assert ring_force(10.0 - arena.r_cut - 1e-9, 0.0, *arena.kernel_args(), False) == (0.0, 0.0)


def test_track_free_length_and_validation():
    assert Track(40.0).free_half_length(4.5) == pytest.approx(15.5)
    with pytest.raises(ValueError, match="too short"):
        Track(8.0).free_half_length(4.5)
    with pytest.raises(ValueError, match="track length"):
        Track(-1.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"radius": 0.5}, "r_cut"),
        ({"radius": -3.0}, "radius"),
        ({"n_pinned": 2}, "n_pinned"),
        ({"wall_force": "median"}, "wall_force"),
        ({"wca_form": "lj"}, "wca_form"),
        ({"sigma": 0.0}, "sigma"),
    ],
)
def test_bad_arena_parameters(kwargs, message):
    with pytest.raises(ValueError, match=message):
        DiskArena(**kwargs)


def test_si_pinned_count_keeps_the_rings_spacing_below_the_wca_range():
    assert si_pinned_count(10.0) == si_pinned_count(30.0) == 200  # the SI's ring
    assert si_pinned_count(60.0) == 400
    for radius in (30.0, 45.0, 60.4, 134.0):
        spacing = 2.0 * math.pi * radius / si_pinned_count(radius)
        assert spacing <= 2.0 * math.pi * 30.0 / 200.0 + 1e-12
        assert spacing < 2.0 * DiskArena().r_cut  # no gap a unit can pass untouched


@pytest.mark.parametrize("gradient", [False, True])
def test_wca_stiffness_and_work_agree_with_finite_differences(gradient):
    eps, sigma, h = 1.0, 0.9, 1e-6
    for r in (0.7, 0.85, 0.95, 1.0):
        force = wca_force(r, eps, sigma, gradient)
        slope = wca_force(r - h, eps, sigma, gradient) - wca_force(r + h, eps, sigma, gradient)
        assert wca_stiffness(force, eps, sigma, gradient) == pytest.approx(
            slope / (2 * h), rel=1e-5
        )
        dwork = wca_work(r - h, eps, sigma, gradient) - wca_work(r + h, eps, sigma, gradient)
        assert dwork / (2 * h) == pytest.approx(force, rel=1e-5)
        assert wca_distance_at_work(wca_work(r, eps, sigma, gradient), eps, sigma, gradient) == (
            pytest.approx(r, rel=1e-9)
        )
    assert wca_work(2 ** (1 / 6) * sigma, eps, sigma, gradient) == pytest.approx(0.0, abs=1e-12)


def test_max_contacts_counts_what_the_ring_curvature_allows():
    row = np.stack([np.zeros(5), np.arange(5.0) - 2.0], axis=1)  # a straight row of 5
    assert DiskArena(radius=1e4).max_contacts(row) == 5  # nearly flat wall: all at once
    assert DiskArena(radius=5.0).max_contacts(row) == 2  # curved: the row's two ends
    assert DiskArena(radius=5.0).max_contacts(np.zeros((1, 2))) == 1


def test_contact_stiffness_grows_with_the_load_and_impact_with_speed():
    arena, row = DiskArena(radius=15.0), np.stack([np.zeros(5), np.arange(5.0) - 2.0], axis=1)
    loads = [arena.contact_stiffness(p, row) for p in (0.5, 1.0, 2.0, 4.0)]
    assert np.all(np.diff(loads) > 0)
    assert arena.impact_stiffness(2.0, 4.0, row) > arena.contact_stiffness(2.0, row)
    # an unloaded contact keeps the WCA's stiffness at the cut-off, 72 eps / r_cut ("as written")
    assert arena.contact_stiffness(1e-12, np.zeros((1, 2))) == pytest.approx(72 / arena.r_cut)


def test_walker_contact_counts_the_front_row_of_a_square():
    from cilia_envs.physics.designs import get_design

    square = get_design("square10").positions[:, :2]
    assert WalkerContact().max_contacts(square) == 10
    assert WalkerContact().max_contacts(np.zeros((1, 2))) == 1


def test_pair_impact_stiffness_matches_a_simulated_head_on_collision():
    """One unit per walker: integrate the gap's M x'' = -2 s F(x) closing at 2 v, find r_min."""
    from cilia_envs.physics.boundaries import wca_force, wca_stiffness

    contact, inertia, speed, scale = WalkerContact(), 4.0, 3.0, 0.01
    x, v, dt = contact.r_cut, -2.0 * speed, 1e-7
    while v < 0:
        v += dt * (2.0 * scale * wca_force(x, 1.0, 1.0, False) / inertia)
        x += dt * v
    expected = 2.0 * scale * wca_stiffness(wca_force(x, 1.0, 1.0, False), 1.0, 1.0, False)
    got = contact.impact_stiffness(speed, inertia, np.zeros((1, 2)), scale)
    assert got == pytest.approx(expected, rel=1e-3)


def test_pair_static_stiffness_is_twice_the_single_contact():
    from cilia_envs.physics.boundaries import wca_stiffness

    one_unit, load, scale = np.zeros((1, 2)), 2.0, 0.01
    single = scale * wca_stiffness(load / scale, 1.0, 1.0, False)
    assert WalkerContact().contact_stiffness(load, one_unit, scale) == pytest.approx(2 * single)
