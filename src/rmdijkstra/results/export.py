"""Writers for GIS tools: a result's path as GeoJSON and GPX (and, from :mod:`~rmdijkstra.results.profile`, its
elevation profile as CSV: :func:`profile_csv`).

Coordinates come from the result's surface: if it has a ``frame`` (a
georeferenced raster's coordinate frame), the planner's plane coordinates are
converted with ``frame.to_lonlat(x, y)`` for GeoJSON (RFC 7946: WGS84
longitude and latitude) and GPX, or with ``frame.from_plane(x, y)`` for a
GeoJSON in the raster's own CRS (``crs="native"``). A route across the
antimeridian is cut there into a MultiLineString (RFC 7946 section 3.1.9).
Longitudes are -180..180 in every file, the profile's CSV included. The frame
is used through this interface alone (duck typing):

``frame.from_plane(x, y) -> (X, Y)``
    Plane points (arrays) in the data's own CRS.
``frame.to_lonlat(x, y) -> (lon, lat)``
    WGS84 longitude (-180..180) and latitude, degrees.
``frame.crs_name``
    ``"EPSG:32610"``, another name, or None.
``frame.geographic``
    Whether the data's CRS is geographic (longitude and latitude).
``frame.elevation_in_metres(z)``, optional
    Heights in metres (GPX's unit); without it heights are taken as metres.
``frame.plane_crs``, optional
    The plane's CRS, whose axes' unit is the unit of lengths (:func:`length_unit`).

Every file is written whole or not at all (:func:`rmdijkstra._files.write_atomically`).

JSON has no infinity or NaN: a value that is not finite is written as null
(the error estimate of a failed refinement), and coordinates that are not
finite are an error rather than invalid JSON.
"""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from os import PathLike
from typing import Any

import numpy as np

from .._validation import choice
from ..errors import InvalidValueError
from ..surfaces.protocol import evaluate_height
from ._types import PlanResultBase
from .formats import GEOJSON_CRS, json_ready, length_unit, wrap_longitude
from .formats import write_whole as _write
from .profile import CSV_COLUMNS, _as_points_count, _path_of, elevation_profile, path_statistics, profile_csv

__all__ = [
    "to_geojson",
    "to_gpx",
    "profile_csv",
    "length_unit",
    "wrap_longitude",
    "GPX_NAMESPACE",
    "CSV_COLUMNS",
    "GEOJSON_CRS",
]

#: The GPX 1.1 namespace (https://www.topografix.com/GPX/1/1/).
GPX_NAMESPACE = "http://www.topografix.com/GPX/1/1"
_GPX_SCHEMA = f"{GPX_NAMESPACE} {GPX_NAMESPACE}/gpx.xsd"
_XSI_NAMESPACE = "http://www.w3.org/2001/XMLSchema-instance"

#: Decimal places of GPX and GeoJSON latitudes and longitudes: 1e-9 degree is about 0.1 mm on the ground.
LONLAT_DECIMALS = 9
#: Halvings of a segment that crosses the antimeridian, to find where: 2**-60 of it, far below rounding.
_BISECTION_STEPS = 60
#: Decimal places of GPX elevations in metres (a micrometre).
ELEVATION_DECIMALS = 6
#: The antimeridian's longitude, degrees: a jump of more than this between two points crosses it.
_HALF_TURN = 180.0
#: Widest latitude and longitude, degrees.
_MAX_LATITUDE, _MAX_LONGITUDE = 90.0, 180.0

_EPSG = re.compile(r"EPSG:(\d+)", re.IGNORECASE)
_WGS84 = "EPSG:4326"


def _frame_of(result):
    return getattr(result.surface, "frame", None) if result.surface is not None else None


def _path_points(result, n) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Plane x, y and heights z (m,) of the path: its vertices, or ``n`` points equally spaced in distance."""
    if n is not None:
        profile = elevation_profile(result, _as_points_count(n))
        return profile.x, profile.y, profile.z
    surface, _ = _path_of(result)  # the InvalidValueError without a surface
    x, y = result.vertices[:, 0], result.vertices[:, 1]
    return x, y, evaluate_height(surface, x, y)


def _converted(function, x, y, what: str) -> tuple[np.ndarray, np.ndarray]:
    """``function(x, y)`` as two finite float arrays of the shape of x; an InvalidValueError otherwise."""
    first, second = (np.asarray(v, dtype=float) for v in function(x, y))
    if first.shape != x.shape or second.shape != x.shape:
        raise InvalidValueError(
            f"the surface's frame.{what} returned arrays of shapes {first.shape} and "
            f"{second.shape} for {x.shape[0]} points"
        )
    if not (np.all(np.isfinite(first)) and np.all(np.isfinite(second))):
        raise InvalidValueError(
            f"the surface's frame.{what} returned coordinates that are not finite; "
            "the path is not inside the frame's area of use"
        )
    return first, second


def _crs_member(frame) -> dict[str, Any] | None:
    """GeoJSON's legacy named ``crs`` member for a frame's CRS; None for WGS84 longitude and latitude (GeoJSON's
    own, which needs no member) or no CRS. Another datum's longitude and latitude (NAD27) is named too."""
    name = getattr(frame, "crs_name", None)
    if frame is None or not name or (getattr(frame, "geographic", False) and str(name).upper() == _WGS84):
        return None
    code = _EPSG.fullmatch(str(name).strip())
    return {"type": "name", "properties": {"name": f"urn:ogc:def:crs:EPSG::{code.group(1)}" if code else str(name)}}


