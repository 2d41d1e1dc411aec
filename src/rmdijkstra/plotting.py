"""Moved to :mod:`rmdijkstra.results.plotting`; this module re-exports it."""

from .results.plotting import *  # noqa: F403 - the public names
from .results.plotting import (  # noqa: F401 - public, not in __all__
    OBSTACLE_COLOUR,
    STEEP_HATCH,
    __all__,
    draw_limits,
    plot_raster_map,
    plot_raster_result,
)
