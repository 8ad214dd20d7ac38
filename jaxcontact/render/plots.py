"""Figures (matplotlib, Agg backend); each function writes a PNG atomically and returns its path."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..io.storage import atomic_write

__all__ = ["plot_hip_contacts", "plot_contact_check"]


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
