"""The paper's complete graph, searched without weighing most of its edges: lazy A* with exact pruning.

Every edge weight is at least the plane distance between its end points
(h >= I and the Gauss weights are positive), so the plane distance to the
goal is a consistent heuristic and most edges provably cannot lie on a
shortest path. The graph cost equals Dijkstra's on the full complete graph.
"""

from __future__ import annotations

import threading

import numpy as np

from .._threads import HoldsLock
from ..roadmap.graphs import symmetric_graph
from .astar import best_first
from .dijkstra import dijkstra

__all__ = ["EdgeCache", "CompleteWeigher", "astar_complete", "shortest_on_complete"]

# A path through the pilot's nodes bounds the optimum; it is loosened by far
# more than rounding, so that the optimum itself is never pruned.
_UPPER_SLACK = 1e-9


def weigh_oriented(cost, points: np.ndarray, node: int, others: np.ndarray) -> np.ndarray:
    """Weights of the edges ``node - others[e]``, each weighed from its lower id to its higher id.

    One orientation for every edge makes a weight the same float however it
    is reached (a Gauss sum of a reversed segment may differ in the last bit).
    Where a slope limit closes an edge one way (``cost.directed``), the weight
    is the one from ``node``.
    """
    low, high = np.minimum(others, node), np.maximum(others, node)
    if not cost.directed:
        return cost.weigh(points[low], points[high])
    upward, downward = cost.weigh_both(points[low], points[high])
    return np.where(others > node, upward, downward)


