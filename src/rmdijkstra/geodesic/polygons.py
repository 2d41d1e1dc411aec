"""The boundary of polygon obstacles, as the geodesic round them sees it: convex corners and straight edges.

Free space is closed (:mod:`rmdijkstra.limits.obstacles`): a path may run
along an obstacle's edges and through its corners, not into its interior.
The shortest path among polygons is made of free geodesics joined at
*contacts* with their boundary (:mod:`rmdijkstra.geodesic.impassable`
searches them):

- **corners**: the vertices where the obstacle is convex (its interior
  angle under 180 degrees), on outer rings and holes alike: only there can
  a shortest path bend round it;
- **edges**: stretches of a polygon's straight edge that the terrain pulls
  the path onto; on a plane there are none (a straight edge between two
  corners is a free piece already).

On a plane every free piece is a straight segment, so the path found is
the shortest one in its corridor, the one a visibility graph gives. A disc
(a buffered Point) is the polygon shapely made of it: the path wraps its
corners, and its length is within the polygon's own distance from the
circle of the disc's closed form.

A curve enters an obstacle when it goes more than :data:`INSIDE_BY` of the
workspace into its interior (tested exactly on the segments of its
polyline, against the polygons shrunk by that much): a path held at a
corner touches it, to rounding.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

__all__ = ["PolygonBoundary", "PolygonEdge", "polygon_boundary", "INSIDE_BY"]

#: A curve enters an obstacle when it goes this fraction of the workspace into it (less is rounding).
INSIDE_BY = 1e-9
# A corner is tested for lying between the path and the corridor this fraction of the workspace inside its wedge.
_INTO_WEDGE = 1e-6
# A ring's vertex is a corner when its turn, the sine of the angle between its edges, is at least this.
_TURN = 1e-12


@dataclass(eq=False)
class PolygonEdge:
    """A stretch of a polygon's straight edge along which the path runs.

    ``origin`` (2,) is the edge's vertex the path comes from and ``direction`` (2,) its unit direction
    towards the other one, ``far``; ``inward`` (2,) the unit normal into the obstacle. Positions along it
    are distances from ``origin``: ``ends`` are (0, its length), ``enter`` and ``leave`` where the path
    meets and leaves it, between them.
    """

    origin: tuple
    far: tuple
    direction: tuple
    inward: tuple
    ends: tuple
    enter: float
    leave: float
    #: What the tolerance on its tangent points may cost, a length.
    cost: float = 0.0

    def point(self, s: float) -> tuple:
        """The point at ``s`` along the edge (its vertices exactly)."""
        if s == self.ends[0]:
            return self.origin
        if s == self.ends[1]:
            return self.far
        return (self.origin[0] + s * self.direction[0], self.origin[1] + s * self.direction[1])

    def position(self, point) -> float:
        """Where along the edge's line ``point`` (2,) lies: its distance from ``origin`` towards ``far``."""
        return float((point[0] - self.origin[0]) * self.direction[0] + (point[1] - self.origin[1]) * self.direction[1])

    def across(self, tangent: np.ndarray) -> float:
        """The component of a unit tangent across the edge, positive into the obstacle."""
        return float(tangent[0] * self.inward[0] + tangent[1] * self.inward[1])


# Each obstacles' boundary, by surface and bounds: built once per planner, not once per query.
_BUILT: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def polygon_boundary(surface, obstacles, bounds) -> PolygonBoundary:
    """The :class:`PolygonBoundary` of polygon ``obstacles`` (:class:`~rmdijkstra.limits.Obstacles`) on
    ``surface`` in ``bounds``, built once and kept while the obstacles live."""
    known = _BUILT.setdefault(obstacles, {})
    key = (id(surface), tuple(float(v) for v in bounds))
    if key not in known or known[key].free is not surface:  # (an id reused by a later surface is not it)
        known[key] = PolygonBoundary(surface, obstacles.geometry, bounds)
    return known[key]


def _turns(coordinates: np.ndarray) -> np.ndarray:
    """(n,) the sine of the turn at each vertex of a closed ring (n, 2), its last vertex not repeated: positive
    to the left."""
    after = np.roll(coordinates, -1, axis=0) - coordinates
    before = np.roll(coordinates, 1, axis=0) - coordinates
    return (-before[:, 0] * after[:, 1] + before[:, 1] * after[:, 0]) / (np.hypot(*before.T) * np.hypot(*after.T))


