"""The global stage's corridors: distinct lattice paths, cheapest first (:class:`CorridorFinder`).

A corridor is the set of lattice nodes within a few spacings of a lattice path (or of a curve refined from
one); a node away from every corridor found, whose best path through it costs little, marks a new one.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..search.dijkstra import dijkstra_both_ways, path_from_predecessors

__all__ = ["CorridorFinder", "LISTED_UNREFINED"]

# A node this many lattice spacings from every corridor found so far marks a new corridor.
_CORRIDOR_SEPARATION = 2.5
# A node exactly at the separation is measured, not "far": the search reaches this fraction further.
_SEARCH_ROUNDING = 1e-9
#: Corridors left unrefined are listed up to this many.
LISTED_UNREFINED = 5


class CorridorFinder:
    """Lattice paths through distinct corridors, cheapest first: the best path, then the best path through the
    cheapest node below a threshold that lies away from every corridor found so far, and so on.

    ``directed``: whether some edge of ``graph`` weighs differently each way (the costs to the goal are then
    searched on the reversed graph). ``best`` is inf where the goal is not reached.
    """

    def __init__(self, nodes, graph, source, goal, spacing, directed=False):
        dist, self._pred = dijkstra_both_ways(graph, source, goal, directed)
        self.best = float(dist[0, goal])
        self.through = dist[0] + dist[1]
        self._nodes, self._source, self._goal, self._spacing = nodes, source, goal, spacing
        self._separation = _CORRIDOR_SEPARATION * spacing
        # The covered points in two trees: a large one rebuilt rarely and a small one of the points covered
        # since (rebuilt on each cover, and merged into the large one once as large): every query sees them all,
        # at a rebuild cost that stays proportional to the points (one tree of all, rebuilt on each of the 234
        # covers round a hundred polygons, was 3.8 s of a 19 s query).
        self._covered: cKDTree | None = None
        self._recent: cKDTree | None = None
        # Nodes not yet within the separation of a corridor found (a node once covered stays covered).
        self._open = np.flatnonzero(np.isfinite(self.through))
        self.found: list[tuple[float, np.ndarray]] = []

    def _cover(self, path) -> None:
        self.cover(self._nodes[path])

    def cover(self, vertices) -> None:
        """Mark the nodes near the polyline ``vertices`` (m, 2) as covered: a lattice path or a refined curve."""
        dense = _dense(vertices, self._spacing / 2)
        recent = dense if self._recent is None else np.vstack([self._recent.data, dense])
        if self._covered is None or len(recent) >= len(self._covered.data):
            self._covered = cKDTree(recent if self._covered is None else np.vstack([self._covered.data, recent]))
            self._recent = None
        else:
            self._recent = cKDTree(recent)

    def _uncovered(self, threshold: float) -> np.ndarray:
        """The open nodes whose best path through them costs at most ``threshold``, away from every corridor."""
        assert self._covered is not None  # the best path is found first
        below = self._open[self.through[self._open] <= threshold]
        # Searched a hair past the separation, so that a node exactly at it is measured, not "far".
        reach = self._separation * (1 + _SEARCH_ROUNDING)
        distance = self._covered.query(self._nodes[below], distance_upper_bound=reach)[0]
        if self._recent is not None:
            distance = np.minimum(distance, self._recent.query(self._nodes[below], distance_upper_bound=reach)[0])
        near = below[distance <= self._separation]
        self._open = np.setdiff1d(self._open, near, assume_unique=True)
        return below[distance > self._separation]

    def any_open(self, threshold: float) -> bool:
        """Whether some node costing at most ``threshold`` lies away from every corridor found so far."""
        return bool(len(self._uncovered(threshold)))

    def next(self, threshold: float) -> tuple[float, np.ndarray] | None:
        """The next corridor's (cost, lattice path) through a node costing at most ``threshold``, or None."""
        if not self.found:
            cost, path = self.best, path_from_predecessors(self._pred[0], self._source, self._goal)
        else:
            candidates = self._uncovered(threshold)
            if not len(candidates):
                return None
            via = int(candidates[np.argmin(self.through[candidates])])
            cost, path = float(self.through[via]), self._via(via)
        self.found.append((cost, path))
        self._cover(path)
        return cost, path

    def _via(self, via: int) -> np.ndarray:
        """The best lattice path through node ``via``: (m,) node ids."""
        to_via = path_from_predecessors(self._pred[0], self._source, via)
        from_via = path_from_predecessors(self._pred[1], self._goal, via)[::-1]
        return np.r_[to_via, from_via[1:]]

    def _deformable(self, path, shape, high) -> bool:
        """Whether the lattice ``path`` slides onto the curve ``shape`` (k, 2), from start to goal, over nodes that
        all cost at most the path's own cost: the ring they make encloses none of the points ``high`` (h, 2), the
        nodes that cost more (a hill, a wall, no-data or an obstacle between them would), so they are one
        corridor."""
        ring = np.vstack([self._nodes[path], shape[::-1]])
        low, top = ring.min(axis=0), ring.max(axis=0)
        return not encloses(ring, high[np.all((high >= low) & (high <= top), axis=1)])

    def next_distinct(self, threshold: float, shapes) -> tuple[float, np.ndarray] | None:
        """:meth:`next`, skipping the paths that slide onto one of ``shapes`` (curves (k, 2) of the corridors
        already refined: :meth:`_deformable`), whose nodes are covered as theirs; None when none is left."""
        while True:
            candidates = self._uncovered(threshold)
            if not len(candidates):
                return None
            via = int(candidates[np.argmin(self.through[candidates])])
            path = self._via(via)
            self._cover(path)
            cost = float(self.through[via])
            high = self._nodes[~(self.through <= cost)]  # the nodes costlier than the path (or that none reaches)
            # The shapes nearest the path's costliest node first: the one it slides onto, if any, is usually
            # among them, and the test stops there.
            point = self._nodes[via]
            near = sorted(shapes, key=lambda shape: float(np.min(np.hypot(*(shape - point).T))))
            # One corridor where the path slides onto a curve without rising above its own cost (a mountain pass
            # between them is costlier than both): with the looser threshold, two valleys 0.05 % apart merged.
            if not any(self._deformable(path, shape, high) for shape in near):
                self.found.append((cost, path))
                return cost, path

    def left(self, threshold: float, shapes) -> list[dict]:
        """The corridors not found that hold a node costing at most ``threshold`` and do not slide onto one of
        ``shapes`` (:meth:`next_distinct`): each by its cheapest node's point and cost, cheapest first, at most
        :data:`LISTED_UNREFINED` of them."""
        listed: list[dict] = []
        while len(listed) < LISTED_UNREFINED:
            found = self.next_distinct(threshold, shapes)
            if found is None:
                break
            cost, path = found
            self.found.pop()  # listed, not found
            via = path[np.argmax(self.through[path])]
            listed.append({"via": self._nodes[via].tolist(), "graph_cost": cost})
        return listed


