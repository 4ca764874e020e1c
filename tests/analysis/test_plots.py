import subprocess
import sys
from pathlib import Path

import numpy as np

from cilia_envs.analysis.peaks import find_peaks_1d
from cilia_envs.analysis.plots import plot_pdf_2d, plot_peaks

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_plots_write_png_files(tmp_path):
    rng = np.random.default_rng(13)
    speed = np.abs(rng.normal(1.0, 0.2, 2_000))
    omega = rng.normal(0.0, 0.5, 2_000)
    plot_pdf_2d(speed, omega, tmp_path / "map.png", bins=20)
    plot_peaks(omega, find_peaks_1d(omega, bins=40), tmp_path / "peaks.png", "omega", bins=40)
    for name in ("map.png", "peaks.png"):
        assert (tmp_path / name).read_bytes().startswith(PNG_SIGNATURE)


def test_importing_the_analysis_modules_does_not_import_matplotlib():
    modules = ("kinematics", "pdfs", "peaks", "modes", "switching", "track", "plots")
    code = (
        "import sys\n"
        + "".join(f"import cilia_envs.analysis.{name}\n" for name in modules)
        + "print('matplotlib' in sys.modules)"
    )
    root = Path(__file__).resolve().parents[2]  # python -c puts the working directory first
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=root
    )
    assert result.stdout.strip() == "False"
