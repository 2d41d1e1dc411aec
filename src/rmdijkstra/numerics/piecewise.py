"""Where paths cross a piecewise smooth surface's breaklines, and the pieces they are cut into there.

A raster's interpolant is smooth inside each cell of its knots and not
across them: a bicubic spline is C² there (its third derivatives jump), a
bilinear one C⁰ (its gradient jumps). A quadrature rule across such a line
converges only algebraically: on a 500 x 500 bicubic raster the smooth
curve's Clenshaw-Curtis rule doubled to 32768 points per element. A surface
that knows its lines says so with a ``breaklines`` attribute, ``(xs, ys)``:
the vertical lines x = xs[i] and the horizontal lines y = ys[j]. Cut there,
every piece of a path is analytic, and Gauss-Legendre panels converge
geometrically on it.

These are the cuts, pure geometry; :func:`rmdijkstra.metric.curve_integral` integrates the pieces.
"""

from __future__ import annotations

import numpy as np

from .quadrature import chebyshev_points

__all__ = [
    "breaklines",
    "creases",
    "crossings",
    "cut_segments",
    "split_polyline",
    "element_crossings",
    "element_pieces",
]

# Cuts of one segment closer than this (in its parameter) are one.
SAME_CUT = 1e-12
# Points per degree of an element at which its crossings of the lines are bracketed ...
BRACKET_POINTS_PER_DEGREE = 4
# ... then placed by this many Newton steps on the element's polynomial.
_NEWTON_STEPS = 3


def breaklines(surface) -> tuple[np.ndarray, np.ndarray] | None:
    """The surface's ``(xs, ys)`` breaklines, sorted, or None where it has none (it is smooth)."""
    return _sorted_lines(getattr(surface, "breaklines", None))


def creases(surface) -> tuple[np.ndarray, np.ndarray] | None:
    """The surface's ``(xs, ys)`` creases, sorted: the breaklines across which its gradient jumps (a
    bilinear raster's), or None where it is C¹ (a bicubic raster is C² across its knots)."""
    return _sorted_lines(getattr(surface, "creases", None))


def _sorted_lines(lines) -> tuple[np.ndarray, np.ndarray] | None:
    if lines is None:
        return None
    xs, ys = (np.sort(np.asarray(v, dtype=float)) for v in lines)
    return (xs, ys) if len(xs) or len(ys) else None


def crossings(lines: np.ndarray, start: np.ndarray, end: np.ndarray, margin: float = 0.0):
    """Where straight runs from ``start`` to ``end`` (one coordinate, (E,) each) cross the sorted ``lines``.

    Only crossings strictly between the ends, each end more than ``margin``
    from the line. Returns, ragged over the runs, the run of each crossing,
    its parameter t in (0, 1) and the line's value.
    """
    lo, hi = np.minimum(start, end) + margin, np.maximum(start, end) - margin
    first = np.searchsorted(lines, lo, side="right")
    count = np.maximum(np.searchsorted(lines, hi, side="left") - first, 0)
    run = np.repeat(np.arange(len(start)), count)
    offsets = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    value = lines[first[run] + offsets]
    return run, (value - start[run]) / (end[run] - start[run]), value


def cut_segments(a: np.ndarray, b: np.ndarray, lines) -> tuple[np.ndarray, np.ndarray]:
    """Each segment ``a[e] -> b[e]``'s start and its crossings of the breaklines, in order.

    Returns
    -------
    owner : (C,) int
        The segment of each cut, ascending.
    t : (C,) float
        Its parameter on the segment: 0 for the start, then each crossing, increasing within a segment.
    """
    sx, tx, _ = crossings(lines[0], a[:, 0], b[:, 0])
    sy, ty, _ = crossings(lines[1], a[:, 1], b[:, 1])
    owner = np.concatenate([np.arange(len(a)), sx, sy])
    t = np.concatenate([np.zeros(len(a)), tx, ty])
    order = np.lexsort((t, owner))
    return owner[order], t[order]


