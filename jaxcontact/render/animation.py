"""Stick figures of motion (matplotlib 3D, Agg backend): animations (GIF with Pillow, MP4 with ffmpeg) and
film strips (PNG), the feet coloured by contact state, the ground plane and the root path drawn, the camera
following the motion.

Poses are ``(F, J, 3)`` global joint positions in cm, Y up, the floor at y = 0; contacts ``(F, 2)`` 0/1 per
leg (left first) at the same frames. Several motions share the axes, each moved sideways so they stand side
by side. :func:`draw_frame` returns the artists it made, so what was drawn can be read back.
"""

from __future__ import annotations

import dataclasses
import io
import shutil
from pathlib import Path

import numpy as np

from ..io.storage import atomic_write

__all__ = ["CONTACT_COLOR", "SWING_COLOR", "Figure", "figure_of_clip", "draw_frame", "render_animation", "render_strip",
           "strip_figure", "strip_frames", "strip_offsets", "update_frame", "aligned"]

CONTACT_COLOR = "#d62728"  # a foot on the ground
SWING_COLOR = "#1f77b4"  # a foot in the air
BONE_COLORS = ("#333333", "#7f7f7f", "#2ca02c", "#9467bd")
SPACING = 120.0  # cm between motions drawn side by side
STRIP_GAP = 0.3  # film strip of a motion in place: its skeletons this many figure heights apart
SPREADS = ("auto", "path", "even")


@dataclasses.dataclass(frozen=True)
class Figure:
    """One motion to draw: ``positions (F, J, 3)`` (cm, floor at 0), ``parents (J,)``, ``contacts (F, 2)``,
    ``feet``: (left ankle, left toe, right ankle, right toe) joint indices, and a ``name``."""

    positions: np.ndarray
    parents: tuple
    contacts: np.ndarray
    feet: tuple
    name: str = ""

    def __post_init__(self):
        F, J = self.positions.shape[:2]
        if self.positions.shape != (F, J, 3):
            raise ValueError(f"{self.name}: positions must be (frames, joints, 3), got {self.positions.shape}")
        if len(self.parents) != J:
            raise ValueError(f"{self.name}: {len(self.parents)} parents for {J} joints")
        if np.shape(self.contacts) != (F, 2):
            raise ValueError(f"{self.name}: contacts must be ({F}, 2) for {F} frames, got {np.shape(self.contacts)}")


def figure_of_clip(clip, contacts=None, name: str = "") -> Figure:
    """A :class:`jaxcontact.Clip` as a :class:`Figure` (its own contact labels unless ``contacts`` is given)."""
    pos = np.asarray(clip.positions, np.float64) - np.array([0.0, float(clip.encoded.floor), 0.0])
    c = clip.contacts if contacts is None else np.asarray(contacts)
    return Figure(pos, tuple(clip.motion.skeleton.parents), np.asarray(c).astype(np.int8), tuple(clip.joint_index().feet), name)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _xyz(p):
    """World (x, y up, z) → the plot's (x, −z, y), a rotation (no mirror): the ground is the plot's x-y plane."""
    return p[..., 0], -p[..., 2], p[..., 1]


def draw_frame(ax, figs, frame: int, offsets, trail: bool = True):
    """Draw frame ``frame`` of each figure on a 3D axes: bones, the root path so far (on the floor) and foot
    markers, ``CONTACT_COLOR`` where that leg's contact is 1 and ``SWING_COLOR`` where 0. Returns
    ``{"bones": [...], "feet": [(left marker, right marker), ...], "paths": [...]}`` per figure."""
    out = {"bones": [], "feet": [], "paths": []}
    for k, (fig, off) in enumerate(zip(figs, offsets)):
        t = min(frame, len(fig.positions) - 1)
        p = fig.positions[t] + off
        lines = []
        for j, par in enumerate(fig.parents):
            if par >= 0:
                x, y, z = _xyz(np.stack([p[par], p[j]]))
                lines.append(ax.plot(x, y, z, color=BONE_COLORS[k % len(BONE_COLORS)], lw=2)[0])
        out["bones"].append(lines)
        markers = []
        for leg in range(2):
            q = p[list(fig.feet[2 * leg : 2 * leg + 2])]
            color = CONTACT_COLOR if fig.contacts[t, leg] else SWING_COLOR
            x, y, z = _xyz(q)
            markers.append(ax.scatter(x, y, z, color=color, s=28, depthshade=False, gid=f"{fig.name}:{'left' if leg == 0 else 'right'}"))
        out["feet"].append(tuple(markers))
        if trail:
            r = fig.positions[: t + 1, 0] + off
            x, y, _ = _xyz(r)
            out["paths"].append(ax.plot(x, y, np.zeros_like(x), color="#bbbbbb", lw=1)[0])
    return out


