"""Moved to :mod:`rmdijkstra.paper.scenarios`; this module re-exports it."""

from .paper.scenarios import *  # noqa: F403 - the public names
from .paper.scenarios import __all__  # noqa: F401