def _has_lonlat(frame) -> bool:
    """Whether a frame converts to longitude and latitude: a frame with a CRS (or a duck frame that can)."""
    if frame is None or not callable(getattr(frame, "to_lonlat", None)):
        return False
    return getattr(frame, "crs", True) is not None and getattr(frame, "crs_name", True) is not None


def _crossings(convert, x: np.ndarray, y: np.ndarray, lon: np.ndarray, jumps: np.ndarray):
    """Where each plane segment ``jumps[i] -> jumps[i] + 1`` meets the antimeridian: plane x, y (k,), latitude (k,)
    and the side (+180 or -180) of the segment's first point.

    Bisection along the plane segment (the path itself, not a straight line in degrees), all segments at once, on
    the longitude unwrapped from the first point's.
    """
    x0, y0, dx, dy = x[jumps], y[jumps], x[jumps + 1] - x[jumps], y[jumps + 1] - y[jumps]
    first = lon[jumps]
    side = np.where(first >= 0.0, _HALF_TURN, -_HALF_TURN)
    lo, hi = np.zeros(len(jumps)), np.ones(len(jumps))
    for _ in range(_BISECTION_STEPS):  # every crossing's halving at once
        t = 0.5 * (lo + hi)
        lon_t, _ = convert(x0 + t * dx, y0 + t * dy)
        unwrapped = first + wrap_longitude(lon_t - first)
        before = (unwrapped - side) * np.sign(side) < 0.0  # still on the first point's side
        lo, hi = np.where(before, t, lo), np.where(before, hi, t)
    t = 0.5 * (lo + hi)
    xc, yc = x0 + t * dx, y0 + t * dy
    _, lat = convert(xc, yc)
    return xc, yc, np.asarray(lat, dtype=float), side


def _lines(convert, what: str, surface, x, y, z, decimals: int | None) -> list[np.ndarray]:
    """The path's positions ``[lon, lat, z]`` (m, 3), cut where a segment crosses the antimeridian (a jump of
    more than 180 degrees): one array per part, each ending and the next starting on the meridian."""
    lon, lat = _converted(convert, x, y, what)
    lon = wrap_longitude(lon)
    positions = np.column_stack([lon, lat, z])
    jumps = np.flatnonzero(np.abs(np.diff(lon)) > _HALF_TURN)
    if len(jumps):
        xc, yc, lat_c, side = _crossings(convert, x, y, lon, jumps)
        z_c = evaluate_height(surface, xc, yc)
        # Two positions per crossing, at the meridian: the end of one part and the start of the next.
        ends = np.column_stack([side, lat_c, z_c])
        starts = np.column_stack([-side, lat_c, z_c])
        inserted = np.empty((2 * len(jumps), 3))
        inserted[0::2], inserted[1::2] = ends, starts
        positions = np.insert(positions, np.repeat(jumps + 1, 2), inserted, axis=0)
    if decimals is not None:
        positions[:, :2] = np.round(positions[:, :2], decimals)
    cuts = jumps + 2 + 2 * np.arange(len(jumps))  # after each inserted end
    return np.split(positions, cuts)


