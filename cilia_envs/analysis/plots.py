"""Optional figures of the analysis; matplotlib (Agg backend) is imported only when called."""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike

import numpy as np
from numpy.typing import ArrayLike

from cilia_envs.analysis.pdfs import pdf_2d
from cilia_envs.analysis.peaks import DEFAULT_BINS, DEFAULT_SMOOTHING_BINS, Peak, smoothed_pdf


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_pdf_2d(
    a: ArrayLike,
    b: ArrayLike,
    path: str | PathLike[str],
    bins: int = 100,
    labels: tuple[str, str] = ("|V|", "omega"),
) -> None:
    """Write the joint PDF of ``(a, b)`` with a log colour scale, as Fig. 4A and S9D/E.

    Args:
        a: x-axis samples, shape (N,), e.g. |V|.
        b: y-axis samples, shape (N,), e.g. omega.
        path: image file to write (its suffix picks the format: .png, .pdf, ...).
        bins: number of bins per axis.
        labels: the axis labels.
    """
    from matplotlib.colors import LogNorm

    plt = _pyplot()
    a_centers, b_centers, density = pdf_2d(a, b, bins)
    positive = np.where(density > 0, density, np.nan)
    figure, axes = plt.subplots(figsize=(4.5, 3.5), layout="constrained")
    mesh = axes.pcolormesh(a_centers, b_centers, positive.T, norm=LogNorm(), shading="nearest")
    figure.colorbar(mesh, ax=axes, label="PDF")
    axes.set_xlabel(labels[0])
    axes.set_ylabel(labels[1])
    figure.savefig(path, dpi=150)
    plt.close(figure)


def plot_peaks(
    samples: ArrayLike,
    peaks: Sequence[Peak],
    path: str | PathLike[str],
    label: str = "|V|",
    bins: int = DEFAULT_BINS,
    smoothing_bins: float = DEFAULT_SMOOTHING_BINS,
) -> None:
    """Write a peak-determination panel as Fig. S10B/C: raw PDF in gray, filtered in black.

    The peaks are marked at their positions with their FWHM (``low`` to ``high``) as error
    bars at half height. Pass the same ``bins`` and ``smoothing_bins`` (and range) that found
    the peaks.

    Args:
        samples: the samples, shape (N,).
        peaks: the peaks found in them (:mod:`cilia_envs.analysis.peaks`).
        path: image file to write.
        label: the x-axis label.
        bins: number of bins.
        smoothing_bins: Gaussian filter width in bins.
    """
    plt = _pyplot()
    pdf = smoothed_pdf(samples, bins, smoothing_bins=smoothing_bins)
    figure, axes = plt.subplots(figsize=(4.5, 3.0), layout="constrained")
    axes.plot(pdf.centers, pdf.raw, color="0.7", label="raw")
    axes.plot(pdf.centers, pdf.smoothed, color="k", label="filtered")
    for peak in peaks:
        axes.errorbar(
            peak.position,
            peak.height / 2,
            xerr=[[peak.position - peak.low], [peak.high - peak.position]],
            fmt="o",
            color="tab:red",
            capsize=3,
        )
        axes.axvline(peak.position, color="tab:red", lw=0.8, ls="--")
    axes.set_xlabel(label)
    axes.set_ylabel("PDF")
    axes.legend(frameon=False)
    figure.savefig(path, dpi=150)
    plt.close(figure)
