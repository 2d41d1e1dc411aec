"""Where a raster's coordinates live: its CRS, the plane the planner works in, and the units of both.

The metric ``h = I + grad z grad z^T`` needs plane coordinates and heights in
one unit. A raster in a projected CRS (metres, feet) is planned in that CRS as
it is, its heights converted to the CRS's unit where ``vertical_unit``
differs. A raster in a geographic CRS (degrees) is planned in a local
transverse Mercator projection centred on it (:func:`local_projection`), in
metres; :class:`CoordinateFrame` converts points between the raster's own
coordinates and that plane, so that start, goal and path can be given and read
in lon/lat. pyproj is needed only where there is a CRS (the ``geo`` extra).
"""

from __future__ import annotations

from functools import lru_cache
from typing import cast

import numpy as np

from ..errors import InvalidTypeError, InvalidValueError, MissingExtraError

__all__ = ["CoordinateFrame", "VERTICAL_UNITS", "local_projection", "require_pyproj", "shared_transformer"]

#: Vertical units and their length in metres.
VERTICAL_UNITS = {
    "m": 1.0,
    "metre": 1.0,
    "meter": 1.0,
    "metres": 1.0,
    "meters": 1.0,
    "ft": 0.3048,
    "foot": 0.3048,
    "feet": 0.3048,
    "us-ft": 1200.0 / 3937.0,
    "us_survey_foot": 1200.0 / 3937.0,
}

_GEO_EXTRA = 'pip install "rmdijkstra[geo]"'
# Samples per edge of a longitude-latitude box when finding the plane rectangle inside it.
_OUTLINE_SAMPLES = 256
_FULL_TURN = 360.0
_HALF_TURN = 180.0

#: The range of a geographic point's longitude (-180 to 180, or 0 to 360 east) and its largest latitude:
#: the one range that start, goal and obstacle coordinates in degrees are checked against.
LONGITUDES = (-180.0, 360.0)
RIGHT_ANGLE = 90.0


def require_pyproj(why: str):
    """The pyproj module, or an ImportError that says which extra to install."""
    try:
        import pyproj
    except ImportError:  # pragma: no cover - the geo extra is installed in CI
        raise MissingExtraError(f"{why} needs pyproj, part of the geo extra: {_GEO_EXTRA}") from None
    return pyproj


def metres_per_vertical_unit(unit) -> float:
    """How many metres one ``vertical_unit`` is; an InvalidValueError naming the unit otherwise."""
    key = unit.strip().lower() if isinstance(unit, str) else unit
    if key not in VERTICAL_UNITS:
        raise InvalidValueError(f"vertical_unit must be one of {sorted(set(VERTICAL_UNITS))}, got {unit!r}")
    return VERTICAL_UNITS[key]


def as_crs(crs):
    """``crs`` (anything pyproj.CRS takes: "EPSG:32610", an int, WKT, a rasterio CRS) as a pyproj.CRS, or None.

    Refuses a CRS that is neither projected nor geographic (a geocentric one, an engineering one).
    """
    if crs is None:
        return None
    pyproj = require_pyproj("a raster with a crs")
    try:
        value = crs.to_wkt() if hasattr(crs, "to_wkt") and not isinstance(crs, pyproj.CRS) else crs
        parsed = pyproj.CRS.from_user_input(value)
    except (pyproj.exceptions.CRSError, TypeError, ValueError) as error:
        raise InvalidValueError(
            f"crs must be a coordinate reference system pyproj knows, got {crs!r:.80}: {error}"
        ) from None
    if parsed.is_compound:  # horizontal + vertical: the heights' unit is vertical_unit's
        parsed = parsed.sub_crs_list[0]
    if not (parsed.is_projected or parsed.is_geographic):
        raise InvalidValueError(
            f"crs {parsed.name!r} is neither projected nor geographic; reproject the raster "
            "to a projected CRS (metres or feet) or to longitude/latitude"
        )
    return parsed


