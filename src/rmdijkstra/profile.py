"""Moved to :mod:`rmdijkstra.results.profile`; this module re-exports it."""

from .results.profile import *  # noqa: F403 - the public names
from .results.profile import (  # noqa: F401 - names used from here before the move
    INITIAL_PANELS,
    MAX_PANELS,
    PANEL_RTOL,
    __all__,
    _as_points_count,
    _path_of,
)
