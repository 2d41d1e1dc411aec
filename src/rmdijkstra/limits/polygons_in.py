"""Polygon obstacles as a user gives them, read into one shapely union in the raster's CRS.

Shapely geometries, anything with ``__geo_interface__``, GeoJSON mappings
(geometries, Features, FeatureCollections) or sequences of them are read
here, and checked: every coordinate finite, some area, GeoJSON's optional
third coordinate (an altitude) dropped, since an obstacle is a footprint in
the plane. A GeoJSON ``crs`` member (the 2008 GeoJSON's, which RFC 7946
removed but many files still carry) is honoured: the coordinates are
transformed with pyproj into the raster's CRS; on a surface without a CRS
there is nothing to transform them into, and it is refused. Without one,
coordinates are taken as the raster's, as they always were.
"""

from __future__ import annotations

import numpy as np

from .._held_warnings import warn as held_warn
from .._validation import _short, shown
from ..errors import InvalidTypeError, InvalidValueError
from ..surfaces.frame import RIGHT_ANGLE, require_pyproj, shared_transformer

__all__ = ["read_polygons", "LONLAT_CRS_MEMBER", "from_lonlat"]

# Up to this many polygons, their union is shapely's union_all of them all (fast enough, and the union every
# result so far was computed with); above it, only the polygons that meet another are unioned.
_DIRECT_UNION = 256
#: The GeoJSON ``crs`` member that marks coordinates as WGS 84 longitude and latitude (what to type).
LONLAT_CRS_MEMBER = '"crs": {"type": "name", "properties": {"name": "OGC:CRS84"}}'
# shapely's type ids of the polygonal geometries.
_POLYGONAL = (3, 6)  # Polygon, MultiPolygon


def read_polygons(value, crs=None, *, marked: bool = False):
    """The union of the polygonal parts of ``value``, checked, in the raster's ``crs``.

    Parameters
    ----------
    value : shapely geometry, ``__geo_interface__``, GeoJSON mapping, or a sequence (or object array) of them
    crs : pyproj.CRS or None
        The raster's CRS (a geographic raster's is its longitude and latitude): where a GeoJSON mapping
        carries a ``crs`` member, its coordinates are transformed into this one.

    Returns
    -------
    geometry : shapely Polygon or MultiPolygon
    sources : tuple of (P,) object arrays
        The polygons given (after any repair) and what the user calls each (``"feature 3"``, ``"item 1"``,
        ``"the geometry"``): messages name an obstacle by them.
    given_crs : bool
        Only with ``marked=True``: whether any of them said its CRS (a GeoJSON ``crs`` member, a GeoDataFrame's
        ``.crs``), so that messages need not ask which CRS they are in.
    """
    try:
        import shapely
        from shapely.geometry import shape
    except ImportError:  # pragma: no cover - shapely is a dependency
        raise InvalidTypeError(f"{shown('obstacles')} given as polygons need shapely: pip install shapely") from None
    if isinstance(value, np.ndarray):  # (an object array of geometries, as shapely's vectorised functions give)
        value = list(value.ravel())
    if isinstance(value, (list, tuple)) and not value:
        raise InvalidValueError(f"{shown('obstacles')} must not be an empty sequence; give None for no obstacles")
    items = list(value) if isinstance(value, (list, tuple)) else [value]
    geometries, names = [], []
    said: list[object] = []  # the crs members met, filled in by _from_geojson
    for index, item in enumerate(items):
        name = f"item {index}" if len(items) > 1 else ""
        if isinstance(item, shapely.Geometry):
            geometries.append(item)
            names.append(name or "the geometry")
            continue
        interface = getattr(item, "__geo_interface__", item if isinstance(item, dict) else None)
        if interface is None:
            raise InvalidTypeError(
                f"{shown('obstacles')} must be shapely polygons, GeoJSON-like objects "
                f"(__geo_interface__) or a callable inside(x, y) -> bool array, got {_short(item)}"
            )
        # A GeoDataFrame's __geo_interface__ leaves its CRS out (RFC 7946): its .crs says it.
        owned = None if isinstance(item, dict) else getattr(item, "crs", None)
        read = _from_geojson(interface, shape, crs, name, owned, said)
        if not read and _is_collection(interface):
            none = "leave out --obstacles" if shown("obstacles").startswith("--") else "obstacles=None"
            raise InvalidValueError(
                f"{shown('obstacles')}{' ' + name if name else ''}: the FeatureCollection has no "
                f"features with a geometry; add polygons to it, or give no obstacles ({none})"
            )
        for geometry, label in read:
            geometries.append(geometry)
            names.append(label)
    geometries = shapely.force_2d(np.array(geometries, dtype=object))  # a GeoJSON altitude: a footprint has none
    _check_finite(geometries, names)
    polygons, owner = _polygonal(geometries, names)
    sources = (polygons, np.array(names, dtype=object)[owner])
    return (_union(polygons), sources, bool(said)) if marked else (_union(polygons), sources)


