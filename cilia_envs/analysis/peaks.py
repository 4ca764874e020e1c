"""Peaks of Gaussian-filtered distributions: v0 and omega0+- with FWHM error bars.

The paper (main text "Analysis of the probability distributions", SI 1.D.3, Fig. S10) reads the
cruise velocity v0 off the peak of the |V| distribution at large |V| (the translational lobe),
and the rotation rates omega0- < 0 < omega0+ off the peaks of the omega distribution at finite
omega (the two rotational lobes), after a light Gaussian filtering of the histograms; the error
bars are the full width at half maximum measured relative to the nearby minima.

Procedure of :func:`find_peaks_1d`, for a histogram density ``p_j`` on ``n`` equal bins of
width ``dx`` holding ``N`` samples:

1. Smooth: ``s = gaussian_filter1d(p, smoothing_bins, mode="reflect")`` (width in bins; 0 means
   no smoothing). Reflecting at the ends keeps a distribution that piles up at an end (e.g.
   |V| at 0) maximal there, so it gives no spurious interior peak.
2. Candidates: the interior local maxima of ``s`` (``scipy.signal.find_peaks``; a maximum in
   the first or last bin is not a peak).
3. Prominence rule: a candidate is kept when its prominence (height above the higher of the two
   minima that separate it from higher ground, ``scipy.signal.peak_prominences``) is at least
   ``rel_prominence * max(s)`` and at least ``noise_z`` times the standard deviation of ``s``
   at the peak due to counting noise, ``sigma_s = sqrt(s_peak * sum(g**2) / (N * dx))`` with
   ``g`` the smoothing kernel (Poisson counts; ``sum(g**2) ~ 1 / (2 sqrt(pi) smoothing_bins)``).
   The first bound drops minor bumps, the second drops bumps a finite sample makes by chance.
4. Height: the vertex of the parabola through the peak bin of ``s`` and its two neighbours.
   Position (``refine``):

   * ``"kde"`` (default): the maximum of the Gaussian kernel density estimate of the samples
     themselves, ``f(x) = sum_i exp(-(x_i - x)^2 / (2 h^2))``, with the bandwidth of the
     filtered histogram, ``h = dx sqrt(smoothing_bins^2 + 1/12)`` (the filter's variance plus
     the bin's, ``dx^2 / 12``), so ``f`` is the filtered histogram without its binning. It is
     found by Newton's method on ``f'`` (a mean-shift step where ``f'' >= 0``) from the
     parabola's vertex, kept inside the peak's half-maximum interval ``[low, high]``, on the
     samples within ``6 h`` of it. The parabola alone is biased by the bin quantisation on
     peaks narrower than a few bins: a delta at ``x`` in the bin centred on ``c`` gives a
     filtered histogram symmetric about ``c``, so up to half a bin off (1.2% for the noiseless
     vortex rate at the ``stats`` range); the KDE's maximum is ``x`` itself.
   * ``"parabola"``: the vertex of the parabola (the only position before the KDE).
5. FWHM relative to the nearby minima: on each side, ``m`` is the minimum of ``s`` between the
   peak and the next kept peak on that side (or the end of the range), and the half-maximum
   crossing is where ``s`` first falls to ``m + (height - m) / 2``, interpolated linearly between
   bin centres. These crossings are :attr:`Peak.low` and :attr:`Peak.high`.

A peak is "at a finite value" when its half-maximum interval excludes zero (``low > 0`` or
``high < 0``); a lobe that is not resolved from zero (the static or the translational lobe of
the omega distribution) is therefore never reported as a rotation rate.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import gaussian_filter1d
from scipy.signal import find_peaks, peak_prominences

from cilia_envs.analysis.pdfs import Range, histogram_1d
from cilia_envs.validation import check_positive, finite_1d

#: Default number of bins of the histograms (the paper's figures use 50-100).
DEFAULT_BINS = 100
#: Default Gaussian filter width in bins: small enough to leave the peaks' shapes unchanged.
DEFAULT_SMOOTHING_BINS = 1.5
#: How a peak's position is refined below the bin width (module docstring, step 4).
REFINEMENTS = ("kde", "parabola")
#: Half-width of the window of samples the KDE refinement sums over, in bandwidths.
_KDE_WINDOW = 6.0
#: Newton iterations allowed for the KDE's maximum (it converges in a handful).
_KDE_ITERATIONS = 50


@dataclass(frozen=True)
class Peak:
    """A peak of a distribution, in the units of the samples.

    Attributes:
        position: abscissa of the maximum of the density (the KDE's by default; see
            :func:`find_peaks_1d`'s ``refine``).
        low: half-maximum crossing below ``position`` (relative to the nearby minimum).
        high: half-maximum crossing above ``position``; ``high - low`` is the FWHM.
        height: filtered histogram density at its maximum, the parabola's vertex (inverse
            units of the samples).
    """

    position: float
    low: float
    high: float
    height: float

    def __post_init__(self) -> None:
        if not self.low <= self.position <= self.high:
            raise ValueError(
                f"a peak needs low <= position <= high, got {self.low}, {self.position}, "
                f"{self.high}"
            )

    @property
    def fwhm(self) -> float:
        """Full width at half maximum, ``high - low``."""
        return self.high - self.low


@dataclass(frozen=True)
class SmoothedPdf:
    """A histogram density and its Gaussian-filtered version (Fig. S10's gray and black).

    Attributes:
        centers: bin centres, shape (n,).
        raw: normalised histogram density, shape (n,).
        smoothed: the filtered density, shape (n,).
        count: number of samples inside the range.
        noise: standard deviation of ``smoothed`` from counting noise, shape (n,).
    """

    centers: NDArray[np.float64]
    raw: NDArray[np.float64]
    smoothed: NDArray[np.float64]
    count: int
    noise: NDArray[np.float64]


def smoothed_pdf(
    samples: ArrayLike,
    bins: int = DEFAULT_BINS,
    range: Range | None = None,
    smoothing_bins: float = DEFAULT_SMOOTHING_BINS,
) -> SmoothedPdf:
    """Return the histogram density of ``samples`` and its Gaussian-filtered version.

    Args:
        samples: shape (N,), finite.
        bins: number of equal bins (>= 3).
        range: ``(low, high)``, or None for the samples' extent.
        smoothing_bins: Gaussian filter width in bins (>= 0; 0 for none).

    Returns:
        The raw and filtered densities and the counting noise of the filtered one (steps 1
        and 3 of the module docstring).

    Raises:
        ValueError: on invalid samples, bins, range or smoothing width.
    """
    if isinstance(bins, bool) or not isinstance(bins, int | np.integer) or bins < 3:
        raise ValueError(f"bins must be an integer >= 3 for peak detection, got {bins!r}")
    width = check_positive("smoothing_bins", smoothing_bins, allow_zero=True)
    edges, counts = histogram_1d(samples, bins, range)
    count = int(counts.sum())
    dx = float(edges[1] - edges[0])
    raw = counts / (count * dx)
    if width > 0:
        smoothed = gaussian_filter1d(raw, width, mode="reflect")
        impulse = np.zeros(2 * int(4 * width + 0.5) + 1)  # the filter's support, truncate=4
        impulse[impulse.size // 2] = 1.0
        kernel_sq = float(np.sum(gaussian_filter1d(impulse, width, mode="constant") ** 2))
    else:
        smoothed, kernel_sq = raw, 1.0
    noise = np.sqrt(smoothed * kernel_sq / (count * dx))
    centers = 0.5 * (edges[1:] + edges[:-1])
    return SmoothedPdf(centers=centers, raw=raw, smoothed=smoothed, count=count, noise=noise)


def find_peaks_1d(
    samples: ArrayLike,
    bins: int = DEFAULT_BINS,
    range: Range | None = None,
    smoothing_bins: float = DEFAULT_SMOOTHING_BINS,
    rel_prominence: float = 0.05,
    noise_z: float = 4.0,
    refine: str = "kde",
) -> list[Peak]:
    """Return the peaks of the Gaussian-filtered distribution of ``samples``, by position.

    The procedure (smoothing, prominence rule, sub-bin position, FWHM relative to the nearby
    minima) is the module docstring's.

    Args:
        samples: shape (N,), finite.
        bins: number of equal bins (>= 3).
        range: ``(low, high)`` of the histogram, or None for the samples' extent.
        smoothing_bins: Gaussian filter width in bins (>= 0).
        rel_prominence: smallest prominence kept, as a fraction of the highest filtered
            density (in [0, 1)).
        noise_z: smallest prominence kept, in standard deviations of the counting noise at the
            peak (>= 0).
        refine: sub-bin position, ``"kde"`` (the samples' kernel density maximum) or
            ``"parabola"`` (through the filtered histogram's top three bins).

    Returns:
        The peaks, sorted by position (empty if the density has no interior maximum that
        passes the prominence rule).

    Raises:
        ValueError: on invalid samples, bins, range, smoothing width, thresholds or
            refinement.
    """
    if not 0 <= rel_prominence < 1:
        raise ValueError(f"rel_prominence must be in [0, 1), got {rel_prominence!r}")
    z = check_positive("noise_z", noise_z, allow_zero=True)
    if refine not in REFINEMENTS:
        raise ValueError(f"refine must be one of {REFINEMENTS}, got {refine!r}")
    pdf = smoothed_pdf(samples, bins, range, smoothing_bins)
    s = pdf.smoothed
    candidates, _ = find_peaks(s)
    if candidates.size == 0:
        return []
    prominence = peak_prominences(s, candidates)[0]
    floor = np.maximum(rel_prominence * s.max(), z * pdf.noise[candidates])
    kept = candidates[(prominence >= floor) & (prominence > 0)]
    bounds = np.concatenate(([0], kept, [s.size - 1]))
    peaks = [
        _measure(pdf.centers, s, p, int(left), int(right))
        for left, p, right in zip(bounds[:-2], kept, bounds[2:], strict=True)
    ]
    if refine == "parabola":
        return peaks
    values = np.asarray(samples, dtype=float).ravel()  # finite: smoothed_pdf checked them
    dx = float(pdf.centers[1] - pdf.centers[0])
    h = dx * np.sqrt(float(smoothing_bins) ** 2 + 1.0 / 12.0)
    edges = (float(pdf.centers[0]) - 0.5 * dx, float(pdf.centers[-1]) + 0.5 * dx)
    return [replace(peak, position=_kde_mode(values, edges, peak, h)) for peak in peaks]


def _kde_mode(
    values: NDArray[np.float64], edges: tuple[float, float], peak: Peak, h: float
) -> float:
    """The maximum of the Gaussian KDE of ``values`` with bandwidth ``h`` inside ``peak``.

    Only the samples inside the histogram's range ``edges`` and within ``6 h`` of the peak's
    half-maximum interval count (the same samples as the histogram's, and the rest weigh less
    than 1e-8 of the peak).

    Newton's method on ``f'`` from ``peak.position``, ``f(x) = sum exp(-u_i^2 / 2)`` with
    ``u_i = (x_i - x) / h``: ``f' = S1 / h`` and ``f'' = (S2 - S0) / h^2`` with
    ``S_k = sum u_i^k exp(-u_i^2 / 2)``, so the Newton step is ``-h S1 / (S2 - S0)``; where
    ``f''`` is not negative, the mean-shift step ``h S1 / S0`` instead (an ascent step). Steps
    are at most ``h`` and every iterate is clipped to ``[peak.low, peak.high]``.
    """
    lo, hi = peak.low, peak.high
    start, stop = max(lo - _KDE_WINDOW * h, edges[0]), min(hi + _KDE_WINDOW * h, edges[1])
    near = values[(values >= start) & (values <= stop)]
    x = peak.position
    for _ in range(_KDE_ITERATIONS):
        u = (near - x) / h
        w = np.exp(-0.5 * u * u)
        s0, s1, s2 = w.sum(), (w * u).sum(), (w * u * u).sum()
        curvature = s2 - s0
        step = -h * s1 / curvature if curvature < 0 else h * s1 / s0
        new = min(max(x + float(np.clip(step, -h, h)), lo), hi)
        if abs(new - x) <= 1e-10 * h:
            x = new
            break
        x = new
    return float(x)


def _measure(
    centers: NDArray[np.float64], s: NDArray[np.float64], p: int, left: int, right: int
) -> Peak:
    """Measure the peak at bin ``p`` of ``s``; its neighbouring peaks are at ``left``, ``right``."""
    dx = centers[1] - centers[0]
    curvature = s[p - 1] - 2 * s[p] + s[p + 1]
    shift = 0.5 * (s[p - 1] - s[p + 1]) / curvature if curvature < 0 else 0.0
    height = s[p] - 0.25 * (s[p - 1] - s[p + 1]) * shift
    low = _half_crossing(centers, s, p, height, left)
    high = _half_crossing(centers, s, p, height, right)
    return Peak(position=float(centers[p] + shift * dx), low=low, high=high, height=float(height))


def _half_crossing(
    centers: NDArray[np.float64], s: NDArray[np.float64], p: int, height: float, end: int
) -> float:
    """Return the half-maximum crossing of the peak at bin ``p`` on the side of bin ``end``.

    The level is half-way from ``height`` down to the minimum of ``s`` between ``p`` and
    ``end``; the crossing is the first bin at or below it, walking from ``p`` towards ``end``,
    interpolated linearly with the bin before it.
    """
    step = -1 if end < p else 1
    path = np.arange(p, end + step, step)
    level = s[path].min() + 0.5 * (height - s[path].min())
    first = int(np.argmax(s[path] <= level))  # >= 1: s[p] > level, and the minimum is <= level
    outer, inner = path[first], path[first - 1]
    fraction = (s[inner] - level) / (s[inner] - s[outer])
    return float(centers[inner] + step * fraction * (centers[1] - centers[0]))


def cruise_speed_peak(
    speed: ArrayLike,
    bins: int = DEFAULT_BINS,
    range: Range | None = None,
    smoothing_bins: float = DEFAULT_SMOOTHING_BINS,
    min_speed: float = 0.0,
    rel_prominence: float = 0.05,
    noise_z: float = 4.0,
    refine: str = "kde",
) -> Peak | None:
    """Return the translational peak of the |V| distribution (its position is v0), or None.

    It is the peak at the largest |V| among those at finite speed, i.e. whose half-maximum
    crossing ``low`` exceeds ``min_speed`` (SI 1.D.3: of the two peaks of |V|, the one at small
    |V| belongs to the rotational lobes, the one at large |V| to the translational lobe).

    From |V| alone a walker that only rotates (a single peak at small but finite |V|) cannot be
    told from a slow translator; pass ``min_speed`` (a lower bound of the expected v0), or the
    speeds of the samples at small |omega| only, to exclude that case.

    Args:
        speed: |V| samples, shape (N,), >= 0 (L/T).
        bins: number of equal bins (>= 3).
        range: histogram range; None uses ``(0, max(speed))``.
        smoothing_bins: Gaussian filter width in bins (>= 0).
        min_speed: the peak's lower half-maximum crossing must exceed this (L/T, >= 0).
        rel_prominence: as in :func:`find_peaks_1d`.
        noise_z: as in :func:`find_peaks_1d`.
        refine: as in :func:`find_peaks_1d`.

    Returns:
        The peak, or None when no peak lies at finite speed.

    Raises:
        ValueError: on invalid inputs, including negative speeds.
    """
    values = finite_1d("speed", speed)
    if values.min() < 0:
        raise ValueError(f"speed must be >= 0 (it is |V|), got a minimum of {values.min()}")
    floor = check_positive("min_speed", min_speed, allow_zero=True)
    if range is None and values.max() > 0:
        range = (0.0, float(values.max()))
    peaks = find_peaks_1d(values, bins, range, smoothing_bins, rel_prominence, noise_z, refine)
    finite = [peak for peak in peaks if peak.low > floor]
    return finite[-1] if finite else None


def rotation_peaks(
    omega: ArrayLike,
    bins: int = DEFAULT_BINS,
    range: Range | None = None,
    smoothing_bins: float = DEFAULT_SMOOTHING_BINS,
    min_rate: float = 0.0,
    rel_prominence: float = 0.05,
    noise_z: float = 4.0,
    refine: str = "kde",
) -> list[Peak]:
    """Return the rotational peaks of the omega distribution (omega0- and omega0+), by position.

    They are the peaks at finite rotation rate: those whose half-maximum interval lies beyond
    ``min_rate`` on one side of zero (``low > min_rate`` or ``high < -min_rate``), which leaves
    out the translational (and static) lobe at omega ~ 0.

    Args:
        omega: rotation-rate samples, shape (N,) (rad/T).
        bins: number of equal bins (>= 3).
        range: histogram range; None uses ``(-max|omega|, max|omega|)``, symmetric about 0.
        smoothing_bins: Gaussian filter width in bins (>= 0).
        min_rate: the half-maximum interval must exclude ``[-min_rate, min_rate]`` (>= 0).
        rel_prominence: as in :func:`find_peaks_1d`.
        noise_z: as in :func:`find_peaks_1d`.
        refine: as in :func:`find_peaks_1d`.

    Returns:
        The peaks sorted by position (negative, clockwise, first); empty if there are none.

    Raises:
        ValueError: on invalid inputs.
    """
    values = finite_1d("omega", omega)
    floor = check_positive("min_rate", min_rate, allow_zero=True)
    extent = float(np.abs(values).max())
    if range is None and extent > 0:
        range = (-extent, extent)
    peaks = find_peaks_1d(values, bins, range, smoothing_bins, rel_prominence, noise_z, refine)
    return [peak for peak in peaks if peak.low > floor or peak.high < -floor]
