"""What a :class:`~rmdijkstra.surfaces.raster.RasterSurface` is given, checked: its elevation, coordinates and no-data.

The transform or the cell-centre vectors, the elevation as a 2-D float array, the cells without data (NaN,
infinite heights, the nodata value, a mask), and the holes in the data that ``fill_nodata`` fills.
"""

from __future__ import annotations

import numbers

import numpy as np

from .._held_warnings import warn as held_warn
from .._validation import _short
from ..errors import InvalidTypeError, InvalidValueError

__all__ = ["MIN_RASTER_CELLS"]

#: Cells per side at least: a bicubic spline needs four values on each axis.
MIN_RASTER_CELLS = 4
# Elements of a transform a, b, c, d, e, f (x = a col + b row + c, y = d col + e row + f).
_AFFINE_ELEMENTS = 6


def _affine(transform) -> tuple[float, ...]:
    """``(a, b, c, d, e, f)`` of a rasterio/affine ``Affine`` or a 6- or 9-sequence in that order."""
    if all(hasattr(transform, name) for name in "abcdef"):
        values = [getattr(transform, name) for name in "abcdef"]
    else:
        try:
            values = list(transform)[:_AFFINE_ELEMENTS]
        except TypeError:
            raise InvalidTypeError(
                f"transform must be an affine transform (a, b, c, d, e, f) as rasterio gives, "
                f"got {type(transform).__name__} {_short(transform)}"
            ) from None
    try:
        values = [float(v) for v in values]
    except (TypeError, ValueError):
        raise InvalidValueError(
            f"transform must hold six numbers (a, b, c, d, e, f), got {_short(transform)}"
        ) from None
    if len(values) != _AFFINE_ELEMENTS or not all(np.isfinite(values)):
        raise InvalidValueError(f"transform must hold six finite numbers (a, b, c, d, e, f), got {_short(transform)}")
    a, b, c, d, e, f = values
    if b != 0.0 or d != 0.0:
        raise InvalidValueError(
            f"transform {tuple(values)} is rotated or sheared (b = {b:g}, d = {d:g}); only "
            "north-up rasters are supported: resample it first (for example rasterio.warp.reproject)"
        )
    if a == 0.0 or e == 0.0:
        raise InvalidValueError(f"transform {tuple(values)} has a cell of zero size (a = {a:g}, e = {e:g})")
    return a, b, c, d, e, f


def _elevation(elevation) -> tuple[np.ndarray, np.ndarray]:
    """The elevation as a 2-D float array, and the cells a masked array masks."""
    masked = np.ma.getmaskarray(elevation) if isinstance(elevation, np.ma.MaskedArray) else None
    try:
        z = np.ma.getdata(elevation) if masked is not None else np.asarray(elevation)
        if z.dtype.kind not in "biuf":
            raise TypeError
        z = z.astype(float)
    except (TypeError, ValueError):
        raise InvalidValueError(f"elevation must be a 2-D array of numbers, got {_short(elevation)}") from None
    if z.ndim != 2:
        raise InvalidValueError(f"elevation must be a 2-D array (rows, columns), got shape {z.shape}")
    if min(z.shape) < MIN_RASTER_CELLS:
        raise InvalidValueError(
            f"elevation must have at least {MIN_RASTER_CELLS} x {MIN_RASTER_CELLS} cells "
            f"(a bicubic spline needs four on each axis), got shape {z.shape}"
        )
    return z, (np.zeros(z.shape, bool) if masked is None else masked)


def _axis(values, name: str, size: int) -> np.ndarray:
    """A vector of cell-centre coordinates: 1-D, ``size`` long, finite, strictly monotonic."""
    try:
        v = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InvalidValueError(
            f"{name} must be a 1-D array of cell-centre coordinates, got {_short(values)}"
        ) from None
    if v.ndim != 1 or len(v) != size:
        raise InvalidValueError(
            f"{name} must be a 1-D array of {size} cell-centre coordinates (one per "
            f"{'column' if name == 'x' else 'row'} of elevation), got shape {v.shape}"
        )
    if not np.isfinite(v).all():
        raise InvalidValueError(f"{name} must be finite, got {float(v[~np.isfinite(v)][0])!r}")
    step = np.diff(v)
    if not (np.all(step > 0) or np.all(step < 0)):
        raise InvalidValueError(f"{name} must be strictly increasing or strictly decreasing, got {_short(values)}")
    return v


def _cell_centres(shape, transform, x, y) -> tuple[np.ndarray, np.ndarray]:
    """The (columns,) x and (rows,) y of the cell centres, from the transform or the vectors."""
    rows, columns = shape
    if transform is not None:
        if x is not None or y is not None:
            raise InvalidValueError("give either transform or x and y, not both")
        a, _, c, _, e, f = _affine(transform)
        return c + a * (np.arange(columns) + 0.5), f + e * (np.arange(rows) + 0.5)
    if x is None or y is None:
        raise InvalidValueError(
            "a raster needs its coordinates: transform=(a, b, c, d, e, f), or x= and y= (the cell centres' coordinates)"
        )
    return _axis(x, "x", columns), _axis(y, "y", rows)


def _warn_infinite(z: np.ndarray, masked: np.ndarray) -> None:
    """Warn that the raster's infinite heights (not masked) are taken as no-data, with their count and where.

    An infinite height is no height: a file's fill value written as inf, or an overflow. Planning on it is
    impossible, so it is impassable as NaN is, but not silently: the user may have meant a nodata value.
    """
    infinite = np.isinf(z) & ~masked
    if not infinite.any():
        return
    count = int(infinite.sum())
    row, column = (int(v) for v in np.argwhere(infinite)[0])
    signs = ", ".join(
        f"{int(n)} at {label}"
        for n, label in ((np.sum(infinite & (z > 0)), "+inf"), (np.sum(infinite & (z < 0)), "-inf"))
        if n
    )
    held_warn(
        f"RasterSurface: elevation holds {count} infinite height{'s' if count > 1 else ''} ({signs}; "
        f"the first at row {row}, column {column}); {'they are' if count > 1 else 'it is'} treated as "
        "no-data (impassable, as NaN is); if they mark something else, fix the raster or mask them "
        "yourself"
    )


