"""Tests of the single-cilium chain: parameters, forces, integrators, limits, divergence."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from cilia_envs.errors import SimulationDiverged
from cilia_envs.physics.cilium import (
    CiliumParams,
    advance,
    initial_state,
    kernels,
    simulate,
    simulate_ivp,
)
from cilia_envs.physics.cilium import reference as ref
from cilia_envs.physics.cilium.simulate import _numba_rhs

P = CiliumParams()


def bent_shape(p: CiliumParams, rng: np.random.Generator, amplitude: float) -> np.ndarray:
    """A random bent chain with node 0 above node 1 (as the constraint keeps it)."""
    X = initial_state(p, 1, rng=rng, bow=0.05).X[0]
    X += rng.normal(0.0, amplitude, X.shape)
    X[0] = X[1] + [0.0, p.segment_length]
    return X


def random_y(p: CiliumParams, rng: np.random.Generator, sink: float) -> np.ndarray:
    """Reduced state with the lower nodes ``sink`` m into the plate and random velocities."""
    X = bent_shape(p, rng, 1e-4)
    X[:, 1] -= sink
    return np.concatenate([X[1:].ravel(), rng.normal(0.0, 0.02, 2 * (p.n_nodes - 1))])


# --------------------------------------------------------------------------------- parameters
@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("n_nodes", 2),
        ("n_nodes", 12.0),
        ("length", 0.0),
        ("width_tip", -1e-4),
        ("young_modulus", float("nan")),
        ("g", 0.0),
        ("k_N", float("inf")),
        ("mu_g", -1.0),
        ("friction_reg", 0.0),
        ("c_damp", -1e-3),
        ("load_mass", -1.0),
        ("load_force", float("nan")),
        ("z0", float("inf")),
        ("mass_split", "nodes"),
        ("bending_site", "tip"),
        ("walls", 1),
        ("friction_law", "exact"),
    ],
)
def test_bad_parameter_is_named(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=f"^{field} must be ") as info:
        CiliumParams(**{field: value})
    assert str(info.value).endswith(f", got {value!r}")


def test_unknown_parameter_is_a_type_error() -> None:
    with pytest.raises(TypeError):
        dataclasses.replace(P, k_n=3.0)


@pytest.mark.parametrize("split", ["half", "segment"])
def test_masses_sum_to_total_and_decrease_to_tip(split: str) -> None:
    p = CiliumParams(mass_split=split)
    m = p.node_masses
    assert m.sum() == pytest.approx(p.cilium_mass, rel=1e-12)
    assert np.all(np.diff(m[1:]) < 0)
    assert p.top_mass == pytest.approx(m[0] + m[1] + p.load_mass)


def test_springs_follow_the_taper_formulas() -> None:
    seg = P.segment_length
    w_mid = P.width_base + (P.width_tip - P.width_base) * 0.5 * seg / P.length
    assert P.k_s[0] == pytest.approx(P.young_modulus * P.thickness * w_mid / seg, rel=1e-12)
    w_node = P.width_base + (P.width_tip - P.width_base) * seg / P.length
    k_b1 = P.young_modulus * P.thickness * w_node**3 / 12 / seg
    assert P.k_b[1] == pytest.approx(k_b1, rel=1e-12)
    mid = CiliumParams(bending_site="midpoint")
    assert mid.k_b[1] == pytest.approx(P.young_modulus * P.thickness * w_mid**3 / 12 / seg)
    assert P.k_b[0] == P.k_b[-1] == 0.0


def test_scaled_sample_is_the_instron_geometry() -> None:
    s = P.scaled(5.0)
    assert (s.length, s.width_base, s.width_tip, s.thickness) == pytest.approx(
        (0.03, 6e-3, 1e-3, 7.5e-3)
    )
    assert s.cilium_mass == pytest.approx(125 * P.cilium_mass)


# ------------------------------------------------------------------------------------ forces
def _fd_gradient(energy, X: np.ndarray, h: float) -> np.ndarray:
    G = np.zeros_like(X)
    for idx in np.ndindex(*X.shape):
        Xp, Xm = X.copy(), X.copy()
        Xp[idx] += h
        Xm[idx] -= h
        G[idx] = (energy(Xp) - energy(Xm)) / (2 * h)
    return G


@pytest.mark.parametrize("amplitude", [3e-4, 1e-6, 1e-9])
def test_bending_forces_are_minus_the_energy_gradient(amplitude: float) -> None:
    """Bent, slightly bent and nearly straight shapes, the last across the atan2 branch cut."""
    rng = np.random.default_rng(3)
    n = P.n_nodes
    X = np.stack([np.zeros(n), P.length - np.arange(n) * P.segment_length], axis=1)
    X[:, 0] += amplitude * rng.standard_normal(n)  # signs alternate: both sides of straight
    F = ref.bending_forces(X, P.k_b)
    G = _fd_gradient(lambda Y: ref.bending_energy(Y, P.k_b), X, h=1e-3 * amplitude)
    np.testing.assert_allclose(F, -G, rtol=1e-5, atol=1e-6 * np.abs(F).max())
    phi = ref.turning_angles(X)
    assert np.all(np.abs(phi) < 100 * amplitude / P.segment_length)


def test_straight_chain_has_no_bending_force() -> None:
    n = P.n_nodes
    X = np.stack([np.zeros(n), -np.arange(n) * P.segment_length], axis=1)
    assert np.all(ref.bending_forces(X, P.k_b) == 0.0)
    assert ref.bending_energy(X, P.k_b) == 0.0


def test_axial_forces_are_minus_the_energy_gradient() -> None:
    X = bent_shape(P, np.random.default_rng(4), 1e-4)

    def energy(Y: np.ndarray) -> float:
        d = np.linalg.norm(np.diff(Y, axis=0), axis=1)
        return 0.5 * float(np.sum(P.k_s * (d - P.segment_length) ** 2))

    F = ref.axial_forces(X, P.k_s, P.segment_length)
    np.testing.assert_allclose(F, -_fd_gradient(energy, X, 1e-9), rtol=1e-5, atol=1e-8)


def test_internal_forces_have_no_net_force_or_torque() -> None:
    X = bent_shape(P, np.random.default_rng(5), 2e-4)
    F = ref.axial_forces(X, P.k_s, P.segment_length) + ref.bending_forces(X, P.k_b)
    scale = np.abs(F).max()
    np.testing.assert_allclose(F.sum(axis=0), 0.0, atol=1e-12 * scale)
    torque = np.sum(X[:, 0] * F[:, 1] - X[:, 1] * F[:, 0])
    assert abs(torque) < 1e-12 * scale * P.length


@pytest.mark.parametrize("gamma", [0.0, 2.4, 6.0])
def test_compiled_rhs_matches_numpy_rhs(gamma: float) -> None:
    rng = np.random.default_rng(6)
    p = dataclasses.replace(P, track_length=2e-3)  # node 1 in the wall as well
    for sink in (0.0, 5e-5, 3e-4):
        y = random_y(p, rng, sink)
        for t in (0.0, 0.004, 0.0123):
            a = ref.make_rhs(p, gamma)(t, y)
            b = _numba_rhs(p, gamma)(t, y)
            np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12 * np.abs(a).max())


# ---------------------------------------------------------------------- limits and energies
def test_free_fall_is_exact_for_symplectic_euler() -> None:
    """Free fall is exact: symplectic Euler gives z_n = z_0 - g dt^2 n (n + 1) / 2.

    Far above the plate, with no damping and the load carried as a mass, every node falls
    freely and the chain stays undeformed.
    """
    p = CiliumParams(c_damp=0.0, load_mass=1e-3, load_force=0.0, walls=False)
    st = initial_state(p, 2, bow=0.0)
    st.X[:, :, 1] += 1.0
    z0 = st.X[:, :, 1].copy()
    n, dt = 400, 1e-5
    top, _ = advance(p, st, [0.0, 0.0], n, dt)
    np.testing.assert_allclose(
        st.X[:, :, 1], z0 - p.g * dt**2 * n * (n + 1) / 2, rtol=0, atol=1e-15
    )
    assert top[0, 0, 3] == pytest.approx(-p.g * n * dt, rel=1e-12)


def test_resting_cilium_carries_its_weight() -> None:
    """Gamma = 0 with extra damping: at rest the ground carries (M + m_load) g + F_load."""
    p = CiliumParams(c_damp=2e-2)
    tr = simulate(p, 0.0, 1.0, rng=np.random.default_rng(0))
    X, V = tr.final.X[0], tr.final.V[0]
    assert np.abs(V).max() < 1e-6
    _, FN = ref.external_forces(p, 0.0, float(tr.final.t[0]), X)
    assert FN.sum() == pytest.approx(p.total_weight, rel=1e-4)


def _energy_drift(tr, p: CiliumParams) -> float:
    e0 = ref.potential_energy(p, 0.0, 0.0, tr.chain[0, 0])
    X, V = tr.final.X[0], tr.final.V[0]
    e1 = ref.potential_energy(p, 0.0, 0.0, X) + ref.kinetic_energy(p, V)
    return abs(e1 - e0)


def test_conservative_chain_conserves_energy() -> None:
    """No friction, damping or vibration: the energy is conserved.

    RK45 at tight tolerance conserves it; the fast scheme's error is small, shrinking with dt.
    """
    p = CiliumParams(mu_g=0.0, c_damp=0.0, walls=False)
    st = initial_state(p, 1, bow=0.03)
    st.X[:, :, 1] += 2e-4  # drop it from 0.2 mm: it buckles, lands and rings
    e_scale = p.total_weight * 2e-4
    kw = {"state": st, "record_chain": True, "record_dt": 5e-3}
    exact = simulate_ivp(p, 0.0, 0.02, rtol=1e-10, atol=1e-13, rhs="numba", **kw)
    assert _energy_drift(exact, p) < 1e-5 * e_scale
    drift = [_energy_drift(simulate(p, 0.0, 0.02, dt=dt, **kw), p) for dt in (2e-5, 5e-6)]
    assert drift[0] < 0.05 * e_scale
    assert drift[1] < drift[0]


# ----------------------------------------------------------------------------- friction laws
MU, G_ACC, M_BLOCK, DT_BLOCK = 0.5, 9.8, 2e-3, 1e-4


def slide_block(
    set_valued: bool, drive: float, v0: float = 0.0, n: int = 4000, beta: float = 10.0
) -> tuple[np.ndarray, np.ndarray]:
    """A block on a plate vibrated horizontally, x_p = A sin(w t), stepped by the kernel's law.

    In the plate's frame the block feels the inertial force ``-m A w^2 sin(w t)`` (``drive`` is
    ``A w^2 / (mu g)``, the peak drive over the slip threshold) and friction
    ``mu m g`` at most. Returns the relative velocity after every step and the friction
    impulse of every step (``p - m v``).
    """
    w = 2 * np.pi * 40.0
    d = DT_BLOCK * MU * M_BLOCK * G_ACC
    v, out, impulse = v0, np.empty(n), np.empty(n)
    for k in range(n):
        force = -M_BLOCK * drive * MU * G_ACC * np.sin(w * k * DT_BLOCK)
        p = M_BLOCK * v + DT_BLOCK * force
        v = kernels.implicit_friction_velocity(p, M_BLOCK, d, beta, set_valued)
        out[k], impulse[k] = v, M_BLOCK * v - p
    return out, impulse


def test_set_valued_friction_holds_a_block_below_the_slip_threshold() -> None:
    v, impulse = slide_block(True, drive=0.9)
    assert np.all(v == 0.0)  # exactly at rest, not creeping
    assert np.abs(impulse).max() <= DT_BLOCK * MU * M_BLOCK * G_ACC
    # the regularised law cannot hold it: it oscillates with the plate
    v_reg, _ = slide_block(False, drive=0.9)
    assert np.abs(v_reg).max() > 1e-3


def test_set_valued_friction_slips_above_the_threshold_at_the_full_coulomb_force() -> None:
    v, impulse = slide_block(True, drive=3.0)
    sliding = v != 0.0
    assert 0.2 < sliding.mean() < 1.0  # stick-slip: it slides part of each period
    np.testing.assert_allclose(
        np.abs(impulse[sliding]), DT_BLOCK * MU * M_BLOCK * G_ACC, rtol=1e-12
    )
    assert np.all(impulse[sliding] * v[sliding] < 0)  # against the relative motion


def test_set_valued_friction_decelerates_at_mu_g_and_stops() -> None:
    """Released at v0 on a still plate: v = v0 - mu g t, exact, until t = v0 / (mu g)."""
    v0 = 0.1
    v, _ = slide_block(True, drive=0.0, v0=v0, n=400)
    t = DT_BLOCK * np.arange(1, 401)
    np.testing.assert_allclose(v, np.maximum(v0 - MU * G_ACC * t, 0.0), rtol=0, atol=1e-15)
    assert v[-1] == 0.0
    # the regularised law fades as (1 - exp(-beta v)) and never stops
    v_reg, _ = slide_block(False, drive=0.0, v0=v0, n=400)
    assert v_reg[-1] > 1e-3


def _newton_friction_velocity(p: float, a: float, d: float, beta: float) -> float:
    """The regularised law's Newton loop of the kernel, transcribed in plain Python."""
    if p == 0.0:
        return 0.0
    target, u = abs(p), 0.0
    for _ in range(40):
        e = math.exp(-beta * u)
        step = (a * u + d * (1.0 - e) - target) / (a + d * beta * e)
        u -= step
        if abs(step) <= 1e-13 * u + 1e-300:
            break
    return u if p > 0.0 else -u


