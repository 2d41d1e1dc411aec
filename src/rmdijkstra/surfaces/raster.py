"""A surface from an elevation raster (a DEM): bicubic or bilinear over the cell centres, no-data impassable.

The raster's cells are read as values at their centres (GDAL's "pixel is
area" convention, centre sampled). ``interpolation="cubic"`` fits scipy's
interpolating bicubic spline (C², with exact gradient and second
derivatives, its third derivatives jumping at its knots), evaluated by
:mod:`~rmdijkstra.surfaces.bspline`; ``"linear"`` is the bilinear
interpolant, the faithful C⁰ model, whose gradient jumps at the lines through
the cell centres. Lengths are cut at those lines
(:attr:`RasterSurface.breaklines`, :mod:`rmdijkstra.numerics.piecewise`). Where a cell
is no-data (the raster's nodata value, NaN, or the user's mask) the surface is
not finite on every interpolation cell that touches it: ``height`` and
``gradient`` are NaN there, and :meth:`RasterSurface.passable` is False, so no
edge, lattice node or sample enters it. Passable terrain is closed (to
rounding): the edges of those cells are passable, and ``method="geodesic"``
runs along them and round their corners where it must
(:mod:`rmdijkstra.geodesic.impassable`). Rows may run north or south, columns east or
west, and cells need not be square; a rotated or sheared transform is
refused (resample the raster north-up first).
"""

from __future__ import annotations

import copy
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from .._validation import choice, shown
from ..errors import InvalidValueError, RasterError
from ..numerics.piecewise import (
    element_crossings,
    split_polyline,
)
from .bspline import BicubicSpline, CellBases, CellPolynomials
from .frame import CoordinateFrame, as_crs, check_crs_type, local_projection, metres_per_vertical_unit

# The geographic plane's checks and the raster's input, moved out of this module; their names stay importable here.
from .geographic import (  # noqa: F401
    MAX_SCALE_ERROR,
    SCALE_ERROR,
    _cells_box,
    _check_extent,
    _extent_text,
    _plane_rectangle,
    _warn_if_distorted,
)
from .inverse import InverseProjection
from .meridian_cuts import _sorted, curve_meridian_cuts, split_on_meridians
from .protocol import coordinates
from .raster_input import MIN_RASTER_CELLS, _check_fill_nodata, _filled, _raster_cells
from .raster_segments import _cell_pieces, blocked_segments

__all__ = ["RasterSurface", "INTERPOLATIONS", "MIN_RASTER_CELLS"]

#: How a raster is interpolated between its cell centres.
INTERPOLATIONS = ("cubic", "linear")
# A point this fraction of the grid's longer side outside the outermost centres is still on the raster, and
# as near passable terrain is on it (rounding). Not less than the geodesic's refine.BOUNDS_ROUNDING.
_EDGE_SLACK = 1e-9
#: The most memory a bicubic raster's cell-by-cell polynomials may take (16 floats a cell); a larger raster
#: evaluates its B-splines cell by cell from tables on each axis (:mod:`~rmdijkstra.surfaces.bspline`): about
#: 1.6 times slower, in no memory to speak of.
CELL_TABLE_BYTES = 256 * 2**20
_CELL_TABLE_ITEM = 16 * 8


