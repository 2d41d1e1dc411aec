"""Dijkstra's shortest paths by ``scipy.sparse.csgraph``: one-to-one (the paper's Algorithm 3) and one-to-all.

Graphs are CSR arrays holding both directions of every edge
(:func:`~rmdijkstra.roadmap.graphs.symmetric_graph`), searched as directed graphs.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra as _csgraph_dijkstra

__all__ = ["dijkstra", "dijkstra_all", "path_from_predecessors"]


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
    dist, predecessors = _csgraph_dijkstra(graph, directed=True, indices=source, return_predecessors=True,
                                           limit=limit)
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
        Predecessor on a shortest path (-9999 at the sources and unreached nodes).
    nearest : (N,) int
        The source each node's distance is from (-9999 where unreached).
    """
    dist, predecessors, nearest = _csgraph_dijkstra(graph, directed=True, indices=np.asarray(sources),
                                                    return_predecessors=True, min_only=True)
    return dist, predecessors, nearest