def local_projection(crs, lon0: float, lat0: float):
    """A transverse Mercator projection centred on (lon0, lat0), on the datum of the geographic ``crs``, in metres.

    Within a few hundred kilometres of its centre its scale error is below
    1e-3 (k = 1 + (d / R)^2 / 2 at a distance d from the central meridian).
    """
    pyproj = require_pyproj("a geographic raster")
    from pyproj.crs import ProjectedCRS
    from pyproj.crs.coordinate_operation import TransverseMercatorConversion

    conversion = TransverseMercatorConversion(
        latitude_natural_origin=lat0, longitude_natural_origin=lon0, scale_factor_natural_origin=1.0
    )
    geodetic = crs.geodetic_crs if crs.geodetic_crs is not None else pyproj.CRS("EPSG:4326")
    return ProjectedCRS(conversion=conversion, geodetic_crs=geodetic, name=f"local TM at ({lon0:g}, {lat0:g})")


def _horizontal_metres(crs) -> float:
    """Metres per unit of a projected CRS's axes."""
    axis = crs.axis_info[0]
    factor = axis.unit_conversion_factor
    if not factor or axis.unit_name.lower() in ("degree", "radian"):
        raise InvalidValueError(f"crs {crs.name!r} has axes in {axis.unit_name}, not a length")
    return float(factor)


#: Transformers kept for reuse: one pair of CRSs each (a raster's frame needs up to three).
_TRANSFORMERS_KEPT = 64


@lru_cache(maxsize=_TRANSFORMERS_KEPT)
def shared_transformer(source, target):
    """The pyproj Transformer from ``source`` to ``target`` (pyproj CRSs), x and y as longitude and latitude.

    Making one has PROJ choose the operation (about 30 ms, 10 s of the test suite when every frame made its
    three); frames of the same CRSs share it. Sharing is safe: from pyproj 3.1 a Transformer gives each
    thread its own PROJ object.
    """
    import pyproj

    return pyproj.Transformer.from_crs(source, target, always_xy=True)


@lru_cache(maxsize=1)
def _wgs84():
    import pyproj

    return pyproj.CRS("EPSG:4326")