def _frame_axes(ax, centre, radius, top):
    """Equal units on the three axes: a floor square of side 2·radius, heights up to ``top`` cm."""
    cx, cz = centre
    ax.set_xlim(cx - radius, cx + radius)
    ax.set_ylim(cz - radius, cz + radius)
    ax.set_zlim(0, top)
    gx = np.linspace(cx - radius, cx + radius, 9)
    gz = np.linspace(cz - radius, cz + radius, 9)
    for g in gx:
        ax.plot([g, g], [gz[0], gz[-1]], [0, 0], color="#e0e0e0", lw=0.6)
    for g in gz:
        ax.plot([gx[0], gx[-1]], [g, g], [0, 0], color="#e0e0e0", lw=0.6)
    ax.set_box_aspect((1, 1, top / (2 * radius)), zoom=1.5)
    ax.view_init(elev=15, azim=-60)
    ax.set_axis_off()


def _offsets(figs):
    return [np.array([SPACING * (k - (len(figs) - 1) / 2), 0.0, 0.0]) for k in range(len(figs))]


def _radius(figs, offsets):
    """Half the side of the floor square the camera shows: the figures side by side with a margin."""
    side = max(abs(o[0]) for o in offsets)
    return max(side + 70.0, 110.0)


def _top(figs):
    return 1.25 * max(float(f.positions[..., 1].max()) for f in figs)


def render_animation(path, figs, fps: float = 30.0, every: int = 1, size: float = 4.0, dpi: int = 80) -> Path:
    """Write the figures as an animation: ``.gif`` (Pillow) or ``.mp4`` (ffmpeg on the PATH, else a clear
    error). Every ``every``-th frame at ``fps / every`` frames per second; the camera follows the figures'
    mean root position. Written under a temporary name and renamed."""
    path = Path(path)
    kind = path.suffix.lower()
    if kind not in (".gif", ".mp4"):
        raise ValueError(f"{path}: an animation is .gif or .mp4, not {kind or 'no suffix'!r}")
    if kind == ".mp4" and shutil.which("ffmpeg") is None:
        raise ValueError(f"{path}: MP4 needs ffmpeg on the PATH (none found); write a .gif instead")
    if every < 1 or fps <= 0:
        raise ValueError(f"every must be >= 1 and fps > 0, got every={every}, fps={fps}")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"{path}: the folder {path.parent} does not exist")
    figs = list(figs)
    plt = _pyplot()
    offsets = _offsets(figs)
    radius = _radius(figs, offsets)
    F = max(len(f.positions) for f in figs)
    fig = plt.figure(figsize=(size * max(1, len(figs) * 0.7), size), dpi=dpi)
    ax = fig.add_subplot(projection="3d")
    fig.subplots_adjust(0, 0, 1, 1)
    title = "   |   ".join(f.name for f in figs if f.name)
    root0 = np.mean([f.positions[0, 0] + o for f, o in zip(figs, offsets)], axis=0)
    _frame_axes(ax, (float(root0[0]), -float(root0[2])), radius, _top(figs))
    if title:  # in the figure, not the axes: a 3D axes' title falls outside a frame filled edge to edge
        fig.text(0.5, 0.97, title, ha="center", va="top", fontsize=9)
    grid = ax.lines[:]  # the floor grid, moved with the camera
    grid_xy = [(ln.get_data_3d()[0] - root0[0], ln.get_data_3d()[1] + root0[2]) for ln in grid]
    arts = draw_frame(ax, figs, 0, offsets)
    images = []
    for t in range(0, F, every):
        roots = np.stack([f.positions[min(t, len(f.positions) - 1), 0] + o for f, o in zip(figs, offsets)])
        cx, cz = float(roots[:, 0].mean()), -float(roots[:, 2].mean())
        ax.set_xlim(cx - radius, cx + radius)
        ax.set_ylim(cz - radius, cz + radius)
        for ln, (gx, gy) in zip(grid, grid_xy):
            ln.set_data_3d(gx + cx, gy + cz, np.zeros_like(gx))
        update_frame(arts, figs, t, offsets)
        fig.canvas.draw()
        images.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
    plt.close(fig)
    data = _encode_gif(images, fps / every) if kind == ".gif" else _encode_mp4(images, fps / every, path)
    atomic_write(path, data)
    return path


