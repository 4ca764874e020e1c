import numpy as np
from numba import njit

from cilia_envs.physics.fastmath import sincos


@njit
def _table(x):
    out = np.empty((2, x.size))
    for i in range(x.size):
        out[0, i], out[1, i] = sincos(x[i])
    return out


def test_sincos_matches_the_c_library_over_a_wide_range():
    x = np.concatenate([np.linspace(-1e5, 1e5, 400_001), np.linspace(-7, 7, 100_001)])
    got = _table(x)
    np.testing.assert_allclose(got[0], np.sin(x), rtol=0, atol=1e-15)
    np.testing.assert_allclose(got[1], np.cos(x), rtol=0, atol=1e-15)


def test_sincos_is_exact_at_the_quadrant_points_and_odd_even():
    x = np.array([0.0, np.pi / 2, np.pi, -np.pi / 2, 3 * np.pi / 2])
    got = _table(x)
    np.testing.assert_allclose(got[0], [0, 1, 0, -1, -1], atol=1e-15)
    np.testing.assert_allclose(got[1], [1, 0, -1, 0, 0], atol=1e-15)
    y = np.linspace(0.01, 20, 1001)
    np.testing.assert_array_equal(_table(-y)[0], -_table(y)[0])
    np.testing.assert_array_equal(_table(-y)[1], _table(y)[1])