class PolygonBoundary:
    """Polygon obstacles' corners and edges, for the geodesic round them.

    Parameters
    ----------
    surface : Surface
        The terrain (without no-data): the free pieces are refined on it.
    geometry : shapely Polygon or MultiPolygon
        The obstacles' union, in the surface's plane coordinates.
    bounds : (xmin, xmax, ymin, ymax)
        Only corners inside the bounds can hold a path.

    Attributes
    ----------
    free : Surface
    corner_points : (n, 2) float
    """

    def __init__(self, surface, geometry, bounds) -> None:
        import shapely
        from shapely.geometry.polygon import orient

        xmin, xmax, ymin, ymax = (float(v) for v in bounds)
        self.free = surface
        self._extent = max(xmax - xmin, ymax - ymin)
        # Outer rings anticlockwise, holes clockwise: the obstacle lies on the left of every ring.
        parts = np.array([orient(part, sign=1.0) for part in shapely.get_parts(geometry)], dtype=object)
        shrunk = shapely.buffer(parts, -INSIDE_BY * self._extent, join_style="mitre")
        self._parts, self._shrunk = parts, shrunk
        self._tree, self._shrunk_tree = shapely.STRtree(parts), shapely.STRtree(shrunk)
        point_parts, region_parts, side_parts, ends = [], [], [], []  # per ring
        starts: list[np.ndarray] = []
        ring_parts, position_parts, size_parts = [], [], []  # per ring: its number, each corner's vertex, its size
        for region, polygon in enumerate(parts):
            for ring in [polygon.exterior, *polygon.interiors]:
                coordinates = np.asarray(ring.coords)[:-1]
                kept = np.r_[True, np.any(np.diff(coordinates, axis=0) != 0.0, axis=1)]
                coordinates = coordinates[kept]
                # A vertex on a straight run (a union's seam, a box drawn with one) is no corner, and would cut
                # the run into edges the path must be slid along one by one: the run is one edge.
                coordinates = coordinates[np.abs(_turns(coordinates)) >= _TURN]
                after = np.roll(coordinates, -1, axis=0) - coordinates
                before = np.roll(coordinates, 1, axis=0) - coordinates
                # Walking the ring (the obstacle on the left), a left turn is a convex corner of the obstacle.
                turn = _turns(coordinates)
                convex = turn >= _TURN
                point_parts.append(coordinates[convex])
                region_parts.append(np.full(int(convex.sum()), region))
                ring_parts.append(np.full(int(convex.sum()), len(starts)))
                position_parts.append(np.flatnonzero(convex))
                size_parts.append(np.full(int(convex.sum()), len(coordinates)))
                side_parts.append(np.stack([after[convex], before[convex]], axis=1))
                starts.append(coordinates)
                ends.append(np.roll(coordinates, -1, axis=0))
        points, regions, sides = np.vstack(point_parts), np.concatenate(region_parts), np.concatenate(side_parts)
        inside = (points[:, 0] >= xmin) & (points[:, 0] <= xmax) & (points[:, 1] >= ymin) & (points[:, 1] <= ymax)
        self.corner_points, self._regions, self._sides = points[inside], regions[inside], sides[inside]
        # Each corner's ring, its vertex's place on the ring and the ring's vertices, sorted by (ring, place):
        # the corners along a ring between two of them (ring_run).
        self._ring = np.concatenate(ring_parts)[inside]
        self._place = np.concatenate(position_parts)[inside]
        self._ring_size = np.concatenate(size_parts)[inside]
        self._ring_key = self._ring * (int(self._ring_size.max(initial=0)) + 1) + self._place
        self._by_key = np.argsort(self._ring_key, kind="stable")
        self._index = {tuple(map(float, point)): i for i, point in enumerate(self.corner_points.tolist())}
        unit = self._sides / np.hypot(self._sides[..., 0], self._sides[..., 1])[..., None]
        bisector = unit.sum(axis=1)
        self._into = bisector / np.hypot(*bisector.T)[:, None]
        self._starts, self._ends = np.vstack(starts), np.vstack(ends)
        self._edge_tree = shapely.STRtree(shapely.linestrings(np.stack([self._starts, self._ends], axis=1)))

    def blocked_points(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where the segments ``a[e] -> b[e]`` ((E, 2) each) run into an obstacle by more than rounding:
        the middle of each piece of segment inside one, (P, 2), and its segment (P,), in order."""
        import shapely

        lines = shapely.linestrings(np.stack([np.asarray(a, float), np.asarray(b, float)], axis=1))
        line, part = self._shrunk_tree.query(lines, predicate="intersects")
        if not len(line):
            return np.empty((0, 2)), np.empty(0, np.intp)
        pieces, index = shapely.get_parts(shapely.intersection(lines[line], self._shrunk[part]), return_index=True)
        kept = shapely.length(pieces) > 0.0  # a segment touching a shrunk polygon does not enter the obstacle
        middles = shapely.line_interpolate_point(pieces[kept], 0.5, normalized=True)
        owners = line[index[kept]]
        order = np.argsort(owners, kind="stable")
        return shapely.get_coordinates(middles).reshape(-1, 2)[order], owners[order]

    def entered_corners(self, inside: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The corners of the obstacles holding ``inside`` (P, 2): their indices (k,), and a point just inside
        each one's wedge (k, 2), which a path outside the obstacles never holds."""
        import shapely

        regions = np.unique(self._tree.query(shapely.points(inside), predicate="within")[1])
        candidates = np.flatnonzero(np.isin(self._regions, regions))
        return candidates, self.corner_points[candidates] + _INTO_WEDGE * self._extent * self._into[candidates]

    def wedges(self, corner: int) -> tuple:
        """The blocked wedge at corner ``corner``: the directions of its two edges."""
        return (tuple(map(tuple, self._sides[corner].tolist())),)

    def corner_at(self, point) -> int | None:
        """The index of the corner at ``point`` (2,) exactly, or None where no corner is there."""
        return self._index.get(tuple(map(float, point)))

    def convex_chain(self, before: int | None, farthest: int, after: int | None, allowed: np.ndarray) -> list:
        """The corners from corner ``before`` (or None) to corner ``after`` (or None) through ``farthest``, both
        ends left out, in order: :meth:`ring_run` on either side of ``farthest`` where its corners are
        ``allowed`` (k,), else ``farthest`` alone on that side; ``farthest`` alone where the two runs double back
        over each other. On a plane a path held at two corners of a convex chain is held at every one between.
        """
        first = self.ring_run(before, farthest, allowed) if before is not None else None
        last = self.ring_run(farthest, after, allowed) if after is not None else None
        chain = [*([] if first is None else first.tolist()), farthest, *([] if last is None else last.tolist())]
        held = [end for end in (before, after) if end is not None]
        if len(set(chain) | set(held)) < len(chain) + len(held):
            return [farthest]
        return chain

    def ring_run(self, first: int, last: int, allowed: np.ndarray) -> np.ndarray | None:
        """The corners strictly between corners ``first`` and ``last`` along their ring, in order from ``first``,
        where every vertex of the ring between them is a corner and in ``allowed`` (an index array): one way
        round or the other, the shorter where both qualify, and fewer than half the ring's vertices; None where
        neither does (other rings, a reflex vertex between them, a corner outside the bounds or not allowed,
        or too many). Those corners are a convex chain of one polygon's boundary.
        """
        if self._ring[first] != self._ring[last]:
            return None
        size, ring = int(self._ring_size[first]), int(self._ring[first])
        runs = []
        for way in (1, -1):
            steps = (way * (int(self._place[last]) - int(self._place[first]))) % size
            places = (int(self._place[first]) + way * np.arange(1, steps)) % size
            keys = ring * (int(self._ring_size.max()) + 1) + places
            found = np.searchsorted(self._ring_key[self._by_key], keys)
            found = np.minimum(found, len(self._by_key) - 1)
            corners = self._by_key[found]
            if np.all(self._ring_key[corners] == keys) and np.all(np.isin(corners, allowed)):
                runs.append(corners)
        shortest = min(runs, key=len) if runs else None
        return shortest if shortest is not None and 2 * len(shortest) < size else None

    def crossed_edge(self, dense: np.ndarray, owners: np.ndarray) -> PolygonEdge | None:
        """The stretch of a polygon's edge that a piece (points ``dense``, in obstacles on its segments
        ``owners``) crosses into the obstacle and back: the first edge it crosses twice, its ends on it
        included, with the piece inside between them. None where there is none."""
        import shapely

        a, b = dense[:-1], dense[1:]
        segment, edge = self._edge_tree.query(shapely.linestrings(np.stack([a, b], axis=1)), predicate="intersects")
        if not len(segment):
            return None
        p, d = a[segment], b[segment] - a[segment]
        q, e = self._starts[edge], self._ends[edge] - self._starts[edge]
        denominator = d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0]
        crossing = np.abs(denominator) > 0.0  # (a segment along the edge meets it at its ends' crossings)
        segment, edge, p, d, q, e = (v[crossing] for v in (segment, edge, p, d, q, e))
        offset = q - p
        t = (offset[:, 0] * e[:, 1] - offset[:, 1] * e[:, 0]) / denominator[crossing]
        s = (offset[:, 0] * d[:, 1] - offset[:, 1] * d[:, 0]) / denominator[crossing]
        order, along = segment + np.clip(t, 0.0, 1.0), np.clip(s, 0.0, 1.0)
        sort = np.lexsort((order, edge))
        edge, order, along = edge[sort], order[sort], along[sort]
        owners = np.sort(owners)
        best = None
        for k in np.unique(edge):
            on = edge == k
            first, last = order[on][0], order[on][-1]
            low = np.searchsorted(owners, np.floor(first), side="left")
            high = np.searchsorted(owners, np.floor(last), side="right")
            if len(order[on]) < 2 or high <= low or (best is not None and first >= best[0]):
                continue
            best = (first, k, along[on][0], along[on][-1])
        if best is None:
            return None
        _, k, enter, leave = best
        start, end = self._starts[k], self._ends[k]
        if leave < enter:  # the path runs against the ring's direction
            start, end, enter, leave = end, start, 1.0 - enter, 1.0 - leave
        length = float(np.hypot(*(end - start)))
        direction = (end - start) / length
        ring_direction = self._ends[k] - self._starts[k]
        inward = np.array([-ring_direction[1], ring_direction[0]]) / length  # the obstacle lies left of its ring
        return PolygonEdge(
            tuple(map(float, start)),
            tuple(map(float, end)),
            tuple(map(float, direction)),
            tuple(map(float, inward)),
            (0.0, length),
            float(enter * length),
            float(leave * length),
        )
