"""Which pairs of roadmap nodes are joined.

Every ``*_pairs`` function returns each undirected edge once, as int32 arrays
``i < j`` sorted by (i, j); :func:`symmetric_graph` stores both directions of
every edge as a ``scipy.sparse.csr_array``, which the searches run on as a
directed graph.

Joining (this module) and weighing (:mod:`rmdijkstra.costs`) are separate,
so every cost works on every graph.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from .helpers import HelperThreads, cores, query_in_threads

__all__ = [
    "GRAPHS",
    "GraphKind",
    "GRAPH_KINDS",
    "Progress",
    "KNN_QUERY_CHUNK",
    "KNN_STAGE",
    "prm_k",
    "knn_pairs",
    "prm_radius",
    "radius_pairs",
    "STENCILS",
    "stencil_reach",
    "grid_reach",
    "lattice_points",
    "grid_points",
    "lattice_pairs",
    "complete_pairs",
    "symmetric_graph",
    "symmetric_layout",
    "SymmetricLayout",
    "compressed_graph",
]

#: Which pairs of roadmap nodes are joined.
GRAPHS = ("complete", "knn", "radius", "lattice")

#: Smallest area used for the radius estimate and default when the points span no area (all on a line).
TINY_AREA = 1e-300


@dataclass(frozen=True)
class GraphKind:
    """One graph kind's data: what the planner, the memory estimate and its advice need to know of it.

    How a kind's roadmap is built and how query points join it are the roadmap's own rules
    (:data:`rmdijkstra.roadmap.roadmap.ROADMAP_RULES`, keyed by the same names).

    Attributes
    ----------
    name : str
        As in :data:`GRAPHS`.
    options : tuple of str
        The planner options only this kind takes.
    bytes_per_edge : int
        Peak bytes per stored edge while the graph is built and held (see
        :data:`~rmdijkstra.roadmap.budget.GRAPH_BYTES_PER_EDGE`).
    edges : callable
        ``edges(count, *, k, radius, resolution, stencil, area) -> int``: the edges a roadmap of ``count``
        nodes holds at most (:func:`~rmdijkstra.roadmap.budget.explicit_edges`).
    shared_bound : bool
        Whether the estimate counts only a share of that bound (the k-NN graph's mutual pairs).
    counts_query_ends : bool
        Whether a query's two ends count among the graph's nodes (the complete graph joins them to all).
    prunable : bool
        Whether ``prune`` searches it implicitly, holding no edges.
    finite_joins : bool
        Whether query points' edges are weighed as finite everywhere; False: ``inf`` where the surface
        is not finite on an edge (a lattice, which drops singular points).
    advice : str
        What to do when the graph is over the memory budget: a template whose fields are option names,
        each filled by the name messages show it under.
    cells_advice : str or None
        The advice instead, for a graph laid on a raster's cells; None: the same.
    """

    name: str
    options: tuple[str, ...]
    bytes_per_edge: int
    edges: Callable[..., int]
    shared_bound: bool = False
    counts_query_ends: bool = False
    prunable: bool = False
    finite_joins: bool = True
    advice: str = "use fewer {samples}, a sparser graph, or raise {memory_budget}"
    cells_advice: str | None = None


def _complete_edges(count: int, **_) -> int:
    """Every pair of the nodes and a query's two points."""
    return (count + 2) * (count + 1) // 2


def _knn_edges(count: int, *, k, **_) -> int:
    """The bound ``N k``: each node's k neighbours, none shared."""
    return count * k


def _radius_edges(count: int, *, radius, area: float, **_) -> int:
    """The expected pairs within the radius, doubled for clustering, at most every pair."""
    expected = count * count * np.pi * radius * radius / (2 * max(area, TINY_AREA))
    return int(min(count * (count - 1) // 2, 2 * expected + count))


def _lattice_edges(count: int, *, stencil, **_) -> int:
    """Half a stencil's steps per grid point (``count`` is the grid's points)."""
    return count * stencil // 2


#: Every graph kind of :data:`GRAPHS`, by name.
GRAPH_KINDS = {
    kind.name: kind
    for kind in (
        GraphKind(
            "complete",
            ("prune",),
            32,
            _complete_edges,
            counts_query_ends=True,
            prunable=True,
            advice="use fewer {samples}, raise {memory_budget}, or {graph} 'knn' or 'radius' (sparse graphs)",
        ),
        GraphKind("knn", ("k",), 27, _knn_edges, shared_bound=True),
        GraphKind("radius", ("radius",), 27, _radius_edges),
        GraphKind(
            "lattice",
            ("stencil", "resolution", "cell_step"),
            34,
            _lattice_edges,
            finite_joins=False,
            advice="use a lower {resolution} or raise {memory_budget}",
            cells_advice="use a larger {cell_step} or raise {memory_budget}",
        ),
    )
}

#: A progress report: ``progress(stage, done, total)`` after each chunk of a long stage.
Progress = Callable[[str, int, int], None]

#: Nodes per chunk of the k-NN query: small enough that the chunk's results (a float64 distance and an
#: int64 id per neighbour, 3.8 MiB at k = 57) and their packed keys stay in cache while they are packed,
#: which is seven times faster than chunks of 2^16 nodes; the query itself is as fast in either.
KNN_QUERY_CHUNK = 1 << 12

#: The k-NN query's stage name in progress reports.
KNN_STAGE = "k-NN query"

# Relative slack of the test that an edge was found from its other end already (rounding, far below).
_MUTUAL_SLACK = 1e-9
# An edge's two node ids packed in one int64 (ids are below 2^31): the low id in the high word.
_WORD = 32
# Pairs checked per chunk for symmetric_graph's sorted path, so the check's temporaries stay small.
_CHECK_CHUNK = 1 << 20
# Slots per chunk where a layout gathers the reverse weights (its temporaries: 8 MiB).
_GATHER_CHUNK = 1 << 20
# Which int32 half of a packed key holds its high word.
_HIGH_HALF = 1 if sys.byteorder == "little" else 0

# PRM*'s constants in the plane (d = 2): k = e (1 + 1/d) ln N; gamma* = 2 sqrt(1 + 1/d) sqrt(area / pi),
# with a 10 % margin on gamma that keeps the graph connected at the sample counts used here.
_PRM_K_FACTOR = np.e * 1.5
_PRM_RADIUS_MARGIN = 1.1


def prm_k(n_nodes: int) -> int:
    """The PRM* neighbour count ``ceil(e (1 + 1/d) ln N)`` for d = 2, at most N - 1.

    Karaman and Frazzoli (2011) show that k-nearest PRM with this k is
    asymptotically optimal in the plane; for N = 502 it gives 26.
    """
    if n_nodes < 2:
        return 0
    return int(min(n_nodes - 1, np.ceil(_PRM_K_FACTOR * np.log(n_nodes))))


def knn_pairs(
    nodes: np.ndarray,
    k: int,
    *,
    tree: cKDTree | None = None,
    return_kth: bool = False,
    progress: Progress | None = None,
):
    """Undirected edges joining every node to its ``k`` nearest neighbours in the plane.

    The nodes are queried in chunks of :data:`KNN_QUERY_CHUNK`, in the k-d
    tree's own order (neighbouring queries walk the same branches, twice as
    fast as a random order); each node's neighbours do not depend on the
    chunk, the order or the threads. The edges are found by sorting their
    packed ids (:func:`_distinct_pairs`). An edge both of whose ends take the
    other among their nearest is kept from the end queried first only, where
    the distances leave no doubt (:func:`_seen_from_other_end`), so about one
    key per edge is sorted: ``8 E`` bytes of working memory (``8 N (k + 1)``
    at most), beside the ``8 E`` returned.

    Parameters
    ----------
    nodes : (N, 2) float
    k : int
        Neighbours per node, 0 <= k <= N - 1.
    tree : scipy.spatial.cKDTree, optional
        A k-d tree of ``nodes`` already built (one is built when None).
    return_kth : bool
        Also return each node's k-th nearest neighbour.
    progress : callable, optional
        ``progress("k-NN query", done, total)`` after each chunk: nodes queried so far, of ``N``.

    Returns
    -------
    i, j : (E,) int32
        Each edge once, with ``i < j``, sorted by (i, j).
    kth : (N,) int
        Only with ``return_kth``: the id of each node's k-th nearest other node.
    """
    n = len(nodes)
    tree = cKDTree(nodes) if tree is None else tree
    keys = np.empty(n * (k + 1), dtype=np.int64)  # pages are touched only as keys are written
    last = np.empty(n, dtype=np.intp)  # each node's last neighbour (its k-th but where duplicates reorder it)
    rank = np.empty(n, dtype=np.int32 if n <= np.iinfo(np.int32).max else np.int64)
    rank[tree.indices] = np.arange(n)  # each node's place in the query order
    # Each node's distance to its last neighbour, shrunk by the slack; -inf until the node is queried.
    reach = np.full(n, -np.inf)
    found = 0
    workers = cores()
    # Not scipy's workers=-1: its threads may outlive an interrupt of its join (and crash the exit).
    with HelperThreads(workers, "rmdijkstra-knn") as threads:
        for lo in range(0, n, KNN_QUERY_CHUNK):
            ids = tree.indices[lo : lo + KNN_QUERY_CHUNK]
            distance, near = query_in_threads(threads, tree, np.take(nodes, ids, axis=0), k + 1, workers)
            found = _keep_chunk(ids, near, distance, rank, reach, last, keys, found)
            if progress is not None:
                progress(KNN_STAGE, min(lo + KNN_QUERY_CHUNK, n), n)
    pairs = _distinct_pairs(keys[:found])
    return (*pairs, last) if return_kth else pairs


def _keep_chunk(
    ids: np.ndarray,
    near: np.ndarray,
    distance: np.ndarray,
    rank: np.ndarray,
    reach: np.ndarray,
    last: np.ndarray,
    keys: np.ndarray,
    found: int,
) -> int:
    """Record one chunk's query (``near``, ``distance`` (c, k + 1) of the nodes ``ids`` (c,)) in ``last``,
    ``reach`` and ``keys`` (its edges' keys from ``found`` on); return the keys' new count."""
    last[ids], reach[ids] = near[:, -1], distance[:, -1] * (1.0 - _MUTUAL_SLACK)
    chunk = _edge_keys(ids, near, _seen_from_other_end(ids, near, distance, rank, reach, last))
    keys[found : found + len(chunk)] = chunk
    return found + len(chunk)


def _seen_from_other_end(
    ids: np.ndarray, near: np.ndarray, distance: np.ndarray, rank: np.ndarray, reach: np.ndarray, last: np.ndarray
) -> np.ndarray:
    """(c, k + 1) bool: which neighbours ``near`` of the nodes ``ids`` (c,) just queried took them among their own.

    Only neighbours queried before count (``rank``: each node's place in the
    query order), so that an edge is kept from exactly one end. Such a
    neighbour took the node for certain if the node is its ``last`` one, or
    nearer to it than its last (``reach``, shrunk by a relative slack): any
    point nearer than the last one a query returns is among those returned.
    The k-d tree measures the two ways alike; the slack keeps any doubt
    (ties) on the side of keeping the edge twice, which the sort dedupes.
    """
    rows = ids[:, None]
    took = distance < reach[near]
    took |= last[near] == rows
    took &= rank[near] < rank[rows]
    return took


def _edge_keys(ids: np.ndarray, near: np.ndarray, seen: np.ndarray) -> np.ndarray:
    """Packed keys (see :func:`_packed`) of the edges from nodes ``ids`` (c,) to their neighbours ``near`` (c, k + 1).

    Each node itself is dropped (also when duplicates reorder it among its
    neighbours), and so are the edges ``seen`` (c, k + 1) bool from their other end.
    """
    rows = ids[:, None]
    # (low, high) packed is the smaller of (row, near) and (near, row) packed: no minimum and maximum of ids.
    forward = near | (rows << _WORD)
    backward = near << _WORD
    backward |= rows
    np.minimum(forward, backward, out=forward)
    keep = near != rows
    np.greater(keep, seen, out=keep)  # and not seen
    return forward[keep]


def _packed(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Pairs of node ids (below 2^31) as one int64 each, ``low`` in the high word: sorting these sorts by (low, high).

    Node ids below 2^31 keep both words non-negative, so the int64 order is the order of the pairs.
    """
    return (low.astype(np.int64) << _WORD) | high


def _distinct_pairs(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct pairs among :func:`_packed` keys (E,) int64, sorted by (low, high): two (D,) int32 arrays.

    Sorts ``keys`` in place (numpy's sort of int64, far faster than np.unique's
    hashing) and copies them only where some repeat; the two ids are the two
    halves of each key.
    """
    keys.sort()
    halves = keys.view(np.int32).reshape(-1, 2)
    repeated = np.flatnonzero(keys[1:] == keys[:-1])
    if not len(repeated):
        return halves[:, _HIGH_HALF].copy(), halves[:, 1 - _HIGH_HALF].copy()
    first = np.ones(len(keys), dtype=bool)
    first[repeated + 1] = False
    return halves[first, _HIGH_HALF], halves[first, 1 - _HIGH_HALF]


def prm_radius(n_nodes: int, area: float) -> float:
    """The PRM* connection radius ``gamma sqrt(ln N / N)`` in the plane.

    ``gamma = 1.1 gamma*`` with ``gamma* = 2 sqrt(1 + 1/2) sqrt(area / pi)``, the
    threshold above which radius PRM is asymptotically optimal (Karaman and
    Frazzoli 2011, d = 2); the 10 % margin keeps the graph connected at the
    sample counts used here. For the paper's workspace (area 144) and N = 502
    it gives 2.03, about 45 neighbours per node.
    """
    gamma = _PRM_RADIUS_MARGIN * 2.0 * np.sqrt(1.5) * np.sqrt(area / np.pi)
    return float(gamma * np.sqrt(np.log(max(n_nodes, 2)) / max(n_nodes, 2)))


def radius_pairs(nodes: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Undirected edges joining every two nodes at most ``radius`` apart in the plane.

    Returns
    -------
    i, j : (E,) int32
        Each edge once, with ``i < j``, sorted by (i, j).
    """
    pairs = cKDTree(nodes).query_pairs(radius, output_type="ndarray")
    first, second = pairs[:, 0], pairs[:, 1]
    # Elementwise minimum and maximum: numpy's reductions along a length-2 axis are ten times slower.
    return _distinct_pairs(_packed(np.minimum(first, second), np.maximum(first, second)))


#: Lattice neighbourhoods: half of each stencil's steps (the other half is their negatives).
STENCILS = {
    8: [(1, 0), (0, 1), (1, 1), (1, -1)],
    16: [(1, 0), (0, 1), (1, 1), (1, -1), (1, 2), (2, 1), (1, -2), (2, -1)],
    32: [
        (1, 0),
        (0, 1),
        (1, 1),
        (1, -1),
        (1, 2),
        (2, 1),
        (1, -2),
        (2, -1),
        (1, 3),
        (3, 1),
        (1, -3),
        (3, -1),
        (2, 3),
        (3, 2),
        (2, -3),
        (3, -2),
    ],
}


def lattice_points(bounds, resolution: int) -> np.ndarray:
    """A ``resolution`` x ``resolution`` grid over ``bounds``, row by row.

    Returns
    -------
    points : (resolution**2, 2) float
        Point ``iy * resolution + ix`` is ``(x[ix], y[iy])``.
    """
    xmin, xmax, ymin, ymax = bounds
    return grid_points(np.linspace(xmin, xmax, resolution), np.linspace(ymin, ymax, resolution))


def grid_points(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The grid of the coordinates ``x`` (nx,) and ``y`` (ny,), row by row: (nx ny, 2), point ``iy * nx + ix``."""
    gx, gy = np.meshgrid(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    return np.column_stack([gx.ravel(), gy.ravel()])


_REACH_ROUNDING = 1e-9


def stencil_reach(bounds, resolution: int, stencil: int) -> float:
    """The plane length of a lattice's longest stencil step: query points join grid nodes within it."""
    xmin, xmax, ymin, ymax = bounds
    spacing = max(xmax - xmin, ymax - ymin) / max(resolution - 1, 1)
    return _longest_step(spacing, spacing, stencil)


def grid_reach(x: np.ndarray, y: np.ndarray, stencil: int) -> float:
    """:func:`stencil_reach` for the grid of ``x`` (nx,) and ``y`` (ny,), at its widest spacing on each axis."""
    return _longest_step(float(np.max(np.diff(x))), float(np.max(np.diff(y))), stencil)


def _longest_step(sx: float, sy: float, stencil: int) -> float:
    # Loosened a little, so that grid nodes exactly one longest step away are within it despite rounding.
    return max(np.hypot(dx * sx, dy * sy) for dx, dy in STENCILS[stencil]) * (1 + _REACH_ROUNDING)


def lattice_pairs(shape, stencil: int) -> tuple[np.ndarray, np.ndarray]:
    """Edges of a lattice graph over the grid of :func:`lattice_points` or :func:`grid_points`, by the stencil's steps.

    Parameters
    ----------
    shape : int or (nx, ny)
        Grid points per side (a square grid), or on each axis.
    stencil : int

    Returns
    -------
    i, j : (E,) int32
        Each edge once, with ``i < j``, sorted by (i, j); ids are grid point ids.
    """
    nx, ny = (shape, shape) if np.ndim(shape) == 0 else shape
    iy, ix = np.divmod(np.arange(nx * ny), nx)
    heads, tails = [], []
    for dx, dy in STENCILS[stencil]:  # a loop over the stencil's few directions, not over edges
        ok = (ix + dx >= 0) & (ix + dx < nx) & (iy + dy >= 0) & (iy + dy < ny)
        heads.append(np.flatnonzero(ok))
        tails.append((iy[ok] + dy) * nx + ix[ok] + dx)
    i, j = np.concatenate(heads), np.concatenate(tails)
    return _distinct_pairs(_packed(np.minimum(i, j), np.maximum(i, j)))


def complete_pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Every pair ``i < j`` of ``n`` nodes (the paper's complete graph), int32, sorted."""
    i, j = np.triu_indices(n, k=1)
    return i.astype(np.int32), j.astype(np.int32)


def symmetric_graph(
    n: int, i: np.ndarray, j: np.ndarray, weights: np.ndarray, reverse: np.ndarray | None = None
) -> sp.csr_array:
    """Both directions of every edge ``i[e] - j[e]`` as a CSR array of shape (n, n).

    The searches run on it as a directed graph, which spares csgraph the
    symmetrising copy it makes for ``directed=False`` on every call. Zero
    weights (coincident nodes) stay explicit entries, which csgraph takes as edges;
    infinite ones (through impassable terrain, or too steep that way) are left out.
    Each row's entries are sorted by column; entries of one pair given twice
    stay in the order given.

    Edges as every ``*_pairs`` function returns them (``i < j``, sorted by
    (i, j), checked in O(E)) are placed without sorting (:func:`symmetric_layout`);
    any others are sorted.

    Parameters
    ----------
    n : int
    i, j : (E,) int
    weights : (E,) float
        From ``i[e]`` to ``j[e]``.
    reverse : (E,) float, optional
        From ``j[e]`` to ``i[e]``, where it differs (a slope limit that climbs and descends differently).
    """
    backward = weights if reverse is None else reverse
    layout = symmetric_layout(n, i, j)
    if layout is not None:
        return layout.graph(weights, reverse)
    rows, cols = np.concatenate([i, j]), np.concatenate([j, i])
    data = np.concatenate([weights, backward])
    passable = np.isfinite(data)
    if not passable.all():
        rows, cols, data = rows[passable], cols[passable], data[passable]
    order = np.lexsort((cols, rows))
    rows, cols = rows[order], cols[order]
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    return compressed_graph(data[order], cols, indptr)


def compressed_graph(data: np.ndarray, indices: np.ndarray, indptr: np.ndarray) -> sp.csr_array:
    """A square CSR array of ``len(indptr) - 1`` rows, with int32 indices and indptr wherever they fit.

    csgraph searches on int32 indices only (it copies int64 ones on every
    call), and they take half the memory; scipy's sparse arrays keep int64
    ones as given.

    Parameters
    ----------
    data : (nnz,) float
    indices : (nnz,) int
    indptr : (n + 1,) int
    """
    n = len(indptr) - 1
    index = np.int32 if max(n, len(indices)) <= np.iinfo(np.int32).max else np.int64
    return sp.csr_array((data, indices.astype(index, copy=False), indptr.astype(index, copy=False)), shape=(n, n))


def _sorted_pairs(i: np.ndarray, j: np.ndarray) -> bool:
    """Whether integer pairs (E,) are as the ``*_pairs`` functions return them: ``i < j``, (i, j) strictly rising."""
    if not (np.issubdtype(i.dtype, np.integer) and np.issubdtype(j.dtype, np.integer)):
        return False
    for lo in range(0, len(i), _CHECK_CHUNK):  # one chunk past lo, so that the pair across each boundary is seen
        a, b = i[lo : lo + _CHECK_CHUNK + 1], j[lo : lo + _CHECK_CHUNK + 1]
        rising = (a[1:] > a[:-1]) | ((a[1:] == a[:-1]) & (b[1:] > b[:-1]))
        if not (np.all(a < b) and np.all(rising)):
            return False
    return True


def symmetric_layout(n: int, i: np.ndarray, j: np.ndarray) -> SymmetricLayout | None:
    """Where both directions of the edges ``i[e] - j[e]`` go in :func:`symmetric_graph`'s CSR, before any weight.

    For sorted pairs only (``i < j``, strictly increasing (i, j), as every
    ``*_pairs`` function returns them); None for any others. Row r holds
    first its entries r -> i (from the pairs (i, r), all i < r), then r -> j
    (from the pairs (r, j), all j > r): the latter are the pairs in the order
    given, the former the pairs grouped by j, which scipy's CSR -> CSC
    conversion (a stable counting sort, O(E)) yields with i ascending. It
    needs no weight, so a roadmap lays it out while its edges are weighed.

    Parameters
    ----------
    n : int
    i, j : (E,) int

    Returns
    -------
    SymmetricLayout or None
    """
    if not _sorted_pairs(i, j):
        return None
    count = len(i)
    above, below = np.bincount(i, minlength=n), np.bincount(j, minlength=n)  # entries right and left of the diagonal
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(above + below, out=indptr[1:])
    by_first = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(above, out=by_first[1:])
    # The transpose of the pairs, row by row: the entries left of the diagonal, each with the pair it is.
    position = np.arange(count, dtype=np.int32 if count <= np.iinfo(np.int32).max else np.int64)
    lower = compressed_graph(position, j, by_first).tocsc()
    del position  # each array is let go as soon as it is used: the layout's peak is the weighing's too
    # Row r's slots: below[r] entries left of the diagonal, then above[r] right of it.
    upper = np.repeat(np.tile(np.array([False, True]), n), np.column_stack([below, above]).reshape(-1))
    indices = np.empty(2 * count, dtype=np.int32 if n <= np.iinfo(np.int32).max else np.int64)
    indices[upper] = j
    indices[~upper] = lower.indices
    pairs_below = lower.data
    del lower
    return SymmetricLayout(indptr, indices, upper, pairs_below)


class SymmetricLayout:
    """The CSR of :func:`symmetric_graph` for sorted pairs, laid out (:func:`symmetric_layout`) but not yet weighed.

    Its data array is allocated and touched as it is laid out (when that runs
    beside the weighing, so do the page faults); :meth:`graph` fills it in,
    once.

    Attributes
    ----------
    indptr : (n + 1,) int64
    indices : (2 E,) int
        Each row's columns, ascending.
    upper : (2 E,) bool
        The slots of the entries i -> j (right of the diagonal), in the pairs' order.
    pairs_below : (E,) int
        The pair each slot left of the diagonal holds, in slot order.
    """

    def __init__(self, indptr: np.ndarray, indices: np.ndarray, upper: np.ndarray, pairs_below: np.ndarray) -> None:
        self.indptr, self.indices, self.upper, self.pairs_below = indptr, indices, upper, pairs_below
        # None once the graph is made: the layout lends its one buffer to one graph only.
        self._data: np.ndarray | None = np.empty(len(indices))
        self._data.fill(0.0)

    def graph(self, weights: np.ndarray, reverse: np.ndarray | None = None) -> sp.csr_array:
        """:func:`symmetric_graph` of the pairs laid out, with these weights (E,) (and ``reverse`` (E,)); once only."""
        if self._data is None:
            raise RuntimeError("a SymmetricLayout makes one graph only")
        backward = weights if reverse is None else reverse
        data, self._data = self._data, None
        if data.dtype != np.result_type(weights, backward):
            data = np.empty(len(self.indices), dtype=np.result_type(weights, backward))
        data[self.upper] = weights
        taken = 0
        for lo in range(0, len(data), _GATHER_CHUNK):  # the reverse weights gathered a chunk at a time, not all at once
            below = ~self.upper[lo : lo + _GATHER_CHUNK]
            count = int(np.count_nonzero(below))
            data[lo : lo + _GATHER_CHUNK][below] = np.take(backward, self.pairs_below[taken : taken + count])
            taken += count
        return _without_infinite(data, self.indices, self.indptr)


def _without_infinite(data: np.ndarray, indices: np.ndarray, indptr: np.ndarray) -> sp.csr_array:
    """The CSR array of ``data``, ``indices`` (nnz,) and ``indptr`` (n + 1,) less its entries that are not finite."""
    finite = np.isfinite(data)
    if finite.all():
        return compressed_graph(data, indices, indptr)
    dropped = np.flatnonzero(~finite)
    rows = np.searchsorted(indptr, dropped, side="right") - 1  # the row of each entry dropped
    fewer = np.zeros(len(indptr), dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=len(indptr) - 1), out=fewer[1:])
    return compressed_graph(data[finite], indices[finite], indptr - fewer)