def _is_collection(interface) -> bool:
    return isinstance(interface, dict) and interface.get("type") in ("FeatureCollection", "Feature")


def _check_finite(geometries: np.ndarray, names: list) -> None:
    """Refuse a geometry with a coordinate that is NaN or infinite (GEOS would fail on it, or worse, not)."""
    import shapely

    coordinates, owner = shapely.get_coordinates(geometries, return_index=True)
    bad = np.flatnonzero(~np.isfinite(coordinates).all(axis=1))
    if len(bad):
        first = owner[bad[0]]
        x, y = (float(v) for v in coordinates[bad[0]])  # plain floats: 'nan', not 'np.float64(nan)'
        raise InvalidValueError(
            f"{shown('obstacles')}: {names[first]} ({geometries[first].geom_type}) has a coordinate "
            f"that is not a finite number, ({x!r}, {y!r}); every vertex needs two finite numbers"
        )


def _polygonal(geometries: np.ndarray, names: list) -> tuple[np.ndarray, np.ndarray]:
    """The polygons with area of every geometry (invalid ones repaired, with a warning), and the index of the
    geometry each came from; each geometry must have some."""
    import shapely

    invalid = np.flatnonzero(~shapely.is_valid(geometries))
    for index in invalid:  # (a loop over the invalid ones only: each gets its own warning)
        geometry = geometries[index]
        held_warn(
            f"{shown('obstacles')}: {geometry.geom_type} is not valid ({shapely.is_valid_reason(geometry)}): "
            "repaired with shapely.make_valid"
        )
        geometries[index] = shapely.make_valid(geometry)
    parts, owner = shapely.get_parts(geometries, return_index=True)
    # make_valid may give a collection holding a MultiPolygon: one more level of parts.
    parts, inner = shapely.get_parts(parts, return_index=True)
    owner = owner[inner]
    keep = np.isin(shapely.get_type_id(parts), _POLYGONAL) & (shapely.area(parts) > 0)
    empty = np.setdiff1d(np.arange(len(geometries)), owner[keep])
    if len(empty):
        geometry = geometries[empty[0]]
        label = "" if names[empty[0]] in ("", "the geometry") else f"{names[empty[0]]} "
        raise InvalidValueError(
            f"{shown('obstacles')}: {label}{geometry.geom_type} has no area: buffer a point or "
            "line to the robot's clearance first (for example Point(x, y).buffer(r))"
        )
    return parts[keep], owner[keep]


def _union(parts: np.ndarray):
    """The union of polygons: of many, only those that meet another go through union_all (the costly part, which
    100,000 disjoint boxes took 22 s in); the rest are parts of the union as they are."""
    import shapely

    if len(parts) <= _DIRECT_UNION:
        return shapely.union_all(parts)
    first, _ = shapely.STRtree(parts).query(parts, predicate="intersects")
    alone = np.bincount(first, minlength=len(parts)) == 1  # it meets itself only
    merged = shapely.get_parts(shapely.union_all(parts[~alone])) if not alone.all() else parts[:0]
    return shapely.multipolygons(np.concatenate([parts[alone], merged]))


def _from_geojson(interface, shape, crs, name: str, member=None, said=None) -> list:
    """The (geometry, label) pairs of a GeoJSON geometry, Feature or FeatureCollection mapping, in ``crs``
    where it (or a mapping above it, ``member``) carries a ``crs`` member (then appended to ``said``)."""
    said = [] if said is None else said
    if not isinstance(interface, dict) or "type" not in interface:
        raise InvalidTypeError(
            f"{shown('obstacles')}: __geo_interface__ must be a GeoJSON mapping, got {_short(interface)}"
        )
    member = interface.get("crs", member)
    kind = interface["type"]
    prefix = f"{name} " if name else ""
    if kind == "FeatureCollection":
        features = interface.get("features", [])
        if not isinstance(features, list):
            raise InvalidValueError(f"{shown('obstacles')}: {prefix}'features' must be a list, got {_short(features)}")
        return [
            pair
            for index, feature in enumerate(features)
            for pair in _from_geojson(feature, shape, crs, f"{prefix}feature {index}", member, said)
        ]
    if kind == "Feature":
        if interface.get("geometry") is None:
            return []
        return _from_geojson(interface["geometry"], shape, crs, name, member, said)
    try:
        with np.errstate(invalid="ignore"):  # (a NaN vertex: refused by name once read, without numpy's warning)
            geometry = shape(interface)
    except Exception as error:  # noqa: BLE001 - shapely's many parse errors, said as one
        raise InvalidValueError(
            f"{shown('obstacles')}: {prefix}not a GeoJSON geometry ({type(error).__name__}: {error})"
        ) from None
    if member is not None:
        geometry = _in_raster_crs(geometry, member, crs)
        said.append(member)
    return [(geometry, name or "the geometry")]


