"""The pulled-back metric h = I + grad z grad z^T and surface lengths of plane segments.

A plane curve c(t) has
surface length ``L = int sqrt(|c'|^2 + (grad z(c) . c')^2) dt``, which equals
``int sqrt(c'^T h c') dt`` (the paper's eq. II.3) and the length of its lift
``(x, y, z(x, y))`` (the paper's Theorem 1). A straight segment a -> b has
``c' = d = b - a`` for t in [0, 1].
"""

from __future__ import annotations

import contextlib
import math
import warnings
from functools import lru_cache

import numpy as np

from numpy.typing import ArrayLike

from ._validation import as_points, as_positive_float, as_positive_int, shown
from .surfaces.protocol import Surface, as_surface, evaluate_gradient, evaluate_height
from .errors import InvalidValueError, RMDijkstraWarning, SurfaceError, warning_level

__all__ = [
    "DEFAULT_QUADRATURE",
    "MAX_QUADRATURE",
    "PANEL_QUADRATURE",
    "as_quadrature",
    "QUADRATURE_CHUNK_POINTS",
    "gauss_legendre",
    "metric_tensor",
    "segment_lengths",
    "surface_length",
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


# Segments shorter than this are one panel: their gradient is constant to the last bit.
_NEGLIGIBLE_SEGMENT = 1e-290

# A curve of degree P is first measured on this many times P Chebyshev points.
_CURVE_POINTS_PER_DEGREE = 4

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


def _finite_array(value, name: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidValueError(f"{name} must be an array of numbers, got {value!r:.60}") from None
    if not np.all(np.isfinite(array)):
        raise InvalidValueError(f"{name} must be finite, got {array[~np.isfinite(array)].flat[0]!r}")
    return array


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
    gx, gy = _finite_array(gx, "gx"), _finite_array(gy, "gy")
    try:
        gx, gy = np.broadcast_arrays(gx, gy)
    except ValueError:
        raise InvalidValueError(f"gx and gy must have one shape (or broadcast), got {gx.shape} and {gy.shape}") from None
    h = np.empty(gx.shape + (2, 2))
    h[..., 0, 0] = 1.0 + gx * gx
    h[..., 0, 1] = h[..., 1, 0] = gx * gy
    h[..., 1, 1] = 1.0 + gy * gy
    return h


def _segment_integrals(surface, a, d, nodes, weights, finite: bool = True):
    """Quadrature of the length integrand over segments a + t d, t in [0, 1], in chunks.

    ``sqrt(d^T h d) = |d| sqrt(1 + (g . u)^2)`` with the unit direction
    ``u = d / |d|``: the slope along the segment is scale-free, so no square
    of a tiny segment underflows, and the integrand is >= |d| by construction.
    With ``finite`` false, a segment on which the gradient is not finite at a
    node (a singular point of the surface) weighs ``inf`` instead of raising.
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
        gx, gy = evaluate_gradient(surface, x, y, finite=finite)
        # Singular values (inf * 0 along an axis) make nan, which is the point: no warning for them.
        with np.errstate(invalid="ignore") if not finite else contextlib.nullcontext():
            slope = gx * unit[lo:hi, 0, None] + gy * unit[lo:hi, 1, None]  # dz/ds along the segment
            # A row-wise sum (not a BLAS product, whose blocking depends on the chunk's
            # size) makes a segment's weight the same to the last bit whatever chunk it is in.
            out[lo:hi] = plane[lo:hi] * (np.sqrt(1.0 + slope * slope) * weights).sum(axis=1)
        if not finite:
            singular = ~(np.isfinite(gx) & np.isfinite(gy)).all(axis=1)
            out[lo:hi][singular] = np.inf
        if not math.isfinite(out[lo:hi].sum()):  # slopes beyond 1e154 overflow (numpy warns): say what happened
            overflowed = ~np.isfinite(out[lo:hi]) if finite else ~np.isfinite(out[lo:hi]) & ~singular
            if not overflowed.any():
                continue
            bad = lo + int(np.flatnonzero(overflowed)[0])
            raise SurfaceError(
                f"the surface is too steep to measure: the length of the segment from "
                f"({a[bad, 0]:g}, {a[bad, 1]:g}) to ({a[bad, 0] + d[bad, 0]:g}, {a[bad, 1] + d[bad, 1]:g}) "
                "overflows (its slopes exceed 1e154)"
            )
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


def quadrature_lengths(surface: Surface, a: np.ndarray, b: np.ndarray, quadrature: int,
                       finite: bool = True) -> np.ndarray:
    """:func:`segment_lengths` without checking its input: for the costs, which built it themselves.

    With ``finite`` false, segments on which the gradient is not finite weigh ``inf``.
    """
    nodes, weights = _leggauss01(quadrature)
    return _segment_integrals(surface, a, b - a, nodes, weights, finite)


def surface_length(
    surface: Surface,
    path,
    *,
    rtol: float = 1e-12,
    max_panels: int = 4096,
    max_points: int = 1 << 15,
) -> tuple[float, float]:
    """Accurate surface length of a plane path and an estimate of its error, as ``scipy.integrate.quad`` returns them.

    The one function that measures a reported length, independently of any
    search. A polyline's segments are integrated by composite Gauss-Legendre
    quadrature (order 16 per panel), the panels doubled until a segment's
    estimate changes by less than ``rtol`` relative (only unconverged segments
    are recomputed). A smooth curve (a :class:`~rmdijkstra.geodesic.SpectralCurve`)
    is integrated by Clenshaw-Curtis quadrature at Chebyshev points on each element,
    doubled from four times its degree until the total changes by less than
    ``rtol``. Where that cannot be reached, an :class:`~rmdijkstra.RMDijkstraWarning`
    says so and the best estimate is returned.

    Parameters
    ----------
    surface : Surface
        Anything with a vectorised ``gradient(x, y)``.
    path : (m, 2) float or SpectralCurve
        The polyline's vertices in order, or a smooth curve c(t), t in [0, 1].
    rtol : float
        Relative change at which the quadrature stops.
    max_panels : int
        Polylines: most panels per segment.
    max_points : int
        Curves: most Chebyshev points.

    Returns
    -------
    length : float
        The surface length.
    error : float
        The absolute change at the last refinement, which bounds the error of
        the converged (geometrically or faster converging) estimate.
    """
    surface = as_surface(surface)
    rtol = as_positive_float(rtol, "rtol")
    if hasattr(path, "quadrature"):
        total, error, converged = curve_integral(surface, path, rtol=rtol,
                                                 max_points=as_positive_int(max_points, "max_points"))
        if not converged:
            warnings.warn(f"surface_length: the curve's length did not converge to rtol={rtol:g} with {max_points} "
                          "points; the surface is not smooth along the curve", RMDijkstraWarning,
                          stacklevel=warning_level())
        return total, error
    lengths, errors = _polyline_integrals(surface, _as_polyline(path), rtol, as_positive_int(max_panels, "max_panels"))
    return float(lengths.sum()), float(errors.sum())


def polyline_length(
    surface: Surface,
    vertices: ArrayLike,
    *,
    rtol: float = 1e-12,
    max_panels: int = 4096,
    per_segment: bool = False,
):
    """The value of :func:`surface_length` for a polyline, optionally with each segment's length.

    Parameters
    ----------
    surface : Surface
    vertices : (m, 2) float
    rtol, max_panels : see :func:`surface_length`.
    per_segment : bool
        Also return the length of each segment.

    Returns
    -------
    length : float
    lengths : (m - 1,) float
        Only when ``per_segment`` is true.
    """
    surface = as_surface(surface)
    rtol = as_positive_float(rtol, "rtol")
    lengths, _ = _polyline_integrals(surface, _as_polyline(vertices), rtol, as_positive_int(max_panels, "max_panels"))
    total = float(lengths.sum())
    return (total, lengths) if per_segment else total


def _polyline_integrals(surface, vertices, rtol: float, max_panels: int):
    """Per-segment lengths and their last changes by adaptive composite Gauss-Legendre; warns where unconverged."""
    a, d = vertices[:-1], np.diff(vertices, axis=0)
    nodes, weights = gauss_legendre(PANEL_QUADRATURE)
    lengths = _segment_integrals(surface, a, d, nodes, weights)
    errors = np.zeros(len(lengths))
    # Below ~1e-290 a panel's extent would underflow; the gradient is constant over
    # such a segment to the last bit anyway, so one panel is already exact.
    todo = np.flatnonzero(np.hypot(d[:, 0], d[:, 1]) > _NEGLIGIBLE_SEGMENT)
    panels = 1
    while todo.size and panels < max_panels:
        panels *= 2
        # Panel p of segment i covers t in [p/P, (p+1)/P]: a sub-segment of length d/P.
        starts = (a[todo, None, :] + (np.arange(panels)[:, None] / panels) * d[todo, None, :]).reshape(-1, 2)
        sub = np.repeat(d[todo] / panels, panels, axis=0)
        refined = _segment_integrals(surface, starts, sub, nodes, weights).reshape(-1, panels).sum(axis=1)
        errors[todo] = np.abs(refined - lengths[todo])
        converged = errors[todo] <= rtol * refined
        lengths[todo] = refined
        todo = todo[~converged]
    if todo.size:
        warnings.warn(
            f"polyline_length: {todo.size} segment(s) did not converge to rtol={rtol:g} "
            f"with {max_panels} panels; the surface may not be smooth there",
            RMDijkstraWarning,
            stacklevel=warning_level(),
        )
    return lengths, errors


@lru_cache(maxsize=32)
def clenshaw_curtis(P: int) -> np.ndarray:
    """Clenshaw-Curtis weights for the P + 1 Chebyshev-Lobatto points of [0, 1] (from t = 0).

    Waldvogel's formula (BIT 46, 2006): one inverse FFT, O(P log P) time and
    O(P) memory, so the length can use many thousand points.
    """
    odd = np.arange(1, P, 2)
    l, m = len(odd), P - len(odd)
    v0 = np.concatenate([2.0 / odd / (odd - 2), [1.0 / odd[-1]], np.zeros(m)])
    v2 = -v0[:-1] - v0[:0:-1]
    g0 = -np.ones(P)
    g0[l] += P
    g0[m] += P
    w = np.fft.ifft(v2 + g0 / (P * P - 1 + P % 2)).real
    w = 0.5 * np.concatenate([w, w[:1]])  # [-1, 1] -> [0, 1]
    w.setflags(write=False)
    return w


def curve_integral(surface, curve, *, rtol: float = 1e-12, max_points: int = 1 << 15) -> tuple[float, float, bool]:
    """Surface length of a smooth plane curve by Clenshaw-Curtis quadrature: (length, last change, converged).

    ``int_0^1 sqrt(|c'|^2 + (grad z(c) . c')^2) dt`` on N + 1 Chebyshev
    points per element of a :class:`~rmdijkstra.geodesic.SpectralCurve`, N
    doubled from four times the degree until the total changes by less than
    ``rtol`` relative. It fails to converge within ``max_points`` (per
    element) only where the surface is not smooth along the curve. No
    warning: the refinement reads ``converged`` itself.
    """
    previous, N = np.inf, min(_CURVE_POINTS_PER_DEGREE * curve.degree, max_points)
    while True:
        position, velocity, weights = curve.quadrature(N)
        gx, gy = evaluate_gradient(surface, position[:, 0], position[:, 1])
        rise = gx * velocity[:, 0] + gy * velocity[:, 1]
        total = float(weights @ np.sqrt((velocity**2).sum(axis=1) + rise * rise))
        change = abs(total - previous)
        if change <= rtol * total:
            return total, change, True
        if N >= max_points:
            return total, change, False
        previous, N = total, min(2 * N, max_points)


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