def to_geojson(
    result, path: str | PathLike | None = None, *, n: int | None = None, crs: str | None = None
) -> dict[str, Any]:
    """The path as a GeoJSON Feature: a 3-D LineString and the run's figures as properties.

    Parameters
    ----------
    result : PlanResult
        With its ``surface`` (not None).
    path : str or path-like, optional
        Where to write the JSON as well (whole or not at all: a failed write leaves an earlier file as it was).
    n : int, optional
        Points of the LineString, equally spaced in surface distance (>= 2); the result's
        ``vertices`` by default.
    crs : {"lonlat", "native"}, optional
        ``"lonlat"``: WGS84 longitude (-180..180) and latitude, as RFC 7946 requires, to
        ``LONLAT_DECIMALS`` (9) decimals (about 0.1 mm); needs a surface with a CRS. ``"native"``: the
        raster's own CRS (a projected one named in the legacy top-level ``"crs"`` member, which RFC 7946
        removed; tools that follow it misplace such a file). By default ``"lonlat"`` where the surface has a
        CRS, else the plane's own coordinates (an analytic surface, a raster without a CRS).

    Returns
    -------
    dict
        ``{"type": "Feature", "geometry": {"type": "LineString", "coordinates": [[x, y, z], ...]},
        "properties": {...}}``: JSON-serialisable with ``allow_nan=False``. A route across the antimeridian
        is a ``"MultiLineString"``, cut where it crosses (the crossing found on the path in the plane, each
        part ending and the next starting there, at longitude 180 and -180). z is the surface's height, in
        metres with ``"lonlat"``. ``properties`` holds ``coordinates`` (``"lonlat"``, ``"native"`` or
        ``"plane"``: the last is no longitude and latitude), ``crs`` (``"EPSG:4326"``, the raster's, or
        None), ``length_unit`` (``"m"``, ``"US ft"``, or None on a surface without units: the unit of
        ``length`` and ``statistics``), ``method``, ``length``, ``graph_cost``, ``error_estimate`` (null when
        unknown or infinite), ``converged`` (where the run reports it) and ``statistics``
        (:meth:`PathStatistics.to_dict <rmdijkstra.profile.PathStatistics.to_dict>`).

    Raises
    ------
    InvalidValueError
        If ``result.surface`` is None, ``n`` is not an integer >= 2, ``crs`` is not one of
        :data:`GEOJSON_CRS`, ``crs="lonlat"`` on a surface without a CRS, or the frame's coordinates are not
        finite.
    """
    if crs is not None:
        choice(crs, "crs", GEOJSON_CRS)
    x, y, z = _path_points(result, n)
    frame = _frame_of(result)
    mode = crs if crs is not None else ("lonlat" if _has_lonlat(frame) else "native")
    if mode == "lonlat":
        if not _has_lonlat(frame):
            raise InvalidValueError(
                "crs='lonlat' needs a surface with a CRS (a georeferenced raster); this one "
                "has none, so its coordinates are the plane's: give crs='native' or leave crs out"
            )
        coordinates, crs_name = "lonlat", _WGS84
        lines = _lines(frame.to_lonlat, "to_lonlat", result.surface, x, y, z, LONLAT_DECIMALS)
        lines = [np.column_stack([line[:, :2], _in_metres(frame, line[:, 2])]) for line in lines]
    elif frame is None or not callable(getattr(frame, "from_plane", None)):
        coordinates, crs_name = "plane", None
        lines = [np.column_stack([x, y, z])]
    elif getattr(frame, "geographic", False):  # the raster's own longitudes and latitudes, -180..180 too
        coordinates, crs_name = "native", getattr(frame, "crs_name", None)
        lines = _lines(frame.from_plane, "from_plane", result.surface, x, y, z, None)
    else:
        X, Y = _converted(frame.from_plane, x, y, "from_plane")
        crs_name = getattr(frame, "crs_name", None)
        coordinates = "native" if crs_name is not None else "plane"
        lines = [np.column_stack([X, Y, z])]
    properties: dict[str, Any] = {
        "coordinates": coordinates,
        "crs": crs_name,
        "length_unit": length_unit(result.surface),
        "method": result.method,
        "length": result.length,
        "graph_cost": result.graph_cost,
        "error_estimate": result.error_estimate,
    }
    if "converged" in result.diagnostics:
        properties["converged"] = bool(result.diagnostics["converged"])
    # A PlanResult's own statistics: what its to_dict (--json) reports, and computed once where it keeps them.
    planned = isinstance(result, PlanResultBase)
    statistics = result.statistics if planned else path_statistics(result)
    properties["statistics"] = statistics.to_dict()
    properties = json_ready(properties)
    if len(lines) == 1 and len(lines[0]) == 1:  # start equals goal: a LineString needs two positions, so twice
        lines = [np.vstack([lines[0], lines[0]])]
    geometry = (
        {"type": "LineString", "coordinates": lines[0].tolist()}
        if len(lines) == 1
        else {"type": "MultiLineString", "coordinates": [line.tolist() for line in lines]}
    )
    feature: dict[str, Any] = {"type": "Feature", "geometry": geometry, "properties": properties}
    member = _crs_member(frame) if coordinates == "native" else None
    if member is not None:
        feature["crs"] = member
    if path is not None:
        _write(path, json.dumps(feature, allow_nan=False) + "\n")
    return feature


