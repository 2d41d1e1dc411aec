"""The planner: build what does not depend on start and goal once, then answer queries.

``Planner(surface, ...)`` validates its options, draws the samples (or lays
the lattice), builds the roadmap and weighs its edges. ``query(start, goal)``
connects the two points to the roadmap by its own rule and searches;
``distances(source)`` searches one-to-all. ``plan()`` is one query of a new
planner.

surface -> cost -> roadmap -> search -> refine -> result
"""

from __future__ import annotations

import contextlib
import math
import numbers
import threading
import time
from collections.abc import Mapping
from dataclasses import replace
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike

from ._held_warnings import held, say
from ._threads import HoldsLock
from ._validation import (_short, as_bounds, as_count, as_flag, as_point, as_points, check_inside, choice, count_word,
                          point_text, shown, typed_setting)
from .budget import (
    BYTES_PER_CACHED_EDGE,
    BYTES_PER_EDGE,
    QUERY_BYTES_PER_EDGE,
    check_memory,
    explicit_edges,
    roadmap_bytes,
)
from .costs import ROUNDING_SLACK, ChordCost, SurfaceLengthCost
from ._progress import StageBars
from .batch import Refused, name_index, run_batch
from .errors import InvalidTypeError, InvalidValueError, NoPathError
from .geodesic.boundary import has_pinches, passage_resolution, resolving_lattice
from .geodesic.corridors import GLOBAL_QUADRATURE, MAX_RESOLUTION, find_geodesic, warn_unconverged
from .geodesic.curves import PolylineCurve
from .geodesic.scale import terrain_resolution
from .geodesic.switchbacks import POLISH_LEVELS, find_switchback_path
from .limits import as_obstacles, as_slope_limit
from .limits.slope import SLOPE_TOLERANCE, steepest_degrees
from .methods import DEFAULT_GEODESIC_RESOLUTION, DEFAULT_SAMPLES, PlannerOptions, check_sampler, validate_options
from .metric import lift, polyline_length, quadrature_points
from .results import DistanceField, PlanResult, _picklable
from .roadmap.graphs import grid_points, knn_pairs, lattice_points, prm_k, prm_radius
from .roadmap.roadmap import Connections, Roadmap, build_roadmap
from .roadmap.samples import as_rng, draw_samples
from .search.astar import astar
from .search.complete import CompleteWeigher, EdgeCache, shortest_on_complete
from .search.dijkstra import dijkstra, dijkstra_all, path_from_predecessors
from .surfaces.check import check_gradient
from .surfaces.function import FunctionSurface
from .surfaces.protocol import Surface, as_surface, evaluate_gradient, evaluate_height
from .surfaces.raster import RasterSurface, _extent_text

__all__ = ["Planner", "plan", "plan_many"]

# Smallest area used for the radius default when the points span no area (all on a line).
_TINY_AREA = 1e-300

# The search's stage name in progress bars (the roadmap's stages are named where they run).
_SEARCH_STAGE = "search"

# Fraction of the memory budget the complete graph's pruned search may fill with weighed edges kept for reuse.
_CACHE_SHARE = 0.5

# A geodesic result's vertices: this many per curve_points of the smooth curve; its lift is this much denser.
_GEODESIC_VERTICES = 4
_LIFT_DENSITY = 2

# A field point that no node and no source reaches.
_UNREACHED = np.iinfo(np.intp).min

# Longitudes taken (-180..180 and 0..360 both) and latitudes' bound, degrees: beyond them a value is no
# longitude, and the projection would silently wrap it.
_LONGITUDES = (-180.0, 360.0)
_RIGHT_ANGLE = 90.0
# A point converted from lon/lat within this fraction of the workspace outside its bounds is on them.
_PROJECTION_ROUNDING = 1e-9

#: A lattice on a raster's cells has at most this many nodes by default (every cell_step-th cell on each
#: axis, the smallest step that keeps within it): the geodesic's finest lattice, 257 x 257.
DEFAULT_RASTER_LATTICE_NODES = MAX_RESOLUTION**2

# What csgraph returns for "no predecessor".
_NO_PREDECESSOR = -9999

# Samples on impassable terrain are drawn again, at most this many rounds (each sized by the passable share so far).
_SAMPLE_ROUNDS = 20
# Each round draws this many times what the passable share so far says is missing.
_SAMPLE_MARGIN = 1.25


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
    raise InvalidValueError(f"{shown('bounds')} ({shown_bounds}) miss the raster, which covers {extent}; "
                            f"give {shown('bounds')} that overlap it, or leave them out to plan on the whole raster")


def plane_obstacles(surface: Surface, bounds, value):
    """``obstacles=`` as the planner's :class:`~rmdijkstra.limits.Obstacles` in the plane (given in a geographic
    raster's lon/lat), or None."""
    frame = getattr(surface, "frame", None)
    return as_obstacles(value, bounds, frame if frame is not None and frame.geographic else None, surface)


def _check_geodesic_obstacles(obstacles, surface) -> None:
    """Refuse the obstacles the geodesic cannot go round exactly: a rule (it has no boundary to follow),
    and polygons on a raster with no-data or a mask (one kind of boundary at a time)."""
    if obstacles is None or obstacles.kind == "mask":
        return
    if obstacles.kind == "rule":
        raise InvalidValueError(f"{shown('obstacles')} given as a rule inside(x, y) have no boundary that "
                                "method='geodesic' can go round; give them as polygons (shapely or GeoJSON) or "
                                "as a raster mask, or plan with a graph method")
    if getattr(surface, "without_no_data", None) is None:
        return
    geodesic, lattice = typed_setting("method", "geodesic"), typed_setting("graph", "lattice")
    frame = getattr(surface, "frame", None)
    if frame is not None and frame.geographic and not surface.no_data_in_source:
        # No cell of the raster is no-data: only its plane rectangle's corners, beyond its curved outline, are.
        raise InvalidValueError(
            f"{shown('obstacles')} as polygons with {geodesic} need bounds inside this geographic raster's outline: "
            "the plane rectangle it is planned in reaches past its curved sides, which are impassable, and the "
            f"geodesic goes round one kind of boundary at a time; give {shown('bounds')} inside the raster (for "
            f"example {_inner_bounds_text(surface)}), or plan with {lattice}")
    mask = "a mask of the raster's cells (RasterSurface.with_obstacle_cells)" if not shown("obstacles").startswith(
        "--") else "no-data cells of the raster"
    raise InvalidValueError(f"{shown('obstacles')} as polygons on a raster with no-data (or a mask) inside the bounds "
                            f"cannot be gone round by {geodesic} (it goes round one kind of boundary at a time); "
                            f"give them as {mask}, give {shown('bounds')} that keep clear of the no-data, or plan "
                            f"with {lattice}")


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

    bad = ~((_LONGITUDES[0] <= points[:, 0]) & (points[:, 0] <= _LONGITUDES[1]) & (np.abs(points[:, 1]) <= _RIGHT_ANGLE))
    if bad.any():
        raise beyond(int(np.flatnonzero(bad)[0]), f"is not a longitude and latitude (longitude {_LONGITUDES[0]:g} "
                     f"to {_LONGITUDES[1]:g}, latitude -90 to 90)")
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
    from scipy import ndimage

    regions, _ = ndimage.label(~blocked, structure=np.ones((3, 3), bool))
    x, y = surface.x, surface.y

    def region(point):
        column = int(np.clip(np.searchsorted(x, point[0]) - 1, 0, len(x) - 2))
        row = int(np.clip(np.searchsorted(y, point[1]) - 1, 0, len(y) - 2))
        return regions[row, column]

    ends = region(start), region(goal)
    if 0 in ends or ends[0] != ends[1]:
        fill = shown("fill_nodata") if shown("fill_nodata").startswith("--") else "fill_nodata=True"
        return ("the raster's no-data (NaN, infinite heights, its nodata value or the mask) walls the goal off "
                "from the start: no path joins them, at any resolution or sample count; move the start or the goal "
                f"to the same side of it, or, if it is a hole in the data, fill it ({fill})")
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


