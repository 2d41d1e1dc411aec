"""The pulled-back metric h = I + grad z grad z^T and surface lengths of plane segments.

A plane curve c(t) has
surface length ``L = int sqrt(|c'|^2 + (grad z(c) . c')^2) dt``, which equals
``int sqrt(c'^T h c') dt`` (the paper's eq. II.3) and the length of its lift
``(x, y, z(x, y))`` (the paper's Theorem 1). A straight segment a -> b has
``c' = d = b - a`` for t in [0, 1].
"""

from __future__ import annotations

import warnings
from functools import lru_cache

import numpy as np

from numpy.typing import ArrayLike

from ._validation import as_points, as_positive_int, shown
from .surfaces.protocol import Surface, as_surface, evaluate_gradient, evaluate_height
from .errors import InvalidValueError, RMDijkstraWarning, warning_level

__all__ = [
    "DEFAULT_QUADRATURE",
    "MAX_QUADRATURE",
    "PANEL_QUADRATURE",
    "as_quadrature",
    "QUADRATURE_CHUNK_POINTS",
    "gauss_legendre",
    "metric_tensor",
    "segment_lengths",
    "polyline_length",
    "lift",
]

#: Default Gauss-Legendre order for edge weights, chosen by
#: ``benchmarks/quadrature_order.py`` on the paper's three scenarios: see
#: :func:`segment_lengths` for the figures.
DEFAULT_QUADRATURE = 16

#: Highest Gauss-Legendre order accepted (more costs time and buys nothing in double precision).
MAX_QUADRATURE = 256

#: Quadrature points per chunk: bounds the working memory of segment_lengths to
#: a few tens of MiB (about ten float arrays of this many points) whatever E is.
QUADRATURE_CHUNK_POINTS = 1 << 18


@lru_cache(maxsize=64)
def _leggauss01(order: int) -> tuple[np.ndarray, np.ndarray]:
    nodes, weights = np.polynomial.legendre.leggauss(order)
    # Map [-1, 1] affinely onto [0, 1], as in the paper's Algorithm 1.
    nodes, weights = 0.5 * (nodes + 1.0), 0.5 * weights
    nodes.setflags(write=False)
    weights.setflags(write=False)
    return nodes, weights


#: Gauss-Legendre order of each panel of the adaptive composite rule in :func:`polyline_length`.
PANEL_QUADRATURE = 16