def _in_raster_crs(geometry, member, crs):
    """``geometry``, given in the CRS a GeoJSON ``crs`` member names (or a CRS object), in the raster's ``crs``."""
    source = _member_crs(member)
    if crs is None:
        what = f"a GeoJSON crs member ({_short(member)})" if isinstance(member, dict) else f"a CRS ({source.name!r})"
        raise InvalidValueError(
            f"{shown('obstacles')} carry {what} but the surface has no CRS to transform them into: "
            f"remove it if the coordinates are the planner's x and y, or plan on a raster with a "
            f"CRS ({_raster_with_crs()})"
        )
    if source == crs:
        return geometry
    return _transformed(geometry, source, crs, f"from {source.name!r} into the raster's {crs.name!r}")


def _raster_with_crs() -> str:
    """How this user gives a raster with a CRS: the command line's flag for a DEM, or the API's reader."""
    return f"{shown('path')} instead of {shown('surface')}" if shown("path").startswith("--") else "read_dem(path)"


def _member_crs(member):
    """The pyproj CRS a GeoJSON ``crs`` member names ({"type": "name", "properties": {"name": ...}})."""
    pyproj = require_pyproj("obstacles with a crs member")
    if not isinstance(member, dict) and hasattr(member, "to_wkt"):  # a pyproj or rasterio CRS (a GeoDataFrame's .crs)
        return pyproj.CRS.from_user_input(member if isinstance(member, pyproj.CRS) else member.to_wkt())
    name = member.get("properties", {}).get("name") if isinstance(member, dict) else None
    if not (isinstance(member, dict) and member.get("type") == "name" and isinstance(name, str)):
        named = '{"type": "name", "properties": {"name": "EPSG:..."}}'
        raise InvalidValueError(
            f"{shown('obstacles')}: the GeoJSON crs member must be named, {named}, got {_short(member)}"
        )
    try:
        return pyproj.CRS.from_user_input(name)
    except pyproj.exceptions.CRSError as error:
        raise InvalidValueError(
            f"{shown('obstacles')}: the GeoJSON crs member names {name!r}, which pyproj does not know ({error})"
        ) from None


def _transformed(geometry, source, target, what: str):
    """``geometry``'s vertices transformed from CRS ``source`` to ``target``; refused where one falls off the map."""
    import pyproj
    import shapely

    transformer = shared_transformer(source, target)
    with np.errstate(invalid="ignore", over="ignore"):
        moved = shapely.transform(geometry, lambda xy: np.column_stack(transformer.transform(xy[:, 0], xy[:, 1])))
    if not np.isfinite(shapely.get_coordinates(moved)).all():
        given = shapely.get_coordinates(geometry)
        order = (
            "; GeoJSON positions are [longitude, latitude], even for EPSG:4326: are these [latitude, longitude]?"
            if pyproj.CRS.from_user_input(source).is_geographic and (np.abs(given[:, 1]) > RIGHT_ANGLE).any()
            else ""
        )
        raise InvalidValueError(
            f"{shown('obstacles')}: some vertices cannot be transformed {what} (outside the area "
            f"where the projection is defined){order}"
        )
    return moved


def from_lonlat(geometry, crs):
    """``geometry`` read as WGS 84 longitude and latitude, in ``crs`` (None where it cannot be)."""
    import shapely

    xmin, ymin, xmax, ymax = shapely.bounds(geometry)
    if crs is None or crs.is_geographic or not (xmin >= -180 and xmax <= 180 and ymin >= -90 and ymax <= 90):
        return None
    try:
        return _transformed(geometry, "OGC:CRS84", crs, "")
    except InvalidValueError:
        return None
