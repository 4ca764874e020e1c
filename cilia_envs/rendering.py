"""Drawing walkers: pure functions from state arrays to RGB images, shared by every env.

Each ``draw_*`` function takes plain arrays in model units (lengths in ``l0``) and returns an
``(H, W, 3)`` ``uint8`` image; nothing here keeps state or imports a GUI. Matplotlib (Agg
canvas, no pyplot) is imported inside the functions so that importing the package stays cheap.
Every cilium is drawn as an arrow along its active force, coloured by the force's orientation
on a cyclic colour map (as the paper's Fig 4C and S9 snapshots), over the body outline, the
track or arena, and a short trail of past centre positions. :func:`draw_cilium` takes the
single-cilium chain in metres instead and draws it side on over the plate.
The walker and swarm frames carry a HUD in their top-left corner, written by one function
(:func:`stamp_label`) from the labels of :func:`walker_label` (one walker: Gamma, time, mode,
command) and :func:`swarm_label` (many: the same, the modes counted).
:class:`HumanViewer` shows frames in a matplotlib window for ``render_mode="human"``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Distance (``l0``) the body extends beyond its outermost units (half a cilia spacing).
BODY_MARGIN = 0.5


def _figure(width: int, height: int):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    dpi = 100
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_axis_off()
    ax.set_aspect("equal")
    return fig, ax


def _to_rgb(fig) -> NDArray[np.uint8]:
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    return np.ascontiguousarray(rgba[..., :3])


def _body_corners(centre: NDArray, phi: float, unit_positions: NDArray) -> NDArray:
    half = np.max(np.abs(unit_positions), axis=0) + BODY_MARGIN
    box = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=np.float64) * half
    c, s = math.cos(phi), math.sin(phi)
    return centre + box @ np.array([[c, s], [-s, c]])


def _draw_arrows(ax, lab, forces, scale: float, width: float, dot: float) -> None:
    """Unit dots at lab positions ``(K, 2)`` and force arrows coloured by orientation."""
    from matplotlib import colormaps

    angle = np.mod(np.arctan2(forces[:, 1], forces[:, 0]), 2.0 * math.pi) / (2.0 * math.pi)
    colours = colormaps["hsv"](angle)
    ax.scatter(lab[:, 0], lab[:, 1], s=dot, color="0.3", zorder=3)
    ax.quiver(
        lab[:, 0],
        lab[:, 1],
        forces[:, 0],
        forces[:, 1],
        color=colours,
        angles="xy",
        scale_units="xy",
        scale=1.0 / scale,
        width=width,
        zorder=4,
    )


def _draw_units(ax, centre, phi, unit_positions, forces, scale: float) -> None:
    c, s = math.cos(phi), math.sin(phi)
    lab = centre + unit_positions @ np.array([[c, s], [-s, c]])
    _draw_arrows(ax, lab, forces, scale, width=0.006, dot=6)


def _check_common(unit_positions: ArrayLike, forces: ArrayLike, trail: ArrayLike | None):
    pos = np.asarray(unit_positions, dtype=np.float64)
    f = np.asarray(forces, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 2:
        raise ValueError(f"unit_positions must have shape (N, 2), got {pos.shape}")
    if f.shape != pos.shape:
        raise ValueError(f"forces must have shape {pos.shape} like unit_positions, got {f.shape}")
    tr = None if trail is None else np.asarray(trail, dtype=np.float64).reshape(-1, 2)
    return pos, f, tr


def _arena_axes(size: int, arena_radius: float):
    """A square figure framing the disk arena, with its ring of pinned particles drawn."""
    from matplotlib.patches import Circle

    fig, ax = _figure(size, size)
    lim = 1.05 * arena_radius
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.add_patch(Circle((0.0, 0.0), arena_radius, fill=False, lw=2.0, color="0.2"))
    return fig, ax


def draw_arena(
    centre: ArrayLike,
    phi: float,
    unit_positions: ArrayLike,
    forces: ArrayLike,
    arena_radius: float,
    trail: ArrayLike | None = None,
    size: int = 400,
    label: str = "",
    colour_key: bool = True,
) -> NDArray[np.uint8]:
    """Top view of a walker in the disk arena.

    Args:
        centre: ``(2,)`` centre of the body (``l0``, arena centre at the origin).
        phi: body angle (rad).
        unit_positions: ``(N, 2)`` body-frame unit positions ``r_i`` (``l0``).
        forces: ``(N, 2)`` lab-frame active force of each unit (``n_i`` or ``m_i e_i``,
            length <= 1); arrows are drawn 0.8 ``l0`` long for a force of length 1.
        arena_radius: radius of the ring of pinned particles (``l0``).
        trail: ``(T, 2)`` past centre positions, oldest first, or None.
        size: image width and height in pixels.
        label: the HUD written in the top-left corner (:func:`stamp_label`; the envs:
            :func:`walker_label`'s Gamma, time, current and commanded mode).
        colour_key: draw the key of the arrow colours (a wheel: colour = force direction).

    Returns:
        ``(size, size, 3)`` uint8 RGB image.

    The figure and its artists are built once per ``(size, arena_radius, N, colour_key)`` and
    kept (:class:`_ArenaPainter`, a few per process); a frame restores the static background
    (arena, key) and draws only the moving artists (blitting), several times faster than
    building a figure per frame (``experiments/bench_render.py``).
    """
    pos, f, tr = _check_common(unit_positions, forces, trail)
    centre_arr = np.asarray(centre, dtype=np.float64).reshape(2)
    painter = _arena_painter(int(size), float(arena_radius), len(pos), bool(colour_key))
    return painter.paint(centre_arr, float(phi), pos, f, tr, label)


@functools.lru_cache(maxsize=8)
def _arena_painter(size: int, arena_radius: float, n_units: int, colour_key: bool):
    return _ArenaPainter(size, arena_radius, n_units, colour_key)


class _ArenaPainter:
    """A kept figure for :func:`draw_arena`: body, units, arrows, trail, label and key."""

    def __init__(self, size: int, arena_radius: float, n_units: int, colour_key: bool) -> None:
        from matplotlib import colormaps
        from matplotlib.colors import Normalize
        from matplotlib.patches import Polygon

        self.fig, ax = _arena_axes(size, arena_radius)
        self.trail = ax.plot([], [], color="tab:blue", lw=1.0, alpha=0.6)[0]
        self.body = ax.add_patch(
            Polygon(np.zeros((4, 2)), closed=True, fc="0.85", ec="0.3", lw=1.0, zorder=2)
        )
        zeros = np.zeros(n_units)
        self.dots = ax.scatter(zeros, zeros, s=6, color="0.3", zorder=3)
        self.arrows = ax.quiver(
            zeros,
            zeros,
            zeros,
            zeros,
            zeros,
            cmap=colormaps["hsv"],
            norm=Normalize(0.0, 1.0),
            angles="xy",
            scale_units="xy",
            scale=1.0 / 0.8,
            width=0.006,
            zorder=4,
        )
        if colour_key:
            _colour_key(self.fig)
        # Blitting: the arena and the key are drawn once; a frame restores them and draws
        # only the moving artists, in the order (zorder) a full draw would.
        self.ax = ax
        self.moving = (self.trail, self.body, self.dots, self.arrows)
        for artist in self.moving:
            artist.set_animated(True)
        self.fig.canvas.draw()
        self.background = self.fig.canvas.copy_from_bbox(self.fig.bbox)

    def paint(self, centre, phi, pos, forces, trail, label) -> NDArray[np.uint8]:
        c, s = math.cos(phi), math.sin(phi)
        lab = centre + pos @ np.array([[c, s], [-s, c]])
        if trail is not None and len(trail) > 1:
            self.trail.set_data(trail[:, 0], trail[:, 1])
        else:
            self.trail.set_data([], [])
        self.body.set_xy(_body_corners(centre, phi, pos))
        self.dots.set_offsets(lab)
        angle = np.mod(np.arctan2(forces[:, 1], forces[:, 0]), 2.0 * math.pi) / (2.0 * math.pi)
        self.arrows.set_offsets(lab)
        self.arrows.set_UVC(forces[:, 0], forces[:, 1], angle)
        canvas = self.fig.canvas
        canvas.restore_region(self.background)
        for artist in self.moving:
            self.ax.draw_artist(artist)
        return stamp_label(np.asarray(canvas.buffer_rgba())[..., :3], label)


def stamp_label(frame: ArrayLike, label: str) -> NDArray[np.uint8]:
    """``frame`` with ``label`` written over its top-left corner: the HUD of every env frame.

    The one text drawing of the envs' frames (:func:`draw_arena`, :func:`draw_track`,
    :func:`draw_swarm`): each line of ``label`` in black monospace at :data:`LABEL_FONTSIZE`
    in a one-pixel white halo (legible over walls and walkers), the first :data:`LABEL_MARGIN`
    pixels from the top and the left edges, one line every :func:`label_line_height` pixels;
    text beyond the frame is clipped and no pixel outside the text's cells changes.

    Args:
        frame: ``(H, W, 3)`` RGB image (uint8 values); not modified.
        label: the text, one line per line of the HUD (e.g. :func:`walker_label`); ``""``
            writes nothing.

    Returns:
        A new ``(H, W, 3)`` uint8 image.
    """
    out = np.asarray(frame).astype(np.float32)
    if out.ndim != 3 or out.shape[-1] != 3:
        raise ValueError(f"frame must have shape (H, W, 3), got {out.shape}")
    top = LABEL_MARGIN
    for line in label.splitlines():
        _stamp(out, _text_mask(line), top, LABEL_MARGIN)
        top += label_line_height()
    return out.astype(np.uint8)


def label_line_height() -> int:
    """Pixels from one line of a :func:`stamp_label` label to the next."""
    return _text_mask("").shape[0]


#: Width of the field names of a HUD label ("Gamma", "t", "mode", "command").
_FIELD = 8


def _hud(gamma: str, time_s: float, modes: Sequence[str], commanded: str | None) -> str:
    """The HUD label's lines: Gamma, time, one or more mode lines and the command."""
    lines = [f"{'Gamma':<{_FIELD}}{gamma}", f"{'t':<{_FIELD}}{time_s:.1f} s"]
    lines += [f"{'mode' if i == 0 else '':<{_FIELD}}{m}" for i, m in enumerate(modes)]
    if commanded is not None:
        lines.append(f"{'command':<{_FIELD}}{_mode_text(commanded)}")
    return "\n".join(lines)


