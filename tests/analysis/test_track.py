import numpy as np
import pytest

from cilia_envs.analysis.track import second_moment, trapped_fraction, vx_pdf


def test_trapped_fraction_is_the_weight_below_the_threshold():
    vx = np.array([0.0, 0.05, -0.05, 0.1, -1.0, 1.0, 0.9, -0.95])
    assert trapped_fraction(vx, threshold=0.1) == pytest.approx(3 / 8)  # strict: 0.1 excluded
    assert trapped_fraction(vx, threshold=2.0) == 1.0


def test_second_moment_of_a_reversing_walker_is_v0_squared():
    vx = np.tile([1.5, -1.5], 50)
    assert second_moment(vx) == pytest.approx(2.25)
    assert second_moment(np.zeros(10)) == 0.0


def test_vx_pdf_is_symmetric_with_a_bin_centred_on_zero():
    rng = np.random.default_rng(12)
    vx = np.concatenate([rng.normal(-1.0, 0.1, 10_000), rng.normal(1.0, 0.1, 10_000)])
    centers, density = vx_pdf(vx, bins=51, limit=2.0)
    np.testing.assert_allclose(centers, -centers[::-1], atol=1e-12)
    assert centers[25] == pytest.approx(0.0, abs=1e-12)
    assert np.sum(density) * (4.0 / 51) == pytest.approx(1.0)
    # the bimodal reversing regime: the density at +-1 is far above the one at 0
    assert density[np.argmin(np.abs(centers - 1.0))] > 100 * max(density[25], 1e-3)
    default_centers, _ = vx_pdf(vx)
    assert default_centers[-1] + default_centers[0] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: trapped_fraction([0.1], 0.0), "threshold"),
        (lambda: trapped_fraction([], 0.1), "at least 1"),
        (lambda: second_moment([np.nan]), "finite"),
        (lambda: vx_pdf([0.1], limit=-1.0), "limit"),
        (lambda: vx_pdf([0.1], bins=0), "positive integer"),
    ],
)
def test_invalid_inputs_say_what_is_allowed(call, message):
    with pytest.raises(ValueError, match=message):
        call()
