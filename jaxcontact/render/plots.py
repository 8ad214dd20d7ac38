"""Figures (matplotlib, Agg backend); each function writes a PNG atomically and returns its path."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..io.storage import atomic_write

__all__ = ["plot_hip_contacts", "plot_contact_check", "plot_contact_timelines"]


def _figure(*args, **kw):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt, plt.subplots(*args, **kw)


def _save(plt, fig, path):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    atomic_write(Path(path), buf.getvalue())
    return Path(path)


def _bars(ax, contacts, y, height, color, label):
    c = np.asarray(contacts).astype(int)
    edges = np.diff(np.concatenate([[0], c, [0]]))
    starts, stops = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    ax.broken_barh([(s, e - s) for s, e in zip(starts, stops)], (y, height), facecolors=color, label=label)


def plot_hip_contacts(path, hip, contacts, fps=30.0, title=""):
    """The paper's Fig. 2: the z and x components of the hip velocity over time, with the left and
    right contact intervals as bars beneath."""
    hip = np.asarray(hip) * fps  # cm per frame → cm/s
    plt, (fig, ax) = _figure(figsize=(10, 3.6))
    F = hip.shape[0]
    ax.plot(np.arange(F), hip[:, 1], color="tab:blue", label="hip velocity z (forward)")
    ax.plot(np.arange(F), hip[:, 0], color="tab:orange", label="hip velocity x (left)")
    lo = min(hip[:, :2].min(), 0.0)
    span = max(hip[:, :2].max() - lo, 1.0)
    _bars(ax, contacts[:, 0], lo - 0.16 * span, 0.06 * span, "tab:green", "left foot contact")
    _bars(ax, contacts[:, 1], lo - 0.26 * span, 0.06 * span, "tab:red", "right foot contact")
    ax.set_xlabel(f"frame ({fps:g} fps)")
    ax.set_ylabel("cm/s")
    ax.set_xlim(0, F)
    ax.legend(loc="upper right", fontsize=8, ncol=2)
    ax.set_title(title)
    return _save(plt, fig, path)


def plot_contact_check(path, heights, speeds, contacts, names, fps=30.0, title=""):
    """Foot-joint heights (cm above rest) and speeds (cm/frame) with the contact intervals shaded, to
    check touch-down and lift-off frames by eye."""
    plt, (fig, axes) = _figure(2, 1, figsize=(11, 6), sharex=True)
    F = heights.shape[0]
    t = np.arange(F)
    for leg, ax in enumerate(axes):
        for k, style in ((0, "-"), (1, "--")):
            j = 2 * leg + k
            ax.plot(t, heights[:, j], style, color="tab:blue", label=f"{names[j]} height (cm)")
            ax.plot(t, speeds[:, j], style, color="tab:orange", label=f"{names[j]} speed (cm/frame)")
        c = np.asarray(contacts[:, leg]).astype(int)
        edges = np.diff(np.concatenate([[0], c, [0]]))
        for s, e in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]):
            ax.axvspan(s - 0.5, e - 0.5, color="tab:green", alpha=0.18, lw=0)
        ax.set_ylabel("left leg" if leg == 0 else "right leg")
        ax.legend(loc="upper right", fontsize=7, ncol=2)
        ax.set_xticks(np.arange(0, F, 10), minor=True)
        ax.grid(True, which="both", alpha=0.3)
    axes[-1].set_xlabel(f"frame ({fps:g} fps); shaded: contact")
    axes[0].set_title(title)
    return _save(plt, fig, path)


def plot_contact_timelines(path, rows, fps=30.0, title=""):
    """Contact timelines, one row per ``(name, contacts (F, 2))``: the left leg's stance intervals as an upper
    bar and the right leg's as a lower bar, time along x (rows of different lengths share the axis)."""
    if not rows:
        raise ValueError("plot_contact_timelines: no rows to draw")
    for name, c in rows:
        if np.ndim(c) != 2 or np.shape(c)[1] != 2:
            raise ValueError(f"plot_contact_timelines: row {name!r} must be (frames, 2), got {np.shape(c)}")
    F = max(len(c) for _, c in rows)
    plt, (fig, ax) = _figure(figsize=(10, 0.45 * len(rows) + 1.0))
    for k, (name, c) in enumerate(rows):
        y = len(rows) - 1 - k
        _bars(ax, np.asarray(c)[:, 0], y + 0.52, 0.36, "tab:green", "left foot" if k == 0 else None)
        _bars(ax, np.asarray(c)[:, 1], y + 0.12, 0.36, "tab:purple", "right foot" if k == 0 else None)
    ax.set_yticks(np.arange(len(rows)) + 0.5)
    ax.set_yticklabels([name for name, _ in rows][::-1], fontsize=8)
    ax.set_ylim(0, len(rows))
    ax.set_xlim(0, F)
    ax.set_xlabel(f"frame ({fps:g} fps)")
    ax.legend(loc="upper right", fontsize=7, ncol=2, bbox_to_anchor=(1.0, 1.0 + 0.9 / (len(rows) + 1)))
    ax.grid(True, axis="x", alpha=0.3)
    if title:
        ax.set_title(title, fontsize=9, loc="left")
    return _save(plt, fig, path)
