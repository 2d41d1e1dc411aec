"""Moved to :mod:`rmdijkstra.results.export`; this module re-exports it."""

from .results.export import *  # noqa: F403 - the public names
from .results.export import ELEVATION_DECIMALS, LONLAT_DECIMALS, __all__, json_ready  # noqa: F401 - not in __all__
