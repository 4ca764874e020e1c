"""Passive-scene statistics: run one scene of the engine and reduce it to the paper's numbers.

:func:`scene_statistics` is what ``cilia-envs stats`` prints and what a sweep evaluates per
point. Everything is in the model's dimensionless units (lengths in inter-cilia spacings ``l0``,
times in ``l0 / V0``).

How a sample is classified (:mod:`cilia_envs.analysis.modes`): the pose is sampled every
``sample_every`` time units after a ``transient``; the scores are ``|V| / v_ref`` with
``v_ref = 1`` (the speed of a fully polarized solid at unit drive) and ``|omega| / omega_ref``
with ``omega_ref`` the noiseless vortex rate (:func:`vortex_rotation_rate`); a mode is entered
at score 0.5 and left below 0.25, and runs shorter than ``min_dwell`` time units are merged into
their neighbours. On a track, |V_x| / 1 is the only score and the rest mode is TRAPPED.

The trapped weight (Figs S7H, S8H) is the fraction of samples with ``|V_x| < trapped_threshold``
(default 0.1 V0). ``v0`` and ``omega0`` are the peaks of the Gaussian-filtered histograms of
|V| and omega (SI 1.D.3; :mod:`cilia_envs.analysis.peaks`), with their half-maximum widths.
A switch is a change between two locomotion modes (:mod:`cilia_envs.analysis.switching`); its
rate is counted per 1000 time units over all systems, with the standard error over systems.

With ``walkers = n > 1`` each of the ``systems`` arenas holds n walkers that collide through
:class:`~cilia_envs.physics.boundaries.WalkerContact` (Fig 6); every walker is classified on its
own and the statistics pool the ``systems x n`` walkers, so rates are *per walker* (per 1000
time units of one walker's time, their error the standard error over walkers) and fractions
are fractions of walker-time. A contact is a wall or walker–walker force at some step since
the previous sample; ``contacts_per_1000`` counts the contacts that begin (a sample with
contact after one without) per walker.

Ctrl-C during :func:`simulate` (so during :func:`scene_statistics`) raises
:class:`SceneInterrupted`, a ``KeyboardInterrupt`` that keeps the chunks finished before it:
its :meth:`~SceneInterrupted.statistics` are those of the time simulated so far, marked
``"partial": true``. Progress bars (tqdm, on stderr) show the chunks of a run; a function whose
``progress`` is left at None shows them when the environment variable :data:`PROGRESS_ENV` is
``1`` (:func:`progress_default` sets it for a block: ``cilia-envs figure`` runs a figure's
script inside one, and worker processes started in it inherit it).
"""

from __future__ import annotations

import contextlib
import math
import os
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import asdict, dataclass, fields

import numpy as np

from cilia_envs.analysis.modes import (
    Mode,
    ModeDefinition,
    classify_1d,
    classify_2d,
    mode_fractions,
)
from cilia_envs.analysis.peaks import cruise_speed_peak, rotation_peaks
from cilia_envs.analysis.switching import near_collision_fraction, switching_events
from cilia_envs.analysis.track import second_moment, trapped_fraction
from cilia_envs.physics.active_solid import (
    INITIAL_CONDITIONS,
    ActiveSolid,
    ActiveSolidParams,
    Records,
    vortex_rotation_rate,
)
from cilia_envs.physics.boundaries import (
    WALL_FORCE_READINGS,
    WCA_FORMS,
    DiskArena,
    Track,
    si_pinned_count,
)
from cilia_envs.physics.designs import Design, UnitKind, get_design
from cilia_envs.validation import check_positive

#: Scene names and the unit kinds they simulate.
SCENES = ("track", "track-bidirectional", "arena")
#: Time units simulated per compiled call (bounds the memory of the records).
CHUNK_TIME = 1000.0
#: Fraction of this machine's physical memory a scene's records may take (:func:`check_memory`).
MEMORY_FRACTION = 0.5
#: Environment variable: ``1`` shows the progress bars of calls whose ``progress`` is None.
PROGRESS_ENV = "CILIA_ENVS_PROGRESS"


