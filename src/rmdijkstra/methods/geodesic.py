"""The geodesic's strategy: lattice corridors refined to the smooth geodesic, switchbacks under a slope limit.

Everything ``method="geodesic"`` does that a graph method does not lives
here: the terrain analysis that sets its first lattice, its own square
lattices (built once per resolution and kept on the planner), the free
geodesic, the slope-limited one, and its lines of the command line's summary.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from .._held_warnings import held, say
from .._validation import shown, typed_setting
from ..errors import InvalidValueError, NoPathError
from ..geodesic.boundary import has_pinches, passage_resolution, resolving_lattice
from ..geodesic.corridors import GLOBAL_QUADRATURE, MAX_RESOLUTION, find_geodesic, warn_unconverged
from ..geodesic.curves import PolylineCurve, SpectralCurve
from ..geodesic.scale import terrain_resolution
from ..geodesic.switchbacks import F_QUADRATURE, POLISH_LEVELS, SWITCHBACK_STENCIL, find_switchback_path
from ..limits.slope import SLOPE_TOLERANCE, steepest_degrees
from ..metric import lift
from ..roadmap.graphs import lattice_points
from ..roadmap.roadmap import Roadmap
from ..surfaces.protocol import evaluate_height
from ..workspace import _inner_bounds_text
from .registry import DEFAULT_GEODESIC_RESOLUTION, PlannerOptions
from .strategy import MethodStrategy

__all__ = ["GeodesicMethod"]

# A geodesic result's vertices: this many per curve_points of the smooth curve; its lift is this much denser.
_GEODESIC_VERTICES = 4
_LIFT_DENSITY = 2


def _check_geodesic_obstacles(obstacles, surface) -> None:
    """Refuse the obstacles the geodesic cannot go round exactly: a rule (it has no boundary to follow),
    and polygons on a raster with no-data or a mask (one kind of boundary at a time)."""
    if obstacles is None or obstacles.kind == "mask":
        return
    if obstacles.kind == "rule":
        raise InvalidValueError(
            f"{shown('obstacles')} given as a rule inside(x, y) have no boundary that "
            "method='geodesic' can go round; give them as polygons (shapely or GeoJSON) or "
            "as a raster mask, or plan with a graph method"
        )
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
            f"example {_inner_bounds_text(surface)}), or plan with {lattice}"
        )
    mask = (
        "a mask of the raster's cells (RasterSurface.with_obstacle_cells)"
        if not shown("obstacles").startswith("--")
        else "no-data cells of the raster"
    )
    raise InvalidValueError(
        f"{shown('obstacles')} as polygons on a raster with no-data (or a mask) inside the bounds "
        f"cannot be gone round by {geodesic} (it goes round one kind of boundary at a time); "
        f"give them as {mask}, give {shown('bounds')} that keep clear of the no-data, or plan "
        f"with {lattice}"
    )


class GeodesicMethod(MethodStrategy):
    """``method="geodesic"``: the truly shortest path (see :func:`~rmdijkstra.geodesic.corridors.find_geodesic`).

    Its global stage lays square lattices of its own, never a raster's cells; it has no distance field (a
    field is a graph distance); its free geodesic's warnings are held back, per query, until it is the answer.
    """

    follows_raster_cells = False
    distance_fields = False

    def prepare(self, planner, options: PlannerOptions, resolution: int | None) -> PlannerOptions:
        """Refuse the obstacles it cannot go round; set its first lattice by the terrain's own scale, the passages
        between no-data and the gaps between obstacles (unless the user chose one); and, where passable terrain
        narrows to a point, lay its global stage on the raster's cells."""
        surface, bounds, obstacles = planner.surface, planner.bounds, planner.obstacles
        _check_geodesic_obstacles(obstacles, surface)
        # The lattice that resolves the terrain's own scale of variation: its first lattice (unless the user
        # chose one), and what sets how far apart two corridors must lie to be distinct.
        planner._feature_resolution = None
        round_no_data = getattr(surface, "without_no_data", None) is not None  # a raster with blocked cells
        if bounds is not None:
            feature = terrain_resolution(surface, bounds, DEFAULT_GEODESIC_RESOLUTION, MAX_RESOLUTION)
            if round_no_data:  # and the passages between no-data
                feature = max(feature, passage_resolution(surface, bounds, MAX_RESOLUTION))
            if obstacles is not None and obstacles.kind == "polygons":  # ... or between obstacles
                feature = max(feature, resolving_lattice(bounds, obstacles.narrowest_gap(bounds), MAX_RESOLUTION))
            planner._feature_resolution = feature
            if resolution is None:
                assert options.resolution is not None  # the registry's default fills it in
                options = options.resolved(resolution=max(options.resolution, feature))
        # Where passable terrain narrows to a point (a pinch of no-data), the global stage is the lattice on
        # the raster's cells, whose edges pass through it; a square lattice at any resolution misses it, and
        # every corridor through it (on a 70^2 raster the geodesic was 14 % longer).
        planner._geodesic_grid = None
        if resolution is None and bounds is not None and round_no_data and has_pinches(surface, bounds):
            planner._geodesic_grid = planner._raster_grid(None)[0]
        return options

    def cost(self, planner):
        """Its lattices' weights: surface length at :data:`GLOBAL_QUADRATURE`, unconstrained (a slope limit is
        its own stage)."""
        return planner.options.info.weigh_with(planner.surface, GLOBAL_QUADRATURE, planner._tested_obstacles, None)

    def lattice_at(self, planner, resolution: int) -> Roadmap:
        """Its lattice at ``resolution`` points per side, built once and kept (on a raster with a pinch of
        no-data, the one lattice on its cells, whatever the resolution)."""
        if planner._geodesic_grid is not None:
            return planner.roadmap
        with planner._build_lock:  # two threads never build the same lattice twice
            roadmap = planner._lattices.get(resolution)
            if roadmap is None:
                options = planner.options.resolved(resolution=resolution)
                with planner._reserve(
                    planner._roadmap_bytes(options, resolution**2, planner._area(None)),
                    f"the geodesic's finer {resolution} x {resolution} lattice, with the planner's others,",
                    f"raise {shown('memory_budget')}",
                ):
                    roadmap = planner._build(lattice_points(planner.bounds, resolution), options)
                planner._lattices[resolution] = roadmap
        return roadmap

    def query(self, planner, start, goal, began, bars):
        """The geodesic from ``start`` (2,) to ``goal`` (2,): a lattice corridor refined (switchbacks if steep)."""
        if np.array_equal(start, goal):  # nothing to refine: exact
            diagnostics = dict(refined_as="none (start equals goal)", degree=0, corridors=[], converged=True, edges=0)
            nodes = np.vstack([planner.points, start, goal])
            return planner._result(
                nodes,
                np.array([len(planner.points)]),
                0.0,
                start,
                goal,
                diagnostics,
                began,
                began,
                error_estimate=0.0,
                smooth_curve=PolylineCurve(start[None]),
            )
        if planner.slope_limit is None:
            return self._free(planner, start, goal, began)
        # Its warnings are held back as data, in this thread only, and said again only where it is the answer.
        with held() as kept:
            result = self._free(planner, start, goal, began)
        if result is not None:
            steepest = steepest_degrees(planner.slope_limit, planner.surface, result.vertices)
            if _within_limit(planner.slope_limit, steepest):  # the unconstrained geodesic is drivable: the answer
                say(kept)
                diagnostics = {**result.diagnostics, **steepest, "slope_limit": "not binding"}
                return replace(result, diagnostics=diagnostics)
        return self._switchback(planner, start, goal, began, result)

    def distances(self, planner, sources, targets, began):
        """Refused: a distance field is a graph distance, and this method refines single paths."""
        raise InvalidValueError(
            "distances() needs a graph method: method 'geodesic' refines single paths; "
            "use method 'rm-dijkstra' with graph 'lattice', 'knn' or 'radius'"
        )

    @staticmethod
    def _switchback(planner, start, goal, began, free):
        """The geodesic under the slope limit, with switchbacks (:mod:`rmdijkstra.geodesic.switchbacks`)."""
        options, limit = planner.options, planner.slope_limit
        found = find_switchback_path(
            planner.surface, start, goal, planner.bounds, limit, options.resolution, planner.cost.obstacles
        )
        if found is None:
            raise NoPathError(
                start,
                goal,
                f"the lattice graph is disconnected; raise {shown('resolution')}"
                + ("" if free is None else f" ({limit})"),
            )
        done = time.perf_counter()
        converged = found.drivable and found.error_estimate <= options.rtol
        reason = _switchback_reason(found, converged, options.rtol)
        error_estimate = found.error_estimate if found.drivable else math.inf  # inf: unknown
        if reason:  # said as the free geodesic says it
            warn_unconverged("the geodesic under the slope limit", options.rtol, reason, error_estimate)
        steepest = steepest_degrees(limit, planner.surface, found.vertices)
        diagnostics = dict(
            resolution=found.resolution,
            refined_as="switchback polyline",
            converged=converged,
            reason=reason,
            switchback_legs=found.switchbacks,
            finsler_length=found.finsler_length,
            lattice_length=found.lattice_length,
            slope_limit="binding",
            unconstrained_length=None if free is None else free.length,
            **steepest,
        )
        vertices = found.vertices
        return planner._new_result(
            vertices=vertices,
            length=found.length,
            graph_cost=found.lattice_length,
            curve=lift(planner.surface, vertices, options.curve_points),
            points=np.empty((0, 2)),
            nodes=np.vstack([start, goal]),
            path_nodes=np.array([0, 1]),
            start=start,
            goal=goal,
            diagnostics=diagnostics,
            timings={"search": done - began, "length": 0.0, "total": time.perf_counter() - began},
            error_estimate=error_estimate,
            smooth_curve=PolylineCurve(vertices),
        )

    def _free(self, planner, start, goal, began):
        """The geodesic without a slope limit; None where a slope limit is given and the lattice is disconnected."""
        options, surface = planner.options, planner.surface
        found = find_geodesic(
            surface,
            start,
            goal,
            planner.bounds,
            planner._lattice_at,
            resolution=options.resolution,
            rtol=options.rtol,
            feature_resolution=planner._feature_resolution,
            obstacles=planner.obstacles,
        )
        searched = time.perf_counter()
        if found is None:
            if planner.slope_limit is not None:
                return None
            raise NoPathError(
                start,
                goal,
                planner._walls_apart(start, goal) or f"the lattice graph is disconnected; raise {shown('resolution')}",
            )
        smooth_curve: PolylineCurve | SpectralCurve
        if found.curve is None:  # the refinement failed: the corridor's polyline, measured, is the result
            vertices = found.polyline
            assert vertices is not None  # a search without a curve keeps its corridor's polyline
            curve = lift(surface, vertices, options.curve_points)
            smooth_curve = PolylineCurve(vertices)
        else:
            assert isinstance(found.curve, SpectralCurve)  # GeodesicSearch.curve: a SpectralCurve, or None
            # Constant speed: even steps in t are even steps along the curve.
            t = np.linspace(0.0, 1.0, _LIFT_DENSITY * _GEODESIC_VERTICES * options.curve_points + 1)
            t_vertices = t[::_LIFT_DENSITY]
            if getattr(surface, "without_no_data", None) is not None or planner.obstacles is not None:
                # Its elements' ends are vertices too: among them its corners and edges' ends round no-data
                # and obstacles, which chords past them would cut.
                t, t_vertices = np.union1d(t, found.curve.breaks), np.union1d(t_vertices, found.curve.breaks)
            dense, vertices = found.curve(t), found.curve(t_vertices)
            # The interpolant meets the start and the goal to rounding: they are stated exactly.
            dense[[0, -1]] = vertices[[0, -1]] = start, goal
            curve = np.column_stack([dense, evaluate_height(surface, dense[:, 0], dense[:, 1])])
            smooth_curve = found.curve
        done = time.perf_counter()
        return planner._new_result(
            vertices=vertices,
            length=found.length,
            graph_cost=found.corridor_cost,
            curve=curve,
            points=found.nodes[:-2],  # the lattice the corridor came from (it may have been refined)
            nodes=found.nodes,
            path_nodes=found.corridor,
            start=start,
            goal=goal,
            diagnostics=_diagnostics(found),
            timings={"search": searched - began, "length": done - searched, "total": done - began},
            error_estimate=found.error_estimate,
            smooth_curve=smooth_curve,
        )

    # -- the command line's summary ----------------------------------------------------------------------------

    def nodes_text(self, result) -> str:
        """The lattice nodes the run searched, for the summary's first line."""
        diagnostics = result.diagnostics
        if diagnostics.get("slope_limit") == "binding":  # the switchbacks' lattice, not the corridors'
            return f"{diagnostics['resolution'] ** 2:,} lattice nodes"
        return f"{result.samples:,} lattice nodes"

    def describe(self, result, unit):
        """The summary's lines on the corridors and the refinement (or the switchbacks), lengths in ``unit``."""
        options, diagnostics = result.options, result.diagnostics
        if diagnostics.get("slope_limit") == "binding":  # the geodesic under a slope limit that binds
            resolution = diagnostics["resolution"]
            converged = "" if diagnostics["converged"] else f" (not converged: {diagnostics['reason']})"
            return [
                f"  graph           {resolution} x {resolution} lattice, {SWITCHBACK_STENCIL}-neighbour stencil, "
                f"switchback-length weights (Gauss-Legendre order {F_QUADRATURE})",
                f"  refined as      switchback polyline, {diagnostics['switchback_legs']:,} legs at the limit, "
                f"relative error estimate {result.error_estimate:.1e}{converged}",
            ]
        resolution = diagnostics.get("resolution", options["resolution"])
        shape = (
            f"{diagnostics['elements']} element(s) of degree {diagnostics['degree']}"
            if diagnostics.get("elements")
            else diagnostics.get("refined_as", "none (start equals goal)")
        )
        lines = [
            f"  graph           {resolution} x {resolution} lattice, {options['stencil']}-neighbour "
            f"stencil, {diagnostics.get('edges', 0):,} edges, surface-length weights (Gauss-Legendre order "
            f"{diagnostics.get('lattice_quadrature', '-')})",
            f"  refined as      {shape}, relative error estimate {result.error_estimate:.1e}"
            f"{'' if diagnostics.get('converged', True) else ' (not converged)'}, "
            f"{len(diagnostics.get('corridors', []))} corridor(s) tried",
        ]
        contacts = diagnostics.get("contacts") or []
        if contacts:
            corners = sum("corner" in c for c in contacts)
            lines.append(
                f"  round no-data   {corners} corner(s), {len(contacts) - corners} edge(s) of impassable terrain"
            )
        return lines