def as_quadrature(order, name: str = "quadrature") -> int:
    """``order`` as a Gauss-Legendre order, an integer from 1 to :data:`MAX_QUADRATURE`."""
    order = as_positive_int(order, name)
    if order > MAX_QUADRATURE:
        raise InvalidValueError(f"{shown(name)} must be at most {MAX_QUADRATURE}, got {order}")
    return order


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
    """
    nodes, weights = _leggauss01(as_quadrature(order))
    return a + (b - a) * nodes, (b - a) * weights


def metric_tensor(gx: ArrayLike, gy: ArrayLike) -> np.ndarray:
    """The metric ``h = I + g g^T`` from the gradient ``g = (gx, gy)``.

    Parameters
    ----------
    gx, gy : (...) float
        Partial derivatives dz/dx and dz/dy.

    Returns
    -------
    h : (..., 2, 2) float
        ``[[1 + gx^2, gx gy], [gx gy, 1 + gy^2]]`` at every point.
    """
    gx, gy = np.broadcast_arrays(np.asarray(gx, dtype=float), np.asarray(gy, dtype=float))
    h = np.empty(gx.shape + (2, 2))
    h[..., 0, 0] = 1.0 + gx * gx
    h[..., 0, 1] = h[..., 1, 0] = gx * gy
    h[..., 1, 1] = 1.0 + gy * gy
    return h


def _segment_integrals(surface, a, d, nodes, weights):
    """Quadrature of the length integrand over segments a + t d, t in [0, 1], in chunks.

    ``sqrt(d^T h d) = |d| sqrt(1 + (g . u)^2)`` with the unit direction
    ``u = d / |d|``: the slope along the segment is scale-free, so no square
    of a tiny segment underflows, and the integrand is >= |d| by construction.
    """
    n = a.shape[0]
    out = np.empty(n)
    chunk = max(1, QUADRATURE_CHUNK_POINTS // nodes.size)
    plane = np.hypot(d[:, 0], d[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(plane[:, None] > 0, d / plane[:, None], 0.0)
    for lo in range(0, n, chunk):
        hi = min(n, lo + chunk)
        # One gradient call for every node of every segment in the chunk: (c, q).
        x = a[lo:hi, 0, None] + nodes * d[lo:hi, 0, None]
        y = a[lo:hi, 1, None] + nodes * d[lo:hi, 1, None]
        gx, gy = evaluate_gradient(surface, x, y)
        slope = gx * unit[lo:hi, 0, None] + gy * unit[lo:hi, 1, None]  # dz/ds along the segment
        # A row-wise sum (not a BLAS product, whose blocking depends on the chunk's
        # size) makes a segment's weight the same to the last bit whatever chunk it is in.
        out[lo:hi] = plane[lo:hi] * (np.sqrt(1.0 + slope * slope) * weights).sum(axis=1)
    return out


def segment_lengths(surface: Surface, a: ArrayLike, b: ArrayLike, quadrature: int = DEFAULT_QUADRATURE) -> np.ndarray:
    """Surface lengths of straight plane segments ``a[i] -> b[i]`` by Gauss-Legendre quadrature.

    This is the paper's Algorithms 1-2 for many segments in one call. The
    segments are processed in chunks of about 2^18 quadrature points, so the
    working memory stays a few tens of MiB however many segments there are.

    The default order, 16, was chosen with ``benchmarks/quadrature_order.py``
    (20 seeds per scenario, the paper's sample counts, complete graph): it is
    the lowest order tried whose graph cost stays within 1e-8 of the chosen
    path's accurately integrated length on all three scenarios (worst 5e-9,
    on four-peaks) and whose path is the order-64 path for every seed. Order 8
    picked a path 5 % longer than order 64's on four-peaks for one seed (a
    long edge across a peak whose nodes miss the summit looks cheap), order 12
    kept the paths but let the graph cost drift 2e-7 from the length; order 16
    costs about 1.7 times order 8's time.

    Parameters
    ----------
    surface : Surface, str or callable
        Anything with a vectorised ``gradient(x, y)`` (see :func:`~rmdijkstra.as_surface`).
    a, b : (E, 2) float
        Segment end points in the plane.
    quadrature : int
        Number of Gauss-Legendre nodes per segment.

    Returns
    -------
    lengths : (E,) float
        Approximate surface lengths; never below the plane lengths ``|b - a|``
        but by rounding (the Gauss weights are positive, sum to 1 within a
        few ulps, and the integrand is >= |b - a|).
    """
    surface = as_surface(surface)
    a, b = as_points(a, "a"), as_points(b, "b")
    if a.shape != b.shape:
        raise InvalidValueError(f"a and b must have the same shape (E, 2), got {a.shape} and {b.shape}")
    return quadrature_lengths(surface, a, b, as_quadrature(quadrature))


def quadrature_lengths(surface: Surface, a: np.ndarray, b: np.ndarray, quadrature: int) -> np.ndarray:
    """:func:`segment_lengths` without checking its input: for callers that built it themselves."""
    nodes, weights = _leggauss01(quadrature)
    return _segment_integrals(surface, a, b - a, nodes, weights)


def polyline_length(
    surface: Surface,
    vertices: ArrayLike,
    *,
    rtol: float = 1e-12,
    max_panels: int = 4096,
    per_segment: bool = False,
):
    """Accurate surface length of a plane polyline, independent of any search.

    Each segment is integrated by composite Gauss-Legendre quadrature (order
    16 per panel), doubling the number of panels until the estimate changes
    by less than ``rtol`` relative; only the segments that have not yet
    converged are recomputed.

    Parameters
    ----------
    surface : Surface
        Anything with a vectorised ``gradient(x, y)``.
    vertices : (m, 2) float
        The polyline's vertices in order.
    rtol : float
        Relative change between two panel counts at which a segment is done.
    max_panels : int
        Most panels per segment; a segment still unconverged there gets a
        :class:`~rmdijkstra.RMDijkstraWarning` (its best estimate is used).
    per_segment : bool
        Also return the length of each segment.

    Returns
    -------
    length : float
        Total surface length.
    lengths : (m - 1,) float
        Per-segment lengths; only when ``per_segment`` is true.
    """
    surface = as_surface(surface)
    vertices = _as_polyline(vertices)
    if not (np.isfinite(rtol) and rtol > 0):
        raise InvalidValueError(f"rtol must be a finite number > 0, got {rtol!r}")
    max_panels = as_positive_int(max_panels, "max_panels")
    a, d = vertices[:-1], np.diff(vertices, axis=0)
    nodes, weights = gauss_legendre(PANEL_QUADRATURE)
    lengths = _segment_integrals(surface, a, d, nodes, weights)
    # Below ~1e-290 a panel's extent would underflow; the gradient is constant over
    # such a segment to the last bit anyway, so one panel is already exact.
    todo = np.flatnonzero(np.hypot(d[:, 0], d[:, 1]) > 1e-290)
    panels = 1
    while todo.size and panels < max_panels:
        panels *= 2
        # Panel p of segment i covers t in [p/P, (p+1)/P]: a sub-segment of length d/P.
        starts = (a[todo, None, :] + (np.arange(panels)[:, None] / panels) * d[todo, None, :]).reshape(-1, 2)
        sub = np.repeat(d[todo] / panels, panels, axis=0)
        refined = _segment_integrals(surface, starts, sub, nodes, weights).reshape(-1, panels).sum(axis=1)
        converged = np.abs(refined - lengths[todo]) <= rtol * refined
        lengths[todo] = refined
        todo = todo[~converged]
    if todo.size:
        warnings.warn(
            f"polyline_length: {todo.size} segment(s) did not converge to rtol={rtol:g} "
            f"with {max_panels} panels; the surface may not be smooth there",
            RMDijkstraWarning,
            stacklevel=warning_level(),
        )
    total = float(lengths.sum())
    return (total, lengths) if per_segment else total


def _as_polyline(vertices) -> np.ndarray:
    vertices = as_points(vertices, "vertices")
    if len(vertices) == 0:
        raise InvalidValueError("vertices must hold at least one point, got an empty (0, 2) array")
    return vertices


def lift(surface: Surface, vertices: ArrayLike, points_per_segment: int = 64) -> np.ndarray:
    """The lifted 3-D curve of a plane polyline, sampled densely along every segment.

    The lift of a straight plane segment is a smooth curve on the surface, so
    the lift of the polyline is the piecewise smooth surface curve whose
    projection is the polyline (the paper's "preimage under the projection").

    Parameters
    ----------
    surface : Surface
        Anything with a vectorised ``height(x, y)``.
    vertices : (m, 2) float
        The polyline's vertices in order.
    points_per_segment : int
        Samples per segment, evenly spaced in the plane (end point shared).

    Returns
    -------
    curve : ((m - 1) * points_per_segment + 1, 3) float
        Points ``(x, y, z(x, y))``; a single vertex gives one point.
    """
    surface = as_surface(surface)
    vertices = _as_polyline(vertices)
    points_per_segment = as_positive_int(points_per_segment, "points_per_segment")
    if len(vertices) == 1:
        plane = vertices
    else:
        t = np.arange(points_per_segment) / points_per_segment
        d = np.diff(vertices, axis=0)
        plane = (vertices[:-1, None, :] + t[None, :, None] * d[:, None, :]).reshape(-1, 2)
        plane = np.vstack([plane, vertices[-1:]])
    z = evaluate_height(surface, plane[:, 0], plane[:, 1])
    return np.column_stack([plane, z])