def _dense(vertices, step):
    """Points along a polyline no farther than ``step`` apart: (k, 2), the first vertex included."""
    d = np.diff(vertices, axis=0)
    counts = np.maximum(1, np.ceil(np.hypot(d[:, 0], d[:, 1]) / step).astype(np.intp))
    segment = np.repeat(np.arange(len(d)), counts)
    # The fraction along each segment: 1/c, 2/c, ..., 1 for a segment cut into c pieces.
    within = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) + 1
    fraction = within / counts[segment]
    return np.vstack([vertices[:1], vertices[segment] + fraction[:, None] * d[segment]])


def encloses(ring: np.ndarray, points: np.ndarray) -> bool:
    """Whether any of ``points`` (p, 2) lies inside the closed polygon ``ring`` (k, 2), by the even-odd rule.

    A horizontal ray from each point crosses the ring's edges an odd number of times where it is inside; the
    crossings are found per distinct ordinate of the points (the lattice's rows), sorted once, and counted by
    binary search: O((k + p) log k) per row instead of the O(k p) of testing each point against each edge.
    Points on the ring itself count either way.
    """
    if not len(points) or len(ring) < 3:
        return False
    origin = ring.min(axis=0)
    ring, points = ring - origin, points - origin  # local coordinates: the sort keys below keep full precision
    x1, y1 = ring[:, 0], ring[:, 1]
    x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
    rows, row_of = np.unique(points[:, 1], return_inverse=True)
    # Edge e crosses row r where exactly one of its ends lies at or below it (half-open: a vertex on the row counts
    # once).
    edge, row = np.nonzero((y1[:, None] <= rows) != (y2[:, None] <= rows))
    if not len(edge):
        return False
    at = x1[edge] + (rows[row] - y1[edge]) / (y2[edge] - y1[edge]) * (x2[edge] - x1[edge])
    # One sorted key per crossing, row by row: row times a stride wider than every abscissa, plus the abscissa.
    stride = 4.0 * max(float(np.max(np.abs(at))), float(np.max(np.abs(points[:, 0]))), 1.0)
    keys = np.sort(row * stride + at)
    row_end = np.searchsorted(keys, (np.arange(len(rows)) + 0.5) * stride)  # keys of row r lie below (r + 1/4) s
    beyond = row_end[row_of] - np.searchsorted(keys, row_of * stride + points[:, 0], side="right")
    return bool(np.any(beyond % 2 == 1))
