"""A local projection's inverse over a plane box as Chebyshev series: lon(x, y), lat(x, y) and their derivatives.

A geographic raster is interpolated on its own longitude-latitude grid and
planned in a local transverse Mercator plane (:mod:`~rmdijkstra.surfaces.frame`):
its height at a plane point is the raster's spline at that point's longitude
and latitude, and its gradient and Hessian follow by the chain rule, which
needs the inverse projection's first and second derivatives. Over a raster's
extent (a few hundred kilometres) the inverse transverse Mercator is analytic
and very smooth, so a tensor Chebyshev series of low degree, interpolating
pyproj at Chebyshev points, matches it to far below a millimetre: on
topobathy's 300 x 220 km box degree 6 is within 6e-12 degrees of pyproj. The
degree is raised until the series is within :data:`FIT_TOLERANCE` of pyproj
on a grid between the fitting points; where no degree up to the last of
:data:`DEGREES` gets there (a box reaching a pole, where longitude is not a
smooth function of the plane), the caller is told and refuses the raster.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import chebyshev

__all__ = ["InverseProjection", "FIT_TOLERANCE", "DEGREES"]

#: The series' largest error against pyproj, in degrees, on the check grid (1e-12 degrees is about 0.1 micrometre).
FIT_TOLERANCE = 1e-12
#: The degrees tried on each axis, in order.
DEGREES = (6, 8, 12, 16, 24, 32, 48)
# Points whose series are evaluated at once.
_CHUNK = 1 << 14
# Check points per fitting point on each axis (the check grid includes the box's sides and corners).
_CHECK_DENSITY = 3


def _chebyshev_nodes(degree: int) -> np.ndarray:
    """The degree + 1 Chebyshev points of the first kind on [-1, 1], increasing."""
    return np.cos(np.pi * (np.arange(degree, -1, -1) + 0.5) / (degree + 1))


def _bases(t: np.ndarray, degree: int, order: int) -> list[np.ndarray]:
    """``T_k(t)`` and its derivatives up to ``order`` (<= 2) in t: a list of (degree + 1, M) arrays."""
    values = [np.empty((degree + 1, len(t))) for _ in range(order + 1)]
    values[0][0] = 1.0
    values[0][1] = t
    for k in range(1, degree):  # the three-term recurrence, over the degree (not over points)
        values[0][k + 1] = 2.0 * t * values[0][k] - values[0][k - 1]
    for d in range(1, order + 1):  # T_{k+1}^(d) = 2 d T_k^(d-1) + 2 t T_k^(d) - T_{k-1}^(d)
        values[d][0] = 0.0
        values[d][1] = 1.0 if d == 1 else 0.0
        for k in range(1, degree):
            values[d][k + 1] = 2.0 * d * values[d - 1][k] + 2.0 * t * values[d][k] - values[d][k - 1]
    return values


class InverseProjection:
    """Longitude and latitude of plane points over ``box``, with their derivatives, from Chebyshev series.

    Parameters
    ----------
    inverse : callable
        ``inverse(x, y) -> (lon, lat)`` for flat arrays (pyproj's), longitudes continuous over the box.
    box : (xmin, xmax, ymin, ymax)
        The plane box the series must hold (they extrapolate a little beyond it, smoothly).

    Attributes
    ----------
    degree : int
        The degree on each axis.
    error : float
        The largest difference from ``inverse`` on the check grid, degrees.

    Raises
    ------
    ValueError
        Where no degree of :data:`DEGREES` is within :data:`FIT_TOLERANCE` (the message says how close it came).
    """

    def __init__(self, inverse, box) -> None:
        self.box = tuple(float(v) for v in box)
        xmin, xmax, ymin, ymax = self.box
        self._centre = np.array([0.5 * (xmin + xmax), 0.5 * (ymin + ymax)])
        self._half = np.array([0.5 * (xmax - xmin), 0.5 * (ymax - ymin)])
        error = np.inf
        for degree in DEGREES:
            coefficients = self._fit(inverse, degree)
            error = self._check(inverse, degree, coefficients)
            if error <= FIT_TOLERANCE:
                self.degree, self.error, self._coefficients = degree, error, coefficients
                return
        raise ValueError(f"the inverse projection is not smooth enough over the box: a Chebyshev series of degree "
                         f"{DEGREES[-1]} is still {error:.1e} degrees from pyproj (tolerance {FIT_TOLERANCE:g})")

    def _fit(self, inverse, degree: int) -> np.ndarray:
        """(2, degree + 1, degree + 1): the series of lon and lat interpolating ``inverse`` at Chebyshev points."""
        t = _chebyshev_nodes(degree)
        tx, ty = np.meshgrid(t, t, indexing="ij")
        lon, lat = inverse(*self._plane(tx.ravel(), ty.ravel()))
        vandermonde = chebyshev.chebvander(t, degree)  # (points, degree + 1), the same on both axes
        out = []
        for values in (lon, lat):  # V c V^T = F, solved one axis at a time
            grid = np.asarray(values, float).reshape(degree + 1, degree + 1)
            out.append(np.linalg.solve(vandermonde, np.linalg.solve(vandermonde, grid).T).T)
        return np.array(out)

    def _check(self, inverse, degree: int, coefficients: np.ndarray) -> float:
        """The series' largest error against ``inverse`` on a grid between the fitting points, degrees."""
        t = np.linspace(-1.0, 1.0, _CHECK_DENSITY * (degree + 1) + 1)
        tx, ty = (v.ravel() for v in np.meshgrid(t, t, indexing="ij"))
        lon, lat = inverse(*self._plane(tx, ty))
        fitted = [chebyshev.chebval2d(tx, ty, c) for c in coefficients]
        with np.errstate(invalid="ignore"):
            error = max(np.max(np.abs(fitted[0] - lon)), np.max(np.abs(fitted[1] - lat)))
        return float(error) if np.isfinite(error) else np.inf

    def _plane(self, tx: np.ndarray, ty: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._centre[0] + self._half[0] * tx, self._centre[1] + self._half[1] * ty

    def evaluate(self, x: np.ndarray, y: np.ndarray, order: int) -> dict:
        """Longitude and latitude at flat (M,) plane points and their derivatives up to ``order`` (0, 1 or 2).

        Returns
        -------
        dict
            ``(ox, oy) -> (lon, lat)``: the ``d^(ox + oy) / dx^ox dy^oy`` of each, (M,) arrays, for every
            ``ox + oy <= order``.
        """
        x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
        if len(x) > _CHUNK:  # the bases take (degree + 1) floats a point each: a chunk at a time stays in cache
            parts = [self.evaluate(x[k:k + _CHUNK], y[k:k + _CHUNK], order) for k in range(0, len(x), _CHUNK)]
            return {key: tuple(np.concatenate([part[key][c] for part in parts]) for c in range(2)) for key in parts[0]}
        tx = (x - self._centre[0]) / self._half[0]
        ty = (y - self._centre[1]) / self._half[1]
        bx, by = _bases(tx, self.degree, order), _bases(ty, self.degree, order)
        out = {}
        for oy in range(order + 1):
            # (2, degree + 1, M): sum_j c[i, j] T_j^(oy)(y) for lon and lat; einsum, not BLAS (whose threads
            # cost more than they give on these thin products).
            along_y = np.einsum("cij,jm->cim", self._coefficients, by[oy])
            for ox in range(order + 1 - oy):
                scale = 1.0 / (self._half[0] ** ox * self._half[1] ** oy)  # d/dx = d/dt / half-width
                lon, lat = np.einsum("im,cim->cm", bx[ox], along_y)
                out[ox, oy] = (scale * lon, scale * lat)
        return out

    def __call__(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lon, lat) at flat plane points."""
        return self.evaluate(x, y, 0)[0, 0]
