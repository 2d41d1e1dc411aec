"""The roadmap: nodes and the edges between them, built once; queries connect their points to it.

As in PRM, a roadmap is built once from the region (samples or a lattice)
and answers many queries: each query point (a start, a goal, a point where
a distance field is read) is joined to the roadmap by the roadmap's own
rule, and the search runs on the roadmap plus those few edges.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import chain

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from ..costs import SegmentCost, plane_distance
from .graphs import complete_pairs, knn_pairs, lattice_pairs, radius_pairs, stencil_reach, symmetric_graph

__all__ = ["Roadmap", "Connections", "build_roadmap"]


@dataclass(frozen=True, eq=False)
class Connections:
    """Edges joining query points to a roadmap.

    Attributes
    ----------
    point : (C,) int
        Which query point each edge starts at (an index into the points given).
    node : (C,) int
        The roadmap node it ends at.
    weight : (C,) float
        Its weight, weighed from the query point to the node.
    """

    point: np.ndarray
    node: np.ndarray
    weight: np.ndarray


@dataclass(eq=False)
class Roadmap:
    """Nodes, their edges and the rule that connects a query point.

    Attributes
    ----------
    nodes : (n, 2) float
        The roadmap's nodes: samples, or a lattice's grid points.
    graph : {"complete", "knn", "radius", "lattice"}
        The connection rule.
    cost : SegmentCost
        How every edge, the query's too, is weighed.
    adjacency : (n, n) scipy.sparse.csr_array or None
        Both directions of every edge; None for the complete graph, which
        is searched implicitly.
    k : int or None
        ``knn``: neighbours per node.
    radius : float or None
        ``radius``: the connection radius; ``lattice``: the longest stencil
        step, within which a query point joins grid nodes.
    """

    nodes: np.ndarray
    graph: str
    cost: SegmentCost
    adjacency: sp.csr_array | None = None
    k: int | None = None
    radius: float | None = None
    _tree: cKDTree | None = field(default=None, repr=False)
    _kth: np.ndarray | None = field(default=None, repr=False)

    @property
    def edges(self) -> int:
        """Edges between roadmap nodes (each counted once); the complete graph's all n(n - 1)/2."""
        if self.adjacency is None:
            n = len(self.nodes)
            return n * (n - 1) // 2
        return int(self.adjacency.nnz // 2)

    def connect(self, points: np.ndarray) -> Connections:
        """Join query points to the roadmap by its rule.

        - ``complete``: to every node.
        - ``knn``: to its k nearest nodes, and to every node that would take
          the point among its own k nearest (the roadmap's rule is symmetric).
        - ``radius``: to every node within the radius.
        - ``lattice``: to every grid node within the stencil's longest step.

        Parameters
        ----------
        points : (m, 2) float

        Returns
        -------
        Connections
        """
        n = len(self.nodes)
        m = len(points)
        if n == 0:
            point = node = np.empty(0, dtype=np.intp)
        elif self.graph == "complete":
            point, node = np.repeat(np.arange(m), n), np.tile(np.arange(n), m)
        elif self.graph == "knn":
            k = min(max(self.k, 1), n)
            _, nearest = self._tree.query(points, k=k)
            nearest = np.asarray(nearest).reshape(m, k)
            forward_point, forward_node = np.repeat(np.arange(m), k), nearest.reshape(-1)
            # Reverse neighbours: nodes whose k-th neighbour is no nearer than the point.
            ball_point, ball_node = self._within(points, float(np.max(self._kth)))
            within = plane_distance(points[ball_point], self.nodes[ball_node]) <= self._kth[ball_node]
            key = np.unique(np.r_[forward_point * n + forward_node, ball_point[within] * n + ball_node[within]])
            point, node = key // n, key % n
        else:
            point, node = self._within(points, self.radius)
        point, node = point.astype(np.intp), node.astype(np.intp)
        return Connections(point, node, self.cost.weigh(points[point], self.nodes[node]))

    def _within(self, points: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Pairs (point id, node id) at most ``radius`` apart, flattened from the k-d tree's lists."""
        near = self._tree.query_ball_point(points, radius)
        counts = np.fromiter(map(len, near), dtype=np.intp, count=len(points))
        nodes = np.fromiter(chain.from_iterable(near), dtype=np.intp, count=int(counts.sum()))
        return np.repeat(np.arange(len(points)), counts), nodes

    def joins(self, a: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Whether the rule joins the query point ``a`` directly to each of ``points`` (a start to goals).

        ``complete``: always; ``radius``: within the radius; ``knn``: when one
        is among the other's k nearest of the roadmap and the other (always,
        on a roadmap of fewer than k nodes); ``lattice``: never (query points
        join grid nodes only). On an empty roadmap, always: start and goal
        are then the only nodes.

        Parameters
        ----------
        a : (2,) float
        points : (m, 2) float

        Returns
        -------
        joined : (m,) bool
        """
        n, m = len(self.nodes), len(points)
        if self.graph == "complete" or n == 0:
            return np.ones(m, dtype=bool)
        if self.graph == "lattice":
            return np.zeros(m, dtype=bool)
        distance = plane_distance(points, a)
        if self.graph == "radius":
            return distance <= self.radius
        if n < self.k:
            return np.ones(m, dtype=bool)
        kth = np.asarray(self._tree.query(np.vstack([a, points]), k=self.k)[0]).reshape(m + 1, -1)[:, -1]
        return (distance <= kth[0]) | (distance <= kth[1:])

    def with_points(self, count: int, connections: Connections, direct=()) -> sp.csr_array:
        """The roadmap plus query points as new nodes n, n+1, ...: both directions of every edge.

        Parameters
        ----------
        count : int
            Number of query points, m.
        connections : Connections
            Edges from the query points (ids 0..m-1, nodes n..n+m-1) to the roadmap.
        direct : sequence of (int, int, float)
            Edges between query points: ``(p, q, weight)``.

        Returns
        -------
        graph : (n + m, n + m) csr_array
        """
        adjacency = self.adjacency
        n = len(self.nodes)
        m = count
        # Entries that roadmap rows gain, appended at the end of each row.
        order = np.lexsort((connections.point, connections.node))
        rows, cols, weights = connections.node[order], connections.point[order] + n, connections.weight[order]
        at = adjacency.indptr[rows + 1]
        indices = np.insert(adjacency.indices.astype(np.intp), at, cols)
        data = np.insert(adjacency.data, at, weights)
        indptr = adjacency.indptr.astype(np.intp).copy()
        indptr[1:] += np.cumsum(np.bincount(rows, minlength=n))
        # The query points' own rows.
        extra_rows = np.r_[connections.point, [p for p, _, _ in direct], [q for _, q, _ in direct]].astype(np.intp)
        extra_cols = np.r_[connections.node, [n + q for _, q, _ in direct], [n + p for p, _, _ in direct]]
        extra_w = np.r_[connections.weight, [w for _, _, w in direct], [w for _, _, w in direct]]
        order = np.lexsort((extra_cols, extra_rows))
        counts = np.bincount(extra_rows, minlength=m)
        indptr = np.r_[indptr, indptr[-1] + np.cumsum(counts)]
        indices = np.r_[indices, extra_cols[order].astype(np.intp)]
        data = np.r_[data, extra_w[order]]
        return sp.csr_array((data, indices, indptr), shape=(n + m, n + m))


def build_roadmap(nodes: np.ndarray, graph: str, cost: SegmentCost, *, k: int | None = None,
                  radius: float | None = None, resolution: int | None = None, stencil: int | None = None,
                  bounds=None, adjacency_needed: bool = True) -> Roadmap:
    """Join ``nodes`` by ``graph``'s rule and weigh every edge with ``cost`` in one call.

    Parameters
    ----------
    nodes : (n, 2) float
        Samples, or for ``lattice`` the grid of :func:`~rmdijkstra.roadmap.graphs.lattice_points`.
    graph : {"complete", "knn", "radius", "lattice"}
    cost : SegmentCost
    k, radius : knn's and radius's parameters.
    resolution, stencil, bounds : the lattice's.
    adjacency_needed : bool
        ``complete`` only: False leaves the graph implicit (for the pruned search).

    Returns
    -------
    Roadmap
    """
    if graph == "complete" and adjacency_needed is False:
        return Roadmap(nodes, graph, cost)
    n = len(nodes)
    tree = cKDTree(nodes) if n else None
    kth = None
    if graph == "complete":
        i, j = complete_pairs(n)
    elif graph == "knn":
        # A roadmap of n nodes joins each to at most n - 1 others; k counts a query's nodes too.
        within = min(k, max(n - 1, 0))
        i, j = knn_pairs(nodes, within) if within else (np.empty(0, np.int32), np.empty(0, np.int32))
        if n:
            distances = tree.query(nodes, k=within + 1)[0]
            # Where the roadmap has no k-th neighbour, every query point is among a node's k nearest.
            kth = np.asarray(distances).reshape(n, within + 1)[:, -1] if within == k else np.full(n, np.inf)
    elif graph == "radius":
        i, j = radius_pairs(nodes, radius)
    else:
        i, j = lattice_pairs(resolution, stencil)
        radius = stencil_reach(bounds, resolution, stencil)
    weights = cost.weigh(nodes[i], nodes[j])
    adjacency = symmetric_graph(len(nodes), i, j, weights)
    return Roadmap(nodes, graph, cost, adjacency, k=k, radius=radius, _tree=tree, _kth=kth)
