"""The graph methods' strategy: a roadmap weighed by the registry entry's cost, searched by its search.

``rm-dijkstra``, ``rm-astar``, ``dijkstra`` and ``astar`` are one strategy:
the start and goal joined to the planner's roadmap by its own rule, then a
Dijkstra or A* search (:data:`SEARCHES`, by the entry's ``search``), or the
pruned search on the implicit complete graph; a distance field is one
Dijkstra search from the sources, whatever the query's search.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from .._validation import count_word, shown
from ..costs import ROUNDING_SLACK
from ..errors import NoPathError
from ..results import DistanceField
from ..roadmap.budget import BYTES_PER_CACHED_EDGE, BYTES_PER_EDGE, QUERY_BYTES_PER_EDGE
from ..roadmap.graphs import knn_pairs
from ..roadmap.roadmap import Connections, Roadmap
from ..search.astar import astar
from ..search.complete import CompleteWeigher, shortest_on_complete
from ..search.dijkstra import dijkstra, dijkstra_all, path_from_predecessors
from ..surfaces.protocol import evaluate_height
from .registry import METHOD_REGISTRY, weights_description
from .strategy import MethodStrategy

__all__ = [
    "GraphMethod",
    "SEARCHES",
    "field_values",
    "plane_field_values",
    "field_path",
    "disconnection_text",
    "explicit_roadmap",
]

# The search's stage name in progress bars (the roadmap's stages are named where they run).
_SEARCH_STAGE = "search"

# A field point that no node and no source reaches.
_UNREACHED = np.iinfo(np.intp).min


def _dijkstra(planner, graph, nodes: np.ndarray, source: int, target: int, diagnostics: dict):
    return dijkstra(graph, source, target)


def _astar(planner, graph, nodes: np.ndarray, source: int, target: int, diagnostics: dict):
    heuristic, diagnostics["heuristic"] = _heuristic(planner, nodes, graph, target)
    cost, path, diagnostics["expanded"] = astar(graph, source, target, heuristic)
    return cost, path


#: How a graph method's query searches, by its registry entry's ``search``: ``(planner, graph, nodes, source,
#: target, diagnostics) -> (cost, path)``, a search's own counts added to ``diagnostics``.
SEARCHES = {"dijkstra": _dijkstra, "astar": _astar}


def _heuristic(planner, nodes: np.ndarray, graph, target: int) -> tuple[np.ndarray, str]:
    """The 3-D chord to the goal when it is consistent on every edge, else the plane distance.

    No surface curve is shorter than its chord, so the chord heuristic is
    consistent for exact weights; a quadrature weight could, in principle,
    dip below a chord, so every edge is checked (``w >= |h(i) - h(j)|``).
    The plane distance is consistent for every weight that is at least the
    plane length. Both are shrunk by rounding's slack.
    """
    # A lattice's dropped nodes may have no height; they have no edges either, and 0 bounds anything.
    heights = evaluate_height(planner.surface, nodes[:, 0], nodes[:, 1], finite=planner.roadmap.dropped is None)
    lifted = np.column_stack([nodes, heights])
    with np.errstate(invalid="ignore"):
        chord = (1.0 - ROUNDING_SLACK) * np.linalg.norm(lifted - lifted[target], axis=1)
    chord[~np.isfinite(chord)] = 0.0
    coo = graph.tocoo()
    if np.all(coo.data >= np.abs(chord[coo.row] - chord[coo.col])):
        return chord, "chord"
    return planner.cost.lower_bound(nodes, nodes[target]), "plane"


def explicit_roadmap(planner) -> Roadmap:
    """The roadmap with its edges stored: for the pruned complete graph, built on first need within the budget."""
    if planner._edge_cache is None:
        return planner.roadmap
    with planner._build_lock:
        if planner._complete_adjacency is None:
            count = len(planner.points)
            edges = count * (count - 1) // 2
            need = edges * (BYTES_PER_EDGE + QUERY_BYTES_PER_EDGE)
            with planner._reserve(
                need,
                f"a one-to-all search needs the whole complete graph on {count:,} nodes "
                f"({edges:,} edges), which, with what the planner holds,",
                f"use {shown('graph')} 'knn' or 'radius' for distance fields, fewer "
                f"{shown('samples')}, or raise {shown('memory_budget')}",
            ):
                planner._complete_adjacency = planner._build(planner.points, planner.options)
            planner._complete_bytes = need
            # What is left of the budget bounds the cache from now on.
            spare = planner.options.memory_budget - planner._booked()
            planner._edge_cache.max_edges = min(
                planner._edge_cache.max_edges, planner._edge_cache.size + max(spare, 0) // BYTES_PER_CACHED_EDGE
            )
    return planner._complete_adjacency


def _query_graph(planner, start: np.ndarray, goal: np.ndarray):
    """The roadmap with start (node n) and goal (node n + 1) joined to it: both directions of every edge."""
    roadmap = explicit_roadmap(planner)
    connections = roadmap.connect(np.vstack([start, goal]))
    direct = []
    if len(roadmap.joined(start[None], goal[None])[0]):
        there, back = planner.cost.weigh_both(start[None], goal[None])
        direct.append((0, 1, float(there[0]), float(back[0])))
    return roadmap.with_points(2, connections, direct)


def disconnection_text(planner) -> str:
    """Why the graph leaves two points disconnected, and what to raise (before obstacles and slopes are said)."""
    options, n = planner.options, len(planner.points) + 2
    more = f"raise {shown('k')} or {shown('samples')}"
    if options.graph == "knn":
        return f"the {options.k}-nearest-neighbour graph over {n} nodes is disconnected; {more}"
    if options.graph == "radius":
        return (
            f"the radius-{options.radius:g} graph over {n} nodes is disconnected; raise {shown('radius')} "
            f"or {shown('samples')}"
        )
    if planner._grid is not None:
        if options.cell_step is not None and options.cell_step > 1:
            return (
                f"the lattice on the raster's cells over {n} nodes is disconnected; lower "
                f"{shown('cell_step')} (no-data may cut the start off from the goal)"
            )
        # Every cell already: only the raster's no-data (or obstacles, a slope limit) can part them.
        return (
            f"the lattice on every cell of the raster ({n} nodes) is disconnected: the raster's no-data "
            "(NaN, infinite heights, its nodata value or the mask) cuts the start off from the goal"
        )
    if options.graph == "complete":  # every pair is an edge: only no-data or obstacles cut it
        return f"the complete graph over {n} nodes is disconnected; raise {shown('samples')}"
    return f"the {options.graph} graph over {n} nodes is disconnected; raise {shown('resolution')}"


class GraphMethod(MethodStrategy):
    """A graph method: its registry entry's cost on the planner's roadmap, searched by the entry's search."""

    def query(self, planner, start, goal, began, bars):
        """The shortest path from ``start`` (2,) to ``goal`` (2,) on the roadmap with both joined to it."""
        n = len(planner.points)
        nodes = np.vstack([planner.points, start, goal])
        source, target = n, n + 1
        diagnostics: dict = {}
        if np.array_equal(start, goal):
            diagnostics["edges"] = 0
            return planner._result(nodes, np.array([source]), 0.0, start, goal, diagnostics, began, began)
        if planner._edge_cache is not None:  # the pruned search on the implicit complete graph
            weigher = CompleteWeigher(nodes, planner.cost, planner._edge_cache)
            connected = time.perf_counter()
            cost, path, diagnostics["edges"] = shortest_on_complete(weigher, source, target, knn_pairs)
            diagnostics["complete_edges"] = (n + 2) * (n + 1) // 2
        else:
            if bars is not None:
                bars(_SEARCH_STAGE, 0, 1)
            graph = _query_graph(planner, start, goal)
            connected = time.perf_counter()
            diagnostics["edges"] = int(graph.nnz // 2)
            if planner.options.graph == "complete":
                diagnostics["complete_edges"] = diagnostics["edges"]
            if planner.roadmap.dropped_nodes or planner.roadmap.dropped_edges:  # a lattice's singular points
                diagnostics["dropped_nodes"] = planner.roadmap.dropped_nodes
                diagnostics["dropped_edges"] = planner.roadmap.dropped_edges
            cost, path = SEARCHES[planner.options.info.search](planner, graph, nodes, source, target, diagnostics)
            if bars is not None:
                bars(_SEARCH_STAGE, 1, 1)
        if path is None:
            raise NoPathError(start, goal, planner._walls_apart(start, goal) or planner.disconnection_hint())
        return planner._result(nodes, path, cost, start, goal, diagnostics, began, connected)

    def distances(self, planner, source, targets, began):
        """One Dijkstra search from the sources over the roadmap (a field has no goal to aim A* at)."""
        sources = planner._sources(source)
        targets = None if targets is None else planner._points_inside(targets, "targets")
        roadmap = explicit_roadmap(planner)
        n, s = len(planner.points), len(sources)
        graph = roadmap.with_points(s, roadmap.connect(sources))
        connected = time.perf_counter()
        dist, predecessors, nearest = dijkstra_all(graph, np.arange(n, n + s))
        # The search says "no predecessor" and "no source" with -1; a field counts its sources from 0.
        nearest = np.where(nearest < 0, -1, nearest - n)
        done = time.perf_counter()
        field = DistanceField(
            nodes=planner.points,
            values=dist[:n],
            source=sources,
            nearest=nearest[:n],
            predecessors=predecessors,
            method=planner.options.method,
            options=planner._options_dict(),
            bounds=planner.bounds,
            timings={"connect": connected - began, "search": done - connected, "total": done - began},
            seed=planner.seed,
            surface=planner.surface,
            _planner=planner,
        )
        if targets is None:
            return field
        return replace(field, targets=targets, target_values=plane_field_values(planner, field, targets)[0])

    # -- the command line's summary ----------------------------------------------------------------------------

    def nodes_text(self, result) -> str:
        """The run's samples (and seed) or lattice nodes, for the summary's first line."""
        if result.options.get("graph") == "lattice":
            return f"{result.samples:,} lattice nodes"
        seed = "" if result.seed is None else f" (seed {result.seed})"
        return f"{count_word(result.samples, 'sample')}{seed}"

    def describe(self, result, unit):
        """The summary's lines on the graph, its weights and the search, lengths in ``unit``."""
        options, diagnostics = result.options, result.diagnostics
        edges = diagnostics.get("edges", 0)
        graph = _GRAPH_TEXT[options["graph"]](options, diagnostics, edges, unit)
        quadrature = options.get("quadrature")  # a surface-length cost's rule; a cost without one says its name
        weights = (
            weights_description(quadrature)
            if quadrature is not None
            else f"{METHOD_REGISTRY[result.method].cost} weights"
        )
        return [f"  graph           {graph}, {weights}"]


def _complete_text(options: dict, diagnostics: dict, edges: int, unit) -> str:
    if options.get("prune"):
        return f"complete (pruned), {edges:,} of {diagnostics.get('complete_edges', 0):,} edges weighed"
    return f"complete, {edges:,} edges"


def _radius_text(options: dict, diagnostics: dict, edges: int, unit) -> str:
    radius = f"{options['radius']:.4g}" + ("" if unit is None else f" {unit}")
    return f"radius {radius}, {edges:,} edges"


def _lattice_text(options: dict, diagnostics: dict, edges: int, unit) -> str:
    if "cell_step" in options:
        shape = diagnostics.get("lattice_shape")
        every = "every cell" if options["cell_step"] == 1 else f"one in every {options['cell_step']} cells"
        size = f"{shape[0]} x {shape[1]} " if shape else ""
        return (
            f"{size}lattice on the raster's cell centres ({every}), {options['stencil']}-neighbour stencil, "
            f"{edges:,} edges"
        )
    return (
        f"{options['resolution']} x {options['resolution']} lattice, {options['stencil']}-neighbour stencil, "
        f"{edges:,} edges"
    )


# The summary's graph line, by graph: what was joined, and how many edges (the weights follow).
_GRAPH_TEXT = {
    "complete": _complete_text,
    "knn": lambda options, diagnostics, edges, unit: f"{options['k']}-nearest neighbours, {edges:,} edges",
    "radius": _radius_text,
    "lattice": _lattice_text,
}


# -- a distance field's own queries ------------------------------------------------------------------------


def field_values(planner, field: DistanceField, points):
    """The field at ``points``, and for each the node (or source, as -1 - id) it is reached through.

    Each point is connected to the roadmap the way a query's goal is: its
    value is the least of (a node's value + the edge to it), and of the
    direct edge from a source the rule joins it to, so that at a goal it
    is the query's graph cost, float for float.
    """
    single = np.ndim(points) == 1
    points = planner._query_point(points, "point")[None] if single else planner._points_inside(points, "points")
    best, via = planner._plane_field_values(field, points)
    return (float(best[0]) if single else best), via


def plane_field_values(planner, field: DistanceField, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`field_values` at (m, 2) plane points, converted and checked already: (m,) values and vias."""
    roadmap = explicit_roadmap(planner)
    connections: Connections = roadmap.connect(points)
    through = field.values[connections.node] + connections.weight
    best = np.full(len(points), np.inf)
    np.minimum.at(best, connections.point, through)
    via = np.full(len(points), _UNREACHED, dtype=np.intp)
    hit = through == best[connections.point]
    via[connections.point[hit]] = connections.node[hit]
    # Sources the rule joins to a point directly, as a query joins its start to its goal.
    source, point = roadmap.joined(field.source, points)
    direct = planner.cost.weigh(field.source[source], points[point])
    direct[np.all(field.source[source] == points[point], axis=1)] = 0.0  # a point on a source: start == goal
    order = np.lexsort((direct, point))  # per point, its nearest directly joined source first
    first = order[np.r_[True, point[order][1:] != point[order][:-1]]] if len(order) else order
    better = direct[first] <= best[point[first]]
    best[point[first][better]] = direct[first][better]
    via[point[first][better]] = -1 - source[first][better]
    return best, via


def field_path(planner, field: DistanceField, point):
    """The path from ``field``'s nearest source to ``point`` (2,), read off the field's predecessors."""
    began = time.perf_counter()
    point = planner._query_point(point, "point")
    values, via = planner._plane_field_values(field, point[None])
    if not np.isfinite(values[0]):
        raise NoPathError(field.source[0], point, planner.disconnection_hint())
    n = len(planner.points)
    nodes = np.vstack([planner.points, field.source, point])
    if via[0] < 0:
        source = n + (-1 - via[0])
        same = np.array_equal(nodes[source], point)  # the point is a source: one vertex, as query(p, p)
        path = np.array([source]) if same else np.array([source, len(nodes) - 1])
    else:
        source = n + field.nearest[via[0]]
        path = np.r_[path_from_predecessors(field.predecessors, source, int(via[0])), len(nodes) - 1]
    start = nodes[path[0]]
    connected = time.perf_counter()
    return planner._result(nodes, path, values[0], start, point, {"from_field": True}, began, connected)
