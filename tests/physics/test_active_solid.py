import math

import numba
import numpy as np
import pytest

from cilia_envs.errors import SimulationDiverged
from cilia_envs.physics import designs
from cilia_envs.physics.active_solid import ActiveSolid, ActiveSolidParams, vortex_rotation_rate
from cilia_envs.physics.boundaries import DiskArena, Track
from tests.physics.reference import reference_1d, reference_2d


def _run_records(solid, state, n, every=1, **kw):
    return solid.advance(state, n, record_every=every, **kw)


# --- analytic limits ---------------------------------------------------------------------------
@pytest.mark.parametrize("boundary", [Track(math.inf), None])
def test_euler_velocity_relaxation_is_exact_geometric_sequence(boundary):
    """Aligned units, no noise, no walls: Euler gives V_n = 1 - (1 - dt/M)^n exactly."""
    m, dt = 2.0, 0.01
    solid = ActiveSolid("square5", ActiveSolidParams(inertia=m, noise=0.0, dt=dt), boundary)
    state = solid.initial_state(0, init="aligned")
    rec = _run_records(solid, state, 300)
    n = np.arange(1, 301)
    np.testing.assert_allclose(rec.vx[0], 1 - (1 - dt / m) ** n, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(rec.vy[0], 0.0)


def test_overdamped_limit_moves_at_unit_speed_immediately():
    solid = ActiveSolid("square5", ActiveSolidParams(inertia=0.0, noise=0.0), None)
    state = solid.initial_state(0, init="aligned")
    rec = _run_records(solid, state, 50)
    np.testing.assert_allclose(rec.vx[0], 1.0, atol=1e-14)
    np.testing.assert_allclose(rec.x[0], 0.01 * np.arange(1, 51), atol=1e-12)


@pytest.mark.parametrize("drive", [0.5, 2.0])
def test_drive_amplitude_scales_cruise_speed(drive):
    solid = ActiveSolid("square5", ActiveSolidParams(inertia=0.5, noise=0.0), None)
    state = solid.initial_state(0, init="aligned")
    solid.advance(state, 2000, drive=drive)
    assert state.velocity[0, 0] == pytest.approx(drive, rel=1e-9)


@pytest.mark.parametrize("name", ["square10", "ring16"])
def test_vortex_rotates_at_the_azimuthal_rate(name):
    """A vortex settles at the rate of vortex_rotation_rate (lagging polar units) <= sqrt(N/I)."""
    design = designs.get_design(name)
    solid = ActiveSolid(design, ActiveSolidParams(inertia=1.0, noise=0.0, dt=0.005), None)
    state = solid.initial_state(0, init="vortex")
    solid.advance(state, 6000)
    expected = vortex_rotation_rate(design, 0.5)
    assert state.omega[0] == pytest.approx(expected, rel=1e-5)
    if name == "ring16":
        assert expected == pytest.approx(design.max_rotation_rate, rel=1e-12)
    else:
        assert expected < design.max_rotation_rate
    assert np.hypot(*state.velocity[0]) < 1e-9
    assert design.max_rotation_rate <= math.sqrt(design.n_units / design.inertia) + 1e-12


def test_external_torque_alone_sets_rotation_rate_torque_over_inertia():
    design = designs.square(5)
    solid = ActiveSolid(design, ActiveSolidParams(inertia=1.0, noise=0.0), None)
    state = solid.initial_state(0, init="aligned")
    solid.advance(state, 3000, drive=0.0, torque=25.0)
    assert state.omega[0] == pytest.approx(25.0 / design.inertia, rel=1e-9)


def test_external_force_alone_drives_at_its_magnitude():
    solid = ActiveSolid("square5", ActiveSolidParams(inertia=1.0, noise=0.0), None)
    state = solid.initial_state(0, init="aligned")
    solid.advance(state, 3000, drive=0.0, force=np.array([0.3, -0.4]))
    np.testing.assert_allclose(state.velocity[0], [0.3, -0.4], rtol=1e-9)


# --- independent reference implementation ----------------------------------------------------
@pytest.mark.parametrize("scheme", ["euler", "heun", "symplectic"])
@pytest.mark.parametrize(
    ("design", "inertia"), [("square5", 3.0), ("bidirectional5", 3.0), ("square5", 0.0)]
)
def test_1d_kernel_matches_numpy_reference(scheme, design, inertia):
    params = ActiveSolidParams(inertia=inertia, tau_n=0.5, noise=0.05, scheme=scheme)
    track = Track(8.0)
    solid = ActiveSolid(design, params, track)
    state = solid.initial_state(3, init="aligned")
    state.y[0, 2:] += 0.3 * np.sin(np.arange(solid.design.n_units))  # not quite aligned
    d = solid.design
    ref = reference_1d(
        state.y[0],
        state.rng[0],
        d.kinds == 0,
        d.axis_vectors[:, 0],
        inertia,
        0.5,
        0.05,
        0.01,
        1000,
        track.free_half_length(d.half_length_x),
        scheme=scheme,
    )
    rec = _run_records(solid, state, 1000)
    assert rec.contact.any(), "the test must exercise the walls"
    np.testing.assert_allclose(rec.x[0], ref[:, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(rec.vx[0], ref[:, 1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(state.units[0], ref[-1, 2:], rtol=0, atol=1e-9)


@pytest.mark.parametrize("scheme", ["euler", "heun", "symplectic"])
@pytest.mark.parametrize(
    ("design", "inertia", "arena"),
    [
        ("square5", 1.0, DiskArena(radius=5.0)),
        ("square5", 0.0, DiskArena(radius=5.0, wall_force="sum", wca_form="gradient")),
        ("ring16", 1.0, DiskArena(radius=4.5)),
        ("bidirectional5", 2.0, None),
    ],
)
def test_2d_kernel_matches_numpy_reference(scheme, design, inertia, arena):
    params = ActiveSolidParams(inertia=inertia, tau_n=0.5, noise=0.1, scheme=scheme)
    solid = ActiveSolid(design, params, arena)
    state = solid.initial_state(5, init="aligned")
    if arena is not None:  # start just within reach of the ring
        state.y[0, 0] = arena.radius - solid.design.radius - 0.95
    ref = reference_2d(
        state.y[0],
        state.rng[0],
        solid.design,
        inertia,
        0.5,
        0.1,
        0.01,
        300,
        arena=arena,
        scheme=scheme,
    )
    rec = _run_records(solid, state, 300)
    if arena is not None:
        assert rec.contact.any(), "the test must exercise the arena"
    got = np.stack([rec.x[0], rec.y[0], rec.phi[0], rec.vx[0], rec.vy[0], rec.omega[0]], 1)
    np.testing.assert_allclose(got, ref[:, :6], rtol=0, atol=1e-9)
    np.testing.assert_allclose(state.units[0], ref[-1, 6:], rtol=0, atol=1e-9)


# --- convergence order -----------------------------------------------------------------------
@pytest.mark.parametrize(("scheme", "order"), [("euler", 1), ("heun", 2), ("symplectic", 1)])
def test_deterministic_convergence_order(scheme, order):
    """D = 0, free space: halving dt divides the error at t = 4 by 2^order."""

    def final(dt):
        solid = ActiveSolid(
            "square5", ActiveSolidParams(inertia=1.0, noise=0.0, dt=dt, scheme=scheme), None
        )
        state = solid.initial_state(11)
        solid.advance(state, round(4.0 / dt))
        return state.y[0].copy()

    exact = final(5e-4 if scheme == "heun" else 1e-4)
    errors = [np.max(np.abs(final(dt) - exact)) for dt in (0.04, 0.02, 0.01)]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    np.testing.assert_allclose(np.log2(ratios), order, atol=0.25)


# --- skipping what is not needed -------------------------------------------------------------
@pytest.mark.parametrize("scheme", ["euler", "heun", "symplectic"])
def test_culled_ring_equals_brute_force_bit_for_bit(scheme):
    params = ActiveSolidParams(inertia=1.0, noise=0.2, scheme=scheme)
    arena = DiskArena(radius=12.0)
    fast = ActiveSolid("square5", params, arena, n_systems=3, cull=True)
    slow = ActiveSolid("square5", params, arena, n_systems=3, cull=False)
    s1, s2 = fast.initial_state(7), slow.initial_state(7)
    r1 = fast.advance(s1, 6000, record_every=10)
    slow.advance(s2, 6000)
    assert r1.contact.mean() > 0.05, "the trajectory must touch the wall often"
    np.testing.assert_array_equal(s1.y, s2.y)


def test_no_random_draws_at_zero_noise():
    solid = ActiveSolid("square5", ActiveSolidParams(noise=0.0), DiskArena(10.0), n_systems=2)
    state = solid.initial_state(0)
    before = state.rng.copy()
    solid.advance(state, 100)
    np.testing.assert_array_equal(state.rng, before)
    solid.advance(state, 100, noise=np.array([0.0, 0.1]))
    np.testing.assert_array_equal(state.rng[0], before[0])
    assert not np.array_equal(state.rng[1], before[1])


# --- bounds, symmetry, determinism -----------------------------------------------------------
def test_bistable_polarization_stays_in_bounds_under_strong_noise():
    solid = ActiveSolid("bidirectional5", ActiveSolidParams(noise=2.0), Track(20.0))
    state = solid.initial_state(1)
    for _ in range(20):
        solid.advance(state, 50)
        assert np.all(np.abs(state.units) <= 1.0)
    # with no drift (drive 0, at rest) the reflected walk spreads over the whole interval
    assert state.units.min() < -0.5
    assert state.units.max() > 0.5


def test_elastic_walls_reverse_velocity_and_keep_solid_inside():
    solid = ActiveSolid("bidirectional5", ActiveSolidParams(inertia=1e3, noise=0.0), Track(10.0))
    state = solid.initial_state(0)
    state.y[0, 1] = 1.0
    state.y[0, 2:] = 0.0  # no active force: a free elastic bounce
    rec = solid.advance(state, 2000, drive=0.0, record_every=1)
    limit = 5.0 - solid.design.half_length_x
    assert np.all(np.abs(rec.x) <= limit)
    assert rec.contact.sum() >= 2
    speed_loss = np.abs(rec.vx[0, -1]) / np.exp(-20.0 / 1e3)
    assert speed_loss == pytest.approx(1.0, rel=1e-3)  # only friction, no loss at the walls


def test_rotating_the_initial_condition_rotates_the_trajectory():
    solid = ActiveSolid("square5", ActiveSolidParams(inertia=1.0, noise=0.0), None)
    s1 = solid.initial_state(4)
    s2 = s1.copy()
    alpha = 0.7
    s2.y[0, 2] += alpha
    s2.y[0, 6:] += alpha
    solid.advance(s1, 500)
    solid.advance(s2, 500)
    c, s = math.cos(alpha), math.sin(alpha)
    x, y = s1.position[0]
    np.testing.assert_allclose(s2.position[0], [c * x - s * y, s * x + c * y], atol=1e-10)
    assert s2.omega[0] == pytest.approx(s1.omega[0], abs=1e-12)


def test_same_seed_same_trajectory_independent_of_batch_and_threads():
    params = ActiveSolidParams(noise=0.2)
    batch = ActiveSolid("square5", params, DiskArena(8.0), n_systems=6)
    state = batch.initial_state(42)
    batch.advance(state, 500)
    single = ActiveSolid("square5", params, DiskArena(8.0), n_systems=1)
    alone = single.initial_state(42)
    single.advance(alone, 500)
    np.testing.assert_array_equal(state.y[0], alone.y[0])
    previous = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        again = batch.initial_state(42)
        batch.advance(again, 500)
    finally:
        numba.set_num_threads(previous)
    np.testing.assert_array_equal(state.y, again.y)
    assert not np.array_equal(state.y[0], state.y[1])


def test_per_system_parameters_are_used():
    plist = [ActiveSolidParams(inertia=m, noise=0.0) for m in (0.5, 4.0)]
    solid = ActiveSolid("square5", plist, None)
    state = solid.initial_state(0, init="aligned")
    rec = solid.advance(state, 100, record_every=100)
    expected = [1 - (1 - 0.01 / m) ** 100 for m in (0.5, 4.0)]
    np.testing.assert_allclose(rec.vx[:, 0], expected, atol=1e-12)


# --- divergence and bad input ----------------------------------------------------------------
def test_divergence_raises_naming_the_system():
    solid = ActiveSolid("square5", ActiveSolidParams(inertia=1.0, noise=0.0), None, n_systems=2)
    state = solid.initial_state(0)
    state.y[1, 7] = np.nan  # one corrupted unit angle
    with pytest.raises(SimulationDiverged, match="system 1") as info:
        solid.advance(state, 100)
    assert info.value.system == 1
    assert state.status[0] == 0


def test_divergence_flag_mode_freezes_the_system():
    """A solid driven through the ring at a dt too coarse for the WCA wall escapes: flagged."""
    params = ActiveSolidParams(inertia=0.05, noise=0.0, dt=0.05)
    solid = ActiveSolid("square5", params, DiskArena(5.0, wall_force="sum"))
    state = solid.initial_state(0, init="aligned")
    solid.advance(state, 500, drive=15.0, on_divergence="flag")
    assert state.status[0] > 0
    frozen = state.y.copy()
    solid.advance(state, 10, on_divergence="flag")
    np.testing.assert_array_equal(state.y, frozen)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"inertia": -1.0}, "inertia"),
        ({"tau_n": float("nan")}, "tau_n"),
        ({"noise": -0.1}, "noise"),
        ({"dt": 0.0}, "dt"),
        ({"inertia": 0.01, "dt": 0.05}, "unstable"),
        ({"scheme": "rk4"}, "scheme"),
    ],
)
def test_bad_parameters_are_rejected_with_their_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ActiveSolidParams(**kwargs)


def test_bad_controls_and_states_are_rejected():
    solid = ActiveSolid("square5", ActiveSolidParams(), None, n_systems=2)
    state = solid.initial_state(0)
    with pytest.raises(ValueError, match="drive"):
        solid.advance(state, 10, drive=np.ones(3))
    with pytest.raises(ValueError, match="drive"):
        solid.advance(state, 10, drive=-1.0)
    with pytest.raises(ValueError, match="unstable"):
        solid.advance(state, 10, drive=500.0)
    with pytest.raises(ValueError, match="force"):
        solid.advance(state, 10, force=np.ones((2, 3)))
    with pytest.raises(ValueError, match="state"):
        ActiveSolid("square10", ActiveSolidParams(), None).advance(state, 10)
    with pytest.raises(ValueError, match="init"):
        solid.initial_state(0, init="spiral")
    with pytest.raises(ValueError, match="too small"):
        ActiveSolid("square10", ActiveSolidParams(), DiskArena(radius=6.0))
    with pytest.raises(ValueError, match="too short"):
        ActiveSolid("square10", ActiveSolidParams(), Track(length=8.0))
    with pytest.raises(TypeError, match="unknown"):
        solid.with_params(mass=3.0)


# --- several walkers per arena ---------------------------------------------------------------
def test_head_on_collision_is_mirror_symmetric():
    """Two walkers driven at each other: action = -reaction keeps x_A = -x_B at all times."""
    solid = ActiveSolid("square5", ActiveSolidParams(inertia=2.0, noise=0.0), None, walkers=2)
    state = solid.initial_state(0, init="aligned")
    state.y[0, :2] = (-5.0, 0.0)
    state.y[1, :2] = (5.0, 0.0)
    state.y[1, 6:] = math.pi  # walker B pushes towards -x
    rec = solid.advance(state, 1500, record_every=10)
    assert rec.contact.any()
    # to round-off: the pair sums are not accumulated in a mirror-symmetric order
    np.testing.assert_allclose(rec.x[0], -rec.x[1], atol=1e-8)
    np.testing.assert_allclose(rec.y, 0.0, atol=1e-8)
    # the repulsion keeps the facing rows of units apart (they sit 2 l0 from each centre)
    gap = rec.x[1] - rec.x[0] - 4.0
    assert gap.min() > 0.5


def test_culled_walker_contacts_equal_brute_force_bit_for_bit():
    params = ActiveSolidParams(inertia=1.0, noise=0.3)
    kwargs = {"walkers": 4, "n_systems": 2}
    fast = ActiveSolid("square5", params, DiskArena(radius=16.0), cull=True, **kwargs)
    slow = ActiveSolid("square5", params, DiskArena(radius=16.0), cull=False, **kwargs)
    s1, s2 = fast.initial_state(3), slow.initial_state(3)
    r1 = fast.advance(s1, 3000, record_every=10)
    slow.advance(s2, 3000)
    assert r1.contact.mean() > 0.05
    np.testing.assert_array_equal(s1.y, s2.y)


def test_walkers_are_placed_apart_and_overcrowding_is_refused():
    solid = ActiveSolid(
        "square10", ActiveSolidParams(), DiskArena(radius=30.0), walkers=5, n_systems=3
    )
    state = solid.initial_state(1)
    centres = state.position.reshape(3, 5, 2)
    for arena in centres:
        dist = np.linalg.norm(arena[:, None] - arena[None], axis=2)[np.triu_indices(5, 1)]
        assert dist.min() >= 2 * solid.design.radius
        assert np.all(np.linalg.norm(arena, axis=1) + solid.design.radius < 30.0)
    assert not np.array_equal(centres[0], centres[1])
    with pytest.raises(ValueError, match="do not fit"):
        ActiveSolid(
            "square10", ActiveSolidParams(), DiskArena(radius=30.0), walkers=40
        ).initial_state(0)
    with pytest.raises(ValueError, match="2D boundary"):
        ActiveSolid("square10", ActiveSolidParams(), Track(40.0), walkers=2)


@pytest.mark.parametrize("dim", [1, 2])
def test_bound_kernel_is_advance_bit_for_bit(dim):
    boundary = Track(40.0) if dim == 1 else DiskArena(12.0)
    design = "bidirectional5" if dim == 1 else "square5"
    solid = ActiveSolid(design, ActiveSolidParams(noise=0.1, dt=0.01), boundary, n_systems=5)
    a, b = solid.initial_state(3), solid.initial_state(3)
    drive = np.linspace(0.5, 1.2, 5)[:, None].copy()
    noise = np.full(5, 0.05)
    force = np.full((5, dim), 0.1)
    torque = np.zeros(5) if dim == 1 else np.full(5, 0.3)
    records = np.zeros((5, 1, 3 if dim == 1 else 7))
    call = solid.bound_kernel(
        b, 40, drive=drive, noise=noise, force=force, torque=torque, records=records
    )
    for _ in range(3):
        rec = solid.advance(
            a, 40, drive=drive[:, 0], noise=noise, force=force, torque=torque, record_every=40
        )
        call()
        np.testing.assert_array_equal(a.y, b.y)
        np.testing.assert_array_equal(a.rng, b.rng)
        np.testing.assert_array_equal(rec.contact[:, -1], records[:, 0, -1] > 0.5)
    drive[:] = 0.0  # the call reads the arrays when it runs
    solid.advance(a, 40, drive=0.0, noise=noise, force=force, torque=torque)
    call()
    np.testing.assert_array_equal(a.y, b.y)


def test_bound_kernel_rejects_wrong_arrays():
    solid = ActiveSolid("square5", ActiveSolidParams(), DiskArena(12.0), n_systems=2)
    state = solid.initial_state(0)
    good = {
        "drive": np.zeros((2, 1)),
        "noise": np.zeros(2),
        "force": np.zeros((2, 2)),
        "torque": np.zeros(2),
        "records": np.zeros((2, 1, 7)),
    }
    for name, bad in [
        ("drive", np.zeros((2, 3))),
        ("noise", np.zeros(2, np.float32)),
        ("force", np.zeros((2, 1))),
        ("records", np.zeros((2, 1, 3))),
    ]:
        with pytest.raises(ValueError, match=name):
            solid.bound_kernel(state, 10, **{**good, name: bad})
    with pytest.raises(ValueError, match="n_steps"):
        solid.bound_kernel(state, 0, **good)


@pytest.mark.parametrize("scheme", ["euler", "heun", "symplectic"])
@pytest.mark.parametrize(
    ("dim", "design", "units"), [(1, "bidirectional5", "BISTABLE"), (2, "square5", "POLAR")]
)
def test_a_pure_design_kernel_equals_the_mixed_kernel_bit_for_bit(scheme, dim, design, units):
    """The kernel compiled for all-polar or all-bistable units = the per-unit-kinds kernel."""
    from cilia_envs.physics import kernels

    boundary = Track(40.0) if dim == 1 else DiskArena(12.0)
    params = ActiveSolidParams(inertia=1.0, noise=0.2, dt=0.01, scheme=scheme)
    solid = ActiveSolid(design, params, boundary, n_systems=3)
    assert solid.unit_mix == getattr(kernels, units)
    mixed = kernels.compiled_kernel(dim, scheme, kernels.MIXED, False)
    assert solid.kernel is not mixed
    runs = []
    for kernel in (solid.kernel, mixed):
        state = solid.initial_state(5)
        records = np.zeros((3, 1, 3 if dim == 1 else 7))
        args = solid.kernel_args(
            state,
            300,
            drive=np.full((3, 1), 0.9),
            noise=np.full(3, 0.2),
            force=np.zeros((3, dim)),
            torque=np.zeros(3),
            record_every=300,
            records=records,
        )
        kernel(*args)
        runs.append((state.y.copy(), records.copy()))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])


