"""The workspace: bounds, plane points and obstacles, checked. The one place end points are validated.

Every point a user gives (start, goal, sources, targets, a field's points)
is converted here to the planner's plane (a geographic raster's longitude
and latitude to its local projection's metres) and checked: finite, inside
the bounds, on passable terrain, outside every obstacle. The planner, plan()
and the command line call these functions; nothing else checks a point.
"""

from __future__ import annotations

import numpy as np

from ._validation import as_bounds, as_point, check_inside, point_text, shown
from .costs import ROUNDING_SLACK
from .errors import InvalidValueError
from .limits import as_obstacles
from .roadmap.samples import draw_samples
from .surfaces.function import FunctionSurface
from .surfaces.protocol import Surface, as_surface
from .surfaces.raster import RasterSurface, _extent_text

__all__ = [
    "plane_bounds",
    "plane_obstacles",
    "plane_point",
    "plane_points",
    "check_outside",
    "end_point",
    "check_end_points",
    "passable_samples",
    "check_passable",
    "free",
    "raster_grid",
]

# Samples on impassable terrain are drawn again, at most this many rounds (each sized by the passable share so far).
_SAMPLE_ROUNDS = 20
# Each round draws this many times what the passable share so far says is missing.
_SAMPLE_MARGIN = 1.25

# Longitudes taken (-180..180 and 0..360 both) and latitudes' bound, degrees: beyond them a value is no
# longitude, and the projection would silently wrap it.
_LONGITUDES = (-180.0, 360.0)
_RIGHT_ANGLE = 90.0
# A point converted from lon/lat within this fraction of the workspace outside its bounds is on them.
_PROJECTION_ROUNDING = 1e-9


def _scaled_to(surface: Surface, bounds, points: np.ndarray | None) -> Surface:
    """``surface``, or where it is a FunctionSurface without a scale, a new one scaled to the workspace.

    The workspace's extent is the larger side of ``bounds`` (else of the
    points' bounding box). The user's object is never changed.
    """
    if not isinstance(surface, FunctionSurface) or surface.scale is not None:
        return surface
    if bounds is not None:
        xmin, xmax, ymin, ymax = bounds
        extent = max(xmax - xmin, ymax - ymin)
    elif points is not None and len(points):
        extent = float(np.max(np.ptp(points, axis=0)))
    else:
        return surface
    return surface.scaled(extent) if extent > 0 else surface


def plane_bounds(surface: Surface, bounds) -> tuple[float, float, float, float] | None:
    """The planner's bounds in the plane: ``surface.bounds`` by default; on a geographic raster, where
    ``bounds`` are given in longitude and latitude, the plane rectangle inside them."""
    if bounds is None:
        bounds = getattr(surface, "bounds", None)
        return None if bounds is None else as_bounds(bounds)
    frame = getattr(surface, "frame", None)
    given = as_bounds(bounds)
    if frame is not None and frame.geographic:
        bounds = frame.inner_rectangle(given)
        _check_meets_raster(surface, given, bounds)
        if not (bounds[0] < bounds[1] and bounds[2] < bounds[3]):
            raise InvalidValueError(f"{shown('bounds')} hold no plane rectangle of the raster's projection")
    _check_meets_raster(surface, given, bounds)
    return as_bounds(bounds)


def _check_meets_raster(surface: Surface, given, plane) -> None:
    """An error naming the bounds and the raster's extent where the bounds (``plane``, given as ``given``) miss
    a raster's cell centres altogether: every point in them would be off the raster."""
    if not isinstance(surface, RasterSurface):
        return
    xmin, xmax, ymin, ymax = surface.bounds
    bxmin, bxmax, bymin, bymax = (float(v) for v in plane)
    if not (np.isfinite([bxmin, bxmax, bymin, bymax]).all()):
        return  # a projection's failure is reported by the caller
    if bxmax >= xmin and bxmin <= xmax and bymax >= ymin and bymin <= ymax:
        return
    if surface.frame.geographic:
        extent = _extent_text(surface.footprint)
    else:
        crs = "" if surface.crs is None else f" ({surface.frame.crs_name})"
        extent = f"x {xmin:.12g} to {xmax:.12g}, y {ymin:.12g} to {ymax:.12g}{crs}"
    shown_bounds = ", ".join(f"{float(v):.12g}" for v in given)
    raise InvalidValueError(
        f"{shown('bounds')} ({shown_bounds}) miss the raster, which covers {extent}; "
        f"give {shown('bounds')} that overlap it, or leave them out to plan on the whole raster"
    )


def plane_obstacles(surface: Surface, bounds, value):
    """``obstacles=`` as the planner's :class:`~rmdijkstra.limits.Obstacles` in the plane (given in a geographic
    raster's lon/lat), or None."""
    frame = getattr(surface, "frame", None)
    return as_obstacles(value, bounds, frame if frame is not None and frame.geographic else None, surface)


