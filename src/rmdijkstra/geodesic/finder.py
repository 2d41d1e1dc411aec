"""The global stage's corridors: distinct lattice paths, cheapest first (:class:`CorridorFinder`).

A corridor is the set of lattice nodes within a few spacings of a lattice path (or of a curve refined from
one); a node away from every corridor found, whose best path through it costs little, marks a new one.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..limits._along import pieces_per_segment, points_along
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
        # The covered points, one batch per cover, and per node how many batches it was measured far from: a query
        # measures the nodes measured last against the batches covered since, in a tree of those alone, and only
        # the others (nodes that just came under the threshold) against a tree of the early batches and one of the
        # rest, the early one rebuilt when the rest are as many. (Every node against every point, in a large tree
        # and one of the recent points rebuilt on each cover, was 2.7 s of a 40 s query round a hundred polygons;
        # one tree of all, rebuilt on each of the 234 covers, had been 3.8 s of a 19 s query.)
        self._batches: list[np.ndarray] = []
        self._measured = np.zeros(len(nodes), np.intp)
        self._early: tuple[int, cKDTree] | None = None  # how many batches, and their points' tree
        # Nodes not yet within the separation of a corridor found (a node once covered stays covered).
        self._open = np.flatnonzero(np.isfinite(self.through))
        self.found: list[tuple[float, np.ndarray]] = []
        # The nodes by row and column, once: the costlier nodes a path and a curve enclose are then counted per row
        # by binary search, not tested one by one for every curve (a bounding box of the nodes for each, and a sort
        # of those in it, were 7 s of a 40 s query round a hundred polygons).
        self._grid = _RowIndex(nodes)
        self._by_key = np.argsort(self._grid.keys, kind="stable")
        self._sorted_keys, self._sorted_through = self._grid.keys[self._by_key], self.through[self._by_key]

    def _cover(self, path) -> None:
        self.cover(self._nodes[path])

    def cover(self, vertices) -> None:
        """Mark the nodes near the polyline ``vertices`` (m, 2) as covered: a lattice path or a refined curve."""
        self._batches.append(_dense(vertices, self._spacing / 2))

    def _tree(self, first: int) -> cKDTree:
        """A tree of the covered points of the batches from ``first`` on."""
        return cKDTree(np.vstack(self._batches[first:]))

    def _distances(self, nodes: np.ndarray, reach: float) -> np.ndarray:
        """The distances (k,) from the nodes ``nodes`` (k,) to the nearest covered point of the batches they were
        not measured against (inf beyond ``reach``, or where there is none): over those alone, and the nodes were
        farther than the separation from the rest, so a node is near a corridor where every point is measured."""
        total, measured = len(self._batches), self._measured[nodes]
        distance = np.full(len(nodes), np.inf)
        last = int(measured.max()) if len(nodes) else total
        recent = measured == last
        if last < total:
            distance[recent] = self._tree(last).query(self._nodes[nodes[recent]], distance_upper_bound=reach)[0]
        if not recent.all():
            early = 0 if self._early is None else self._early[0]
            if self._early is None or sum(map(len, self._batches[early:])) >= len(self._early[1].data):
                self._early = (total, self._tree(0))
            early, tree = self._early
            points = self._nodes[nodes[~recent]]
            found = tree.query(points, distance_upper_bound=reach)[0]
            if early < total:
                found = np.minimum(found, self._tree(early).query(points, distance_upper_bound=reach)[0])
            distance[~recent] = found
        self._measured[nodes] = total
        return distance

    def _uncovered(self, threshold: float) -> np.ndarray:
        """The open nodes whose best path through them costs at most ``threshold``, away from every corridor."""
        assert self._batches  # the best path is found first
        below = self._open[self.through[self._open] <= threshold]
        # Searched a hair past the separation, so that a node exactly at it is measured, not "far".
        distance = self._distances(below, self._separation * (1 + _SEARCH_ROUNDING))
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
        all cost at most the path's own cost: the ring they make encloses none of the nodes costlier than that
        (a hill, a wall, no-data or an obstacle between them would), whose keys (:class:`_RowIndex`) are ``high``
        (h,), sorted, so they are one corridor."""
        return not self._grid.encloses(np.vstack([self._nodes[path], shape[::-1]]), high)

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
            # The nodes costlier than the path (or that none reaches), by their keys in order.
            high = self._sorted_keys[~(self._sorted_through <= cost)]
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
    """Points along a polyline no farther than ``step`` apart: (k, 2), every vertex included (the inner ones
    twice, as both their segments' ends: a covered point's distance is the same)."""
    a, b = vertices[:-1], vertices[1:]
    return points_along(a, b, pieces_per_segment(a, b, step))[2]


def encloses(ring: np.ndarray, points: np.ndarray) -> bool:
    """Whether any of ``points`` (p, 2) lies inside the closed polygon ``ring`` (k, 2), by the even-odd rule
    (:meth:`_RowIndex.encloses`). Points on the ring itself count either way."""
    if not len(points):
        return False
    index = _RowIndex(points)
    return index.encloses(ring, np.sort(index.keys))


class _RowIndex:
    """Points (p, 2) by row and column: their distinct ordinates ``rows`` and abscissae ``columns``, and each
    point's ``key``, row x (columns + 1) + column, so that sorted keys run row by row, in x within a row."""

    def __init__(self, points: np.ndarray) -> None:
        self.rows, row = np.unique(points[:, 1], return_inverse=True)
        self.columns, column = np.unique(points[:, 0], return_inverse=True)
        self._width = len(self.columns) + 1
        self.keys = row.reshape(-1).astype(np.int64) * self._width + column.reshape(-1)

    def encloses(self, ring: np.ndarray, keys: np.ndarray) -> bool:
        """Whether any of the points with ``keys`` (h,), sorted, lies inside the closed polygon ``ring`` (k, 2), by
        the even-odd rule.

        A horizontal ray from a point crosses the ring's edges an odd number of times where it is inside: where
        the crossings of its row, sorted, are c0 <= c1 <= ..., where c(2i) <= x < c(2i+1) for some i. Each
        edge's rows are found by binary search (an edge crosses a row where exactly one of its ends lies at or
        below it: half-open, so a vertex on the row counts once), and the points in each such interval by binary
        search among ``keys``: O(k log k + r log h) for r crossings, whatever the number of points. Points on
        the ring itself count either way.
        """
        if not len(keys) or len(ring) < 3:
            return False
        origin = ring.min(axis=0)
        ring = ring - origin  # local coordinates, as the crossings are computed
        rows, columns = self.rows - origin[1], self.columns - origin[0]
        x1, y1 = ring[:, 0], ring[:, 1]
        x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
        first = np.searchsorted(rows, np.minimum(y1, y2), side="left")
        count = np.searchsorted(rows, np.maximum(y1, y2), side="left") - first
        if not count.any():
            return False
        edge = np.repeat(np.arange(len(ring)), count)
        row = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count) + first[edge]
        at = x1[edge] + (rows[row] - y1[edge]) / (y2[edge] - y1[edge]) * (x2[edge] - x1[edge])
        order = np.lexsort((at, row))  # each row's crossings in x; each row has an even number of them
        # The first column at or right of each crossing: a point of column q lies at or right of it where q >= that.
        column = np.searchsorted(columns, at[order], side="left")
        base = row[order] * self._width
        enter, leave = base[0::2] + column[0::2], base[1::2] + column[1::2]
        return bool(np.any(np.searchsorted(keys, leave, side="left") > np.searchsorted(keys, enter, side="left")))
