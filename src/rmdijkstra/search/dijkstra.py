"""Dijkstra's shortest paths by ``scipy.sparse.csgraph``: one-to-one (the paper's Algorithm 3) and one-to-all.

Graphs are CSR arrays holding both directions of every edge
(:func:`~rmdijkstra.roadmap.graphs.symmetric_graph`), searched as directed graphs: entry ``[u, v]`` is the
weight from ``u`` to ``v``, which a direction-dependent cost may make differ from ``[v, u]``
(:class:`~rmdijkstra.costs.SegmentCost`). This module is the only one that calls csgraph's searches, and the
only one that knows its "no node" sentinel, -9999: every function here returns :data:`NO_NODE` (-1) instead.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra as _csgraph_dijkstra

__all__ = ["dijkstra", "dijkstra_all", "dijkstra_from", "dijkstra_both_ways", "path_from_predecessors", "NO_NODE"]

#: "No predecessor" (a source, an unreached node) and "no source" (unreached), as this package returns them.
NO_NODE = -1
# What csgraph returns for the same: translated to NO_NODE here, and nowhere else.
_CSGRAPH_NO_NODE = -9999


def _translated(ids: np.ndarray) -> np.ndarray:
    """Csgraph's node ids with its sentinel (-9999) replaced by :data:`NO_NODE`."""
    return np.where(ids == _CSGRAPH_NO_NODE, NO_NODE, ids)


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
    while path[-1] != source:  # a walk along one path, not a loop over edges
        path.append(int(predecessors[path[-1]]))
    return np.asarray(path[::-1], dtype=np.intp)


def dijkstra(graph: sp.csr_array, source: int, target: int, limit: float = np.inf):
    """Dijkstra's shortest path from ``source`` to ``target``.

    Parameters
    ----------
    graph : (N, N) sparse
        Both directions of every edge.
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
    dist, predecessors = _csgraph_dijkstra(graph, directed=True, indices=source, return_predecessors=True, limit=limit)
    cost = float(dist[target])
    if not np.isfinite(cost):
        return np.inf, None
    return cost, path_from_predecessors(predecessors, source, target)


def dijkstra_all(graph: sp.csr_array, sources) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distances from the nearest of ``sources`` to every node.

    Parameters
    ----------
    graph : (N, N) sparse
        Both directions of every edge.
    sources : (s,) int
        Node ids; each node's distance is to the nearest of them.

    Returns
    -------
    dist : (N,) float
        ``inf`` where no source reaches.
    predecessors : (N,) int
        Predecessor on a shortest path (:data:`NO_NODE`, -1, at the sources and unreached nodes).
    nearest : (N,) int
        The source each node's distance is from (:data:`NO_NODE`, -1, where unreached).
    """
    dist, predecessors, nearest = _csgraph_dijkstra(
        graph, directed=True, indices=np.asarray(sources), return_predecessors=True, min_only=True
    )
    return dist, _translated(predecessors), _translated(nearest)


def dijkstra_from(graph: sp.csr_array, sources) -> tuple[np.ndarray, np.ndarray]:
    """Distances and shortest-path trees from each of ``sources`` on its own (not the nearest: one row each).

    The geodesic's corridor search (:mod:`rmdijkstra.geodesic.corridors`) runs it from the start and from the
    goal; a node's best path through it then costs the sum of its two distances. On a directed graph the
    goal's row holds distances *from* the goal: pass the transposed graph for distances *to* it.

    Parameters
    ----------
    graph : (N, N) sparse
        Both directions of every edge.
    sources : (s,) int
        Node ids.

    Returns
    -------
    dist : (s, N) float
        ``dist[r, v]``: the cost from ``sources[r]`` to ``v``, ``inf`` where it does not reach.
    predecessors : (s, N) int
        ``predecessors[r]``: the shortest-path tree from ``sources[r]`` (:data:`NO_NODE` at its root and
        where it does not reach), for :func:`path_from_predecessors`.
    """
    dist, predecessors = _csgraph_dijkstra(graph, directed=True, indices=np.asarray(sources), return_predecessors=True)
    return dist, _translated(predecessors)


def dijkstra_both_ways(graph: sp.csr_array, source: int, target: int, directed: bool = False):
    """Costs from ``source`` to every node and from every node to ``target``, with both shortest-path trees.

    A node ``v``'s best ``source``-``target`` path through it costs ``dist[0, v] + dist[1, v]``; it is
    ``path_from_predecessors(predecessors[0], source, v)`` followed by
    ``path_from_predecessors(predecessors[1], target, v)[::-1]``.

    Parameters
    ----------
    graph : (N, N) sparse
        Both directions of every edge.
    source, target : int
        Node ids.
    directed : bool
        Whether some edge weighs differently each way. Then the costs to ``target`` are searched on the
        reversed graph (its transpose); otherwise both rows come from one search of ``graph``.

    Returns
    -------
    dist : (2, N) float
        Costs from ``source`` (row 0) and to ``target`` (row 1), ``inf`` where there is no path.
    predecessors : (2, N) int
        Row 0: each node's predecessor on its path from ``source``; row 1: its successor on its path to
        ``target``; :data:`NO_NODE` at the roots and where there is no path.
    """
    if not directed:
        return dijkstra_from(graph, [source, target])
    ahead, ahead_predecessors = dijkstra_from(graph, [source])
    back, back_predecessors = dijkstra_from(sp.csr_array(graph.T), [target])
    return np.vstack([ahead, back]), np.vstack([ahead_predecessors, back_predecessors])
