"""A raster's bicubic spline, evaluated cell by cell: values and derivatives at scattered points, vectorised.

scipy fits the interpolating spline (``RectBivariateSpline``, FITPACK).
Inside each interpolation cell it is one bicubic polynomial in the cell's
fractions, and a raster surface knows each point's cell already, so its
evaluation is a gather and a few Horner steps:

- :class:`CellPolynomials`: the 16 power coefficients of every cell,
  computed once (:meth:`BicubicSpline.cell_polynomials`, 128 bytes a cell);
- :class:`CellBases`, where that table would be too large: each axis's four
  B-splines on each cell as cubics in its fraction (16 floats a column and a
  row), and the cell's 16 B-spline coefficients gathered per point.

The gradient at 4e5 points, their cells found, took 0.30 s on topobathy's
127 x 95 grid by the table against 0.65 s with FITPACK (whose evaluation
finds each point's knot interval by a linear scan), 0.36 s on a 500² grid
against 1.35 s with the Cox-de Boor recursion, and 0.58 s on a 2000² grid
by the axis tables against 1.0 s with Cox-de Boor (on a 2-core machine).
:meth:`BicubicSpline.evaluate_vectorised` (searchsorted and Cox-de Boor at
every point, equal to FITPACK's to 1e-15) is the reference they are tested
against.
"""

from __future__ import annotations

from math import factorial

import numpy as np

__all__ = ["BicubicSpline", "CellPolynomials", "CellBases"]

_DEGREE = 3
_SUPPORT = _DEGREE + 1
# Points evaluated at once from the cell table (their gathered coefficients take 128 bytes each).
_CHUNK = 1 << 15
# Rows of cells whose coefficient windows are gathered at once when the cell table is made.
_TABLE_ROWS = 256


def _ratio(numerator, denominator):
    """Numerator / denominator, 0 where the denominator is 0 (repeated knots: that B-spline term vanishes)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(denominator != 0.0, numerator / denominator, 0.0)


def _spans(knots: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Each x's knot interval: knots[span] <= x < knots[span + 1], clamped to the spline's own intervals."""
    return np.clip(np.searchsorted(knots, x, side="right") - 1, _DEGREE, len(knots) - _DEGREE - 2)


def _levels(knots: np.ndarray, span: np.ndarray, x: np.ndarray) -> list[np.ndarray]:
    """Cox-de Boor at every degree d = 0..3: (M, d + 1), the B-splines span - d .. span of degree d at x."""
    levels = [np.ones((len(x), 1))]
    for d in range(1, _DEGREE + 1):  # three degrees and at most four functions each: not a loop over points
        previous, current = levels[-1], np.zeros((len(x), d + 1))
        for r in range(d + 1):
            i = span - d + r
            if r >= 1:
                current[:, r] += _ratio(x - knots[i], knots[i + d] - knots[i]) * previous[:, r - 1]
            if r <= d - 1:
                current[:, r] += _ratio(knots[i + d + 1] - x, knots[i + d + 1] - knots[i + 1]) * previous[:, r]
        levels.append(current)
    return levels


def _derivative(knots: np.ndarray, span: np.ndarray, levels, d: int, order: int) -> np.ndarray:
    """The B-splines span - d .. span of degree d differentiated ``order`` times: (M, d + 1).

    ``N'_{i,d} = d (N_{i,d-1} / (t_{i+d} - t_i) - N_{i+1,d-1} / (t_{i+d+1} - t_{i+1}))``.
    """
    if order == 0:
        return levels[d]
    lower = _derivative(knots, span, levels, d - 1, order - 1)
    out = np.zeros((len(span), d + 1))
    for a in range(d + 1):
        i = span - d + a
        if a >= 1:
            out[:, a] += d * _ratio(lower[:, a - 1], knots[i + d] - knots[i])
        if a <= d - 1:
            out[:, a] -= d * _ratio(lower[:, a], knots[i + d + 1] - knots[i + 1])
    return out


