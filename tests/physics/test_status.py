"""A system given the status HELD is not advanced by either engine kernel; the others are."""

from __future__ import annotations

import numpy as np

from cilia_envs.physics.active_solid import ActiveSolid, ActiveSolidParams
from cilia_envs.physics.cilium import CiliumParams, initial_state, kernels
from cilia_envs.physics.status import HELD


def test_the_rigid_kernel_holds_a_system_and_steps_the_others():
    solid = ActiveSolid("square5", ActiveSolidParams(inertia=0.5, noise=0.1), None, n_systems=3)
    state = solid.initial_state(7, init="random")
    controls = {"drive": np.ones((3, 1)), "noise": np.full(3, 0.1), "force": np.zeros((3, 2))}
    args = solid.bound_args(state, 50, **controls, torque=np.zeros(3), records=np.zeros((3, 1, 7)))
    state.status[1] = HELD
    before = state.copy()
    solid.kernel(*args)
    assert state.status[1] == HELD  # the caller puts 0 back
    for name in ("y", "rng"):
        held, stepped = getattr(state, name), getattr(before, name)
        assert held[1].tobytes() == stepped[1].tobytes()
        assert not np.array_equal(held[[0, 2]], stepped[[0, 2]])


def test_the_chain_kernel_holds_a_system_and_steps_the_others():
    p = CiliumParams()
    state = initial_state(p, 2, rng=np.random.default_rng(0))
    before = state.copy()
    top = np.zeros((2, 10, 4))
    status = np.array([HELD, 0], dtype=np.int64)
    done = np.zeros(2, dtype=np.int64)
    kernels.advance(
        state.X, state.V, state.t, np.full(2, p.amplitude(2.0)), kernels.chain_consts(p),
        1.25e-5, 100, 10, top, np.zeros((2, 0, p.n_nodes, 2)), status, done,
    )  # fmt: skip
    assert status.tolist() == [HELD, 0]
    assert done.tolist() == [0, 100]
    assert state.X[0].tobytes() == before.X[0].tobytes()
    assert state.t[0] == before.t[0]
    assert not np.array_equal(state.X[1], before.X[1])
    assert state.t[1] > before.t[1]
