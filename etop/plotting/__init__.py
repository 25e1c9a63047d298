"""Plots, one function a module; each takes data and an optional matplotlib Axes."""

from etop.plotting.convergence import plot_convergence
from etop.plotting.figures import write_plots
from etop.plotting.gaps import plot_gaps
from etop.plotting.plan import plot_plan
from etop.plotting.rewards import plot_rewards
from etop.plotting.routes import plot_routes
from etop.plotting.times import plot_times

__all__ = ["plot_convergence", "plot_gaps", "plot_plan", "plot_rewards", "plot_routes",
           "plot_times", "write_plots"]
