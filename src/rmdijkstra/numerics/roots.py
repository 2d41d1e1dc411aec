"""Roots and maxima of many functions at once, each in its own bracket, knowing no surface.

Each finder takes ``f``, a vectorised function of the brackets' parameter: for the maxima ``f(s)``, ``s``
of shape (C,) or (C, G) (G points in each of the C brackets), returns values of the same shape, row c for
bracket c; for the roots ``f(rows, s)``, ``rows`` and ``s`` (C',), the brackets still open and a point in each.
Every step is one call of ``f`` on all brackets still open, so the number of calls, not of points, is what
a step costs on a surface whose every evaluation has a fixed overhead (a geographic raster's projection).

- :func:`bracketed_roots`: Chandrupatla's method (bisection safeguarded inverse quadratic interpolation),
  superlinear on smooth functions, never leaving the bracket; :func:`bisected_roots`, plain bisection.
- :func:`grid_maxima`: a grid search that shrinks each bracket round its best sample by a fixed factor per
  step; :func:`golden_maxima`, golden-section search, one point per step.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = ["bracketed_roots", "bisected_roots", "grid_maxima", "golden_maxima", "EPS"]

EPS = float(np.finfo(float).eps)
#: Chandrupatla's method stops within this many steps even if a bracket has not closed (a guard: a smooth
#: function's brackets close to the last bits within about ten, and bisection alone needs 64 from [0, 1]).
_MAX_STEPS = 100
#: Golden-section: the bracket shrinks by this factor per step.
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0

Function = Callable[[np.ndarray], np.ndarray]
RowFunction = Callable[[np.ndarray, np.ndarray], np.ndarray]


def bracketed_roots(
    f: RowFunction,
    a: np.ndarray,
    b: np.ndarray,
    fa: np.ndarray,
    fb: np.ndarray,
    xtol: float,
    area: np.ndarray | float = 0.0,
) -> np.ndarray:
    """Roots of ``f`` in brackets ``[a, b]`` (C,) where ``f`` changes sign, by Chandrupatla's method.

    Chandrupatla (Adv. Eng. Software 28, 1997), as SciPy's ``find_root``, vectorised over the brackets:
    each step tries the inverse quadratic through the last three points where it is safe, bisection
    otherwise, and keeps a bracket. A bracket is done when it is narrower than ``xtol + 4 eps |s|``, when
    ``f`` is 0 at a point, or when ``2 w |f(x)| <= area`` (w the bracket's width, x its best point). That
    last bounds ``int |f|`` between x and the root, the error of an integral of ``|f|`` cut at x instead:
    where ``f`` is monotone in the bracket, ``|f| <= |f(x)|`` over at most w (the 2 for ``|f|`` counted with
    the wrong sign). Near a root whose values are rounding noise (the rise of a path along a contour) the
    interpolation creeps by half a tolerance a step; this stops it.

    Parameters
    ----------
    f : callable
        ``f(rows (C',), s (C',)) -> (C',)``: at ``s`` in the brackets ``rows`` still open.
    a, b : (C,) float
        The brackets' ends.
    fa, fb : (C,) float
        ``f`` there: ``fa < 0`` where ``fb >= 0`` and the other way round (a zero counts as non-negative).
    xtol : float
        Absolute width in s at which a bracket is closed.
    area : float or (C,) float
        The error in ``int |f|`` accepted at each bracket (0: none).

    Returns
    -------
    (C,) float
        Each bracket's best point (the end of its last bracket where ``|f|`` is smaller).
    """
    x1, f1 = np.array(a, dtype=float), np.array(fa, dtype=float)
    x2, f2 = np.array(b, dtype=float), np.array(fb, dtype=float)
    x3, f3 = x2.copy(), f2.copy()
    t = np.full(x1.shape, 0.5)
    best = np.where(np.abs(f1) < np.abs(f2), x1, x2)
    area = np.broadcast_to(np.asarray(area, dtype=float), x1.shape)
    open_ = np.abs(x2 - x1) > xtol + 4.0 * EPS * np.abs(best)
    for _ in range(_MAX_STEPS):  # a loop over steps, each one call of f on every open bracket
        rows = np.flatnonzero(open_)
        if rows.size == 0:
            break
        p1, g1, p2, g2 = x1[rows], f1[rows], x2[rows], f2[rows]
        x = p1 + t[rows] * (p2 - p1)
        fx = f(rows, x)
        same = (fx < 0.0) == (g1 < 0.0)  # x replaces x1's side: x1 moves to x3; else x1 becomes the far end
        p3, g3 = np.where(same, p1, p2), np.where(same, g1, g2)
        p2, g2 = np.where(same, p2, p1), np.where(same, g2, g1)
        p1, g1 = x, fx
        x1[rows], f1[rows], x2[rows], f2[rows], x3[rows], f3[rows] = p1, g1, p2, g2, p3, g3
        nearer = np.abs(g1) < np.abs(g2)
        best[rows] = np.where(nearer, p1, p2)
        width = np.abs(p2 - p1)
        tol = xtol + 4.0 * EPS * np.abs(best[rows])
        done = (width <= tol) | (g1 == 0.0) | (2.0 * width * np.minimum(np.abs(g1), np.abs(g2)) <= area[rows])
        best[rows] = np.where(g1 == 0.0, p1, best[rows])
        open_[rows] = ~done
        with np.errstate(divide="ignore", invalid="ignore"):
            xi = (p1 - p2) / (p3 - p2)
            phi = (g1 - g2) / (g3 - g2)
            alpha = (p3 - p1) / (p2 - p1)
            quadratic = ((1.0 - np.sqrt(1.0 - xi)) < phi) & (phi < np.sqrt(xi))
            step = g1 / (g1 - g2) * g3 / (g3 - g2) - alpha * g1 / (g3 - g1) * g2 / (g2 - g3)
            least = np.minimum(0.5 * tol / width, 0.5)  # never closer to an end than half the tolerance
        t[rows] = np.clip(np.where(quadratic & np.isfinite(step), step, 0.5), least, 1.0 - least)
    return best


def bisected_roots(f: RowFunction, a: np.ndarray, b: np.ndarray, a_negative: np.ndarray, width: float, steps: int):
    """Roots of ``f`` in brackets ``[a, b]`` (C,) by bisection, all at once, until each is ``width`` wide.

    ``a_negative`` (C,) bool: whether ``f(a) < 0`` (a zero counts as non-negative). At most ``steps``
    halvings. Returns each last bracket's middle, (C,).
    """
    a, b = np.array(a, dtype=float), np.array(b, dtype=float)
    rows = np.arange(a.size)
    for _ in range(steps):  # every bracket halves per step, all at once
        if not np.any(b - a > width):
            break
        middle = 0.5 * (a + b)
        same = (f(rows, middle) < 0.0) == a_negative
        a, b = np.where(same, middle, a), np.where(same, b, middle)
    return 0.5 * (a + b)


def grid_maxima(f: Function, a: np.ndarray, b: np.ndarray, points: int, steps: int) -> np.ndarray:
    """The largest value of ``f`` found in each bracket ``[a, b]`` (C,) by a shrinking grid search.

    Each step samples ``points`` equally spaced points inside every bracket (one call of ``f`` on (C, points))
    and keeps the two spacings round the best: where ``f`` is unimodal in the bracket its maximiser stays
    inside, and the bracket shrinks by ``(points + 1) / 2`` per step. Every value returned is one ``f`` took,
    so it is at most the bracket's maximum, and short of it by about ``f'' h^2 / 2`` for a last half-width h.

    Parameters
    ----------
    f : callable
        ``f(s (C, points)) -> (C, points)``.
    a, b : (C,) float
    points, steps : int

    Returns
    -------
    (C,) float
    """
    a, b = np.array(a, dtype=float), np.array(b, dtype=float)
    fractions = np.arange(1, points + 1) / (points + 1)
    best = np.full(a.shape, -np.inf)
    rows = np.arange(a.size)
    for _ in range(steps):  # a loop over steps, each one call of f on every bracket
        s = a[:, None] + (b - a)[:, None] * fractions[None, :]
        values = f(s)
        top = np.argmax(values, axis=1)
        best = np.maximum(best, values[rows, top])
        spacing = (b - a) / (points + 1)
        centre = s[rows, top]
        a, b = np.maximum(a, centre - spacing), np.minimum(b, centre + spacing)
    return best


def golden_maxima(f: Function, a: np.ndarray, b: np.ndarray, steps: int) -> np.ndarray:
    """The largest value of ``f`` found in each bracket ``[a, b]`` (C,) by golden-section search, one point per
    bracket per step, ``steps`` steps (the bracket shrinks by 0.618 per step). Returns (C,)."""
    a, b = np.array(a, dtype=float), np.array(b, dtype=float)
    c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(steps):  # every candidate's bracket shrinks per step, all at once
        left = fc >= fd  # the maximum is in [a, d]: d becomes b and c becomes d; else the mirror image
        a, b = np.where(left, a, c), np.where(left, d, b)
        new_c = np.where(left, b - _GOLDEN * (b - a), d)
        new_d = np.where(left, c, a + _GOLDEN * (b - a))
        value = f(np.where(left, new_c, new_d))  # one new point per bracket
        fc, fd = np.where(left, value, fd), np.where(left, fc, value)
        c, d = new_c, new_d
    return np.maximum(fc, fd)