def _powers(knots: np.ndarray, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each cell's knot span (n - 1,) and its four B-splines as cubics in the cell's fraction: (n - 1, a, k),
    the coefficient of ``u^k`` in B-spline ``span - 3 + a``."""
    left = centres[:-1]
    span = _spans(knots, left)
    levels = _levels(knots, span, left)
    width = np.diff(centres)
    power = np.empty((len(left), _SUPPORT, _SUPPORT))
    for k in range(_SUPPORT):  # the Taylor coefficients at the cell's left end, from inside the cell
        power[:, :, k] = _derivative(knots, span, levels, _DEGREE, k) * width[:, None] ** k / factorial(k)
    return span, power


class CellPolynomials:
    """A piecewise bicubic polynomial: ``table`` (ny - 1, nx - 1, 4, 4), ``z = sum(table[i, j, k, l] u^k v^l)``
    on cell (i, j) with fractions (u, v) along x and y."""

    def __init__(self, table: np.ndarray) -> None:
        self.shape = table.shape[:2]
        # (16, cells): each coefficient's values contiguous, so that a gather reads one row at a time.
        self._by_coefficient = np.ascontiguousarray(table.reshape(-1, _SUPPORT * _SUPPORT).T)

    @property
    def nbytes(self) -> int:
        """Bytes the coefficient table holds."""
        return self._by_coefficient.nbytes

    def evaluate(
        self,
        i: np.ndarray,
        j: np.ndarray,
        u: np.ndarray,
        v: np.ndarray,
        width_x: np.ndarray,
        width_y: np.ndarray,
        orders,
    ) -> list[np.ndarray]:
        """``d^(ox + oy) z / dx^ox dy^oy`` for each ``(ox, oy)`` in ``orders``: (M,) arrays.

        ``i``, ``j`` (M,) are the points' cells, ``u``, ``v`` (M,) their fractions in them and
        ``width_x``, ``width_y`` (M,) the cells' sizes.
        """
        if len(i) > _CHUNK:  # the 16 gathered coefficients would take 128 bytes a point at once
            return _in_chunks(self.evaluate, (i, j, u, v, width_x, width_y), orders)
        cell = i * self.shape[1] + j
        coefficient = [np.take(row, cell) for row in self._by_coefficient]  # 16 of (M,), index 4 k + m
        along_y = {}  # oy -> the four (M,) d^oy/dv^oy sum_m a[k, m] v^m, k = 0..3
        out = []
        for ox, oy in orders:
            if oy not in along_y:
                along_y[oy] = [
                    _horner([coefficient[_SUPPORT * k + m] for m in range(_SUPPORT)], v, oy) for k in range(_SUPPORT)
                ]
            value = _horner(along_y[oy], u, ox)
            out.append(value / (width_x**ox * width_y**oy) if ox or oy else value)
        return out


class CellBases:
    """A bicubic B-spline cell by cell from tables on each axis: a cell's four B-splines along x, and along
    y, as cubics in its fraction (16 floats a column and a row, where :class:`CellPolynomials` takes 16 a
    cell); a point gathers its cell's 16 coefficients."""

    def __init__(self, spline: BicubicSpline, x: np.ndarray, y: np.ndarray) -> None:
        self._span_x, power_x = _powers(spline.tx, x)
        self._span_y, power_y = _powers(spline.ty, y)
        self._power_x, self._power_y = power_x.reshape(len(power_x), -1), power_y.reshape(len(power_y), -1)
        self._flat, self._offsets, self._columns = spline._flat, spline._offsets, spline.coefficients.shape[1]

    def evaluate(
        self,
        i: np.ndarray,
        j: np.ndarray,
        u: np.ndarray,
        v: np.ndarray,
        width_x: np.ndarray,
        width_y: np.ndarray,
        orders,
    ) -> list[np.ndarray]:
        """As :meth:`CellPolynomials.evaluate`."""
        if len(i) > _CHUNK:  # the 16 gathered coefficients would take 128 bytes a point at once
            return _in_chunks(self.evaluate, (i, j, u, v, width_x, width_y), orders)
        corner = (self._span_y[i] - _DEGREE) * self._columns + (self._span_x[j] - _DEGREE)
        values = self._flat[corner[:, None] + self._offsets[None, :]].reshape(-1, _SUPPORT, _SUPPORT)  # (M, y, x)
        along_x = self._power_x[j].reshape(-1, _SUPPORT, _SUPPORT)  # (M, B-spline, power)
        along_y = self._power_y[i].reshape(-1, _SUPPORT, _SUPPORT)
        bases_x, bases_y, out = {}, {}, []
        for ox, oy in orders:
            if ox not in bases_x:
                bases_x[ox] = _horner([along_x[:, :, k] for k in range(_SUPPORT)], u[:, None], ox)
            if oy not in bases_y:
                bases_y[oy] = _horner([along_y[:, :, k] for k in range(_SUPPORT)], v[:, None], oy)
            value = np.einsum("mb,mba,ma->m", bases_y[oy], values, bases_x[ox])
            out.append(value / (width_x**ox * width_y**oy) if ox or oy else value)
        return out


def _in_chunks(evaluate, points: tuple, orders) -> list[np.ndarray]:
    """``evaluate(*points, orders)`` on :data:`_CHUNK` points at a time, joined: ``points`` are (M,) arrays."""
    parts = [evaluate(*(p[k : k + _CHUNK] for p in points), orders) for k in range(0, len(points[0]), _CHUNK)]
    return [np.concatenate(values) for values in zip(*parts)]


def _horner(coefficients: list, t: np.ndarray, order: int):
    """``d^order/dt^order sum(c[k] t^k)`` by Horner's rule, for coefficients (M,) arrays or zeros."""
    terms = [
        c * (factorial(k) // factorial(k - order)) if order else c for k, c in enumerate(coefficients) if k >= order
    ]
    if not terms:
        return np.zeros_like(t)
    value = terms[-1]
    for c in reversed(terms[:-1]):
        value = value * t + c
    return value


class BicubicSpline:
    """A bicubic B-spline ``z(x, y)``: knots ``tx``, ``ty`` and coefficients (len(ty) - 4, len(tx) - 4).

    Made from a fitted ``scipy.interpolate.RectBivariateSpline`` over (y, x) by :meth:`from_scipy`.
    """

    def __init__(self, tx: np.ndarray, ty: np.ndarray, coefficients: np.ndarray) -> None:
        self.tx, self.ty = tx, ty
        self.coefficients = coefficients
        self._flat = coefficients.ravel()
        columns = coefficients.shape[1]
        self._offsets = (np.arange(_SUPPORT)[:, None] * columns + np.arange(_SUPPORT)[None, :]).ravel()

    @classmethod
    def from_scipy(cls, spline) -> BicubicSpline:
        """From a RectBivariateSpline fitted as ``RectBivariateSpline(y, x, z)`` (its first variable y)."""
        ty, tx = spline.get_knots()
        return cls(tx, ty, spline.get_coeffs().reshape(len(ty) - _SUPPORT, len(tx) - _SUPPORT))

    def cell_polynomials(self, x: np.ndarray, y: np.ndarray) -> CellPolynomials:
        """The spline on each cell between the increasing centres ``x`` (nx,) and ``y`` (ny,) as a polynomial.

        Each centre must be a knot or lie between the same two knots as its cell's (true of the
        interpolating spline on its own data points). On cell (i, j), with fractions
        ``u = (px - x[j]) / (x[j+1] - x[j])`` and ``v`` likewise,
        ``z = sum(a[i, j, k, l] u^k v^l)``; ``a`` is exact to rounding: the B-splines' derivatives at
        the cell's lower corner, from inside it, scaled to its size.
        """
        span_x, power_x = _powers(self.tx, x)
        span_y, power_y = _powers(self.ty, y)
        rows = span_y[:, None] - _DEGREE + np.arange(_SUPPORT)
        columns = span_x[:, None] - _DEGREE + np.arange(_SUPPORT)
        table = np.empty((len(y) - 1, len(x) - 1, _SUPPORT, _SUPPORT))
        for start in range(0, len(rows), _TABLE_ROWS):  # the coefficient windows take 16 floats a cell: in bands
            band = slice(start, start + _TABLE_ROWS)
            windows = self.coefficients[rows[band][:, None, :, None], columns[None, :, None, :]]  # (i, j, b, a)
            table[band] = np.einsum("jak,ibl,ijba->ijkl", power_x, power_y[band], windows, optimize=True)
        return CellPolynomials(table)

    def evaluate_vectorised(self, x: np.ndarray, y: np.ndarray, orders) -> list[np.ndarray]:
        """For flat (M,) points, ``d^(ox + oy) z / dx^ox dy^oy`` for each ``(ox, oy)`` in ``orders``: (M,) arrays,
        by searchsorted and Cox-de Boor at every point (the reference the cell-by-cell forms are tested against)."""
        sx, sy = _spans(self.tx, x), _spans(self.ty, y)
        lx, ly = _levels(self.tx, sx, x), _levels(self.ty, sy, y)
        corner = (sy - _DEGREE) * self.coefficients.shape[1] + (sx - _DEGREE)
        values = self._flat[corner[:, None] + self._offsets[None, :]].reshape(-1, _SUPPORT, _SUPPORT)  # (M, y, x)
        bases_x, bases_y = {}, {}
        out = []
        for ox, oy in orders:
            if ox not in bases_x:
                bases_x[ox] = _derivative(self.tx, sx, lx, _DEGREE, ox)
            if oy not in bases_y:
                bases_y[oy] = _derivative(self.ty, sy, ly, _DEGREE, oy)
            out.append(np.einsum("mb,mba,ma->m", bases_y[oy], values, bases_x[ox]))
        return out
