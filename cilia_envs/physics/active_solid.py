"""The rigid active solid: parameters, state, and a batched simulator over the compiled kernels.

Model (SI section "Simulations of underdamped rigid active solids"; dimensionless units, lengths
in inter-cilia spacings ``l0``, times in ``l0 / V0``):

* 1D polar track, Eqs. (rigid_1D): ``M X'' + X' = (1/N) sum_i cos theta_i``,
  ``theta_i' = -(1/tau_n) X' sin theta_i + sqrt(2D/tau_n) xi_i``.
* 1D bidirectional track, Eqs. (rigid_1D_bidirectional): ``M X'' + X' = (1/N) sum_i m_i``,
  ``m_i' = (1/tau_n) X' (1 - m_i^2) + sqrt(2D/tau_n) xi_i``, ``m_i`` kept in [-1, 1] by
  reflection at the bounds.
* 2D disk arena, Eqs. (rigid_2D) with ``I = sum_i r_i^2`` and the pinned WCA ring.

Which equations run is set by the design's unit kinds (polar / bistable) and the boundary
(:class:`~cilia_envs.physics.boundaries.Track` -> 1D, a
:class:`~cilia_envs.physics.boundaries.DiskArena` or ``None`` -> 2D). The controls are inputs of
every call: a drive amplitude ``a`` per system and step multiplying the active forces and
torque (how the plate's vibration acts; ``a = 1`` is the paper), a noise level ``D`` per system,
and an external body force and torque (nudges; zero is the paper). The nudge force enters the
translation equation unscaled (a force of 1 alone drives the body at speed ``V0``) and the
torque enters as ``I (M w' + w) = ... + T_ext``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields, replace

import numpy as np
from numba import njit

from cilia_envs.errors import SimulationDiverged
from cilia_envs.physics import kernels
from cilia_envs.physics.boundaries import DiskArena, Track, WalkerContact
from cilia_envs.physics.compile_ahead import KernelSpec
from cilia_envs.physics.designs import Design, UnitKind, get_design
from cilia_envs.physics.rng import seed_states, system_generator
from cilia_envs.physics.schemes import (
    check_step_stability,
    contact_step_limit,
    impact_step_limit,
    scheme_code,
)
from cilia_envs.validation import check_positive

INITIAL_CONDITIONS = ("random", "aligned", "vortex")
#: Batches at least this large use the multi-threaded kernel.
PARALLEL_MIN_SYSTEMS = 4


@dataclass(frozen=True)
class ActiveSolidParams:
    """Dimensionless parameters of the rigid active solid.

    Attributes:
        inertia: ``M = m V0 / (gamma l0)``, the momentum (>= 0; 0 is the overdamped limit).
        tau_n: ``tau_n = l_a / l0``, the alignment length in spacings (> 0; paper 0.5).
        noise: ``D = D_theta l_a / V0``, the angular noise amplitude (>= 0).
        dt: time step in ``l0 / V0`` (paper 1e-2).
        scheme: ``"euler"`` (Euler–Maruyama, the paper's) or ``"heun"`` (stochastic Heun).
    """

    inertia: float = 1.0
    tau_n: float = 0.5
    noise: float = 0.2
    dt: float = 1e-2
    scheme: str = "euler"

    def __post_init__(self) -> None:
        check_positive("inertia (M)", self.inertia, allow_zero=True)
        check_positive("tau_n", self.tau_n)
        check_positive("noise (D)", self.noise, allow_zero=True)
        check_positive("dt", self.dt)
        scheme_code(self.scheme)
        check_step_stability(self.dt, self.inertia, self.tau_n, max_speed=1.0)

    @classmethod
    def fig_s7(cls, inertia: float = 6.0, noise: float = 1e-3) -> ActiveSolidParams:
        """Fig S7 (1D polar track, 10x10): ``tau_n = 0.5``, ``D`` in 1e-3 .. 10^-1.5."""
        return cls(inertia=inertia, tau_n=0.5, noise=noise)

    @classmethod
    def fig_s8(cls, inertia: float = 4.0, noise: float = 1e-3) -> ActiveSolidParams:
        """Fig S8 (1D bidirectional track, 10x10): ``tau_n = 0.5``."""
        return cls(inertia=inertia, tau_n=0.5, noise=noise)

    @classmethod
    def fig_s9(cls) -> ActiveSolidParams:
        """Fig S9 / Fig 4C (2D disk, 10x10): ``D = 0.2``, ``M = 1``, ``tau_n = 0.5``."""
        return cls(inertia=1.0, tau_n=0.5, noise=0.2)


@dataclass
class SolidState:
    """Mutable state of a batch of B solids (advanced in place by :meth:`ActiveSolid.advance`).

    Attributes:
        y: ``(B, S)`` float64 rows ``[X, V, u...]`` (1D) or ``[X, Y, phi, Vx, Vy, omega, u...]``
            (2D); ``u`` are unit angles (polar) or polarizations (bistable).
        rng: ``(B, 4)`` uint64 per-system generator states.
        status: ``(B,)`` int64; 0 while healthy, else the step of the last call at which the
            system diverged (it is then frozen).
        time: ``(B,)`` float64 simulated time of each system.
        dim: 1 or 2.
    """

    #: The arrays a saved env state holds (``cilia_envs.envs.state``); ``dim`` is fixed.
    STATE_FIELDS = ("y", "rng", "status", "time")

    y: np.ndarray
    rng: np.ndarray
    status: np.ndarray
    time: np.ndarray
    dim: int = field(default=2)

    @property
    def n_systems(self) -> int:
        """Batch size B."""
        return int(self.y.shape[0])

    @property
    def _body(self) -> int:
        return 2 if self.dim == 1 else 6

    @property
    def position(self) -> np.ndarray:
        """``(B, dim)`` centre positions (view)."""
        return self.y[:, :1] if self.dim == 1 else self.y[:, :2]

    @property
    def velocity(self) -> np.ndarray:
        """``(B, dim)`` centre velocities (view)."""
        return self.y[:, 1:2] if self.dim == 1 else self.y[:, 3:5]

    @property
    def phi(self) -> np.ndarray:
        """``(B,)`` body angles (zeros in 1D)."""
        return np.zeros(self.n_systems) if self.dim == 1 else self.y[:, 2]

    @property
    def omega(self) -> np.ndarray:
        """``(B,)`` rotation rates (zeros in 1D)."""
        return np.zeros(self.n_systems) if self.dim == 1 else self.y[:, 5]

    @property
    def units(self) -> np.ndarray:
        """``(B, N)`` unit states (view): angles (polar) or polarizations (bistable)."""
        return self.y[:, self._body :]

    def copy(self) -> SolidState:
        """Deep copy (the generator states too, so the copy replays the same future)."""
        return SolidState(
            self.y.copy(), self.rng.copy(), self.status.copy(), self.time.copy(), self.dim
        )


@dataclass(frozen=True)
class Records:
    """Samples recorded every ``record_every`` steps during one :meth:`ActiveSolid.advance`.

    Attributes:
        t: ``(R,)`` times of the samples for system 0's clock at the start of the call (all
            systems of a batch share the step size; their clocks differ only if they were
            started apart).
        x, y, phi, vx, vy, omega: ``(B, R)`` body pose and velocities (``y``, ``phi``, ``vy``,
            ``omega`` are zero in 1D).
        contact: ``(B, R)`` bool, a wall force acted at some step since the previous sample.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    phi: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    omega: np.ndarray
    contact: np.ndarray

    @property
    def speed(self) -> np.ndarray:
        """``(B, R)`` translational speed ``|V|``."""
        return np.hypot(self.vx, self.vy)