def update_frame(arts, figs, frame, offsets):
    """Move the artists of :func:`draw_frame` to another frame (bones, foot markers and their colours, path)."""
    for k, (fig, off) in enumerate(zip(figs, offsets)):
        t = min(frame, len(fig.positions) - 1)
        p = fig.positions[t] + off
        bones = iter(arts["bones"][k])
        for j, par in enumerate(fig.parents):
            if par >= 0:
                x, y, z = _xyz(np.stack([p[par], p[j]]))
                next(bones).set_data_3d(x, y, z)
        for leg, marker in enumerate(arts["feet"][k]):
            x, y, z = _xyz(p[list(fig.feet[2 * leg : 2 * leg + 2])])
            marker._offsets3d = (x, y, z)
            marker.set_color(CONTACT_COLOR if fig.contacts[t, leg] else SWING_COLOR)
        if arts["paths"]:
            x, y, _ = _xyz(fig.positions[: t + 1, 0] + off)
            arts["paths"][k].set_data_3d(x, y, np.zeros_like(x))


def _encode_gif(images, fps) -> bytes:
    from PIL import Image

    frames = [Image.fromarray(im).quantize(colors=64, method=Image.Quantize.MEDIANCUT) for im in images]
    buf = io.BytesIO()
    frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:], duration=int(round(1000 / fps)), loop=0)
    return buf.getvalue()


def _encode_mp4(images, fps, path) -> bytes:
    import subprocess
    import tempfile

    h, w = images[0].shape[:2]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.mp4"
        cmd = ["ffmpeg", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", f"{fps:g}",
               "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", str(out)]
        run = subprocess.run(cmd, input=b"".join(im.tobytes() for im in images), capture_output=True)
        if run.returncode != 0:
            raise RuntimeError(f"{path}: ffmpeg failed: {run.stderr.decode(errors='replace').strip()}")
        return out.read_bytes()


def strip_frames(fig: Figure, every: int | None = None) -> list[int]:
    """The frames a film strip shows: every ``every``-th, or (``None``) the first, the last and each frame
    where a leg's contact changes."""
    F = len(fig.positions)
    if every is not None:
        if every < 1:
            raise ValueError(f"every must be >= 1, got {every}")
        return list(range(0, F, every))
    changes = np.nonzero(np.any(np.diff(fig.contacts.astype(int), axis=0) != 0, axis=1))[0] + 1
    return sorted({0, F - 1, *changes.tolist()})


def strip_offsets(fig: Figure, frames, spread: str = "auto") -> np.ndarray:
    """``(F,)`` shifts along x that a film strip adds to ``fig`` (a figure turned along +x) at every frame.

    ``"path"``: none, the skeletons stand where the root is. ``"even"``: the ``i``-th shown frame's root is
    put ``i`` gaps of ``STRIP_GAP`` figure heights after the first frame's, the frames between them shifted
    by the linear blend of their neighbours' shifts (so the drawn root path joins them). ``"auto"``:
    ``"even"`` for a motion in place, whose root ends less than one figure height from where it started
    along x (a kick, a bow: on its path every skeleton would be drawn over the others), else ``"path"``."""
    _check_spread(spread)
    frames = np.asarray(frames)
    F = len(fig.positions)
    if spread == "path" or (spread == "auto" and not _in_place(fig)) or len(frames) < 2:
        return np.zeros(F)
    x = fig.positions[:, 0, 0]
    shown = x[frames[0]] + STRIP_GAP * _height(fig) * np.arange(len(frames)) - x[frames]
    return np.interp(np.arange(F), frames, shown)


def _check_spread(spread):
    if spread not in SPREADS:
        raise ValueError(f"spread must be one of {SPREADS}, got {spread!r}")


def _height(fig: Figure) -> float:
    return float(np.ptp(fig.positions[..., 1])) or 1.0


def _in_place(fig: Figure) -> bool:
    """A figure turned along +x whose root ends less than its height from where it started along x."""
    x = fig.positions[:, 0, 0]
    return abs(float(x[-1] - x[0])) < _height(fig)


def _oblique(p):
    """A figure turned along +x → screen (x, y) of a side view with a little depth: lateral offsets lean
    up and to the right (the ground reads as a band, the far leg sits slightly higher)."""
    return p[..., 0] - 0.35 * p[..., 2], p[..., 1] - 0.2 * p[..., 2]


def render_strip(path, figs, every: int | None = None, size: float = 2.4, dpi: int = 100, spread: str = "auto") -> Path:
    """A film strip (``.png``) like the paper's figures: each figure's skeletons at :func:`strip_frames`
    spread along its own path (turned to run left to right, seen from the side with a little depth), fading
    from light (early) to dark, feet coloured by contact (``CONTACT_COLOR`` on the ground, ``SWING_COLOR`` in
    the air); one row per figure. A motion in place is spread out evenly instead (``spread``, see
    :func:`strip_offsets`; its row's title says so). Written atomically."""
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"{path}: a film strip is a .png")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"{path}: the folder {path.parent} does not exist")
    plt = _pyplot()
    fig = strip_figure(figs, every, size, spread)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    atomic_write(path, buf.getvalue())
    return path


