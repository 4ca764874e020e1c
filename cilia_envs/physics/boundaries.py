"""Boundaries of the active-solid scenes: the 1D track's walls and the 2D disk arena.

**Track** (SI section "Dynamics in a 1D track"): perfectly elastic walls at ``x = +-L_track/2``.
The paper reflects "the velocity of the solid" on collision but does not say which point touches
the wall; here the solid touches a wall when its outermost unit does, i.e. when
``|X_c| > L_track/2 - max_i |x_i|``. On contact the centre is mirrored back inside and the velocity
reversed (``V -> -V``); in the overdamped limit ``M = 0`` velocity is not a state, so the wall
is a hard constraint: the centre is clamped and the outward velocity set to zero.

**Disk arena** (SI section "Dynamics in a 2D arena"): ``n_pinned`` = 200 particles pinned on a
circle of radius ``R_arena``, each repelling every unit ``i`` with the WCA force printed in the SI,

    F_ji = 24 eps [2 (sigma/r)^12 - (sigma/r)^6] e_ji,   r < r_cut = 2^(1/6) sigma,

with ``eps = 1``, ``sigma = 0.9``, ``e_ji`` the unit vector from the pinned particle to the unit.
The printed magnitude lacks the ``1/r`` of the Lennard-Jones gradient; ``wca_form="as_written"``
(default) keeps the SI's formula, ``"gradient"`` uses ``-dU/dr`` (the extra ``1/r`` is within
10% of 1 over the whole range ``0.8 < r < 1.01`` the units reach).

How the summed wall force enters the centre-of-mass equation is a reading of the SI:
``wall_force="mean"`` (default) divides it by N, which is what projecting the per-unit equation
``M r_i'' + r_i' = n_i + F_i`` onto the translation zero mode gives (the same ``1/N`` as the active
force); ``"sum"`` applies the printed ``sum_i F_i`` unscaled, making the wall N times stiffer for
translation than for rotation. The torque equation is ``I (M phi'' + phi') = sum_i r_i^perp . F_i``
in both readings.

Culling: a unit at distance ``rho`` from the arena centre is farther than ``R - rho`` from every
pinned particle, so units with ``rho < R - r_cut`` feel no wall and are skipped; a whole solid is
skipped when ``|X_c| + max_i |r_i| < R - r_cut``. Near the wall only the pinned particles in the
angular window that can lie within ``r_cut`` are visited (in ascending index order, so the sums
are bit for bit those of the brute-force loop over all 200).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

WALL_FORCE_READINGS = ("mean", "sum")
WCA_FORMS = ("as_written", "gradient")


def _require_positive(name: str, value: float, allow_inf: bool = False) -> None:
    ok = value > 0 and (math.isfinite(value) or (allow_inf and value == math.inf))
    if not ok:
        allowed = "> 0 (inf allowed)" if allow_inf else "finite and > 0"
        raise ValueError(f"{name} must be {allowed}, got {value!r}")


@dataclass(frozen=True)
class Track:
    """A 1D track with perfectly elastic walls.

    Attributes:
        length: ``L_track``, distance between the walls (``l0``). The paper does not give it;
            ``inf`` removes the walls. Default 40 l0: four body lengths of the 10x10 solid.
    """

    length: float = 40.0

    def __post_init__(self) -> None:
        _require_positive("track length", self.length, allow_inf=True)

    def free_half_length(self, half_length_x: float) -> float:
        """Largest ``|X_c|`` before the outermost unit touches a wall (``l0``)."""
        limit = 0.5 * self.length - half_length_x
        if limit <= 0:
            raise ValueError(
                f"track length {self.length} is too short for a solid reaching "
                f"{half_length_x} from its centre; it must exceed {2 * half_length_x}"
            )
        return limit


@dataclass(frozen=True)
class DiskArena:
    """A disk arena bounded by pinned WCA particles (SI, "Dynamics in a 2D arena").

    Attributes:
        radius: ``R_arena``, radius of the circle of pinned particles (``l0``); the SI says
            about 3 L_solid, i.e. 30 for the 10x10 solid.
        n_pinned: number of pinned particles on the circle (SI: 200).
        epsilon: WCA energy scale ``eps`` (SI: 1).
        sigma: WCA length ``sigma`` (SI: 0.9 l0).
        wall_force: ``"mean"`` or ``"sum"``: how the summed force enters the translation
            equation (see the module docstring).
        wca_form: ``"as_written"`` (SI's formula) or ``"gradient"`` (with the ``1/r``).
    """

    radius: float = 30.0
    n_pinned: int = 200
    epsilon: float = 1.0
    sigma: float = 0.9
    wall_force: str = "mean"
    wca_form: str = "as_written"

    def __post_init__(self) -> None:
        _require_positive("arena radius", self.radius)
        _require_positive("epsilon", self.epsilon)
        _require_positive("sigma", self.sigma)
        if not isinstance(self.n_pinned, (int, np.integer)) or self.n_pinned < 3:
            raise ValueError(f"n_pinned must be an integer >= 3, got {self.n_pinned!r}")
        if self.radius <= self.r_cut:
            raise ValueError(f"arena radius {self.radius} must exceed r_cut = {self.r_cut:.3f}")
        if self.wall_force not in WALL_FORCE_READINGS:
            raise ValueError(
                f"wall_force must be one of {WALL_FORCE_READINGS}, got {self.wall_force!r}"
            )
        if self.wca_form not in WCA_FORMS:
            raise ValueError(f"wca_form must be one of {WCA_FORMS}, got {self.wca_form!r}")

    @property
    def r_cut(self) -> float:
        """WCA cut-off ``2^(1/6) sigma`` (``l0``)."""
        return 2.0 ** (1.0 / 6.0) * self.sigma

    def pinned_positions(self) -> np.ndarray:
        """``(n_pinned, 2)`` positions of the pinned particles, angles ``2 pi j / n_pinned``."""
        angles = 2.0 * math.pi * np.arange(self.n_pinned) / self.n_pinned
        return self.radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)

    def check_fits(self, design_radius: float) -> None:
        """Raise if a solid of bounding radius ``design_radius`` cannot fit inside the ring."""
        if design_radius + self.r_cut >= self.radius:
            raise ValueError(
                f"arena radius {self.radius} is too small for a solid of radius "
                f"{design_radius:.3f}; it must exceed {design_radius + self.r_cut:.3f}"
            )

    def wall_scale(self, n_units: int) -> float:
        """``s_w``: ``1/N`` (``wall_force="mean"``) or 1 (``"sum"``)."""
        return 1.0 / n_units if self.wall_force == "mean" else 1.0

    def max_contacts(
        self, positions: np.ndarray, closest: float | None = None, orientations: int = 360
    ) -> int:
        """Most units of a solid (offsets ``positions``, ``(N, 2)``) in the ring's range at once.

        The solid is turned through ``orientations`` angles and pushed outwards until its
        outermost unit is ``closest`` (default ``sigma``) from the ring; the units then farther
        than ``R - r_cut`` from the centre feel the wall. The ring is taken as a continuous
        circle (its particles are 0.5 l0 apart at most, closer than the range), which is what
        limits the count: a straight side of the solid meets the circle first at its ends.
        """
        angles = 2.0 * math.pi * np.arange(orientations) / orientations
        c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
        px = c * positions[:, 0] - s * positions[:, 1]
        py = s * positions[:, 0] + c * positions[:, 1]
        reach = self.radius - (self.sigma if closest is None else closest)
        shift = np.min(np.sqrt(np.maximum(reach**2 - py**2, 0.0)) - px, axis=1, keepdims=True)
        dist = np.hypot(px + shift, py)
        return int(np.max(np.sum(dist >= self.radius - self.r_cut - 1e-12, axis=1)))

    def contact_stiffness(self, load: float, positions: np.ndarray) -> float:
        """Largest linearised stiffness ``k`` of the ring holding a solid pushed with ``load``.

        The solid's equation of translation, ``M V' + V = ... + s_w sum_i F_i``, pressed outward
        by ``load`` (the largest speed its controls sustain, ``V0``) through ``c`` contacts that
        share it: each carries ``F = load / (s_w c)`` at the distance ``r`` where the WCA force
        equals ``F``, and the normal coordinate feels ``k = s_w c |dF/dr|(r)``. Returned is the
        largest ``k`` over ``c = 1 ..`` :meth:`max_contacts`. The rotation a contact off the
        axis adds is left out (it would make the bound about three times stricter than the
        measured onset of divergence, ``docs/physics.md``).

        Args:
            load: pushing force per unit friction (>= 0, ``V0``).
            positions: ``(N, 2)`` unit offsets of the solid (``l0``).
        """
        scale = self.wall_scale(len(positions))
        return max(
            scale
            * c
            * wca_stiffness(
                load / (scale * c), self.epsilon, self.sigma, self.wca_form == "gradient"
            )
            for c in range(1, self.max_contacts(positions) + 1)
        )

    def impact_stiffness(self, speed: float, inertia: float, positions: np.ndarray) -> float:
        """Stiffness ``k`` at the deepest point of a head-on impact on the ring at ``speed``.

        The solid (momentum ``M = inertia``) arrives along the normal at ``speed`` and stops in
        the ring: its kinetic energy ``M speed^2 / (2 s_w)`` (per unit friction, in the
        translation equation's units) goes into the WCA potential of the ``c`` contacts, each
        reaching the distance ``r`` where ``W(r) = int_r^r_cut F dr'`` equals its share, and
        ``k = s_w c |dF/dr|(r)``. The deeper the solid presses, the more of its units reach the
        ring: ``c`` is the first count the geometry cannot raise (:meth:`max_contacts` with the
        outermost unit at ``r`` is at most ``c``). Friction during the short impact is left out
        (it only makes the impact softer).
        """
        scale = self.wall_scale(len(positions))
        energy = 0.5 * inertia * speed * speed / scale
        gradient = self.wca_form == "gradient"
        for c in range(1, len(positions) + 1):
            r = wca_distance_at_work(energy / c, self.epsilon, self.sigma, gradient)
            if self.max_contacts(positions, closest=r) <= c:
                break
        force = wca_force(r, self.epsilon, self.sigma, gradient)
        return scale * c * wca_stiffness(force, self.epsilon, self.sigma, gradient)

    def kernel_args(self) -> tuple:
        """Flat arguments for the compiled kernels (see :func:`ring_force`)."""
        pinned = self.pinned_positions()
        return (
            np.ascontiguousarray(pinned[:, 0]),
            np.ascontiguousarray(pinned[:, 1]),
            float(self.radius),
            float(self.epsilon),
            float(self.sigma),
            float(self.r_cut),
            self.wca_form == "gradient",
        )


def si_pinned_count(radius: float) -> int:
    """Pinned particles that keep the SI's spacing on a ring of ``radius`` (``l0``).

    The SI puts 200 particles on a ring of about 30 l0 (3 L_solid), 0.94 l0 apart, closer than
    the WCA range ``2 r_cut`` = 2.02 l0 so no unit slips between two of them. A larger ring
    with 200 particles opens gaps (1.9 l0 apart at 60 l0) through which a walker pushed by
    others can squeeze; this count, ``max(200, ceil(200 radius / 30))``, keeps the spacing.
    """
    _require_positive("arena radius", radius)
    return max(200, math.ceil(200.0 * radius / 30.0 - 1e-9))


@dataclass(frozen=True)
class WalkerContact:
    """WCA repulsion between the units of different walkers (the law of the arena ring).

    Attributes:
        epsilon: energy scale ``eps`` (1, as the ring).
        sigma: length scale (``l0``). By the SI's rule for the ring ("half the stiff particle's
            diameter plus half the inter-active-particle distance"), two units of different
            walkers give 0.5 + 0.5 = 1 l0; the paper does not simulate walker pairs.
        wca_form: ``"as_written"`` or ``"gradient"``, as for :class:`DiskArena`.
    """

    epsilon: float = 1.0
    sigma: float = 1.0
    wca_form: str = "as_written"

    def __post_init__(self) -> None:
        _require_positive("walker contact epsilon", self.epsilon)
        _require_positive("walker contact sigma", self.sigma)
        if self.wca_form not in WCA_FORMS:
            raise ValueError(f"wca_form must be one of {WCA_FORMS}, got {self.wca_form!r}")

    @property
    def r_cut(self) -> float:
        """Cut-off ``2^(1/6) sigma`` (``l0``)."""
        return 2.0 ** (1.0 / 6.0) * self.sigma

    def kernel_args(self) -> tuple:
        """Flat arguments for the compiled kernels."""
        return (float(self.epsilon), float(self.sigma), self.r_cut, self.wca_form == "gradient")

    def max_contacts(self, positions: np.ndarray, orientations: int = 360) -> int:
        """Most unit pairs of two such walkers (offsets ``positions``) in range at once.

        Two walkers meet face to face: each unit of one front row faces one unit of the other
        (the units of a design are at least ``sigma`` apart, so a unit's neighbours in the
        other row are out of range until it is pressed to half the spacing). The front row
        is the units within ``r_cut - sigma`` of the walker's extreme projection, over
        ``orientations`` directions.
        """
        angles = 2.0 * math.pi * np.arange(orientations) / orientations
        projections = (
            np.cos(angles)[:, None] * positions[:, 0] + np.sin(angles)[:, None] * (positions[:, 1])
        )
        front = projections.max(axis=1, keepdims=True) - (self.r_cut - self.sigma) - 1e-12
        return int(np.max(np.sum(projections >= front, axis=1)))

    def contact_stiffness(self, load: float, positions: np.ndarray, scale: float) -> float:
        """Largest stiffness of the relative coordinate of two walkers pushed together.

        Each walker (translation ``M V' + V = drive + s_w sum_i F_i``, ``s_w = scale``) pushes
        toward the other with ``load``; the gap ``x = x_1 - x_2`` then obeys ``M x'' + x' =
        2 load - 2 s_w c F(x)`` through ``c`` contacts, which hold it at ``F = load / (s_w c)``
        with stiffness ``k = 2 s_w c |dF/dr|``: twice the ring's at the same load. The largest
        over ``c = 1 ..`` :meth:`max_contacts`.
        """
        gradient = self.wca_form == "gradient"
        return max(
            2.0 * scale * c * wca_stiffness(load / (scale * c), self.epsilon, self.sigma, gradient)
            for c in range(1, self.max_contacts(positions) + 1)
        )

    def impact_stiffness(
        self, speed: float, inertia: float, positions: np.ndarray, scale: float
    ) -> float:
        """Stiffness of the gap at the deepest point of a head-on collision of two walkers.

        Both arrive at ``speed`` (the gap closes at ``2 speed``). Without friction, ``M x'' =
        -2 s_w dW/dx`` conserves ``M x'^2 / (4 s_w) + W``, so the contacts take ``M speed^2 /
        s_w``, twice what one walker brings to the ring at that speed, shared by ``c``
        contacts; the gap's stiffness there is ``2 s_w c |dF/dr|``. The largest over ``c = 1
        ..`` :meth:`max_contacts` (a corner on a corner, c = 1, is the hardest).
        """
        gradient = self.wca_form == "gradient"
        energy = inertia * speed * speed / scale
        stiffness = 0.0
        for c in range(1, self.max_contacts(positions) + 1):
            r = wca_distance_at_work(energy / c, self.epsilon, self.sigma, gradient)
            force = wca_force(r, self.epsilon, self.sigma, gradient)
            stiffness = max(
                stiffness,
                2.0 * scale * c * wca_stiffness(force, self.epsilon, self.sigma, gradient),
            )
        return stiffness


@njit(cache=True, inline="always")
def wca_pair(dx, dy, r2, epsilon, sigma, gradient):
    """WCA force on a unit at offset (dx, dy), squared distance r2 < r_cut^2, from one particle."""
    r = math.sqrt(r2)
    sr6 = (sigma * sigma / r2) ** 3
    magnitude = 24.0 * epsilon * (2.0 * sr6 * sr6 - sr6)
    if gradient:
        magnitude /= r
    return magnitude * dx / r, magnitude * dy / r


@njit(cache=True)
def ring_force(px, py, qx, qy, radius, epsilon, sigma, r_cut, gradient, cull):
    """Total WCA force ``(fx, fy)`` of the pinned ring on a unit at lab position ``(px, py)``.

    ``qx, qy``: pinned-particle coordinates, at angles ``2 pi j / n``. With ``cull`` only the
    particles of the angular window that can be within ``r_cut`` are visited, in ascending
    index order, which reproduces the brute-force sum over all particles bit for bit.
    """
    n = qx.shape[0]
    rc2 = r_cut * r_cut
    lo = 0
    count = n
    if cull:
        rho2 = px * px + py * py
        inner = radius - r_cut
        if rho2 < inner * inner:
            return 0.0, 0.0
        rho = math.sqrt(rho2)
        cos_half = (rho2 + radius * radius - rc2) / (2.0 * rho * radius)
        if cos_half > 1.0 + 1e-9:
            return 0.0, 0.0
        half = math.acos(min(cos_half, 1.0))
        spacing = 2.0 * math.pi / n
        centre = math.atan2(py, px)
        lo = int(math.floor((centre - half) / spacing)) - 1  # noqa: RUF046 (numba: float)
        hi = int(math.ceil((centre + half) / spacing)) + 1  # noqa: RUF046 (numba: float)
        count = min(hi - lo + 1, n)
        lo = lo % n
    # Visit indices lo .. lo+count-1 (mod n) in ascending order: wrapped part first.
    wrapped = max(lo + count - n, 0)
    fx, fy = _ring_range(px, py, qx, qy, 0, wrapped, 0.0, 0.0, rc2, epsilon, sigma, gradient)
    return _ring_range(
        px, py, qx, qy, lo, min(lo + count, n), fx, fy, rc2, epsilon, sigma, gradient
    )


@njit(cache=True, inline="always")
def _ring_range(px, py, qx, qy, start, stop, fx, fy, rc2, epsilon, sigma, gradient):
    """Add the WCA forces of pinned particles ``start .. stop-1`` to ``(fx, fy)``."""
    for j in range(start, stop):
        dx = px - qx[j]
        dy = py - qy[j]
        r2 = dx * dx + dy * dy
        if r2 < rc2:
            gx, gy = wca_pair(dx, dy, r2, epsilon, sigma, gradient)
            fx += gx
            fy += gy
    return fx, fy


def wca_force(r: float, epsilon: float, sigma: float, gradient: bool) -> float:
    """Magnitude of the WCA force of :func:`wca_pair` at distance ``r < r_cut``.

    ``F = 24 eps (2u^2 - u)``, ``u = (sigma/r)^6`` (divided by ``r`` in the gradient form).
    """
    u = (sigma / r) ** 6
    return 24.0 * epsilon * (2.0 * u * u - u) / (r if gradient else 1.0)


def _bisect_decreasing(func, target: float, sigma: float) -> float:
    """The ``r`` in ``(0, r_cut]`` where the decreasing ``func(r)`` equals ``target``."""
    lo, hi = 1e-3 * sigma, 2.0 ** (1.0 / 6.0) * sigma
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if func(mid) > target else (lo, mid)
    return hi


def wca_work(r: float, epsilon: float, sigma: float, gradient: bool) -> float:
    """Work ``W(r) = int_r^r_cut F dr'`` of pressing a unit from the cut-off to ``r``.

    As written: ``24 eps [2 sigma^12 (r^-11 - r_c^-11)/11 - sigma^6 (r^-5 - r_c^-5)/5]``;
    gradient form: the shifted Lennard-Jones potential ``4 eps (u^2 - u) + eps``.
    """
    u = (sigma / r) ** 6
    if gradient:
        return 4.0 * epsilon * (u * u - u) + epsilon
    rc = 2.0 ** (1.0 / 6.0) * sigma
    return (
        24.0
        * epsilon
        * (2.0 * sigma**12 * (r**-11 - rc**-11) / 11.0 - sigma**6 * (r**-5 - rc**-5) / 5.0)
    )


def wca_distance_at_work(work: float, epsilon: float, sigma: float, gradient: bool) -> float:
    """The distance ``r`` at which :func:`wca_work` equals ``work`` (>= 0)."""
    return _bisect_decreasing(lambda r: wca_work(r, epsilon, sigma, gradient), work, sigma)


def wca_stiffness(force: float, epsilon: float, sigma: float, gradient: bool) -> float:
    """``|dF/dr|`` of the WCA law of :func:`wca_pair` where its magnitude equals ``force``.

    With ``u = (sigma/r)^6``: ``|dF/dr| = (24 eps / r)(24u^2 - 6u)`` as written, ``(24 eps /
    r^2)(26u^2 - 7u)`` in the gradient form; ``r`` is found by bisection on ``(0, r_cut]``,
    where ``F`` falls monotonically to 0.
    """
    r = _bisect_decreasing(lambda x: wca_force(x, epsilon, sigma, gradient), force, sigma)
    u = (sigma / r) ** 6
    if gradient:
        return 24.0 * epsilon * (26.0 * u * u - 7.0 * u) / (r * r)
    return 24.0 * epsilon * (24.0 * u * u - 6.0 * u) / r
