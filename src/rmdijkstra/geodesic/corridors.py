"""``method="geodesic"``: the global corridor from a lattice graph, then refinement to the smooth geodesic.

1. **Global stage.** A lattice graph over the bounds (``resolution`` points
   per side, a 16-direction stencil) with Riemannian weights, searched by
   Dijkstra from the start and from the goal. Its cost is within about 1 % of
   the geodesic's on the paper's scenarios; what it must get right is the
   corridor (which side of each peak the path passes).
2. **Corridors.** Every node whose best path through it costs at most
   ``1 + corridor_tolerance`` times the optimum lies in a near-optimal
   corridor. Besides the best path, the planner takes the best path through
   the cheapest such node that lies away from every corridor found so far,
   and repeats: near-ties between corridors are all refined, because a wrong
   corridor is a wrong answer however well it is refined.
3. **Refinement.** Each corridor is shortened to the smooth geodesic
   (:mod:`rmdijkstra.geodesic.refine`), first at a low degree; those within 0.5 % of
   the best are refined to ``rtol``, and the shortest wins.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np
from scipy.sparse.csgraph import dijkstra as csgraph_dijkstra
from scipy.spatial import cKDTree

from ..errors import RMDijkstraWarning, warning_level

from ..methods import DEFAULT_GEODESIC_RESOLUTION, DEFAULT_RTOL
from ..metric import polyline_length
from ..search.dijkstra import path_from_predecessors
from .refine import Refined, refine, shortest_polyline

__all__ = ["GeodesicSearch", "find_geodesic", "GLOBAL_QUADRATURE", "MAX_RESOLUTION", "refined_resolution"]

#: Gauss-Legendre order of the global stage's weights: it only has to rank corridors.
GLOBAL_QUADRATURE = 8

#: Relative cost above the optimum within which other corridors are refined
#: too: the lattice's own excess over the geodesic is 0.7 %, 1.8 % and 1.9 % on
#: the paper's scenarios at resolution 25, and an alternative corridor can only
#: win if its lattice cost is within about the sum of two such excesses.
DEFAULT_CORRIDOR_TOLERANCE = 0.05

_MAX_CORRIDORS = 4
# The lattice's excess over the geodesic, times this, must be below the corridor tolerance.
_EXCESS_FACTOR = 2.5
#: Finest lattice of the global stage, reached by halving the spacing: 25 -> 49 -> 97.
MAX_RESOLUTION = 97
# A node this many lattice spacings from every corridor found so far marks a new corridor.
_CORRIDOR_SEPARATION = 2.5
# Screening: Newton's stopping step, relative to the curve's extent (coarse: it only ranks corridors).
_SCREEN_XTOL = 1e-5
# Whether a curve leaves the bounds is checked at this many times its degree of points.
_BOUNDS_CHECK_DENSITY = 16
# A curve beyond the bounds by less than this fraction of the workspace is inside (rounding).
_BOUNDS_ROUNDING = 1e-9
# Curves that agree to within this many lattice spacings are one corridor.
_SAME_CURVE = 0.5
# Points at which two screened curves are compared.
_PROBE_POINTS = 65
# Corridors are screened at degree 24 (within 0.2 % of their geodesics on the
# paper's scenarios), with at most 15 Newton steps (a corridor still moving
# then is far from the best); every one screened within 0.5 % of the best,
# and not onto a curve already refined, is refined fully from degree 48.
_SCREEN_DEGREE = 24
_SCREEN_STEPS = 15
_SCREEN_MARGIN = 5e-3
_REFINE_DEGREE = 48


@dataclass(frozen=True, eq=False)
class GeodesicSearch:
    """What :func:`find_geodesic` found.

    Attributes
    ----------
    best : Refined
        The shortest refined geodesic.
    nodes : (N, 2) float
        The lattice's nodes: the grid, then the start and the goal.
    corridor : (m,) int
        Node ids of the lattice path the best geodesic was refined from.
    corridor_cost : float
        That path's graph cost.
    candidates : list of (float, float)
        Per corridor tried: its graph cost and its refined (or screened) length.
    edges : int
        Edges of the lattice graph.
    resolution : int
        The lattice's points per side (raised where the first was too coarse).
    tolerance : float
        The corridor tolerance used.
    """

    best: Refined
    nodes: np.ndarray
    corridor: np.ndarray
    corridor_cost: float
    candidates: list
    edges: int
    resolution: int
    tolerance: float


def refined_resolution(resolution: int) -> int:
    """The next finer lattice of the global stage: the spacing halved."""
    return 2 * resolution - 1


def _corridors(nodes, graph, source, goal, tolerance, spacing):
    """Lattice paths through distinct near-optimal corridors, best first, with their costs."""
    dist, pred = csgraph_dijkstra(graph, directed=True, indices=[source, goal], return_predecessors=True)
    best = dist[0, goal]
    if not np.isfinite(best):
        return []
    through = dist[0] + dist[1]
    eligible = through <= best * (1.0 + tolerance)
    found = [(best, path_from_predecessors(pred[0], source, goal))]
    covered = cKDTree(_dense(nodes[found[0][1]], spacing / 2))
    separation = _CORRIDOR_SEPARATION * spacing
    candidates = np.flatnonzero(eligible)
    while len(found) < _MAX_CORRIDORS:
        # Only near-optimal nodes can mark a corridor, and a node once covered stays covered.
        # Searched a hair past the separation, so that a node exactly at it is measured, not "far".
        distance = covered.query(nodes[candidates], distance_upper_bound=separation * (1 + _BOUNDS_ROUNDING))[0]
        candidates = candidates[distance > separation]
        if not len(candidates):
            break
        via = int(candidates[np.argmin(through[candidates])])
        to_via = path_from_predecessors(pred[0], source, via)
        from_via = path_from_predecessors(pred[1], goal, via)[::-1]
        path = np.r_[to_via, from_via[1:]]
        found.append((through[via], path))
        covered = cKDTree(np.vstack([covered.data, _dense(nodes[path], spacing / 2)]))
    return found


def _dense(vertices, step):
    """Points along a polyline no farther than ``step`` apart: (k, 2), the first vertex included."""
    d = np.diff(vertices, axis=0)
    counts = np.maximum(1, np.ceil(np.hypot(d[:, 0], d[:, 1]) / step).astype(np.intp))
    segment = np.repeat(np.arange(len(d)), counts)
    # The fraction along each segment: 1/c, 2/c, ..., 1 for a segment cut into c pieces.
    within = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) + 1
    fraction = within / counts[segment]
    return np.vstack([vertices[:1], vertices[segment] + fraction[:, None] * d[segment]])


def _leaves(curve, bounds) -> bool:
    """Whether a curve leaves the bounds (beyond rounding) anywhere between or at its nodes."""
    points = curve.at_chebyshev_points(_BOUNDS_CHECK_DENSITY * curve.degree)[0]  # one DCT, not a dense matrix
    xmin, xmax, ymin, ymax = bounds
    slack = _BOUNDS_ROUNDING * max(xmax - xmin, ymax - ymin)
    return bool(
        points[:, 0].min() < xmin - slack or points[:, 0].max() > xmax + slack
        or points[:, 1].min() < ymin - slack or points[:, 1].max() > ymax + slack
    )


#: Vertex counts of the boxed polyline refinement (its error is estimated from the two).
_BOXED_VERTICES = (129, 257)


def _boxed_polyline(surface, best: Refined, bounds, rtol: float) -> Refined:
    """A geodesic that presses against the bounds: the shortest boxed polyline, at two vertex counts."""
    lengths, vertices, ok = [], None, True
    for count in _BOXED_VERTICES:
        start = best.curve(np.linspace(0.0, 1.0, count)) if vertices is None else _densify(vertices, count)
        vertices, converged = shortest_polyline(surface, start, bounds)
        ok &= converged
        lengths.append(polyline_length(surface, vertices))
    estimate = abs(lengths[-1] - lengths[-2])
    return Refined(None, lengths[-1], estimate, _BOXED_VERTICES, tuple(lengths), 0, ok and estimate <= rtol * lengths[-1],
                   polyline=vertices)


def _densify(vertices, count):
    """``count`` points along a polyline with ``(count + 1) / 2`` vertices: every segment halved."""
    middle = 0.5 * (vertices[:-1] + vertices[1:])
    dense = np.empty((2 * len(vertices) - 1, 2))
    dense[::2], dense[1::2] = vertices, middle
    return dense


def _search_once(surface, start, goal, bounds, roadmap, tolerance, rtol):
    """One global stage on the lattice ``roadmap``, then screening and refinement of its corridors."""
    connections = roadmap.connect(np.vstack([start, goal]))
    graph = roadmap.with_points(2, connections)
    n = len(roadmap.nodes)
    nodes = np.vstack([roadmap.nodes, start, goal])
    resolution = int(round(np.sqrt(n)))
    spacing = max(bounds[1] - bounds[0], bounds[3] - bounds[2]) / (resolution - 1)
    corridors = _corridors(nodes, graph, n, n + 1, tolerance, spacing)
    if not corridors:
        return None
    # Screen every corridor at a low degree; refine fully the near-best ones
    # that did not converge onto a curve already refined. The spectral stage
    # runs unconstrained; a geodesic that leaves the bounds is handled after.
    screened = [
        refine(surface, nodes[path], start_degree=_SCREEN_DEGREE, max_degree=_SCREEN_DEGREE, xtol=_SCREEN_XTOL,
               max_steps=_SCREEN_STEPS)
        for _, path in corridors
    ]
    shortest = min(r.length for r in screened)
    probe = np.linspace(0.0, 1.0, _PROBE_POINTS)
    candidates, results, kept = [], [], []
    for (cost, path), quick in zip(corridors, screened):
        shape = quick.curve(probe)
        duplicate = any(np.max(np.abs(shape - other)) < _SAME_CURVE * spacing for other in kept)
        if quick.length <= shortest * (1.0 + _SCREEN_MARGIN) and not duplicate:
            full = refine(surface, quick.curve.resampled(_REFINE_DEGREE), rtol=rtol)
            results.append((full, cost, path))
            kept.append(shape)
            candidates.append((float(cost), full.length))
        else:
            candidates.append((float(cost), quick.length))
    best, cost, path = min(results, key=lambda item: item[0].length)
    return GeodesicSearch(best, nodes, path, float(cost), candidates, int(graph.nnz // 2), resolution, tolerance)


def find_geodesic(
    surface,
    start: np.ndarray,
    goal: np.ndarray,
    bounds,
    lattice,
    *,
    resolution: int = DEFAULT_GEODESIC_RESOLUTION,
    corridor_tolerance: float = DEFAULT_CORRIDOR_TOLERANCE,
    rtol: float = DEFAULT_RTOL,
) -> GeodesicSearch | None:
    """The shortest smooth geodesic from ``start`` to ``goal`` inside ``bounds``.

    The corridor tolerance must exceed the lattice's own error, which is
    measured after the fact: the winning corridor's lattice cost over its
    refined length. While that excess is more than ``corridor_tolerance / 2.5``
    the lattice is refined (resolution 2r - 1, up to 97), and at the finest
    lattice the tolerance is raised to 2.5 times the excess, so that no
    corridor within the graph stage's error of the best goes unrefined.

    Parameters
    ----------
    surface : Surface
    start, goal : (2,) float
    bounds : (xmin, xmax, ymin, ymax)
    lattice : callable
        ``lattice(resolution)`` returns the lattice :class:`~rmdijkstra.roadmap.Roadmap`
        at that many points per side, weighed at :data:`GLOBAL_QUADRATURE`
        (a planner builds each once and keeps it for later queries).
    resolution : int
        Lattice points per side of the first global stage.
    corridor_tolerance : float
        Corridors whose lattice cost is within this fraction of the best are refined too.
    rtol : float
        Relative accuracy the refinement aims for (its error estimate).

    Returns
    -------
    GeodesicSearch, or None if the lattice leaves start and goal disconnected
    """
    tolerance = corridor_tolerance
    while True:
        found = _search_once(surface, start, goal, bounds, lattice(resolution), tolerance, rtol)
        if found is None:
            return None
        excess = found.corridor_cost / found.best.length - 1.0
        if excess * _EXCESS_FACTOR <= tolerance:
            break
        if resolution < MAX_RESOLUTION:
            resolution = refined_resolution(resolution)
        elif tolerance < excess * _EXCESS_FACTOR:
            tolerance = excess * _EXCESS_FACTOR
        else:
            break
    best = found.best
    if _leaves(best.curve, bounds):
        best = _boxed_polyline(surface, best, bounds, rtol)
        found = replace(found, best=best)
        warnings.warn(
            f"the geodesic would leave the bounds: refined as the shortest boxed polyline of "
            f"{len(best.polyline)} vertices, error estimate {best.error_estimate:.2e} (the smooth refinement "
            "reaches ~1e-10 only where the bounds are not in the way)",
            RMDijkstraWarning,
            stacklevel=warning_level(),
        )
    elif not best.converged:
        smooth = "" if best.length_converged else " (the surface is not smooth along it)"
        warnings.warn(
            f"geodesic refinement did not reach rtol={rtol:g}: error estimate {best.error_estimate:.2e} "
            f"at degree {best.degrees[-1]}{smooth}; the length is that of the returned curve",
            RMDijkstraWarning,
            stacklevel=warning_level(),
        )
    return found