def test_off_the_plate_the_friction_solve_gives_the_newton_loops_bits() -> None:
    """Off the plate (d = 0) the solve skips the Newton loop's exp, not one bit of its result."""
    rng = np.random.default_rng(5)
    ps = np.concatenate([rng.normal(0, 1e-3, 2000), [1e-310, -1e-310, 5e-324, 1.0, -1.0]])
    for p, a in zip(ps, rng.uniform(1e-5, 1e-2, ps.size), strict=True):
        got = kernels.implicit_friction_velocity(p, a, 0.0, 10.0, False)
        assert got == _newton_friction_velocity(p, a, 0.0, 10.0), (p, a)
    loaded = zip(ps[:200], rng.uniform(1e-4, 1e-2, 200), rng.exponential(1e-3, 200), strict=True)
    for p, a, d in loaded:
        got = kernels.implicit_friction_velocity(p, a, d, 10.0, False)
        assert got == pytest.approx(_newton_friction_velocity(p, a, d, 10.0), rel=1e-12)


@pytest.mark.parametrize("set_valued", [False, True])
def test_friction_step_never_does_positive_work(set_valued: bool) -> None:
    rng = np.random.default_rng(3)
    for p, a, d in zip(
        rng.normal(0, 1e-3, 500),
        rng.uniform(1e-4, 1e-2, 500),
        rng.exponential(1e-3, 500),
        strict=True,
    ):
        v = kernels.implicit_friction_velocity(p, a, d, 10.0, set_valued)
        impulse = a * v - p
        assert impulse * v <= 0.0  # friction work over the step, impulse x new velocity
        assert abs(impulse) <= d * (1 + 1e-12)  # inside the friction cone
        assert 0.5 * a * v * v <= 0.5 * p * p / a  # kinetic energy does not grow


