"""Shortest paths on the graphs of :mod:`rmdijkstra.graph`: Dijkstra and A*.

Both take an undirected graph stored as an upper-triangle CSR array and
return the cost and the node ids of a shortest path.
"""

from __future__ import annotations

import heapq
from itertools import count

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra as _csgraph_dijkstra

__all__ = ["dijkstra", "astar", "path_from_predecessors"]


def path_from_predecessors(predecessors: np.ndarray, source: int, target: int) -> np.ndarray:
    """Node ids from ``source`` to ``target`` by following ``predecessors`` back from ``target``.

    Parameters
    ----------
    predecessors : (N,) int
        Predecessor of every node (negative where none), as csgraph returns them.

    Returns
    -------
    path : (m,) int
        ``path[0] == source`` and ``path[-1] == target``.
    """
    path = [target]
    while path[-1] != source:
        path.append(int(predecessors[path[-1]]))
    return np.asarray(path[::-1], dtype=np.intp)


def dijkstra(graph: sp.csr_array, source: int, target: int, limit: float = np.inf):
    """Dijkstra's shortest path (the paper's Algorithm 3), by ``scipy.sparse.csgraph``.

    Parameters
    ----------
    graph : (N, N) sparse
        Undirected graph, each edge stored once.
    source, target : int
        Node ids.
    limit : float
        Stop exploring past this cost (an upper bound on the answer saves work).

    Returns
    -------
    cost : float
        Shortest path cost, ``inf`` if ``target`` is unreachable.
    path : (m,) int or None
        Node ids from ``source`` to ``target``; None if unreachable.
    """
    dist, predecessors = _csgraph_dijkstra(
        graph, directed=False, indices=source, return_predecessors=True, limit=limit
    )
    cost = float(dist[target])
    if not np.isfinite(cost):
        return np.inf, None
    return cost, path_from_predecessors(predecessors, source, target)


def _best_first(n: int, source: int, target: int, heuristic: np.ndarray, edges):
    """A* core shared by :func:`astar` and :func:`astar_complete`.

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
    result is a shortest path: its cost equals :func:`dijkstra`'s on the same
    graph.

    Parameters
    ----------
    graph : (N, N) sparse
        Undirected graph, each edge stored once.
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
    # Both directions of every stored edge. Not graph + graph.T: sparse addition
    # drops explicit zeros, the edges between coincident nodes.
    coo = graph.tocoo()
    rows, cols = np.concatenate([coo.row, coo.col]), np.concatenate([coo.col, coo.row])
    symmetric = sp.csr_array((np.concatenate([coo.data, coo.data]), (rows, cols)), shape=graph.shape)
    indptr, indices, data = symmetric.indptr, symmetric.indices, symmetric.data

    def edges(node, cost, closed):
        return indices[indptr[node] : indptr[node + 1]], data[indptr[node] : indptr[node + 1]]

    return _best_first(graph.shape[0], source, target, heuristic, edges)


def astar_complete(nodes: np.ndarray, weigh, source: int, target: int, upper: float = np.inf):
    """A* on the implicit complete graph over ``nodes``, weighing edges only when needed.

    Gives the shortest path cost of the complete graph whose edge (i, j) has
    weight ``weigh(i, j)``, for any weights that are at least the plane
    distance ``|nodes[i] - nodes[j]|`` (true of surface lengths and of their
    Gauss-Legendre estimates, since h >= I and the Gauss weights are
    positive). The plane distance to ``target`` is then a consistent
    heuristic, and an edge (u, v) is weighed only when u is expanded and

    - ``cost(u) + |u - v| < cost(v)``: its weight might improve v, and
    - ``cost(u) + |u - v| + |v - target| <= upper``: a path through it might
      beat a known path of cost ``upper``.

    Edges failing either test cannot change the answer, so the cost equals
    Dijkstra's on the full complete graph (the paper's Algorithm 3).

    Parameters
    ----------
    nodes : (N, 2) float
    weigh : callable
        ``weigh(i, j)`` for int arrays ``i < j`` of shape (E,) returns the (E,) weights.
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
        Number of edges weighed.
    """
    # Plane distances and Gauss sums are exact only to a few ulps, so each bound
    # is loosened by far more than that: weighing an edge more is always safe.
    slack = 1.0 - 1e-12
    heuristic = slack * np.hypot(*(nodes - nodes[target]).T)
    limit = upper * (1.0 + 1e-9)
    weighed = 0

    def edges(node, cost, closed):
        nonlocal weighed
        reach = cost[node] + slack * np.hypot(*(nodes - nodes[node]).T)
        candidates = np.flatnonzero(~closed & (reach < cost) & (reach + heuristic <= limit))
        weighed += candidates.size
        # Weigh each edge in the orientation (low id, high id), as a full graph does.
        return candidates, weigh(np.minimum(candidates, node), np.maximum(candidates, node))

    cost, path, _ = _best_first(len(nodes), source, target, heuristic, edges)
    return cost, path, weighed


# The lazy search needs the cost of some real start-goal path, as close to the
# optimum as is cheap. Up to this many nodes it comes from a k-nearest graph
# plus the direct edge; above, from the same search on every 4th node.
_PILOT_NODES = 200
_PILOT_K = 12
_PILOT_STRIDE = 4


def _pilot_cost(nodes: np.ndarray, weigh, source: int, target: int) -> float:
    """The cost of a real source-target path of the complete graph over ``nodes``, near its optimum."""
    from .graph import edge_graph, knn_pairs

    n = len(nodes)
    if n <= _PILOT_NODES:
        i, j = knn_pairs(nodes, min(_PILOT_K, n - 1))
        direct = min(source, target) * n + max(source, target)
        key = np.union1d(i.astype(np.int64) * n + j, [direct])
        i, j = (key // n).astype(np.int32), (key % n).astype(np.int32)
        return dijkstra(edge_graph(n, i, j, weigh(i, j)), source, target)[0]
    # A path through a subset of the nodes is a path of the complete graph,
    # and the subset's optimum is close to the whole set's.
    others = np.setdiff1d(np.arange(n), [source, target])[::_PILOT_STRIDE]
    keep = np.r_[source, others, target]

    def weigh_subset(i, j):
        return weigh(keep[i], keep[j])

    last = len(keep) - 1
    upper = _pilot_cost(nodes[keep], weigh_subset, 0, last)
    return astar_complete(nodes[keep], weigh_subset, 0, last, upper)[0]


def shortest_on_complete(nodes: np.ndarray, weigh, source: int, target: int):
    """Shortest path of the complete graph over ``nodes``, weighing few edges.

    :func:`astar_complete` bounded by a pilot path's cost; the same
    requirements on ``weigh`` and the same guarantee.

    Returns
    -------
    cost : float
    path : (m,) int
    weighed : int
        Edges weighed by the final search (the pilot's are not counted).
    """
    return astar_complete(nodes, weigh, source, target, _pilot_cost(nodes, weigh, source, target))
