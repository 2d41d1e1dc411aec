"""What a planning method's strategy does for the planner: the one interface the facade dispatches to.

The planner (:mod:`rmdijkstra.planner`) holds the state a method needs (its
surface, bounds, obstacles, slope limit, options, roadmap and memory
booking) and maps a registry entry's ``strategy`` to one of these classes;
the strategy holds none, so a planner pickles as it did. Each hook receives
the planner it works for.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..costs import SegmentCost
from .registry import PlannerOptions

if TYPE_CHECKING:  # the planner is the caller: named for the type hints only
    from ..planner import Planner
    from ..results import DistanceField, PlanResult

__all__ = ["MethodStrategy"]


class MethodStrategy:
    """The hooks of a planning method (see :class:`~rmdijkstra.methods.graph.GraphMethod` and
    :class:`~rmdijkstra.methods.geodesic.GeodesicMethod`).

    Attributes
    ----------
    follows_raster_cells : bool
        Whether its lattice is laid, by default, on a raster's own cells.
    distance_fields : bool
        Whether it gives distance fields (:meth:`distances`); where not, that refuses with the reason.
    """

    follows_raster_cells = True
    distance_fields = True

    def prepare(self, planner: Planner, options: PlannerOptions, resolution: int | None) -> PlannerOptions:
        """What the method learns of the terrain before any node is laid (``resolution``: the user's, or None);
        the options, with what it settled filled in."""
        planner._feature_resolution = planner._geodesic_grid = None
        return options

    def cost(self, planner: Planner) -> SegmentCost:
        """The cost its roadmap's edges are weighed with: the registry entry's ``weigh_with``."""
        return planner.options.info.weigh_with(
            planner.surface, planner.options.quadrature, planner._tested_obstacles, planner.slope_limit
        )

    def query(self, planner: Planner, start: np.ndarray, goal: np.ndarray, began: float, bars) -> PlanResult:
        """The route from the plane point ``start`` (2,) to ``goal`` (2,), checked already."""
        raise NotImplementedError

    def distances(self, planner: Planner, source, targets, began: float) -> DistanceField:
        """The one-to-all field from ``source`` (one point or several), with ``targets``' values, as
        :meth:`Planner.distances <rmdijkstra.Planner.distances>` is given them (the strategy checks them)."""
        raise NotImplementedError

    def nodes_text(self, result: PlanResult) -> str:
        """What the run's nodes were, for the summary's first line (after ``method on problem:``)."""
        raise NotImplementedError

    def describe(self, result: PlanResult, unit: str | None) -> list[str]:
        """The summary's method-specific lines (its graph, and how the path was refined), lengths in ``unit``."""
        raise NotImplementedError
