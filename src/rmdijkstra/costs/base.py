"""The cost interface, :class:`SegmentCost`, and the limits every cost shares (impassable terrain, obstacles, slopes).

A cost weighs a batch of segments ``a[e] -> b[e]`` in one vectorised call
and gives a lower bound of every weight, which keeps A* and the pruning of
the complete graph exact. The costs themselves are in :mod:`.length` and
:mod:`.switchback`; a new one (time, energy) is a subclass beside them
(see :class:`SegmentCost`, "Adding a cost").
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..surfaces.protocol import Surface

if TYPE_CHECKING:
    from ..limits.obstacles import Obstacles
    from ..limits.slope import SlopeLimit

__all__ = ["SegmentCost", "ROUNDING_SLACK", "WEIGH_CHUNK", "plane_distance", "impassable"]

#: Relative slack by which lower bounds are shrunk. Plane distances and Gauss
#: sums are exact only to a few ulps; weighing an edge more, or trusting a
#: heuristic a little less, is always safe.
ROUNDING_SLACK = 1e-12

#: Pairs weighed per call of the quadrature, and per chunk of a roadmap's weighing: their end points
#: and per-segment temporaries take about 110 bytes a pair, 30 MiB a chunk (2^20 pairs took 120 MiB
#: and were no faster).
WEIGH_CHUNK = 1 << 18


def impassable(surface: Surface, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """(E,) bool: the segments that enter terrain the surface says is impassable (a raster's no-data), or None.

    Only surfaces with a ``blocked_segments(a, b)`` method have such terrain
    (:class:`~rmdijkstra.surfaces.raster.RasterSurface`); a blocked segment weighs ``inf``, and no graph keeps it.
    """
    check = getattr(surface, "blocked_segments", None)
    return None if check is None else np.asarray(check(a, b), dtype=bool)


def _blocked(cost, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """(E,) bool: the segments that enter impassable terrain or an obstacle, either way along them (or None)."""
    blocked = impassable(cost.surface, a, b)
    if cost.obstacles is not None:
        blocked = cost.obstacles.blocks(a, b) if blocked is None else blocked | cost.obstacles.blocks(a, b)
    return blocked


def _passable_only(cost, a: np.ndarray, b: np.ndarray, finite: bool) -> tuple[np.ndarray, np.ndarray]:
    """``cost._weigh_both(a, b, finite)`` where a segment is open, ``inf`` where it is not: both ways along it.

    A segment is closed both ways where it enters impassable terrain or an
    obstacle (:class:`~rmdijkstra.limits.Obstacles`), and one way where it is
    too steep that way (:class:`~rmdijkstra.limits.SlopeLimit`).

    Returns
    -------
    forward, backward : (E,) float
        The weights from ``a`` to ``b``, and from ``b`` to ``a`` (the same array where neither the cost nor
        a limit tells them apart).
    """
    blocked = _blocked(cost, a, b)
    if cost.slope_limit is None and (blocked is None or not blocked.any()):
        return cost._weigh_both(a, b, finite)
    closed = np.zeros(len(a), bool) if blocked is None else blocked
    ahead = back = ~closed
    if cost.slope_limit is not None and ahead.any():
        open_ = np.flatnonzero(ahead)
        forward, backward = cost.slope_limit.allowed(cost.surface, a[open_], b[open_])
        ahead, back = np.zeros(len(a), bool), np.zeros(len(a), bool)
        ahead[open_], back[open_] = forward, backward
    weights = np.full(len(a), np.inf)
    reverse = np.full(len(a), np.inf) if cost.asymmetric else weights
    either = ahead | back
    if either.any():
        there, returning = cost._weigh_both(a[either], b[either], finite)
        weights[either] = there
        if reverse is not weights:
            reverse[either] = returning
    if not cost.directed:
        return weights, weights
    return np.where(ahead, weights, np.inf), np.where(back, reverse, np.inf)


def plane_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean plane distances ``|b[e] - a[e]|``: (E,) for (E, 2) float arrays (or broadcastable)."""
    d = b - a  # on the search's hot path: the callers pass float arrays
    return np.hypot(d[..., 0], d[..., 1])


class SegmentCost:
    """The interface every cost implements: what the roadmap builders, the searches and the planner call.

    A cost weighs straight plane segments ``a[e] -> b[e]`` in batches. The roadmap builders store each
    edge's weight both ways (:func:`~rmdijkstra.roadmap.roadmap.weigh_pairs`, ``reverse`` where
    :attr:`directed`), and every search in :mod:`rmdijkstra.search` runs on the graph as directed, so a
    cost may weigh a segment differently each way: ``weigh(a, b) != weigh(b, a)``.

    What the callers use:

    - :meth:`weigh_both` (the roadmap's edges, a query's connections and direct edges, the complete
      graph's lazy search), :meth:`weigh` and :meth:`weigh_or_inf` (one direction);
    - :attr:`directed`: whether the two directions may differ (then both are stored);
    - :meth:`lower_bound`: A*'s heuristic and the complete graph's pruning, which are exact only while
      it is at most every weight;
    - :meth:`check_path`: the planner's check of a path's graph cost against its measured length;
    - :attr:`name`, :attr:`surface`, :attr:`obstacles` and :attr:`slope_limit`, read by the planner.

    Adding a cost
    -------------
    Subclass this (a frozen dataclass, as :class:`~rmdijkstra.costs.length.SurfaceLengthCost` is) with
    ``surface``, ``obstacles`` and ``slope_limit`` fields, and implement :meth:`_weigh` (the weight of
    passable segments from ``a`` to ``b``). A direction-dependent cost (time or energy by Tobler's hiking
    function, which climbs slower than it descends) sets :attr:`asymmetric` and implements
    :meth:`_weigh_both` too; impassable terrain, obstacles and slope limits are then applied to it here,
    each way, as to every cost. Override :meth:`lower_bound` where a weight can fall below the segment's
    plane length (a time at a speed above 1), and :meth:`check_path` where the cost estimates a length.
    ``tests/test_directed_costs.py`` has such a cost, searched on lattices and k-nearest roadmaps.

    Attributes
    ----------
    name : str
        A short label for summaries (``"surface length"``, ``"3-D chord"``).
    surface : Surface
        The surface the segments lie on.
    obstacles : Obstacles or None
        Segments entering one weigh ``inf`` (:mod:`rmdijkstra.limits`).
    slope_limit : SlopeLimit or None
        Segments steeper than it anywhere weigh ``inf`` that way (:mod:`rmdijkstra.limits.slope`).
    asymmetric : bool
        Whether the cost itself depends on the direction of travel, limits aside (:meth:`_weigh_both`).
    """

    name = "cost"
    surface: Surface
    obstacles: Obstacles | None = None
    slope_limit: SlopeLimit | None = None
    asymmetric = False

    @property
    def directed(self) -> bool:
        """True where a segment may weigh differently each way: an :attr:`asymmetric` cost, or climbs and
        descents limited differently."""
        return self.asymmetric or (self.slope_limit is not None and not self.slope_limit.symmetric)

    def weigh(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Weights of the segments ``a[e] -> b[e]``, ``inf`` where one enters impassable terrain (:func:`impassable`).

        Parameters
        ----------
        a, b : (E, 2) float

        Returns
        -------
        weights : (E,) float
        """
        return _passable_only(self, a, b, True)[0]

    def weigh_both(self, a: np.ndarray, b: np.ndarray, finite: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`weigh` from ``a`` to ``b`` and from ``b`` to ``a`` in one call ((E,) float each).

        The two differ only where the cost is :attr:`asymmetric` or a slope limit closes a segment one
        way (:attr:`directed`); ``finite=False`` is :meth:`weigh_or_inf`'s.
        """
        return _passable_only(self, a, b, finite)

    def weigh_or_inf(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """:meth:`weigh`, but ``inf`` where the surface is not finite on a segment instead of an error.

        For lattices, which drop the edges through a singular point of the
        surface (``hypot(x - 5, y - 5)`` at (5, 5), ``sqrt(x)`` on x = 0).

        Parameters
        ----------
        a, b : (E, 2) float

        Returns
        -------
        weights : (E,) float
            ``inf`` for the segments on which the surface is singular.
        """
        return _passable_only(self, a, b, False)[0]

    def _weigh(self, a: np.ndarray, b: np.ndarray, finite: bool) -> np.ndarray:
        """(E,) the weights of passable segments ``a[e] -> b[e]`` ((E, 2) each); ``finite``: a non-finite
        surface value is an error, else ``inf``."""
        raise NotImplementedError

    def _weigh_both(self, a: np.ndarray, b: np.ndarray, finite: bool) -> tuple[np.ndarray, np.ndarray]:
        """(E,) each: the weights of passable segments from ``a`` to ``b`` and from ``b`` to ``a``.

        The hook of a direction-dependent cost (:attr:`asymmetric`); by default :meth:`_weigh`'s one
        array, both ways.
        """
        weights = self._weigh(a, b, finite)
        return weights, weights

    def check_path(self, graph_cost: float, length: float, method: str) -> None:
        """Warn where a path's graph cost misstates its measured length (costs that estimate lengths only).

        Parameters
        ----------
        graph_cost : float
            What the search minimised: the sum of the path's edge weights.
        length : float
            The path's surface length, measured independently.
        method : str
            The planning method, for the message.
        """

    def lower_bound(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """A lower bound of ``weigh(a, b)``, cheap to evaluate: the plane distance, shrunk by rounding.

        Every cost here is at least the plane length of its segment (h >= I,
        and no chord is shorter than its projection). Broadcasts like
        :func:`plane_distance`.
        """
        distance = plane_distance(a, b)
        distance *= 1.0 - ROUNDING_SLACK  # in place: this runs once per node the lazy search expands
        return distance