@dataclass(frozen=True)
class SceneConfig:
    """One passive scene (every field is a ``cilia-envs stats`` option).

    Attributes:
        scene: ``"track"`` (polar units, Eqs. rigid_1D), ``"track-bidirectional"`` (bistable
            units along x, Eqs. rigid_1D_bidirectional) or ``"arena"`` (Eqs. rigid_2D).
        design: a named design (``square10``, ``square5``, ``bidirectional5``, ``ring16``). On a
            bidirectional track every unit is made bistable along x, whatever the design.
        inertia, noise, tau_n, dt, scheme: :class:`ActiveSolidParams` fields (M, D, tau_n).
            The scheme defaults to ``"heun"``, not the SI's Euler–Maruyama: at ``dt = 1e-2``
            Euler's switching rates depend on the step (``docs/physics.md``, "Step size"),
            Heun's at the same step agree with Euler at ``dt = 2.5e-3``; peaks agree either
            way. :meth:`fig_s9` is the SI's exact setting.
        duration: simulated time per system (``l0 / V0``), after the transient.
        transient: time discarded at the start (``l0 / V0``).
        seed: seed of the batch.
        init: ``random`` (paper), ``aligned`` or ``vortex``.
        track_length: ``L_track`` (``l0``), 1D scenes.
        arena_radius: ``R_arena`` (``l0``), arena scene.
        n_pinned: pinned particles of the arena's ring; 0 (default) keeps the SI's spacing
            (:func:`~cilia_envs.physics.boundaries.si_pinned_count`: 200 up to 30 l0).
        wall_force, wca_form: readings of the SI (:class:`DiskArena`).
        systems: independent systems B, run batched and pooled.
        sample_every: sampling interval of the pose (``l0 / V0``).
        min_dwell: shortest mode run kept by the classifier (``l0 / V0``).
        trapped_threshold: |V_x| below which a 1D sample counts as trapped (V0).
        walkers: walkers n per arena (arena scene only; 1 is the single walker). They start
            apart on a lattice (:meth:`ActiveSolid.initial_state`) and are pooled.
    """

    scene: str = "arena"
    design: str = "square10"
    inertia: float = 1.0
    noise: float = 0.2
    tau_n: float = 0.5
    dt: float = 0.01
    scheme: str = "heun"
    duration: float = 2000.0
    transient: float = 50.0
    seed: int = 0
    init: str = "random"
    track_length: float = 40.0
    arena_radius: float = 30.0
    n_pinned: int = 0
    wall_force: str = "mean"
    wca_form: str = "as_written"
    systems: int = 1
    sample_every: float = 0.1
    min_dwell: float = 1.0
    trapped_threshold: float = 0.1
    walkers: int = 1

    def __post_init__(self) -> None:
        if self.scene not in SCENES:
            raise ValueError(f"scene must be one of {SCENES}, got {self.scene!r}")
        if self.init not in INITIAL_CONDITIONS:
            raise ValueError(f"init must be one of {INITIAL_CONDITIONS}, got {self.init!r}")
        if self.wall_force not in WALL_FORCE_READINGS or self.wca_form not in WCA_FORMS:
            raise ValueError(
                f"wall_force must be one of {WALL_FORCE_READINGS} and wca_form one of "
                f"{WCA_FORMS}, got {self.wall_force!r}, {self.wca_form!r}"
            )
        for name in ("duration", "sample_every", "trapped_threshold"):
            check_positive(name, getattr(self, name))
        # both lengths, whichever scene uses one: a negative length is never meant
        for name in ("track_length", "arena_radius"):
            check_positive(name, getattr(self, name))
        for name in ("transient", "min_dwell"):
            check_positive(name, getattr(self, name), allow_zero=True)
        if not isinstance(self.systems, int) or self.systems < 1:
            raise ValueError(f"systems must be a positive integer, got {self.systems!r}")
        if not isinstance(self.n_pinned, int) or not (self.n_pinned == 0 or self.n_pinned >= 3):
            raise ValueError(
                f"n_pinned must be 0 (SI spacing) or an integer >= 3, got {self.n_pinned!r}"
            )
        if not isinstance(self.walkers, int) or self.walkers < 1:
            raise ValueError(f"walkers must be a positive integer, got {self.walkers!r}")
        if self.walkers > 1 and self.scene != "arena":
            raise ValueError(f"walkers > 1 needs scene 'arena', got scene {self.scene!r}")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        self.params()  # validates inertia, noise, tau_n, dt, scheme (before dt divides)
        if round(self.sample_every / self.dt) < 1:
            raise ValueError(f"sample_every ({self.sample_every}) must be >= dt ({self.dt})")
        get_design(self.design)

    @classmethod
    def fig_s9(cls, **changes: object) -> SceneConfig:
        """The SI's 2D scene of Figs 4C / S9, as simulated there (Euler–Maruyama, dt = 1e-2).

        The 10x10 solid, ``D = 0.2``, ``M = 1``, ``tau_n = 0.5``, in a disk of radius 30 ``l0``;
        ``changes`` override any field.
        """
        p = ActiveSolidParams.fig_s9()
        paper = {
            "scene": "arena",
            "design": "square10",
            "inertia": p.inertia,
            "noise": p.noise,
            "tau_n": p.tau_n,
            "dt": p.dt,
            "scheme": p.scheme,
            "arena_radius": 30.0,
        }
        return cls(**{**paper, **changes})  # type: ignore[arg-type]

    def params(self) -> ActiveSolidParams:
        """The model parameters of this scene."""
        return ActiveSolidParams(self.inertia, self.tau_n, self.noise, self.dt, self.scheme)

    def build(self) -> ActiveSolid:
        """The batched simulator of this scene."""
        design = get_design(self.design)
        if self.scene != "arena":
            kind = UnitKind.BISTABLE if self.scene == "track-bidirectional" else UnitKind.POLAR
            kinds = np.full(design.n_units, kind, dtype=np.int8)
            design = Design(design.name, design.positions, kinds, np.zeros(design.n_units))
        if self.scene == "arena":
            boundary: Track | DiskArena = DiskArena(
                self.arena_radius,
                n_pinned=self.n_pinned or si_pinned_count(self.arena_radius),
                wall_force=self.wall_force,
                wca_form=self.wca_form,
            )
        else:
            boundary = Track(self.track_length)
        return ActiveSolid(
            design, self.params(), boundary, n_systems=self.systems, walkers=self.walkers
        )

    @property
    def mode_definition(self) -> ModeDefinition:
        """The classifier of the modes: the default Schmitt thresholds and ``min_dwell``."""
        return ModeDefinition(min_dwell=self.min_dwell)

    @property
    def rows(self) -> int:
        """Simulated walkers in all: ``systems x walkers`` (rows of the records)."""
        return self.systems * self.walkers


