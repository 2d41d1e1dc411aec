"""Refinement to the smooth geodesic: the corridors of a lattice search, then spectral shortening.

- :mod:`.corridors`: ``method="geodesic"``'s global stage on the planner's lattice, and the choice among corridors.
- :mod:`.refine`: Chebyshev curves, Newton's method on the energy, the independent length measurement.
"""

from .corridors import GeodesicSearch, find_geodesic
from .refine import ChebyshevCurve, PolylineCurve, Refined, refine

__all__ = ["find_geodesic", "GeodesicSearch", "refine", "Refined", "ChebyshevCurve", "PolylineCurve"]