def walker_label(gamma: float, time_s: float, mode: str, commanded: str | None = None) -> str:
    """The HUD label of a walker frame: Gamma, time (s), the current mode and the command.

    Args:
        gamma: the vibration strength of the last interval.
        time_s: simulated time (s).
        mode: the classified mode's name (a :class:`~cilia_envs.analysis.modes.Mode` name).
        commanded: what the task commands (a mode's name, or any text such as
            ``"right end"``), or None for a task without a command.

    Returns:
        The lines ``Gamma``, ``t``, ``mode`` and (with a command) ``command``; names are
        written in lower case with spaces for underscores (``ROTATION_CW`` -> ``rotation cw``).
    """
    return _hud(f"{gamma:.2f}", time_s, [_mode_text(mode)], commanded)


def swarm_label(
    gammas: ArrayLike, time_s: float, modes: Sequence[str], commanded: str | None = None
) -> str:
    """The HUD label of a frame of many walkers: :func:`walker_label`'s lines, summarised.

    Args:
        gammas: ``(W,)`` each walker's Gamma over the last interval.
        time_s: simulated time (s).
        modes: ``(W,)`` each walker's classified mode name.
        commanded: what the task commands (as :func:`walker_label`'s), or None.

    Returns:
        ``Gamma`` (one value when the walkers share it, else ``lowest to highest``), ``t``,
        then one line per mode present, ``<count> <mode>``, in alphabetical order of the mode
        (the first headed ``mode``; none for W = 0), and ``command``.
    """
    g = np.asarray(gammas, dtype=np.float64).reshape(-1)
    low, high = (f"{np.min(g):.2f}", f"{np.max(g):.2f}") if g.size else ("-", "-")
    gamma = low if low == high else f"{low} to {high}"
    names = sorted(_mode_text(m) for m in modes)
    counts = {name: names.count(name) for name in names}
    return _hud(gamma, time_s, [f"{n} {name}" for name, n in counts.items()], commanded)