# How far in from the outline, as a share of the raster's extent, the suggested bounds start (and grow by).
_INNER_MARGIN = 0.05


def _inner_bounds_text(surface) -> str:
    """Bounds in the raster's longitudes and latitudes whose plane rectangle holds no blocked cell, as typed."""
    lon0, lon1, lat0, lat1 = surface.footprint
    for step in range(1, int(0.5 / _INNER_MARGIN)):
        margin = step * _INNER_MARGIN
        dlon, dlat = margin * (lon1 - lon0), margin * (lat1 - lat0)
        inner = (lon0 + dlon, lon1 - dlon, lat0 + dlat, lat1 - dlat)
        if not _blocked_within(surface, plane_bounds(surface, inner)):
            break
    text = ",".join(f"{v:.4f}".rstrip("0").rstrip(".") for v in inner)
    return text if shown("bounds").startswith("--") else f"({text.replace(',', ', ')})"


def _blocked_within(surface, bounds) -> bool:
    """Whether any of a raster's blocked interpolation cells meets the plane rectangle ``bounds``."""
    blocked = getattr(surface, "blocked_cells", None)
    if blocked is None or not blocked.any():
        return False
    if bounds is None:
        return True
    x, y = surface.x, surface.y
    columns = (x[1:] > bounds[0]) & (x[:-1] < bounds[1])
    rows = (y[1:] > bounds[2]) & (y[:-1] < bounds[3])
    return bool(blocked[np.ix_(rows, columns)].any())


def _clear_of_no_data(surface, bounds):
    """The raster itself with every cell passable where its no-data lies wholly outside ``bounds`` (no path
    leaves the bounds, so it cannot matter, and no method need go round it); else ``surface`` unchanged."""
    twin = getattr(surface, "without_no_data", None)
    if twin is None or bounds is None or _blocked_within(surface, bounds):
        return surface
    return twin


def check_outside(obstacles, point: np.ndarray, given, name: str) -> np.ndarray:
    """``point`` (2,), the plane point of the ``given`` query point ``name``, unless it is inside an obstacle."""
    if obstacles is not None and obstacles.contains(point[:1], point[1:])[0]:
        raise InvalidValueError(f"{shown(name)} {tuple(float(v) for v in np.ravel(given))} is inside an obstacle")
    return point


def plane_point(surface: Surface, bounds, value, name: str) -> np.ndarray:
    """A query point as the planner's (2,) plane point, checked: finite, inside ``bounds``, on passable terrain.

    On a geographic raster the point is given in its longitude and latitude
    and converted to the local projection's metres; messages show it as given.
    """
    given = as_point(value, name)
    point = plane_points(surface, bounds, given[None], name, single=True)[0]
    if _first_impassable(surface, point[None]) is not None:
        raise InvalidValueError(f"{shown(name)} {point_text(given)} {_ON_NO_DATA}")
    return point


def plane_points(surface: Surface, bounds, points: np.ndarray, name: str, *, single: bool = False) -> np.ndarray:
    """(m, 2) points in the surface's own coordinates as the planner's plane points, checked: inside ``bounds``.

    The one conversion of every point a user gives (start, goal, sources, targets, a field's points): on
    a geographic raster they are longitudes and latitudes, converted to the local projection's metres and
    checked against the raster's own cells; elsewhere they are plane points already. Messages show a
    point as given (with its row where ``single`` is false).
    """
    frame = getattr(surface, "frame", None)
    if frame is None or not frame.geographic:
        if bounds is not None:
            check_inside(points[0] if single else points, bounds, name)
        return points

    def beyond(row: int, why: str) -> InvalidValueError:
        where = "" if single else f" (row {row})"
        return InvalidValueError(f"{shown(name)} {point_text(points[row])}{where} {why}")

    bad = ~(
        (_LONGITUDES[0] <= points[:, 0]) & (points[:, 0] <= _LONGITUDES[1]) & (np.abs(points[:, 1]) <= _RIGHT_ANGLE)
    )
    if bad.any():
        raise beyond(
            int(np.flatnonzero(bad)[0]),
            f"is not a longitude and latitude (longitude {_LONGITUDES[0]:g} to {_LONGITUDES[1]:g}, latitude -90 to 90)",
        )
    plane = np.column_stack(frame.to_plane(points[:, 0], points[:, 1])).reshape(-1, 2)
    outside = "(longitude, latitude) is outside the raster's extent"
    if bounds is not None:
        # A round trip through the projection is off by rounding: the edge is on the raster.
        low, high = np.array([bounds[0], bounds[2]]), np.array([bounds[1], bounds[3]])
        slack = _PROJECTION_ROUNDING * float(np.max(high - low))
        near = np.all((plane >= low - slack) & (plane <= high + slack), axis=1)
        plane = np.where(near[:, None], np.clip(plane, low, high), plane)
        if not near.all():
            row = int(np.flatnonzero(~near)[0])
            footprint = getattr(surface, "footprint", None)
            lon0, lon1, lat0, lat1 = footprint if footprint is not None else (np.nan,) * 4
            lon, lat = points[row]
            if lon0 <= lon <= lon1 and lat0 <= lat <= lat1:  # on the raster: the bounds the user gave leave it out
                raise beyond(row, f"(longitude, latitude) is on the raster but outside {shown('bounds')}")
            raise beyond(row, outside)
    footprint = getattr(surface, "footprint", None)
    if footprint is not None:
        # The plane rectangle holds the raster's outline and more (its sides are curves in the plane).
        lon, lat = frame.from_plane(plane[:, 0], plane[:, 1])
        lon0, lon1, lat0, lat1 = footprint
        slack = _PROJECTION_ROUNDING * max(lon1 - lon0, lat1 - lat0)
        off = ~((lon0 - slack <= lon) & (lon <= lon1 + slack) & (lat0 - slack <= lat) & (lat <= lat1 + slack))
        if off.any():
            raise beyond(int(np.flatnonzero(off)[0]), outside)
    return plane


