"""Moved to :mod:`rmdijkstra.results._figure_args`; this module re-exports it."""

from .results._figure_args import *  # noqa: F403
from .results._figure_args import __all__  # noqa: F401