def run_memory(config: SceneConfig) -> int:
    """Bytes :func:`simulate` holds at its peak for ``config`` (records and their chunk list).

    :func:`simulate` records ``R = round(duration / dt) // round(sample_every / dt)`` samples
    of each of the ``rows`` walkers, in chunks of :data:`CHUNK_TIME` whose raw buffers (7
    float64 columns per sample in 2D, 3 and a zero column in 1D, plus the contact flags)
    stay alive until they are joined into the returned :class:`Records` (6 float64 fields and
    one bool per sample, one float64 time); the peak holds both, plus one list entry per
    chunk. The reduction that follows (:func:`summarize`) needs less. Small parts (the state,
    the kernel's own buffers) are left out.
    """
    every = round(config.sample_every / config.dt)
    n_total = round(config.duration / config.dt)
    chunk = max(every, round(CHUNK_TIME / config.dt) // every * every)
    samples = n_total // every
    raw = 7 * 8 + 1 if config.scene == "arena" else (3 + 1) * 8 + 1
    joined = 6 * 8 + 1
    per_sample = config.rows * (raw + joined) + 2 * 8
    return samples * per_sample + 8 * -(-n_total // chunk)


def physical_memory() -> int | None:
    """This machine's physical memory in bytes (``sysconf``), or None where it is unknown."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):  # pragma: no cover (no sysconf names)
        return None


def _bytes(n: float) -> str:
    """``n`` bytes in words, e.g. ``"11.4 GB"`` (powers of 1000)."""
    units = ("B", "kB", "MB", "GB", "TB", "PB", "EB")
    power = 0
    while n >= 1000 and power < len(units) - 1:
        n /= 1000
        power += 1
    return f"{n:.3g} {units[power]}"


def check_memory(config: SceneConfig, names: Mapping[str, str] | None = None) -> int:
    """Refuse a scene whose run would take more than :data:`MEMORY_FRACTION` of the memory.

    The estimate is :func:`run_memory`; the limit is :data:`MEMORY_FRACTION` (one half) of this
    machine's physical memory (:func:`physical_memory`, not what is free now nor a cgroup's
    limit). Where the machine's memory is unknown nothing is refused. :func:`simulate` and
    :func:`scene_statistics` call it before they allocate anything.

    Args:
        config: the scene.
        names: how the message names the fields ``duration``, ``sample_every`` and
            ``systems`` (``cilia-envs stats`` passes ``--duration`` etc.); the message suggests
            changing only those named here (default: all three, by their field names).

    Returns:
        The estimate, in bytes.

    Raises:
        ValueError: one line giving the estimate, how it arises, the limit and the memory.
    """
    need = run_memory(config)
    total = physical_memory()
    if total is None or need <= MEMORY_FRACTION * total:
        return need
    suggested = ("duration", "sample_every", "systems")
    name = {f: f for f in suggested} | dict(names or {})
    verbs = {"duration": "shorten", "sample_every": "raise", "systems": "lower"}
    fixes = [f"{verbs[f]} {name[f]}" for f in suggested if names is None or f in names]
    samples = round(config.duration / config.dt) // round(config.sample_every / config.dt)
    raise ValueError(
        f"this run would need about {_bytes(need)} of memory for its records "
        f"({name['duration']} {config.duration:g} / {name['sample_every']} "
        f"{config.sample_every:g} = {samples:.3g} samples x {config.rows} walker(s)), more than "
        f"the limit of {_bytes(MEMORY_FRACTION * total)} ({MEMORY_FRACTION:.0%} of this machine's "
        f"{_bytes(total)} of physical memory); {', '.join(fixes[:-1])}"
        f"{' or ' if len(fixes) > 1 else ''}{fixes[-1]}"
    )


def progress_wanted(progress: bool | None) -> bool:
    """Whether to show a progress bar: ``progress`` if given, else :data:`PROGRESS_ENV` is "1".

    ``progress`` None leaves the choice to the environment (:func:`progress_default`).
    """
    if progress is not None:
        return bool(progress)
    return os.environ.get(PROGRESS_ENV) == "1"


@contextlib.contextmanager
def progress_default(enabled: bool) -> Iterator[None]:
    """Within the block, calls whose ``progress`` is None show their bars iff ``enabled``.

    Sets :data:`PROGRESS_ENV` to ``"1"`` or ``"0"`` (so processes started inside the block
    inherit the choice) and restores its previous value, or its absence, afterwards.
    """
    before = os.environ.get(PROGRESS_ENV)
    os.environ[PROGRESS_ENV] = "1" if enabled else "0"
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(PROGRESS_ENV, None)
        else:
            os.environ[PROGRESS_ENV] = before


@contextlib.contextmanager
def progress_bar(total: int, desc: str, progress: bool | None) -> Iterator[Callable[[], None]]:
    """A tqdm bar of ``total`` chunks on stderr, when :func:`progress_wanted` says so.

    Yields a callable that advances the bar by one chunk (it does nothing when no bar is shown).
    ``desc`` names the run at the bar's left. The bar is closed when the block ends, also by an
    exception (it then stays as it was).
    """
    if not progress_wanted(progress):
        yield lambda: None
        return
    from tqdm import tqdm

    with tqdm(total=total, desc=desc, unit="chunk") as bar:
        yield bar.update


def chunk_sizes(total: int, chunk: int) -> list[int]:
    """``total`` steps as calls of ``chunk`` steps and one shorter call for the rest, if any."""
    return [chunk] * (total // chunk) + ([total % chunk] if total % chunk else [])


def join_records(pieces: list[Records]) -> Records:
    """The records of consecutive engine calls as one (samples joined along the last axis)."""
    return Records(
        *(np.concatenate([getattr(p, f.name) for p in pieces], axis=-1) for f in fields(Records))
    )


class SceneInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped :func:`simulate`; holds what the chunks finished before it recorded.

    A ``KeyboardInterrupt``, so code that does not look for it stops as on any Ctrl-C. The
    chunk running when the signal came (the engine notices it only when the compiled call
    returns) is not kept.

    Attributes:
        config: the scene.
        records: the finished chunks' records after the transient (None if none finished).
        seconds: kernel seconds of the transient and the finished chunks.
        steps: walker-steps of the transient and the finished chunks (0 if none finished).
        simulated: time per walker the records cover (``l0 / V0``; 0 if none).
    """

    def __init__(
        self,
        config: SceneConfig,
        records: Records | None,
        seconds: float,
        steps: int,
        simulated: float,
    ) -> None:
        super().__init__(
            f"after {simulated:g} of {config.duration:g} time units per walker were simulated"
        )
        self.config = config
        self.records = records
        self.seconds = seconds
        self.steps = steps
        self.simulated = simulated

    def statistics(self) -> dict | None:
        """:func:`summarize` of the finished chunks, or None when no chunk finished.

        The dict has ``"partial": true`` and the time they cover as ``simulated_duration``.
        """
        if self.records is None:
            return None
        return summarize(
            self.config, self.records, self.seconds, self.steps, duration=self.simulated
        )


def simulate(config: SceneConfig, progress: bool | None = None) -> tuple[Records, float, int]:
    """Run a scene; return its records after the transient, the kernel seconds, walker-steps.

    The records have one row per walker (walker ``w`` of arena ``b`` in row ``b n + w``).

    The run is split into calls of at most :data:`CHUNK_TIME` time units; ``progress`` shows a
    tqdm bar over them on stderr (None: as :func:`progress_wanted` says).

    Raises:
        ValueError: before anything is allocated, if the records would take more than
            :data:`MEMORY_FRACTION` of this machine's physical memory (:func:`check_memory`).
        SceneInterrupted: on Ctrl-C (``KeyboardInterrupt``) during the run, with the records
            of the chunks finished before it.
    """
    check_memory(config)
    solid = config.build()
    state = solid.initial_state(config.seed, init=config.init)
    every = round(config.sample_every / config.dt)
    n_transient = round(config.transient / config.dt)
    n_total = round(config.duration / config.dt)
    chunk = max(every, round(CHUNK_TIME / config.dt) // every * every)
    sizes = chunk_sizes(n_total, chunk)
    seconds = 0.0
    done: list[tuple[int, Records]] = []  # (steps, records) of each finished chunk
    desc = f"{config.scene} {config.design}" + (f" x{config.walkers}" if config.walkers > 1 else "")
    with progress_bar(len(sizes), desc, progress) as advanced:
        try:
            t0 = time.perf_counter()
            solid.advance(state, n_transient)
            seconds += time.perf_counter() - t0
            for size in sizes:
                t0 = time.perf_counter()
                rec = solid.advance(state, size, record_every=every)
                seconds += time.perf_counter() - t0
                done.append((size, rec))
                advanced()
        except KeyboardInterrupt as exc:
            n_done = sum(size for size, _ in done)
            raise SceneInterrupted(
                config,
                join_records([rec for _, rec in done]) if done else None,
                seconds,
                (n_transient + n_done) * config.rows if done else 0,
                n_done * config.dt,
            ) from exc
    merged = join_records([rec for _, rec in done])
    return merged, seconds, (n_transient + n_total) * config.rows


def _peak_dict(peak) -> dict[str, float]:
    return {"position": peak.position, "low": peak.low, "high": peak.high}


def scene_statistics(progress: bool | None = None, **options: object) -> dict:
    """Run the scene ``SceneConfig(**options)`` and return its statistics as a JSON-able dict.

    Keys: ``config``; ``trapped_fraction`` and ``vx2`` (1D, else None); ``v0`` (translational
    peak of |V|, None if none) and ``v0_peak`` (with its half-maximum crossings); ``omega0``
    (rotational peaks, sorted; empty if none); ``omega_vortex`` (noiseless vortex rate);
    ``mode_fractions``; ``switches`` (count), ``switches_per_1000`` and its error
    ``switches_per_1000_err`` (the standard error of the per-system rates when ``systems > 1``,
    which also counts that switches cluster in some systems; the Poisson ``sqrt(n)`` error of a
    single system otherwise — it underestimates the run-to-run spread);
    ``switch_types`` (counts by ``"from->to"``); ``switches_near_contact`` (fraction within one
    time unit of a contact); ``mode_definition`` (the classifier, one line:
    :meth:`ModeDefinition.describe` and the scores); ``contact_fraction``;
    ``contacts_per_1000`` (contacts begun per walker); ``integration_steps`` (walker-steps);
    ``wall_seconds`` (kernel time only, compilation excluded by a warm-up call);
    ``simulated_duration`` (time per walker the statistics cover) and ``partial`` (false; true
    only in the statistics of :class:`SceneInterrupted`). With several walkers every rate and
    fraction is per walker (see the module docstring). ``progress``: as :func:`simulate`'s.

    Raises:
        ValueError: for invalid options (:class:`SceneConfig`), or, before anything runs, a
            run whose records would not fit in :data:`MEMORY_FRACTION` of this machine's
            physical memory (:func:`check_memory`).
        SceneInterrupted: on Ctrl-C during the simulation (see :func:`simulate`).
    """
    config = scene_config(**options)
    check_memory(config)  # before the warm-up's compilation
    warm_up(config)
    rec, seconds, steps = simulate(config, progress=progress)
    return summarize(config, rec, seconds, steps)


def scene_config(**options: object) -> SceneConfig:
    """``SceneConfig(**options)``; ``TypeError`` listing the allowed names for an unknown one.

    Also :func:`scene_statistics`'s ``validate``: a sweep calls it on every point before the
    first one runs (:func:`cilia_envs.sweep.check_points`).
    """
    allowed = {f.name for f in fields(SceneConfig)}
    unknown = set(options) - allowed
    if unknown:
        raise TypeError(f"unknown option(s) {sorted(unknown)}; allowed: {sorted(allowed)}")
    return SceneConfig(**options)  # type: ignore[arg-type]


scene_statistics.validate = scene_config  # type: ignore[attr-defined]


def summarize(
    config: SceneConfig,
    rec: Records,
    seconds: float,
    steps: int,
    duration: float | None = None,
) -> dict:
    """Reduce the records of :func:`simulate` to the dict of :func:`scene_statistics`.

    ``duration`` is the time per walker the records cover (default ``config.duration``; the
    records of an interrupted run cover less): rates are per that time, and the result's
    ``partial`` is true when it is shorter than ``config.duration``.
    """
    duration = config.duration if duration is None else duration
    one_d = config.scene != "arena"
    t = rec.t
    omega_ref = vortex_rotation_rate(get_design(config.design), config.tau_n)
    all_modes = classify_rows(config, rec)
    events = [
        (switching_events(modes, t), contact)
        for modes, contact in zip(all_modes, rec.contact, strict=True)
    ]
    n_switch = sum(len(ev) for ev, _ in events)
    total_time = duration * config.rows
    types: dict[str, int] = {}
    for ev, _ in events:
        for a, b in zip(ev.from_mode, ev.to_mode, strict=True):
            key = f"{Mode(a).name.lower()}->{Mode(b).name.lower()}"
            types[key] = types.get(key, 0) + 1
    near = [
        near_collision_fraction(ev.time, contact, t, 1.0) * len(ev)
        for ev, contact in events
        if len(ev)
    ]
    speed = rec.speed.ravel()
    omega = rec.omega.ravel()
    # histogram ranges padded by 25% so a peak at the largest sample is not at the edge
    top = 1.25 * float(speed.max())
    v0 = cruise_speed_peak(speed, range=(0.0, top), min_speed=0.25) if top > 0 else None
    spin = 1.25 * float(np.abs(omega).max())
    omega0 = (
        rotation_peaks(omega, range=(-spin, spin), min_rate=0.25 * omega_ref)
        if spin > 0 and not one_d
        else []
    )
    vx = rec.vx.ravel()
    return {
        "config": asdict(config),
        "trapped_fraction": trapped_fraction(vx, config.trapped_threshold) if one_d else None,
        "vx2": second_moment(vx) if one_d else None,
        "v0": v0.position if v0 else None,
        "v0_peak": _peak_dict(v0) if v0 else None,
        "omega0": [p.position for p in omega0],
        "omega0_peaks": [_peak_dict(p) for p in omega0],
        "omega_vortex": None if one_d else omega_ref,
        "mode_fractions": mode_fractions(np.concatenate(all_modes)),
        "switches": n_switch,
        "switches_per_1000": 1000.0 * n_switch / total_time,
        "switches_per_1000_err": _rate_error(events, duration),
        "switch_types": types,
        "switches_near_contact": sum(near) / n_switch if n_switch else None,
        "mode_definition": config.mode_definition.describe()
        + ("; scores |V_x| / 1" if one_d else "; scores |V| / 1, omega / omega_vortex"),
        "contact_fraction": float(rec.contact.mean()),
        "contacts_per_1000": 1000.0 * contacts_begun(rec.contact) / total_time,
        "integration_steps": steps,
        "wall_seconds": seconds,
        "simulated_duration": duration,
        "partial": duration < config.duration,
    }


def classify_rows(config: SceneConfig, rec: Records) -> list[np.ndarray]:
    """The mode sequence of every walker (row of ``rec``), as :func:`summarize` classifies it.

    2D: scores ``|V| / 1`` and ``omega / omega_v``; 1D: ``|V_x| / 1``; runs shorter than
    ``min_dwell`` merged (see the module docstring). Returns one int8 array per row.
    """
    dwell = config.mode_definition.dwell_samples(config.sample_every)
    if config.scene != "arena":
        return [classify_1d(vx, 1.0, min_dwell=dwell) for vx in rec.vx]
    omega_ref = vortex_rotation_rate(get_design(config.design), config.tau_n)
    return [
        classify_2d(speed, omega, 1.0, omega_ref, min_dwell=dwell)
        for speed, omega in zip(rec.speed, rec.omega, strict=True)
    ]


def contacts_begun(contact: np.ndarray) -> int:
    """Contacts that begin in ``contact`` ``(rows, R)``: samples in contact after one without.

    A contact under way at the first sample is not counted (it began before the records).
    """
    return int(np.count_nonzero(contact[:, 1:] & ~contact[:, :-1]))


def _rate_error(events: list, duration: float) -> float:
    """Standard error of the switching rate per 1000 time units (see :func:`summarize`)."""
    counts = np.array([len(ev) for ev, _ in events], dtype=float)
    if counts.size == 1:
        return 1000.0 * math.sqrt(counts[0]) / duration
    rates = 1000.0 * counts / duration
    return float(rates.std(ddof=1) / math.sqrt(counts.size))


def warm_up(config: SceneConfig) -> float:
    """Compile (or load from the cache) the kernel this scene uses; return the seconds it took."""
    t0 = time.perf_counter()
    solid = config.build()
    solid.advance(solid.initial_state(config.seed), 1, record_every=1)
    return time.perf_counter() - t0