def _within_limit(limit, steepest: dict) -> bool:
    """Whether the steepest climb and descent seen are within the slope ``limit`` (to its tolerance)."""
    allowed = [(steepest["steepest_climb"], limit.uphill), (steepest["steepest_descent"], limit.downhill)]
    return all(
        degrees is None or math.tan(math.radians(seen)) <= math.tan(math.radians(degrees)) * (1 + SLOPE_TOLERANCE)
        for seen, degrees in allowed
    )


def _switchback_reason(found, converged: bool, rtol: float) -> str:
    """Why the switchback path is not converged ("" where it is)."""
    if not found.drivable:
        return (
            "some steep stretch could not be zig-zagged within the limit: the result is the lattice path of "
            "edges within it, unrefined"
        )
    if found.held_back:
        return (
            "the switchback path's polish met an obstacle (or impassable terrain): it keeps out, touching "
            "polygons where it meets them, but its convergence there is not measured"
        )
    if not found.converged:
        return (
            "the switchback path's polish did not converge at every level (its Newton method reached its "
            "iteration limit, or no damped step shortened it): the levels bound nothing, no error is estimated"
        )
    if not converged:
        return (
            f"the switchback path's F-lengths polished on cuts from the spacing of a "
            f"{found.resolution}-point lattice to 1/{2 ** (POLISH_LEVELS - 1)} of it, and the legs' excess "
            f"over them, give {found.error_estimate:.2g} (relative), above rtol {rtol:g}"
        )
    return ""


def _diagnostics(found) -> dict:
    """A free geodesic's diagnostics, from its search (:class:`~rmdijkstra.geodesic.corridors.GeodesicSearch`)."""
    refined = found.refined
    return dict(
        resolution=found.resolution,
        corridor_tolerance=found.tolerance,
        edges=found.edges,
        corridors=found.candidates,
        unrefined_corridors=found.unrefined,
        neighbours=found.neighbours,
        corridor_length=found.corridor_length,
        lattice_quadrature=GLOBAL_QUADRATURE,
        refined_as="spectral elements" if found.curve is not None else "lattice polyline",
        elements=found.curve.elements if found.curve is not None else 0,
        degree=found.curve.degree if found.curve is not None else 0,
        lengths=list(refined.lengths) if refined is not None else [],
        newton_steps=refined.steps if refined is not None else 0,
        converged=found.converged,
        reason=found.reason,
        # Where the returned corridor's own refinement did not converge but another's did onto the same curve,
        # no shorter: that corridor's index (its estimate is the result's).
        certified_by=found.certified_by,
        # Where the path skirts impassable terrain (a raster's no-data) or obstacles, its corners and edges there.
        contacts=refined.contacts.described() if refined is not None and refined.contacts is not None else [],
    )
