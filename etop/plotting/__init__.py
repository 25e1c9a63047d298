"""Plots, one function a module; each takes data and an optional matplotlib Axes and returns
the Axes it drew on. Without an Axes a plot draws on a new Figure made without pyplot (display
``ax.figure`` in a notebook, save it with ``ax.figure.savefig``): plotting never selects or
switches the matplotlib backend. :func:`write_plots` writes a report's figures as PNG files."""

from etop.plotting.convergence import plot_convergence
from etop.plotting.figures import write_plots
from etop.plotting.gaps import plot_gaps
from etop.plotting.plan import plot_plan
from etop.plotting.rewards import plot_rewards
from etop.plotting.routes import plot_routes
from etop.plotting.times import plot_times

__all__ = ["plot_convergence", "plot_gaps", "plot_plan", "plot_rewards", "plot_routes",
           "plot_times", "write_plots"]
