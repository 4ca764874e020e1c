"""How the plate's vibration strength Gamma sets the active solid's controls, and physical units.

The rigid active-solid model (:mod:`cilia_envs.physics.active_solid`) is dimensionless: lengths
in inter-cilia spacings ``l0``, times in ``l0 / V0``, with three parameters ``M``, ``tau_n``,
``D``. The experiments control the peak plate acceleration ``Gamma = A (2 pi f)^2 / g`` (main
text; ``f = 40`` Hz in Figs 1–4B). The paper gives no formula linking the two; this module is
the package's documented, swappable one (``docs/envs/vibration.md`` shows its calibration).

## The map
Every walker is simulated in *fixed* units: ``l0`` and ``t0 = l0 / V_ref``, with ``V_ref`` the
cruise speed at a reference acceleration ``Gamma_ref``. With the excess acceleration

    u(Gamma) = max(0, (Gamma - Gamma_c) / (Gamma_ref - Gamma_c)),

the cruise speed is ``V0(Gamma) = V_ref u^p`` (zero below the onset ``Gamma_c``: cilia that do
not leave the plate do not walk) and the engine's controls for one control interval are

    drive      a(Gamma)   = V0 / V_ref = u^p                 (multiplies the active forces)
    engine M   M_e        = m V_ref / (gamma l0) = inertia    (constant: m and gamma are fixed)
    engine D   D_e(Gamma) = D_theta l_a / V_ref = a D(Gamma)  (noise amplitude per t0)

In the paper's own units (time ``l0 / V0(Gamma)``) the same dynamics has

    M(Gamma) = m V0 / (gamma l0) = inertia * a(Gamma)        (grows with Gamma, as the issue asks)
    D(Gamma) = D_theta l_a / V0 = min(noise u^q, noise_max)  (mechanical noise, q = noise_exponent)

(rescale ``V = a U``, ``t = s / a`` in ``M_e V' + V = a P``: ``(M_e a) U' + U = P``, and the
noise variance ``2 D_e dt / tau_n = 2 (D_e / a) ds / tau_n``). So ``inertia`` and ``noise`` are
the paper's ``M`` and ``D`` at ``Gamma_ref``, and one field per effect moves them with Gamma.
Below the onset the drive and the noise are zero: the walker is static. ``noise_max`` caps the
paper-unit noise below the order/disorder threshold (``D* = 0.5``): past it the model's walker
only jitters, while the paper's keeps walking, erratically, up to the largest Gamma.

Which regime a walker is in follows from the paper-unit ``M(Gamma)`` and ``D(Gamma)``: on a
track, small ``M`` traps the walker at the walls and larger ``M`` makes it reverse (SI Figs S7H,
S8H), while ``D`` near the order/disorder threshold lets it reverse spontaneously (erratic); in
2D, larger ``M`` favours rotation and larger ``D`` (below disorder) translation. The presets
:meth:`VibrationMap.bidirectional` and :meth:`VibrationMap.isotropic` are calibrated on those
measurements (``experiments/calibrate_vibration.py``).

## Physical units
``length_unit_cm = spacing_cm`` (``l0``) and ``time_unit_s = spacing_cm / speed_cm_s``
(``t0``). The 5x5 walkers have a 27 mm body with 5 cilia per side, ``l0 = 5.4`` mm; the 10x10
walker has 3 mm spacing (SI section 1.A). The frequency ``f`` enters only the plate amplitude
:meth:`VibrationMap.plate_amplitude_mm`: the paper calibrates locomotion at 40 Hz and gives no
frequency dependence of ``V0`` to model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from cilia_envs.physics.designs import Design, UnitKind

#: Standard gravity (m s^-2), as in the paper's Gamma = A (2 pi f)^2 / g.
GRAVITY = 9.81


@runtime_checkable
class GammaMap(Protocol):
    """What an environment needs from a Gamma map (implement it to pass your own map).

    Attributes:
        inertia: engine ``M_e`` (constant over an episode), in ``t0``.
        tau_n: alignment length ``tau_n`` (``l0``).
        time_unit_s: ``t0`` in seconds.
        length_unit_cm: ``l0`` in centimetres.
    """

    inertia: float
    tau_n: float

    @property
    def time_unit_s(self) -> float:
        """Seconds per model time unit ``t0``."""
        ...

    @property
    def length_unit_cm(self) -> float:
        """Centimetres per model length unit ``l0``."""
        ...

    def controls(self, gamma: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Engine ``(drive, noise)`` arrays for peak accelerations ``gamma`` (same shape)."""
        ...


