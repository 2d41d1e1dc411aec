"""The roadmap: nodes and the edges between them, built once; queries connect their points to it.

As in PRM, a roadmap is built once from the region (samples or a lattice)
and answers many queries: each query point (a start, a goal, a point where
a distance field is read) is joined to the roadmap by the roadmap's own
rule, and the search runs on the roadmap plus those few edges.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import chain

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from ..costs import WEIGH_CHUNK, SegmentCost, plane_distance
from ..errors import InvalidValueError
from ..surfaces.check import singular_nodes
from .graphs import (
    GRAPH_KINDS,
    Progress,
    complete_pairs,
    compressed_graph,
    grid_reach,
    knn_pairs,
    lattice_pairs,
    radius_pairs,
    stencil_reach,
    symmetric_graph,
    symmetric_layout,
)
from .helpers import HelperThreads

__all__ = ["Roadmap", "Connections", "RoadmapRule", "ROADMAP_RULES", "build_roadmap", "weigh_pairs", "WEIGH_STAGE"]

#: The weighing's stage name in progress reports (the k-NN query's is :data:`~rmdijkstra.roadmap.graphs.KNN_STAGE`).
WEIGH_STAGE = "weighing edges"

# Up to this many query points, reverse k-nearest neighbours come from one ball around each point.
_FEW_POINTS = 8
# query_ball_point needs finite radii; a node with fewer than k neighbours takes every point.
_FAR = 1e300
# Relative widening of the k-d tree's balls, far above its rounding; the exact test follows.
_BALL_SLACK = 1e-9


def _widened(radius):
    """A k-d tree ball radius a hair wider than ``radius``, so that rounding never drops a point exactly on it."""
    return radius * (1.0 + _BALL_SLACK) + _BALL_SLACK


def _flatten(lists, count: int) -> tuple[np.ndarray, np.ndarray]:
    """The k-d tree's per-query lists of ids as pairs (query id, id): two (P,) int arrays."""
    lengths = np.fromiter(map(len, lists), dtype=np.intp, count=count)
    ids = np.fromiter(chain.from_iterable(lists), dtype=np.intp, count=int(lengths.sum()))
    return np.repeat(np.arange(count), lengths), ids


