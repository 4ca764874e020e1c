"""Tests of the quasi-static compression test (Fig S3B)."""

from __future__ import annotations

import numpy as np
import pytest

from cilia_envs.physics.cilium import CiliumParams
from cilia_envs.physics.cilium.compression import CompressionTest, run_compression


@pytest.fixture(scope="module")
def curve():
    return run_compression(CiliumParams(), CompressionTest(n_points=41))


def test_prebuckling_slope_is_the_series_axial_stiffness(curve) -> None:
    """Before buckling the chain is a series of the axial springs below the rigid top segment."""
    q = CiliumParams().scaled(5.0)
    k = 1.0 / np.sum(1.0 / q.k_s[1:])
    slope = curve.force[1] / curve.displacement[1]
    assert slope == pytest.approx(k, rel=1e-3)


def test_stiff_softening_restiffening(curve) -> None:
    f_peak, d_peak = curve.peak
    k = int(np.flatnonzero(curve.displacement == d_peak)[0])
    assert 0 < k < curve.force.size - 1
    after = curve.force[k + 1 :]
    low = int(after.argmin())
    assert after[low] < 0.5 * f_peak  # softening after the buckling peak
    assert after[-1] > after[low]
    assert np.all(np.diff(after[low:]) > -1e-9)


def test_buckled_shape_lies_on_the_plate(curve) -> None:
    X = curve.shapes[-1]
    assert np.all(X[:, 1] > -1e-4)  # the stiff plate holds it
    assert np.abs(X[:, 0]).max() > 0.2 * CiliumParams().scaled(5.0).length  # buckled to a side
    assert np.sum(X[:, 1] < 1e-4) >= 3  # several nodes in contact


@pytest.mark.parametrize(
    ("field", "value"), [("scale", 0.0), ("compression", 1.0), ("n_points", 1), ("bow", 0.0)]
)
def test_bad_protocol_is_named(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=f"^{field}="):
        CompressionTest(**{field: value})