def _float_array(value: float | np.ndarray) -> np.ndarray:
    """``value`` as a C-contiguous float64 array (no copy when it already is one)."""
    arr = np.asarray(value, dtype=np.float64)
    return arr if arr.flags.c_contiguous else np.ascontiguousarray(arr)


def _per_system(name: str, value: float | np.ndarray, n_systems: int) -> np.ndarray:
    """One value per system: a scalar is repeated; finiteness is checked by the caller."""
    if isinstance(value, (int, float)):
        return np.full(n_systems, float(value))
    arr = _float_array(value)
    if arr.ndim == 0:
        arr = np.full(n_systems, float(arr))
    if arr.shape != (n_systems,):
        raise ValueError(f"{name} must be a scalar or have shape ({n_systems},), got {arr.shape}")
    return arr


@njit(cache=True)
def _check_controls(drive, noise, force, torque, dim):  # pragma: no cover (compiled)
    """``(code, max_speed)``: code 0 when every control is valid (see ``_controls``' messages).

    ``max_speed`` is the largest drive plus the largest force magnitude (``|F|`` in 2D).
    """
    top_drive = 0.0
    for v in drive.ravel():
        if not (math.isfinite(v) and v >= 0.0):
            return 1, 0.0
        top_drive = max(top_drive, v)
    for v in noise:
        if not (math.isfinite(v) and v >= 0.0):
            return 2, 0.0
    top_force = 0.0
    for b in range(force.shape[0]):
        magnitude = 0.0
        for j in range(force.shape[1]):
            if not math.isfinite(force[b, j]):
                return 3, 0.0
            magnitude = math.hypot(magnitude, force[b, j])
        top_force = max(top_force, magnitude)
    for v in torque:
        if not math.isfinite(v):
            return 4, 0.0
        if dim == 1 and v != 0.0:
            return 5, 0.0
    return 0, top_drive + top_force