def _every_pair(s: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Every pair (source id, point id) of ``s`` sources and ``m`` points, by source: two (s m,) int arrays."""
    return np.repeat(np.arange(s), m), np.tile(np.arange(m), s)


def _pairs_within(sources: np.ndarray, points: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (source id, point id) within a hair more than ``reach`` by the k-d tree; the exact test follows."""
    point, source = _flatten(cKDTree(sources).query_ball_point(points, _widened(reach)), len(points))
    return source, point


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
        Its weight, weighed from the node to the query point.
    reverse : (C,) float or None
        From the query point to the node, where that differs (a slope limit that climbs and descends
        differently); None: the same.
    """

    point: np.ndarray
    node: np.ndarray
    weight: np.ndarray
    reverse: np.ndarray | None = None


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
    dropped : (n,) bool or None
        ``lattice``: the grid nodes dropped as isolated singular points of the
        surface (they keep their ids but have no edges, and no query point
        joins them); None elsewhere.
    dropped_edges : int
        ``lattice``: the edges dropped because the surface is not finite on
        them (those of the dropped nodes included).
    """

    nodes: np.ndarray
    graph: str
    cost: SegmentCost
    adjacency: sp.csr_array | None = None
    k: int | None = None
    radius: float | None = None
    dropped: np.ndarray | None = None
    dropped_edges: int = 0
    _tree: cKDTree | None = field(default=None, repr=False)
    _kth: np.ndarray | None = field(default=None, repr=False)

    @property
    def edges(self) -> int:
        """Edges between roadmap nodes (each counted once); the complete graph's all n(n - 1)/2."""
        if self.adjacency is None:
            n = len(self.nodes)
            return n * (n - 1) // 2
        return int(self.adjacency.nnz // 2)

    @property
    def dropped_nodes(self) -> int:
        """Grid nodes a lattice dropped as singular points of the surface (0 elsewhere)."""
        return 0 if self.dropped is None else int(np.count_nonzero(self.dropped))

    def connect(self, points: np.ndarray) -> Connections:
        """Join query points to the roadmap by its rule.

        - ``complete``: to every node.
        - ``knn``: to its k nearest nodes, and to every node that would take
          the point among its own k nearest (the roadmap's rule is symmetric).
        - ``radius``: to every node within the radius.
        - ``lattice``: to every grid node within the stencil's longest step,
          but the dropped ones, by the edges on which the surface is finite.

        Parameters
        ----------
        points : (m, 2) float

        Returns
        -------
        Connections
        """
        if len(self.nodes) == 0:
            point = node = np.empty(0, dtype=np.intp)
        else:
            point, node = ROADMAP_RULES[self.graph].connect(self, points)
        point, node = point.astype(np.intp), node.astype(np.intp)
        # Weighed from the roadmap node to the query point: the orientation (low id, high id) the
        # complete graph's search uses too, where query points come after the roadmap's nodes.
        finite = GRAPH_KINDS[self.graph].finite_joins
        weight, reverse = self.cost.weigh_both(self.nodes[node], points[point], finite=finite)
        finite = np.isfinite(weight) | np.isfinite(reverse)  # not across a singular point, nor impassable terrain
        if not self.cost.directed:
            return Connections(point[finite], node[finite], weight[finite])
        return Connections(point[finite], node[finite], weight[finite], reverse[finite])

    def _connect_all(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``complete``'s join: pairs (point id, node id) of every query point and every node."""
        n, m = len(self.nodes), len(points)
        return np.repeat(np.arange(m), n), np.tile(np.arange(n), m)

    def _connect_nearest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``knn``'s join: each point's k nearest nodes, and the nodes that would take it among their own."""
        assert self.k is not None and self._tree is not None  # a knn roadmap of nodes has both
        n, m = len(self.nodes), len(points)
        k = min(max(self.k, 1), n)
        _, nearest = self._tree.query(points, k=k)
        nearest = np.asarray(nearest).reshape(m, k)
        forward_point, forward_node = np.repeat(np.arange(m), k), nearest.reshape(-1)
        reverse_point, reverse_node = self._reverse_neighbours(points)
        key = np.unique(np.r_[forward_point * n + forward_node, reverse_point * n + reverse_node])
        return key // n, key % n

    def _connect_within(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``radius``'s and ``lattice``'s join: nodes within the radius (the lattice's: its longest step), but the
        dropped ones, measured exactly."""
        assert self.radius is not None  # set on every radius and lattice roadmap
        point, node = self._within(points, _widened(self.radius))
        keep = plane_distance(points[point], self.nodes[node]) <= self.radius
        if self.dropped is not None:
            keep &= ~self.dropped[node]
        return point[keep], node[keep]

    def _within(self, points: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Pairs (point id, node id) at most ``radius`` apart, flattened from the k-d tree's lists."""
        assert self._tree is not None  # only a roadmap of nodes is searched
        return _flatten(self._tree.query_ball_point(points, radius), len(points))

    def _reverse_neighbours(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pairs (point id, node id) where the node would take the point among its k nearest.

        That is, the point is no farther from the node than the node's k-th
        neighbour. For a few points (a query's), one ball of the largest such
        distance around each point, filtered; for many (a field read at a
        grid), a ball of each node's own distance around it in a tree of the
        points, so that one far outlier does not make every ball huge.
        """
        # The k-d tree rounds distances its own way: its balls are a hair wider than the rule, and
        # the rule itself is applied with the same plane distance every weight and test uses.
        assert self._kth is not None  # set on every knn roadmap, the only one asking
        if len(points) <= _FEW_POINTS:
            point, node = self._within(points, _widened(float(np.max(self._kth))))
        else:
            radii = np.minimum(_widened(self._kth), _FAR)
            node, point = _flatten(cKDTree(points).query_ball_point(self.nodes, radii), len(self.nodes))
        keep = plane_distance(points[point], self.nodes[node]) <= self._kth[node]
        return point[keep], node[keep]

    def _kth_distance(self, points: np.ndarray) -> np.ndarray:
        """Each point's plane distance to its k-th nearest roadmap node, (m,): as every test of the rule measures it."""
        assert self._tree is not None  # only a roadmap of nodes is searched
        nearest = np.asarray(self._tree.query(points, k=self.k)[1]).reshape(len(points), -1)[:, -1]
        return plane_distance(points, self.nodes[nearest])

    def joined(self, sources: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Which pairs of query points the rule joins directly (a start to its goals, sources to field points).

        ``complete``: every pair; ``radius``: those within the radius;
        ``knn``: those where one is among the other's k nearest of the roadmap
        and the other (every pair, on a roadmap of fewer than k nodes);
        ``lattice``: only coincident points (query points join grid nodes,
        not each other). On an empty roadmap, every pair: the query points
        are then the only nodes.

        Parameters
        ----------
        sources : (s, 2) float
        points : (m, 2) float

        Returns
        -------
        source, point : (J,) int
            The joined pairs, as indices into ``sources`` and ``points``.
        """
        if len(self.nodes) == 0:
            return _every_pair(len(sources), len(points))
        return ROADMAP_RULES[self.graph].joined(self, sources, points)

    def _joined_all(self, sources: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``complete``'s direct joins: every pair (source id, point id)."""
        return _every_pair(len(sources), len(points))

    def _joined_nearest(self, sources: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``knn``'s direct joins: pairs where one is among the other's k nearest and the other (every pair
        on a roadmap of fewer than k nodes)."""
        if len(self.nodes) < (self.k or 0):
            return _every_pair(len(sources), len(points))
        # The farthest either end's k-th roadmap neighbour can be.
        kth_sources, kth_points = (self._kth_distance(q) for q in (sources, points))
        source, point = _pairs_within(sources, points, float(max(kth_sources.max(), kth_points.max())))
        distance = plane_distance(sources[source], points[point])
        keep = (distance <= kth_sources[source]) | (distance <= kth_points[point])
        return source[keep], point[keep]

    def _joined_within(self, sources: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``radius``'s direct joins: pairs within the radius, measured exactly."""
        assert self.radius is not None  # set on every radius roadmap
        source, point = _pairs_within(sources, points, self.radius)
        keep = plane_distance(sources[source], points[point]) <= self.radius
        return source[keep], point[keep]

    def _joined_coincident(self, sources: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``lattice``'s direct joins: coincident points only (query points join grid nodes, not each other)."""
        source, point = _pairs_within(sources, points, 0.0)
        keep = np.all(sources[source] == points[point], axis=1)
        return source[keep], point[keep]

    def with_ends(self, start: np.ndarray, goal: np.ndarray, direct: bool = True) -> sp.csr_array:
        """The roadmap with ``start`` (node n) and ``goal`` (node n + 1) joined to it by its rule, and to each
        other where ``direct``: each edge both ways, weighed each way by the cost (:meth:`with_points`).

        Parameters
        ----------
        start, goal : (2,) float
        direct : bool
            Whether the edge start - goal is added too (``inf`` leaves a direction out).

        Returns
        -------
        graph : (n + 2, n + 2) csr_array
        """
        connections = self.connect(np.vstack([start, goal]))
        edges = []
        if direct:
            there, back = self.cost.weigh_both(start[None], goal[None])
            edges.append((0, 1, float(there[0]), float(back[0])))
        return self.with_points(2, connections, edges)

    def with_points(self, count: int, connections: Connections, direct=()) -> sp.csr_array:
        """The roadmap plus query points as new nodes n, n+1, ...: both directions of every edge.

        Parameters
        ----------
        count : int
            Number of query points, m.
        connections : Connections
            Edges from the query points (ids 0..m-1, nodes n..n+m-1) to the roadmap.
        direct : sequence of (int, int, float) or (int, int, float, float)
            Edges between query points: ``(p, q, weight)``, or ``(p, q, weight, reverse)`` where the
            weight from q to p differs; ``inf`` leaves a direction out.

        Returns
        -------
        graph : (n + m, n + m) csr_array
        """
        adjacency = self.adjacency
        assert adjacency is not None  # the complete graph is searched implicitly, never joined to points
        n, m, nnz = len(self.nodes), count, adjacency.nnz
        # Entries that roadmap rows gain (node -> point; closed one way where a slope limit says so): their
        # columns, n and up, come after every roadmap column, so each goes at its row's end.
        ahead = np.isfinite(connections.weight)
        order = np.lexsort((connections.point[ahead], connections.node[ahead]))
        rows, cols = connections.node[ahead][order], connections.point[ahead][order] + n
        weights = connections.weight[ahead][order]
        # The query points' own rows (a direct edge (p, q, weight[, reverse]) weighs reverse from q to p).
        backward = connections.weight if connections.reverse is None else connections.reverse
        extra_rows = np.r_[connections.point, [e[0] for e in direct], [e[1] for e in direct]].astype(np.intp)
        extra_cols = np.r_[connections.node, [n + e[1] for e in direct], [n + e[0] for e in direct]]
        extra_w = np.r_[backward, [e[2] for e in direct], [e[-1] for e in direct]]
        kept = np.isfinite(extra_w)
        extra_rows, extra_cols, extra_w = extra_rows[kept], extra_cols[kept], extra_w[kept]
        order = np.lexsort((extra_cols, extra_rows))
        indptr = np.empty(n + m + 1, dtype=np.int64)
        indptr[: n + 1] = adjacency.indptr
        indptr[1 : n + 1] += np.cumsum(np.bincount(rows, minlength=n))
        indptr[n + 1 :] = indptr[n] + np.cumsum(np.bincount(extra_rows, minlength=m))
        total = int(indptr[-1])
        index = np.int32 if max(n + m, total) <= np.iinfo(np.int32).max else np.int64
        indices = np.empty(total, dtype=index)
        data = np.empty(total, dtype=np.result_type(adjacency.data, weights, extra_w))
        # One copy of the roadmap's entries, each moved past the entries its rows gained before it.
        gained = adjacency.indptr[rows + 1] + np.arange(len(rows))
        ahead_end = nnz + len(rows)
        old = np.ones(ahead_end, dtype=bool)
        old[gained] = False
        indices[:ahead_end][old], data[:ahead_end][old] = adjacency.indices, adjacency.data
        indices[gained], data[gained] = cols, weights
        indices[ahead_end:], data[ahead_end:] = extra_cols[order], extra_w[order]
        return compressed_graph(data, indices, indptr)


def build_roadmap(
    nodes: np.ndarray,
    graph: str,
    cost: SegmentCost,
    *,
    k: int | None = None,
    radius: float | None = None,
    resolution: int | None = None,
    stencil: int | None = None,
    bounds=None,
    grid: tuple[np.ndarray, np.ndarray] | None = None,
    progress: Progress | None = None,
) -> Roadmap:
    """Join ``nodes`` by ``graph``'s rule and weigh every edge with ``cost``, in chunks (:func:`weigh_pairs`).

    Parameters
    ----------
    nodes : (n, 2) float
        Samples, or for ``lattice`` the grid of :func:`~rmdijkstra.roadmap.graphs.lattice_points`
        (or of :func:`~rmdijkstra.roadmap.graphs.grid_points` for ``grid``).
    graph : {"complete", "knn", "radius", "lattice"}
    cost : SegmentCost
    k, radius : knn's and radius's parameters.
    resolution, stencil, bounds : the lattice's.
    grid : ((nx,) float, (ny,) float), optional
        A lattice's own coordinates on each axis (a raster's cell centres), instead of ``resolution``
        points per side over ``bounds``.
    progress : callable, optional
        ``progress(stage, done, total)`` after each chunk of the long stages: ``"k-NN query"`` (nodes
        queried, of n; ``knn`` only), then ``"weighing edges"`` (edges weighed, of all), each ending with
        ``done == total``. None: no calls.

    Returns
    -------
    Roadmap
    """
    tree = cKDTree(nodes) if len(nodes) else None
    sizes = _Sizes(k, radius, resolution, stencil, bounds, grid)
    return ROADMAP_RULES[graph].build(graph, nodes, cost, tree, sizes, progress)


@dataclass(frozen=True)
class _Sizes:
    """A roadmap's size parameters, as :func:`build_roadmap` takes them (each kind reads its own)."""

    k: int | None
    radius: float | None
    resolution: int | None
    stencil: int | None
    bounds: object
    grid: tuple[np.ndarray, np.ndarray] | None


def _pairs_roadmap(
    graph: str,
    nodes: np.ndarray,
    cost: SegmentCost,
    tree: cKDTree | None,
    sizes: _Sizes,
    progress: Progress | None,
    pairs: tuple[np.ndarray, np.ndarray],
    kth: np.ndarray | None = None,
) -> Roadmap:
    """The roadmap of the edges ``pairs`` (i, j), weighed."""
    adjacency = _weighed_graph(cost, nodes, *pairs, progress=progress)[0]
    return Roadmap(nodes, graph, cost, adjacency, k=sizes.k, radius=sizes.radius, _tree=tree, _kth=kth)


def _complete_roadmap(
    graph: str, nodes: np.ndarray, cost: SegmentCost, tree: cKDTree | None, sizes: _Sizes, progress: Progress | None
) -> Roadmap:
    """Every pair of nodes joined."""
    return _pairs_roadmap(graph, nodes, cost, tree, sizes, progress, complete_pairs(len(nodes)))


def _knn_roadmap(
    graph: str, nodes: np.ndarray, cost: SegmentCost, tree: cKDTree | None, sizes: _Sizes, progress: Progress | None
) -> Roadmap:
    """Each node joined to its k nearest, and the plane distance to each node's k-th kept for the queries."""
    k, n = sizes.k, len(nodes)
    assert k is not None  # the planner's options give every knn roadmap its k
    # A roadmap of n nodes joins each to at most n - 1 others; k counts a query's nodes too.
    within = min(k, max(n - 1, 0))
    if n:
        i, j, kth_node = knn_pairs(nodes, within, tree=tree, return_kth=True, progress=progress)
    else:
        i, j, kth_node = np.empty(0, np.int32), np.empty(0, np.int32), np.empty(0, np.intp)
    if within < k:  # no k-th neighbour: every query point is among a node's k nearest
        kth = np.full(n, np.inf)
    else:  # the plane distance to the k-th other node, as every test of the rule measures it
        kth = plane_distance(nodes, np.take(nodes, kth_node, axis=0))
    return _pairs_roadmap(graph, nodes, cost, tree, sizes, progress, (i, j), kth)


def _radius_roadmap(
    graph: str, nodes: np.ndarray, cost: SegmentCost, tree: cKDTree | None, sizes: _Sizes, progress: Progress | None
) -> Roadmap:
    """Every pair within the radius joined."""
    assert sizes.radius is not None  # the planner's options give every radius roadmap its radius
    return _pairs_roadmap(graph, nodes, cost, tree, sizes, progress, radius_pairs(nodes, sizes.radius))


def _stencil_roadmap(
    graph: str, nodes: np.ndarray, cost: SegmentCost, tree: cKDTree | None, sizes: _Sizes, progress: Progress | None
) -> Roadmap:
    """The lattice's grid joined by its stencil (:func:`_lattice_roadmap`)."""
    assert sizes.stencil is not None  # the planner's options give every lattice its stencil
    return _lattice_roadmap(nodes, cost, sizes.resolution, sizes.stencil, sizes.bounds, tree, sizes.grid, progress)


def _weighed_graph(
    cost: SegmentCost,
    nodes: np.ndarray,
    i: np.ndarray,
    j: np.ndarray,
    *,
    finite: bool = True,
    progress: Progress | None = None,
) -> tuple[sp.csr_array, np.ndarray, np.ndarray]:
    """:func:`~rmdijkstra.roadmap.graphs.symmetric_graph` of the edges (i, j) (E,) as :func:`weigh_pairs` weighs them.

    The CSR's layout needs no weight: a second thread lays it out (numpy and
    scipy only, which let the weighing run meanwhile) while this one weighs
    the edges (the cost's own code, a user's surface too, runs here only).
    That thread is joined before this returns or raises, an interrupt's
    exception too.

    Returns
    -------
    adjacency : (n, n) csr_array
    weights, reverse : (E,) float
        As :func:`weigh_pairs` returns them.
    """
    # An interrupt of the weighing leaves the block only once the layout's thread has ended (HelperThreads).
    with HelperThreads(1, "rmdijkstra-layout") as threads:
        laying = threads.submit(symmetric_layout, len(nodes), i, j)
        weights, reverse = weigh_pairs(cost, nodes, i, j, finite=finite, progress=progress)
        (layout,) = threads.results([laying])
    backward = reverse if cost.directed else None
    if layout is None:  # pairs not sorted as the *_pairs functions return them
        return symmetric_graph(len(nodes), i, j, weights, backward), weights, reverse
    return layout.graph(weights, backward), weights, reverse


def weigh_pairs(
    cost: SegmentCost,
    nodes: np.ndarray,
    i: np.ndarray,
    j: np.ndarray,
    *,
    finite: bool = True,
    progress: Progress | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``cost.weigh_both`` of the edges ``nodes[i[e]] -> nodes[j[e]]``, :data:`~rmdijkstra.costs.WEIGH_CHUNK` at a time.

    Only one chunk's end points are gathered at a time (the edges' all would take 32 bytes an edge), and
    the chunks are the ones the costs weigh in anyway, so every weight is the one a single call gives.

    Parameters
    ----------
    cost : SegmentCost
    nodes : (n, 2) float
    i, j : (E,) int
    finite : bool
        False: ``inf`` where the surface is not finite on an edge (:meth:`SegmentCost.weigh_or_inf`).
    progress : callable, optional
        ``progress("weighing edges", done, E)`` after each chunk.

    Returns
    -------
    weights, reverse : (E,) float
        From ``i`` to ``j`` and back; one array where the cost is not :attr:`~SegmentCost.directed`.
    """
    count = len(i)
    weights = np.empty(count)
    reverse = np.empty(count) if cost.directed else weights
    options = {} if finite else {"finite": False}
    for lo in range(0, count, WEIGH_CHUNK):
        hi = min(lo + WEIGH_CHUNK, count)
        # np.take gathers whole rows at once, several times faster than fancy indexing of (n, 2) arrays.
        there, back = cost.weigh_both(np.take(nodes, i[lo:hi], axis=0), np.take(nodes, j[lo:hi], axis=0), **options)
        weights[lo:hi] = there
        if reverse is not weights:
            reverse[lo:hi] = back
        if progress is not None:
            progress(WEIGH_STAGE, hi, count)
    return weights, reverse


def _lattice_roadmap(
    nodes: np.ndarray,
    cost: SegmentCost,
    resolution: int | None,
    stencil: int,
    bounds,
    tree: cKDTree | None,
    grid: tuple[np.ndarray, np.ndarray] | None = None,
    progress: Progress | None = None,
) -> Roadmap:
    """The lattice, less its singular points: nodes where the surface is not finite and edges it is not finite on.

    A surface may be singular at isolated points that a grid hits
    (``hypot(x - 5, y - 5)`` at (5, 5)) or along the bounds
    (``sqrt(x)`` on x = 0); sampled roadmaps almost surely miss them, a lattice
    does not. Those nodes and edges are dropped, as if the grid had missed
    them; a surface that is not finite on a curve or a region inside the
    bounds is still an error (:func:`~rmdijkstra.surfaces.check.singular_nodes`).
    """
    i, j = lattice_pairs(resolution if grid is None else (len(grid[0]), len(grid[1])), stencil)
    passable = getattr(cost.surface, "passable", None)
    if passable is not None:  # impassable terrain (a raster's no-data) is not singular: its nodes are dropped
        dropped = ~np.asarray(passable(nodes[:, 0], nodes[:, 1]), dtype=bool)
    elif grid is None:
        assert resolution is not None  # a lattice without a raster's grid is laid by its resolution
        dropped = singular_nodes(cost.surface, nodes, bounds, resolution)
    else:
        raise InvalidValueError(
            "grid= lays a lattice on a raster's own cells; this surface has no cells (no "
            "passable(x, y)): give resolution and bounds instead"
        )
    total = len(i)
    if dropped.any():
        keep = ~(dropped[i] | dropped[j])
        i, j = i[keep], j[keep]
    # Edges infinite both ways are left out of the CSR, as every infinite direction is.
    adjacency, weights, reverse = _weighed_graph(cost, nodes, i, j, finite=False, progress=progress)
    kept = int(np.count_nonzero(np.isfinite(weights) | np.isfinite(reverse)))
    if grid is None:
        assert resolution is not None  # a lattice without a raster's grid is laid by its resolution
        reach = stencil_reach(bounds, resolution, stencil)
    else:
        reach = grid_reach(*grid, stencil)
    return Roadmap(
        nodes, "lattice", cost, adjacency, radius=reach, dropped=dropped, dropped_edges=total - kept, _tree=tree
    )


@dataclass(frozen=True)
class RoadmapRule:
    """How one graph kind's roadmap is built and joined (its data is :data:`~rmdijkstra.roadmap.graphs.GRAPH_KINDS`).

    Attributes
    ----------
    build : callable
        ``build(graph, nodes, cost, tree, sizes, progress) -> Roadmap``, for :func:`build_roadmap`.
    connect : callable
        ``connect(roadmap, points) -> (point, node)``: the pairs of :meth:`Roadmap.connect`, before
        weighing, on a roadmap of nodes.
    joined : callable
        ``joined(roadmap, sources, points) -> (source, point)``: :meth:`Roadmap.joined` on a roadmap of nodes.
    """

    build: Callable[..., Roadmap]
    connect: Callable[[Roadmap, np.ndarray], tuple[np.ndarray, np.ndarray]]
    joined: Callable[[Roadmap, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


#: Each graph kind's roadmap rules, by the names of :data:`~rmdijkstra.roadmap.graphs.GRAPHS`.
ROADMAP_RULES = {
    "complete": RoadmapRule(_complete_roadmap, Roadmap._connect_all, Roadmap._joined_all),
    "knn": RoadmapRule(_knn_roadmap, Roadmap._connect_nearest, Roadmap._joined_nearest),
    "radius": RoadmapRule(_radius_roadmap, Roadmap._connect_within, Roadmap._joined_within),
    "lattice": RoadmapRule(_stencil_roadmap, Roadmap._connect_within, Roadmap._joined_coincident),
}
