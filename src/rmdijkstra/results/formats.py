"""The conventions every file and record the results write keep: JSON-ready values, -180..180 longitudes,
the unit lengths are in, and GeoJSON's two coordinate systems.

Below :mod:`~rmdijkstra.results.profile`, :mod:`~rmdijkstra.results.export` and
:mod:`~rmdijkstra.results.result`, which all write: so that none of them imports another for these. It
imports numpy and nothing that plans, so the command line's parser may name these without importing the
library's algorithms.
"""

from __future__ import annotations

import math
from os import PathLike

import numpy as np

from .._files import write_atomically

__all__ = ["json_ready", "wrap_longitude", "write_whole", "length_unit", "GEOJSON_CRS"]

# Longitudes normalised to -180..180 in every file.
_HALF_TURN, _FULL_TURN = 180.0, 360.0
#: GeoJSON's coordinates: WGS84 longitude and latitude (RFC 7946), or the raster's own CRS.
GEOJSON_CRS = ("lonlat", "native")
#: Short names of the CRS axis units lengths are reported in.
_UNIT_NAMES = {"metre": "m", "meter": "m", "foot": "ft", "us survey foot": "US ft", "kilometre": "km"}


def json_ready(value):
    """``value`` (nested dicts, lists and numbers) with numpy scalars as Python numbers and every non-finite
    float as None.

    JSON has no inf or NaN (``json.dump`` would write ``Infinity``, which JSON readers refuse).

    Examples
    --------
    >>> json_ready({"length": np.float64(2.5), "error_estimate": float("inf"), "seeds": (1, 2)})
    {'length': 2.5, 'error_estimate': None, 'seeds': [1, 2]}
    """
    if isinstance(value, dict):
        return {key: json_ready(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(item) for item in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def wrap_longitude(lon) -> np.ndarray:
    """Longitudes in degrees, any convention (0..360), as -180..180 (180 itself as -180).

    Examples
    --------
    >>> wrap_longitude([179.5, 180.0, 180.5, -190.0]).tolist()
    [179.5, -180.0, -179.5, 170.0]
    """
    return (np.asarray(lon, dtype=float) + _HALF_TURN) % _FULL_TURN - _HALF_TURN


def write_whole(path: str | PathLike, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all; an InvalidValueError naming the path where it cannot be."""
    write_atomically(path, text, name="path")


def length_unit(surface) -> str | None:
    """The unit of a surface's lengths and plane coordinates: its frame's plane CRS's axis unit ("m", "ft",
    "US ft"), "m" for a raster without a CRS (planned in metres), None where there is no frame (unitless)."""
    frame = getattr(surface, "frame", None)
    if frame is None or not hasattr(frame, "plane_crs"):
        return None
    if frame.plane_crs is None:
        return "m"
    unit = str(frame.plane_crs.axis_info[0].unit_name)
    return _UNIT_NAMES.get(unit.lower(), unit)