def _require(name: str, value: float, lower: float, strict: bool, upper: float = math.inf) -> None:
    ok = math.isfinite(value) and (value > lower if strict else value >= lower) and value < upper
    if not ok:
        relation = ">" if strict else ">="
        bound = "" if math.isinf(upper) else f" and < {upper}"
        raise ValueError(f"{name} must be finite and {relation} {lower}{bound}, got {value!r}")


@dataclass(frozen=True)
class VibrationMap:
    """Power-law map from the peak plate acceleration Gamma to the engine's controls.

    Attributes:
        gamma_onset: ``Gamma_c``, onset of motion (dimensionless; paper: static for
            Gamma < 1).
        gamma_ref: ``Gamma_ref`` > ``Gamma_c``, where the cruise speed is ``speed_cm_s`` and the
            paper-unit ``M``, ``D`` equal ``inertia``, ``noise``.
        speed_exponent: ``p`` in ``V0 = V_ref u^p`` (> 0).
        inertia: ``M`` at ``Gamma_ref`` = the engine's constant ``M_e`` (>= 0, ``t0``).
        noise: paper-unit ``D`` at ``Gamma_ref`` (>= 0).
        noise_exponent: ``q`` in ``D(Gamma) = min(noise u^q, noise_max)`` (>= 0).
        noise_max: cap of the paper-unit ``D`` (>= 0).
        tau_n: alignment length ``tau_n`` (> 0, ``l0``; paper 0.5).
        speed_cm_s: ``V_ref``, cruise speed at ``Gamma_ref`` (cm/s, > 0; paper: order cm/s).
        spacing_cm: ``l0``, inter-cilia spacing (cm, > 0; 0.54 for the 5x5 walkers).
        frequency_hz: plate frequency ``f`` (Hz, > 0; paper 40).
    """

    gamma_onset: float = 1.0
    gamma_ref: float = 2.0
    speed_exponent: float = 1.0
    inertia: float = 2.0
    noise: float = 0.025
    noise_exponent: float = 3.0
    noise_max: float = 0.27
    tau_n: float = 0.5
    speed_cm_s: float = 1.08
    spacing_cm: float = 0.54
    frequency_hz: float = 40.0

    def __post_init__(self) -> None:
        _require("gamma_onset", self.gamma_onset, 0.0, strict=False)
        _require("gamma_ref", self.gamma_ref, self.gamma_onset, strict=True)
        _require("speed_exponent", self.speed_exponent, 0.0, strict=True)
        _require("inertia", self.inertia, 0.0, strict=False)
        _require("noise", self.noise, 0.0, strict=False)
        _require("noise_exponent", self.noise_exponent, 0.0, strict=False)
        _require("noise_max", self.noise_max, 0.0, strict=False)
        _require("tau_n", self.tau_n, 0.0, strict=True)
        _require("speed_cm_s", self.speed_cm_s, 0.0, strict=True)
        _require("spacing_cm", self.spacing_cm, 0.0, strict=True)
        _require("frequency_hz", self.frequency_hz, 0.0, strict=True)

    @classmethod
    def bidirectional(cls) -> VibrationMap:
        """The 1D bidirectional 5x5 walker (Figs 1–2): trapped, reversing, erratic regimes.

        ``M(Gamma) = 2 u`` crosses the trapped/reversing transition of the bidirectional
        track (near ``M = 2`` for ``D`` of a few 1e-2) at ``Gamma = 2``, and
        ``D(Gamma) = min(0.025 u^3, 0.27)`` reaches the onset of spontaneous reversals (``D``
        about 0.2–0.25) at ``Gamma = 3``.
        """
        return cls()

    @classmethod
    def isotropic(cls, spacing_cm: float = 0.54) -> VibrationMap:
        """The isotropic walkers (Figs 3–5) in the disk arena.

        Larger ``M`` favours rotation and larger ``D`` (below disorder) translation, so the
        speed grows slowly, ``V0 = V_ref u^0.5`` (``M(Gamma) = 4 u^0.5``), while
        ``D(Gamma) = min(0.1 u, 0.35)`` rises into the switching regime: rotations are most
        frequent near Gamma = 2 and give way to translation at larger Gamma. Use
        ``spacing_cm=0.3`` for the 10x10 walker.
        """
        return cls(
            inertia=4.0,
            speed_exponent=0.5,
            noise=0.1,
            noise_exponent=1.0,
            noise_max=0.35,
            spacing_cm=spacing_cm,
        )

    @classmethod
    def isotropic_erratic(cls, spacing_cm: float = 0.54) -> VibrationMap:
        """:meth:`isotropic` over the plate's whole range, up to its erratic end (2D default).

        The same law, ``M(Gamma) = 4 u^0.5``, ``D(Gamma) = min(0.1 u, 0.5)``, with the noise
        capped at the SI's order/disorder threshold ``D* = 0.5`` instead of 0.35, reached at
        Gamma = 6, the top of the envs' range. That is the paper's erratic regime at strong
        driving (Fig 2A-iii: spontaneous reversals, the walker may escape): in the model the
        cilia disorder there (56% of the time neither mode at Gamma = 6,
        ``docs/envs/control.md``), which is what lets a Gamma protocol re-draw the walker's
        mode; below Gamma = 4.5 the map equals :meth:`isotropic`, so Fig 4's trends (v0 and
        omega0 rising with Gamma, both modes near Gamma 1.5, rotational lobes at Gamma 5) stay.
        """
        return cls(
            inertia=4.0,
            speed_exponent=0.5,
            noise=0.1,
            noise_exponent=1.0,
            noise_max=0.5,
            spacing_cm=spacing_cm,
        )

    # -- Gamma -> controls ---------------------------------------------------------------------
    def kernel_params(self) -> NDArray[np.float64]:
        """The map's six numbers as :func:`power_law` reads them (one row of the envs' tables)."""
        return np.array(
            [
                self.gamma_onset,
                self.gamma_ref,
                self.speed_exponent,
                self.noise,
                self.noise_exponent,
                self.noise_max,
            ]
        )

    def excess(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """``u(Gamma) = max(0, (Gamma - Gamma_c) / (Gamma_ref - Gamma_c))`` (dimensionless)."""
        g = _checked_gamma(gamma)
        return np.maximum(0.0, (g - self.gamma_onset) / (self.gamma_ref - self.gamma_onset))

    def _drive_and_noise(self, gamma: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        g = _checked_gamma(gamma)
        a, d = np.empty(g.shape), np.empty(g.shape)
        flat_a, flat_d = a.reshape(-1), d.reshape(-1)  # views: the outputs are contiguous
        flat_g, params = np.ascontiguousarray(g).reshape(-1), self.kernel_params()
        if flat_g.size <= _SCALAR_CALLS_UP_TO:
            for i, gamma_i in enumerate(flat_g):
                flat_a[i], flat_d[i] = power_law(float(gamma_i), params)
        else:
            _power_law_array(flat_g, params, flat_a, flat_d)
        return a[()], d[()]

    def drive(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """Drive amplitude ``a = u^p`` (the engine's ``drive``; cruise speed in ``V_ref``)."""
        return self._drive_and_noise(gamma)[0]

    def paper_inertia(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """The paper's ``M = m V0(Gamma) / (gamma l0) = inertia * a(Gamma)``."""
        return self.inertia * self.drive(gamma)

    def paper_noise(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """The paper's ``D = D_theta l_a / V0 = min(noise u^q, noise_max)`` (0 below onset)."""
        return self._drive_and_noise(gamma)[1]

    def controls(self, gamma: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Engine ``(drive a, noise D_e = a D)`` for peak accelerations ``gamma``."""
        a, d = self._drive_and_noise(gamma)
        return a, a * d

    # -- units ---------------------------------------------------------------------------------
    @property
    def length_unit_cm(self) -> float:
        """``l0`` in cm."""
        return self.spacing_cm

    @property
    def time_unit_s(self) -> float:
        """``t0 = l0 / V_ref`` in seconds."""
        return self.spacing_cm / self.speed_cm_s

    def to_cm(self, length: ArrayLike) -> NDArray[np.float64]:
        """Model lengths (``l0``) to centimetres."""
        return np.asarray(length, dtype=np.float64) * self.spacing_cm

    def from_cm(self, length_cm: ArrayLike) -> NDArray[np.float64]:
        """Centimetres to model lengths (``l0``)."""
        return np.asarray(length_cm, dtype=np.float64) / self.spacing_cm

    def to_seconds(self, time: ArrayLike) -> NDArray[np.float64]:
        """Model times (``t0``) to seconds."""
        return np.asarray(time, dtype=np.float64) * self.time_unit_s

    def from_seconds(self, time_s: ArrayLike) -> NDArray[np.float64]:
        """Seconds to model times (``t0``)."""
        return np.asarray(time_s, dtype=np.float64) / self.time_unit_s

    def to_cm_per_s(self, speed: ArrayLike) -> NDArray[np.float64]:
        """Model speeds (``V_ref = l0 / t0``) to cm/s."""
        return np.asarray(speed, dtype=np.float64) * self.speed_cm_s

    def plate_amplitude_mm(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """Plate amplitude ``A = Gamma g / (2 pi f)^2`` in millimetres."""
        g = np.asarray(gamma, dtype=np.float64)
        return 1e3 * g * GRAVITY / (2.0 * math.pi * self.frequency_hz) ** 2


def _checked_gamma(gamma: ArrayLike) -> NDArray[np.float64]:
    g = np.asarray(gamma, dtype=np.float64)
    if not np.all(np.isfinite(g)) or np.any(g < 0):
        raise ValueError(f"gamma must be finite and >= 0, got {gamma!r}")
    return g


@njit(cache=True)
def power_law(gamma, params):  # pragma: no cover (compiled; checked against NumPy in the tests)
    """``(a, D)`` of :class:`VibrationMap` at one ``gamma >= 0``; ``params`` its kernel_params.

    ``u = max(0, (Gamma - Gamma_c) / (Gamma_ref - Gamma_c))``, ``a = u^p``,
    ``D = min(noise u^q, noise_max)`` for ``u > 0`` and 0 otherwise. The only implementation
    of the map: the methods of :class:`VibrationMap` and the envs' compiled step call it.
    """
    u = max(0.0, (gamma - params[0]) / (params[1] - params[0]))
    p = params[2]
    a = math.sqrt(u) if p == 0.5 else u**p
    d = min(params[3] * u ** params[4], params[5]) if u > 0.0 else 0.0
    return a, d


#: Inputs up to this size are mapped by calls of the compiled :func:`power_law` itself, which
#: the envs' compiled step needs anyway: an env's construction then compiles nothing of its
#: own (a second, array specialisation costs a second at a cold start); larger ones by
#: :func:`_power_law_array`. Both run the same compiled code, so the results are identical.
_SCALAR_CALLS_UP_TO = 64


@njit(cache=True)
def _power_law_array(gammas, params, drive, noise):  # pragma: no cover (compiled)
    for i in range(gammas.shape[0]):
        drive[i], noise[i] = power_law(gammas[i], params)


def check_gamma_map(gamma_map: object) -> GammaMap:
    """Return ``gamma_map`` if it implements :class:`GammaMap`, else raise ``TypeError``."""
    if not isinstance(gamma_map, GammaMap):
        raise TypeError(
            "vibration must implement cilia_envs.physics.vibration.GammaMap (inertia, tau_n, "
            f"time_unit_s, length_unit_cm, controls(gamma)); got {type(gamma_map).__name__}"
        )
    _require("vibration.inertia", float(gamma_map.inertia), 0.0, strict=False)
    _require("vibration.tau_n", float(gamma_map.tau_n), 0.0, strict=True)
    _require("vibration.time_unit_s", float(gamma_map.time_unit_s), 0.0, strict=True)
    _require("vibration.length_unit_cm", float(gamma_map.length_unit_cm), 0.0, strict=True)
    return gamma_map


def default_map(design: Design) -> VibrationMap:
    """The vibration preset of a design (10x10 walkers have 3 mm spacing, others 5.4 mm)."""
    spacing = 0.3 if design.n_units >= 100 else 0.54
    if np.all(design.kinds == UnitKind.BISTABLE) and np.allclose(design.axes, 0.0):
        return VibrationMap.bidirectional()
    return VibrationMap.isotropic(spacing_cm=spacing)