def _lonlat(result, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """WGS84 longitudes and latitudes of plane points, from the surface's frame; InvalidValueError without one."""
    need = "GPX needs longitude and latitude, so a georeferenced raster surface (with a CRS)"
    frame = _frame_of(result)
    to_lonlat = getattr(frame, "to_lonlat", None)
    if frame is None or not callable(to_lonlat):
        raise InvalidValueError(
            f"{need}; this result's surface has no coordinate frame: use to_geojson or "
            "profile().to_csv for plane coordinates"
        )
    try:
        lon, lat = _converted(to_lonlat, x, y, "to_lonlat")
    except Exception as error:  # whatever the frame raises (no CRS, no pyproj): say what GPX needs, and why
        raise InvalidValueError(f"{need}; the surface's frame cannot give them: {error}") from error
    if np.any(np.abs(lat) > _MAX_LATITUDE) or np.any(np.abs(lon) > _MAX_LONGITUDE):
        raise InvalidValueError(
            f"{need}; the surface's frame.to_lonlat returned values outside longitude -180..180, latitude -90..90"
        )
    return lon, lat


def _in_metres(frame, z: np.ndarray) -> np.ndarray:
    """Heights in metres (GPX's unit, and WGS84's for GeoJSON), by ``frame.elevation_in_metres`` where it has it."""
    in_metres = getattr(frame, "elevation_in_metres", None)
    elevation = np.asarray(in_metres(z) if callable(in_metres) else z, dtype=float)
    if elevation.shape != z.shape or not np.all(np.isfinite(elevation)):
        raise InvalidValueError(
            f"the surface's frame.elevation_in_metres returned values that are not {z.shape[0]} finite numbers"
        )
    return elevation


def to_gpx(result, path: str | PathLike | None = None, *, n: int | None = None) -> str:
    """The path as a GPX 1.1 track: one ``<trk>``, one ``<trkseg>``, a ``<trkpt>`` per point with its ``<ele>``.

    Parameters
    ----------
    result : PlanResult
        Planned on a georeferenced surface: one whose ``frame`` converts to longitude and latitude.
    path : str or path-like, optional
        Where to write the XML as well.
    n : int, optional
        Track points, equally spaced in surface distance (>= 2); the result's ``vertices`` by default.

    Returns
    -------
    str
        The XML document (UTF-8 declared). Elevations in metres (``frame.elevation_in_metres`` where
        the frame has it).

    Raises
    ------
    InvalidValueError
        If the surface has no frame, or its frame cannot give longitude and latitude (no CRS); if
        ``result.surface`` is None, or ``n`` is not an integer >= 2.
    """
    x, y, z = _path_points(result, n)
    lon, lat = _lonlat(result, x, y)
    frame = _frame_of(result)
    elevation = _in_metres(frame, z)

    # The namespaces as plain attributes: ElementTree's default_namespace refuses GPX's unqualified attributes.
    gpx = ET.Element(
        "gpx",
        {
            "xmlns": GPX_NAMESPACE,
            "xmlns:xsi": _XSI_NAMESPACE,
            "xsi:schemaLocation": _GPX_SCHEMA,
            "version": "1.1",
            "creator": "rmdijkstra",
        },
    )
    track = ET.SubElement(gpx, "trk")
    ET.SubElement(track, "name").text = f"rmdijkstra {result.method} path"
    metres = getattr(frame, "metres_per_unit", None)
    length = (
        f"{float(result.length) * metres:.3f} m"
        if isinstance(metres, (int, float))
        else f"{float(result.length):.6f} (plane units)"
    )
    ET.SubElement(track, "desc").text = f"surface length {length}"
    segment = ET.SubElement(track, "trkseg")
    # GPX's coordinates are xsd:decimal: fixed point, never an exponent.
    lat_text = np.char.mod(f"%.{LONLAT_DECIMALS}f", lat)
    lon_text = np.char.mod(f"%.{LONLAT_DECIMALS}f", lon)
    ele_text = np.char.mod(f"%.{ELEVATION_DECIMALS}f", elevation)
    for la, lo, el in zip(lat_text, lon_text, ele_text):  # building the document's elements, one per point
        point = ET.SubElement(segment, "trkpt", {"lat": str(la), "lon": str(lo)})
        ET.SubElement(point, "ele").text = str(el)
    ET.indent(gpx)
    text = '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(gpx, encoding="unicode") + "\n"
    if path is not None:
        _write(path, text)
    return text
