"""Moved: the memory estimates are :mod:`rmdijkstra.roadmap.budget` (this old path re-exports them)."""

from .roadmap.budget import *  # noqa: F403 - the old path keeps every name
from .roadmap.budget import __all__  # noqa: F401
