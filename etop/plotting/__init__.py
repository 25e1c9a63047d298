"""Plots, one function a module; each takes data and an optional matplotlib Axes."""

from etop.plotting.plan import plot_plan

__all__ = ["plot_plan"]
