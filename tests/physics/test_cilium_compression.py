"""Tests of the quasi-static compression test (Fig S3B)."""

from __future__ import annotations

import numpy as np
import pytest

from cilia_envs.physics.cilium import CiliumParams
from cilia_envs.physics.cilium.compression import (
    CompressionTest,
    critical_displacement,
    run_compression,
)

TEST = CompressionTest(n_points=21, refine=10)
SAMPLE = CiliumParams().scaled(TEST.scale)
K_SERIES = 1.0 / np.sum(1.0 / SAMPLE.k_s[1:])  # the axial springs below the rigid top segment


@pytest.fixture(scope="module")
def curve():
    return run_compression(CiliumParams(), TEST)


def test_prebuckling_slope_is_the_series_axial_stiffness(curve) -> None:
    slope = curve.force[1] / curve.displacement[1]
    assert slope == pytest.approx(K_SERIES, rel=1e-2)


def test_knee_is_at_the_linear_buckling_load(curve) -> None:
    """The stiff branch ends just before the weightless straight shape loses stability.

    Self-weight (0.25 N for the scaled 25 g sample) and the initial bow both make it buckle
    earlier than the linear load K d_cr, which leaves them out.
    """
    d_cr = critical_displacement(CiliumParams(), TEST)
    force, disp = curve.peak
    assert disp == pytest.approx(d_cr, rel=0.1)
    assert 0.8 * K_SERIES * d_cr < force < K_SERIES * d_cr


def test_stiff_softening_restiffening(curve) -> None:
    f, d = curve.force, curve.displacement
    force, disp = curve.peak
    k = int(np.flatnonzero(d == disp)[0])
    slope = np.diff(f) / np.diff(d)
    plateau = slope[k : k + 3]
    assert np.all(plateau < 0.05 * K_SERIES)  # softening: buckled, the force barely rises
    assert slope[-1] > 5 * plateau.max()  # re-stiffening: nodes lie down on the plate
    assert f[-1] > 5 * force


def test_buckled_shape_lies_on_the_plate(curve) -> None:
    X = curve.shapes[-1]
    assert np.all(X[:, 1] > -1e-4)  # the stiff plate holds it
    assert np.abs(X[:, 0]).max() > 0.2 * SAMPLE.length  # buckled to a side
    assert np.sum(X[:, 1] < 1e-4) >= 3  # several nodes in contact


def test_stiffer_bending_buckles_later() -> None:
    assert critical_displacement(CiliumParams(bending_site="midpoint")) > critical_displacement(
        CiliumParams()
    )


@pytest.mark.parametrize(
    ("field", "value"),
    [("scale", 0.0), ("compression", 1.0), ("n_points", 1), ("bow", 0.0), ("refine", 0)],
)
def test_bad_protocol_is_named(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=f"^{field} must be .*, got {value!r}$"):
        CompressionTest(**{field: value})
