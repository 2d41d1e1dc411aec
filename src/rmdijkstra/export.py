"""Writers for GIS tools: a result's path as GeoJSON and GPX, and an elevation profile as CSV.

Coordinates come from the result's surface: if it has a ``frame`` (a
georeferenced raster's coordinate frame), the planner's plane coordinates are
converted with ``frame.from_plane(x, y)`` for GeoJSON and
``frame.to_lonlat(x, y)`` for GPX. The frame is used through that interface
alone (duck typing):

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

JSON has no infinity or NaN: a value that is not finite is written as null
(the error estimate of a failed refinement), and coordinates that are not
finite are an error rather than invalid JSON.
"""

from __future__ import annotations

import io
import json
import re
import xml.etree.ElementTree as ET
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InvalidValueError
from .profile import _as_points_count, _path_of, elevation_profile, path_statistics
from .results import json_ready
from .surfaces.protocol import evaluate_height

__all__ = ["to_geojson", "to_gpx", "profile_csv", "GPX_NAMESPACE", "CSV_COLUMNS"]

#: The GPX 1.1 namespace (https://www.topografix.com/GPX/1/1/).
GPX_NAMESPACE = "http://www.topografix.com/GPX/1/1"
_GPX_SCHEMA = f"{GPX_NAMESPACE} {GPX_NAMESPACE}/gpx.xsd"
_XSI_NAMESPACE = "http://www.w3.org/2001/XMLSchema-instance"

#: Decimal places of GPX latitudes and longitudes: 1e-9 degree is about 0.1 mm on the ground.
LONLAT_DECIMALS = 9
#: Decimal places of GPX elevations in metres (a micrometre).
ELEVATION_DECIMALS = 6
#: Widest latitude and longitude, degrees.
_MAX_LATITUDE, _MAX_LONGITUDE = 90.0, 180.0

#: The profile's CSV columns, in order.
# Longitudes normalised to -180..180 for GeoJSON.
_HALF_TURN, _FULL_TURN = 180.0, 360.0
CSV_COLUMNS = ("distance", "x", "y", "z", "slope")
#: Every float written with round-trip precision.
_CSV_FORMAT = "%.17g"

_EPSG = re.compile(r"EPSG:(\d+)", re.IGNORECASE)


def _write(path, text: str) -> None:
    """Write ``text`` to ``path``; an InvalidValueError naming the path where it is not a file name or cannot be written."""
    try:
        target = Path(path)
    except TypeError:
        raise InvalidValueError(f"path must be a file name (str or path-like), got {type(path).__name__} {path!r:.60}") \
            from None
    try:
        target.write_text(text, encoding="utf-8")
    except OSError as error:
        raise InvalidValueError(f"path {str(target)!r}: cannot write it ({error.strerror or error})") from None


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
        raise InvalidValueError(f"the surface's frame.{what} returned arrays of shapes {first.shape} and "
                                f"{second.shape} for {x.shape[0]} points")
    if not (np.all(np.isfinite(first)) and np.all(np.isfinite(second))):
        raise InvalidValueError(f"the surface's frame.{what} returned coordinates that are not finite; "
                                "the path is not inside the frame's area of use")
    return first, second


def _crs_member(frame) -> dict[str, Any] | None:
    """GeoJSON's legacy named ``crs`` member for a projected frame; None for a geographic one or none."""
    name = getattr(frame, "crs_name", None)
    if frame is None or not name or getattr(frame, "geographic", False):
        return None
    code = _EPSG.fullmatch(str(name).strip())
    return {"type": "name", "properties": {"name": f"urn:ogc:def:crs:EPSG::{code.group(1)}" if code else str(name)}}


