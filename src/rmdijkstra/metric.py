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

import numpy as np
from numpy.typing import ArrayLike

from ._held_warnings import warn as held_warn
from ._validation import _as_int, as_points, as_positive_float, as_positive_int, shown
from .errors import InvalidValueError, SurfaceError
from .numerics.curves import SpectralCurve
from .numerics.piecewise import breaklines, element_crossings, element_pieces, split_polyline

# gauss_legendre and clenshaw_curtis are also imported from here (rmdijkstra.gauss_legendre is public).
from .numerics.quadrature import MAX_QUADRATURE, as_order, clenshaw_curtis, gauss_legendre, leggauss01  # noqa: F401
from .surfaces.coerce import as_surface
from .surfaces.protocol import Surface, evaluate_gradient, evaluate_height

__all__ = [
    "DEFAULT_QUADRATURE",
    "MAX_QUADRATURE",
    "PANEL_QUADRATURE",
    "ADAPTIVE",
    "ADAPTIVE_RTOL",
    "ADAPTIVE_MAX_PANELS",
    "as_quadrature",
    "quadrature_points",
    "adaptive_lengths",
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

#: Quadrature points per chunk: bounds the working memory of segment_lengths to
#: a few MiB (about ten float arrays of this many points) whatever E is. Chunks of
#: 2^16 points (512 KiB arrays, in cache) weigh 30 M edges about 8 % faster than 2^18.
QUADRATURE_CHUNK_POINTS = 1 << 16


# Segments shorter than this are one panel: their gradient is constant to the last bit.
_NEGLIGIBLE_SEGMENT = 1e-290

# A curve of degree P is first measured on this many times P Chebyshev points.
_CURVE_POINTS_PER_DEGREE = 4
# A Clenshaw-Curtis rule needs at least this many intervals (three points).
_FEWEST_CURVE_POINTS = 2

#: Gauss-Legendre order of each panel of the adaptive composite rule in :func:`polyline_length`.
PANEL_QUADRATURE = 16

# A curve on a surface with breaklines: Gauss-Legendre points per piece; a piece whose halves disagree is
# bisected, at most this often, and while at most this many pieces are left to bisect (each round doubles them).
_PIECE_ORDER = 12
_MAX_BISECTIONS = 50  # a kink inside a piece (not at a cut) needs about 40 for 1e-12: two pieces per level
_MAX_PIECES = 1 << 18


#: The quadrature that weighs each segment to a tolerance: Gauss-Legendre panels of order
#: :data:`PANEL_QUADRATURE`, each halved where it and its halves disagree (see :func:`adaptive_lengths`).
ADAPTIVE = "adaptive"

#: Tolerance of an adaptive edge weight, relative to its first estimate: a path's graph cost is then
#: its measured length to about this, a hundred times inside the 1e-6 at which a planner warns that
#: they disagree, and about as close as the fixed order 16 comes on the paper's scenarios (5e-9).
#: Tighter costs more: on three-peaks, 1e-10 takes 25 % more gradient evaluations per edge.
ADAPTIVE_RTOL = 1e-8

#: Finest panel of an adaptive edge weight, as a fraction 1 / ADAPTIVE_MAX_PANELS of the edge: a
#: panel across a kink or a feature narrower than that is kept as it is, and the planner's check of
#: the path's measured length says if that mattered. Only the panels that need it are split, so an
#: edge across one such feature costs about 32 gradient evaluations per level (ten levels here).
ADAPTIVE_MAX_PANELS = 1024


def as_quadrature(order, name: str = "quadrature", *, adaptive: bool = False) -> int | str:
    """``order`` as a Gauss-Legendre order, an integer from 1 to :data:`MAX_QUADRATURE` (or ``"adaptive"``).

    Parameters
    ----------
    order : int or str
    name : str
        The parameter's name, for messages.
    adaptive : bool
        Whether :data:`ADAPTIVE` is accepted too.
    """
    if adaptive and isinstance(order, str):
        if order != ADAPTIVE:
            raise InvalidValueError(
                f"{shown(name)} must be a Gauss-Legendre order from 1 to {MAX_QUADRATURE} or "
                f"{ADAPTIVE!r}, got {order!r}"
            )
        return order
    return as_order(order, name)


def quadrature_points(quadrature: int | str) -> int:
    """Gradient evaluations per segment of a quadrature's largest batch.

    The order, or the adaptive rule's two panels.
    """
    return 2 * PANEL_QUADRATURE if quadrature == ADAPTIVE else int(quadrature)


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
        raise InvalidValueError(
            f"gx and gy must have one shape (or broadcast), got {gx.shape} and {gy.shape}"
        ) from None
    h = np.empty((*gx.shape, 2, 2))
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
        # Singular values (inf * 0 along an axis) make nan, which is the point: no warning for them. Slopes
        # beyond 1e154 overflow their square: the SurfaceError below says so, numpy's warning would say it first.
        with np.errstate(over="ignore"), np.errstate(invalid="ignore") if not finite else contextlib.nullcontext():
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


def segment_lengths(
    surface: Surface, a: ArrayLike, b: ArrayLike, quadrature: int | str = DEFAULT_QUADRATURE
) -> np.ndarray:
    """Surface lengths of straight plane segments ``a[i] -> b[i]`` by Gauss-Legendre quadrature.

    This is the paper's Algorithms 1-2 for many segments in one call. The
    segments are processed in chunks of about 2^16 quadrature points, so the
    working memory stays a few MiB however many segments there are.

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
    quadrature : int or "adaptive"
        Number of Gauss-Legendre nodes per segment, or ``"adaptive"``: each
        segment to :data:`ADAPTIVE_RTOL` by :func:`adaptive_lengths`.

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
    return quadrature_lengths(surface, a, b, as_quadrature(quadrature, adaptive=True))


def quadrature_lengths(
    surface: Surface, a: np.ndarray, b: np.ndarray, quadrature: int | str, finite: bool = True
) -> np.ndarray:
    """:func:`segment_lengths` without checking its input: for the costs, which built it themselves.

    With ``finite`` false, segments on which the gradient is not finite weigh ``inf``.
    """
    if quadrature == ADAPTIVE:
        return adaptive_lengths(surface, a, b, finite=finite)
    nodes, weights = leggauss01(quadrature)
    return _segment_integrals(surface, a, b - a, nodes, weights, finite)


def adaptive_lengths(
    surface: Surface,
    a: np.ndarray,
    b: np.ndarray,
    *,
    rtol: float = ADAPTIVE_RTOL,
    max_panels: int = ADAPTIVE_MAX_PANELS,
    finite: bool = True,
) -> np.ndarray:
    """Surface lengths of segments ``a[e] -> b[e]`` by adaptive Gauss-Legendre quadrature, each to a tolerance.

    Each segment starts as one panel of order :data:`PANEL_QUADRATURE`. A
    panel is compared with the sum of its two halves; where they differ by
    more than its share of the segment's tolerance (``rtol`` times the first
    estimate, times the panel's fraction of the segment) the halves become
    panels in turn, down to ``1 / max_panels`` of the segment. So the work
    goes where the surface varies: a crest, a kink, or a thin wall that a
    fixed order steps over between its nodes is seen as soon as a panel's
    nodes fall on it (with two panels of order 16, for a feature wider than
    about a twentieth of the segment). Vectorised over all panels of all
    segments at once; a segment's weight depends on that segment alone, to
    the last bit.

    Parameters
    ----------
    surface : Surface
    a, b : (E, 2) float
        Segment end points (not checked).
    rtol : float
        Tolerance relative to each segment's first estimate.
    max_panels : int
        Finest panels, as a fraction ``1 / max_panels`` of the segment (a power of 2).
    finite : bool
        With False, a segment on which the gradient is not finite weighs ``inf``.

    Returns
    -------
    lengths : (E,) float
        Never below the plane lengths ``|b - a|`` but by rounding (positive
        weights, integrand >= |b - a|).
    """
    d = b - a
    nodes, weights = gauss_legendre(PANEL_QUADRATURE)
    first = _segment_integrals(surface, a, d, nodes, weights, finite)
    total = np.zeros(len(a))
    budget = rtol * first
    # The panels still to be checked: their segment, start t0 (width 2^-level) and value.
    # Below ~1e-290 a panel's extent would underflow, and the gradient is constant over
    # such a segment to the last bit: one panel is exact. A singular segment stays inf.
    active = (np.hypot(d[:, 0], d[:, 1]) > _NEGLIGIBLE_SEGMENT) & np.isfinite(first)
    total[~active] = first[~active]
    edge = np.flatnonzero(active)
    start, value, width = np.zeros(len(edge)), first[edge], 1.0
    while edge.size:
        half = 0.5 * width
        # The two halves of every active panel in one call: rows (left, right) per panel.
        t = np.column_stack([start, start + half]).reshape(-1)
        segment = np.repeat(edge, 2)
        halves = _segment_integrals(
            surface, a[segment] + t[:, None] * d[segment], half * d[segment], nodes, weights, finite
        ).reshape(-1, 2)
        refined = halves[:, 0] + halves[:, 1]
        with np.errstate(invalid="ignore"):  # inf - inf where a half found a singular point
            done = (np.abs(refined - value) <= budget[edge] * width) | ~np.isfinite(refined)
        if half * max_panels <= 1.0:  # the finest panels: kept as they are
            done[:] = True
        # bincount sums each segment's panels in a fixed order: its weight does not depend on the batch.
        total += np.bincount(edge[done], refined[done], minlength=len(total))
        keep = ~done
        edge, start = np.repeat(edge[keep], 2), np.column_stack([start[keep], start[keep] + half]).reshape(-1)
        value, width = halves[keep].reshape(-1), half
    return total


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
    doubled from four times its degree, on the elements whose lengths still change
    by more than ``rtol`` relative. Where that cannot be reached, an :class:`~rmdijkstra.RMDijkstraWarning`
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
        Curves: most Chebyshev points per element (at least 2).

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
        total, error, converged = curve_integral(
            surface, path, rtol=rtol, max_points=_as_int(max_points, "max_points", _FEWEST_CURVE_POINTS)
        )
        if not converged:
            held_warn(
                f"surface_length: the curve's length did not converge to rtol={rtol:g} with {max_points} "
                "points; the surface is not smooth along the curve"
            )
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
    warn: bool = True,
):
    """The value of :func:`surface_length` for a polyline, optionally with each segment's length.

    Parameters
    ----------
    surface : Surface
    vertices : (m, 2) float
    rtol, max_panels : see :func:`surface_length`.
    per_segment : bool
        Also return the length of each segment.
    warn : bool
        Warn where a segment's quadrature does not converge (the surface is
        not smooth there); a caller that weighs the result itself turns it off.

    Returns
    -------
    length : float
    lengths : (m - 1,) float
        Only when ``per_segment`` is true.
    """
    surface = as_surface(surface)
    rtol = as_positive_float(rtol, "rtol")
    lengths, _ = _polyline_integrals(
        surface, _as_polyline(vertices), rtol, as_positive_int(max_panels, "max_panels"), warn
    )
    total = float(lengths.sum())
    return (total, lengths) if per_segment else total


def _polyline_integrals(surface, vertices, rtol: float, max_panels: int, warn: bool = True):
    """Per-segment lengths and their last changes by adaptive composite Gauss-Legendre; warns where unconverged.

    On a surface with breaklines (a raster) the segments are cut where they cross them first, so that
    every panel lies where the integrand is analytic (see :mod:`rmdijkstra.numerics.piecewise`).
    """
    lines = breaklines(surface)
    split = getattr(surface, "split_polyline", None)  # a surface whose lines are curves cuts its own
    if (lines is not None or split is not None) and len(vertices) > 1:
        points, owner = split(vertices) if split is not None else split_polyline(vertices, lines)
        lengths, errors = _panel_integrals(surface, points, rtol, max_panels, warn)
        count = len(vertices) - 1
        return np.bincount(owner, lengths, minlength=count), np.bincount(owner, errors, minlength=count)
    return _panel_integrals(surface, vertices, rtol, max_panels, warn)


def _panel_integrals(surface, vertices, rtol: float, max_panels: int, warn: bool = True):
    """:func:`_polyline_integrals` on segments taken as they are."""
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
    if todo.size and warn:
        held_warn(
            f"polyline_length: {todo.size} segment(s) did not converge to rtol={rtol:g} "
            f"with {max_panels} panels; the surface may not be smooth there"
        )
    return lengths, errors


def curve_integral(surface, curve, *, rtol: float = 1e-12, max_points: int = 1 << 15) -> tuple[float, float, bool]:
    """Surface length of a smooth plane curve by Clenshaw-Curtis quadrature: (length, last change, converged).

    ``int_0^1 sqrt(|c'|^2 + (grad z(c) . c')^2) dt`` on N + 1 Chebyshev
    points per element of a :class:`~rmdijkstra.geodesic.SpectralCurve`, N
    doubled from four times the degree on every element whose length still
    changes by more than ``rtol`` relative (so the total does too). Only the
    elements that need them get more points: on ``100 sin(10x)`` 24 of 388
    elements needed 768 and 16 needed 1536. It fails to converge within ``max_points`` (per
    element) only where the surface is not smooth along the curve. No
    warning: the refinement reads ``converged`` itself.

    Returns
    -------
    length : float
    change : float
        The sum of the elements' last changes.
    converged : bool
    """
    lines = breaklines(surface)
    if lines is not None:  # a raster: elements cut where they cross its knot lines, each piece analytic
        return curve_integral_piecewise(surface, curve, lines, rtol)
    N = min(_CURVE_POINTS_PER_DEGREE * curve.degree, max_points)
    lengths = _element_lengths(surface, curve, N, np.arange(curve.elements))
    changes = np.full(curve.elements, np.inf)
    active = np.arange(curve.elements)
    while N < max_points:
        N = min(2 * N, max_points)
        finer = _element_lengths(surface, curve, N, active)
        changes[active] = np.abs(finer - lengths[active])
        lengths[active] = finer
        active = active[~(changes[active] <= rtol * finer)]  # a NaN (a degenerate element) stays unconverged
        if active.size == 0:
            return float(lengths.sum()), float(changes.sum()), True
    return float(lengths.sum()), float(changes.sum()), False


def _element_lengths(surface, curve: SpectralCurve, N: int, elements: np.ndarray) -> np.ndarray:
    """(m,) surface lengths of the given elements of a SpectralCurve, each by Clenshaw-Curtis on N + 1 points."""
    return piece_integrals(surface, *curve.quadrature(N, elements), len(elements))[0]


def surface_speed(surface, points: np.ndarray, velocities: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The length integrand ``sqrt(|v|^2 + (grad z . v)^2)`` and the rise ``grad z . v`` along a curve.

    The one integrand of every curve length here (a spectral curve's, a piece's, the profile's).

    Parameters
    ----------
    surface : Surface
    points, velocities : (M, 2) float
        Points c of a plane curve and its velocities v = c' there (per unit of any parameter).

    Returns
    -------
    speed, rise : (M,) float
    """
    gx, gy = evaluate_gradient(surface, points[:, 0], points[:, 1])
    rise = gx * velocities[:, 0] + gy * velocities[:, 1]
    return np.sqrt((velocities**2).sum(axis=1) + rise * rise), rise


