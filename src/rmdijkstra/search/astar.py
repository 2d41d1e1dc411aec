"""A* search with a per-node heuristic, on an explicit graph; and the best-first core it shares with the lazy search."""

from __future__ import annotations

import heapq
from itertools import count

import numpy as np
import scipy.sparse as sp

from .dijkstra import path_from_predecessors

__all__ = ["astar", "best_first"]


def best_first(n: int, source: int, target: int, heuristic: np.ndarray, edges):
    """A* core shared by :func:`astar` and :func:`~rmdijkstra.search.complete.astar_complete`.

    ``edges(node, cost, closed)`` returns the ids and weights of the edges
    from ``node`` worth relaxing. The relaxation is vectorised; the priority
    queue, as in networkx's ``astar_path``, is a binary heap whose entries
    carry a counter so that equal priorities never compare nodes.

    Returns the cost, the path (None if unreachable) and the number of nodes expanded.
    """
    cost = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.intp)
    closed = np.zeros(n, dtype=bool)
    cost[source] = 0.0
    tie = count()
    queue = [(float(heuristic[source]), next(tie), source)]
    expanded = 0
    while queue:
        _, _, node = heapq.heappop(queue)
        if closed[node]:
            continue  # a stale entry: the node was reached more cheaply before
        if node == target:
            return float(cost[target]), path_from_predecessors(parent, source, target), expanded
        closed[node] = True
        expanded += 1
        neighbours, weights = edges(node, cost, closed)
        through = cost[node] + weights
        better = (through < cost[neighbours]) & ~closed[neighbours]
        improved, new_cost = neighbours[better], through[better]
        cost[improved] = new_cost
        parent[improved] = node
        for priority, neighbour in zip((new_cost + heuristic[improved]).tolist(), improved.tolist()):
            heapq.heappush(queue, (priority, next(tie), neighbour))
    return np.inf, None, expanded


def astar(graph: sp.csr_array, source: int, target: int, heuristic: np.ndarray):
    """A* search with a per-node heuristic; ties broken by insertion order.

    With a consistent heuristic (``h(u) <= w(u, v) + h(v)`` on every edge and
    ``h(target) = 0``, as the straight 3-D distance to the goal is for chord
    weights) no expanded node is ever reached more cheaply later, and the
    result is a shortest path: its cost equals Dijkstra's on the same graph.

    Parameters
    ----------
    graph : (N, N) sparse
        Both directions of every edge.
    source, target : int
        Node ids.
    heuristic : (N,) float
        Consistent lower bound of the cost from every node to ``target``.

    Returns
    -------
    cost : float
        Shortest path cost, ``inf`` if ``target`` is unreachable.
    path : (m,) int or None
        Node ids from ``source`` to ``target``; None if unreachable.
    expanded : int
        Number of nodes taken off the queue and expanded.
    """
    indptr, indices, data = graph.indptr, graph.indices, graph.data

    def edges(node, cost, closed):
        return indices[indptr[node] : indptr[node + 1]], data[indptr[node] : indptr[node + 1]]

    return best_first(graph.shape[0], source, target, heuristic, edges)
