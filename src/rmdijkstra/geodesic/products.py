"""Products of a tall, thin array with a small matrix, in calls that BLAS keeps on the calling thread.

Every element of a curve goes through the same small matrices (differentiation,
interpolation, quadrature weights): ``(K, a) @ (a, b)`` with K the elements and
a, b about 10 to 30. One call for all K is a single BLAS product, which
OpenBLAS hands to all its threads once it is large enough (with OpenBLAS
0.3.31 on two cores, gemm from about 2^19 multiply-adds, between 361 000 and
722 000; gemv from a few 10^5 entries, between 190 000 and 950 000): on a
long route (K of a thousand and more, degree 18) every Newton step would pay
the threads' hand-off, and
hundreds of times that while other processes want the cores (issue 25).
Cut into row chunks below those sizes, each call stays on one thread at full
speed (``np.einsum``, which never calls BLAS, was 5 to 30 times slower at
these sizes). The chunks are whole multiples of the row blocks BLAS kernels
work in, so that each row's result is computed as in one call, float for float.
"""

from __future__ import annotations

import numpy as np

__all__ = ["thin_matmul", "matmul_for"]

# Multiply-adds per matrix-matrix call (M N K) and entries per matrix-vector call (M K): a quarter of the
# smallest sizes OpenBLAS was seen to thread, or less (see above).
_MATRIX_BUDGET = 2**17
_VECTOR_BUDGET = 2**15
# Chunks are multiples of this many rows: BLAS kernels take rows in blocks (OpenBLAS's of 4 to 16), and a
# block cut at a chunk's end would take another kernel, rounding its rows differently.
_ROW_BLOCK = 64


def thin_matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b`` for a tall (m, k) ``a`` and a small (k, n) or (k,) ``b``, in row chunks BLAS runs on one thread.

    Parameters
    ----------
    a : (m, k) float
    b : (k, n) or (k,) float

    Returns
    -------
    (m, n) or (m,) float
        Equal to ``a @ b``.
    """
    m, k = a.shape
    budget = _MATRIX_BUDGET // max(b.shape[1], 1) if b.ndim == 2 else _VECTOR_BUDGET
    rows = max(_ROW_BLOCK, budget // max(k, 1) // _ROW_BLOCK * _ROW_BLOCK)
    if m <= rows:
        return a @ b
    out = np.empty((m, *b.shape[1:]), dtype=np.result_type(a, b))
    for start in range(0, m, rows):  # a few chunks: m / rows calls, not a loop over rows
        np.matmul(a[start : start + rows], b, out=out[start : start + rows])
    return out


def matmul_for(rows: int, inner: int):
    """The product for ``(rows, k) @ (k, n)`` with k, n at most ``inner``: ``np.matmul`` where one call stays
    within the budgets (no chunking to pay for, the common case), else :func:`thin_matmul`."""
    if rows * inner * inner <= _MATRIX_BUDGET and rows * inner <= _VECTOR_BUDGET:
        return np.matmul
    return thin_matmul
