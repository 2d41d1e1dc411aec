"""Which pairs of nodes are joined, and how each edge is weighed.

Graphs are undirected and stored as the upper triangle (i < j) of a
``scipy.sparse.csr_array`` of shape (N, N), the form that
``scipy.sparse.csgraph`` searches with ``directed=False``.

Joining (this module's ``*_pairs`` functions) and weighing (``rm_weights``,
``chord_weights``) are separate, so every weight works on every graph.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from .errors import GraphTooLargeError
from .metric import _CHUNK_POINTS, quadrature_lengths

__all__ = [
    "BYTES_PER_EDGE",
    "DEFAULT_MEMORY_BUDGET",
    "prm_k",
    "knn_pairs",
    "prm_radius",
    "radius_pairs",
    "STENCILS",
    "lattice_points",
    "lattice_pairs",
    "complete_pairs",
    "rm_weights",
    "chord_weights",
    "edge_graph",
    "check_memory",
    "lazy_search_bytes",
]

#: Peak bytes per stored edge while a full graph is built and searched: int32
#: end points (8) and a float64 weight (8), the CSR arrays, and the transposed
#: copy csgraph makes for ``directed=False``. Measured with tracemalloc by
#: ``benchmarks/bench_rm_dijkstra.py``: 573 MiB for the 12.5 M edges at n = 5000.
BYTES_PER_EDGE = 48

#: What to do when a complete graph exceeds the memory budget.
COMPLETE_ADVICE = (
    "use fewer samples, pass a larger memory_budget, or use method 'dijkstra' or 'astar' "
    "(k-nearest-neighbour graphs)"
)

#: Default memory budget for a complete graph: 2 GiB, about 45 M edges (N of about 9,500).
DEFAULT_MEMORY_BUDGET = 2 * 1024**3

# Pairs weighed per call of segment_lengths, so their end points fit in memory.
_WEIGH_CHUNK = 1 << 20


def prm_k(n_nodes: int) -> int:
    """The PRM* neighbour count ``ceil(e (1 + 1/d) ln N)`` for d = 2, at most N - 1.

    Karaman and Frazzoli (2011) show that k-nearest PRM with this k is
    asymptotically optimal in the plane; for N = 502 it gives 26.
    """
    if n_nodes < 2:
        return 0
    return int(min(n_nodes - 1, np.ceil(np.e * 1.5 * np.log(n_nodes))))


def _mib(n_bytes: float) -> str:
    """A byte count for people: 3 significant digits in MiB, or GiB from 1 GiB on."""
    if n_bytes >= 2**30:
        return f"{n_bytes / 2**30:,.1f} GiB"
    return f"{n_bytes / 2**20:.3g} MiB"


def check_memory(need: float, memory_budget: float, what: str, advice: str) -> None:
    """Raise :class:`GraphTooLargeError` if ``need`` bytes exceed ``memory_budget`` bytes."""
    if need > memory_budget:
        raise GraphTooLargeError(
            f"{what} needs about {_mib(need)}, over memory_budget={memory_budget:,.0f} bytes "
            f"({_mib(memory_budget)}); {advice}"
        )


def lazy_search_bytes(n_nodes: int, quadrature: int) -> int:
    """Working memory of :func:`~rmdijkstra.search.astar_complete` with Riemannian weights.

    About eight float arrays over the nodes, plus weighing the edges of one
    expanded node: up to N edges (at most one chunk of quadrature points),
    each point needing about ten float temporaries.
    """
    return 64 * n_nodes + 80 * min(n_nodes * quadrature, _CHUNK_POINTS)


def knn_pairs(nodes: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Undirected edges joining every node to its ``k`` nearest neighbours in the plane.

    Parameters
    ----------
    nodes : (N, 2) float
    k : int
        Neighbours per node, 1 <= k <= N - 1.

    Returns
    -------
    i, j : (E,) int32
        Each edge once, with ``i < j``, sorted by (i, j).
    """
    n = len(nodes)
    _, neighbours = cKDTree(nodes).query(nodes, k=k + 1)
    rows = np.repeat(np.arange(n), k + 1)
    cols = neighbours.reshape(-1)
    keep = rows != cols  # drop each node itself (also when duplicates reorder it)
    i, j = np.minimum(rows, cols)[keep], np.maximum(rows, cols)[keep]
    key = np.unique(i.astype(np.int64) * n + j)
    return (key // n).astype(np.int32), (key % n).astype(np.int32)


def prm_radius(n_nodes: int, area: float) -> float:
    """The PRM* connection radius ``gamma sqrt(ln N / N)`` in the plane.

    ``gamma = 1.1 gamma*`` with ``gamma* = 2 sqrt(1 + 1/2) sqrt(area / pi)``, the
    threshold above which radius PRM is asymptotically optimal (Karaman and
    Frazzoli 2011, d = 2); the 10 % margin keeps the graph connected at the
    sample counts used here. For the paper's workspace (area 144) and N = 502
    it gives 2.03, about 45 neighbours per node.
    """
    gamma = 1.1 * 2.0 * np.sqrt(1.5) * np.sqrt(area / np.pi)
    return float(gamma * np.sqrt(np.log(max(n_nodes, 2)) / max(n_nodes, 2)))


def radius_pairs(nodes: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Undirected edges joining every two nodes at most ``radius`` apart in the plane.

    Returns
    -------
    i, j : (E,) int32
        Each edge once, with ``i < j``, sorted by (i, j).
    """
    pairs = cKDTree(nodes).query_pairs(radius, output_type="ndarray").astype(np.int64)
    n = len(nodes)
    key = np.unique(pairs.min(axis=1) * n + pairs.max(axis=1))
    return (key // n).astype(np.int32), (key % n).astype(np.int32)


#: Lattice neighbourhoods: half of each stencil's steps (the other half is their negatives).
STENCILS = {
    8: [(1, 0), (0, 1), (1, 1), (1, -1)],
    16: [(1, 0), (0, 1), (1, 1), (1, -1), (1, 2), (2, 1), (1, -2), (2, -1)],
    32: [(1, 0), (0, 1), (1, 1), (1, -1), (1, 2), (2, 1), (1, -2), (2, -1),
         (1, 3), (3, 1), (1, -3), (3, -1), (2, 3), (3, 2), (2, -3), (3, -2)],
}


def lattice_points(bounds, resolution: int) -> np.ndarray:
    """A ``resolution`` x ``resolution`` grid over ``bounds``, row by row.

    Returns
    -------
    points : (resolution**2, 2) float
        Point ``iy * resolution + ix`` is ``(x[ix], y[iy])``.
    """
    xmin, xmax, ymin, ymax = bounds
    x, y = np.meshgrid(np.linspace(xmin, xmax, resolution), np.linspace(ymin, ymax, resolution))
    return np.column_stack([x.ravel(), y.ravel()])


def lattice_pairs(nodes: np.ndarray, resolution: int, stencil: int) -> tuple[np.ndarray, np.ndarray]:
    """Edges of a lattice graph: grid nodes 1..r^2 by the stencil's steps, start and goal to nearby grid nodes.

    ``nodes`` is start (0), the grid of :func:`lattice_points` (1..r^2) and goal
    (last). Start and goal, which need not lie on the grid, are joined to every
    grid node within the stencil's longest step.

    Returns
    -------
    i, j : (E,) int32
        Each edge once, with ``i < j``, sorted by (i, j).
    """
    r = resolution
    iy, ix = np.divmod(np.arange(r * r), r)
    heads, tails = [], []
    for dx, dy in STENCILS[stencil]:
        ok = (ix + dx >= 0) & (ix + dx < r) & (iy + dy >= 0) & (iy + dy < r)
        heads.append(np.flatnonzero(ok))
        tails.append((iy[ok] + dy) * r + ix[ok] + dx)
    i, j = np.concatenate(heads) + 1, np.concatenate(tails) + 1  # grid ids start after the start node
    grid = nodes[1:-1]
    spacing = np.max(np.ptp(grid, axis=0)) / max(r - 1, 1)
    reach = spacing * max(np.hypot(dx, dy) for dx, dy in STENCILS[stencil]) * (1 + 1e-9)
    tree = cKDTree(grid)
    ends = [0, len(nodes) - 1]
    near = tree.query_ball_point(nodes[ends], reach)
    i = np.concatenate([i, *[np.full(len(ids), end) for end, ids in zip(ends, near)]])
    j = np.concatenate([j, *[np.asarray(ids, dtype=np.int64) + 1 for ids in near]])
    n = len(nodes)
    key = np.unique(np.minimum(i, j).astype(np.int64) * n + np.maximum(i, j))
    return (key // n).astype(np.int32), (key % n).astype(np.int32)


def complete_pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Every pair ``i < j`` of ``n`` nodes (the paper's complete graph), int32, sorted."""
    i, j = np.triu_indices(n, k=1)
    return i.astype(np.int32), j.astype(np.int32)


def rm_weights(surface, nodes: np.ndarray, i: np.ndarray, j: np.ndarray, quadrature: int) -> np.ndarray:
    """Riemannian edge weights: surface lengths of the plane segments by Gauss-Legendre quadrature.

    Parameters
    ----------
    surface : Surface
    nodes : (N, 2) float
    i, j : (E,) int
        Edge end points.
    quadrature : int
        Gauss-Legendre order.

    Returns
    -------
    weights : (E,) float
    """
    weights = np.empty(len(i))
    for lo in range(0, len(i), _WEIGH_CHUNK):
        hi = lo + _WEIGH_CHUNK
        weights[lo:hi] = quadrature_lengths(surface, nodes[i[lo:hi]], nodes[j[lo:hi]], quadrature)
    return weights


def chord_weights(lifted: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """The paper's baseline weights: 3-D Euclidean distances between lifted nodes.

    Parameters
    ----------
    lifted : (N, 3) float
        Nodes ``(x, y, z(x, y))``.
    i, j : (E,) int

    Returns
    -------
    weights : (E,) float
    """
    return np.linalg.norm(lifted[j] - lifted[i], axis=1)


def edge_graph(n: int, i: np.ndarray, j: np.ndarray, weights: np.ndarray) -> sp.csr_array:
    """An undirected graph as the upper-triangle CSR of shape (n, n).

    Zero weights (coincident nodes) stay explicit edges, which csgraph honours.
    ``i`` must be sorted (as every ``*_pairs`` function returns it).
    """
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(i, minlength=n), out=indptr[1:])
    return sp.csr_array((weights, j, indptr), shape=(n, n))