def split_polyline(vertices: np.ndarray, lines) -> tuple[np.ndarray, np.ndarray]:
    """The polyline with a vertex added wherever a segment crosses a breakline.

    Returns
    -------
    points : (M, 2) float
        The vertices, in order, crossings included.
    owner : (M - 1,) int
        The original segment each new segment lies on.
    """
    a, b = vertices[:-1], vertices[1:]
    owner, t = cut_segments(a, b, lines)
    # A segment through a grid node crosses two lines at once: one cut there, not a piece of length zero
    # (whose quadrature points would all sit on the node, rounded to either side of it).
    distinct = np.r_[True, (owner[1:] != owner[:-1]) | (t[1:] - t[:-1] > SAME_CUT)]
    owner, t = owner[distinct], t[distinct]
    points = a[owner] + t[:, None] * (b[owner] - a[owner])
    return np.vstack([points, vertices[-1:]]), owner


def element_crossings(curve, lines, margin: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every crossing of a SpectralCurve's elements with the lines (by more than ``margin`` either side).

    Bracketed between the element's points at :data:`BRACKET_POINTS_PER_DEGREE`
    times its degree (between two such close points the curve is nearly
    straight), then placed by Newton's method on the element's polynomial.

    Returns
    -------
    element : (C,) int
    s : (C,) float
        The crossing's local parameter on its element, in [0, 1].
    axis : (C,) int
        0 where it crosses a line x = value, 1 where y = value.
    value : (C,) float
        The line's coordinate.
    """
    K, N = curve.elements, BRACKET_POINTS_PER_DEGREE * curve.degree
    points = curve.quadrature(N)[0].reshape(K, N + 1, 2)  # t increasing within each element
    s_nodes = chebyshev_points(N)
    a, b = points[:, :-1].reshape(-1, 2), points[:, 1:].reshape(-1, 2)
    elements, positions, axes, values = [], [], [], []
    for axis in (0, 1):  # the two families of lines
        run, fraction, value = crossings(lines[axis], a[:, axis], b[:, axis], margin)
        element, j = run // N, run % N
        left, right = s_nodes[j], s_nodes[j + 1]
        s = left + fraction * (right - left)
        for _ in range(_NEWTON_STEPS):
            t = np.clip(curve.breaks[element] + s * curve.widths[element], 0.0, 1.0)
            where, velocity = curve.evaluate(t)
            slope = velocity[:, axis] * curve.widths[element]
            with np.errstate(divide="ignore", invalid="ignore"):
                step = np.where(slope != 0.0, (where[:, axis] - value) / slope, 0.0)
            s = np.clip(s - step, left, right)
        elements.append(element)
        positions.append(s)
        axes.append(np.full(len(element), axis))
        values.append(value)
    return np.concatenate(elements), np.concatenate(positions), np.concatenate(axes), np.concatenate(values)


def element_pieces(
    elements: int, cut_element: np.ndarray, cut_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pieces into which cuts divide a curve's elements: each element from cut to cut.

    Parameters
    ----------
    elements : int
        K, the curve's number of elements.
    cut_element, cut_s : (C,) int, (C,) float
        Each cut's element and its local parameter there, in [0, 1] (:func:`element_crossings`).

    Returns
    -------
    element : (n,) int
        The element of each piece, ascending.
    lo, hi : (n,) float
        Its ends in the element's local parameter; cuts closer than :data:`SAME_CUT` are one.
    """
    element = np.concatenate([np.arange(elements), np.arange(elements), cut_element])
    s = np.concatenate([np.zeros(elements), np.ones(elements), cut_s])
    order = np.lexsort((s, element))
    element, s = element[order], s[order]
    same = element[1:] == element[:-1]
    element, lo, hi = element[1:][same], s[:-1][same], s[1:][same]
    keep = hi - lo > SAME_CUT
    return element[keep], lo[keep], hi[keep]