class ActiveSolid:
    """A batch of B rigid active solids of one design, in one kind of boundary.

    Args:
        design: a :class:`Design` or a named design (``"square10"``, ...).
        params: one :class:`ActiveSolidParams` for all systems, or a sequence of B of them
            (they must share ``dt`` and ``scheme``; ``inertia``, ``tau_n``, ``noise`` may differ).
        boundary: a :class:`Track` (1D), a :class:`DiskArena` or ``None`` (2D, unbounded).
        n_systems: batch size B, the number of independent arenas (ignored when ``params`` is
            a sequence: then B = len(params) / walkers).
        cull: skip wall forces for units that cannot be within ``r_cut`` of the ring, and
            walker pairs whose bounding circles are apart. ``False`` computes the brute-force
            200 x N (and N x N per walker pair) interactions every step (same results, bit for
            bit).
        walkers: walkers W per arena (2D only). The state has B x W rows, walker ``w`` of arena
            ``b`` in row ``b W + w``; walkers of one arena repel through ``walker_contact``.
        walker_contact: the walker–walker law (default :class:`WalkerContact`).

    Example:
        >>> solid = ActiveSolid("square10", ActiveSolidParams.fig_s9(), DiskArena(30.0))
        >>> state = solid.initial_state(seed=0)
        >>> rec = solid.advance(state, 1000, record_every=10)
        >>> rec.speed.shape
        (1, 100)
    """

    def __init__(
        self,
        design: Design | str,
        params: ActiveSolidParams | Sequence[ActiveSolidParams] = ActiveSolidParams(),
        boundary: Track | DiskArena | None = None,
        *,
        n_systems: int = 1,
        cull: bool = True,
        walkers: int = 1,
        walker_contact: WalkerContact | None = None,
    ) -> None:
        self.design = get_design(design)
        if not isinstance(walkers, (int, np.integer)) or walkers < 1:
            raise ValueError(f"walkers must be a positive integer, got {walkers!r}")
        if walkers > 1 and isinstance(boundary, Track):
            raise ValueError("several walkers per scene need a 2D boundary (DiskArena or None)")
        if isinstance(params, ActiveSolidParams):
            if not isinstance(n_systems, (int, np.integer)) or n_systems < 1:
                raise ValueError(f"n_systems must be a positive integer, got {n_systems!r}")
            plist = [params] * int(n_systems * walkers)
        else:
            plist = list(params)
            if not plist or not all(isinstance(p, ActiveSolidParams) for p in plist):
                raise ValueError("params must be an ActiveSolidParams or a non-empty sequence")
            if len(plist) % walkers:
                raise ValueError(f"{len(plist)} parameter sets do not fill arenas of {walkers}")
            if len({(p.dt, p.scheme) for p in plist}) != 1:
                raise ValueError("all systems of a batch must share dt and scheme")
        if boundary is not None and not isinstance(boundary, (Track, DiskArena)):
            raise ValueError(f"boundary must be a Track, a DiskArena or None, got {boundary!r}")
        self.params = plist[0]
        self.boundary = boundary
        self.walkers = int(walkers)
        self.walker_contact = walker_contact or WalkerContact()
        self.n_rows = len(plist)
        self.n_systems = self.n_rows // self.walkers
        self.cull = bool(cull)
        self.dim = 1 if isinstance(boundary, Track) else 2
        self.dt = self.params.dt
        self.inertia = np.array([p.inertia for p in plist])
        self.tau_n = np.array([p.tau_n for p in plist])
        # the binding systems of the stability limits: smallest positive M, smallest tau_n
        positive = self.inertia[self.inertia > 0]
        self._min_inertia = float(positive.min()) if positive.size else 0.0
        self._min_tau = float(self.tau_n.min())
        self.noise = np.array([p.noise for p in plist])
        self._design_args = self._prepare_design()
        self._boundary_args = self._prepare_boundary()

    # -- set-up --------------------------------------------------------------------------------
    def _prepare_design(self) -> dict[str, object]:
        """The design's kernel arguments, by the kernel's parameter names."""
        d = self.design
        kinds = np.ascontiguousarray(d.kinds)
        axes = d.axis_vectors
        if self.dim == 1:
            return {"kinds": kinds, "axis_x": np.ascontiguousarray(axes[:, 0])}
        design = (
            np.ascontiguousarray(d.positions[:, 0]),
            np.ascontiguousarray(d.positions[:, 1]),
            kinds,
            np.ascontiguousarray(axes[:, 0]),
            np.ascontiguousarray(axes[:, 1]),
            d.inertia if d.n_units > 1 else 1.0,
            d.radius,
        )
        return {"n_walkers": self.walkers, "design": design}

    def _prepare_boundary(self) -> dict[str, object]:
        """The boundary's (and walker contacts') kernel arguments, by parameter name."""
        if self.dim == 1:
            assert isinstance(self.boundary, Track)
            limit = (
                math.inf
                if math.isinf(self.boundary.length)
                else self.boundary.free_half_length(self.design.half_length_x)
            )
            return {"limit": limit}
        # one walker per arena: no pair contacts, and None tells numba to compile no pair loop
        pair = self.walker_contact.kernel_args() if self.walkers > 1 else None
        if isinstance(self.boundary, DiskArena):
            arena = self.boundary
            arena.check_fits(self.design.radius)
            ring = arena.kernel_args()
            scale = 1.0 / self.design.n_units if arena.wall_force == "mean" else 1.0
            escape = arena.radius + self.design.radius + 2.0 * arena.r_cut
            flags = (True, self.cull, scale)
            return {"ring": ring, "pair": pair, "flags": flags, "escape_radius": escape}
        empty = np.zeros(1)
        ring = (empty, empty, 1.0, 1.0, 1.0, 0.0, False)
        flags = (False, self.cull, 1.0 / self.design.n_units)
        return {"ring": ring, "pair": pair, "flags": flags, "escape_radius": math.inf}

    @property
    def state_size(self) -> int:
        """Length S of a state row."""
        return (2 if self.dim == 1 else 6) + self.design.n_units

    def with_params(self, **changes: float | str) -> ActiveSolid:
        """A new simulator with every system's parameters changed as given."""
        allowed = {f.name for f in fields(ActiveSolidParams)}
        unknown = set(changes) - allowed
        if unknown:
            raise TypeError(f"unknown parameter(s) {sorted(unknown)}; allowed: {sorted(allowed)}")
        plist = [
            replace(
                ActiveSolidParams(
                    inertia=m, tau_n=t, noise=d, dt=self.dt, scheme=self.params.scheme
                ),
                **changes,
            )
            for m, t, d in zip(self.inertia, self.tau_n, self.noise, strict=True)
        ]
        return ActiveSolid(
            self.design,
            plist,
            self.boundary,
            cull=self.cull,
            walkers=self.walkers,
            walker_contact=self.walker_contact,
        )

    # -- states --------------------------------------------------------------------------------
    def initial_state(self, seed: int = 0, init: str = "random") -> SolidState:
        """Return B solids at rest at the centre with ``phi = 0`` (the paper's start).

        The units start as follows:

        * ``"random"``: angles uniform in [0, 2 pi), polarizations uniform in [-1, 1] (SI);
        * ``"aligned"``: every force along +x (polar ``theta = 0``; bistable ``m = sign(e_x)``,
          +1 for axes perpendicular to x);
        * ``"vortex"``: every force azimuthal, counter-clockwise (polar ``theta`` = angle of
          ``r_i^perp``; bistable ``m = sign(e_i . r_i^perp)``).

        System ``b`` draws from ``SeedSequence(seed, spawn_key=(b, 1))`` for its initial
        condition and ``(b,)`` for its noise, so it does not depend on the batch size.
        """
        if init not in INITIAL_CONDITIONS:
            raise ValueError(f"init must be one of {INITIAL_CONDITIONS}, got {init!r}")
        rng = seed_states(seed, self.n_rows)
        y = np.zeros((self.n_rows, self.state_size))
        units = y[:, 2:] if self.dim == 1 else y[:, 6:]
        d = self.design
        bistable = d.kinds == UnitKind.BISTABLE
        axes = d.axis_vectors
        if init == "random":
            for b in range(self.n_rows):
                gen = system_generator(seed, b)
                angles = gen.uniform(0.0, 2.0 * math.pi, d.n_units)
                pol = gen.uniform(-1.0, 1.0, d.n_units)
                units[b] = np.where(bistable, pol, angles)
        elif init == "aligned":
            pol = np.where(axes[:, 0] < 0, -1.0, 1.0)
            units[:] = np.where(bistable, pol, 0.0)
        else:
            perp = np.stack([-d.positions[:, 1], d.positions[:, 0]], axis=1)
            angles = np.arctan2(perp[:, 1], perp[:, 0])
            pol = np.where(np.sum(axes * perp, axis=1) < 0, -1.0, 1.0)
            units[:] = np.where(bistable, pol, angles)
        if self.walkers > 1:
            y[:, :2] = self._placements(seed)
        status = np.zeros(self.n_rows, dtype=np.int64)
        return SolidState(y, rng, status, np.zeros(self.n_rows), self.dim)

    def _placements(self, seed: int) -> np.ndarray:
        """Non-overlapping centres for the walkers of every arena: ``(B W, 2)``.

        Candidate sites lie on a square lattice of spacing ``2 r_body + r_cut`` (no two walkers
        within contact range), inside the disk where a walker does not touch the ring; each
        arena takes ``W`` of them at random.
        """
        spacing = 2.0 * self.design.radius + self.walker_contact.r_cut
        if isinstance(self.boundary, DiskArena):
            room = self.boundary.radius - self.design.radius - self.boundary.r_cut
        else:
            room = spacing * math.ceil(math.sqrt(self.walkers))
        ticks = np.arange(-math.floor(room / spacing), math.floor(room / spacing) + 1) * spacing
        gx, gy = np.meshgrid(ticks, ticks)
        sites = np.stack([gx.ravel(), gy.ravel()], axis=1)
        sites = sites[np.hypot(sites[:, 0], sites[:, 1]) <= room]
        if len(sites) < self.walkers:
            raise ValueError(
                f"{self.walkers} walkers of radius {self.design.radius:.2f} do not fit in "
                f"{self.boundary!r}: at most {len(sites)} can be placed apart"
            )
        centres = np.empty((self.n_rows, 2))
        for b in range(self.n_systems):
            pick = system_generator(seed, b).permutation(len(sites))[: self.walkers]
            centres[b * self.walkers : (b + 1) * self.walkers] = sites[pick]
        return centres

    # -- stepping ------------------------------------------------------------------------------
    def _controls(self, n_steps, drive, noise, force, torque):
        b = self.n_rows
        drive_arr = _float_array(drive)
        if drive_arr.ndim <= 1:  # constant over the call: one column, read at every step
            drive_arr = _per_system("drive", drive_arr, b)[:, None]
        elif drive_arr.shape != (b, n_steps):
            raise ValueError(
                f"drive must be a scalar, shape ({b},) or ({b}, {n_steps}), got {drive_arr.shape}"
            )
        noise_arr = self.noise if noise is None else _per_system("noise", noise, b)
        force_arr = _float_array(force)
        if force_arr.ndim == 0:
            force_arr = np.full((b, self.dim), float(force_arr))
        elif force_arr.shape == (self.dim,):
            force_arr = np.ascontiguousarray(np.broadcast_to(force_arr, (b, self.dim)))
        if force_arr.shape != (b, self.dim):
            raise ValueError(
                f"force must be finite, a scalar or shape ({self.dim},) or ({b}, {self.dim}), "
                f"got shape {force_arr.shape}"
            )
        torque_arr = _per_system("torque", torque, b)
        code, max_speed = _check_controls(drive_arr, noise_arr, force_arr, torque_arr, self.dim)
        if code:
            problem = {
                1: "drive amplitudes must be finite and >= 0",
                2: f"noise must be finite and >= 0, got {noise_arr}",
                3: f"force must be finite, got {force_arr}",
                4: f"torque must be finite, got {torque_arr}",
                5: "torque has no meaning on a 1D track; pass 0",
            }[code]
            raise ValueError(problem)
        self.check_stability(max_speed)
        return drive_arr, noise_arr, force_arr, torque_arr

    def restart(self, state: SolidState, rows: slice, seed: int, init: str = "random") -> None:
        """Write :meth:`initial_state` ``(seed, init)`` of this solid into ``rows`` of ``state``.

        The rows (as many as this solid has: one walker, or one arena's W walkers of a larger
        batch) start at rest, healthy (status 0) at time 0, with the noise generators of
        ``seed``: a sub-env's restart does not depend on the batch it sits in.
        """
        fresh = self.initial_state(seed, init)
        state.y[rows] = fresh.y
        state.rng[rows] = fresh.rng
        state.status[rows] = 0
        state.time[rows] = 0.0

    def check_stability(self, max_speed: float) -> None:
        """``ValueError`` unless ``dt`` is stable for every system at speeds up to ``max_speed``.

        :func:`~cilia_envs.physics.schemes.check_step_stability` for the binding systems
        of the batch (the smallest positive ``M``, the smallest ``tau_n``); ``max_speed`` is
        the largest drive plus the largest nudge force magnitude (``V0``).
        """
        check_step_stability(self.dt, self._min_inertia, self._min_tau, max_speed)

    def contact_step_limit(self, max_speed: float | np.ndarray) -> tuple[float, str]:
        """Largest stable ``dt`` of the arena contacts, and what sets it.

        The smaller of the linearised static contact (:func:`contact_step_limit` at
        :meth:`DiskArena.contact_stiffness` of the load ``max_speed``) and, for ``M > 0`` and a
        design with polar units, the impact at ``max_speed`` (:func:`impact_step_limit`), over
        the systems of the batch; with several walkers per arena, the same two for a pair of
        walkers (:meth:`WalkerContact.contact_stiffness`, :meth:`WalkerContact.impact_stiffness`).
        Walkers of bistable units never come near the drive's speed in the arena
        (``docs/physics.md``), so they get the static bound only. :meth:`advance` does not call
        it: the engine leaves the contacts to its callers (the envs check them at construction);
        a step beyond it may diverge, which is then raised or flagged at run time.

        Args:
            max_speed: largest speed (``V0``) the controls sustain: a scalar, or one per row.

        Returns:
            ``(dt_limit, description)``; ``(inf, "")`` without an arena.
        """
        speeds = np.broadcast_to(np.asarray(max_speed, dtype=float), self.inertia.shape)
        arena = self.boundary
        if not isinstance(arena, DiskArena):
            return math.inf, ""
        positions = self.design.positions[:, :2]
        # Bistable units (bidirectional5, ring16) keep the arena walker far below the drive
        # (1.2-1.5 V0 measured at drive 5): no impact at the drive's speed; the static bound only.
        polar = bool(np.any(self.design.kinds == UnitKind.POLAR))
        limits = [(math.inf, "")]
        for inertia, speed in sorted(set(zip(self.inertia.tolist(), speeds.tolist(), strict=True))):
            if speed > 0:
                limits += self._ring_limits(arena, inertia, speed, positions, polar)
                if self.walkers > 1:
                    limits += self._pair_limits(arena, inertia, speed, positions, polar)
        return min(limits)

    def _ring_limits(
        self, arena: DiskArena, inertia: float, speed: float, positions: np.ndarray, polar: bool
    ) -> list[tuple[float, str]]:
        """The ring's static contact at load ``speed`` and, with momentum, its impact."""
        k = arena.contact_stiffness(speed, positions)
        limits = [
            (
                contact_step_limit(inertia, k, self.params.scheme),
                f"the static contact of the arena ring at load {speed:.3g} (stiffness {k:.3g})",
            )
        ]
        if inertia > 0 and polar:
            k_imp = arena.impact_stiffness(speed, inertia, positions)
            flight = 2.0 * (arena.radius - arena.sigma - self.design.radius) / speed
            limits.append(
                (
                    self._impact_limit(inertia, k_imp, flight),
                    f"an impact on the arena ring at speed {speed:.3g}, M = "
                    f"{inertia:g} (stiffness {k_imp:.3g})",
                )
            )
        return limits

    def _impact_limit(self, inertia: float, stiffness: float, flight: float) -> float:
        """The step limit of an impact reaching ``stiffness``, for this engine's scheme.

        Euler and Heun gain energy on an under-resolved contact, so their bound is the bounce
        balance (:func:`impact_step_limit`); symplectic Euler contracts phase-space area and
        gains none, so for it an impact only needs the linearised contact at its deepest
        stiffness to be stable (:func:`contact_step_limit`).
        """
        if self.params.scheme == "symplectic":
            return contact_step_limit(inertia, stiffness, "symplectic")
        return impact_step_limit(inertia, stiffness, flight)

    def _pair_limits(
        self, arena: DiskArena, inertia: float, speed: float, positions: np.ndarray, polar: bool
    ) -> list[tuple[float, str]]:
        """Two walkers pressed together at load ``speed`` and, with momentum, colliding.

        The gap between two walkers is the ring's problem with twice the stiffness and, in a
        collision, twice the energy (:class:`WalkerContact`). Its flight, the time between two
        collisions, is taken as one arena radius at the closing speed ``2 speed``: half the
        ring's, since a walker meets the others at least as often as the wall. Jams (chains of
        walkers pressed against the ring, loads adding up) are not bounded.
        """
        pair, scale = self.walker_contact, arena.wall_scale(len(positions))
        k = pair.contact_stiffness(speed, positions, scale)
        limits = [
            (
                contact_step_limit(inertia, k, self.params.scheme),
                f"two walkers pressed together at load {speed:.3g} (stiffness {k:.3g})",
            )
        ]
        if inertia > 0 and polar:
            k_imp = pair.impact_stiffness(speed, inertia, positions, scale)
            flight = (arena.radius - arena.sigma - self.design.radius) / speed
            limits.append(
                (
                    self._impact_limit(inertia, k_imp, flight),
                    f"a head-on collision of two walkers at speed {speed:.3g}, M = "
                    f"{inertia:g} (stiffness {k_imp:.3g})",
                )
            )
        return limits

    def advance(
        self,
        state: SolidState,
        n_steps: int,
        *,
        drive: float | np.ndarray = 1.0,
        noise: float | np.ndarray | None = None,
        force: float | np.ndarray = 0.0,
        torque: float | np.ndarray = 0.0,
        record_every: int = 0,
        on_divergence: str = "raise",
    ) -> Records | None:
        """Advance ``state`` in place by ``n_steps`` steps of ``dt`` in one compiled call.

        Args:
            state: from :meth:`initial_state` (same B and dimension).
            n_steps: number of steps (>= 0).
            drive: active-force amplitude ``a``: scalar, ``(B,)`` or ``(B, n_steps)``.
            noise: ``D`` per system (scalar or ``(B,)``); ``None`` uses the parameters'.
                Systems with ``D = 0`` draw no random numbers.
            force: external body force, scalar or ``(dim,)`` or ``(B, dim)``, units of
                ``gamma V0`` (a force of 1 drives the free body at speed 1).
            torque: external torque ``T_ext`` per system (2D only).
            record_every: record a sample every this many steps (0: record nothing).
            on_divergence: ``"raise"`` (:class:`SimulationDiverged`) or ``"flag"`` (leave the
                step in ``state.status`` and freeze the system).

        Returns:
            :class:`Records` if ``record_every > 0``, else ``None``. Samples after a
            divergence are NaN.
        """
        self._check_state(state)
        if not isinstance(n_steps, (int, np.integer)) or n_steps < 0:
            raise ValueError(f"n_steps must be a non-negative integer, got {n_steps!r}")
        if not isinstance(record_every, (int, np.integer)) or record_every < 0:
            raise ValueError(f"record_every must be a non-negative integer, got {record_every!r}")
        if on_divergence not in ("raise", "flag"):
            raise ValueError(f"on_divergence must be 'raise' or 'flag', got {on_divergence!r}")
        drive_arr, noise_arr, force_arr, torque_arr = self._controls(
            n_steps, drive, noise, force, torque
        )
        n_rec = n_steps // record_every if record_every else 0
        columns = 3 if self.dim == 1 else 7
        records = np.full((self.n_rows, max(n_rec, 1), columns), np.nan)
        already = state.status.copy()
        args = self.kernel_args(
            state,
            n_steps,
            drive=drive_arr,
            noise=noise_arr,
            force=force_arr,
            torque=torque_arr,
            record_every=record_every,
            records=records,
        )
        self.kernel(*args)
        if self.walkers > 1:  # a diverged walker freezes its whole arena
            arena_status = state.status.reshape(self.n_systems, self.walkers).max(axis=1)
            state.status[:] = np.repeat(arena_status, self.walkers)
        t0 = state.time[0]
        b = _advance_clocks(state.status, already, state.time, n_steps * self.dt)
        if b >= 0 and on_divergence == "raise":
            raise SimulationDiverged(b, int(state.status[b]), self.describe_system(b))
        if not record_every:
            return None
        return self._records(records[:, :n_rec], t0, record_every)

    def bound_kernel(
        self,
        state: SolidState,
        n_steps: int,
        *,
        drive: np.ndarray,
        noise: np.ndarray,
        force: np.ndarray,
        torque: np.ndarray,
        records: np.ndarray,
    ) -> Callable[[], None]:
        """The compiled call of :meth:`advance`, bound to fixed arrays (one batch, many calls).

        ``functools.partial(self.kernel, *self.bound_args(...))``: the arguments of
        :meth:`bound_args` (see there for what the caller guarantees), bound once.
        """
        args = self.bound_args(
            state, n_steps, drive=drive, noise=noise, force=force, torque=torque, records=records
        )
        return functools.partial(self.kernel, *args)

    def bound_args(
        self,
        state: SolidState,
        n_steps: int,
        *,
        drive: np.ndarray,
        noise: np.ndarray,
        force: np.ndarray,
        torque: np.ndarray,
        records: np.ndarray,
    ) -> tuple:
        """The checked kernel arguments of a batch stepped many times (``kernels.Advance*Args``).

        For a caller that steps one batch many times (the envs: one call per control
        interval). The call reads the control arrays when it runs, so the caller refills them
        in place. It checks nothing per call: the caller guarantees what :meth:`advance`
        checks (finite ``drive >= 0``, ``noise >= 0``, the step-stability bound of
        :func:`~cilia_envs.physics.schemes.check_step_stability` for the largest drive and
        force), typically once for the bounds of its inputs. Divergence is flagged in
        ``state.status`` (``on_divergence="flag"``); one sample is recorded at the end into
        ``records[:, 0]``; ``state.time`` is left to the caller, and so is, with several
        walkers per arena, the arena's freeze (:meth:`advance` spreads a diverged walker's
        status to its arena's other rows; :mod:`cilia_envs.envs.swarm_interval` does it too).

        Args:
            state: the state advanced in place by every call.
            n_steps: steps per call (>= 1).
            drive: ``(B, 1)`` float64 (constant over the call) or ``(B, n_steps)``.
            noise: ``(B,)`` float64.
            force: ``(B, dim)`` float64.
            torque: ``(B,)`` float64 (zeros in 1D).
            records: ``(B, 1, 3)`` (1D) or ``(B, 1, 7)`` (2D) float64.
        """
        self._check_state(state)
        if not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
            raise ValueError(f"n_steps must be a positive integer, got {n_steps!r}")
        b = self.n_rows
        columns = 3 if self.dim == 1 else 7
        expected = {
            "drive": (b, drive.shape[1] if drive.ndim == 2 else -1),
            "noise": (b,),
            "force": (b, self.dim),
            "torque": (b,),
            "records": (b, 1, columns),
        }
        for name, arr in zip(expected, (drive, noise, force, torque, records), strict=True):
            good = arr.dtype == np.float64 and arr.flags.c_contiguous
            if not good or arr.shape != expected[name]:
                raise ValueError(
                    f"{name} must be a C-contiguous float64 array of shape "
                    f"{expected[name]}, got {arr.dtype} {arr.shape}"
                )
        if drive.shape[1] not in (1, n_steps):
            raise ValueError(f"drive must have 1 or {n_steps} columns, got {drive.shape[1]}")
        return self.kernel_args(
            state,
            n_steps,
            drive=drive,
            noise=noise,
            force=force,
            torque=torque,
            record_every=n_steps,
            records=records,
        )

    @property
    def kernel(self) -> Callable[..., None]:
        """The compiled kernel of this batch: serial, or threaded over systems for large B."""
        return kernels.compiled_kernel(*self.kernel_spec.factory_args)

    @property
    def kernel_spec(self) -> KernelSpec:
        """Where :attr:`kernel` comes from (``kernels.compiled_kernel``), for a helper process."""
        parallel = self.n_systems >= PARALLEL_MIN_SYSTEMS
        units = self.unit_mix
        return KernelSpec(
            kernels.__name__, "compiled_kernel", (self.dim, self.params.scheme, units, parallel)
        )

    @property
    def unit_mix(self) -> int:
        """The design's units for the kernels: ``kernels.POLAR``, ``BISTABLE`` or ``MIXED``."""
        return kernels.unit_mix(self.design.kinds)

    def kernel_args(
        self,
        state: SolidState,
        n_steps: int,
        *,
        drive: np.ndarray,
        noise: np.ndarray,
        force: np.ndarray,
        torque: np.ndarray,
        record_every: int,
        records: np.ndarray,
    ) -> tuple:
        """The arguments of :attr:`kernel`, by name: ``kernels.Advance1DArgs`` or ``Advance2DArgs``.

        The one place that says where each kernel argument comes from (state, parameters,
        design, boundary, controls, step and records). It checks nothing: :meth:`advance` and
        :meth:`bound_args` check their inputs first. ``self.kernel(*args)`` runs it.
        """
        named = {
            "y": state.y,
            "rng": state.rng,
            "status": state.status,
            "inertia": self.inertia,
            "tau_n": self.tau_n,
            "noise": noise,
            "drive": drive,
            "force": force,
            "torque": torque,
            "dt": self.dt,
            "n_steps": int(n_steps),
            "record_every": int(record_every),
            "records": records,
            **self._design_args,
            **self._boundary_args,
        }
        if self.dim == 1:
            del named["torque"]
            return kernels.Advance1DArgs(**named)
        return kernels.Advance2DArgs(**named)

    def _records(self, raw: np.ndarray, t0: float, record_every: int) -> Records:
        n_rec = raw.shape[1]
        t = t0 + self.dt * record_every * np.arange(1, n_rec + 1)
        zeros = np.zeros(raw.shape[:2])
        contact = raw[..., -1] > 0.5
        if self.dim == 1:
            return Records(t, raw[..., 0], zeros, zeros, raw[..., 1], zeros, zeros, contact)
        return Records(
            t, raw[..., 0], raw[..., 1], raw[..., 2], raw[..., 3], raw[..., 4], raw[..., 5], contact
        )

    def _check_state(self, state: SolidState) -> None:
        if not isinstance(state, SolidState):
            raise ValueError(f"state must be a SolidState, got {type(state).__name__}")
        if state.y.shape != (self.n_rows, self.state_size) or state.dim != self.dim:
            raise ValueError(
                f"state has shape {state.y.shape} (dim {state.dim}); this simulator needs "
                f"({self.n_rows}, {self.state_size}) (dim {self.dim})"
            )

    def describe_system(self, b: int) -> str:
        """Parameters of system ``b`` in words (for error messages and logs)."""
        return (
            f"design {self.design.name}, M={self.inertia[b]:g}, tau_n={self.tau_n[b]:g}, "
            f"D={self.noise[b]:g}, dt={self.dt:g}, scheme={self.params.scheme}, "
            f"boundary={self.boundary!r}"
        )


