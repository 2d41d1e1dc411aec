"""Lengths on piecewise smooth surfaces: paths split where they cross the surface's breaklines.

A raster's interpolant is smooth inside each cell of its knots and not
across them: a bicubic spline is C² there (its third derivatives jump), a
bilinear one C⁰ (its gradient jumps). A quadrature rule across such a line
converges only algebraically: on a 500 x 500 bicubic raster the smooth
curve's Clenshaw-Curtis rule doubled to 32768 points per element. A surface
that knows its lines says so with a ``breaklines`` attribute, ``(xs, ys)``:
the vertical lines x = xs[i] and the horizontal lines y = ys[j]. Cut there,
every piece of a path is analytic, and Gauss-Legendre panels converge
geometrically on it.
"""

from __future__ import annotations

import numpy as np


__all__ = ["breaklines", "creases", "crossings", "cut_segments", "split_polyline", "element_crossings",
           "curve_integral_piecewise"]

# Cuts of one segment closer than this (in its parameter) are one.
_SAME_CUT = 1e-12
# Gauss-Legendre points per piece of a curve; a piece whose halves disagree is bisected, at most this often,
# and while at most this many pieces are left to bisect (each round doubles them).
_PIECE_ORDER = 12
_MAX_BISECTIONS = 50  # a kink inside a piece (not at a cut) needs about 40 for 1e-12: two pieces per level
_MAX_PIECES = 1 << 18
# Points per degree of an element at which its crossings of the lines are bracketed ...
_BRACKET_POINTS_PER_DEGREE = 4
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
    distinct = np.r_[True, (owner[1:] != owner[:-1]) | (t[1:] - t[:-1] > _SAME_CUT)]
    owner, t = owner[distinct], t[distinct]
    points = a[owner] + t[:, None] * (b[owner] - a[owner])
    return np.vstack([points, vertices[-1:]]), owner


def element_crossings(curve, lines, margin: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every crossing of a SpectralCurve's elements with the lines (by more than ``margin`` either side).

    Bracketed between the element's points at :data:`_BRACKET_POINTS_PER_DEGREE`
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
    from .geodesic.curves import chebyshev_points

    K, N = curve.elements, _BRACKET_POINTS_PER_DEGREE * curve.degree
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
    return tuple(np.concatenate(v) for v in (elements, positions, axes, values))


def _piece_lengths(surface, curve, element, lo, hi, nodes, weights) -> np.ndarray:
    """Surface lengths of the pieces [lo, hi] (local s) of the given elements by Gauss-Legendre."""
    from .metric import piece_integrals

    width = curve.widths[element]
    s = lo[:, None] + (hi - lo)[:, None] * nodes[None, :]
    t = np.clip(curve.breaks[element][:, None] + s * width[:, None], 0.0, 1.0)
    where, velocity = curve.evaluate(t)
    rule = weights[None, :] * ((hi - lo) * width)[:, None]
    return piece_integrals(surface, where.reshape(-1, 2), velocity.reshape(-1, 2), rule.ravel(), len(element))[0]


def curve_integral_piecewise(surface, curve, lines, rtol: float) -> tuple[float, float, bool]:
    """A SpectralCurve's surface length, its elements cut at the breaklines: (length, last change, converged).

    Each piece is integrated by Gauss-Legendre of order :data:`_PIECE_ORDER`
    and compared with its two halves; pieces whose halves differ by more than
    their share (their width in t) of ``rtol`` times the curve's length are
    bisected (vectorised over all pieces), at most
    :data:`_MAX_BISECTIONS` times and while at most :data:`_MAX_PIECES` are
    left; a piece that is not finite stops it at once, unconverged.
    """
    from .metric import gauss_legendre

    own = getattr(surface, "curve_cuts", None)  # a surface whose lines are curves (a geographic raster) cuts its own
    cut_element, cut_s = own(curve) if own is not None else element_crossings(curve, lines)[:2]
    K = curve.elements
    element = np.concatenate([np.arange(K), np.arange(K), cut_element])
    s = np.concatenate([np.zeros(K), np.ones(K), cut_s])
    order = np.lexsort((s, element))
    element, s = element[order], s[order]
    same = element[1:] == element[:-1]
    element, lo, hi = element[1:][same], s[:-1][same], s[1:][same]
    keep = hi - lo > _SAME_CUT
    element, lo, hi = element[keep], lo[keep], hi[keep]
    nodes, weights = gauss_legendre(_PIECE_ORDER)
    whole = _piece_lengths(surface, curve, element, lo, hi, nodes, weights)
    # Each piece may be off by its share (its width in t) of rtol times the length: the sum is then off by at
    # most rtol times the length. (Relative to the piece's own length, a piece holding a kink never converges:
    # its error and its length both shrink as its width squared.)
    budget = rtol * float(whole.sum())
    total, change = 0.0, 0.0
    for _ in range(_MAX_BISECTIONS):
        middle = 0.5 * (lo + hi)
        left = _piece_lengths(surface, curve, element, lo, middle, nodes, weights)
        right = _piece_lengths(surface, curve, element, middle, hi, nodes, weights)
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
