"""Statistics of walker trajectories: the paper's analysis pipeline (main text and SI 1.D).

The modules are independent and import only NumPy and SciPy (plus numba for the mode
classifier's kernel), so ``import cilia_envs.analysis`` is cheap:

- :mod:`~cilia_envs.analysis.kinematics`: body-frame velocities (V_par, V_perp, omega) from a
  pose trajectory, and the loader for the ArUco tracker's CSV files.
- :mod:`~cilia_envs.analysis.pdfs`: normalised 1D and 2D probability densities
  (|V|-omega and V_par-V_perp planes).
- :mod:`~cilia_envs.analysis.peaks`: peaks of Gaussian-filtered distributions with FWHM error
  bars (cruise velocity v0, rotation rates omega0+-; SI 1.D.3 and Fig. S10).
- :mod:`~cilia_envs.analysis.modes`: locomotion-mode classification with hysteresis.
- :mod:`~cilia_envs.analysis.switching`: switching events, rates, dwell times, and the fraction
  of switches near a collision.
- :mod:`~cilia_envs.analysis.track`: 1D statistics (trapped weight, <V_x^2>, V_x PDF).
- :mod:`~cilia_envs.analysis.plots`: optional figures (imports matplotlib when called).

See ``docs/analysis.md`` for the definitions.
"""