def _invalid(z: np.ndarray, masked: np.ndarray, nodata, mask) -> tuple[np.ndarray, np.ndarray]:
    """(rows, columns) bool each: the cells without data (NaN, +-inf, the nodata value, masked), and the user's mask."""
    _warn_infinite(z, masked)
    invalid = ~np.isfinite(z) | masked
    if nodata is not None:
        if isinstance(nodata, bool) or not isinstance(nodata, numbers.Real):
            raise InvalidValueError(
                f"nodata must be a number (the value that marks cells without data), got {_short(nodata)}"
            )
        if not np.isnan(nodata):  # type: ignore[call-overload]  # numpy's stubs name no numbers.Real
            invalid |= z == float(nodata)
    if callable(mask):  # a rule on the heights, such as lambda z: z < 0 for the sea
        try:
            mask = mask(z.copy())
        except Exception as error:  # noqa: BLE001 - whatever the user's rule raises, say where it came from
            raise InvalidValueError(f"mask(elevation) raised {type(error).__name__}: {error}") from None
    if mask is not None:
        user = np.asarray(mask)
        if user.dtype != bool:
            raise InvalidValueError(
                f"mask must be a boolean array (True where there is no data), got dtype {user.dtype}"
            )
        if user.shape != z.shape:
            raise InvalidValueError(f"mask must have the elevation's shape {z.shape}, got {user.shape}")
        return invalid, user
    return invalid, np.zeros_like(invalid)


def _filled(z: np.ndarray, invalid: np.ndarray) -> np.ndarray:
    """``z`` with each no-data cell given its nearest valid cell's value (a finite grid to fit)."""
    if not invalid.any():
        return z
    from scipy.ndimage import distance_transform_edt  # only a raster with no-data needs scipy.ndimage

    nearest = distance_transform_edt(invalid, return_distances=False, return_indices=True)
    return z[tuple(nearest)]


def _holes(invalid: np.ndarray, largest: int | None) -> np.ndarray:
    """The no-data cells to fill: regions of at most ``largest`` cells, or (None) those off the raster's edge."""
    if not invalid.any():  # no region to label, and no scipy.ndimage to import (a tenth of a second)
        return np.zeros_like(invalid)
    from scipy.ndimage import label

    regions, count = label(invalid)  # 4-connected regions of no-data
    if not count:
        return np.zeros_like(invalid)
    if largest is not None:
        fill = np.bincount(regions.ravel(), minlength=count + 1) <= largest
    else:
        edge = np.unique(np.concatenate([regions[0], regions[-1], regions[:, 0], regions[:, -1]]))
        fill = np.ones(count + 1, bool)
        fill[edge] = False
    fill[0] = False  # label 0 is the valid cells
    return fill[regions]


def _check_fill_nodata(fill_nodata) -> None:
    """``fill_nodata`` is True, False or a number of cells >= 1 (:class:`RasterSurface`'s parameter)."""
    if not isinstance(fill_nodata, (bool, np.bool_, numbers.Integral)):
        raise InvalidTypeError(f"fill_nodata must be True, False or a number of cells >= 1, got {_short(fill_nodata)}")
    if not isinstance(fill_nodata, (bool, np.bool_)) and fill_nodata < 1:
        raise InvalidValueError(f"fill_nodata must be True, False or a number of cells >= 1, got {fill_nodata}")


def _raster_cells(
    elevation, transform, x, y, nodata, mask, fill_nodata
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple[bool, bool, tuple[int, ...]]]:
    """A raster's cells as :class:`RasterSurface` holds them: on increasing axes, its holes filled as asked.

    Returns
    -------
    xs, ys : (nx,) and (ny,) float
        The cell centres, increasing.
    z : (ny, nx) float
        The heights, ``fill_nodata``'s holes filled from their nearest valid cell.
    invalid : (ny, nx) bool
        The cells without data (or masked) that stay so.
    flips : (bool, bool, shape)
        Whether the columns ran west and the rows south, and the shape as given: how a mask as given is laid
        on the grid.
    """
    z, masked = _elevation(elevation)
    xs, ys = _cell_centres(z.shape, transform, x, y)
    missing, masked_out = _invalid(z, masked, nodata, mask)
    invalid = missing | masked_out
    if invalid.all():
        raise InvalidValueError(f"elevation is no-data everywhere ({z.size} cells): nothing to plan on")
    flips = (bool(xs[1] < xs[0]), bool(ys[1] < ys[0]), z.shape)
    if xs[1] < xs[0]:  # columns running west: the grid is flipped to increasing x
        xs, z, missing, masked_out = xs[::-1], z[:, ::-1], missing[:, ::-1], masked_out[:, ::-1]
    if ys[1] < ys[0]:  # rows running south, as most rasters' do
        ys, z, missing, masked_out = ys[::-1], z[::-1], missing[::-1], masked_out[::-1]
    invalid = missing | masked_out
    if fill_nodata is not False and fill_nodata != 0:
        # Only the data's own holes: what the user masked stays impassable.
        holes = _holes(missing, None if isinstance(fill_nodata, (bool, np.bool_)) else int(fill_nodata))
        holes &= ~masked_out
        z, invalid = np.where(holes, _filled(z, invalid), z), invalid & ~holes
    return xs, ys, z, invalid, flips
