"""The geodesic's own defaults, defined where the algorithm lives (the method registry imports them from here).

No geodesic module imports the registry (:mod:`rmdijkstra.methods`) or the planner: an algorithm owns its
defaults, and the layers above read them.
"""

from __future__ import annotations

__all__ = ["DEFAULT_RTOL", "DEFAULT_GEODESIC_RESOLUTION"]

#: Relative accuracy of ``method="geodesic"``'s length when none is asked for.
DEFAULT_RTOL = 1e-10

#: Lattice points per side of the geodesic's first global stage (raised where the terrain needs it).
DEFAULT_GEODESIC_RESOLUTION = 25