def path_speeds(surface, evaluate, piece: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`surface_speed`, the rise and the plane speed ``|v|`` along a path of pieces, in chunks.

    Parameters
    ----------
    surface : Surface
    evaluate : callable
        ``evaluate(piece (M,), s (M,)) -> (points (M, 2), velocities (M, 2))``: the path's pieces, each a
        curve in its own local parameter s (a polyline's segments, a spectral curve's elements).
    piece : int array
        The pieces, broadcast against ``s``.
    s : float array
        Local parameters.

    Returns
    -------
    speed, rise, plane : float arrays of ``s``'s shape
        In chunks of :data:`QUADRATURE_CHUNK_POINTS` points, which bound the working memory; ``plane``
        by ``hypot``.
    """
    shape = s.shape
    piece = np.broadcast_to(piece, shape).reshape(-1)
    s = s.reshape(-1)
    speed, rise, plane = np.empty(s.size), np.empty(s.size), np.empty(s.size)
    for lo in range(0, s.size, QUADRATURE_CHUNK_POINTS):  # a loop over chunks, not points
        hi = lo + QUADRATURE_CHUNK_POINTS
        points, velocities = evaluate(piece[lo:hi], s[lo:hi])
        speed[lo:hi], rise[lo:hi] = surface_speed(surface, points, velocities)
        plane[lo:hi] = np.hypot(velocities[:, 0], velocities[:, 1])
    return speed.reshape(shape), rise.reshape(shape), plane.reshape(shape)


def panel_lengths(
    surface, evaluate, piece: np.ndarray, lo: np.ndarray, width: np.ndarray, order: int = PANEL_QUADRATURE
) -> np.ndarray:
    """Surface lengths of panels ``[lo, lo + width]`` (local s) of a path's pieces, by Gauss-Legendre.

    Parameters
    ----------
    surface : Surface
    evaluate : callable
        The path's pieces, as for :func:`path_speeds`.
    piece : (P,) int
    lo, width : (P,) float
        Each panel's start and width in its piece's s (a width of 0 gives 0).
    order : int
        The Gauss-Legendre order.

    Returns
    -------
    (P,) float
    """
    nodes, _ = gauss_legendre(order)
    speed = path_speeds(surface, evaluate, piece[:, None], lo[:, None] + width[:, None] * nodes)[0]
    return panel_sums(speed, width, order)


def panel_sums(speed: np.ndarray, width: np.ndarray, order: int = PANEL_QUADRATURE) -> np.ndarray:
    """The Gauss-Legendre rule of :func:`panel_lengths` on speeds already sampled at its nodes.

    Parameters
    ----------
    speed : (P, order) float
        :func:`surface_speed` at each panel's nodes ``lo + width * gauss_legendre(order)[0]``.
    width : (P,) float
    order : int

    Returns
    -------
    (P,) float
    """
    _, weights = gauss_legendre(order)
    return width * (speed * weights).sum(axis=1)


def piece_integrals(surface, points, velocities, weights, pieces: int) -> tuple[np.ndarray, np.ndarray]:
    """Surface length and rise ``int grad z . c' dt`` of each of ``pieces`` equal runs of quadrature points.

    ``points``, ``velocities`` (M, 2) and ``weights`` (M,) hold the pieces' rules one after another
    (a curve's elements, :meth:`~rmdijkstra.geodesic.SpectralCurve.quadrature`). Returns two (pieces,) arrays.
    """
    speed, rise = surface_speed(surface, points, velocities)
    return (weights * speed).reshape(pieces, -1).sum(axis=1), (weights * rise).reshape(pieces, -1).sum(axis=1)


def curve_integral_piecewise(surface, curve, lines, rtol: float) -> tuple[float, float, bool]:
    """A SpectralCurve's surface length, its elements cut at the breaklines: (length, last change, converged).

    Each piece (:func:`~rmdijkstra.numerics.piecewise.element_pieces`) is integrated by Gauss-Legendre of
    order :data:`_PIECE_ORDER` and compared with its two halves; pieces whose halves differ by more than
    their share (their width in t) of ``rtol`` times the curve's length are bisected (vectorised over all
    pieces), at most :data:`_MAX_BISECTIONS` times and while at most :data:`_MAX_PIECES` are left; a piece
    that is not finite stops it at once, unconverged.

    Parameters
    ----------
    surface : Surface
    curve : SpectralCurve
    lines : ((nx,) float, (ny,) float)
        The surface's sorted breaklines (:func:`~rmdijkstra.numerics.piecewise.breaklines`).
    rtol : float

    Returns
    -------
    length : float
    change : float
        The sum of the pieces' last changes.
    converged : bool
    """
    own = getattr(surface, "curve_cuts", None)  # a surface whose lines are curves (a geographic raster) cuts its own
    cut_element, cut_s = own(curve) if own is not None else element_crossings(curve, lines)[:2]
    element, lo, hi = element_pieces(curve.elements, cut_element, cut_s)
    nodes, weights = gauss_legendre(_PIECE_ORDER)
    whole = _curve_piece_lengths(surface, curve, element, lo, hi, nodes, weights)
    # Each piece may be off by its share (its width in t) of rtol times the length: the sum is then off by at
    # most rtol times the length. (Relative to the piece's own length, a piece holding a kink never converges:
    # its error and its length both shrink as its width squared.)
    budget = rtol * float(whole.sum())
    total, change = 0.0, 0.0
    for _ in range(_MAX_BISECTIONS):
        middle = 0.5 * (lo + hi)
        left = _curve_piece_lengths(surface, curve, element, lo, middle, nodes, weights)
        right = _curve_piece_lengths(surface, curve, element, middle, hi, nodes, weights)
        halves = left + right
        difference = np.abs(halves - whole)
        if not np.isfinite(halves).all():  # a degenerate piece: no bisection makes it converge
            return total + float(halves.sum()), np.inf, False
        done = difference <= budget * (hi - lo) * curve.widths[element]
        total += float(halves[done].sum())
        change += float(difference[done].sum())
        if done.all():
            return total, change, True
        undone = ~done
        if 2 * int(undone.sum()) > _MAX_PIECES:  # not smooth between the lines after all: stop, unconverged
            break
        element = np.concatenate([element[undone], element[undone]])
        lo, hi = np.concatenate([lo[undone], middle[undone]]), np.concatenate([middle[undone], hi[undone]])
        whole = np.concatenate([left[undone], right[undone]])
    return total + float(whole.sum()), change + float(difference[~done].sum()), False


def _curve_piece_lengths(surface, curve, element, lo, hi, nodes, weights) -> np.ndarray:
    """(n,) surface lengths of the pieces [lo, hi] (local s) of a SpectralCurve's elements, by Gauss-Legendre.

    ``element``, ``lo`` and ``hi`` are (n,); ``nodes`` and ``weights`` a rule on [0, 1].
    """
    width = curve.widths[element]
    s = lo[:, None] + (hi - lo)[:, None] * nodes[None, :]
    t = np.clip(curve.breaks[element][:, None] + s * width[:, None], 0.0, 1.0)
    where, velocity = curve.evaluate(t)
    rule = weights[None, :] * ((hi - lo) * width)[:, None]
    return piece_integrals(surface, where.reshape(-1, 2), velocity.reshape(-1, 2), rule.ravel(), len(element))[0]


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