def _no_data_apart(surface, start: np.ndarray, goal: np.ndarray) -> str:
    """Where a raster's no-data walls the plane points ``start`` and ``goal`` (2,) apart, that; else "".

    The passable interpolation cells are joined across sides and corners alike (8-connected): if even
    then no chain of them joins the start's cell to the goal's, no path does, at any resolution.
    """
    blocked = getattr(surface, "blocked_cells", None)
    if blocked is None or not blocked.any():
        return ""
    from scipy import ndimage  # only a raster with no-data needs scipy.ndimage (a tenth of a second to import)

    regions, _ = ndimage.label(~blocked, structure=np.ones((3, 3), bool))
    x, y = surface.x, surface.y

    def region(point):
        column = int(np.clip(np.searchsorted(x, point[0]) - 1, 0, len(x) - 2))
        row = int(np.clip(np.searchsorted(y, point[1]) - 1, 0, len(y) - 2))
        return regions[row, column]

    ends = region(start), region(goal)
    if 0 in ends or ends[0] != ends[1]:
        fill = shown("fill_nodata") if shown("fill_nodata").startswith("--") else "fill_nodata=True"
        return (
            "the raster's no-data (NaN, infinite heights, its nodata value or the mask) walls the goal off "
            "from the start: no path joins them, at any resolution or sample count; move the start or the goal "
            f"to the same side of it, or, if it is a hole in the data, fill it ({fill})"
        )
    return ""


# What a point on impassable terrain is said to be on.
_ON_NO_DATA = "is on impassable terrain (the raster's no-data, or next to it)"


def _first_impassable(surface: Surface, points: np.ndarray) -> int | None:
    """The index of the first of the (m, 2) plane points on terrain the surface marks impassable, or None."""
    passable = getattr(surface, "passable", None)
    if passable is None or not len(points):
        return None
    blocked = ~np.asarray(passable(points[:, 0], points[:, 1]), dtype=bool)
    return int(np.flatnonzero(blocked)[0]) if blocked.any() else None


def _bounding_box(points: np.ndarray):
    """The points' bounding box as bounds, or None where it spans no area."""
    if len(points) == 0:
        return None
    (xmin, ymin), (xmax, ymax) = points.min(axis=0), points.max(axis=0)
    return (xmin, xmax, ymin, ymax) if xmin < xmax and ymin < ymax else None


def end_point(surface: Surface, bounds, obstacles, value, name: str) -> np.ndarray:
    """A query's end point ``name`` as the (2,) plane point, checked: finite, inside ``bounds`` (in the plane), on
    passable terrain and outside ``obstacles`` (an :class:`~rmdijkstra.limits.Obstacles` in the plane, or None)."""
    return check_outside(obstacles, plane_point(surface, bounds, value, name), value, name)


def check_end_points(surface, bounds, obstacles, points) -> tuple[tuple[float, float, float, float] | None, object]:
    """Check the ``points`` (pairs of a value and its name) against the workspace the user gave, before anything
    is built: the plane bounds and obstacles (given in the surface's own coordinates) are returned for the
    planner, which so projects them once.

    Parameters
    ----------
    surface : Surface, str or callable
    bounds : (4,) float or None
        As given (a geographic raster's lon/lat).
    obstacles : anything :func:`~rmdijkstra.limits.as_obstacles` takes, or None
    points : sequence of (value, str)

    Returns
    -------
    bounds : (xmin, xmax, ymin, ymax) or None
        In the plane.
    obstacles : Obstacles or None
        In the plane.
    """
    surface = as_surface(surface)
    values = [(as_point(value, name), name) for value, name in points]  # every shape first, then the workspace
    plane = plane_bounds(surface, bounds)  # lon/lat on a geographic raster, checked in the plane, off no-data too
    projected = plane_obstacles(surface, plane, obstacles)
    for value, name in values:
        end_point(surface, plane, projected, value, name)
    return plane, projected


