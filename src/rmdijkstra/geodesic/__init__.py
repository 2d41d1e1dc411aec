"""Refinement to the smooth geodesic: the corridors of a lattice search, then spectral elements.

- :mod:`.defaults`: the geodesic's own defaults (rtol, the first lattice's resolution), which the registry reads.
- :mod:`.scale`: the terrain's scale of variation, which sets the first lattice.
- :mod:`.corridors`: ``method="geodesic"``'s global stage on the planner's lattice, and the choice among corridors.
- :mod:`.curves`: spectral-element curves and polylines, the curves a result returns.
- :mod:`.energy`: projected Newton's method on a curve's energy, banded.
- :mod:`.refine`: splitting elements where needed, and the error estimate.
- :mod:`.boundary`, :mod:`.polygons`: what the path must keep out of (a raster's no-data, polygon obstacles):
  the corners it may bend round and the edges it may run along.
- :mod:`.impassable`: the geodesic round them, an active set of those contacts.
- :mod:`.switchbacks`: the geodesic under a slope limit (its cost, :class:`~rmdijkstra.costs.SwitchbackCost`,
  is with the other costs).
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_package

if TYPE_CHECKING:  # imported when first used (rmdijkstra._lazy); these imports are for readers and type checkers
    from .corridors import GeodesicSearch, find_geodesic
    from .curves import PolylineCurve, SpectralCurve
    from .refine import Refined, refine

__all__ = ["find_geodesic", "GeodesicSearch", "refine", "Refined", "SpectralCurve", "PolylineCurve"]

lazy_package(
    __name__,
    {
        ".corridors": ("GeodesicSearch", "find_geodesic"),
        ".curves": ("PolylineCurve", "SpectralCurve"),
        ".refine": ("Refined", "refine"),
    },
)
