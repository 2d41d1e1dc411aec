"""A local projection's inverse on a plane grid: lon(x, y), lat(x, y) and their derivatives, cell by cell.

A geographic raster is interpolated on its own longitude-latitude grid and
planned in a local transverse Mercator plane (:mod:`~rmdijkstra.surfaces.frame`):
its height at a plane point is the raster's spline at that point's longitude
and latitude, and its gradient and Hessian follow by the chain rule, which
needs the inverse projection's first and second derivatives.

Over a plane cell of a raster (kilometres at most, against the Earth's radius)
the inverse transverse Mercator is all but affine: its fourth derivatives are
of order 1 / R^3, so the interpolating bicubic spline of pyproj's values at
the plane grid's nodes is within about h^4 / R^3 of it (3e-13 degrees
measured on topobathy's 2.4 km cells: the rounding of pyproj and of the
spline). Where cells are coarse (a raster of 1-degree cells needed them split
32 times on each axis), the interpolation's cells are the plane's split until it is within the tolerance.
Each point's plane cell is known already
(the raster finds it to test passability), so longitude and latitude cost two
cell-polynomial evaluations (:mod:`~rmdijkstra.surfaces.bspline`), a fraction
of a global series'. The spline is checked against pyproj at the cells'
middles, where interpolation errs most, and refused above
:data:`FIT_TOLERANCE` (a box reaching a pole, where longitude is not a smooth
function of the plane).
"""

from __future__ import annotations

import numpy as np

__all__ = ["InverseProjection", "FIT_TOLERANCE"]

#: The largest error of the interpolated inverse against pyproj, in degrees, at the cells' middles checked
#: (1e-11 degrees is about a micrometre on the ground; pyproj's own round trip errs by about 1e-13).
FIT_TOLERANCE = 1e-11
# Where the plane cells are too coarse for that (a raster of degree-sized cells: the error grows as h^4), the
# interpolation's cells are the plane's split in two on each axis, again, at most this many times ...
_MAX_REFINEMENTS = 6
# ... and while its grid has at most this many nodes.
_MAX_NODES = 1 << 24
# At most this many cell middles are checked (evenly strided over the grid, its corner cells included).
_CHECK_CELLS = 1 << 16


def _refined(v: np.ndarray, refinement: int) -> np.ndarray:
    """The increasing nodes ``v`` with each interval split into 2^refinement equal ones."""
    if not refinement:
        return v
    split = 2**refinement
    return np.interp(np.arange((len(v) - 1) * split + 1) / split, np.arange(len(v)), v)


class InverseProjection:
    """Longitude and latitude of plane points and their derivatives, interpolated on a plane grid.

    Parameters
    ----------
    inverse : callable
        ``inverse(x, y) -> (lon, lat)`` for flat arrays (pyproj's), longitudes continuous over the grid.
    grid : callable
        ``grid(x, y, values) -> _Grid``: a bicubic raster grid over nodes ``x``, ``y`` holding ``values`` (ny, nx).
    x, y : (nx,) and (ny,) float
        The plane grid's nodes, increasing.

    Attributes
    ----------
    error : float
        The largest difference from ``inverse`` at the cell middles checked, degrees.
    refinement : int
        How often the plane cells were split in two for the interpolation (0: on the plane's own cells).

    Raises
    ------
    ValueError
        Where the error exceeds :data:`FIT_TOLERANCE` (the message says by how much).
    """

    def __init__(self, inverse, grid, x: np.ndarray, y: np.ndarray) -> None:
        self.error, self.refinement = np.inf, 0
        for refinement in range(_MAX_REFINEMENTS + 1):
            fine_x, fine_y = _refined(x, refinement), _refined(y, refinement)
            if refinement and len(fine_x) * len(fine_y) > _MAX_NODES:
                break
            X, Y = np.meshgrid(fine_x, fine_y)
            lon, lat = (np.asarray(v, float).reshape(X.shape) for v in inverse(X.ravel(), Y.ravel()))
            if not (np.isfinite(lon).all() and np.isfinite(lat).all()):
                raise ValueError("the inverse projection is not finite over the plane grid")
            self._lon, self._lat = grid(fine_x, fine_y, lon), grid(fine_x, fine_y, lat)
            self.error, self.refinement = self._check(inverse, fine_x, fine_y), refinement
            if self.error <= FIT_TOLERANCE:
                return
        raise ValueError(
            f"the inverse projection interpolated on the plane grid (its cells split {2**self.refinement} "
            f"times) is {self.error:.1e} degrees from pyproj at its cells' middles (tolerance "
            f"{FIT_TOLERANCE:g}): longitude is not smooth enough over it"
        )

    @property
    def on_plane_cells(self) -> bool:
        """Whether the interpolation's cells are the plane grid's (so :meth:`at_cells` takes its cells)."""
        return self.refinement == 0

    def _check(self, inverse, x: np.ndarray, y: np.ndarray) -> float:
        """The largest error against ``inverse`` at (at most :data:`_CHECK_CELLS`) cell middles, degrees."""
        stride = max(1, int(np.ceil(np.sqrt((len(x) - 1) * (len(y) - 1) / _CHECK_CELLS))))
        middle_x, middle_y = 0.5 * (x[1:] + x[:-1]), 0.5 * (y[1:] + y[:-1])
        columns = np.unique(np.r_[np.arange(0, len(middle_x), stride), len(middle_x) - 1])
        rows = np.unique(np.r_[np.arange(0, len(middle_y), stride), len(middle_y) - 1])
        px, py = (v.ravel() for v in np.meshgrid(middle_x[columns], middle_y[rows]))
        lon, lat = inverse(px, py)
        fitted = self.evaluate(px, py, 0)[0, 0]
        with np.errstate(invalid="ignore"):
            error = max(np.max(np.abs(fitted[0] - lon)), np.max(np.abs(fitted[1] - lat)))
        return float(error) if np.isfinite(error) else np.inf

    def at_cells(self, i, j, tx, ty, dx, dy, order: int) -> dict:
        """Longitude and latitude and their derivatives up to ``order`` (0, 1 or 2) at points in plane cells
        (i, j), at fractions (tx, ty) in them, the cells (dx, dy) wide: ``(ox, oy) -> (lon, lat)``, (M,) each,
        for every ``ox + oy <= order``."""
        orders = [(ox, total - ox) for total in range(order + 1) for ox in range(total, -1, -1)]
        lon = self._lon._at_cells(i, j, tx, ty, dx, dy, orders)
        lat = self._lat._at_cells(i, j, tx, ty, dx, dy, orders)
        return {key: (u, v) for key, u, v in zip(orders, lon, lat)}

    def evaluate(self, x: np.ndarray, y: np.ndarray, order: int) -> dict:
        """As :meth:`at_cells`, at flat (M,) plane points (their cells found here; beyond the grid the edge
        cells' polynomials go on)."""
        grid = self._lon
        j = np.clip(np.searchsorted(grid.x, x, side="right") - 1, 0, len(grid.x) - 2)
        i = np.clip(np.searchsorted(grid.y, y, side="right") - 1, 0, len(grid.y) - 2)
        dx, dy = grid.x[j + 1] - grid.x[j], grid.y[i + 1] - grid.y[i]
        return self.at_cells(i, j, (x - grid.x[j]) / dx, (y - grid.y[i]) / dy, dx, dy, order)

    def __call__(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lon, lat) at flat plane points."""
        return self.evaluate(np.asarray(x, float), np.asarray(y, float), 0)[0, 0]
