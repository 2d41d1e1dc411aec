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
        self._covered: cKDTree | None = None
        # Nodes not yet within the separation of a corridor found (a node once covered stays covered).
        self._open = np.flatnonzero(np.isfinite(self.through))
        self.found: list[tuple[float, np.ndarray]] = []

    def _cover(self, path) -> None:
        self.cover(self._nodes[path])

    def cover(self, vertices) -> None:
        """Mark the nodes near the polyline ``vertices`` (m, 2) as covered: a lattice path or a refined curve."""
        dense = _dense(vertices, self._spacing / 2)
        self._covered = cKDTree(dense if self._covered is None else np.vstack([self._covered.data, dense]))

    def _uncovered(self, threshold: float) -> np.ndarray:
        """The open nodes whose best path through them costs at most ``threshold``, away from every corridor."""
        assert self._covered is not None  # the best path is found first
        below = self._open[self.through[self._open] <= threshold]
        # Searched a hair past the separation, so that a node exactly at it is measured, not "far".
        distance = self._covered.query(
            self._nodes[below], distance_upper_bound=self._separation * (1 + _SEARCH_ROUNDING)
        )[0]
        near = below[distance <= self._separation]
        self._open = np.setdiff1d(self._open, near, assume_unique=True)
        return below[distance > self._separation]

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

    def _deformable(self, path, shape, threshold: float) -> bool:
        """Whether the lattice ``path`` slides onto the curve ``shape`` (k, 2), from start to goal, over nodes that
        all cost at most ``threshold`` (the path's own cost): the ring they make encloses none that costs more (a
        hill, a wall, no-data or an obstacle between them would), so they are one corridor."""
        from matplotlib.path import Path  # a dependency; imported here, where it is needed

        ring = np.vstack([self._nodes[path], shape[::-1]])
        low, high = ring.min(axis=0), ring.max(axis=0)
        points = self._nodes[self._high(threshold)]
        inside_box = np.all((points >= low) & (points <= high), axis=1)
        return not Path(ring).contains_points(points[inside_box]).any()

    def _high(self, threshold: float) -> np.ndarray:
        """The nodes whose best path through them costs more than ``threshold`` (or that none reaches)."""
        return np.flatnonzero(~(self.through <= threshold))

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
            # One corridor where the path slides onto a curve without rising above its own cost (a mountain pass
            # between them is costlier than both): with the looser threshold, two valleys 0.05 % apart merged.
            if not any(self._deformable(path, shape, float(self.through[via])) for shape in shapes):
                self.found.append((float(self.through[via]), path))
                return float(self.through[via]), path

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