@pytest.mark.parametrize("law", ["regularized", "set-valued"])
def test_loaded_contacts_stick_exactly_only_with_the_set_valued_law(law: str) -> None:
    """Gamma = 0, settled: the nodes that carry the weight are held exactly by stick.

    The regularised law has no force at v_x = 0, so the lateral elastic force keeps them
    creeping (here at ~1e-15 m/s after the heavy damping). The lightly loaded tip may slide
    under either law, so only nodes carrying at least a fifth of the weight count.
    """
    p = CiliumParams(friction_law=law, c_damp=2e-2)
    tr = simulate(p, 0.0, 1.0, rng=np.random.default_rng(0))
    X, V = tr.final.X[0], tr.final.V[0]
    _, FN = ref.external_forces(p, 0.0, float(tr.final.t[0]), X)
    loaded = 0.2 * p.total_weight < FN
    assert loaded.sum() >= 2
    assert FN.sum() == pytest.approx(p.total_weight, rel=1e-4)
    stuck = V[loaded, 0] == 0.0
    assert np.all(stuck) if law == "set-valued" else not np.any(stuck)


def test_ode_solvers_refuse_the_set_valued_law() -> None:
    with pytest.raises(ValueError, match=r"^friction_law must be 'regularized'"):
        simulate_ivp(CiliumParams(friction_law="set-valued"), 1.0, 0.01)