def strip_figure(figs, every: int | None = None, size: float = 2.4, spread: str = "auto"):
    """The matplotlib figure :func:`render_strip` saves (the caller closes it). Each foot marker's ``gid`` is
    ``"<name>:<frame>:<left|right>"``, so what was drawn can be read back."""
    _check_spread(spread)
    figs = [_along_x(f) for f in figs]
    shown = [strip_frames(f, every) for f in figs]  # the frames depend on the contacts only
    spread_out = []
    for i, (f, frames) in enumerate(zip(figs, shown)):
        spread_out.append(len(frames) >= 2 and (spread == "even" or (spread == "auto" and _in_place(f))))
        if spread_out[-1]:  # turned to face along +x (seen from its side, as a walk is), then spread evenly
            f = _along_x(f, _facing(f))
        shift = strip_offsets(f, frames, "even" if spread_out[-1] else "path")
        figs[i] = dataclasses.replace(f, positions=f.positions + shift[:, None, None] * np.array([1.0, 0.0, 0.0]))
    plt = _pyplot()
    xs = [_oblique(f.positions)[0] for f in figs]
    lo, hi = min(float(x.min()) for x in xs) - 20.0, max(float(x.max()) for x in xs) + 20.0
    top = max(float(f.positions[..., 1].max()) for f in figs) + 15.0
    fig, axes = plt.subplots(len(figs), 1, figsize=(size * (hi - lo) / (top + 40.0), size * len(figs)), squeeze=False)
    for ax, f, frames, out in zip(axes[:, 0], figs, shown, spread_out):
        for g in np.linspace(-60, 60, 5):  # the floor: lines along the path at lateral offsets
            ax.plot(*_oblique(np.array([[lo, 0, g], [hi, 0, g]])), color="#e6e6e6", lw=0.8, zorder=0)
        ax.plot(*_oblique(f.positions[:, 0] * np.array([1, 0, 1])), color="#bbbbbb", lw=1, zorder=1)
        for i, t in enumerate(frames):
            p = f.positions[t]
            alpha = 0.3 + 0.7 * (i + 1) / len(frames)
            for j, par in enumerate(f.parents):
                if par >= 0:
                    ax.plot(*_oblique(np.stack([p[par], p[j]])), color=BONE_COLORS[0], lw=1.6, alpha=alpha, zorder=2)
            for leg in range(2):
                x, y = _oblique(p[list(f.feet[2 * leg : 2 * leg + 2])])
                ax.scatter(x, y, s=14, color=CONTACT_COLOR if f.contacts[t, leg] else SWING_COLOR, zorder=3,
                           gid=f"{f.name}:{t}:{'left' if leg == 0 else 'right'}")
        ax.set_xlim(lo, hi)
        ax.set_ylim(-40, top)
        ax.set_aspect("equal")
        ax.set_axis_off()
        title = " ".join(filter(None, [f.name, "(spread out evenly, not along its path)" if out else ""]))
        if title:
            ax.set_title(title, fontsize=9)
    return fig


def aligned(f: Figure) -> Figure:
    """The figure moved to start at the origin and turned about the vertical so that its root travels along
    +z (from the first to the last frame): motions recorded in different places and headings then walk side by
    side in :func:`render_animation`."""
    g = _along_x(f)  # root along +x from the origin; a quarter turn more takes +x to +z
    p = g.positions
    return dataclasses.replace(f, positions=np.stack([-p[..., 2], p[..., 1], p[..., 0]], axis=-1))


def _facing(f: Figure) -> np.ndarray:
    """The figure's mean facing direction on the ground: the horizontal perpendicular to its feet's left-right
    axis (left ankle minus right ankle, averaged over frames), on the side a Y-up right-handed skeleton
    faces."""
    lateral = np.mean(f.positions[:, f.feet[0]] - f.positions[:, f.feet[2]], axis=0)
    return np.array([-lateral[2], 0.0, lateral[0]])


def _along_x(f: Figure, direction=None) -> Figure:
    """The figure turned about the vertical through its first root position so that its root travels
    along +x (from the first to the last frame), or so that ``direction`` (a horizontal vector) points
    along +x."""
    root = f.positions[:, 0]
    d = root[-1] - root[0] if direction is None else np.asarray(direction, np.float64)
    a = float(np.arctan2(d[2], d[0])) if np.hypot(d[0], d[2]) > 1e-6 else 0.0
    c, s = np.cos(-a), np.sin(-a)
    rel = f.positions - root[0] * np.array([1.0, 0.0, 1.0])
    x = c * rel[..., 0] - s * rel[..., 2]
    z = s * rel[..., 0] + c * rel[..., 2]
    return dataclasses.replace(f, positions=np.stack([x, rel[..., 1], z], axis=-1))