@njit(cache=True)
def _advance_clocks(status, before, time, span):  # pragma: no cover (compiled)
    """Add ``span`` to the healthy systems' clocks; return the first newly diverged, or -1."""
    first = -1
    for b in range(status.shape[0]):
        if status[b] == 0:
            time[b] += span
        elif before[b] == 0 and first < 0:
            first = b
    return first


def vortex_rotation_rate(design: Design | str, tau_n: float) -> float:
    """Steady rotation rate of the noiseless vortex state, in units of ``V0 / l0``.

    Bistable units with azimuthal axes turn with the body and push along ``r_i^perp`` at full
    strength. A polar unit lags behind the rotating body: in steady rotation ``theta_i' = omega``
    and Eq. (rigid_2D) gives ``omega = (omega |r_i| / tau_n) sin delta_i``, so its force makes the
    angle ``delta_i`` with the azimuth, ``sin delta_i = tau_n / |r_i|``, and contributes the torque
    ``|r_i| cos delta_i = sqrt(|r_i|^2 - tau_n^2)``. Hence (for units with ``|r_i| > tau_n``)::

        omega_v = sum_i sqrt(|r_i|^2 - tau_n^2) / I   (polar),   sum_i |r_i| / I   (bistable)

    which is below the fully azimuthal ``sum_i |r_i| / I`` and the paper's ``sqrt(N / I)``.
    Units closer to the centre than ``tau_n`` cannot follow the rotation and are counted as
    contributing no mean torque.
    """
    d = get_design(design)
    check_positive("tau_n", tau_n)
    r = np.hypot(d.positions[:, 0], d.positions[:, 1])
    polar = d.kinds == UnitKind.POLAR
    lag = np.sqrt(np.clip(r**2 - tau_n**2, 0.0, None))
    return float(np.sum(np.where(polar, lag, r)) / d.inertia)


def unit_forces(design: Design, state: SolidState) -> np.ndarray:
    """``(B, N, 2)`` lab-frame active force of every unit of ``state``'s B rows.

    Polar units push along ``n_i = (cos theta_i, sin theta_i)``, bistable ones along
    ``m_i e_i(phi)`` (their body-frame axis turned by the body angle; ``phi = 0`` in 1D).
    Non-finite entries (a diverged system) count as zero.
    """
    units = np.nan_to_num(state.units)
    phi = np.nan_to_num(state.phi)[:, None]
    axes = design.axis_vectors
    ax = np.cos(phi) * axes[:, 0] - np.sin(phi) * axes[:, 1]
    ay = np.sin(phi) * axes[:, 0] + np.cos(phi) * axes[:, 1]
    bistable = design.kinds == UnitKind.BISTABLE
    fx = np.where(bistable, units * ax, np.cos(units))
    fy = np.where(bistable, units * ay, np.sin(units))
    return np.stack([fx, fy], axis=-1)
