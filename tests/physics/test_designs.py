import math

import numpy as np
import pytest

from cilia_envs.physics import designs
from cilia_envs.physics.designs import UnitKind


@pytest.mark.parametrize("n", [1, 2, 5, 10])
def test_square_inertia_matches_closed_form(n):
    d = designs.square(n)
    assert d.n_units == n * n
    assert d.inertia == pytest.approx(n * n * (n * n - 1) / 6)  # 2 n sum_k (k - (n-1)/2)^2
    np.testing.assert_allclose(d.positions.mean(axis=0), 0, atol=1e-12)
    assert d.is_polar


def test_bidirectional_units_are_bistable_along_e_par():
    d = designs.bidirectional(5)
    assert np.all(d.kinds == UnitKind.BISTABLE)
    np.testing.assert_allclose(d.axis_vectors, np.tile([1.0, 0.0], (25, 1)))


def test_ring_axes_are_azimuthal_and_neighbours_one_spacing_apart():
    d = designs.birotational_ring(16)
    r = d.positions
    np.testing.assert_allclose(np.sum(d.axis_vectors * r, axis=1), 0, atol=1e-12)
    cross = r[:, 0] * d.axis_vectors[:, 1] - r[:, 1] * d.axis_vectors[:, 0]
    assert np.all(cross > 0)  # counter-clockwise
    assert np.linalg.norm(r[1] - r[0]) == pytest.approx(1.0)
    assert d.max_rotation_rate == pytest.approx(math.sqrt(d.n_units / d.inertia))


def test_custom_layout_is_centred_and_keeps_kinds():
    d = designs.custom([[0, 0], [2, 0], [0, 2]], kinds=[0, 1, 1], axes=[0.3, 0.0, 1.0])
    np.testing.assert_allclose(d.positions.mean(axis=0), 0, atol=1e-12)
    assert d.axes[0] == 0.0  # polar units carry no axis
    assert d.kinds.tolist() == [0, 1, 1]
    with pytest.raises(ValueError, match="read-only"):
        d.positions[0, 0] = 1.0  # read-only


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((np.zeros((0, 2)),), "non-empty"),
        ((np.zeros((3, 3)),), r"\(N, 2\)"),
        (([[0, 0], [0, 0]],), "same position"),
        (([[0, 0], [1, 0]], [0, 7]), "UnitKind"),
        (([[0, np.nan], [1, 0]],), "finite"),
    ],
)
def test_bad_layouts_are_rejected(args, message):
    with pytest.raises(ValueError, match=message):
        designs.custom(*args)


def test_named_designs_and_unknown_name():
    assert designs.get_design("square10").n_units == 100
    assert designs.get_design("ring16").n_units == 16
    with pytest.raises(ValueError, match="allowed"):
        designs.get_design("hexagon")
    with pytest.raises(ValueError, match="positive integer"):
        designs.square(0)
