"""Symmetric systems assembled element by element along a spectral-element curve, solved by static condensation.

A chain of K elements of degree p, the unknowns ordered node by node
(x, then y): element k holds the 2 (p + 1) unknowns from ``2 p k`` on, and
neighbouring elements share their end node. The matrix is the sum of the
elements' local blocks. An element's 2 (p - 1) interior unknowns meet only
its own two end nodes, so they are eliminated element by element (the
finite-element method's static condensation: batched dense solves, one small
matrix each), leaving the Schur complement on the K + 1 break nodes, a
banded matrix of half-bandwidth 3 (two unknowns a node, two nodes an element).
The elimination is a congruence: the matrix is positive definite exactly
when every element's interior block and that reduced matrix are, so a failed
factorisation still tells Newton's method that its Hessian is indefinite.

Why not one banded Cholesky (LAPACK's dpbtrf, half-bandwidth 2 p + 1): for
bands from about 20 on, OpenBLAS runs the rank-one updates of every column
(dsyr) on all its threads, a hand-off per column of a few hundred flops;
with numpy's default threads the geodesic ran 5 to 40 times slower than on
one thread, and hundreds of times when another process wanted the cores
(issue 25). The small matrices here are factorised one per call by the
batched solvers (each on one thread), and OpenBLAS keeps a band of 3 on one
thread too; ``tests/test_threads.py`` watches OpenBLAS's worker threads stay
idle. Nothing here sets threads: the library never changes process-wide state.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.linalg import cho_solve_banded, cholesky_banded

__all__ = ["ElementSystem"]

# The reduced matrix couples the two unknowns of a break node with its neighbours': this half-bandwidth.
_REDUCED_BAND = 3
# An element's end unknowns in its local block: its first node (x, y) and its last.
_ENDS_PER_ELEMENT = 4


@lru_cache(maxsize=32)
def _layout(K: int, p: int):
    """Where things are for K elements of degree p (all cached, read-only).

    Returns
    -------
    interior : (K, 2 (p - 1)) int
        The global unknowns inside each element.
    ends : (K, 4) int
        Each element's end unknowns in the reduced (break-node) numbering: ``2 k`` to ``2 k + 3``.
    local_ends, local_interior : (4,) and (2 (p - 1),) int
        Their places in the local block.
    flat : (K * 10,) int
        Each element's upper-triangle reduced entries' flat index in the (4, 2 (K + 1)) upper band.
    rows, cols : (10,) int
        Those entries in the element's 4 x 4 reduced block.
    """
    m = 2 * (p + 1)
    local_interior = np.arange(2, m - 2)
    local_ends = np.r_[0, 1, m - 2, m - 1]
    interior = 2 * p * np.arange(K)[:, None] + local_interior[None, :]
    ends = 2 * np.arange(K)[:, None] + np.arange(_ENDS_PER_ELEMENT)[None, :]
    rows, cols = np.triu_indices(_ENDS_PER_ELEMENT)
    n = 2 * (K + 1)
    global_rows, global_cols = ends[:, rows], ends[:, cols]
    flat = ((_REDUCED_BAND + global_rows - global_cols) * n + global_cols).reshape(-1)
    arrays = (interior, ends, local_ends, local_interior, flat, rows, cols)
    for array in arrays:
        array.setflags(write=False)
    return arrays


class ElementSystem:
    """The symmetric matrix of a chain of elements' local blocks, some unknowns held.

    A held unknown's row and column are those of the identity (the ends, a
    coordinate at a bound, a break held on a crease): its step is its right-hand side.

    Parameters
    ----------
    blocks : (K, 2 (p + 1), 2 (p + 1)) float
        Each element's local block, its unknowns interleaved node by node (x, y); symmetric.
    held : (2 (K p + 1),) bool
        The unknowns held.
    """

    def __init__(self, blocks: np.ndarray, held: np.ndarray) -> None:
        K, m, _ = blocks.shape
        p = m // 2 - 1
        self.elements, self.degree = K, p
        self.size = 2 * (K * p + 1)
        self.held = np.asarray(held, bool)
        (self._interior, self._ends, local_ends, local_interior, self._flat, self._rows,
         self._cols) = _layout(K, p)
        global_index = 2 * p * np.arange(K)[:, None] + np.arange(m)[None, :]
        free = ~self.held[global_index]  # (K, m)
        # Held unknowns' rows and columns are zeroed in every block that holds them (their unit diagonal
        # goes in once, below), so that an end shared by two elements is the identity's, not twice it.
        kept = blocks * (free[:, :, None] & free[:, None, :])
        self._inner = kept[:, local_interior[:, None], local_interior[None, :]]  # (K, mi, mi)
        held_inner = ~free[:, local_interior]
        diagonal = np.arange(len(local_interior))
        inner_diagonal = self._inner[:, diagonal, diagonal]
        inner_diagonal[held_inner] = 1.0
        self._inner[:, diagonal, diagonal] = inner_diagonal
        self._coupling = kept[:, local_interior[:, None], local_ends[None, :]]  # (K, mi, 4)
        self._outer = kept[:, local_ends[:, None], local_ends[None, :]]  # (K, 4, 4)
        reduced = 2 * (K + 1)
        self._break_unknowns = (2 * p * np.arange(K + 1)[:, None] + np.arange(2)[None, :]).reshape(-1)
        self._held_breaks = self.held[self._break_unknowns]  # (2 (K + 1),)
        outer_diagonal = np.bincount(self._ends.reshape(-1), np.diagonal(self._outer, axis1=1, axis2=2).reshape(-1),
                                     minlength=reduced)
        outer_diagonal[self._held_breaks] = 1.0
        self._diagonal = (inner_diagonal, outer_diagonal)

    def diagonal_scale(self) -> float:
        """The largest diagonal entry's size (held unknowns' 1 included); 1 for a zero diagonal."""
        inner, outer = self._diagonal
        largest = max(float(np.max(np.abs(outer))), float(np.max(np.abs(inner), initial=0.0)))
        return largest or 1.0

    def solve(self, rhs: np.ndarray, shift: float = 0.0) -> np.ndarray | None:
        """``(M + shift I)^-1 rhs``, or None where ``M + shift I`` is not positive definite.

        Parameters
        ----------
        rhs : (n,) or (n, r) float
        shift : float
            Added to every diagonal entry (the held unknowns' too).

        Returns
        -------
        (n,) or (n, r) float, or None
        """
        columns = rhs.reshape(self.size, -1)
        inner = self._inner
        if shift:
            inner = inner + shift * np.eye(inner.shape[1])
        if inner.shape[1]:
            try:
                np.linalg.cholesky(inner)  # only whether every interior block is definite: solve's LU is as exact
            except np.linalg.LinAlgError:
                return None
            eliminated = np.linalg.solve(inner, np.concatenate([self._coupling, columns[self._interior]], axis=2))
        else:  # degree 1: no interior unknowns
            eliminated = np.zeros((self.elements, 0, _ENDS_PER_ELEMENT + columns.shape[1]))
        through, inner_part = eliminated[..., :_ENDS_PER_ELEMENT], eliminated[..., _ENDS_PER_ELEMENT:]
        transposed = np.swapaxes(self._coupling, 1, 2)
        schur = self._outer - transposed @ through  # (K, 4, 4)
        reduced = 2 * (self.elements + 1)
        band = np.bincount(self._flat, schur[:, self._rows, self._cols].reshape(-1),
                           minlength=(_REDUCED_BAND + 1) * reduced).reshape(_REDUCED_BAND + 1, reduced)
        band[_REDUCED_BAND, self._held_breaks] = 1.0
        if shift:
            band[_REDUCED_BAND] += shift
        moved = transposed @ inner_part  # (K, 4, r): what the interiors pass to the break nodes
        r = columns.shape[1]
        gathered = np.bincount((self._ends[:, :, None] * r + np.arange(r)).reshape(-1), moved.reshape(-1),
                               minlength=reduced * r).reshape(reduced, r)
        outer_rhs = columns[self._break_unknowns] - gathered
        try:
            factor = cholesky_banded(band, lower=False, check_finite=False)
        except np.linalg.LinAlgError:
            return None
        outer = cho_solve_banded((factor, False), outer_rhs, check_finite=False)  # (2 (K + 1), r)
        solution = np.empty_like(columns)
        solution[self._break_unknowns] = outer
        solution[self._interior] = inner_part - through @ outer[self._ends]
        return solution.reshape(rhs.shape)

    def dense(self) -> np.ndarray:
        """(n, n) the matrix itself, held rows and columns the identity's (for tests and diagnostics)."""
        K, p = self.elements, self.degree
        _, _, local_ends, local_interior, _, _, _ = _layout(K, p)
        m = 2 * (p + 1)
        blocks = np.zeros((K, m, m))
        blocks[:, local_interior[:, None], local_interior[None, :]] = self._inner
        blocks[:, local_interior[:, None], local_ends[None, :]] = self._coupling
        blocks[:, local_ends[:, None], local_interior[None, :]] = np.swapaxes(self._coupling, 1, 2)
        blocks[:, local_ends[:, None], local_ends[None, :]] = self._outer
        global_index = 2 * p * np.arange(K)[:, None] + np.arange(m)[None, :]
        matrix = np.zeros((self.size, self.size))
        np.add.at(matrix, (global_index[:, :, None], global_index[:, None, :]), blocks)
        held_breaks = self._break_unknowns[self._held_breaks]
        matrix[held_breaks, held_breaks] = 1.0
        return matrix
