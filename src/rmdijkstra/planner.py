"""The planner: build what does not depend on start and goal once, then answer queries.

``Planner(surface, ...)`` validates its options, draws the samples (or lays
the lattice), builds the roadmap and weighs its edges. ``query(start, goal)``
connects the two points to the roadmap by its own rule and searches;
``distances(source)`` searches one-to-all. ``plan()`` is one query of a new
planner.

surface -> cost -> roadmap -> search -> refine -> result
"""

from __future__ import annotations

import inspect
import threading
import time
from collections.abc import Callable
from dataclasses import replace
from typing import cast

import numpy as np
from numpy.typing import ArrayLike

from ._batch_items import (  # noqa: F401 - _FromPlanner's names, as importable as before
    _FROM_PLANNER,
    _PLANNERS_OWN,
    _answer,
    _FromPlanner,
    _packed,
    _unpacked,
    run_pairs,
    run_tasks,
)
from ._planner_nodes import LaysNodes
from ._progress import StageBars
from ._threads import HoldsLock
from ._validation import as_flag, as_points, shown
from .errors import InvalidValueError
from .geodesic.corridors import MAX_RESOLUTION
from .geodesic.curves import PolylineCurve
from .limits import as_slope_limit
from .limits.slope import steepest_degrees
from .memory_booking import PlannerBudget
from .methods.geodesic import GeodesicMethod, _check_geodesic_obstacles  # noqa: F401 - the old path of the check
from .methods.graph import GraphMethod, disconnection_text, field_path, field_values, plane_field_values
from .methods.registry import (
    METHOD_REGISTRY,
    TINY_AREA,
    PlannerOptions,
    check_sampler,
    validate_options,
)
from .methods.strategy import MethodStrategy
from .metric import lift, polyline_length
from .results import DistanceField, PlanResult, _picklable
from .roadmap.budget import BYTES_PER_CACHED_EDGE
from .roadmap.roadmap import Roadmap, build_roadmap
from .search.complete import EdgeCache
from .surfaces.protocol import Surface, as_surface

# Moved to workspace.py; importable from here as before.
from .workspace import (  # noqa: F401
    _LONGITUDES,
    _ON_NO_DATA,
    _RIGHT_ANGLE,
    _blocked_within,
    _bounding_box,
    _check_meets_raster,
    _clear_of_no_data,
    _first_impassable,
    _inner_bounds_text,
    _no_data_apart,
    _scaled_to,
    check_end_points,
    check_outside,
    check_passable,
    end_point,
    passable_samples,
    plane_bounds,
    plane_obstacles,
    plane_point,
    plane_points,
    raster_grid,
)

__all__ = ["Planner", "plan", "plan_many"]


# Fraction of the memory budget the complete graph's pruned search may fill with weighed edges kept for reuse.
_CACHE_SHARE = 0.5

#: A lattice on a raster's cells has at most this many nodes by default (every cell_step-th cell on each
#: axis, the smallest step that keeps within it): the geodesic's finest lattice, 257 x 257.
DEFAULT_RASTER_LATTICE_NODES = MAX_RESOLUTION**2


# The one dispatch: a registry entry's ``strategy`` to the object that builds, queries and describes it.
_STRATEGIES: dict[str, MethodStrategy] = {"graph": GraphMethod(), "geodesic": GeodesicMethod()}


def strategy_for(method: str) -> MethodStrategy:
    """The strategy of the registered method ``method`` (:data:`~rmdijkstra.methods.METHOD_REGISTRY`)."""
    return _STRATEGIES[METHOD_REGISTRY[method].strategy]


def field_methods() -> tuple[str, ...]:
    """The registered methods whose planner gives distance fields (:meth:`Planner.distances`)."""
    return tuple(name for name in METHOD_REGISTRY if strategy_for(name).distance_fields)


def describe(result: PlanResult, unit: str | None = None) -> tuple[str, list[str]]:
    """What a result's method says of it in a summary: its nodes (for the first line) and its own lines (its
    graph, how it was refined), lengths in ``unit``."""
    strategy = strategy_for(result.method)
    return strategy.nodes_text(result), strategy.describe(result, unit)


