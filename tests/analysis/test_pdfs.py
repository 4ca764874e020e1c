import numpy as np
import pytest
from scipy.stats import norm

from cilia_envs.analysis.pdfs import pdf_1d, pdf_2d


def test_pdf_1d_integrates_to_one_and_matches_a_gaussian_within_counting_noise():
    rng = np.random.default_rng(2)
    n = 50_000
    centers, density = pdf_1d(rng.normal(1.0, 2.0, n), bins=40, range=(-5.0, 7.0))
    width = 12.0 / 40
    assert np.sum(density * width) == pytest.approx(1.0)
    # Conditioned on the range: the exact bin probabilities, renormalised to the range.
    edges = np.append(centers - width / 2, centers[-1] + width / 2)
    probability = np.diff(norm.cdf(edges, 1.0, 2.0))
    inside = n * probability.sum()  # expected count in range; the actual differs by ~0.01%
    expected = probability / probability.sum() / width
    # per-bin standard deviation of the density from binomial counts
    sd = np.sqrt(probability * (1 - probability) * n) / (inside * width)
    assert np.all(np.abs(density - expected) < 5 * sd + 1e-3 * expected)


def test_pdf_1d_leaves_out_samples_outside_the_range_and_accepts_edges():
    centers, density = pdf_1d([0.1, 0.2, 0.6, 5.0], bins=[0.0, 0.5, 1.0])
    np.testing.assert_allclose(centers, [0.25, 0.75])
    np.testing.assert_allclose(density, [2 / 3 / 0.5, 1 / 3 / 0.5])


def test_pdf_2d_is_normalised_and_indexed_a_then_b():
    rng = np.random.default_rng(3)
    a = rng.uniform(0.0, 1.0, 20_000)
    b = rng.uniform(10.0, 14.0, 20_000)
    a_centers, b_centers, density = pdf_2d(a, b, bins=(10, 8), range=((0, 1), (10, 14)))
    assert density.shape == (10, 8)
    assert np.sum(density) * 0.1 * 0.5 == pytest.approx(1.0)
    np.testing.assert_allclose(a_centers, np.arange(10) * 0.1 + 0.05)
    np.testing.assert_allclose(b_centers, 10.25 + 0.5 * np.arange(8))
    # independent uniforms: the joint density is 1 * 1/4 everywhere, ~250 counts a bin
    np.testing.assert_allclose(density, 0.25, rtol=5 / np.sqrt(250))


def test_pdf_2d_puts_a_point_mass_in_the_right_cell():
    *_, density = pdf_2d([0.9, 0.9], [0.1, 0.1], bins=2, range=((0, 1), (0, 1)))
    np.testing.assert_array_equal(density, [[0.0, 0.0], [4.0, 0.0]])


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: pdf_1d([], 10), "at least 1"),
        (lambda: pdf_1d([1.0, np.inf], 10), "finite"),
        (lambda: pdf_1d([1.0, 2.0], 0), "positive integer"),
        (lambda: pdf_1d([1.0, 2.0], 2.5), "positive integer"),
        (lambda: pdf_1d([1.0, 2.0], [0.0, 2.0, 1.0]), "increasing"),
        (lambda: pdf_1d([1.0, 2.0], 10, range=(3.0, 1.0)), "low < high"),
        (lambda: pdf_1d([1.0, 2.0], 10, range=(5.0, 6.0)), "no sample lies inside"),
        (lambda: pdf_2d([1.0, 2.0], [1.0], 10), "a: 2, b: 1"),
        (lambda: pdf_2d([1.0, 2.0], [1.0, 2.0], (1, 2, 3)), "pair"),
        (lambda: pdf_2d([1.0, 2.0], [1.0, 2.0], 4, range=((0, 1),)), r"\(\(a_low"),
    ],
)
def test_invalid_inputs_say_what_is_allowed(call, message):
    with pytest.raises(ValueError, match=message):
        call()
