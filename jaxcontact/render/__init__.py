"""Figures of motion and contacts (matplotlib, no display needed); imported only when a figure is drawn."""

from .plots import plot_contact_check, plot_hip_contacts

__all__ = ["plot_contact_check", "plot_hip_contacts"]