class Planner(HoldsLock):
    """Shortest paths on one surface: the roadmap built once, then many queries.

    Parameters
    ----------
    surface : Surface, str or callable
        Anything with vectorised ``height(x, y)`` and ``gradient(x, y)``; or an
        expression string, or a callable ``z(x, y)`` (see :func:`as_surface`).
        A callable, or a :class:`FunctionSurface` without a ``scale``, is
        differenced with a step scaled to the workspace: the planner's
        ``surface`` is then a new FunctionSurface whose ``scale`` is the larger
        side of ``bounds`` (:meth:`FunctionSurface.scaled`); yours is not changed.
    bounds : (xmin, xmax, ymin, ymax), optional
        The workspace; needed to draw samples and for lattices. Defaults to
        ``surface.bounds`` when the surface has one.
    method : {"rm-dijkstra", "rm-astar", "dijkstra", "astar", "geodesic"}
        How edges are weighed and searched (see :data:`rmdijkstra.methods.METHOD_REGISTRY`).
        ``"rm-dijkstra"``: the paper's Algorithm 3, Riemannian (surface
        length) weights searched by Dijkstra. ``"rm-astar"``: the same weights
        searched by A* with the 3-D chord to the goal as heuristic (the plane
        distance where a quadrature weight would make the chord
        inconsistent). ``"dijkstra"`` and ``"astar"``: the paper's baselines,
        whose edge weight is the 3-D Euclidean distance between the lifted
        nodes. ``"geodesic"``: the truly shortest path, the smooth surface
        geodesic to about 1e-10 relative: a lattice graph finds the
        corridor(s), then each near-best corridor is refined.
    graph : {"complete", "knn", "radius", "lattice"}, optional
        Which pairs are joined. ``"complete"`` (rm-dijkstra's default): every
        pair, as in the paper. ``"knn"`` (the others' default): each node to
        its ``k`` nearest neighbours (PRM style). ``"radius"``: all pairs
        within ``radius`` (PRM*). ``"lattice"``: a ``resolution`` x
        ``resolution`` grid over ``bounds`` joined by a ``stencil`` of 8, 16 or
        32 directions; on a :class:`~rmdijkstra.RasterSurface`, by default,
        the raster's own grid instead (see ``cell_step``). A query's start and
        goal are joined to the roadmap by the same rule.
    samples : int, optional
        Number of random samples (default 500). 0 leaves only start and goal:
        the straight segment. Not for lattices.
    rng : numpy.random.Generator, int or None
        Source of the samples (an int is a seed).
    sampler : {"uniform", "halton", "sobol"}, optional
        How samples are drawn: independent uniform (the paper's, the default)
        or scrambled low-discrepancy sequences (``scipy.stats.qmc``).
    points : (n, 2) float, optional
        Your own roadmap nodes instead of random samples.
    quadrature : int or "adaptive", optional
        Gauss-Legendre order of the surface-length weights, 1 to 256 (default
        16, the paper's fixed-order rule), or ``"adaptive"``: each edge weighed
        to a relative tolerance of 1e-8 by Gauss-Legendre panels bisected where
        a panel and its halves disagree (4 to 16 times the fixed order's time on
        the paper's scenarios; an edge can no longer step over a thin wall
        between two nodes). A method with surface-length weights warns when a
        path's graph cost and its measured length differ by more than 1e-6
        relative, and names this remedy.
    prune : bool, optional
        ``rm-dijkstra`` on the complete graph only (default True): A* on the
        implicit complete graph weighs only the edges that can lie on a
        shortest path; the graph cost is that of the full complete graph, in
        O(N) memory. Weighed edges are kept for later queries.
    k : int, optional
        Neighbours per node for ``graph="knn"`` (default PRM*'s
        ``ceil(1.5 e ln N)`` for N = samples + 2 nodes, 26 for the paper's 502).
    radius : float, optional
        Connection radius for ``graph="radius"`` (default PRM*'s ``1.1 gamma* sqrt(ln N / N)``).
    stencil : {8, 16, 32}, optional
        Lattice neighbourhood (default 16).
    resolution : int, optional
        Lattice grid points per side (default 33; on a raster the lattice
        follows its cells instead unless this is given, see ``cell_step``). For ``geodesic``, the
        first global stage's: by default set by the terrain's own scale of
        variation (about six points per wavelength, 25 at least; see
        :mod:`rmdijkstra.geodesic.scale`), and refined where needed. A finer
        one given here searches more finely, but corridors still count as
        distinct only a few spacings of the terrain's own lattice apart.
    rtol : float, optional
        ``geodesic`` only: the relative error of the length to aim for (default 1e-10).
    memory_budget : float, optional
        Bytes the planner may take (default 2 GiB), estimated before any
        sample is drawn. Over it a :class:`~rmdijkstra.errors.GraphTooLargeError` says what to do.
    curve_points : int
        Samples per segment of a result's lifted curve (default 64).
    cell_step : int, optional
        ``graph="lattice"`` on a raster: the lattice's nodes are the cell
        centres inside ``bounds``, every ``cell_step``-th on each axis, at the
        raster's own spacing (dx and dy may differ; on a geographic raster,
        the centres of the plane grid it is planned on). This is the
        default on a raster unless ``resolution`` is given, with the smallest
        step that keeps the lattice within :data:`DEFAULT_RASTER_LATTICE_NODES`
        nodes (every cell up to 257 x 257 of them); bounds that hold fewer than
        two centres on an axis get the square lattice.
    obstacles : shapely geometry, GeoJSON-like, sequence of them, or callable, optional
        Where the path may not go (:func:`~rmdijkstra.limits.as_obstacles`), in
        the surface's coordinates (a geographic raster's lon/lat): no sample
        or lattice node inside one is used, and no edge that enters one (a
        polygon's interior, tested exactly; a rule ``inside(x, y) -> bool``,
        at points :data:`~rmdijkstra.limits.RULE_STEP` of the workspace
        apart); boundaries and corners are free. ``method="geodesic"`` goes round
        polygons and a raster mask exactly (:mod:`rmdijkstra.geodesic.polygons`), and refuses a rule (it
        has no boundary to follow) and polygons on a raster with no-data.
    max_slope : float, optional
        The steepest slope the robot may drive, in degrees (0 < limit < 90),
        up or down: the slope along the path in its own direction, never its
        terrain's steepest. Graph methods keep only the edges within it
        everywhere (each checked at points :data:`~rmdijkstra.limits.SLOPE_STEP`
        of the workspace apart, half a cell on a raster, and between them,
        :mod:`rmdijkstra.limits.slope`). ``method="geodesic"`` returns the
        unconstrained geodesic where it is within the limit, and otherwise
        zig-zags at the limit where the climb is too steep
        (:mod:`rmdijkstra.geodesic.switchbacks`, first-order, with an estimate
        that bounds its error); with polygon obstacles too, its polish touches
        them where it meets them (:mod:`rmdijkstra.geodesic.keep_out`), and
        then claims no estimate.
    max_uphill, max_downhill : float, optional
        The steepest climb and descent, in degrees, each on its own (over
        ``max_slope`` for its way); the graph is then directed.
    progress : bool
        Bars on stderr, stage by stage (the k-NN query, the weighing of the edges, a query's search), for a
        stage that runs longer than a second, when stderr is a terminal. Never inside a batch
        (:meth:`query_many`, :func:`plan_many`), which has its own bar.

    Attributes
    ----------
    points : (n, 2) float
        The roadmap's nodes (samples or lattice points).
    options : PlannerOptions
        The validated options, defaults filled in.
    roadmap : Roadmap
    timings : dict
        Seconds spent building: ``"samples"``, ``"graph"``, ``"total"``.

    Examples
    --------
    >>> import rmdijkstra
    >>> s = rmdijkstra.scenario("one-peak")
    >>> planner = rmdijkstra.Planner(s.surface, bounds=s.bounds, graph="knn", samples=2000, rng=0)
    >>> route = planner.query((0, 0), (10, 10))
    >>> 15.14 < route.length < 15.4
    True
    >>> field = planner.distances((0, 0))
    >>> bool(field((10, 10)) == route.graph_cost)
    True
    """

    def __init__(
        self,
        surface: Surface | str | Callable,
        *,
        bounds: ArrayLike | None = None,
        method: str = "rm-dijkstra",
        graph: str | None = None,
        samples: int | None = None,
        rng: np.random.Generator | int | None = None,
        sampler: str | None = None,
        points: ArrayLike | None = None,
        quadrature: int | str | None = None,
        prune: bool | None = None,
        k: int | None = None,
        radius: float | None = None,
        stencil: int | None = None,
        resolution: int | None = None,
        rtol: float | None = None,
        memory_budget: float | None = None,
        curve_points: int | None = None,
        cell_step: int | None = None,
        obstacles=None,
        max_slope: float | None = None,
        max_uphill: float | None = None,
        max_downhill: float | None = None,
        progress: bool = True,
    ) -> None:
        began = time.perf_counter()
        self.progress = as_flag(progress, "progress")
        options = validate_options(method, graph=graph, quadrature=quadrature, prune=prune, k=k, radius=radius,
                                   stencil=stencil, resolution=resolution, rtol=rtol, memory_budget=memory_budget,
                                   cell_step=cell_step,
                                   **({} if curve_points is None else {"curve_points": curve_points}))
        sampler = check_sampler(sampler)
        self.surface = as_surface(surface)
        frame = getattr(self.surface, "frame", None)
        self.bounds = plane_bounds(self.surface, bounds)
        self.surface = _scaled_to(self.surface, self.bounds, None)  # before anything differences it
        # In the surface's own coordinates (a geographic raster's lon/lat), like start, goal and bounds.
        self.obstacles = plane_obstacles(self.surface, self.bounds, obstacles)
        self.slope_limit = as_slope_limit(max_slope, max_uphill, max_downhill)
        if self.obstacles is not None and self.obstacles.kind == "mask":
            # The mask's cells are impassable terrain, as no-data is: every method keeps out of them exactly.
            self.surface = self.obstacles.masked
        self.surface = _clear_of_no_data(self.surface, self.bounds)
        if options.info.search == "geodesic":
            _check_geodesic_obstacles(self.obstacles, self.surface)
        # The lattice that resolves the terrain's own scale of variation: the geodesic's first lattice (unless
        # the user chose one), and what sets how far apart two corridors must lie to be distinct.
        self._feature_resolution = None
        round_no_data = getattr(self.surface, "without_no_data", None) is not None  # a raster with blocked cells
        if options.info.search == "geodesic" and self.bounds is not None:
            self._feature_resolution = terrain_resolution(self.surface, self.bounds, DEFAULT_GEODESIC_RESOLUTION,
                                                          MAX_RESOLUTION)
            if round_no_data:  # and the passages between no-data
                self._feature_resolution = max(self._feature_resolution,
                                               passage_resolution(self.surface, self.bounds, MAX_RESOLUTION))
            if self.obstacles is not None and self.obstacles.kind == "polygons":  # ... or between obstacles
                self._feature_resolution = max(self._feature_resolution,
                                               resolving_lattice(self.bounds, self.obstacles.narrowest_gap(self.bounds),
                                                                 MAX_RESOLUTION))
            if resolution is None:
                options = options.resolved(resolution=max(options.resolution, self._feature_resolution))
        self.seed = None
        self._grid, step = None, None  # a lattice's own coordinates on each axis, where it follows a raster's cells
        # Where passable terrain narrows to a point (a pinch of no-data), the geodesic's global stage is the
        # lattice on the raster's cells, whose edges pass through it; a square lattice at any resolution
        # misses it, and every corridor through it (on a 70^2 raster the geodesic was 14 % longer).
        self._geodesic_grid = None
        if (options.info.search == "geodesic" and resolution is None and self.bounds is not None and round_no_data
                and has_pinches(self.surface, self.bounds)):
            self._geodesic_grid = self._raster_grid(None)[0]
        lattice = options.graph == "lattice"
        generator = None
        if lattice:
            if samples is not None or points is not None:
                others = " or ".join(name for name in (shown("samples"), shown("points")) if name)
                raise InvalidValueError(f"a lattice graph places its nodes on a grid; give {shown('resolution')}, "
                                        f"not {others}")
            self._refuse_sampling(rng=rng, sampler=sampler, why="is not used on a lattice graph (no random samples)")
            if self.bounds is None:
                raise InvalidValueError(f"{shown('bounds')} is required for a lattice graph")
            # On a raster the lattice follows its grid (unless the user chose a square one): nodes on the
            # cell centres, every cell_step-th on each axis, at the raster's own spacing. The geodesic's
            # global stage keeps its square lattices, refined by halving their spacing.
            on_cells = isinstance(self.surface, RasterSurface) and options.info.search != "geodesic"
            if options.cell_step is not None or (resolution is None and on_cells):
                self._grid, step = self._raster_grid(options.cell_step)
            if self._grid is not None:
                options = options.resolved(resolution=None, cell_step=step)
                count = len(self._grid[0]) * len(self._grid[1])
            elif self._geodesic_grid is not None:
                count = len(self._geodesic_grid[0]) * len(self._geodesic_grid[1])
            else:
                count = options.resolution**2
        elif points is not None:
            if samples is not None:
                raise InvalidValueError(f"give {shown('samples')} or {shown('points')}, not both")
            self._refuse_sampling(rng=rng, sampler=sampler, why="is not used with your own points")
            points = as_points(points, "points")
            if frame is not None and frame.geographic:  # given in lon/lat, like start, goal and bounds
                points = np.column_stack(frame.to_plane(points[:, 0], points[:, 1])) if len(points) else points
            if self.bounds is not None:
                check_inside(points, self.bounds, "points")
            count = len(points)
        else:
            count = as_count(DEFAULT_SAMPLES if samples is None else samples, "samples")
            generator = as_rng(rng)
            if isinstance(rng, numbers.Integral):
                self.seed = int(rng)
            if count and self.bounds is None:
                raise InvalidValueError(f"{shown('bounds')} is required to draw {count_word(count, 'random sample')}")
        area = self._area(points)
        options = self._resolve(options, count, area, k)
        self._check_budget(options, count, area, given=points is not None)  # before drawing a single sample
        self.options = options

        self.sampler = None
        if lattice:
            on_grid = self._grid is not None or self._geodesic_grid is not None
            points = (grid_points(*(self._grid or self._geodesic_grid)) if on_grid
                      else lattice_points(self.bounds, options.resolution))
        elif generator is not None:
            self.sampler = sampler or "uniform"
            points = self._passable_samples(count, generator)
        else:
            self._check_passable(points, "points")
        points.setflags(write=False)
        self.points = points
        self.surface = _scaled_to(self.surface, self.bounds, points)  # without bounds: the points' extent
        # Check the surface once on the nodes: a wrong shape or NaN fails here, clearly. A lattice checks its
        # own nodes as it is built, and drops those at isolated singular points of the surface.
        if not lattice:
            evaluate_height(self.surface, points[:, 0], points[:, 1])
            evaluate_gradient(self.surface, points[:, 0], points[:, 1])
        workspace = self.bounds if self.bounds is not None else _bounding_box(points)
        if workspace is not None:
            check_gradient(self.surface, workspace)  # a user's gradient against its own height
        if self.slope_limit is not None:
            self.slope_limit = self.slope_limit.checked_in(workspace, getattr(self.surface, "spacing", None))
        sampled = time.perf_counter()

        info = options.info
        # A mask's cells are the surface's own impassable terrain already.
        tested = None if self.obstacles is None or self.obstacles.kind == "mask" else self.obstacles
        if info.cost == "3-D chord":
            self.cost = ChordCost(self.surface, tested, self.slope_limit)
        elif info.search == "geodesic":  # its lattices are unconstrained: a slope limit is its own stage
            self.cost = SurfaceLengthCost(self.surface, GLOBAL_QUADRATURE, tested)
        else:
            self.cost = SurfaceLengthCost(self.surface, options.quadrature, tested, self.slope_limit)
        self._lock = threading.Lock()
        self._build_lock = threading.RLock()
        self._lattices: dict[int, Roadmap] = {}
        self._edge_cache = None
        self._complete_adjacency = None
        if options.graph == "complete" and options.prune:
            self.roadmap = Roadmap(points, "complete", self.cost)
            # The cache is booked as it fills (see _booked), so an empty one takes nothing from the budget.
            share = int(_CACHE_SHARE * (options.memory_budget - self._held))
            self._edge_cache = EdgeCache(points, self.cost, max(share, 0) // BYTES_PER_CACHED_EDGE)
        else:
            with StageBars(self.progress) as bars:
                self.roadmap = self._build(points, options, self._grid or self._geodesic_grid, bars)
            if lattice and self._grid is None:
                self._lattices[options.resolution] = self.roadmap
        built = time.perf_counter()
        self.timings = {"samples": sampled - began, "graph": built - sampled, "total": built - began}

    # -- construction ---------------------------------------------------------------------------------------

    def _passable_samples(self, count: int, generator: np.random.Generator) -> np.ndarray:
        """``count`` samples in the bounds, all on passable terrain (drawn again where a raster has no data)."""
        points = draw_samples(self.bounds, count, generator, self.sampler) if count else np.empty((0, 2))
        passable = self._free if (getattr(self.surface, "passable", None) or self.obstacles) is not None else None
        if passable is None or not count:
            return points
        kept, drawn = [points[passable(points[:, 0], points[:, 1])]], count
        for _ in range(_SAMPLE_ROUNDS):
            found = sum(len(k) for k in kept)
            if found >= count:
                return np.vstack(kept)[:count]
            share = max(found / drawn, 1.0 / drawn)
            more = draw_samples(self.bounds, int(np.ceil(_SAMPLE_MARGIN * (count - found) / share)), generator,
                                self.sampler)
            kept.append(more[passable(more[:, 0], more[:, 1])])
            drawn += len(more)
        raise InvalidValueError(f"only {sum(len(k) for k in kept):,} of {drawn:,} samples drawn in {shown('bounds')} "
                                f"{self.bounds} fell on passable terrain: the bounds are mostly no-data; narrow them")

    def _check_passable(self, points: np.ndarray, name: str) -> None:
        """An InvalidValueError naming ``name`` and the point where one of (m, 2) ``points`` is on impassable terrain."""
        bad = _first_impassable(self.surface, points)
        if bad is not None:
            x, y = points[bad]
            raise InvalidValueError(f"{shown(name)} point {bad} {point_text((x, y))} {_ON_NO_DATA}")
        if self.obstacles is not None and len(points):
            inside = np.flatnonzero(self.obstacles.contains(points[:, 0], points[:, 1]))
            if len(inside):
                x, y = points[inside[0]]
                raise InvalidValueError(f"{shown(name)} point {int(inside[0])} {point_text((x, y))} is inside an obstacle")

    def _free(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(same shape) bool: on passable terrain and outside every obstacle."""
        passable = getattr(self.surface, "passable", None)
        free = np.ones(np.shape(x), bool) if passable is None else passable(x, y)
        if self.obstacles is not None:
            free &= ~self.obstacles.contains(x, y)
        return free

    @staticmethod
    def _refuse_sampling(*, rng, sampler, why: str) -> None:
        for name, value in (("rng", rng), ("sampler", sampler)):
            if value is not None:
                raise InvalidValueError(f"{shown(name)}={value!r} {why}; drop it")

    def _area(self, points) -> float:
        if self.bounds is not None:
            xmin, xmax, ymin, ymax = self.bounds
            return (xmax - xmin) * (ymax - ymin)
        extent = np.ptp(points, axis=0) if points is not None and len(points) else np.zeros(2)
        return float(max(np.prod(extent), _TINY_AREA))

    @staticmethod
    def _resolve(options: PlannerOptions, count: int, area: float, k) -> PlannerOptions:
        """Fill in the defaults that depend on the node count: N counts start and goal too."""
        n = count + 2
        if options.graph == "knn":
            if k is not None and k >= count:
                raise InvalidValueError(f"{shown('k')} must be less than the number of samples, {count}, got {k}")
            return options.resolved(k=options.k if options.k is not None else prm_k(n))
        if options.graph == "radius" and options.radius is None:
            if area <= _TINY_AREA:
                raise InvalidValueError(f"the points span no area, so graph 'radius' has no default radius: "
                                        f"give {shown('radius')} or {shown('bounds')}")
            return options.resolved(radius=prm_radius(n, area))
        return options

    def _roadmap_bytes(self, options: PlannerOptions, count: int, area: float, given: bool = False) -> int:
        """The estimate of :func:`roadmap_bytes`; for ``given`` points (a user's) a k-NN graph at its bound."""
        points = quadrature_points(options.quadrature) if options.quadrature else 0
        share = {"knn_share": 1.0} if given else {}  # a user's points may not pair up as samples do
        return roadmap_bytes(options.graph, count, prune=bool(options.prune), quadrature=points,
                             k=options.k, radius=options.radius, resolution=options.resolution,
                             stencil=options.stencil, area=area, **share)

    def _check_budget(self, options: PlannerOptions, count: int, area: float, given: bool = False) -> None:
        """Refuse, before any work, a planner whose memory estimate exceeds the budget."""
        need = self._roadmap_bytes(options, count, area, given)
        if options.graph == "complete" and options.prune:
            what = f"the pruned search over {count + 2:,} nodes"
            advice = f"use fewer {shown('samples') or 'samples'} or raise {shown('memory_budget')}"
        else:
            edges = explicit_edges(options.graph, count, k=options.k, radius=options.radius,
                                   resolution=options.resolution, stencil=options.stencil, area=area)
            nodes = count + 2 if options.graph == "complete" else count
            what = f"the {options.graph} graph on {nodes:,} nodes ({edges:,} edges)"
            advice = self._budget_advice(options.graph, options.cell_step is not None)
        check_memory(need, options.memory_budget, what, advice)
        self._held = need

    @staticmethod
    def _budget_advice(graph: str, on_cells: bool = False) -> str:
        raise_budget = f"raise {shown('memory_budget')}"
        if graph == "lattice" and on_cells:
            return f"use a larger {shown('cell_step')} or {raise_budget}"
        if graph == "lattice":
            return f"use a lower {shown('resolution')} or {raise_budget}"
        if graph == "complete":
            return (f"use fewer {shown('samples')}, {raise_budget}, or {shown('graph')} 'knn' or 'radius' "
                    "(sparse graphs)")
        return f"use fewer {shown('samples')}, a sparser graph, or {raise_budget}"

    def _booked(self) -> int:
        """Bytes the planner holds: its roadmap and later builds, and the edges its cache has kept so far."""
        cache = self._edge_cache
        return self._held + (cache.size * BYTES_PER_CACHED_EDGE if cache is not None else 0)

    @contextlib.contextmanager
    def _reserve(self, need: int, what: str, advice: str):
        """Within the block, ``need`` more bytes are booked, or refused over the budget; a build that fails gives them back."""
        with self._lock:
            check_memory(self._booked() + need, self.options.memory_budget, what, advice)
            self._held += need
        try:
            yield
        except BaseException:
            with self._lock:
                self._held -= need
            raise

    def _build(self, points: np.ndarray, options: PlannerOptions, grid=None, bars=None) -> Roadmap:
        return build_roadmap(points, options.graph, self.cost, k=options.k, radius=options.radius,
                             resolution=options.resolution, stencil=options.stencil, bounds=self.bounds, grid=grid,
                             progress=bars)

    def _raster_grid(self, step: int | None) -> tuple[tuple[np.ndarray, np.ndarray] | None, int | None]:
        """The lattice on the raster's cell centres inside the bounds, every ``step``-th on each axis, and the step.

        By default the step is the smallest that keeps the lattice within
        :data:`DEFAULT_RASTER_LATTICE_NODES` nodes (every cell, on rasters up to 257 x 257 inside the bounds);
        where the bounds hold fewer than two centres on an axis, the default is the square lattice
        (None, None). A ``step`` given that leaves fewer than two is an error.
        """
        if not isinstance(self.surface, RasterSurface):
            raise InvalidValueError(f"{shown('cell_step')} lays the lattice on a raster's cells, and this surface "
                                    f"({type(self.surface).__name__}) has none: give {shown('resolution')} instead")
        xmin, xmax, ymin, ymax = self.bounds
        slack = ROUNDING_SLACK * max(xmax - xmin, ymax - ymin)
        x, y = self.surface.x, self.surface.y
        x = x[(x >= xmin - slack) & (x <= xmax + slack)]
        y = y[(y >= ymin - slack) & (y <= ymax + slack)]
        given = step is not None
        if not given:
            if len(x) < 2 or len(y) < 2:  # bounds within a cell: the square lattice over them instead
                return None, None
            step = max(1, int(np.ceil(np.sqrt(len(x) * len(y) / DEFAULT_RASTER_LATTICE_NODES))))
            while -(-len(x) // step) * -(-len(y) // step) > DEFAULT_RASTER_LATTICE_NODES:
                step += 1  # the estimate rounds the nodes per axis down; this many fit
        x, y = x[::step], y[::step]
        if len(x) < 2 or len(y) < 2:
            what = "lower it, widen the bounds" if step > 1 else "widen the bounds"
            raise InvalidValueError(
                f"{shown('cell_step')} {step} leaves a lattice of {len(x)} x {len(y)} cell centres inside "
                f"{shown('bounds')}: it needs at least 2 on each axis; {what}, or give {shown('resolution')} "
                "for a square lattice over the bounds")
        return (x, y), step

    def _lattice_at(self, resolution: int) -> Roadmap:
        """The geodesic's lattice at ``resolution`` points per side, built once and kept (on a raster with a
        pinch of no-data, the one lattice on its cells, whatever the resolution)."""
        if self._geodesic_grid is not None:
            return self.roadmap
        with self._build_lock:  # two threads never build the same lattice twice
            roadmap = self._lattices.get(resolution)
            if roadmap is None:
                options = self.options.resolved(resolution=resolution)
                with self._reserve(self._roadmap_bytes(options, resolution**2, self._area(None)),
                                   f"the geodesic's finer {resolution} x {resolution} lattice, with the planner's "
                                   "others,", f"raise {shown('memory_budget')}"):
                    roadmap = self._build(lattice_points(self.bounds, resolution), options)
                self._lattices[resolution] = roadmap
        return roadmap

    def __repr__(self) -> str:
        return (f"Planner(method={self.options.method!r}, graph={self.options.graph!r}, "
                f"nodes={len(self.points)}, edges={self.roadmap.edges:,})")

    # -- queries --------------------------------------------------------------------------------------------

    def _query_point(self, value, name: str) -> np.ndarray:
        return check_outside(self.obstacles, plane_point(self.surface, self.bounds, value, name), value, name)

    def query(self, start: ArrayLike, goal: ArrayLike) -> PlanResult:
        """The shortest path from ``start`` to ``goal`` on this planner's roadmap.

        Start and goal are joined to the roadmap by its own rule (as PRM's
        query phase does), then searched.

        Parameters
        ----------
        start, goal : (2,) float
            Plane points, inside the bounds.

        Returns
        -------
        PlanResult

        Raises
        ------
        InvalidValueError
            For a point that is not finite, of the wrong shape or outside the bounds.
        NoPathError
            If the roadmap leaves start and goal disconnected (the message says which option to raise).
        """
        start, goal = self._query_point(start, "start"), self._query_point(goal, "goal")
        with StageBars(self.progress) as bars:
            return self._query(start, goal, bars)

    def query_many(self, pairs, *, on_no_path: str = "raise", client=None, jobs: int = 1, errors: str = "raise",
                   progress: bool = True) -> list:
        """Answer several queries in order, on this one roadmap: here, on a local pool, or on a Dask cluster.

        Every pair is checked before the first search; a bad one (not finite,
        outside the bounds, in an obstacle) fails in its own place, as a
        disconnected one does, and the others run. The planner is sent to each worker once
        (a pool's worker gets it when it starts; a Dask cluster's are scattered
        it), and each query carries only its two points. The results equal
        those of a serial run, float for float, wherever they ran.

        Parameters
        ----------
        pairs : (q, 2, 2) float or sequence of (start, goal)
        on_no_path : {"raise", "none"}
            A pair that the roadmap leaves disconnected fails with
            :class:`NoPathError` (``"raise"``) or gives None in its place (``"none"``).
        client : dask.distributed.Client or str, optional
            Run the queries on this Dask cluster (a string is a scheduler's address). Needs
            ``pip install "rmdijkstra[dask]"``.
        jobs : int
            Without a client: 1 answers here, N > 1 on a local pool of N processes.
        errors : {"raise", "return"}
            A failed query (a bad pair, a disconnected pair with ``on_no_path="raise"``, a surface that fails on
            the way) raises its own error once every query has run, naming the pair's index, with every
            result in its ``results`` (``"raise"``); or its exception stands in its place (``"return"``).
        progress : bool
            A bar on stderr while the queries run, when stderr is a terminal.

        Returns
        -------
        list of PlanResult (None for a disconnected pair with ``on_no_path="none"``; the exception for a
        failed one with ``errors="return"``)

        Raises
        ------
        InvalidValueError, InvalidTypeError
            Before any query: ``pairs`` not of shape (q, 2, 2), or a bad ``client``, ``jobs``, ``errors`` or
            ``progress``; a Dask cluster without workers; a planner that cannot be sent to other processes.
        MissingExtraError
            ``client`` given without Dask installed.
        Interrupted
            Ctrl-C during the queries: a KeyboardInterrupt whose ``results`` hold every finished query's
            result (None for the others), with ``done`` and ``index`` (see :func:`rmdijkstra.batch.run_batch`).
        InvalidValueError, NoPathError, SurfaceError, ...
            With ``errors="raise"``, the first failed query's own error (a bad pair's names it, as
            ``pairs[i] start``), once every query has run.
        """
        choice(on_no_path, "on_no_path", ("raise", "none"))
        if not isinstance(pairs, (np.ndarray, list, tuple)) and hasattr(pairs, "__iter__"):
            pairs = list(pairs)  # a generator of pairs
        try:
            array = np.asarray(pairs, dtype=float)
        except (TypeError, ValueError):
            raise InvalidValueError(f"pairs must be a (q, 2, 2) array of (start, goal) points, got {pairs!r:.80}") from None
        if array.size == 0 and array.ndim <= 1:
            array = np.empty((0, 2, 2))
        if array.ndim != 3 or array.shape[1:] != (2, 2):
            raise InvalidValueError(f"pairs must be a (q, 2, 2) array of (start, goal) points, got shape {array.shape}")
        checked = [self._checked_pair(start, goal, index, on_no_path) for index, (start, goal) in enumerate(array)]

        def describe(index: int, error: BaseException, failures: int) -> None:
            if isinstance(error, NoPathError):
                others = f"; {failures - 1} other pair(s) failed too" if failures > 1 else ""
                error.args = (f"{error.args[0]}; pair {index} of {len(checked)}{others} (pass on_no_path='none' to "
                              "get None for it, or errors='return'; every pair's result is in the error's .results)",)
            else:
                name_index(error, f"pair {index} of {len(checked)}", failures)

        return run_batch(_answer, checked, shared=self, client=client, jobs=jobs, errors=errors, progress=progress,
                         what="pair", describe=describe, pack=_packed, unpack=_unpacked)

    def _checked_pair(self, start, goal, index: int, on_no_path: str):
        """Pair ``index`` of a batch as its item, or a :class:`~rmdijkstra.batch.Refused` holding the error that
        names it (not finite, outside the bounds, in an obstacle): a bad pair fails in its own place."""
        try:
            return (self._query_point(start, f"pairs[{index}] start"), self._query_point(goal, f"pairs[{index}] goal"),
                    on_no_path)
        except (InvalidValueError, InvalidTypeError) as error:
            return Refused(error)

    def _query(self, start: np.ndarray, goal: np.ndarray, bars: StageBars | None = None) -> PlanResult:
        """One query; ``bars`` (a :class:`StageBars`) shows its search on a terminal when it runs long."""
        began = time.perf_counter()
        options, info = self.options, self.options.info
        n = len(self.points)
        nodes = np.vstack([self.points, start, goal])
        source, target = n, n + 1
        diagnostics: dict = {}
        if np.array_equal(start, goal):
            if info.search == "geodesic":  # nothing to refine: exact
                diagnostics.update(refined_as="none (start equals goal)", degree=0, corridors=[], converged=True)
            diagnostics["edges"] = 0
            exact = {"error_estimate": 0.0, "smooth_curve": PolylineCurve(start[None])} if info.search == "geodesic" else {}
            return self._result(nodes, np.array([source]), 0.0, start, goal, diagnostics, began, began, **exact)
        if info.search == "geodesic":
            return self._geodesic(start, goal, began)
        if self._edge_cache is not None:
            weigher = CompleteWeigher(nodes, self.cost, self._edge_cache)
            connected = time.perf_counter()
            cost, path, diagnostics["edges"] = shortest_on_complete(weigher, source, target, knn_pairs)
            diagnostics["complete_edges"] = (n + 2) * (n + 1) // 2
        else:
            if bars is not None:
                bars(_SEARCH_STAGE, 0, 1)
            graph = self._query_graph(start, goal, nodes)
            connected = time.perf_counter()
            diagnostics["edges"] = int(graph.nnz // 2)
            if options.graph == "complete":
                diagnostics["complete_edges"] = diagnostics["edges"]
            if self.roadmap.dropped_nodes or self.roadmap.dropped_edges:  # a lattice's singular points
                diagnostics["dropped_nodes"] = self.roadmap.dropped_nodes
                diagnostics["dropped_edges"] = self.roadmap.dropped_edges
            if info.search == "astar":
                heuristic, diagnostics["heuristic"] = self._heuristic(nodes, graph, target)
                cost, path, diagnostics["expanded"] = astar(graph, source, target, heuristic)
            else:
                cost, path = dijkstra(graph, source, target)
            if bars is not None:
                bars(_SEARCH_STAGE, 1, 1)
        if path is None:
            raise NoPathError(start, goal, self._walls_apart(start, goal) or self.disconnection_hint())
        return self._result(nodes, path, cost, start, goal, diagnostics, began, connected)

    def _query_graph(self, start, goal, nodes):
        """The roadmap with start (node n) and goal (node n + 1) joined to it: both directions of every edge."""
        roadmap = self._explicit_roadmap()
        connections = roadmap.connect(np.vstack([start, goal]))
        direct = []
        if len(roadmap.joined(start[None], goal[None])[0]):
            there, back = self.cost.weigh_both(start[None], goal[None])
            direct.append((0, 1, float(there[0]), float(back[0])))
        return roadmap.with_points(2, connections, direct)

    def _explicit_roadmap(self) -> Roadmap:
        """The roadmap with its edges stored: for the pruned complete graph, built on first need within the budget."""
        if self._edge_cache is None:
            return self.roadmap
        with self._build_lock:
            if self._complete_adjacency is None:
                count = len(self.points)
                edges = count * (count - 1) // 2
                need = edges * (BYTES_PER_EDGE + QUERY_BYTES_PER_EDGE)
                with self._reserve(need, f"a one-to-all search needs the whole complete graph on {count:,} nodes "
                                   f"({edges:,} edges), which, with what the planner holds,",
                                   f"use {shown('graph')} 'knn' or 'radius' for distance fields, fewer "
                                   f"{shown('samples')}, or raise {shown('memory_budget')}"):
                    self._complete_adjacency = self._build(self.points, self.options)
                self._complete_bytes = need
                # What is left of the budget bounds the cache from now on.
                spare = self.options.memory_budget - self._booked()
                self._edge_cache.max_edges = min(self._edge_cache.max_edges,
                                                 self._edge_cache.size + max(spare, 0) // BYTES_PER_CACHED_EDGE)
        return self._complete_adjacency

    def _heuristic(self, nodes, graph, target):
        """The 3-D chord to the goal when it is consistent on every edge, else the plane distance.

        No surface curve is shorter than its chord, so the chord heuristic is
        consistent for exact weights; a quadrature weight could, in principle,
        dip below a chord, so every edge is checked (``w >= |h(i) - h(j)|``).
        The plane distance is consistent for every weight that is at least the
        plane length. Both are shrunk by rounding's slack.
        """
        # A lattice's dropped nodes may have no height; they have no edges either, and 0 bounds anything.
        heights = evaluate_height(self.surface, nodes[:, 0], nodes[:, 1], finite=self.roadmap.dropped is None)
        lifted = np.column_stack([nodes, heights])
        with np.errstate(invalid="ignore"):
            chord = (1.0 - ROUNDING_SLACK) * np.linalg.norm(lifted - lifted[target], axis=1)
        chord[~np.isfinite(chord)] = 0.0
        coo = graph.tocoo()
        if np.all(coo.data >= np.abs(chord[coo.row] - chord[coo.col])):
            return chord, "chord"
        return self.cost.lower_bound(nodes, nodes[target]), "plane"

    def _walls_apart(self, start, goal) -> str:
        """Where polygon obstacles enclose the start or the goal, that (no resolution joins them); else ""."""
        walled = "" if self.obstacles is None else self.obstacles.walls_apart(start, goal, self.bounds)
        return walled or _no_data_apart(self.surface, start, goal)

    def disconnection_hint(self) -> str:
        """What to raise when the roadmap leaves two points disconnected (for :class:`NoPathError`)."""
        hint = self._disconnection_hint()
        if self.obstacles is not None:
            count = "a rule's" if self.obstacles.count is None else f"{self.obstacles.count}"
            hint += f" ({count} obstacle{'' if self.obstacles.count == 1 else 's'} may wall the goal off)"
        if self.slope_limit is not None:
            hint += (f" ({self.slope_limit}: the slopes may wall the goal off, or leave the start or goal no first "
                     "step within the limit)")
        return hint

    def _disconnection_hint(self) -> str:
        options, n = self.options, len(self.points) + 2
        more = f"raise {shown('k')} or {shown('samples')}"
        if options.graph == "knn":
            return f"the {options.k}-nearest-neighbour graph over {n} nodes is disconnected; {more}"
        if options.graph == "radius":
            return (f"the radius-{options.radius:g} graph over {n} nodes is disconnected; raise {shown('radius')} "
                    f"or {shown('samples')}")
        if self._grid is not None:
            if options.cell_step is not None and options.cell_step > 1:
                return (f"the lattice on the raster's cells over {n} nodes is disconnected; lower "
                        f"{shown('cell_step')} (no-data may cut the start off from the goal)")
            # Every cell already: only the raster's no-data (or obstacles, a slope limit) can part them.
            return (f"the lattice on every cell of the raster ({n} nodes) is disconnected: the raster's no-data "
                    "(NaN, infinite heights, its nodata value or the mask) cuts the start off from the goal")
        if options.graph == "complete":  # every pair is an edge: only no-data or obstacles cut it
            return f"the complete graph over {n} nodes is disconnected; raise {shown('samples')}"
        return f"the {options.graph} graph over {n} nodes is disconnected; raise {shown('resolution')}"

    def _result(self, nodes, path, cost, start, goal, diagnostics, began, connected, **extra) -> PlanResult:
        searched = time.perf_counter()
        vertices = nodes[path]
        # The lift checks the surface densely along the path before the length is integrated.
        curve = lift(self.surface, vertices, self.options.curve_points)
        length = polyline_length(self.surface, vertices)
        if self.options.info.search != "geodesic" and len(self.points):  # without nodes the segment is the only path
            self.cost.check_path(float(cost), length, self.options.method)  # warns where the weights misjudged it
        done = time.perf_counter()
        timings = {"connect": connected - began, "search": searched - connected, "length": done - searched,
                   "total": done - began}
        extra.setdefault("smooth_curve", PolylineCurve(vertices))
        if self._grid is not None:  # the lattice on the raster's cells: (nx, ny) of them
            diagnostics = {**diagnostics, "lattice_shape": (len(self._grid[0]), len(self._grid[1]))}
        if self.slope_limit is not None:  # measured on the returned path, as every edge was
            diagnostics = {**diagnostics, **steepest_degrees(self.slope_limit, self.surface, vertices)}
        return PlanResult(method=self.options.method, vertices=vertices, length=length, graph_cost=float(cost),
                          curve=curve, points=self.points, nodes=nodes, path_nodes=path, start=start, goal=goal,
                          bounds=self.bounds, options=self._options_dict(), diagnostics=diagnostics,
                          timings=timings, seed=self.seed, surface=self.surface, obstacles=self.obstacles,
                          slope_limit=self.slope_limit, **extra)

    def _options_dict(self) -> dict:
        options = self.options.as_dict()
        if self.sampler is not None:
            options["sampler"] = self.sampler
        if self.slope_limit is not None:
            options["max_uphill"], options["max_downhill"] = self.slope_limit.uphill, self.slope_limit.downhill
        return options

    def _geodesic(self, start, goal, began) -> PlanResult:
        if self.slope_limit is None:
            return self._free_geodesic(start, goal, began)
        # Its warnings are held back as data, in this thread only, and said again only where it is the answer.
        with held() as kept:
            result = self._free_geodesic(start, goal, began)
        if result is not None:
            steepest = steepest_degrees(self.slope_limit, self.surface, result.vertices)
            if self._within_limit(steepest):  # the unconstrained geodesic is drivable: it is the answer
                say(kept)
                diagnostics = {**result.diagnostics, **steepest, "slope_limit": "not binding"}
                return replace(result, diagnostics=diagnostics)
        return self._switchback_geodesic(start, goal, began, result)

    def _within_limit(self, steepest: dict) -> bool:
        limit = self.slope_limit
        allowed = [(steepest["steepest_climb"], limit.uphill), (steepest["steepest_descent"], limit.downhill)]
        return all(degrees is None or math.tan(math.radians(seen)) <= math.tan(math.radians(degrees)) *
                   (1 + SLOPE_TOLERANCE) for seen, degrees in allowed)

    def _switchback_geodesic(self, start, goal, began, free) -> PlanResult:
        """The geodesic under the slope limit, with switchbacks (:mod:`rmdijkstra.geodesic.switchbacks`)."""
        options = self.options
        found = find_switchback_path(self.surface, start, goal, self.bounds, self.slope_limit, options.resolution,
                                     self.cost.obstacles)
        if found is None:
            raise NoPathError(start, goal, f"the lattice graph is disconnected; raise {shown('resolution')}"
                              + ("" if free is None else f" ({self.slope_limit})"))
        done = time.perf_counter()
        converged = found.drivable and found.error_estimate <= options.rtol
        if not found.drivable:
            reason = ("some steep stretch could not be zig-zagged within the limit: the result is the lattice path of "
                      "edges within it, unrefined")
        elif found.held_back:
            reason = ("the switchback path's polish met an obstacle (or impassable terrain): it keeps out, touching "
                      "polygons where it meets them, but its convergence there is not measured")
        elif not converged:
            reason = (f"the switchback path's F-lengths polished on cuts from the spacing of a "
                      f"{found.resolution}-point lattice to 1/{2 ** (POLISH_LEVELS - 1)} of it, and the legs' excess "
                      f"over them, give {found.error_estimate:.2g} (relative), above rtol {options.rtol:g}")
        else:
            reason = ""
        error_estimate = found.error_estimate if found.drivable else math.inf  # inf: unknown
        if reason:  # said as the free geodesic says it
            warn_unconverged("the geodesic under the slope limit", options.rtol, reason, error_estimate)
        steepest = steepest_degrees(self.slope_limit, self.surface, found.vertices)
        diagnostics = dict(resolution=found.resolution, refined_as="switchback polyline", converged=converged,
                           reason=reason, switchback_legs=found.switchbacks, finsler_length=found.finsler_length,
                           lattice_length=found.lattice_length, slope_limit="binding",
                           unconstrained_length=None if free is None else free.length, **steepest)
        vertices = found.vertices
        return PlanResult(
            method="geodesic", vertices=vertices, length=found.length, graph_cost=found.lattice_length,
            curve=lift(self.surface, vertices, options.curve_points), points=np.empty((0, 2)),
            nodes=np.vstack([start, goal]), path_nodes=np.array([0, 1]), start=start, goal=goal, bounds=self.bounds,
            options=self._options_dict(), diagnostics=diagnostics,
            timings={"search": done - began, "length": 0.0, "total": time.perf_counter() - began},
            error_estimate=error_estimate, surface=self.surface,
            obstacles=self.obstacles, slope_limit=self.slope_limit,
            smooth_curve=PolylineCurve(vertices),
        )

    def _free_geodesic(self, start, goal, began) -> PlanResult | None:
        """The geodesic without a slope limit; None where a slope limit is given and the lattice is disconnected."""
        options = self.options
        found = find_geodesic(self.surface, start, goal, self.bounds, self._lattice_at,
                              resolution=options.resolution, rtol=options.rtol,
                              feature_resolution=self._feature_resolution, obstacles=self.obstacles)
        searched = time.perf_counter()
        if found is None:
            if self.slope_limit is not None:
                return None
            raise NoPathError(start, goal, self._walls_apart(start, goal)
                              or f"the lattice graph is disconnected; raise {shown('resolution')}")
        if found.curve is None:  # the refinement failed: the corridor's polyline, measured, is the result
            vertices = found.polyline
            curve = lift(self.surface, vertices, options.curve_points)
            smooth_curve = PolylineCurve(vertices)
        else:
            # Constant speed: even steps in t are even steps along the curve.
            t = np.linspace(0.0, 1.0, _LIFT_DENSITY * _GEODESIC_VERTICES * options.curve_points + 1)
            t_vertices = t[::_LIFT_DENSITY]
            if getattr(self.surface, "without_no_data", None) is not None or self.obstacles is not None:
                # Its elements' ends are vertices too: among them its corners and edges' ends round no-data
                # and obstacles, which chords past them would cut.
                t, t_vertices = np.union1d(t, found.curve.breaks), np.union1d(t_vertices, found.curve.breaks)
            dense, vertices = found.curve(t), found.curve(t_vertices)
            # The interpolant meets the start and the goal to rounding: they are stated exactly.
            dense[[0, -1]] = vertices[[0, -1]] = start, goal
            curve = np.column_stack([dense, evaluate_height(self.surface, dense[:, 0], dense[:, 1])])
            smooth_curve = found.curve
        refined = found.refined
        diagnostics = dict(
            resolution=found.resolution,
            corridor_tolerance=found.tolerance,
            edges=found.edges,
            corridors=found.candidates,
            corridor_length=found.corridor_length,
            lattice_quadrature=GLOBAL_QUADRATURE,
            refined_as="spectral elements" if found.curve is not None else "lattice polyline",
            elements=found.curve.elements if found.curve is not None else 0,
            degree=found.curve.degree if found.curve is not None else 0,
            lengths=list(refined.lengths) if refined is not None else [],
            newton_steps=refined.steps if refined is not None else 0,
            converged=found.converged,
            reason=found.reason,
            # Where the path skirts impassable terrain (a raster's no-data) or obstacles, its corners and edges there.
            contacts=refined.contacts.described() if refined is not None and refined.contacts is not None else [],
        )
        done = time.perf_counter()
        return PlanResult(
            method="geodesic", vertices=vertices, length=found.length, graph_cost=found.corridor_cost, curve=curve,
            points=found.nodes[:-2],  # the lattice the corridor came from (it may have been refined)
            nodes=found.nodes, path_nodes=found.corridor, start=start, goal=goal, bounds=self.bounds,
            options=self._options_dict(), diagnostics=diagnostics,
            timings={"search": searched - began, "length": done - searched, "total": done - began},
            error_estimate=found.error_estimate, surface=self.surface, smooth_curve=smooth_curve,
            obstacles=self.obstacles, slope_limit=self.slope_limit,
        )

    # -- distance fields -------------------------------------------------------------------------------------

    def distances(self, source: ArrayLike, *, targets: ArrayLike | None = None) -> DistanceField:
        """The one-to-all distance field over the roadmap from one source or several.

        One Dijkstra search, whatever search the method uses for queries (a
        field has no goal to aim A* at).

        Parameters
        ----------
        source : (2,) or (s, 2) float
            One point, or several: each node's distance is to the nearest source.
        targets : (m, 2) float, optional
            Points whose distances are wanted too, in the surface's own
            coordinates as ``source`` is (a geographic raster's longitude and
            latitude); they are checked before the search and their values
            are in the field's ``target_values``.

        Returns
        -------
        DistanceField

        Raises
        ------
        InvalidValueError
            For ``method="geodesic"`` (a field is a graph distance; use a graph
            method on a lattice), or for bad points.
        GraphTooLargeError
            On the complete graph, when its explicit edges exceed the memory budget.
        """
        began = time.perf_counter()
        if self.options.info.search == "geodesic":
            raise InvalidValueError("distances() needs a graph method: method 'geodesic' refines single paths; "
                                    "use method 'rm-dijkstra' with graph 'lattice', 'knn' or 'radius'")
        sources = self._sources(source)
        checked_targets = None if targets is None else self._points_inside(targets, "targets")
        roadmap = self._explicit_roadmap()
        n, s = len(self.points), len(sources)
        graph = roadmap.with_points(s, roadmap.connect(sources))
        connected = time.perf_counter()
        dist, predecessors, nearest = dijkstra_all(graph, np.arange(n, n + s))
        predecessors = np.where(predecessors == _NO_PREDECESSOR, -1, predecessors)
        nearest = np.where(nearest == _NO_PREDECESSOR, -1, nearest - n)
        done = time.perf_counter()
        field = DistanceField(
            nodes=self.points, values=dist[:n], source=sources, nearest=nearest[:n], predecessors=predecessors,
            method=self.options.method, options=self._options_dict(), bounds=self.bounds,
            timings={"connect": connected - began, "search": done - connected, "total": done - began},
            seed=self.seed, surface=self.surface, _planner=self,
        )
        if checked_targets is None:
            return field
        return replace(field, targets=checked_targets, target_values=self._plane_field_values(field, checked_targets)[0])

    def _sources(self, source) -> np.ndarray:
        try:
            array = np.asarray(source, dtype=float)
        except (TypeError, ValueError):
            raise InvalidValueError(f"{shown('source')} must be a point (x, y) or an (s, 2) array of points, got "
                                    f"{source!r:.60}") from None
        if array.shape == (2,):
            return self._query_point(array, "source")[None, :]
        return self._points_inside(array, "source")

    def _points_inside(self, value, name: str) -> np.ndarray:
        """(m, 2) points as given (a geographic raster's lon/lat) in the plane, inside the bounds: as start and
        goal are converted (:func:`plane_points`)."""
        points = as_points(value, name)
        if len(points) == 0:
            raise InvalidValueError(f"{shown(name)} must hold at least one point, got an empty (0, 2) array")
        return plane_points(self.surface, self.bounds, points, name)

    def _field_values(self, field: DistanceField, points):
        """The field at ``points``, and for each the node (or source, as -1 - id) it is reached through.

        Each point is connected to the roadmap the way a query's goal is: its
        value is the least of (a node's value + the edge to it), and of the
        direct edge from a source the rule joins it to, so that at a goal it
        is the query's graph cost, float for float.
        """
        single = np.ndim(points) == 1
        points = self._query_point(points, "point")[None] if single else self._points_inside(points, "points")
        best, via = self._plane_field_values(field, points)
        return (float(best[0]) if single else best), via

    def _plane_field_values(self, field: DistanceField, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_field_values` at (m, 2) plane points, converted and checked already: (m,) values and vias."""
        roadmap = self._explicit_roadmap()
        connections: Connections = roadmap.connect(points)
        through = field.values[connections.node] + connections.weight
        best = np.full(len(points), np.inf)
        np.minimum.at(best, connections.point, through)
        via = np.full(len(points), _UNREACHED, dtype=np.intp)
        hit = through == best[connections.point]
        via[connections.point[hit]] = connections.node[hit]
        # Sources the rule joins to a point directly, as a query joins its start to its goal.
        source, point = roadmap.joined(field.source, points)
        direct = self.cost.weigh(field.source[source], points[point])
        direct[np.all(field.source[source] == points[point], axis=1)] = 0.0  # a point on a source: start == goal
        order = np.lexsort((direct, point))  # per point, its nearest directly joined source first
        first = order[np.r_[True, point[order][1:] != point[order][:-1]]] if len(order) else order
        better = direct[first] <= best[point[first]]
        best[point[first][better]] = direct[first][better]
        via[point[first][better]] = -1 - source[first][better]
        return best, via

    def _field_path(self, field: DistanceField, point) -> PlanResult:
        began = time.perf_counter()
        point = self._query_point(point, "point")
        values, via = self._plane_field_values(field, point[None])
        if not np.isfinite(values[0]):
            raise NoPathError(field.source[0], point, self.disconnection_hint())
        n = len(self.points)
        nodes = np.vstack([self.points, field.source, point])
        if via[0] < 0:
            source = n + (-1 - via[0])
            same = np.array_equal(nodes[source], point)  # the point is a source: one vertex, as query(p, p)
            path = np.array([source]) if same else np.array([source, len(nodes) - 1])
        else:
            source = n + field.nearest[via[0]]
            path = np.r_[path_from_predecessors(field.predecessors, source, int(via[0])), len(nodes) - 1]
        start = nodes[path[0]]
        connected = time.perf_counter()
        return self._result(nodes, path, values[0], start, point, {"from_field": True}, began, connected)

    # -- pickling: a planner pickles without its lock, its edge cache and its on-demand complete graph -------

    def __getstate__(self):
        if not _picklable(self.surface):
            raise InvalidValueError(
                f"this Planner's surface ({type(self.surface).__name__}) does not pickle, so neither does the "
                "planner: use a surface that pickles (an expression string, GaussianPeaks, a module-level "
                "class or function) to send planners to other processes"
            )
        state = super().__getstate__()
        state.pop("_build_lock", None)
        # Rebuilt on demand: weights kept for reuse, and the explicit complete graph of distances().
        if state.get("_edge_cache") is not None:
            state["_edge_cache"] = EdgeCache(self.points, self.cost, self._edge_cache.max_edges)
        if state.get("_complete_adjacency") is not None:
            state["_complete_adjacency"] = None
            state["_held"] -= state.pop("_complete_bytes", 0)  # no longer held
        return state

    def __setstate__(self, state):
        super().__setstate__(state)
        self._build_lock = threading.RLock()
        # A planner pickled before corridors followed the terrain's lattice: they follow the searched one.
        self.__dict__.setdefault("_feature_resolution", None)
        self.__dict__.setdefault("_grid", None)  # pickled before lattices followed a raster's cells
        self.__dict__.setdefault("_geodesic_grid", None)
        self.__dict__.setdefault("obstacles", None)
        self.__dict__.setdefault("slope_limit", None)


def plan(
    surface: Surface | str | Callable,
    start: ArrayLike,
    goal: ArrayLike,
    *,
    method: str = "rm-dijkstra",
    graph: str | None = None,
    samples: int | None = None,
    rng: np.random.Generator | int | None = None,
    bounds: ArrayLike | None = None,
    points: ArrayLike | None = None,
    sampler: str | None = None,
    quadrature: int | str | None = None,
    prune: bool | None = None,
    memory_budget: float | None = None,
    k: int | None = None,
    radius: float | None = None,
    stencil: int | None = None,
    resolution: int | None = None,
    rtol: float | None = None,
    curve_points: int | None = None,
    cell_step: int | None = None,
    obstacles=None,
    max_slope: float | None = None,
    max_uphill: float | None = None,
    max_downhill: float | None = None,
    progress: bool = True,
) -> PlanResult:
    """Plan a shortest path on a surface from ``start`` to ``goal``: one query of a new :class:`Planner`.

    Every parameter but ``start`` and ``goal`` is the :class:`Planner`'s;
    see there. To plan several routes on one terrain, build a Planner once
    and call its :meth:`~Planner.query`.

    Returns
    -------
    PlanResult
        Its ``timings`` include building the planner (``"samples"``, ``"graph"``).

    Raises
    ------
    InvalidValueError, InvalidTypeError
        For bad input, naming the parameter and the value.
    NoPathError
        If the graph leaves start and goal disconnected (the message says
        which option to raise).
    GraphTooLargeError
        If the run's memory estimate exceeds ``memory_budget``.

    Examples
    --------
    >>> import rmdijkstra
    >>> s = rmdijkstra.scenario("one-peak")
    >>> result = rmdijkstra.plan(s.surface, s.start, s.goal, bounds=s.bounds, samples=200, rng=1)
    >>> 14.14 < result.length < 16
    True
    """
    began = time.perf_counter()
    surface = as_surface(surface)
    # The end points are checked first: a bad one fails before any sample is drawn.
    start, goal = as_point(start, "start"), as_point(goal, "goal")
    checked = plane_bounds(surface, bounds)  # lon/lat on a geographic raster, checked in the plane, off no-data too
    obstacles = plane_obstacles(surface, checked, obstacles)
    for point, name in ((start, "start"), (goal, "goal")):
        check_outside(obstacles, plane_point(surface, checked, point, name), point, name)
    planner = Planner(surface, bounds=bounds, method=method, graph=graph, samples=samples, rng=rng, points=points,
                      sampler=sampler, quadrature=quadrature, prune=prune, memory_budget=memory_budget, k=k,
                      radius=radius, stencil=stencil, resolution=resolution, rtol=rtol, curve_points=curve_points,
                      cell_step=cell_step, obstacles=obstacles, max_slope=max_slope, max_uphill=max_uphill,
                      max_downhill=max_downhill, progress=progress)
    if planner._edge_cache is not None:
        planner._edge_cache.max_edges = 0  # one query: nothing to keep for a next one
    result = planner.query(start, goal)
    timings = {"samples": planner.timings["samples"], "graph": planner.timings["graph"], **result.timings}
    timings["total"] = time.perf_counter() - began
    return replace(result, timings=timings)


def _answer(planner: Planner, item) -> PlanResult | None:
    """One query of a batch (:meth:`Planner.query_many`), wherever it runs: None where there is no path and
    ``on_no_path`` is "none"."""
    start, goal, on_no_path = item
    try:
        return planner._query(start, goal)
    except NoPathError:
        if on_no_path == "none":
            return None
        raise


class _FromPlanner:
    """Stands, in a result sent back from a worker, for what the planner here holds already."""

    def __reduce__(self):
        return "_FROM_PLANNER"  # the one instance, by name, wherever it is unpickled


_FROM_PLANNER = _FromPlanner()
# A result's fields that are its planner's own objects: a worker does not send them back.
_PLANNERS_OWN = ("points", "surface", "obstacles", "slope_limit")


def _packed(planner: Planner, result: PlanResult | None) -> PlanResult | None:
    """The result without what the planner holds (its samples, surface and limits, and the nodes made of its
    samples with start and goal): about 0.4 MB less a query at 10^4 samples, a raster's whole grid less on a DEM."""
    if result is None:
        return None
    own = {name: _FROM_PLANNER for name in _PLANNERS_OWN if getattr(result, name) is getattr(planner, name)}
    nodes = result.nodes
    if (own.get("points") is _FROM_PLANNER and nodes.shape == (len(planner.points) + 2, 2)
            and np.array_equal(nodes[-2:], [result.start, result.goal]) and np.array_equal(nodes[:-2], planner.points)):
        own["nodes"] = _FROM_PLANNER
    return replace(result, **own)


def _unpacked(planner: Planner, result: PlanResult | None) -> PlanResult | None:
    """The result :func:`_packed` sent, with this planner's own objects back in: the same values, float for float."""
    if result is None:
        return None
    own = {name: getattr(planner, name) for name in _PLANNERS_OWN if getattr(result, name) is _FROM_PLANNER}
    if result.nodes is _FROM_PLANNER:
        own["nodes"] = np.vstack([planner.points, result.start, result.goal])
    return replace(result, **own)


def plan_many(tasks, *, client=None, jobs: int = 1, errors: str = "raise", progress: bool = True) -> list:
    """:func:`plan` for every task, in order: here, on a local pool of processes, or on a Dask cluster.

    Each task is a dict of :func:`plan`'s arguments (``surface``, ``start``
    and ``goal`` among them). A surface shared by several tasks (the same
    object) is sent to each worker once, not with every task. The results
    equal those of ``[plan(**task) for task in tasks]``, float for float.

    Parameters
    ----------
    tasks : sequence of dict
    client : dask.distributed.Client or str, optional
        Run on this Dask cluster (a string is a scheduler's address). Needs ``pip install "rmdijkstra[dask]"``.
    jobs : int
        Without a client: 1 plans here, N > 1 on a local pool of N processes.
    errors : {"raise", "return"}
        A failed task raises its own error once every task has run, naming the task's index, with every
        result in its ``results`` (``"raise"``); or its exception stands in its place (``"return"``).
    progress : bool
        A bar on stderr while the tasks run, when stderr is a terminal.

    Returns
    -------
    list of PlanResult (the exception for a failed task with ``errors="return"``)

    Raises
    ------
    InvalidTypeError, InvalidValueError
        Before any work: a task that is not a dict, lacks ``surface``, ``start`` or ``goal``, or names a
        parameter :func:`plan` does not have. A task whose start or goal is not a finite point, or lies
        outside its bounds, fails in its own place (``errors`` says how), and the others run.
    Interrupted
        Ctrl-C during the tasks: a KeyboardInterrupt whose ``results`` hold every finished task's result
        (None for the others), with ``done`` and ``index``.
    """
    import inspect

    if isinstance(tasks, (Mapping, str, bytes)) or not hasattr(tasks, "__iter__"):
        raise InvalidTypeError(f"{shown('tasks')} must be a sequence of dicts of plan()'s arguments, got "
                               f"{_short(tasks)}")
    tasks = list(tasks)
    known = set(inspect.signature(plan).parameters) - {"progress"}
    surfaces, slot, items, generators = [], {}, [], {}
    for index, task in enumerate(tasks):
        where = f"{shown('tasks')}[{index}]"
        if not isinstance(task, Mapping):
            raise InvalidTypeError(f"{where} must be a dict of plan()'s arguments, got {type(task).__name__}")
        missing = [name for name in ("surface", "start", "goal") if name not in task]
        if missing:
            raise InvalidValueError(f"{where} has no {missing[0]!r}: every task gives surface, start and goal")
        if "progress" in task:
            raise InvalidValueError(f"{where} gives 'progress': a batch shows one bar of its own "
                                    f"(plan_many(progress=...)), and no task shows its stages")
        unknown = sorted(set(task) - known)
        if unknown:
            raise InvalidValueError(f"{where} has {unknown[0]!r}, which is not a parameter of plan(); valid: "
                                    f"{', '.join(sorted(known))}")
        try:  # the points' own shape and values, before any run: a bad one fails in its place
            for name in ("start", "goal"):
                as_point(task[name], f"tasks[{index}] {name}")
        except (InvalidValueError, InvalidTypeError) as error:
            items.append(Refused(error))
            continue
        rng = task.get("rng")
        if isinstance(rng, (np.random.Generator, np.random.RandomState)):
            # Each worker would draw from its own copy: the runs would differ from a serial one.
            if id(rng) in generators:
                raise InvalidValueError(f"{where} and {shown('tasks')}[{generators[id(rng)]}] share one numpy "
                                        "random generator, which every worker would copy (and a serial run "
                                        "advance): give each task its own seed (rng=an int)")
            generators[id(rng)] = index
        surface = task["surface"]
        if id(surface) not in slot:  # each distinct surface object once, however many tasks share it
            slot[id(surface)] = len(surfaces)
            surfaces.append(surface)
        items.append((slot[id(surface)], {name: value for name, value in task.items() if name != "surface"}))
    return run_batch(_plan_task, items, shared=tuple(surfaces), client=client, jobs=jobs, errors=errors,
                     progress=progress, what="task")


def _plan_task(surfaces: tuple, item) -> PlanResult:
    """One task of :func:`plan_many`, wherever it runs: without stage bars (the batch has its own)."""
    which, arguments = item
    return plan(surfaces[which], **{**arguments, "progress": False})
