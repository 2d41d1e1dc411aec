"""Reading a DEM from a file into a :class:`~rmdijkstra.surfaces.raster.RasterSurface`.

GeoTIFF, and anything else GDAL opens, is read through rasterio (the ``geo``
extra). Without GDAL, plain numpy files work too: a ``.npy`` array with its
transform given as keywords or in a JSON file beside it (``dem.npy`` and
``dem.json``), or a ``.npz`` archive holding the elevation and its
coordinates (``x``/``y``, or ``longitude``/``latitude`` as matplotlib's
``topobathy.npz`` does; those two mean WGS84 unless ``crs`` says otherwise).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import shown
from ..errors import InvalidTypeError, InvalidValueError, MissingExtraError, RasterError
from .frame import VERTICAL_UNITS
from .raster import RasterSurface

__all__ = ["read_dem"]

_NUMPY_SUFFIXES = (".npy", ".npz")
# Names of the elevation and of its coordinates in a .npz archive, tried in order.
_ELEVATION_KEYS = ("elevation", "z", "dem", "height", "topo")
_AXIS_KEYS = (("x", "y"), ("longitude", "latitude"), ("lon", "lat"))
_GEOGRAPHIC_KEYS = (("longitude", "latitude"), ("lon", "lat"))
_DEFAULT_GEOGRAPHIC_CRS = "EPSG:4326"
# RasterSurface's keywords, which read_dem passes on.
_RASTER_OPTIONS = ("transform", "x", "y", "crs", "nodata", "mask", "fill_nodata", "interpolation", "vertical_unit")
# What a JSON side file may hold, and RasterSurface's keywords it maps to.
_SIDE_KEYS = ("transform", "x", "y", "crs", "nodata", "vertical_unit")


def read_dem(path: str | os.PathLike, *, band: int | None = None, **options) -> RasterSurface:
    """A RasterSurface from an elevation file.

    Parameters
    ----------
    path : str or path-like
        A GeoTIFF (or any raster rasterio reads), a ``.npy`` or a ``.npz`` file.
    band : int, optional
        Which band (from 1); needed when the raster has more than one.
    **options
        Passed to :class:`RasterSurface` (``interpolation``, ``mask``,
        ``fill_nodata``, ``vertical_unit``, and for numpy files ``transform``
        or ``x``/``y``, ``crs``, ``nodata``); they override what the file says.

    Returns
    -------
    RasterSurface

    Raises
    ------
    RasterError
        Naming the file: missing, unreadable, not a raster, several bands
        without ``band``, a ``.npz`` without an elevation array.
    MissingExtraError
        For a GeoTIFF without rasterio: the message says ``pip install "rmdijkstra[geo]"``.
    """
    unknown = sorted(set(options) - set(_RASTER_OPTIONS))
    if unknown:
        raise InvalidTypeError(
            f"read_dem got an unknown option {unknown[0]!r}; it takes band and {', '.join(_RASTER_OPTIONS)}"
        )
    try:
        path = Path(os.fspath(path))
    except TypeError:
        raise RasterError(
            f"path must be a file name (str or path-like), got {type(path).__name__} {path!r:.60}"
        ) from None
    if not path.exists():
        raise RasterError(f"DEM file {str(path)!r} does not exist")
    if path.is_dir():
        raise RasterError(f"DEM file {str(path)!r} is a directory, not a raster")
    if path.suffix.lower() == ".npy":
        return _from_npy(path, band, options)
    if path.suffix.lower() == ".npz":
        return _from_npz(path, band, options)
    return _from_rasterio(path, band, options)


def _band_of(array: np.ndarray, band: int | None, path: Path) -> np.ndarray:
    """A 2-D array, or the chosen band of a 3-D (bands, rows, columns) one."""
    if array.ndim == 2:
        if band not in (None, 1):
            raise RasterError(f"DEM file {str(path)!r} has one band, got {_band_flag()}{band!r}")
        return array
    if array.ndim == 3:
        bands = array.shape[0]
        if band is None:
            if bands == 1:
                return array[0]
            raise RasterError(f"DEM file {str(path)!r} has {bands} bands; choose one with {_band_flag()}1..{bands}")
        return array[_band_index(band, bands, path)]
    raise RasterError(f"DEM file {str(path)!r} holds an array of shape {array.shape}, not a 2-D raster")


def _band_flag() -> str:
    """How to give a band, as the user would type it: ``--band `` on the command line, ``band=`` in Python."""
    name = shown("band")
    return f"{name} " if name.startswith("--") else f"{name}="


def _band_index(band, bands: int, path: Path) -> int:
    if isinstance(band, bool) or not isinstance(band, (int, np.integer)) or not 1 <= band <= bands:
        raise RasterError(
            f"{shown('band')} must be an integer from 1 to {bands} for DEM file {str(path)!r}, got {band!r}"
        )
    return int(band) - 1


def _side_file(path: Path) -> dict:
    """The georeferencing a JSON file beside a .npy holds (``dem.json`` for ``dem.npy``), or {}."""
    side = path.with_suffix(".json")
    if not side.exists():
        return {}
    try:
        data = json.loads(side.read_text())
    except (OSError, ValueError) as error:
        raise RasterError(f"the georeferencing file {str(side)!r} is not valid JSON: {error}") from None
    if not isinstance(data, dict):
        raise RasterError(f"the georeferencing file {str(side)!r} must hold a JSON object, got {type(data).__name__}")
    unknown = sorted(set(data) - set(_SIDE_KEYS))
    if unknown:
        raise RasterError(
            f"the georeferencing file {str(side)!r} has unknown keys {unknown}; known: {list(_SIDE_KEYS)}"
        )
    return data


def _load(path: Path, **kwargs):
    try:
        return np.load(path, allow_pickle=False, **kwargs)
    except (OSError, ValueError, EOFError) as error:
        raise RasterError(f"DEM file {str(path)!r} is not a numpy array file numpy can read: {error}") from None


def _from_npy(path: Path, band, options) -> RasterSurface:
    array = _band_of(np.asarray(_load(path)), band, path)
    side = _side_file(path)
    found = {**side, **options}
    if "transform" not in found and ("x" not in found or "y" not in found):
        raise InvalidValueError(_no_georeferencing(path, side))  # as RasterSurface's own "needs its coordinates"
    return RasterSurface(array, **found)


def _no_georeferencing(path: Path, side: dict) -> str:
    """Why a .npy cannot be placed, and what to give: the side file on the command line, keywords in Python."""
    json_file = str(path.with_suffix(".json"))
    if side:
        what = f'its georeferencing file {json_file!r} has neither "transform" nor "x" and "y"'
    else:
        what = f"it has no georeferencing file beside it ({json_file!r} is missing)"
    example = '{"transform": [a, b, c, d, e, f], "crs": "EPSG:32610"}'
    remedy = f"write {json_file!r} holding {example} (the affine transform as rasterio gives it; crs optional)"
    if not shown("path").startswith("--"):  # in Python the keywords work as well
        remedy += ", or give read_dem(..., transform=(a, b, c, d, e, f)) or x= and y= (the cell centres)"
    return f"DEM file {str(path)!r} holds a bare array, which needs its coordinates: {what}; {remedy}"


def _from_npz(path: Path, band, options) -> RasterSurface:
    with _load(path) as archive:
        names = list(archive.files)
        key = next((k for k in _ELEVATION_KEYS if k in names), None)
        if key is None:
            two_d = [k for k in names if archive[k].ndim in (2, 3)]
            if len(two_d) != 1:
                raise RasterError(
                    f"DEM file {str(path)!r} holds {names}; name the elevation array one of {list(_ELEVATION_KEYS)}"
                )
            key = two_d[0]
        found: dict[str, Any] = {"elevation": _band_of(archive[key], band, path)}
        axes = next(((kx, ky) for kx, ky in _AXIS_KEYS if kx in names and ky in names), None)
        if axes is not None:
            found["x"], found["y"] = archive[axes[0]], archive[axes[1]]
            if axes in _GEOGRAPHIC_KEYS:
                found["crs"] = _DEFAULT_GEOGRAPHIC_CRS
        if "transform" in names:
            found["transform"] = tuple(archive["transform"].tolist())
        for name in ("crs", "nodata"):
            if name in names:
                found[name] = archive[name].item()
    if "transform" in options:  # the caller's georeferencing replaces the file's
        found.pop("x", None), found.pop("y", None)
    return RasterSurface(**{**found, **options})


def _from_rasterio(path: Path, band, options) -> RasterSurface:
    try:
        import rasterio
        from rasterio.errors import RasterioIOError
    except ImportError:
        raise MissingExtraError(
            f"reading {path.suffix or 'this'} file {str(path)!r} needs rasterio, part of the geo "
            'extra: pip install "rmdijkstra[geo]" (or save the array as .npy or .npz)'
        ) from None
    try:
        with rasterio.open(path) as dataset:
            index = (_band_index(band, dataset.count, path) + 1) if band is not None else None
            if index is None:
                if dataset.count != 1:
                    raise RasterError(
                        f"DEM file {str(path)!r} has {dataset.count} bands; choose one with "
                        f"{_band_flag()}1..{dataset.count}"
                    )
                index = 1
            elevation = dataset.read(index, masked=True)
            # Packed heights (int16 with a scale and an offset): the values are raw * scale + offset.
            scale = dataset.scales[index - 1] if dataset.scales else 1.0
            offset = dataset.offsets[index - 1] if dataset.offsets else 0.0
            if scale != 1.0 or offset != 0.0:
                elevation = elevation.astype(float) * scale + offset
            found = {"transform": dataset.transform, "crs": dataset.crs}
            units = dataset.units[index - 1] if dataset.units else None
            if units and "vertical_unit" not in options:
                if units.strip().lower() not in VERTICAL_UNITS:
                    raise RasterError(
                        f"DEM file {str(path)!r}: its band's unit {units!r} is not one of "
                        f"{sorted(set(VERTICAL_UNITS))}; give vertical_unit (the heights' unit)"
                    )
                found["vertical_unit"] = units
    except RasterioIOError as error:
        raise RasterError(f"DEM file {str(path)!r} is not a raster rasterio can read: {error}") from None
    if found["crs"] is not None and not found["crs"].to_wkt():
        found["crs"] = None
    try:
        return RasterSurface(elevation, **{**found, **options})
    except InvalidValueError as error:
        raise type(error)(f"DEM file {str(path)!r}: {error}") from None