def _mode_text(name: str) -> str:
    return name.lower().replace("_", " ")


#: Label font size (points) and its distance from the frame's corner (pixels).
LABEL_FONTSIZE = 8
LABEL_MARGIN = 4


#: Width (pixels) of a character cell of the label's monospace font at LABEL_FONTSIZE.
LABEL_CELL = 7


def _text_mask(line: str) -> NDArray[np.float32]:
    """Coverage ``(h, w)`` in [0, 1] of ``line`` in the label's monospace font.

    Drawing text is most of a frame's cost, so each character is rasterised once
    (:func:`_char_mask`) and a line is its cells side by side.
    """
    if not line:
        return _char_mask(" ")
    return np.concatenate([_char_mask(ch) for ch in line], axis=1)


@functools.lru_cache(maxsize=512)
def _char_mask(ch: str) -> NDArray[np.float32]:
    """Coverage of one character in a :data:`LABEL_CELL`-wide cell, rendered once and kept."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    dpi = 100
    fig = Figure(
        figsize=(3 * LABEL_CELL / dpi, 1.5 * LABEL_FONTSIZE / 72.0), dpi=dpi, facecolor="white"
    )
    FigureCanvasAgg(fig)
    fig.text(
        0.0,
        0.5,
        ch,
        va="center",
        ha="left",
        fontsize=LABEL_FONTSIZE,
        family="monospace",
        color="black",
    )
    fig.canvas.draw()
    grey = np.asarray(fig.canvas.buffer_rgba())[:, :LABEL_CELL, 0].astype(np.float32)
    return 1.0 - grey / 255.0


def _stamp(frame: NDArray[np.float32], mask: NDArray[np.float32], top: int, left: int) -> None:
    """Write ``mask`` (black text in a white halo) into ``frame`` (float RGB) at ``(top, left)``.

    The halo (the mask grown by one pixel, inside the text's cells) whitens what lies under
    the glyphs' outline, so the HUD stays legible over a wall, a walker or a trail; over the
    frames' white background it changes nothing. Clipped at the frame's edges.
    """
    h = min(mask.shape[0], frame.shape[0] - top)
    w = min(mask.shape[1], frame.shape[1] - left)
    if h > 0 and w > 0:
        halo = _grown(mask)[:h, :w, None]
        region = frame[top : top + h, left : left + w]
        region += (255.0 - region) * halo
        region *= 1.0 - mask[:h, :w, None]


def _grown(mask: NDArray[np.float32]) -> NDArray[np.float32]:
    """``mask`` dilated by one pixel (the largest value of each 3 x 3 neighbourhood)."""
    padded = np.pad(mask, 1)
    h, w = mask.shape
    shifted = [padded[i : i + h, j : j + w] for i in range(3) for j in range(3)]
    return np.max(shifted, axis=0)


def _colour_key(fig) -> None:
    """A small wheel in the top-right corner: the arrow colour of each force direction."""
    from matplotlib import colormaps

    key = fig.add_axes((0.82, 0.82, 0.16, 0.16))
    key.set_axis_off()
    key.set_aspect("equal")
    angles = np.linspace(0.0, 2.0 * math.pi, 12, endpoint=False)
    key.quiver(
        np.zeros(12),
        np.zeros(12),
        np.cos(angles),
        np.sin(angles),
        color=colormaps["hsv"](angles / (2.0 * math.pi)),
        angles="xy",
        scale_units="xy",
        scale=1.0,
        width=0.05,
    )
    key.set_xlim(-1.3, 1.3)
    key.set_ylim(-1.6, 1.3)
    key.text(0.0, -1.55, "force direction", ha="center", va="bottom", fontsize=6)


def draw_swarm(
    centres: ArrayLike,
    phis: ArrayLike,
    unit_positions: ArrayLike,
    forces: ArrayLike,
    arena_radius: float,
    trails: ArrayLike | None = None,
    size: int = 500,
    label: str = "",
) -> NDArray[np.uint8]:
    """Top view of W walkers in the disk arena (the paper's Fig 6A), as :func:`draw_arena`.

    Args:
        centres: ``(W, 2)`` centre positions (``l0``, arena centre at the origin).
        phis: ``(W,)`` body angles (rad).
        unit_positions: ``(N, 2)`` body-frame unit positions (``l0``), shared by the walkers.
        forces: ``(W, N, 2)`` lab-frame active forces (length <= 1), drawn 0.8 ``l0`` long at
            length 1.
        arena_radius: radius of the ring of pinned particles (``l0``).
        trails: ``(W, T, 2)`` past centre positions, oldest first (NaN where unfilled), or
            None.
        size: image width and height in pixels.
        label: the HUD written in the top-left corner (:func:`stamp_label`; the envs:
            :func:`swarm_label`).

    Returns:
        ``(size, size, 3)`` uint8 RGB image.
    """
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
    phi = np.asarray(phis, dtype=np.float64).reshape(-1)
    pos = np.asarray(unit_positions, dtype=np.float64)
    f = np.asarray(forces, dtype=np.float64)
    if phi.shape != (len(c),) or f.shape != (len(c), *pos.shape):
        raise ValueError(
            f"phis must have shape ({len(c)},) and forces ({len(c)}, N, 2) for "
            f"{len(c)} centres, got {phi.shape} and {f.shape}"
        )
    from matplotlib.collections import PolyCollection

    fig, ax = _arena_axes(size, arena_radius)
    for tr in [] if trails is None else np.asarray(trails, dtype=np.float64):
        ax.plot(tr[:, 0], tr[:, 1], color="tab:blue", lw=0.8, alpha=0.5)
    bodies = [_body_corners(cw, pw, pos) for cw, pw in zip(c, phi, strict=True)]
    ax.add_collection(PolyCollection(bodies, fc="0.85", ec="0.3", lw=0.8, zorder=2))
    cos, sin = np.cos(phi)[:, None], np.sin(phi)[:, None]
    lab = np.stack(
        [
            c[:, :1] + cos * pos[:, 0] - sin * pos[:, 1],
            c[:, 1:] + sin * pos[:, 0] + cos * pos[:, 1],
        ],
        axis=-1,
    )
    _draw_arrows(ax, lab.reshape(-1, 2), f.reshape(-1, 2), 0.8, width=0.002, dot=1)
    return stamp_label(_to_rgb(fig), label)


def draw_track(
    x: float,
    unit_positions: ArrayLike,
    forces: ArrayLike,
    track_length: float,
    trail: ArrayLike | None = None,
    width: int = 600,
    height: int = 200,
    label: str = "",
) -> NDArray[np.uint8]:
    """Top view of a walker on a 1D track (walls at ``+-track_length / 2``).

    Args:
        x: centre position along the track (``l0``).
        unit_positions: ``(N, 2)`` body-frame unit positions (``l0``); the body is drawn
            unrotated (the track fixes ``phi = 0``).
        forces: ``(N, 2)`` active forces (on a track ``(f_x, 0)``), drawn as for
            :func:`draw_arena`.
        track_length: distance between the walls (``l0``).
        trail: ``(T,)`` past centre positions, or None; drawn along the track's axis.
        width: image width in pixels.
        height: image height in pixels.
        label: the HUD written in the top-left corner (:func:`stamp_label`; the env:
            :func:`walker_label`).

    Returns:
        ``(height, width, 3)`` uint8 RGB image.
    """
    traj = None if trail is None else np.column_stack([np.ravel(trail), np.zeros(np.size(trail))])
    pos, f, tr = _check_common(unit_positions, forces, traj)
    from matplotlib.patches import Polygon

    fig, ax = _figure(width, height)
    half = 0.5 * track_length
    y_half = half * height / width
    ax.set_xlim(-1.03 * half, 1.03 * half)
    ax.set_ylim(-1.03 * y_half, 1.03 * y_half)
    for side in (-half, half):
        ax.plot([side, side], [-y_half, y_half], color="0.2", lw=3.0)
    ax.plot([-half, half], [0.0, 0.0], color="0.8", lw=0.8, zorder=1)
    if tr is not None and len(tr) > 1:
        ax.plot(tr[:, 0], tr[:, 1], color="tab:blue", lw=2.0, alpha=0.6)
    centre = np.array([float(x), 0.0])
    ax.add_patch(Polygon(_body_corners(centre, 0.0, pos), fc="0.85", ec="0.3", zorder=2))
    _draw_units(ax, centre, 0.0, pos, f, scale=0.8)
    return stamp_label(_to_rgb(fig), label)


def draw_cilium(
    chain: ArrayLike,
    plate_z: float,
    track_length: float,
    trail: ArrayLike | None = None,
    label: str = "",
    z0: float = 0.0,
    width: int = 600,
    height: int = 300,
) -> NDArray[np.uint8]:
    """A single cilium: the whole track from above, and the chain side on over the plate.

    The upper strip shows the track between its walls, the top body's position and a trail;
    the lower panel is a close-up, to scale, of the chain (nodes in the x-z plane, the top body
    as a block) centred on the top body, over the plate at its current height.

    Args:
        chain: ``(N, 2)`` node positions ``(x, z)`` (m), node 0 the top body, N-1 the tip.
        plate_z: current plate height ``z_g`` (m).
        track_length: distance between the walls at ``+-track_length / 2`` (m).
        trail: ``(T,)`` past top-body ``x`` (m), oldest first, or None.
        label: text written in the close-up's corner (e.g. Gamma and time).
        z0: plate height at rest (m): the close-up's vertical frame is fixed around it.
        width: image width in pixels.
        height: image height in pixels.

    Returns:
        ``(height, width, 3)`` uint8 RGB image.
    """
    from matplotlib.patches import Rectangle

    nodes = np.asarray(chain, dtype=np.float64) * 1e3  # mm
    if nodes.ndim != 2 or nodes.shape[1] != 2 or nodes.shape[0] < 2:
        raise ValueError(f"chain must have shape (N, 2) with N >= 2, got {nodes.shape}")
    half = 0.5e3 * float(track_length)
    length = float(np.sum(np.hypot(*np.diff(nodes, axis=0).T)))
    fig, strip = _figure(width, height)
    strip.set_position((0.0, 0.8, 1.0, 0.2))
    strip.set_aspect("auto")
    strip.set_xlim(-1.03 * half, 1.03 * half)
    strip.set_ylim(-1.0, 1.0)
    for side in (-half, half):
        strip.plot([side, side], [-0.8, 0.8], color="0.2", lw=3.0)
    strip.plot([-half, half], [0.0, 0.0], color="0.8", lw=0.8)
    if trail is not None and np.size(trail) > 1:
        strip.plot(
            np.ravel(trail) * 1e3, np.zeros(np.size(trail)), color="tab:blue", lw=3.0, alpha=0.6
        )
    strip.plot([nodes[0, 0]], [0.0], "s", color="0.3", ms=8)
    side_ax = fig.add_axes((0.0, 0.0, 1.0, 0.78))
    side_ax.set_axis_off()
    side_ax.set_aspect("equal")
    bottom, top = 1e3 * z0 - 0.35 * length, 1e3 * z0 + 1.25 * length
    span = (top - bottom) * width / (0.78 * height)
    centre = nodes[0, 0]
    side_ax.set_xlim(centre - 0.5 * span, centre + 0.5 * span)
    side_ax.set_ylim(bottom, top)
    side_ax.add_patch(
        Rectangle(
            (centre - span, bottom - length),
            2 * span,
            1e3 * plate_z - bottom + length,
            fc="0.75",
            ec="0.4",
        )
    )
    for wall in (-half, half):
        if abs(wall - centre) < span:
            side_ax.plot([wall, wall], [bottom, top], color="0.2", lw=3.0)
    side_ax.plot(nodes[:, 0], nodes[:, 1], color="tab:orange", lw=2.0, zorder=3)
    side_ax.scatter(nodes[1:, 0], nodes[1:, 1], s=10, color="0.2", zorder=4)
    block = 0.25 * length
    side_ax.add_patch(
        Rectangle(
            (nodes[0, 0] - block, nodes[0, 1]),
            2 * block,
            0.5 * block,
            fc="0.85",
            ec="0.3",
            zorder=4,
        )
    )
    if label:
        side_ax.text(0.01, 0.97, label, transform=side_ax.transAxes, va="top", fontsize=9)
    return _to_rgb(fig)


class HumanViewer:
    """A matplotlib window that shows RGB frames (``render_mode="human"``)."""

    def __init__(self, title: str, fps: float) -> None:
        self.title = title
        self.fps = fps
        self._image = None
        self._plt = None

    def show(self, frame: NDArray[np.uint8]) -> None:
        """Display ``frame`` (``(H, W, 3)`` uint8) and pause ``1 / fps`` seconds."""
        if self._plt is None:
            import matplotlib.pyplot as plt

            self._plt = plt
            fig = plt.figure(self.title)
            ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
            ax.set_axis_off()
            self._image = ax.imshow(frame)
        else:
            self._image.set_data(frame)
        self._plt.pause(1.0 / self.fps)

    def close(self) -> None:
        """Close the window, if one was opened."""
        if self._plt is not None:
            self._plt.close(self.title)
            self._plt = None


class HumanRendering:
    """Mixin for envs: return ``rgb_array`` frames, show ``human`` ones in a window.

    The window is a lazily opened :class:`HumanViewer` titled :attr:`viewer_title`;
    :meth:`close` closes it. The env provides ``render_mode`` and ``metadata["render_fps"]``.
    """

    _viewer: HumanViewer | None = None

    @property
    def viewer_title(self) -> str:
        """Title of the ``human`` window (the class name unless overridden)."""
        return type(self).__name__

    def _present(self, frame: NDArray[np.uint8]) -> NDArray[np.uint8] | None:
        if self.render_mode == "rgb_array":  # type: ignore[attr-defined]
            return frame
        if self._viewer is None:
            self._viewer = HumanViewer(self.viewer_title, self.metadata["render_fps"])  # type: ignore[attr-defined]
        self._viewer.show(frame)
        return None

    def close(self) -> None:
        """Close the window of ``human`` rendering, if one was opened."""
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
