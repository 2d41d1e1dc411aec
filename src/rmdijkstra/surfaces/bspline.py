"""A bicubic spline's values and derivatives at scattered points, vectorised, in O(log n) per point.

scipy fits the interpolating spline (``RectBivariateSpline``, FITPACK); its
evaluation at scattered points finds each point's knot interval by a linear
scan, so it slows with the raster's size: 0.015 s per 10^5 points on a 30²
grid, 0.15-0.19 s on a 2000² one. Here the interval comes from
``searchsorted`` and the four B-splines per axis from the Cox-de Boor
recursion (derivatives from the lower degrees), shared by every derivative
asked for at once: about 0.075 s per 10^5 points for the gradient at any
size, equal to FITPACK's to 1e-15 relative. On grids of up to
:data:`FITPACK_KNOTS` knots a side FITPACK is faster (0.038 s at 100), and is
used there.
"""

from __future__ import annotations

import numpy as np

__all__ = ["BicubicSpline"]

_DEGREE = 3
_SUPPORT = _DEGREE + 1
#: Knots per axis up to which FITPACK evaluates (the gradient at 10^5 points: 0.055 s against 0.070 s at
#: 250 knots, 0.088 s against 0.072 s at 500).
FITPACK_KNOTS = 400


def _ratio(numerator, denominator):
    """numerator / denominator, 0 where the denominator is 0 (repeated knots: that B-spline term vanishes)."""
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


class BicubicSpline:
    """A bicubic B-spline ``z(x, y)``: knots ``tx``, ``ty`` and coefficients (len(ty) - 4, len(tx) - 4).

    Made from a fitted ``scipy.interpolate.RectBivariateSpline`` over (y, x) by :meth:`from_scipy`, which
    evaluates it where the grid is small enough (:data:`FITPACK_KNOTS`).
    """

    def __init__(self, tx: np.ndarray, ty: np.ndarray, coefficients: np.ndarray, fitted=None) -> None:
        self.tx, self.ty = tx, ty
        self._fitted = fitted if fitted is not None and max(len(tx), len(ty)) <= FITPACK_KNOTS else None
        self.coefficients = coefficients
        self._flat = coefficients.ravel()
        columns = coefficients.shape[1]
        self._offsets = (np.arange(_SUPPORT)[:, None] * columns + np.arange(_SUPPORT)[None, :]).ravel()

    @classmethod
    def from_scipy(cls, spline) -> "BicubicSpline":
        """From a RectBivariateSpline fitted as ``RectBivariateSpline(y, x, z)`` (its first variable y)."""
        ty, tx = spline.get_knots()
        return cls(tx, ty, spline.get_coeffs().reshape(len(ty) - _SUPPORT, len(tx) - _SUPPORT), spline)

    def evaluate(self, x: np.ndarray, y: np.ndarray, orders) -> list[np.ndarray]:
        """For flat (M,) points, ``d^(ox + oy) z / dx^ox dy^oy`` for each ``(ox, oy)`` in ``orders``: (M,) arrays."""
        if self._fitted is not None:
            return [self._fitted.ev(y, x, dx=oy, dy=ox) for ox, oy in orders]
        return self.evaluate_vectorised(x, y, orders)

    def evaluate_vectorised(self, x: np.ndarray, y: np.ndarray, orders) -> list[np.ndarray]:
        """:meth:`evaluate` by searchsorted and Cox-de Boor, whatever the grid's size."""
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