@pytest.mark.parametrize("walkers", [1, 3])
def test_restart_writes_a_fresh_solid_into_its_rows_only(walkers):
    """One arena's rows of a batch restart as the arena alone would start; the rest is kept."""
    design = designs.get_design("square5")
    params = ActiveSolidParams(noise=0.1)
    arena = DiskArena(20.0)
    batch = ActiveSolid(design, params, arena, n_systems=3, walkers=walkers)
    one = ActiveSolid(design, params, arena, walkers=walkers)
    state = batch.initial_state(7)
    state.y[:] += 1.0
    state.status[:] = 5
    state.time[:] = 2.5
    before = state.y.copy()
    rows = slice(walkers, 2 * walkers)  # the middle arena
    one.restart(state, rows, seed=11, init="aligned")
    fresh = one.initial_state(11, "aligned")
    np.testing.assert_array_equal(state.y[rows], fresh.y)
    np.testing.assert_array_equal(state.rng[rows], fresh.rng)
    assert state.status[rows].tolist() == [0] * walkers
    assert state.time[rows].tolist() == [0.0] * walkers
    others = np.r_[0:walkers, 2 * walkers : 3 * walkers]
    np.testing.assert_array_equal(state.y[others], before[others])
    assert set(state.status[others].tolist()) == {5}
