"""A geographic raster's local plane: the extent it may have, the plane rectangle holding it, its scale error.

A raster in longitude and latitude is planned in a local transverse Mercator plane centred on it
(:class:`~rmdijkstra.surfaces.frame.CoordinateFrame`); :mod:`.raster` composes its interpolant with the
inverse projection there. These are the checks and the geometry around that plane.
"""

from __future__ import annotations

import numpy as np

from .._held_warnings import warn as held_warn
from ..errors import RasterError
from .frame import RIGHT_ANGLE, CoordinateFrame

__all__ = ["SCALE_ERROR", "MAX_SCALE_ERROR"]

#: The local projection's scale error above which a geographic raster warns (at its sides).
SCALE_ERROR = 1e-3
#: The largest scale error of the local transverse Mercator a geographic raster may have at its sides:
#: beyond it (a raster reaching about 18 degrees of arc from its central meridian) it is refused; above
#: :data:`SCALE_ERROR` it warns.
MAX_SCALE_ERROR = 5e-2
# The mean Earth radius, metres.
_EARTH_RADIUS = 6_371_000.0
# Degrees in a full turn of longitude.
_FULL_TURN = 360.0
# The plane rectangle is this many plane cells wider than the sampled outline of the raster's cells.
_OUTLINE_PAD = 1e-3
# Degrees in messages: rounded to this many decimals first (a cell box's 0.05 - 0.05 is 1.8e-16).
_DEGREE_DECIMALS = 9


def _cells_box(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float, float]:
    """``(xmin, xmax, ymin, ymax)`` of a grid's cells, centred on the increasing ``x`` and ``y``: they reach
    half a cell past the outermost centres."""
    half_x, half_y = 0.5 * np.min(np.diff(x)), 0.5 * np.min(np.diff(y))
    return float(x[0] - half_x), float(x[-1] + half_x), float(y[0] - half_y), float(y[-1] + half_y)


def _plane_rectangle(source, frame: CoordinateFrame):
    """The plane rectangle holding a geographic raster's cells (:func:`_cells_box`), and its cell sizes in the plane."""
    lon, lat = source.x, source.y
    rectangle = frame.outer_rectangle(_cells_box(lon, lat))
    # The plane cell: the raster's smallest cell in metres, at the latitude farthest from the equator.
    polar = lat[np.argmax(np.abs(lat))]
    row_x = frame.to_plane(lon, np.full_like(lon, polar))[0]
    middle = lon[len(lon) // 2]
    column_y = frame.to_plane(np.full_like(lat, middle), lat)[1]
    dx, dy = float(np.min(np.abs(np.diff(row_x)))), float(np.min(np.abs(np.diff(column_y))))
    # The outline is sampled: between its samples it bows out by millimetres, which this much more holds.
    xmin, xmax, ymin, ymax = rectangle
    pad_x, pad_y = _OUTLINE_PAD * dx, _OUTLINE_PAD * dy
    return (xmin - pad_x, xmax + pad_x, ymin - pad_y, ymax + pad_y), dx, dy


def _warn_if_distorted(grid) -> None:
    """Warn where the local projection's scale error exceeds :data:`SCALE_ERROR` at the raster's far sides.

    A transverse Mercator's scale at a distance d from its central meridian
    is 1 + (d / R)^2 / 2 (R the Earth's radius): lengths there read long by that.
    """
    reach = max(abs(grid.x[0]), abs(grid.x[-1]))
    error = 0.5 * (reach / _EARTH_RADIUS) ** 2
    if error > SCALE_ERROR:
        held_warn(
            f"RasterSurface: this geographic raster spans {2 * reach / 1000:.0f} km east-west; in its local "
            f"transverse Mercator plane lengths near its sides read up to {error:.1e} too long; reproject "
            "it to a projected CRS made for the region, or crop it"
        )


def _extent_text(box) -> str:
    """``"longitude a to b, latitude c to d"`` of a ``(lon0, lon1, lat0, lat1)`` box, for messages."""
    lon0, lon1, lat0, lat1 = (round(float(v), _DEGREE_DECIMALS) + 0.0 for v in box)
    return f"longitude {lon0:.7g} to {lon1:.7g}, latitude {lat0:.7g} to {lat1:.7g}"


def _check_extent(box: tuple[float, float, float, float], frame_name: str) -> None:
    """A RasterError where a geographic raster's cells ``(lon0, lon1, lat0, lat1)`` are beyond a local plane:
    latitudes past the poles, more than a turn of longitude, or a transverse Mercator scale error at the sides
    above :data:`MAX_SCALE_ERROR` (on the sphere k = 1 / sqrt(1 - (cos lat sin dlon)^2))."""
    lon0, lon1, lat0, lat1 = box
    extent = _extent_text(box)
    remedy = (
        "crop it to the region you plan in (rasterio's window=, gdal_translate -projwin) or reproject it to "
        "a projected CRS made for the region (gdalwarp -t_srs EPSG:...)"
    )
    if lat0 < -RIGHT_ANGLE or lat1 > RIGHT_ANGLE:
        raise RasterError(
            f"this geographic raster ({frame_name}) has cells at latitudes beyond the poles ({extent}); "
            "check its transform or its y / latitude vector"
        )
    half = 0.5 * (lon1 - lon0)
    nearest = 0.0 if lat0 <= 0.0 <= lat1 else min(abs(lat0), abs(lat1))  # the latitude nearest the equator
    reach = np.cos(np.radians(nearest)) * np.sin(np.radians(min(half, RIGHT_ANGLE)))
    error = np.inf if reach >= 1.0 else 1.0 / np.sqrt(1.0 - reach * reach) - 1.0
    if half * 2 > _FULL_TURN or error > MAX_SCALE_ERROR:
        raise RasterError(
            f"this geographic raster ({frame_name}) spans {extent}: too wide for the local transverse "
            f"Mercator plane it is planned in (its scale error at the sides would be "
            f"{'unbounded' if not np.isfinite(error) else f'{error:.2g}'}, the limit is "
            f"{MAX_SCALE_ERROR:g}); {remedy}"
        )
