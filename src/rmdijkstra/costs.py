"""How a straight plane segment is weighed: one cost object, passed to the roadmap, the search and the refinement.

A cost weighs a batch of segments ``a[e] -> b[e]`` in one vectorised call
and gives a lower bound of every weight, which keeps A* and the pruning of
the complete graph exact. Obstacles, slope limits and other costs (energy,
time) plug in here.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from dataclasses import dataclass

import numpy as np

from ._validation import typed_setting
from .errors import RMDijkstraWarning, SurfaceError, warning_level
from .metric import ADAPTIVE, quadrature_lengths
from .surfaces.protocol import Surface, evaluate_height

__all__ = ["SegmentCost", "SurfaceLengthCost", "ChordCost", "ROUNDING_SLACK", "COST_AGREEMENT", "WEIGH_CHUNK",
           "plane_distance"]

#: Relative slack by which lower bounds are shrunk. Plane distances and Gauss
#: sums are exact only to a few ulps; weighing an edge more, or trusting a
#: heuristic a little less, is always safe.
ROUNDING_SLACK = 1e-12

#: Relative difference between a path's graph cost and its measured length above which a planner
#: warns (surface-length weights only; a sum of 3-D chords is no length estimate). The default
#: order 16 stays within 5e-9 on the paper's scenarios.
COST_AGREEMENT = 1e-6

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
    """``cost._weigh(a, b, finite)`` where a segment is open, ``inf`` where it is not: both ways along it.

    A segment is closed both ways where it enters impassable terrain or an
    obstacle (:class:`~rmdijkstra.limits.Obstacles`), and one way where it is
    too steep that way (:class:`~rmdijkstra.limits.SlopeLimit`).

    Returns
    -------
    forward, backward : (E,) float
        The weights from ``a`` to ``b``, and from ``b`` to ``a`` (the same array where no limit tells them apart).
    """
    blocked = _blocked(cost, a, b)
    if cost.slope_limit is None and (blocked is None or not blocked.any()):
        weights = cost._weigh(a, b, finite)
        return weights, weights
    closed = np.zeros(len(a), bool) if blocked is None else blocked
    ahead = back = ~closed
    if cost.slope_limit is not None and ahead.any():
        open_ = np.flatnonzero(ahead)
        forward, backward = cost.slope_limit.allowed(cost.surface, a[open_], b[open_])
        ahead, back = np.zeros(len(a), bool), np.zeros(len(a), bool)
        ahead[open_], back[open_] = forward, backward
    weights = np.full(len(a), np.inf)
    either = ahead | back
    if either.any():
        weights[either] = cost._weigh(a[either], b[either], finite)
    if cost.slope_limit is None or cost.slope_limit.symmetric:
        return weights, weights
    return np.where(ahead, weights, np.inf), np.where(back, weights, np.inf)


def plane_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean plane distances ``|b[e] - a[e]|``: (E,) for (E, 2) float arrays (or broadcastable)."""
    d = b - a  # on the search's hot path: the callers pass float arrays
    return np.hypot(d[..., 0], d[..., 1])


class SegmentCost:
    """The interface every cost implements.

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
    """

    name = "cost"
    surface: Surface
    obstacles = None
    slope_limit = None

    @property
    def directed(self) -> bool:
        """True where a segment may weigh differently each way (climbs and descents limited differently)."""
        return self.slope_limit is not None and not self.slope_limit.symmetric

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

        The two differ only where a slope limit closes a segment one way
        (:attr:`directed`); ``finite=False`` is :meth:`weigh_or_inf`'s.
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
        """The weights of passable segments; ``finite``: a non-finite surface value is an error, else ``inf``."""
        raise NotImplementedError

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