class Planner(HoldsLock, PlannerBudget, LaysNodes):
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

    # The resolution whose lattice resolves the terrain's features (the geodesic's strategy sets it).
    _feature_resolution: int | None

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
        options = validate_options(
            method,
            graph=graph,
            quadrature=quadrature,
            prune=prune,
            k=k,
            radius=radius,
            stencil=stencil,
            resolution=resolution,
            rtol=rtol,
            memory_budget=memory_budget,
            cell_step=cell_step,
            **({} if curve_points is None else {"curve_points": curve_points}),
        )
        sampler = check_sampler(sampler)
        frame = self._settle_workspace(surface, bounds, obstacles, as_slope_limit(max_slope, max_uphill, max_downhill))
        options = strategy_for(options.method).prepare(self, options, resolution)
        self.seed = None
        self._grid = None  # a lattice's own coordinates on each axis, where it follows a raster's cells
        follows_cells = strategy_for(options.method).follows_raster_cells
        options, points, count, generator = self._count_nodes(
            options, follows_cells, samples, rng, sampler, points, resolution, frame
        )
        area = self._area(points)
        options = options.for_nodes(count, area, k)
        self._check_budget(options, count, area, given=points is not None)  # before drawing a single sample
        self.options = options
        self.points = self._lay_nodes(points, count, generator, sampler)
        sampled = time.perf_counter()
        self.cost = self._method.cost(self)
        self._build_roadmap()
        built = time.perf_counter()
        self.timings = {"samples": sampled - began, "graph": built - sampled, "total": built - began}

    # -- construction ---------------------------------------------------------------------------------------

    @property
    def _method(self) -> MethodStrategy:
        """The strategy of this planner's method (:func:`strategy_for`)."""
        return strategy_for(self.options.method)

    @property
    def _tested_obstacles(self):
        """The obstacles its cost tests edges against: a mask's cells are the surface's own impassable terrain."""
        return None if self.obstacles is None or self.obstacles.kind == "mask" else self.obstacles

    def _settle_workspace(self, surface, bounds, obstacles, slope_limit):
        """The surface, bounds, obstacles and slope limit as the planner holds them; the frame points are given in."""
        self.surface = as_surface(surface)
        frame = getattr(self.surface, "frame", None)
        self.bounds = plane_bounds(self.surface, bounds)
        self.surface = _scaled_to(self.surface, self.bounds, None)  # before anything differences it
        # In the surface's own coordinates (a geographic raster's lon/lat), like start, goal and bounds.
        self.obstacles = plane_obstacles(self.surface, self.bounds, obstacles)
        self.slope_limit = slope_limit
        if self.obstacles is not None and self.obstacles.kind == "mask":
            # The mask's cells are impassable terrain, as no-data is: every method keeps out of them exactly.
            self.surface = self.obstacles.masked
        self.surface = _clear_of_no_data(self.surface, self.bounds)
        return frame

    def _build_roadmap(self) -> None:
        """The roadmap on the nodes, weighed by the cost; on the pruned complete graph, an empty edge cache instead."""
        points, options = self.points, self.options
        self._lock = threading.Lock()
        self._build_lock = threading.RLock()
        self._lattices: dict[int, Roadmap] = {}
        self._edge_cache = None
        self._complete_adjacency = None
        if options.pruned:
            self.roadmap = Roadmap(points, options.graph, self.cost)
            # The cache is booked as it fills (see _booked), so an empty one takes nothing from the budget.
            share = int(_CACHE_SHARE * (options.memory_budget - self._held))
            self._edge_cache = EdgeCache(points, self.cost, max(share, 0) // BYTES_PER_CACHED_EDGE)
            return
        with StageBars(self.progress) as bars:
            self.roadmap = self._build(points, options, self._grid or self._geodesic_grid, bars)
        if options.lattice and self._grid is None:  # a square lattice: its options hold its resolution
            self._lattices[cast(int, options.resolution)] = self.roadmap

    def _area(self, points) -> float:
        if self.bounds is not None:
            xmin, xmax, ymin, ymax = self.bounds
            return (xmax - xmin) * (ymax - ymin)
        extent = np.ptp(points, axis=0) if points is not None and len(points) else np.zeros(2)
        return float(max(np.prod(extent), TINY_AREA))

    def _build(self, points: np.ndarray, options: PlannerOptions, grid=None, bars=None) -> Roadmap:
        return build_roadmap(
            points,
            options.graph,
            self.cost,
            k=options.k,
            radius=options.radius,
            resolution=options.resolution,
            stencil=options.stencil,
            bounds=self.bounds,
            grid=grid,
            progress=bars,
        )

    def _raster_grid(self, step: int | None):
        """The lattice on the raster's cells inside the bounds (:func:`~rmdijkstra.workspace.raster_grid`)."""
        return raster_grid(self.surface, self.bounds, step, DEFAULT_RASTER_LATTICE_NODES)

    def _lattice_at(self, resolution: int) -> Roadmap:
        """The geodesic's lattice at ``resolution`` points per side (:meth:`GeodesicMethod.lattice_at`)."""
        return cast(GeodesicMethod, self._method).lattice_at(self, resolution)  # only the geodesic asks

    def __repr__(self) -> str:
        return (
            f"Planner(method={self.options.method!r}, graph={self.options.graph!r}, "
            f"nodes={len(self.points)}, edges={self.roadmap.edges:,})"
        )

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

    def query_many(
        self,
        pairs,
        *,
        on_no_path: str = "raise",
        client=None,
        jobs: int = 1,
        errors: str = "raise",
        progress: bool = True,
    ) -> list:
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
        return run_pairs(self, pairs, on_no_path, client=client, jobs=jobs, errors=errors, progress=progress)

    def _query(self, start: np.ndarray, goal: np.ndarray, bars: StageBars | None = None) -> PlanResult:
        """One query of plane points checked already; ``bars`` (a :class:`StageBars`) shows its search on a
        terminal when it runs long."""
        return self._method.query(self, start, goal, time.perf_counter(), bars)

    def _walls_apart(self, start, goal) -> str:
        """Where polygon obstacles enclose the start or the goal, that (no resolution joins them); else ""."""
        walled = "" if self.obstacles is None else self.obstacles.walls_apart(start, goal, self.bounds)
        return walled or _no_data_apart(self.surface, start, goal)

    def disconnection_hint(self) -> str:
        """What to raise when the roadmap leaves two points disconnected (for :class:`NoPathError`)."""
        hint = disconnection_text(self)
        if self.obstacles is not None:
            count = "a rule's" if self.obstacles.count is None else f"{self.obstacles.count}"
            hint += f" ({count} obstacle{'' if self.obstacles.count == 1 else 's'} may wall the goal off)"
        if self.slope_limit is not None:
            hint += (
                f" ({self.slope_limit}: the slopes may wall the goal off, or leave the start or goal no first "
                "step within the limit)"
            )
        return hint

    def _result(self, nodes, path, cost, start, goal, diagnostics, began, connected, **extra) -> PlanResult:
        """A graph path's result: ``nodes[path]`` measured (its weights checked against its length), lifted,
        with the lattice's shape and the steepest slopes in its diagnostics."""
        searched = time.perf_counter()
        vertices = nodes[path]
        # The lift checks the surface densely along the path before the length is integrated.
        curve = lift(self.surface, vertices, self.options.curve_points)
        length = polyline_length(self.surface, vertices)
        if len(self.points):  # without nodes the segment is the only path (a start on its goal measures 0)
            self.cost.check_path(float(cost), length, self.options.method)  # warns where the weights misjudged it
        done = time.perf_counter()
        timings = {
            "connect": connected - began,
            "search": searched - connected,
            "length": done - searched,
            "total": done - began,
        }
        extra.setdefault("smooth_curve", PolylineCurve(vertices))
        if self._grid is not None:  # the lattice on the raster's cells: (nx, ny) of them
            diagnostics = {**diagnostics, "lattice_shape": (len(self._grid[0]), len(self._grid[1]))}
        if self.slope_limit is not None:  # measured on the returned path, as every edge was
            diagnostics = {**diagnostics, **steepest_degrees(self.slope_limit, self.surface, vertices)}
        return self._new_result(
            vertices=vertices,
            length=length,
            graph_cost=float(cost),
            curve=curve,
            points=self.points,
            nodes=nodes,
            path_nodes=path,
            start=start,
            goal=goal,
            diagnostics=diagnostics,
            timings=timings,
            **extra,
        )

    def _new_result(self, **fields) -> PlanResult:
        """The one place a :class:`PlanResult` is made: ``fields`` with what every result of this planner holds."""
        return PlanResult(
            method=self.options.method,
            bounds=self.bounds,
            options=self._options_dict(),
            seed=self.seed,
            surface=self.surface,
            obstacles=self.obstacles,
            slope_limit=self.slope_limit,
            **fields,
        )

    def _options_dict(self) -> dict:
        options = self.options.as_dict()
        if self.sampler is not None:
            options["sampler"] = self.sampler
        if self.slope_limit is not None:
            options["max_uphill"], options["max_downhill"] = self.slope_limit.uphill, self.slope_limit.downhill
        return options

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
        return self._method.distances(self, source, targets, time.perf_counter())

    def _sources(self, source) -> np.ndarray:
        try:
            array = np.asarray(source, dtype=float)
        except (TypeError, ValueError):
            raise InvalidValueError(
                f"{shown('source')} must be a point (x, y) or an (s, 2) array of points, got {source!r:.60}"
            ) from None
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

    # The field's own queries (DistanceField.__call__ and path_to): the graph strategy's.
    _field_values = field_values
    _plane_field_values = plane_field_values
    _field_path = field_path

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
        cache = state.get("_edge_cache")
        if cache is not None:
            state["_edge_cache"] = EdgeCache(self.points, self.cost, cache.max_edges)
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


def plan(surface: Surface | str | Callable, start: ArrayLike, goal: ArrayLike, **options) -> PlanResult:
    """Plan a shortest path on a surface from ``start`` to ``goal``: one query of a new :class:`Planner`.

    Every keyword is :class:`Planner`'s, and so are the errors; for several routes on one terrain, build one Planner.

    Returns
    -------
    PlanResult
        Its ``timings`` include building the planner (``"samples"``, ``"graph"``).

    Examples
    --------
    >>> from rmdijkstra import scenario
    >>> s = scenario("one-peak")
    >>> 14.14 < plan(s.surface, s.start, s.goal, bounds=s.bounds, samples=200, rng=1).length < 16
    True
    """
    began = time.perf_counter()
    _refuse_unknown_options(options)
    surface = as_surface(surface)
    # The end points are checked first, in the workspace as given: a bad one fails before any sample is drawn.
    ends = ((start, "start"), (goal, "goal"))
    _bounds, options["obstacles"] = check_end_points(surface, options.get("bounds"), options.get("obstacles"), ends)
    planner = Planner(surface, **options)
    if planner._edge_cache is not None:
        planner._edge_cache.max_edges = 0  # one query: nothing to keep for a next one
    result = planner.query(start, goal)
    timings = {"samples": planner.timings["samples"], "graph": planner.timings["graph"], **result.timings}
    return replace(result, timings={**timings, "total": time.perf_counter() - began})


def _refuse_unknown_options(options: dict) -> None:
    """Raise Python's own TypeError for a keyword :class:`Planner` does not take, as a copied signature would."""
    unknown = next((name for name in options if name not in _PLANNER_OPTIONS), None)
    if unknown is not None:
        raise TypeError(f"plan() got an unexpected keyword argument {unknown!r}")


# Planner's keywords, which plan() takes as they are (and plan_many's tasks name).
_PLANNER_OPTIONS = {
    name: parameter
    for name, parameter in inspect.signature(Planner).parameters.items()
    if parameter.kind is inspect.Parameter.KEYWORD_ONLY
}
plan.__signature__ = inspect.Signature(  # type: ignore[attr-defined]
    [inspect.Parameter(name, inspect.Parameter.POSITIONAL_OR_KEYWORD) for name in ("surface", "start", "goal")]
    + list(_PLANNER_OPTIONS.values()),
    return_annotation="PlanResult",
)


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
    known = set(inspect.signature(plan).parameters) - {"progress"}
    return run_tasks(_plan_task, tasks, known, client=client, jobs=jobs, errors=errors, progress=progress)


def _plan_task(surfaces: tuple, item) -> PlanResult:
    """One task of :func:`plan_many`, wherever it runs: without stage bars (the batch has its own)."""
    which, arguments = item
    return plan(surfaces[which], **{**arguments, "progress": False})
