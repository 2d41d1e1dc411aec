"""Quadrature rules and the Chebyshev machinery of spectral elements, on [0, 1], knowing no surface.

- Gauss-Legendre (the paper's Algorithm 1): :func:`gauss_legendre`, the rule of every edge weight.
- Clenshaw-Curtis on the Chebyshev-Lobatto points (:func:`clenshaw_curtis`, :func:`chebyshev_points`),
  the rule of a spectral element's length and energy.
- The spectral matrices of a degree-p element (:func:`spectral_matrices`, :func:`interpolation_matrix`)
  and the Chebyshev transform between values and coefficients (:func:`chebyshev_coefficients`,
  :func:`chebyshev_values`), both by the type-I DCT, and Chebyshev series at arbitrary points, every
  element at once, with their derivatives (:func:`chebyshev_series`).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.fft import dct

from .._validation import as_positive_int, shown
from ..errors import InvalidValueError

__all__ = [
    "MAX_QUADRATURE",
    "as_order",
    "gauss_legendre",
    "clenshaw_curtis",
    "chebyshev_points",
    "spectral_matrices",
    "interpolation_matrix",
    "chebyshev_coefficients",
    "chebyshev_values",
    "chebyshev_series",
]

#: Highest Gauss-Legendre order accepted (more costs time and buys nothing in double precision).
MAX_QUADRATURE = 256
#: Points per chunk of :func:`chebyshev_series`: its bases, (degree + 1) x this, stay in cache.
_SERIES_CHUNK = 1 << 13


def as_order(order, name: str = "quadrature") -> int:
    """``order`` as a Gauss-Legendre order, an integer from 1 to :data:`MAX_QUADRATURE`.

    Parameters
    ----------
    order : int
    name : str
        The parameter's name, for messages.

    Returns
    -------
    order : int
    """
    order = as_positive_int(order, name)
    if order > MAX_QUADRATURE:
        raise InvalidValueError(f"{shown(name)} must be at most {MAX_QUADRATURE}, got {order}")
    return order


@lru_cache(maxsize=64)
def leggauss01(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [0, 1], (order,) each, read-only and cached (order not checked)."""
    nodes, weights = np.polynomial.legendre.leggauss(order)
    # Map [-1, 1] affinely onto [0, 1], as in the paper's Algorithm 1.
    nodes, weights = 0.5 * (nodes + 1.0), 0.5 * weights
    nodes.setflags(write=False)
    weights.setflags(write=False)
    return nodes, weights