# ------------------------------------------------------------------------------ integrators
def test_fast_scheme_converges_to_reference_at_first_order() -> None:
    st = initial_state(P, 1, bow=0.02)
    kw = {"state": st, "record_dt": 2.5e-3}
    exact = simulate_ivp(P, 2.4, 0.02, solver="DOP853", rtol=1e-10, atol=1e-12, rhs="numba", **kw)
    err = [
        np.abs(simulate(P, 2.4, 0.02, dt=dt, **kw).top - exact.top)[..., :2].max()
        for dt in (2e-5, 1e-5, 5e-6)
    ]
    assert err[0] < 2e-5  # m, against motions of millimetres
    for coarse, fine in itertools.pairwise(err):
        assert 1.6 < coarse / fine < 2.5


def test_paper_method_matches_compiled_rhs() -> None:
    st = initial_state(P, 1, bow=0.02)
    kw = {"state": st, "record_dt": 2.5e-3}
    paper = simulate(P, 2.4, 0.005, method="rk45-paper", **kw)
    compiled = simulate_ivp(P, 2.4, 0.005, rhs="numba", **kw)
    assert paper.method == "rk45-numpy"
    np.testing.assert_allclose(paper.top, compiled.top, rtol=0, atol=1e-12)


def test_same_seed_same_trajectory_and_batch_independence() -> None:
    gammas = np.array([1.0, 2.4, 3.0])
    a = simulate(P, gammas, 0.1, rng=np.random.default_rng(7))
    b = simulate(P, gammas, 0.1, rng=np.random.default_rng(7))
    assert np.array_equal(a.top, b.top)
    st = initial_state(P, 3, rng=np.random.default_rng(7))
    single = simulate(
        P, 2.4, 0.1, state=dataclasses.replace(st, X=st.X[1:2], V=st.V[1:2], t=st.t[1:2])
    )
    assert np.array_equal(single.top[0], a.top[1])
    c = simulate(P, gammas, 0.1, rng=np.random.default_rng(8))
    assert not np.array_equal(a.top, c.top)