# -- where nodes may lie ----------------------------------------------------------------------------------


def passable_samples(
    surface, obstacles, bounds, count: int, generator: np.random.Generator, sampler: str
) -> np.ndarray:
    """``count`` samples in the bounds, all on passable terrain (drawn again where a raster has no data)."""
    points = draw_samples(bounds, count, generator, sampler) if count else np.empty((0, 2))
    passable = (
        (lambda x, y: free(surface, obstacles, x, y))
        if (getattr(surface, "passable", None) or obstacles) is not None
        else None
    )
    if passable is None or not count:
        return points
    kept, drawn = [points[passable(points[:, 0], points[:, 1])]], count
    for _ in range(_SAMPLE_ROUNDS):
        found = sum(len(k) for k in kept)
        if found >= count:
            return np.vstack(kept)[:count]
        share = max(found / drawn, 1.0 / drawn)
        more = draw_samples(bounds, int(np.ceil(_SAMPLE_MARGIN * (count - found) / share)), generator, sampler)
        kept.append(more[passable(more[:, 0], more[:, 1])])
        drawn += len(more)
    raise InvalidValueError(
        f"only {sum(len(k) for k in kept):,} of {drawn:,} samples drawn in {shown('bounds')} "
        f"{bounds} fell on passable terrain: the bounds are mostly no-data; narrow them"
    )


def check_passable(surface, obstacles, points: np.ndarray, name: str) -> None:
    """An InvalidValueError naming ``name`` and the point where one of (m, 2) ``points`` is on impassable terrain."""
    bad = _first_impassable(surface, points)
    if bad is not None:
        x, y = points[bad]
        raise InvalidValueError(f"{shown(name)} point {bad} {point_text((x, y))} {_ON_NO_DATA}")
    if obstacles is not None and len(points):
        inside = np.flatnonzero(obstacles.contains(points[:, 0], points[:, 1]))
        if len(inside):
            x, y = points[inside[0]]
            raise InvalidValueError(f"{shown(name)} point {int(inside[0])} {point_text((x, y))} is inside an obstacle")


def free(surface, obstacles, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(same shape) bool: on passable terrain and outside every obstacle."""
    passable = getattr(surface, "passable", None)
    free = np.ones(np.shape(x), bool) if passable is None else passable(x, y)
    if obstacles is not None:
        free &= ~obstacles.contains(x, y)
    return free


def raster_grid(
    surface, bounds, step: int | None, max_nodes: int
) -> tuple[tuple[np.ndarray, np.ndarray] | None, int | None]:
    """The lattice on the raster's cell centres inside the bounds, every ``step``-th on each axis, and the step.

    By default the step is the smallest that keeps the lattice within ``max_nodes`` nodes
    (:data:`~rmdijkstra.planner.max_nodes`) (every cell, on rasters up to 257 x 257 inside the bounds);
    where the bounds hold fewer than two centres on an axis, the default is the square lattice
    (None, None). A ``step`` given that leaves fewer than two is an error.
    """
    if not isinstance(surface, RasterSurface):
        raise InvalidValueError(
            f"{shown('cell_step')} lays the lattice on a raster's cells, and this surface "
            f"({type(surface).__name__}) has none: give {shown('resolution')} instead"
        )
    xmin, xmax, ymin, ymax = bounds
    slack = ROUNDING_SLACK * max(xmax - xmin, ymax - ymin)
    x, y = surface.x, surface.y
    x = x[(x >= xmin - slack) & (x <= xmax + slack)]
    y = y[(y >= ymin - slack) & (y <= ymax + slack)]
    if step is None:  # not given: the smallest that fits
        if len(x) < 2 or len(y) < 2:  # bounds within a cell: the square lattice over them instead
            return None, None
        step = max(1, int(np.ceil(np.sqrt(len(x) * len(y) / max_nodes))))
        while -(-len(x) // step) * -(-len(y) // step) > max_nodes:
            step += 1  # the estimate rounds the nodes per axis down; this many fit
    x, y = x[::step], y[::step]
    if len(x) < 2 or len(y) < 2:
        what = "lower it, widen the bounds" if step > 1 else "widen the bounds"
        raise InvalidValueError(
            f"{shown('cell_step')} {step} leaves a lattice of {len(x)} x {len(y)} cell centres inside "
            f"{shown('bounds')}: it needs at least 2 on each axis; {what}, or give {shown('resolution')} "
            "for a square lattice over the bounds"
        )
    return (x, y), step