def gauss_legendre(order: int, a: float = 0.0, b: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on ``[a, b]`` (the paper's Algorithm 1).

    Exact for polynomials of degree ``2 * order - 1``. The nodes on [0, 1]
    are computed once per order and cached.

    Parameters
    ----------
    order : int
        Number of nodes, >= 1.
    a, b : float
        Interval of integration.

    Returns
    -------
    nodes, weights : (order,) float
        ``sum(weights * f(nodes))`` approximates ``int_a^b f``.

    Examples
    --------
    >>> nodes, weights = gauss_legendre(2)
    >>> nodes.round(6).tolist(), weights.tolist()  # 1/2 -+ sqrt(3)/6
    ([0.211325, 0.788675], [0.5, 0.5])
    >>> round(float((weights * nodes**3).sum()), 15)  # exact to degree 3: the integral of t^3 over [0, 1]
    0.25
    """
    nodes, weights = leggauss01(as_order(order))
    return a + (b - a) * nodes, (b - a) * weights


@lru_cache(maxsize=32)
def clenshaw_curtis(P: int) -> np.ndarray:
    """Clenshaw-Curtis weights for the P + 1 Chebyshev-Lobatto points of [0, 1] (from t = 0).

    Waldvogel's formula (BIT 46, 2006): one inverse FFT, O(P log P) time and
    O(P) memory, so the length can use many thousand points.

    Parameters
    ----------
    P : int
        Number of intervals, >= 2.

    Returns
    -------
    weights : (P + 1,) float
        Read-only; ``sum(weights * f(chebyshev_points(P)))`` approximates ``int_0^1 f``.
    """
    odd = np.arange(1, P, 2)
    n_odd, m = len(odd), P - len(odd)
    v0 = np.concatenate([2.0 / odd / (odd - 2), [1.0 / odd[-1]], np.zeros(m)])
    v2 = -v0[:-1] - v0[:0:-1]
    g0 = -np.ones(P)
    g0[n_odd] += P
    g0[m] += P
    w = np.fft.ifft(v2 + g0 / (P * P - 1 + P % 2)).real
    w = 0.5 * np.concatenate([w, w[:1]])  # [-1, 1] -> [0, 1]
    w.setflags(write=False)
    return w


@lru_cache(maxsize=64)
def spectral_matrices(p: int):
    """Degree-p nodes on [0, 1], the differentiation matrix d/dt, and the energy matrix ``A = D^T W D``.

    Returns
    -------
    t : (p + 1,) float
        Chebyshev-Lobatto points of [0, 1], increasing.
    D : (p + 1, p + 1) float
        Values of d/dt of the interpolant at the nodes, from the values.
    A : (p + 1, p + 1) float
        ``int_0^1 (d/dt u)^2 dt = u^T A u`` for the interpolant u (Clenshaw-Curtis weights W).
    """
    theta = np.pi * np.arange(p + 1) / p
    x = np.cos(theta)  # from 1 down to -1, so t = (1 - x) / 2 runs from 0 up to 1
    c = np.r_[2.0, np.ones(p - 1), 2.0] * (-1.0) ** np.arange(p + 1)
    dx = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (dx + np.eye(p + 1))
    D -= np.diag(D.sum(axis=1))
    D *= -2.0  # d/dt = -2 d/dx
    w = clenshaw_curtis(p)
    t = 0.5 * (1.0 - x)
    A = D.T @ (w[:, None] * D)
    for array in (t, D, A):
        array.setflags(write=False)
    return t, D, A


def chebyshev_points(p: int) -> np.ndarray:
    """The p + 1 Chebyshev-Lobatto points of [0, 1], increasing: (p + 1,) float."""
    return spectral_matrices(p)[0]


def chebyshev_values(coefficients: np.ndarray, N: int) -> np.ndarray:
    """Chebyshev series (K, n, c) at the N + 1 Lobatto points of each element (x from 1 to -1): (K, N + 1, c)."""
    padded = np.zeros((*coefficients.shape[:1], N + 1, *coefficients.shape[2:]))
    n = min(coefficients.shape[1], N + 1)
    padded[:, :n] = coefficients[:, :n]
    padded[:, 1:-1] *= 0.5  # DCT-I doubles the interior terms
    return dct(padded, type=1, axis=1)


def chebyshev_coefficients(values: np.ndarray) -> np.ndarray:
    """Chebyshev coefficients in x = 1 - 2s of values at the Lobatto points, per element: (K, p + 1, ...)."""
    p = values.shape[1] - 1
    coefficients = dct(values, type=1, axis=1) / p
    coefficients[:, 0] /= 2
    coefficients[:, -1] /= 2
    return coefficients


@lru_cache(maxsize=64)
def interpolation_matrix(p: int, q: int) -> np.ndarray:
    """(q + 1, p + 1): values at the degree-q Lobatto points of the interpolant through the degree-p ones.

    The curve's own Chebyshev transform (:meth:`SpectralCurve.resampled`'s) applied to the unit vectors.
    """
    P = chebyshev_values(chebyshev_coefficients(np.eye(p + 1)[None]), q)[0]
    P.setflags(write=False)
    return P


def chebyshev_series(coefficients: np.ndarray, rows: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev series ``coefficients`` (K, n, c) of rows ``rows`` (M,) at ``x`` (M,) in [-1, 1], and d/dx.

    Every element at once: the bases ``T_k(x)`` and ``T_k'(x)`` of all the points by the three-term
    recurrence (``T_{k+1} = 2x T_k - T_{k-1}``, and its derivative ``T'_{k+1} = 2 T_k + 2x T'_k - T'_{k-1}``),
    each step one operation on all points, then one gather of each point's coefficients and one contraction
    each (Clenshaw's recurrence gathered every point's coefficients once per degree: most of its time). The
    constant term (which holds a curve's origin, possibly large) is added last, so the others keep every digit.

    Returns
    -------
    values, derivatives : (M, c) float
    """
    n, columns = coefficients.shape[1], coefficients.shape[2]
    by_column = np.ascontiguousarray(coefficients.transpose(2, 1, 0))  # (c, n, K): each column's terms in rows
    values = np.empty((len(rows), columns))
    derivatives = np.empty_like(values)
    for lo in range(0, len(rows), _SERIES_CHUNK):  # a loop over chunks of points, which bound the bases' memory
        chunk = slice(lo, lo + _SERIES_CHUNK)
        t = x[chunk]
        basis, slope = np.empty((n, t.size)), np.empty((n, t.size))
        basis[0], slope[0] = 1.0, 0.0
        if n > 1:
            basis[1], slope[1] = t, 1.0
        for k in range(1, n - 1):  # a loop over the degree, each step on every point
            basis[k + 1] = 2.0 * t * basis[k] - basis[k - 1]
            slope[k + 1] = 2.0 * basis[k] + 2.0 * t * slope[k] - slope[k - 1]
        own = np.take(by_column, rows[chunk], axis=2)  # (c, n, m): every point's coefficients, gathered once
        for column in range(columns):  # x and y: contiguous products summed over the degree
            values[chunk, column] = (basis[1:] * own[column, 1:]).sum(axis=0) + own[column, 0]
            derivatives[chunk, column] = (slope[1:] * own[column, 1:]).sum(axis=0)
    return values, derivatives