class CoordinateFrame:
    """The raster's own coordinates, the plane the planner works in, and the conversions between them.

    Parameters
    ----------
    crs : pyproj.CRS or None
        The raster's CRS; None for arrays without one (coordinates in the
        vertical unit's length, no conversion to longitude and latitude).
    plane_crs : pyproj.CRS or None
        The planner's plane: ``crs`` itself when projected, a local
        projection when ``crs`` is geographic.
    wraps : bool
        Whether the raster's longitudes run 0..360 (returned in that convention).
    centre_lon : float, optional
        A geographic raster's central longitude, in its own convention: longitudes are returned within
        180 degrees of it (continuous over the raster, whichever convention it uses: 170..190, 350..370 or
        -10..10). Without it, ``wraps`` chooses 0..360 or -180..180.

    Attributes
    ----------
    geographic : bool
    metres_per_unit : float
        Metres per plane coordinate unit (heights are in that unit too).
    """

    def __init__(self, crs=None, plane_crs=None, *, wraps: bool = False, centre_lon: float | None = None) -> None:
        self.crs = crs
        self.centre_lon = centre_lon
        self.plane_crs = plane_crs if plane_crs is not None else crs
        self.geographic = bool(crs is not None and crs.is_geographic)
        self.wraps = wraps
        self.metres_per_unit = 1.0 if self.plane_crs is None else _horizontal_metres(self.plane_crs)
        # The transformers are made when first used, and shared by frames of the same CRSs (shared_transformer).
        if self.geographic:
            require_pyproj("a geographic raster")
        if self.plane_crs is not None:
            require_pyproj("a raster with a crs")

    @property
    def crs_name(self) -> str | None:
        """Str or None : ``"EPSG:32610"`` where the CRS has an EPSG code, else its name; None without a CRS."""
        if self.crs is None:
            return None
        code = self.crs.to_epsg()
        return f"EPSG:{code}" if code is not None else self.crs.name

    def __repr__(self) -> str:
        plane = "" if not self.geographic else f", planned in {self.plane_crs.name}"
        return f"CoordinateFrame({self.crs_name}{plane})"

    def to_plane(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """The planner's plane coordinates of points in the raster's CRS: (x, y) arrays of one shape."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if not self.geographic:
            return x, y
        px, py = (np.asarray(v, dtype=float) for v in shared_transformer(self.crs, self.plane_crs).transform(x, y))
        return px, py

    def from_plane(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Points of the plane in the raster's own CRS (longitudes in the raster's convention)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if not self.geographic:
            return x, y
        lon, lat = (np.asarray(v, dtype=float) for v in shared_transformer(self.plane_crs, self.crs).transform(x, y))
        if self.centre_lon is not None:  # within half a turn of the raster's centre, in its convention
            return self.centre_lon + (lon - self.centre_lon + _HALF_TURN) % _FULL_TURN - _HALF_TURN, lat
        if self.wraps:
            lon = np.where(lon < 0.0, lon + _FULL_TURN, lon)
        return lon, lat

    def to_lonlat(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """WGS84 longitude (-180..180) and latitude of plane points; an InvalidValueError without a CRS."""
        if self.plane_crs is None:
            raise InvalidValueError(
                "the raster has no crs, so its points have no longitude and latitude; give RasterSurface(..., crs=...)"
            )
        to_lonlat = shared_transformer(self.plane_crs, _wgs84())
        lon, lat = (np.asarray(v, dtype=float) for v in to_lonlat.transform(np.asarray(x, float), np.asarray(y, float)))
        return (lon + _HALF_TURN) % _FULL_TURN - _HALF_TURN, lat

    def inner_rectangle(self, box) -> tuple[float, float, float, float]:
        """The largest plane rectangle ``(xmin, xmax, ymin, ymax)`` inside a ``(lon0, lon1, lat0, lat1)`` box.

        The box's meridians and parallels are curves in the plane: each side of
        the rectangle is the innermost point of its side of the box (sampled at
        :data:`_OUTLINE_SAMPLES` points). For a projected frame, the box itself.
        """
        if not self.geographic:
            return cast("tuple[float, float, float, float]", tuple(float(v) for v in box))
        west, east, south, north = self._outline(box)
        return float(west.max()), float(east.min()), float(south.max()), float(north.min())

    def outer_rectangle(self, box) -> tuple[float, float, float, float]:
        """The smallest plane rectangle ``(xmin, xmax, ymin, ymax)`` holding a ``(lon0, lon1, lat0, lat1)`` box.

        Each side is the outermost point of its side of the box (sampled as in
        :meth:`inner_rectangle`). For a projected frame, the box itself.
        """
        if not self.geographic:
            return cast("tuple[float, float, float, float]", tuple(float(v) for v in box))
        west, east, south, north = self._outline(box)
        return float(west.min()), float(east.max()), float(south.min()), float(north.max())

    def _outline(self, box):
        """The plane x of the box's west and east sides and y of its south and north, each (_OUTLINE_SAMPLES,)."""
        lon0, lon1, lat0, lat1 = (float(v) for v in box)
        s = np.linspace(0.0, 1.0, _OUTLINE_SAMPLES)
        along_lat, along_lon = lat0 + s * (lat1 - lat0), lon0 + s * (lon1 - lon0)
        west = self.to_plane(np.full_like(s, lon0), along_lat)[0]
        east = self.to_plane(np.full_like(s, lon1), along_lat)[0]
        south = self.to_plane(along_lon, np.full_like(s, lat0))[1]
        north = self.to_plane(along_lon, np.full_like(s, lat1))[1]
        return west, east, south, north

    def elevation_in_metres(self, z) -> np.ndarray:
        """Heights of the planner's surface (in the plane's unit) in metres."""
        return np.asarray(z, dtype=float) * self.metres_per_unit


def check_crs_type(crs) -> None:
    """A TypeError for a crs that is plainly not one (a list, a float)."""
    if crs is not None and isinstance(crs, (list, tuple, float, bool)):
        raise InvalidTypeError(
            f"crs must be a CRS (an EPSG string such as 'EPSG:32610', an int code, WKT), "
            f"got {type(crs).__name__} {crs!r:.60}"
        )