class _Grid:
    """Values on a rectilinear grid of cell centres, interpolated; blocked where a touching cell is no-data.

    ``x`` (nx,) and ``y`` (ny,) increase; ``z`` (ny, nx) is finite (no-data filled); ``invalid`` (ny, nx).
    """

    def __init__(self, x: np.ndarray, y: np.ndarray, z: np.ndarray, invalid: np.ndarray, interpolation: str):
        self.x, self.y, self.z, self.invalid, self.interpolation = x, y, z, invalid, interpolation
        # A point in the interpolation cell between four centres is blocked when any of them is no-data.
        self.blocked_cells = invalid[:-1, :-1] | invalid[1:, :-1] | invalid[:-1, 1:] | invalid[1:, 1:]
        # The same on both axes, of the longer side: as much as the geodesic's bounds allow (refine.BOUNDS_ROUNDING
        # of the workspace), or a curve along the shorter side's edge strays off the raster by rounding.
        reach = _EDGE_SLACK * max(x[-1] - x[0], y[-1] - y[0])
        self.slack = (reach, reach)

    @cached_property
    def _spline(self) -> BicubicSpline | None:
        """The interpolating bicubic spline (None for bilinear), fitted when first evaluated."""
        if self.interpolation != "cubic":
            return None
        # scipy.interpolate (and the scipy.optimize it imports): a few tenths of a second to import, paid by
        # the rasters that fit a spline, not by every planner.
        from scipy.interpolate import RectBivariateSpline

        return BicubicSpline.from_scipy(RectBivariateSpline(self.y, self.x, self.z, kx=3, ky=3, s=0))

    @cached_property
    def _polynomials(self) -> CellPolynomials | CellBases | None:
        """The bicubic spline cell by cell: :class:`CellPolynomials` where they fit in :data:`CELL_TABLE_BYTES`,
        else :class:`CellBases` (each axis's B-splines cell by cell, 1.7 to 2.4 times faster than Cox-de Boor at
        every point on a 2000² grid)."""
        if self._spline is None:
            return None
        if self.blocked_cells.size * _CELL_TABLE_ITEM > CELL_TABLE_BYTES:
            return CellBases(self._spline, self.x, self.y)
        return self._spline.cell_polynomials(self.x, self.y)

    @cached_property
    def _blocked_below(self) -> np.ndarray:
        """(ny, nx) int: how many blocked cells have indices below (i, j) on both axes (a summed-area table)."""
        counts = np.zeros((len(self.y), len(self.x)), np.int64)
        counts[1:, 1:] = self.blocked_cells.cumsum(axis=0).cumsum(axis=1)
        return counts

    def near_blocked(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(E,) bool, conservative: False only where the segments ``a[e] -> b[e]`` ((E, 2) each) cannot meet
        a blocked cell or leave the grid: no blocked cell lies within a cell of their bounding box."""
        low, high = np.minimum(a, b), np.maximum(a, b)
        last_x, last_y = len(self.x) - 2, len(self.y) - 2
        j0 = np.clip(np.searchsorted(self.x, low[:, 0], side="right") - 2, 0, last_x)
        j1 = np.clip(np.searchsorted(self.x, high[:, 0], side="right"), 0, last_x)
        i0 = np.clip(np.searchsorted(self.y, low[:, 1], side="right") - 2, 0, last_y)
        i1 = np.clip(np.searchsorted(self.y, high[:, 1], side="right"), 0, last_y)
        counts = self._blocked_below
        inside = counts[i1 + 1, j1 + 1] - counts[i0, j1 + 1] - counts[i1 + 1, j0] + counts[i0, j0]
        off_grid = (
            (low[:, 0] < self.x[0])
            | (high[:, 0] > self.x[-1])
            | (low[:, 1] < self.y[0])
            | (high[:, 1] > self.y[-1])
            | ~np.isfinite(low.sum(axis=1) + high.sum(axis=1))
        )
        return (inside > 0) | off_grid

    def all_passable(self) -> _Grid:
        """A copy with every cell passable, its fitted spline shared (its no-data keeps the filled heights)."""
        return self.with_invalid(np.zeros_like(self.invalid))

    def with_invalid(self, invalid: np.ndarray) -> _Grid:
        """A copy of this grid with ``invalid`` (ny, nx) as its no-data, its fitted spline shared (the heights kept)."""
        self._polynomials  # noqa: B018 - fitted here, so that the copy shares the fit
        twin = copy.copy(self)
        twin.invalid = invalid
        twin.blocked_cells = invalid[:-1, :-1] | invalid[1:, :-1] | invalid[:-1, 1:] | invalid[1:, 1:]
        twin.__dict__.pop("_blocked_below", None)
        return twin

    def _cells(self, x: np.ndarray, y: np.ndarray):
        """Cell indices (j, i) of each point, its fractions (tx, ty) in the cell, and whether it is blocked.

        Passable terrain is closed, to rounding: a point on the line between a passable and a blocked cell
        (or at their corner), or within :data:`_EDGE_SLACK` of the grid's longer side of it, is passable, and
        lies in the passable cell. The geodesic around no-data runs along that edge, wavering by rounding.
        """
        last_x, last_y = len(self.x) - 2, len(self.y) - 2
        j = np.clip(np.searchsorted(self.x, x, side="right") - 1, 0, last_x)
        i = np.clip(np.searchsorted(self.y, y, side="right") - 1, 0, last_y)
        blocked = self.blocked_cells[i, j]
        if blocked.any():  # a point in a blocked cell may be within the slack of a passable one
            near = np.flatnonzero(blocked)
            px, py = x[near], y[near]
            # (side is "left" or "right": mypy widens the pairs' literals to str, hence the ignores)
            columns = [
                np.clip(np.searchsorted(self.x, px + shift, side=side) - 1, 0, last_x)  # type: ignore[call-overload]
                for shift, side in ((-self.slack[0], "left"), (self.slack[0], "right"))
            ]
            rows = [
                np.clip(np.searchsorted(self.y, py + shift, side=side) - 1, 0, last_y)  # type: ignore[call-overload]
                for shift, side in ((-self.slack[1], "left"), (self.slack[1], "right"))
            ]
            own_i, own_j, still = i[near], j[near], np.ones(len(near), bool)
            for other_i in (own_i, *rows):
                for other_j in (own_j, *columns):
                    better = still & ~self.blocked_cells[other_i, other_j]
                    own_i, own_j = np.where(better, other_i, own_i), np.where(better, other_j, own_j)
                    still &= ~better
            i, j, blocked = i.copy(), j.copy(), blocked.copy()
            i[near], j[near], blocked[near] = own_i, own_j, still
        dx, dy = self.x[j + 1] - self.x[j], self.y[i + 1] - self.y[i]
        outside = (
            (x < self.x[0] - self.slack[0])
            | (x > self.x[-1] + self.slack[0])
            | (y < self.y[0] - self.slack[1])
            | (y > self.y[-1] + self.slack[1])
            | ~np.isfinite(x + y)
        )
        return j, i, (x - self.x[j]) / dx, (y - self.y[i]) / dy, dx, dy, outside | blocked

    def evaluate(self, x: np.ndarray, y: np.ndarray, orders) -> list[np.ndarray]:
        """``d^(ox + oy) z / dx^ox dy^oy`` at flat points for each ``(ox, oy)`` in ``orders``, NaN where blocked."""
        j, i, tx, ty, dx, dy, blocked = self._cells(x, y)
        values = self._at_cells(i, j, tx, ty, dx, dy, orders)
        return [np.where(blocked, np.nan, value) for value in values]

    def evaluate_anywhere(self, x: np.ndarray, y: np.ndarray, orders) -> list[np.ndarray]:
        """As :meth:`evaluate`, blocked or not: beyond the outermost centres the edge cells' polynomials go on.
        A geographic raster's plane decides what is passable (:class:`_ComposedGrid`, which clamps its points
        to the outermost centres first)."""
        j = np.clip(np.searchsorted(self.x, x, side="right") - 1, 0, len(self.x) - 2)
        i = np.clip(np.searchsorted(self.y, y, side="right") - 1, 0, len(self.y) - 2)
        dx, dy = self.x[j + 1] - self.x[j], self.y[i + 1] - self.y[i]
        return self._at_cells(i, j, (x - self.x[j]) / dx, (y - self.y[i]) / dy, dx, dy, orders)

    def _at_cells(self, i, j, tx, ty, dx, dy, orders) -> list[np.ndarray]:
        """The interpolant's derivatives ``orders`` at points in cells (i, j), at fractions (tx, ty) in them."""
        if self._polynomials is not None:
            values = self._polynomials.evaluate(i, j, tx, ty, dx, dy, orders)
        else:
            z = self.z
            z00, z01, z10, z11 = z[i, j], z[i, j + 1], z[i + 1, j], z[i + 1, j + 1]
            bilinear = {
                (0, 0): lambda: (1 - ty) * ((1 - tx) * z00 + tx * z01) + ty * ((1 - tx) * z10 + tx * z11),
                (1, 0): lambda: ((1 - ty) * (z01 - z00) + ty * (z11 - z10)) / dx,
                (0, 1): lambda: ((1 - tx) * (z10 - z00) + tx * (z11 - z01)) / dy,
                (1, 1): lambda: (z11 - z10 - z01 + z00) / (dx * dy),
            }
            # Second derivatives along an axis vanish inside a bilinear cell.
            values = [bilinear.get(order, lambda: np.zeros_like(tx))() for order in orders]
        return values

    def with_interpolation(self, interpolation: str) -> _Grid:
        """The same data interpolated otherwise (``"cubic"`` for a bilinear raster's smooth twin)."""
        return _Grid(self.x, self.y, self.z, self.invalid, interpolation)

    def scaled(self, factor: float) -> _Grid:
        """The heights times ``factor`` (a vertical unit's conversion to the plane's)."""
        return _Grid(self.x, self.y, self.z * factor, self.invalid, self.interpolation)

    def blocked(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return self._cells(x, y)[-1]

    def split_polyline(self, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The polyline cut where it crosses the breaklines (:func:`rmdijkstra.numerics.piecewise.split_polyline`)."""
        return split_polyline(vertices, _sorted(self.breaklines()))

    def curve_cuts(self, curve) -> tuple[np.ndarray, np.ndarray]:
        """Where a SpectralCurve's elements cross the breaklines: element (C,) and local parameter (C,)."""
        return element_crossings(curve, _sorted(self.breaklines()))[:2]

    def breaklines(self) -> tuple[np.ndarray, np.ndarray]:
        if self._spline is None:
            return self.x[1:-1], self.y[1:-1]
        tx, ty = self._spline.tx, self._spline.ty
        return tx[(tx > self.x[0]) & (tx < self.x[-1])], ty[(ty > self.y[0]) & (ty < self.y[-1])]


# A geographic raster's plane cell is passable where its image in lon/lat lies within this many of the raster's
# cells of its outermost centres (its cells reach half a cell past them, and a plane cell holding such a point
# reaches about one more, a little more where the meridians converge), and meets no blocked cell. Beyond the
# centres the heights are those at the nearest of them (lon and lat clamped), as no data says otherwise.
_OUTLINE_BAND = 2.0
# A plane cell's image in lon/lat is held by its corners' bounding box widened by this fraction of a raster
# cell: its sides bow by far less (the projection is nearly affine over a cell).
_IMAGE_PAD = 1e-6


class _ComposedGrid(_Grid):
    """A geographic raster on the plane: heights ``S(lon(x, y), lat(x, y))``, S the raster's own interpolant
    on its lon/lat grid, and their derivatives by the chain rule through the inverse projection, interpolated
    on the plane grid (:class:`~rmdijkstra.surfaces.inverse.InverseProjection`).

    The plane grid ``x`` (nx,), ``y`` (ny,), of about the raster's cell size, carries what is passable: a plane
    cell is blocked where its image in lon/lat meets a blocked cell of the raster or leaves its band
    (:data:`_OUTLINE_BAND`), so that no-data in lon/lat is impassable in the plane (conservatively, to within
    a plane cell). Beyond the raster's outermost centres (the band) the heights are those at the nearest of
    them. A polyline is cut where it crosses the raster's own meridians and parallels (curves in the plane,
    :meth:`split_polyline`); the breaklines a curve's length is cut at are the plane grid's lines, pieces at
    most a cell long, and the adaptive rule resolves the raster's lines inside them.
    """

    def __init__(
        self,
        x: np.ndarray,
        y: np.ndarray,
        source: _Grid,
        inverse: InverseProjection,
        blocked_cells: np.ndarray | None = None,
    ) -> None:
        self.x, self.y, self.source, self.inverse = x, y, source, inverse
        self.interpolation = source.interpolation
        reach = _EDGE_SLACK * max(x[-1] - x[0], y[-1] - y[0])
        self.slack = (reach, reach)
        self.blocked_cells = self._image_blocked() if blocked_cells is None else blocked_cells
        # A node is no-data where every plane cell around it is blocked.
        padded = np.pad(self.blocked_cells, 1, constant_values=True)
        self.invalid = padded[:-1, :-1] & padded[1:, :-1] & padded[:-1, 1:] & padded[1:, 1:]

    def _image_blocked(self) -> np.ndarray:
        """(ny - 1, nx - 1) bool: the plane cells whose image in lon/lat meets a blocked raster cell or the band."""
        source = self.source
        X, Y = np.meshgrid(self.x, self.y)
        lon, lat = (v.reshape(X.shape) for v in self.inverse(X.ravel(), Y.ravel()))
        cell_lon, cell_lat = float(np.min(np.diff(source.x))), float(np.min(np.diff(source.y)))

        def box(v, pad):
            corners = np.stack([v[:-1, :-1], v[1:, :-1], v[:-1, 1:], v[1:, 1:]])
            return corners.min(axis=0) - pad, corners.max(axis=0) + pad

        lon_lo, lon_hi = box(lon, _IMAGE_PAD * cell_lon)
        lat_lo, lat_hi = box(lat, _IMAGE_PAD * cell_lat)
        beyond = (
            (lon_lo < source.x[0] - _OUTLINE_BAND * cell_lon)
            | (lon_hi > source.x[-1] + _OUTLINE_BAND * cell_lon)
            | (lat_lo < source.y[0] - _OUTLINE_BAND * cell_lat)
            | (lat_hi > source.y[-1] + _OUTLINE_BAND * cell_lat)
        )
        # The raster cells overlapping each image's box (beyond the centres: the edge cells, whose heights the
        # band takes), counted by the raster's summed-area table of blocked cells.
        last_j, last_i = len(source.x) - 2, len(source.y) - 2
        j0 = np.clip(np.searchsorted(source.x, lon_lo, side="right") - 1, 0, last_j)
        j1 = np.clip(np.searchsorted(source.x, lon_hi, side="left") - 1, 0, last_j)
        i0 = np.clip(np.searchsorted(source.y, lat_lo, side="right") - 1, 0, last_i)
        i1 = np.clip(np.searchsorted(source.y, lat_hi, side="left") - 1, 0, last_i)
        j1, i1 = np.maximum(j1, j0), np.maximum(i1, i0)
        counts = source._blocked_below
        meets = counts[i1 + 1, j1 + 1] - counts[i0, j1 + 1] - counts[i1 + 1, j0] + counts[i0, j0]
        return beyond | (meets > 0) | ~np.isfinite(lon_lo + lon_hi + lat_lo + lat_hi)

    @cached_property
    def z(self) -> np.ndarray:  # type: ignore[override]  # mypy is wrong: a cached_property is writeable
        """(ny, nx) heights at the plane grid's nodes (the composed surface's; where no-data, as filled)."""
        X, Y = np.meshgrid(self.x, self.y)
        return self.composed(X.ravel(), Y.ravel(), [(0, 0)])[0].reshape(X.shape)

    @property
    def _spline(self):
        return self.source._spline

    @property
    def _polynomials(self):
        return self.source._polynomials

    def composed(self, x: np.ndarray, y: np.ndarray, orders, cells=None) -> list[np.ndarray]:
        """``d^(ox + oy) z / dx^ox dy^oy`` at flat plane points, blocked or not, by the chain rule (up to order 2).

        ``cells``: the points' plane cells as :meth:`_cells` gives them, where known already.
        """
        order = max(ox + oy for ox, oy in orders)
        if self.inverse.on_plane_cells:
            j, i, tx, ty, dx, dy, _ = self._cells(x, y) if cells is None else cells
            maps = self.inverse.at_cells(i, j, tx, ty, dx, dy, order)
        else:  # coarse cells: the inverse is interpolated on finer ones, found here
            maps = self.inverse.evaluate(x, y, order)
        lon, lat = maps[0, 0]
        wanted = [(0, 0)] if order == 0 else [(1, 0), (0, 1)] + ([(2, 0), (1, 1), (0, 2)] if order == 2 else [])
        if any(ox + oy == 0 for ox, oy in orders):
            wanted = [(0, 0)] + [w for w in wanted if w != (0, 0)]
        # Beyond the outermost centres (the band round the raster) the heights are those at them, the nearest
        # data: lon and lat clamped, the derivatives across the clamp nought. Extrapolating the edge cells'
        # cubics there made heights of 11 km on topobathy's corners.
        source = self.source
        lon_c, lat_c = np.clip(lon, source.x[0], source.x[-1]), np.clip(lat, source.y[0], source.y[-1])
        along_lon, along_lat = (lon_c == lon).astype(float), (lat_c == lat).astype(float)
        s = dict(zip(wanted, source.evaluate_anywhere(lon_c, lat_c, wanted)))
        for key, kept in (
            ((1, 0), along_lon),
            ((0, 1), along_lat),
            ((2, 0), along_lon),
            ((0, 2), along_lat),
            ((1, 1), along_lon * along_lat),
        ):
            if key in s:
                s[key] = s[key] * kept
        out = []
        for ox, oy in orders:
            if ox + oy == 0:
                out.append(s[0, 0])
                continue
            if ox + oy == 1:  # z_x = S_lon lon_x + S_lat lat_x
                u, v = maps[ox, oy]
                out.append(s[1, 0] * u + s[0, 1] * v)
                continue
            # Second order: a = (1, 0) or (0, 1) and b likewise, ox + oy = 2.
            first, second = ((1, 0), (1, 0)) if ox == 2 else (((0, 1), (0, 1)) if oy == 2 else ((1, 0), (0, 1)))
            ua, va = maps[first]
            ub, vb = maps[second]
            uab, vab = maps[ox, oy]
            out.append(
                s[2, 0] * ua * ub + s[1, 1] * (ua * vb + va * ub) + s[0, 2] * va * vb + s[1, 0] * uab + s[0, 1] * vab
            )
        return out

    def evaluate(self, x: np.ndarray, y: np.ndarray, orders) -> list[np.ndarray]:
        cells = self._cells(x, y)
        return [np.where(cells[-1], np.nan, value) for value in self.composed(x, y, orders, cells)]

    def evaluate_anywhere(self, x: np.ndarray, y: np.ndarray, orders) -> list[np.ndarray]:
        return self.composed(x, y, orders)

    def all_passable(self) -> _ComposedGrid:
        return _ComposedGrid(
            self.x, self.y, self.source.all_passable(), self.inverse, np.zeros_like(self.blocked_cells)
        )

    def with_invalid(self, invalid: np.ndarray) -> _Grid:  # pragma: no cover - refused before (a lon/lat raster)
        raise InvalidValueError("a geographic raster's cells are not the plane's: its no-data cannot be set there")

    def with_interpolation(self, interpolation: str) -> _ComposedGrid:
        return _ComposedGrid(
            self.x, self.y, self.source.with_interpolation(interpolation), self.inverse, self.blocked_cells
        )

    def scaled(self, factor: float) -> _ComposedGrid:
        return _ComposedGrid(self.x, self.y, self.source.scaled(factor), self.inverse, self.blocked_cells)

    def breaklines(self) -> tuple[np.ndarray, np.ndarray]:
        return self.x[1:-1], self.y[1:-1]

    def split_polyline(self, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The polyline cut at the plane grid's lines and the raster's meridians and parallels
        (:func:`~rmdijkstra.surfaces.meridian_cuts.split_on_meridians`)."""
        return split_on_meridians(self, vertices)

    def curve_cuts(self, curve) -> tuple[np.ndarray, np.ndarray]:
        """Where a SpectralCurve's elements cross the plane grid's lines and the raster's meridians and parallels
        (:func:`~rmdijkstra.surfaces.meridian_cuts.curve_meridian_cuts`)."""
        return curve_meridian_cuts(self, curve)


def _composed(source: _Grid, frame: CoordinateFrame) -> _ComposedGrid:
    """A geographic raster's grid on the plane of ``frame``: a plane grid of about its own cell size holding its
    cells, and the inverse projection interpolated on it (:class:`~rmdijkstra.surfaces.inverse.InverseProjection`)."""
    (xmin, xmax, ymin, ymax), dx, dy = _plane_rectangle(source, frame)
    nx, ny = int(np.ceil((xmax - xmin) / dx)) + 1, int(np.ceil((ymax - ymin) / dy)) + 1
    x, y = np.linspace(xmin, xmax, nx), np.linspace(ymin, ymax, ny)
    try:
        inverse = InverseProjection(
            frame.from_plane, lambda gx, gy, values: _Grid(gx, gy, values, np.zeros(values.shape, bool), "cubic"), x, y
        )
    except ValueError as error:
        raise RasterError(
            f"this geographic raster ({frame.crs_name}, {_extent_text(_cells_box(source.x, source.y))}) "
            f"cannot be planned in a local plane: {error} (a raster at or "
            "next to a pole); reproject it to a polar stereographic CRS (EPSG:3413 in the north, "
            "EPSG:3031 in the south) or crop it"
        ) from None
    return _ComposedGrid(x, y, source, inverse)


class RasterSurface:
    """A height surface from an elevation raster: a DEM as a first-class surface.

    Parameters
    ----------
    elevation : (rows, columns) array_like
        Heights at the cell centres (a masked array's mask counts as no-data).
    transform : Affine or (a, b, c, d, e, f), optional
        The raster's affine transform as rasterio gives it (x = a col + c,
        y = e row + f at cell corners; e < 0 when rows run south). North-up
        only: b and d must be 0.
    x, y : (columns,) and (rows,) array_like, optional
        Instead of ``transform``: the cell centres' coordinates, strictly
        monotonic (not necessarily evenly spaced).
    crs : str, int, pyproj.CRS or rasterio CRS, optional
        The raster's coordinate reference system (needs the ``geo`` extra).
        Projected: used as it is. Geographic (degrees): the raster is
        interpolated on its own lon/lat grid (so its heights at its cell
        centres are its values) and planned in a local transverse Mercator
        projection centred on it, in metres: the height at a plane point is
        the interpolant at its lon/lat, the gradient and Hessian by the chain
        rule (:class:`_ComposedGrid`); a plane grid of about its cell size
        carries what is passable (:attr:`frame` converts points to and from
        lon/lat; longitudes 0..360 work as well as -180..180). A raster too
        wide for one local plane (scale error above :data:`MAX_SCALE_ERROR`)
        or reaching a pole is refused.
    nodata : float, optional
        The value marking cells without data (NaN always does).
    mask : (rows, columns) bool array_like, or callable, optional
        True where there is no data (the sea, say); or a function of the
        (rows, columns) elevation array that returns it (``lambda z: z < 0``).
        Infinite heights are no-data too, with a warning that counts them.
    fill_nodata : bool or int
        Fill holes in the data instead of making them impassable, each cell
        from its nearest valid cell: True fills every no-data region that does
        not reach the raster's edge (gaps, not the sea around an island); an
        integer n fills every region of at most n cells, wherever it is. Cells
        the user's ``mask`` marks are never filled.
    interpolation : {"cubic", "linear"}
        Bicubic spline (C², exact gradient and Hessian) or bilinear (C⁰).
    vertical_unit : {"m", "ft", "us-ft"}
        The heights' unit; converted to the plane's unit (the CRS's, metres
        without a CRS or for a geographic one).

    Attributes
    ----------
    bounds : (xmin, xmax, ymin, ymax)
        The outermost cell centres in the plane: the planner's default bounds.
    x, y : (nx,) and (ny,) float
        The plane grid's cell centres, increasing.
    elevation : (ny, nx) float
        Heights on the plane grid in the plane's unit, NaN at no-data (a
        geographic raster's: its interpolant at the plane nodes).
    spacing : (2,) float
        The smallest cell size on each axis, in the plane.
    frame : CoordinateFrame
    crs : pyproj.CRS or None
    interpolation : str
    footprint : (lon0, lon1, lat0, lat1) or None
        A geographic raster's own cells, in its longitudes and latitudes: a
        start or goal beyond them is outside it (the plane grid, a rectangle,
        holds them and more). None for a projected one.

    Raises
    ------
    InvalidValueError, InvalidTypeError
        Naming the parameter: a raster that is not 2-D or smaller than 4 x 4,
        a rotated transform, a mask of the wrong shape, an unknown vertical
        unit, a CRS neither projected nor geographic, all cells no-data.
    RasterError
        A geographic raster too wide for a local plane or reaching a pole,
        naming its extent and what to do.

    Examples
    --------
    >>> z = np.add.outer(np.arange(5.0), np.arange(6.0))      # z = row + column
    >>> dem = RasterSurface(z, transform=(10.0, 0, 0, 0, -10.0, 50.0))
    >>> dem.bounds
    (5.0, 55.0, 5.0, 45.0)
    >>> round(float(dem.height(15.0, 45.0)), 12), tuple(round(float(g), 12) for g in dem.gradient(15.0, 45.0))
    (1.0, (0.1, -0.1))
    """

    def __init__(
        self,
        elevation: ArrayLike,
        *,
        transform=None,
        x: ArrayLike | None = None,
        y: ArrayLike | None = None,
        crs=None,
        nodata: float | None = None,
        mask: ArrayLike | None = None,
        fill_nodata: bool = False,
        interpolation: str = "cubic",
        vertical_unit: str = "m",
    ) -> None:
        self.interpolation = choice(interpolation, "interpolation", INTERPOLATIONS)
        _check_fill_nodata(fill_nodata)
        vertical = metres_per_vertical_unit(vertical_unit)
        check_crs_type(crs)
        xs, ys, z, invalid, self._flips = _raster_cells(elevation, transform, x, y, nodata, mask, fill_nodata)
        self.crs = as_crs(crs)
        grid = _Grid(xs, ys, _filled(z, invalid), invalid, self.interpolation)
        #: Whether any of the raster's own cells is no-data (or masked): a geographic raster's plane grid also
        #: blocks the corners of its rectangle beyond the raster's curved outline, which are not the data's.
        self.no_data_in_source = bool(invalid.any())
        if self.crs is not None and self.crs.is_geographic:
            # Interpolated on its own lon/lat grid, so that its heights at its cell centres are its values,
            # and composed with the inverse of a local projection centred on it (planned in metres).
            # The raster's own area in its longitudes and latitudes (None for a projected raster).
            self.footprint: tuple[float, float, float, float] | None = _cells_box(xs, ys)
            crs_code = self.crs.to_epsg()
            _check_extent(self.footprint, f"EPSG:{crs_code}" if crs_code is not None else self.crs.name)
            lon0, lat0 = 0.5 * (xs[0] + xs[-1]), 0.5 * (ys[0] + ys[-1])
            self.frame = CoordinateFrame(
                self.crs, local_projection(self.crs, lon0, lat0), wraps=bool(xs[-1] > 180.0), centre_lon=float(lon0)
            )
            grid = _composed(grid.scaled(vertical) if vertical != 1.0 else grid, self.frame)
            _warn_if_distorted(grid)
        else:
            self.frame = CoordinateFrame(self.crs)
            self.footprint = None
            scale = vertical / self.frame.metres_per_unit  # heights in the plane's unit
            if scale != 1.0:
                grid = grid.scaled(scale)
        if grid.blocked_cells.all():
            raise InvalidValueError("elevation has no 2 x 2 block of valid cells: nothing to plan on")
        self._grid = grid

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax): the outermost cell centres in the plane (the planner's default bounds)."""
        g = self._grid
        return float(g.x[0]), float(g.x[-1]), float(g.y[0]), float(g.y[-1])

    @property
    def x(self) -> np.ndarray:
        """(nx,) float: the plane grid's cell centres on x, increasing."""
        return self._grid.x

    @property
    def y(self) -> np.ndarray:
        """(ny,) float: the plane grid's cell centres on y, increasing."""
        return self._grid.y

    @property
    def elevation(self) -> np.ndarray:
        """(ny, nx) float: the heights on the plane grid in the plane's unit, NaN at no-data."""
        return np.where(self._grid.invalid, np.nan, self._grid.z)

    @property
    def no_data(self) -> np.ndarray:
        """(ny, nx) bool: the plane grid's no-data cells."""
        return self._grid.invalid

    @property
    def spacing(self) -> np.ndarray:
        """(2,) float: the smallest cell size on each axis, in the plane."""
        return np.array([np.min(np.diff(self._grid.x)), np.min(np.diff(self._grid.y))])

    @property
    def breaklines(self) -> tuple[np.ndarray, np.ndarray]:
        """The x and y of the lines across which the interpolant is not smooth
        (see :mod:`rmdijkstra.numerics.piecewise`).

        Bilinear: every inner cell centre's, where the gradient jumps. Bicubic:
        the spline's interior knots (not-a-knot: the centres but the second and
        the last but one), where the third derivatives jump.
        """
        return self._grid.breaklines()

    def split_polyline(self, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``vertices`` (N, 2) with a vertex added wherever a segment crosses a line where the interpolant is not
        analytic: ``(points (M, 2), owner (M - 1,))``, each new segment's original one. A projected raster's are
        its :attr:`breaklines`; a geographic raster's also its meridians and parallels, curves in the plane."""
        return self._grid.split_polyline(np.asarray(vertices, dtype=float))

    def curve_cuts(self, curve) -> tuple[np.ndarray, np.ndarray]:
        """Where a SpectralCurve's elements cross a line where the interpolant is not analytic: element (C,) and
        local parameter (C,); a geographic raster's meridians and parallels included (curves in the plane)."""
        return self._grid.curve_cuts(curve)

    @cached_property
    def smooth_twin(self) -> RasterSurface | None:
        """The same raster, bicubic, where this one is bilinear (None otherwise): the geodesic's refinement
        starts on it, where Newton's steps do not cross creases, and finishes on this one."""
        if self.interpolation != "linear":
            return None
        return self._twin(self._grid.with_interpolation("cubic"))

    def _twin(self, grid: _Grid) -> RasterSurface:
        """The same raster on another grid of the same plane (its CRS and frame), none of its twins cached."""
        twin = copy.copy(self)
        twin.interpolation, twin._grid = grid.interpolation, grid
        for cached in ("smooth_twin", "without_no_data"):
            twin.__dict__.pop(cached, None)
        return twin

    @property
    def creases(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The breaklines across which the gradient jumps: a bilinear raster's, None for the bicubic (C² there).

        The geodesic holds its elements' ends on them (:mod:`rmdijkstra.geodesic.creases`).
        """
        if self.interpolation != "linear" or self.frame.geographic:
            # A geographic raster's creases run along its meridians and parallels, curves in the plane: the
            # geodesic cannot hold its ends on them; its lengths are resolved by the adaptive rule instead.
            return None
        return self.breaklines

    def __repr__(self) -> str:
        ny, nx = len(self._grid.y), len(self._grid.x)
        crs = "" if self.crs is None else f", crs {self.frame.crs_name}"
        return f"RasterSurface({ny} x {nx} cells, {self.interpolation}{crs}, bounds {self.bounds})"

    def _evaluate(self, x, y, *orders):
        x, y, shape = coordinates(x, y)
        x, y = np.broadcast_to(x, shape).ravel(), np.broadcast_to(y, shape).ravel()
        return tuple(value.reshape(shape) for value in self._grid.evaluate(x, y, orders))

    def height(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Heights at (x, y) in the plane (same shape), NaN on no-data and outside the raster."""
        return self._evaluate(x, y, (0, 0))[0]

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """``(dz/dx, dz/dy)`` of the interpolant, exact; NaN where the height is."""
        return self._evaluate(x, y, (1, 0), (0, 1))

    def hessian(self, x: ArrayLike, y: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(z_xx, z_xy, z_yy)`` of the interpolant, exact (inside a cell for ``"linear"``)."""
        return self._evaluate(x, y, (2, 0), (1, 1), (0, 2))

    def passable(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """(same shape) bool: on the raster and on no interpolation cell that touches a no-data cell."""
        x, y, shape = coordinates(x, y)
        return ~self._grid.blocked(np.broadcast_to(x, shape).ravel(), np.broadcast_to(y, shape).ravel()).reshape(shape)

    def blocked_segments(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(E,) bool: the straight segments ``a[e] -> b[e]`` ((E, 2) each) that enter no-data or leave the raster.

        Exact, one test per interpolation cell the segment crosses.
        """
        return blocked_segments(self._grid, np.asarray(a, float), np.asarray(b, float))

    def blocked_points(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where the segments ``a[e] -> b[e]`` ((E, 2) each) run through blocked cells: a point inside each
        blocked cell crossed (the middle of the piece of segment in it), (P, 2), and its segment (P,)."""
        owner, points = _cell_pieces(self._grid, np.asarray(a, float), np.asarray(b, float))
        inside = self._grid.blocked(points[:, 0], points[:, 1])
        return points[inside], owner[inside]

    @property
    def blocked_cells(self) -> np.ndarray:
        """(ny - 1, nx - 1) bool: the interpolation cells between the plane grid's centres that touch no-data."""
        return self._grid.blocked_cells

    @cached_property
    def without_no_data(self) -> RasterSurface | None:
        """The same raster with every cell passable (None where none is blocked): the heights on passable
        terrain are this raster's, and its no-data holds its nearest valid cell's. The geodesic around
        impassable terrain refines its free pieces on it (:mod:`rmdijkstra.geodesic.impassable`)."""
        if not self._grid.blocked_cells.any():
            return None
        grid = self._grid
        return self._twin(grid.all_passable())

    def with_obstacle_cells(self, mask: np.ndarray, name: str = "obstacles") -> RasterSurface:
        """A copy of this raster with the cells ``mask`` marks impassable, as no-data is (heights kept, fit shared).

        Parameters
        ----------
        mask : (rows, columns) bool array
            Aligned with the elevation as it was given (rows and columns in its order, as ``mask=`` is).
        name : str
            The parameter to name in errors.
        """
        flip_x, flip_y, shape = self._flips
        mask = np.asarray(mask)
        if mask.dtype != bool:
            raise InvalidValueError(
                f"{shown(name)} as a mask must be a boolean array (True on obstacle cells), got dtype {mask.dtype}"
            )
        if mask.shape != shape:
            raise InvalidValueError(
                f"{shown(name)} as a mask must have the elevation's shape {shape}, got {mask.shape}"
            )
        if self.frame.geographic:
            raise InvalidValueError(
                f"{shown(name)} as a mask needs a projected raster (this one's cells are in "
                "lon/lat, not the plane's); give the obstacles as polygons in lon/lat instead"
            )
        cells = mask[:, ::-1] if flip_x else mask
        cells = cells[::-1] if flip_y else cells
        twin_grid = self._grid.with_invalid(self._grid.invalid | cells)
        if twin_grid.blocked_cells.all():
            raise InvalidValueError(f"{shown(name)} cover every cell of the raster: nothing to plan on")
        return self._twin(twin_grid)

    def to_plane(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Points in the raster's CRS (lon/lat for a geographic one) in the planner's plane."""
        return self.frame.to_plane(x, y)

    def from_plane(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Plane points in the raster's own CRS."""
        return self.frame.from_plane(x, y)