@dataclass(frozen=True, eq=False)
class SurfaceLengthCost(SegmentCost):
    """Riemannian weights: the surface length of a segment by Gauss-Legendre quadrature (the paper's Algorithms 1-2).

    Attributes
    ----------
    surface : Surface
    quadrature : int or "adaptive"
        Gauss-Legendre order, or ``"adaptive"`` (each edge to a tolerance by
        :func:`~rmdijkstra.metric.adaptive_lengths`), validated by the caller.
    obstacles : Obstacles, optional
    slope_limit : SlopeLimit, optional
    """

    surface: Surface
    quadrature: int | str
    obstacles: object = None
    slope_limit: object = None
    name = "surface length"

    def check_path(self, graph_cost: float, length: float, method: str) -> None:
        """Warn where the path's graph cost and its measured length differ by more than :data:`COST_AGREEMENT`.

        A fixed Gauss-Legendre order sees the surface only at its nodes: an edge
        that steps over a thin feature (a wall between two nodes) weighs far
        less than its length, and the search picks exactly such edges. The
        method is the paper's, so it is kept, and this says so and names the remedy.
        """
        if not length > 0 or abs(graph_cost - length) <= COST_AGREEMENT * length:
            return
        if self.quadrature == ADAPTIVE:
            why = ("even with adaptive quadrature: an edge's estimate did not converge (the surface is not smooth "
                   "along it) or stepped over a feature thinner than its panels' nodes")
        else:
            remedy = typed_setting("quadrature", ADAPTIVE)
            why = (f"Gauss-Legendre order {self.quadrature} misjudges some of its edges (it sees the surface only at "
                   f"its nodes, and steps over a feature between them, such as a thin wall), so the path may be far "
                   f"from the shortest; use {remedy} to weigh each edge to a tolerance")
        warnings.warn(f"{method}: the path's graph cost, {graph_cost:.10g}, and its measured length, {length:.10g}, "
                      f"differ by {abs(graph_cost - length) / length:.2g} relative, {why}", RMDijkstraWarning,
                      stacklevel=warning_level())

    def _weigh(self, a: np.ndarray, b: np.ndarray, finite: bool) -> np.ndarray:
        weights = np.empty(len(a))
        for lo in range(0, len(a), WEIGH_CHUNK):
            hi = lo + WEIGH_CHUNK
            weights[lo:hi] = quadrature_lengths(self.surface, a[lo:hi], b[lo:hi], self.quadrature, finite)
        return weights


@dataclass(frozen=True, eq=False)
class ChordCost(SegmentCost):
    """The paper's baseline weights: the 3-D Euclidean distance between the lifted end points.

    Attributes
    ----------
    surface : Surface
    obstacles : Obstacles, optional
    slope_limit : SlopeLimit, optional
    """

    surface: Surface
    obstacles: object = None
    slope_limit: object = None
    name = "3-D chord"

    def _weigh(self, a: np.ndarray, b: np.ndarray, finite: bool) -> np.ndarray:
        za = evaluate_height(self.surface, a[:, 0], a[:, 1], finite=finite)
        zb = evaluate_height(self.surface, b[:, 0], b[:, 1], finite=finite)
        d = b - a
        # Heights beyond 1e154 apart overflow the square: the SurfaceError below says so, numpy's warning would first.
        with np.errstate(over="ignore"), np.errstate(invalid="ignore") if not finite else contextlib.nullcontext():
            chords = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2 + (zb - za) ** 2)
        if math.isfinite(chords.sum()):  # the hot path: one sum
            return chords
        singular = ~(np.isfinite(za) & np.isfinite(zb))  # none unless finite is false: the heights were checked
        chords[singular] = np.inf
        overflowed = ~np.isfinite(chords) & ~singular
        if overflowed.any():  # heights beyond 1e154 apart overflow
            bad = int(np.flatnonzero(overflowed)[0])
            raise SurfaceError(f"the surface is too steep to measure: the chord from ({a[bad, 0]:g}, {a[bad, 1]:g}) "
                               f"to ({b[bad, 0]:g}, {b[bad, 1]:g}) overflows")
        return chords