def test_initial_state_is_straight_at_rest_on_the_plate() -> None:
    st = initial_state(P, 4, rng=np.random.default_rng(1))
    assert np.all(st.V == 0)
    assert np.all(st.t == 0)
    np.testing.assert_allclose(st.X[:, -1, 1], P.z0)
    np.testing.assert_allclose(st.X[:, 0] - st.X[:, 1], [[0.0, P.segment_length]] * 4)
    assert np.abs(st.X[..., 0]).max() <= 1e-3 * P.length
    assert np.all(initial_state(P, 2).X[:, 5, 0] > 0)


def test_advance_keeps_top_segment_vertical_and_time() -> None:
    st = initial_state(P, 2, rng=np.random.default_rng(2))
    advance(P, st, [1.5, 2.5], 1000, 2e-5)
    np.testing.assert_array_equal(st.X[:, 0, 0], st.X[:, 1, 0])
    np.testing.assert_allclose(st.X[:, 0, 1] - st.X[:, 1, 1], P.segment_length, rtol=1e-12)
    np.testing.assert_array_equal(st.V[:, 0], st.V[:, 1])
    np.testing.assert_allclose(st.t, 1000 * 2e-5, rtol=1e-14)


# ------------------------------------------------------------------------------- divergence
def test_too_large_step_raises_with_the_system() -> None:
    p = CiliumParams(k_N=1e5)
    st = initial_state(p, 2, rng=np.random.default_rng(0))
    with pytest.raises(SimulationDiverged, match="Gamma=6") as info:
        advance(p, st, [6.0, 6.0], 2000, 2e-4, stride=10)
    assert info.value.system == 0
    assert 0 < info.value.step <= 2000