class CompleteWeigher:
    """The edge weights of one query's complete graph: the roadmap's nodes, then the query points.

    Parameters
    ----------
    points : (N, 2) float
    cost : SegmentCost
    cache : EdgeCache or None
        Kept weights between roadmap nodes, shared by the queries of one planner.
    """

    def __init__(self, points: np.ndarray, cost, cache: EdgeCache | None = None) -> None:
        self.points, self.cost, self.cache = points, cost, cache
        if cache is not None:
            cache.start_query()

    def weigh_from(self, node: int, others: np.ndarray) -> np.ndarray:
        """(E,) weights of the edges from ``node`` to ``others`` (E,)."""
        if self.cache is None:
            return weigh_oriented(self.cost, self.points, node, others)
        return self.cache.weigh_from(node, others, self.points)

    def weigh_pairs(self, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(E,) weights each of the edges ``i[e] -> j[e]`` and ``j[e] -> i[e]``, in one call (not cached).

        Each edge is weighed from its lower id to its higher, as :func:`weigh_oriented` does.
        """
        low, high = np.minimum(i, j), np.maximum(i, j)
        upward, downward = self.cost.weigh_both(self.points[low], self.points[high])
        if not self.cost.directed:
            return upward, upward
        rising = j > i
        return np.where(rising, upward, downward), np.where(rising, downward, upward)

    def subset(self, keep: np.ndarray) -> CompleteWeigher:
        """The same weights over ``points[keep]``, ids renumbered 0..len(keep)-1."""
        return _SubsetWeigher(self, keep)


class _SubsetWeigher(CompleteWeigher):
    def __init__(self, parent: CompleteWeigher, keep: np.ndarray) -> None:
        super().__init__(parent.points[keep], parent.cost)
        self.parent, self.keep = parent, keep

    def weigh_from(self, node, others):
        return self.parent.weigh_from(int(self.keep[node]), self.keep[others])

    def weigh_pairs(self, i, j):
        return self.parent.weigh_pairs(self.keep[i], self.keep[j])


class EdgeCache(HoldsLock):
    """Edge weights of the complete graph weighed by earlier queries, per expanded node.

    Weights between roadmap nodes do not depend on start and goal, so a
    :class:`~rmdijkstra.Planner` keeps them: a later query that expands the
    same node reuses them instead of calling the surface again. Every edge
    is weighed in one orientation (low id, high id), so a cached weight is
    the same float as a fresh one and results do not depend on the cache.
    A query only notes what it weighed (an append); the notes are sorted into
    the per-node tables when the next query starts, so a single query (``plan()``)
    pays next to nothing for the cache.

    Parameters
    ----------
    nodes : (n, 2) float
        The roadmap's nodes (ids 0..n-1); ids from n on are query points, never cached.
    cost : SegmentCost
    max_edges : int
        Most edges kept (16 bytes each); past it, new weights are computed but not kept.
    """

    def __init__(self, nodes: np.ndarray, cost, max_edges: int) -> None:
        self.nodes = nodes
        self.cost = cost
        self.max_edges = int(max_edges)
        self.size = 0
        # node -> (sorted ids, weights): one dict, replaced whole, so a reader never sees half of an update.
        self._table: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._noted: list[tuple[int, np.ndarray, np.ndarray]] = []
        self._noted_size = 0
        self._lock = threading.Lock()  # two threads may query one planner at once

    def weigh_from(self, node: int, others: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Weights of the edges from ``node`` to each of ``others`` (sorted ids), ids into ``points``.

        ``points`` is the query's node array: the roadmap's nodes, then the
        query points. Roadmap-to-roadmap weights come from the cache where it
        has them.
        """
        entry = self._table.get(node)
        if entry is None:
            weights = weigh_oriented(self.cost, points, node, others)
            self._note(node, others, weights)
            return weights
        cached_ids, cached_weights = entry
        at = np.minimum(np.searchsorted(cached_ids, others), len(cached_ids) - 1)
        hit = cached_ids[at] == others
        if hit.all():
            return cached_weights[at]
        weights = np.empty(len(others))
        weights[hit] = cached_weights[at[hit]]
        fresh = others[~hit]
        weights[~hit] = weigh_oriented(self.cost, points, node, fresh)
        self._note(node, fresh, weights[~hit])
        return weights

    def _note(self, node: int, ids: np.ndarray, weights: np.ndarray) -> None:
        """Note the weights of edges from ``node`` to ``ids`` (sorted), for the next query.

        Query points are not kept.
        """
        n = len(self.nodes)
        if not self.max_edges or node >= n or not len(ids) or ids[0] >= n:
            return
        with self._lock:
            if self.size + self._noted_size + len(ids) <= self.max_edges:
                self._noted.append((node, ids, weights))
                self._noted_size += len(ids)

    def start_query(self) -> None:
        """Merge what earlier queries noted into the tables of the nodes they expanded.

        Only those nodes' tables are rebuilt (duplicates and query points
        dropped), so the work and the memory of a merge are those of the notes,
        not of everything kept so far.
        """
        with self._lock:
            if not self._noted:
                return
            noted, self._noted, self._noted_size = self._noted, [], 0
            n = len(self.nodes)
            tails = np.concatenate([np.full(len(ids), node) for node, ids, _ in noted])
            heads = np.concatenate([ids for _, ids, _ in noted])
            weights = np.concatenate([w for _, _, w in noted])
            keep = heads < n
            tails, heads, weights = tails[keep], heads[keep], weights[keep]
            order = np.argsort(tails, kind="stable")
            tails, heads, weights = tails[order], heads[order], weights[order]
            starts = np.flatnonzero(np.r_[True, tails[1:] != tails[:-1]]) if len(tails) else np.empty(0, np.intp)
            ends = np.r_[starts[1:], len(tails)]
            table = dict(self._table)
            for a, b in zip(starts, ends):  # a loop over the nodes expanded, not over edges
                node = int(tails[a])
                ids, values = heads[a:b], weights[a:b]
                if node in table:
                    ids, values = np.r_[table[node][0], ids], np.r_[table[node][1], values]
                ids, first = np.unique(ids, return_index=True)
                self.size += len(ids) - (len(table[node][0]) if node in table else 0)
                table[node] = (ids, values[first])
            self._table = table  # one assignment publishes it: a reader sees the old table or the new


def astar_complete(weigher: CompleteWeigher, source: int, target: int, upper: float = np.inf):
    """A* on the implicit complete graph over ``points``, weighing edges only when needed.

    Gives the shortest path cost of the complete graph for any weights that
    are at least the cost's ``lower_bound`` (the plane distance, shrunk by
    rounding's slack, for every cost here), which is then a consistent
    heuristic. Writing b(u, v) for the bound, an edge (u, v) is weighed only
    when u is expanded and

    - ``cost(u) + b(u, v) < cost(v)``: its weight might improve v, and
    - ``cost(u) + b(u, v) + b(v, target) <= upper``: a path through it might
      beat a known path of cost ``upper``.

    Edges failing either test cannot change the answer, so the cost equals
    Dijkstra's on the full complete graph (the paper's Algorithm 3).

    Parameters
    ----------
    weigher : CompleteWeigher
        The nodes and their edge weights.
    source, target : int
        Node ids.
    upper : float
        Cost of some known source-target path (inf if none is known).

    Returns
    -------
    cost : float
        Shortest path cost (inf only when ``upper`` is below the true cost).
    path : (m,) int or None
    weighed : int
        Number of edges weighed (or taken from a cache).
    """
    points, bound = weigher.points, weigher.cost.lower_bound
    heuristic = bound(points, points[target])
    limit = upper * (1.0 + _UPPER_SLACK)
    weighed = 0

    def edges(node, cost, closed):
        nonlocal weighed
        reach = cost[node] + bound(points, points[node])
        candidates = np.flatnonzero(~closed & (reach < cost) & (reach + heuristic <= limit))
        weighed += candidates.size
        return candidates, weigher.weigh_from(node, candidates)

    cost, path, _ = best_first(len(points), source, target, heuristic, edges)
    return cost, path, weighed


# The lazy search needs the cost of some real start-goal path, as close to the
# optimum as is cheap. Up to this many nodes it comes from a k-nearest graph
# plus the direct edge; above, from the same search on every 4th node.
_PILOT_NODES = 200
_PILOT_K = 12
_PILOT_STRIDE = 4


def _pilot_cost(weigher: CompleteWeigher, source: int, target: int, neighbours) -> float:
    """The cost of a real source-target path of the complete graph, near its optimum."""
    points = weigher.points
    n = len(points)
    if n <= _PILOT_NODES:
        i, j = neighbours(points, min(_PILOT_K, n - 1))
        direct = min(source, target) * n + max(source, target)
        key = np.union1d(i.astype(np.int64) * n + j, [direct])
        i, j = (key // n).astype(np.int32), (key % n).astype(np.int32)
        return dijkstra(symmetric_graph(n, i, j, *weigher.weigh_pairs(i, j)), source, target)[0]
    # A path through a subset of the nodes is a path of the complete graph,
    # and the subset's optimum is close to the whole set's.
    others = np.setdiff1d(np.arange(n), [source, target])[::_PILOT_STRIDE]
    subset = weigher.subset(np.r_[others, source, target])
    s, t = len(others), len(others) + 1
    return astar_complete(subset, s, t, _pilot_cost(subset, s, t, neighbours))[0]


def shortest_on_complete(weigher: CompleteWeigher, source: int, target: int, neighbours):
    """Shortest path of the complete graph, weighing few edges.

    :func:`astar_complete` bounded by a pilot path's cost; the same
    requirements on the weights and the same guarantee.

    Parameters
    ----------
    weigher : CompleteWeigher
    source, target : int
    neighbours : callable
        ``neighbours(points, k)`` returns the edges ``(i, j)`` of the k-nearest
        graph over ``points``, for the pilot on small node sets (the roadmap's
        :func:`~rmdijkstra.roadmap.graphs.knn_pairs`).

    Returns
    -------
    cost : float
    path : (m,) int or None
    weighed : int
        Edges weighed by the final search (the pilot's are not counted).
    """
    return astar_complete(weigher, source, target, _pilot_cost(weigher, source, target, neighbours))
