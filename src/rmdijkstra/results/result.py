"""What planning returns: :class:`PlanResult` for one route, :class:`DistanceField` for a one-to-all search.

Both are small dataclasses of numpy arrays that pickle. A result keeps the
surface it was planned on (for plotting) only where the surface itself
pickles: a ``FunctionSurface`` of a lambda is dropped from the pickled
state, and the unpickled result's ``surface`` is None.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._pickling import picklable
from ..errors import InvalidValueError, SurfaceError
from ._figure_args import check_keywords
from ._types import DistanceFieldBase, PlanResultBase
from .certificate import Certificate, certify_result  # (its integrator and geometry load when first used)
from .export import to_geojson, to_gpx
from .formats import json_ready, wrap_longitude
from .plotting import plot_field, plot_profile, plot_raster_result, plot_result
from .profile import DEFAULT_PROFILE_POINTS, PathStatistics, Profile, elevation_profile, measure_statistics

__all__ = ["PlanResult", "DistanceField"]

#: Where a PlanResult keeps its statistics once measured (in its own ``__dict__``: it is frozen).
_STATISTICS = "_statistics"
_CERTIFICATE = "_certificate"


@dataclass(frozen=True, eq=False)
class PlanResult(PlanResultBase):
    """A planned path on a surface.

    Attributes
    ----------
    method : str
        One of :data:`rmdijkstra.METHODS`.
    vertices : (m, 2) float
        The path as a plane polyline, from start to goal; for ``geodesic``,
        ``4 * curve_points + 1`` samples of the smooth curve (``smooth_curve``).
    length : float
        Surface length of the path, integrated accurately and independently
        of the search: of the polyline by adaptive composite Gauss-Legendre,
        or for ``geodesic`` of the smooth curve itself by adaptive
        Clenshaw-Curtis (the polyline through its samples is a few 1e-5 longer).
    graph_cost : float
        What the graph search minimised: the sum of the path's edge weights
        (quadrature lengths for the rm-* methods, 3-D chords for the
        baselines, the global stage's corridor cost for ``geodesic``).
    curve : (M, 3) float
        The lift of the polyline, ``(x, y, z(x, y))`` sampled densely along
        every segment: the piecewise smooth surface curve it stands for.
    points : (n, 2) float
        The roadmap's nodes: the samples, or a lattice's grid points.
    nodes : (n + 2, 2) float
        The query graph's nodes: ``points``, then the start (row n) and the goal
        (row n + 1); for a path traced in a distance field, ``points``, the
        field's sources, then the point.
    path_nodes : (m,) int
        Ids in ``nodes`` of the path's vertices; for ``geodesic``, of the
        lattice corridor the geodesic was refined from.
    start, goal : (2,) float
        The end points as given.
    bounds : tuple of 4 float or None
        ``(xmin, xmax, ymin, ymax)`` of the workspace.
    options : dict
        The planner's options as used (method, graph, quadrature, k, ...).
    diagnostics : dict
        What the run measured about itself (edges, nodes expanded, corridors, degrees...).
    timings : dict
        Seconds spent per stage and in all (``"total"``).
    seed : int or None
        The integer seed, when ``rng`` was one.
    error_estimate : float or None
        ``method="geodesic"``: estimated relative error of ``length`` as the
        length of the true geodesic, ``(length - geodesic) / geodesic``, like
        ``rtol`` (from the measured lengths at two degrees on resolved
        elements); inf when the refinement failed and a lattice polyline is
        returned.
    smooth_curve : SpectralCurve or PolylineCurve
        The path as a plane curve c(t), t in [0, 1] (0 the start, 1 the goal):
        for ``geodesic`` the smooth curve that ``vertices`` samples and whose
        surface length is ``length``; for the graph methods, and where the
        refinement failed, the polyline at constant plane speed
        (a :class:`~rmdijkstra.geodesic.PolylineCurve`). A t outside [0, 1] is
        an error.
    surface : Surface or None
        The surface planned on (for plotting); None after unpickling a
        surface that does not pickle.
    obstacles : Obstacles or None
        The obstacles kept out of (plots fill them); None after unpickling a rule that does not pickle.
    slope_limit : SlopeLimit or None
        The slope limit kept to (plots hatch the terrain too steep to climb straight).
    """

    method: str
    vertices: np.ndarray
    length: float
    graph_cost: float
    curve: np.ndarray
    points: np.ndarray
    nodes: np.ndarray
    path_nodes: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    bounds: tuple[float, float, float, float] | None
    options: dict[str, Any] = field(default_factory=dict)
    diagnostics: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    seed: int | None = None
    error_estimate: float | None = None
    smooth_curve: Any = field(default=None, repr=False)
    surface: Any = field(default=None, repr=False)
    obstacles: Any = field(default=None, repr=False)
    slope_limit: Any = field(default=None, repr=False)

    @property
    def samples(self) -> int:
        """Number of roadmap nodes (samples or lattice points; start and goal not counted)."""
        return len(self.points)

    @property
    def plane_length(self) -> float:
        """Euclidean length of the polyline in the plane."""
        return float(np.linalg.norm(np.diff(self.vertices, axis=0), axis=1).sum())

    def __repr__(self) -> str:
        return (
            f"PlanResult(method={self.method!r}, length={self.length:.6f}, "
            f"graph_cost={self.graph_cost:.6f}, vertices={len(self.vertices)}, "
            f"samples={self.samples}, time={self.timings.get('total', float('nan')):.3f} s)"
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict: numbers and lists only (no samples or curve), every non-finite number as None.

        JSON has no infinity: an unconverged geodesic's ``error_estimate`` (inf) is None here, so that
        ``json.dumps(result.to_dict(), allow_nan=False)`` always works.

        It holds ``"statistics"`` (:meth:`PathStatistics.to_dict <rmdijkstra.profile.PathStatistics.to_dict>`)
        where they can be measured: not when ``surface`` is None (an unpickled result whose surface does not
        pickle), nor where the surface's gradient is not finite on the path. On a geographic raster, whose
        plane is a local projection in metres, ``"lonlat"`` holds its CRS's name and the start, goal and
        vertices in its longitude (-180..180, whatever the raster's convention) and latitude.
        """
        record = {
            "method": self.method,
            "length": self.length,
            "graph_cost": self.graph_cost,
            "plane_length": self.plane_length,
            "samples": self.samples,
            "seed": self.seed,
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "bounds": list(self.bounds) if self.bounds is not None else None,
            "vertices": self.vertices.tolist(),
            "options": dict(self.options),
            "diagnostics": dict(self.diagnostics),
            "timings": dict(self.timings),
            "time_s": self.timings.get("total"),
            "error_estimate": self.error_estimate,
        }
        if self.surface is not None:
            try:
                record["statistics"] = self.statistics.to_dict()
            except SurfaceError:  # a singular point on the path: the record without them, not no record
                pass
        frame: Any = getattr(self.surface, "frame", None)
        if getattr(frame, "geographic", False):

            def lonlat(points):  # -180..180 whatever the raster's convention, as in every file written
                lon, lat = frame.from_plane(points[:, 0], points[:, 1])
                return np.column_stack([wrap_longitude(lon), lat]).tolist()

            record["lonlat"] = {
                "crs": frame.crs_name,
                "start": lonlat(self.start[None])[0],
                "goal": lonlat(self.goal[None])[0],
                "vertices": lonlat(self.vertices),
            }
        return json_ready(record)

    @property
    def statistics(self) -> PathStatistics:
        """Length, plane length, elevation gain and loss, maximum and mean slope of the path.

        Measured along the path itself (the smooth curve for ``geodesic``); see
        :func:`rmdijkstra.profile.path_statistics`. An InvalidValueError when ``surface`` is None.
        Measured when first asked for, and kept: never for a result whose statistics nobody asks for,
        once however often (``to_dict``, ``to_geojson``, plots); not pickled (measured again after).
        """
        return self._kept(_STATISTICS, measure_statistics)

    def _kept(self, key: str, measure):
        """``measure(self)``, measured when first asked for and kept under ``key`` (not pickled: __getstate__)."""
        kept = self.__dict__.get(key)
        if kept is None:
            kept = measure(self)
            self.__dict__[key] = kept  # frozen: as functools.cached_property, into its own __dict__
        return kept

    @property
    def certificate(self) -> Certificate:
        """A lower bound on the length of every path between the result's ends, and how it was found: two
        geodesic discs about start and goal that do not meet (:mod:`rmdijkstra.results.certificate`).

        ``length - certificate.lower_bound`` bounds how much shorter any path can be than this one: the
        global error, whichever corridor the method took. Computed when first asked for (a second or a few on
        the paper's scenarios, more on steep short waves: rays shot round both ends), and kept; not pickled.
        It is the best of the discs and two bounds that hold everywhere (``by`` says which): the straight line
        in space between the ends, and under a slope limit the rise over the sine of the steepest slope allowed.
        With obstacles or a slope limit the discs are the free surface's (``leaves_out`` names the rules: the
        bound holds, loosely); a raster gets only the bounds that hold everywhere; the ``reason`` says what
        stopped the discs (their cap on work, a singular point). ``lower_bound`` is None only for a result
        unpickled without its surface.
        """
        return self._kept(_CERTIFICATE, certify_result)

    @property
    def lower_bound(self) -> float | None:
        """``certificate.lower_bound``: no path between the result's ends is shorter (None where not certified)."""
        return self.certificate.lower_bound

    def __getstate__(self):
        state = super().__getstate__()
        state.pop(_STATISTICS, None)  # measured on the surface, which an unpickled result may not have
        state.pop(_CERTIFICATE, None)
        return state

    def profile(self, n: int = DEFAULT_PROFILE_POINTS) -> Profile:
        """The elevation profile at ``n`` points equally spaced in surface distance; see
        :func:`rmdijkstra.profile.elevation_profile`.

        Parameters
        ----------
        n : int
            Points, >= 2 (start and goal included).

        Returns
        -------
        Profile
            ``distance``, ``x``, ``y``, ``z``, ``slope``: (n,) arrays; ``to_csv(path=None)`` writes them.
        """
        return elevation_profile(self, n)

    def plot_profile(self, ax=None, **kwargs):
        """Elevation against surface distance; see :func:`rmdijkstra.plotting.plot_profile`. Returns (fig, ax)."""
        return plot_profile(self, ax, **kwargs)

    def to_geojson(self, path=None, *, n: int | None = None, crs: str | None = None) -> dict[str, Any]:
        """The path as a GeoJSON Feature (a dict), written to ``path`` when given; see
        :func:`rmdijkstra.export.to_geojson`."""
        return to_geojson(self, path, n=n, crs=crs)

    def to_gpx(self, path=None, *, n: int | None = None) -> str:
        """The path as GPX 1.1 text, written to ``path`` when given; needs a georeferenced surface. See
        :func:`rmdijkstra.export.to_gpx`."""
        return to_gpx(self, path, n=n)

    def plot(self, **kwargs):
        """Draw the paper's figure for this run (:func:`rmdijkstra.plotting.plot_result`); on a raster, its map
        on a hillshade and its profile (:func:`rmdijkstra.plotting.plot_raster_result`)."""
        on_raster = hasattr(self.surface, "elevation") and hasattr(self.surface, "frame")
        draw = plot_raster_result if on_raster else plot_result
        check_keywords(draw, kwargs, "result.plot()")
        return draw(self, **kwargs)


@dataclass(frozen=True, eq=False)
class DistanceField(DistanceFieldBase):
    """Graph distances from one or several sources to every roadmap node, and to any point.

    Made by :meth:`rmdijkstra.Planner.distances`. Read it at arbitrary points
    by calling it: each point is connected to the roadmap the way a query's
    goal is, so at a goal the value equals ``planner.query(source, goal).graph_cost``.

    Attributes
    ----------
    nodes : (n, 2) float
        The roadmap's nodes.
    values : (n,) float
        Distance from the nearest source to each node; ``inf`` where none reaches.
    source : (s, 2) float
        The sources.
    nearest : (n,) int
        Which source each node's distance is from (-1 where none reaches).
    predecessors : (n + s,) int
        Predecessor of each node on its shortest path (ids: the nodes, then
        the sources); -1 at the sources and where none reaches.
    method : str
    options : dict
        The planner's options.
    bounds : tuple of 4 float or None
    timings : dict
        Seconds: ``"connect"``, ``"search"``, ``"total"``.
    seed : int or None
        The planner's integer seed, when its ``rng`` was one.
    targets : (m, 2) float or None
        The points asked for as ``targets``, in the plane (a geographic raster's converted from lon/lat).
    target_values : (m,) float or None
        The field at ``targets``.
    surface : Surface or None
    """

    nodes: np.ndarray
    values: np.ndarray
    source: np.ndarray
    nearest: np.ndarray
    predecessors: np.ndarray
    method: str
    options: dict[str, Any]
    bounds: tuple[float, float, float, float] | None
    timings: dict[str, float]
    seed: int | None = None
    targets: np.ndarray | None = None
    target_values: np.ndarray | None = None
    surface: Any = field(default=None, repr=False)
    _planner: Any = field(default=None, repr=False)

    def __repr__(self) -> str:
        reached = np.isfinite(self.values)
        return (
            f"DistanceField(method={self.method!r}, nodes={len(self.nodes)}, sources={len(self.source)}, "
            f"reached={int(reached.sum())}, max={float(self.values[reached].max()) if reached.any() else 0.0:.6g})"
        )

    def __call__(self, points) -> np.ndarray:
        """The distance from the nearest source to each point.

        Parameters
        ----------
        points : (2,) or (m, 2) float
            In the surface's own coordinates, as start and goal are (a
            geographic raster's longitude and latitude), inside the planner's bounds.

        Returns
        -------
        float or (m,) float
            ``inf`` where the point is not connected to any reached node.
        """
        return self._planner._field_values(self, points)[0]

    def path_to(self, point):
        """The shortest path from the nearest source to ``point``, traced back without a new search.

        Parameters
        ----------
        point : (2,) float

        Returns
        -------
        PlanResult
            Its ``graph_cost`` is ``self(point)``; ``start`` is the source it comes from.
        """
        return self._planner._field_path(self, point)

    def plot(self, ax=None, **kwargs):
        """Contours of the field over the plane, with the surface's contours; see
        :func:`rmdijkstra.plotting.plot_field`."""
        return plot_field(self, ax, **kwargs)

    def __getstate__(self):
        state = super().__getstate__()
        planner = state.get("_planner")
        if planner is not None and not picklable(planner.surface):
            raise InvalidValueError(
                "this DistanceField's planner does not pickle (its surface does not), "
                "so neither does the field; pickle field.values and field.nodes instead"
            )
        return state