def test_divergence_is_flagged_per_system_when_status_is_given() -> None:
    st = initial_state(P, 2, rng=np.random.default_rng(0))
    st.V[1, 5, 0] = 1e9  # system 1 blows up, system 0 is fine
    status = np.full(2, -1, dtype=np.int64)
    advance(P, st, [2.0, 2.0], 400, stride=100, status=status)
    assert status[0] == 0
    assert status[1] == kernels.DIVERGED_STRETCH
    assert st.t[0] == pytest.approx(400 * 1.25e-5)
    assert st.t[1] == pytest.approx(100 * 1.25e-5)  # stopped at the first check
    with pytest.raises(ValueError, match="status"):
        advance(P, st, 2.0, 10, status=np.zeros(3, dtype=np.int64))


@pytest.mark.parametrize("dt", [5e-5, 1e-4, 3e-4])
def test_no_silent_nan_at_large_steps(dt: float) -> None:
    st = initial_state(P, 1, rng=np.random.default_rng(0))
    outcome = _advance_or_error(st, dt)
    if isinstance(outcome, SimulationDiverged):
        assert outcome.step > 0
    else:
        assert np.all(np.isfinite(outcome))
        assert np.all(np.isfinite(st.X))


def _advance_or_error(st, dt: float) -> np.ndarray | SimulationDiverged:
    try:
        top, _ = advance(P, st, 4.0, round(0.05 / dt), dt, stride=5)
    except SimulationDiverged as exc:
        return exc
    return top


def test_reference_divergence_is_reported() -> None:
    st = initial_state(P, 1)
    st.V[0, -1, 0] = 1e4  # m/s: the tip flies off and tears the chain apart
    with pytest.raises(SimulationDiverged, match="segment left") as info:
        simulate_ivp(P, 1.0, 0.0025, state=st, rhs="numba")
    assert info.value.system == 0


def test_non_finite_state_is_rejected() -> None:
    st = initial_state(P, 1)
    st.X[0, 5, 0] = np.nan
    with pytest.raises(ValueError, match=r"^state.X must be finite"):
        simulate(P, 1.0, 0.01, state=st)
    with pytest.raises(ValueError, match=r"^state.X must be finite"):
        advance(P, st, 1.0, 10)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"duration": -1.0}, "duration"),
        ({"dt": 0.0}, "dt"),
        ({"dt": 3e-5}, "record_dt"),
        ({"gamma": -1.0}, "gamma"),
        ({"method": "euler"}, "method"),
    ],
)
def test_bad_simulation_inputs_are_named(kwargs: dict, name: str) -> None:
    args = {"gamma": 1.0, "duration": 0.01} | kwargs
    with pytest.raises(ValueError, match=f"^{name} must be "):
        simulate(P, args.pop("gamma"), args.pop("duration"), **args)


def test_unknown_solver_is_named_with_the_allowed_ones() -> None:
    with pytest.raises(ValueError, match=r"^solver must be one of 'RK45', 'DOP853'.*, got 'Euler'"):
        simulate_ivp(P, 1.0, 0.01, solver="Euler")


def test_divergence_codes_are_distinct() -> None:
    X = initial_state(P, 1).X[0]
    assert kernels.check_state(X, np.zeros_like(X), P.segment_length) == 0
    Y = X.copy()
    Y[-1, 0] += 1.0
    assert kernels.check_state(Y, np.zeros_like(Y), P.segment_length) == kernels.DIVERGED_STRETCH
    Y[-1, 0] = np.inf
    assert kernels.check_state(Y, np.zeros_like(Y), P.segment_length) == kernels.DIVERGED_NONFINITE
