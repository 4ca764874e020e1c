"""The compiled pairwise sum gives NumPy's ``np.sum`` and ``mean`` bits, at every length."""

from __future__ import annotations

import numpy as np
import pytest

from cilia_envs.envs.pairwise_sum import numpy_sum


@pytest.mark.parametrize("n", [*range(1, 140), 255, 256, 257, 1000, 4097])
def test_the_pairwise_sum_is_numpys(n):
    values = np.random.default_rng(n).uniform(0.0, 6.0, n)
    assert numpy_sum(values, 0, n) == np.sum(values)
    rows = values.reshape(1, n)
    assert numpy_sum(values, 0, n) / n == rows.mean(axis=1, keepdims=True)[0, 0]


def test_a_sum_of_a_part_of_an_array_starts_where_asked():
    values = np.arange(300.0)
    assert numpy_sum(values, 100, 150) == np.sum(values[100:250])
