"""Which pairs of roadmap nodes are joined.

Every ``*_pairs`` function returns each undirected edge once, as int32 arrays
``i < j`` sorted by (i, j); :func:`symmetric_graph` stores both directions of
every edge as a ``scipy.sparse.csr_array``, which the searches run on as a
directed graph.

Joining (this module) and weighing (:mod:`rmdijkstra.costs`) are separate,
so every cost works on every graph.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

__all__ = [
    "GRAPHS",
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
]

#: Which pairs of roadmap nodes are joined.
GRAPHS = ("complete", "knn", "radius", "lattice")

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


def knn_pairs(nodes: np.ndarray, k: int, *, tree: cKDTree | None = None, return_kth: bool = False):
    """Undirected edges joining every node to its ``k`` nearest neighbours in the plane.

    Parameters
    ----------
    nodes : (N, 2) float
    k : int
        Neighbours per node, 0 <= k <= N - 1.
    tree : scipy.spatial.cKDTree, optional
        A k-d tree of ``nodes`` already built (one is built when None).
    return_kth : bool
        Also return each node's k-th nearest neighbour.

    Returns
    -------
    i, j : (E,) int32
        Each edge once, with ``i < j``, sorted by (i, j).
    kth : (N,) int
        Only with ``return_kth``: the id of each node's k-th nearest other node.
    """
    n = len(nodes)
    neighbours = (cKDTree(nodes) if tree is None else tree).query(nodes, k=k + 1)[1]
    neighbours = np.asarray(neighbours).reshape(n, k + 1)
    rows = np.repeat(np.arange(n), k + 1)
    cols = neighbours.reshape(-1)
    keep = rows != cols  # drop each node itself (also when duplicates reorder it)
    i, j = np.minimum(rows, cols)[keep], np.maximum(rows, cols)[keep]
    key = np.unique(i.astype(np.int64) * n + j)
    pairs = (key // n).astype(np.int32), (key % n).astype(np.int32)
    return (*pairs, neighbours[:, -1]) if return_kth else pairs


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
    n = nx * ny
    key = np.unique(np.minimum(i, j).astype(np.int64) * n + np.maximum(i, j))
    return (key // n).astype(np.int32), (key % n).astype(np.int32)


def complete_pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Every pair ``i < j`` of ``n`` nodes (the paper's complete graph), int32, sorted."""
    i, j = np.triu_indices(n, k=1)
    return i.astype(np.int32), j.astype(np.int32)


def symmetric_graph(n: int, i: np.ndarray, j: np.ndarray, weights: np.ndarray,
                    reverse: np.ndarray | None = None) -> sp.csr_array:
    """Both directions of every edge ``i[e] - j[e]`` as a CSR array of shape (n, n).

    The searches run on it as a directed graph, which spares csgraph the
    symmetrising copy it makes for ``directed=False`` on every call. Zero
    weights (coincident nodes) stay explicit entries, which csgraph takes as edges;
    infinite ones (through impassable terrain, or too steep that way) are left out.

    Parameters
    ----------
    n : int
    i, j : (E,) int
    weights : (E,) float
        From ``i[e]`` to ``j[e]``.
    reverse : (E,) float, optional
        From ``j[e]`` to ``i[e]``, where it differs (a slope limit that climbs and descends differently).
    """
    rows, cols = np.concatenate([i, j]), np.concatenate([j, i])
    data = np.concatenate([weights, weights if reverse is None else reverse])
    passable = np.isfinite(data)
    if not passable.all():
        rows, cols, data = rows[passable], cols[passable], data[passable]
    order = np.lexsort((cols, rows))
    rows, cols = rows[order], cols[order]
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    return sp.csr_array((data[order], cols.astype(np.int32), indptr), shape=(n, n))
