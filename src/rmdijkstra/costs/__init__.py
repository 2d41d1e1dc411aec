"""Every cost a search may minimise, and the interface they share (:class:`SegmentCost`).

- :mod:`.base`: the interface, and the limits every cost applies (impassable terrain, obstacles, slopes).
- :mod:`.length`: the surface length of a segment (the paper's RM weights) and its 3-D chord (the baseline).
- :mod:`.switchback`: the switchback (Finsler) cost under a slope limit, direction-dependent.

Costs to come (time, energy: Tobler's hiking function) are a module here, a subclass of
:class:`SegmentCost` each (its docstring says how).
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_package

if TYPE_CHECKING:  # imported when first used (rmdijkstra._lazy); these imports are for readers and type checkers
    from .base import ROUNDING_SLACK, WEIGH_CHUNK, SegmentCost, impassable, plane_distance
    from .base import _blocked as _blocked  # the old private path, rmdijkstra.costs._blocked
    from .length import COST_AGREEMENT, ChordCost, SurfaceLengthCost
    from .switchback import F_QUADRATURE, SwitchbackCost, finsler_lengths

__all__ = [
    "SegmentCost",
    "SurfaceLengthCost",
    "ChordCost",
    "SwitchbackCost",
    "ROUNDING_SLACK",
    "COST_AGREEMENT",
    "WEIGH_CHUNK",
    "plane_distance",
    "impassable",
    "finsler_lengths",
    "F_QUADRATURE",
]

lazy_package(
    __name__,
    {
        ".base": ("ROUNDING_SLACK", "WEIGH_CHUNK", "SegmentCost", "impassable", "plane_distance", "_blocked"),
        ".length": ("COST_AGREEMENT", "ChordCost", "SurfaceLengthCost"),
        ".switchback": ("F_QUADRATURE", "SwitchbackCost", "finsler_lengths"),
    },
)
