"""Figures of motion and contacts (matplotlib, no display needed); imported only when a figure is drawn."""

from .animation import (CONTACT_COLOR, SWING_COLOR, Figure, aligned, draw_frame, figure_of_clip, render_animation, render_strip,
                        strip_figure, strip_frames, strip_offsets, update_frame)
from .plots import plot_contact_check, plot_contact_timelines, plot_hip_contacts

__all__ = ["CONTACT_COLOR", "SWING_COLOR", "Figure", "aligned", "draw_frame", "figure_of_clip", "plot_contact_check",
           "plot_contact_timelines", "plot_hip_contacts", "render_animation", "render_strip", "strip_figure", "strip_frames",
           "strip_offsets", "update_frame"]