def to_geojson(result, path: str | PathLike | None = None, *, n: int | None = None) -> dict[str, Any]:
    """The path as a GeoJSON Feature: a 3-D LineString and the run's figures as properties.

    Parameters
    ----------
    result : PlanResult
        With its ``surface`` (not None).
    path : str or path-like, optional
        Where to write the JSON as well.
    n : int, optional
        Points of the LineString, equally spaced in surface distance (>= 2); the result's
        ``vertices`` by default.

    Returns
    -------
    dict
        ``{"type": "Feature", "geometry": {"type": "LineString", "coordinates": [[x, y, z], ...]},
        "properties": {...}}``: JSON-serialisable with ``allow_nan=False``. Coordinates are in the
        frame's CRS where the surface has a ``frame`` (then a projected CRS is named in a top-level
        ``"crs"`` member), else the plane's; z is the surface's height. ``properties`` holds
        ``method``, ``length``, ``graph_cost``, ``error_estimate`` (null when unknown or infinite),
        ``converged`` (where the run reports it) and ``statistics``
        (:meth:`PathStatistics.to_dict <rmdijkstra.profile.PathStatistics.to_dict>`).

    Raises
    ------
    InvalidValueError
        If ``result.surface`` is None, ``n`` is not an integer >= 2, or the frame's coordinates are not finite.
    """
    x, y, z = _path_points(result, n)
    frame = _frame_of(result)
    if frame is not None:
        x, y = _converted(frame.from_plane, x, y, "from_plane")
        if getattr(frame, "geographic", False):  # RFC 7946: longitudes in -180..180, whatever the raster's
            x = (x + _HALF_TURN) % _FULL_TURN - _HALF_TURN
    properties: dict[str, Any] = {
        "method": result.method,
        "length": result.length,
        "graph_cost": result.graph_cost,
        "error_estimate": result.error_estimate,
    }
    if "converged" in result.diagnostics:
        properties["converged"] = bool(result.diagnostics["converged"])
    properties["statistics"] = path_statistics(result).to_dict()
    properties = json_ready(properties)
    coordinates = np.column_stack([x, y, z])
    if len(coordinates) == 1:  # start equals goal: a LineString needs two positions, so the point twice
        coordinates = np.vstack([coordinates, coordinates])
    feature: dict[str, Any] = {
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": coordinates.tolist()},
        "properties": properties,
    }
    crs = _crs_member(frame)
    if crs is not None:
        feature["crs"] = crs
    if path is not None:
        _write(path, json.dumps(feature, allow_nan=False) + "\n")
    return feature


def _lonlat(result, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """WGS84 longitudes and latitudes of plane points, from the surface's frame; InvalidValueError without one."""
    need = "GPX needs longitude and latitude, so a georeferenced raster surface (with a CRS)"
    frame = _frame_of(result)
    to_lonlat = getattr(frame, "to_lonlat", None)
    if frame is None or not callable(to_lonlat):
        raise InvalidValueError(f"{need}; this result's surface has no coordinate frame: use to_geojson or "
                                "profile().to_csv for plane coordinates")
    try:
        lon, lat = _converted(to_lonlat, x, y, "to_lonlat")
    except Exception as error:  # noqa: BLE001 - whatever the frame raises (no CRS, no pyproj), say what GPX needs
        raise InvalidValueError(f"{need}; the surface's frame cannot give them: {error}") from error
    if np.any(np.abs(lat) > _MAX_LATITUDE) or np.any(np.abs(lon) > _MAX_LONGITUDE):
        raise InvalidValueError(f"{need}; the surface's frame.to_lonlat returned values outside "
                                "longitude -180..180, latitude -90..90")
    return lon, lat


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
    in_metres = getattr(frame, "elevation_in_metres", None)
    elevation = np.asarray(in_metres(z) if callable(in_metres) else z, dtype=float)
    if elevation.shape != z.shape or not np.all(np.isfinite(elevation)):
        raise InvalidValueError("the surface's frame.elevation_in_metres returned values that are not "
                                f"{z.shape[0]} finite numbers")

    # The namespaces as plain attributes: ElementTree's default_namespace refuses GPX's unqualified attributes.
    gpx = ET.Element("gpx", {"xmlns": GPX_NAMESPACE, "xmlns:xsi": _XSI_NAMESPACE, "xsi:schemaLocation": _GPX_SCHEMA,
                             "version": "1.1", "creator": "rmdijkstra"})
    track = ET.SubElement(gpx, "trk")
    ET.SubElement(track, "name").text = f"rmdijkstra {result.method} path"
    metres = getattr(frame, "metres_per_unit", None)
    length = (f"{float(result.length) * metres:.3f} m" if isinstance(metres, (int, float)) else
              f"{float(result.length):.6f} (plane units)")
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
    text = ('<?xml version="1.0" encoding="UTF-8"?>\n'
            + ET.tostring(gpx, encoding="unicode") + "\n")
    if path is not None:
        _write(path, text)
    return text


def profile_csv(profile, path: str | PathLike | None = None) -> str:
    """A :class:`~rmdijkstra.profile.Profile` as CSV: header ``distance,x,y,z,slope``, one row per point.

    Parameters
    ----------
    profile : Profile
    path : str or path-like, optional
        Where to write the text as well.

    Returns
    -------
    str
        Floats in round-trip precision (``%.17g``).
    """
    columns = CSV_COLUMNS if profile.longitude is None else CSV_COLUMNS[:3] + ("longitude", "latitude") + CSV_COLUMNS[3:]
    table = np.column_stack([getattr(profile, column) for column in columns])
    buffer = io.StringIO()
    np.savetxt(buffer, table, fmt=_CSV_FORMAT, delimiter=",", header=",".join(columns), comments="")
    text = buffer.getvalue()
    if path is not None:
        _write(path, text)
    return text
