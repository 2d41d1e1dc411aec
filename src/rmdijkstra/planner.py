"""``plan``: surface -> samples -> graph -> search -> result, in one call."""

from __future__ import annotations

import numbers
import time
import warnings
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike

from ._validation import (
    as_bounds,
    as_count,
    as_point,
    as_points,
    as_positive_float,
    as_positive_int,
    check_inside,
    choice,
)
from .errors import NoPathError
from .geodesic import DEFAULT_GEODESIC_RESOLUTION, GLOBAL_QUADRATURE, find_geodesic
from .graph import (
    BYTES_PER_EDGE,
    COMPLETE_ADVICE,
    DEFAULT_MEMORY_BUDGET,
    STENCILS,
    chord_weights,
    check_memory,
    complete_pairs,
    edge_graph,
    knn_pairs,
    lattice_pairs,
    lattice_points,
    lazy_search_bytes,
    prm_k,
    prm_radius,
    radius_pairs,
    rm_weights,
)
from .metric import DEFAULT_QUADRATURE, lift, polyline_length
from .result import PlanResult
from .samples import SAMPLERS, START, as_rng, draw_samples, goal_index, with_endpoints
from .search import astar, dijkstra, shortest_on_complete
from .surfaces.protocol import Surface, as_surface, evaluate_gradient, evaluate_height

__all__ = ["METHODS", "GRAPHS", "DEFAULT_SAMPLES", "MAX_QUADRATURE", "plan"]

#: Planning methods: RM-Dijkstra (the paper's), RM weights searched by A*, the
#: paper's two baselines, and the smooth geodesic.
METHODS = ("rm-dijkstra", "rm-astar", "dijkstra", "astar", "geodesic")

#: Which pairs of nodes are joined.
GRAPHS = ("complete", "knn", "radius", "lattice")

#: Each method's graph when none is asked for.
DEFAULT_GRAPH = {"rm-dijkstra": "complete", "rm-astar": "knn", "dijkstra": "knn", "astar": "knn", "geodesic": "lattice"}

#: Highest Gauss-Legendre order accepted (more costs time and buys nothing in double precision).
MAX_QUADRATURE = 256

#: Sample count when neither ``samples`` nor ``points`` is given (the paper's one-peak run).
DEFAULT_SAMPLES = 500

#: Lattice defaults: grid points per side and stencil.
DEFAULT_RESOLUTION = 33
DEFAULT_STENCIL = 16

_RM_METHODS = ("rm-dijkstra", "rm-astar")
_ASTAR_METHODS = ("rm-astar", "astar")


def _refuse_unused(method: str, graph: str, given: dict) -> None:
    """An option the method or graph does not use is an error, not silently ignored."""
    users = {
        "quadrature": (_RM_METHODS, GRAPHS),
        "prune": (("rm-dijkstra",), ("complete",)),
        "k": (METHODS, ("knn",)),
        "radius": (METHODS, ("radius",)),
        "stencil": (METHODS, ("lattice",)),
        "resolution": (METHODS, ("lattice",)),
    }
    for name, value in given.items():
        if value is None:
            continue
        methods, graphs = users[name]
        if method not in methods:
            raise ValueError(f"{name}={value!r} does not apply to method {method!r}; only to {' and '.join(methods)}")
        if graph not in graphs:
            raise ValueError(f"{name}={value!r} does not apply to graph {graph!r}; only to {' and '.join(graphs)}")


def _options(method, graph, quadrature, prune, k, radius, stencil, resolution, memory_budget) -> dict:
    """The run's options with their defaults, validated; ``k``/``radius`` defaults need the node count."""
    if graph is None:
        graph = DEFAULT_GRAPH[method]
    graph = choice(graph, "graph", GRAPHS)
    if method == "geodesic" and graph != "lattice":
        raise ValueError(f"method 'geodesic' finds its corridor on a lattice graph; got graph={graph!r}")
    if graph == "complete" and method not in _RM_METHODS:
        raise ValueError(
            f"graph 'complete' does not make sense for method {method!r}: with 3-D chord weights every "
            "pair is joined by its chord, so the search takes the straight chord from start to goal "
            "through the terrain; use graph 'knn', 'radius' or 'lattice'"
        )
    _refuse_unused(method, graph, {"quadrature": quadrature, "prune": prune, "k": k, "radius": radius,
                                   "stencil": stencil, "resolution": resolution})
    options = {"graph": graph}
    if method in _RM_METHODS:
        quadrature = as_positive_int(DEFAULT_QUADRATURE if quadrature is None else quadrature, "quadrature")
        if quadrature > MAX_QUADRATURE:
            raise ValueError(f"quadrature must be at most {MAX_QUADRATURE}, got {quadrature}")
        options["quadrature"] = quadrature
    if method == "rm-dijkstra" and graph == "complete":
        prune = True if prune is None else prune
        if not isinstance(prune, (bool, np.bool_)):
            raise ValueError(f"prune must be True or False, got {prune!r}")
        options["prune"] = bool(prune)
    if graph == "knn" and k is not None:
        options["k"] = as_positive_int(k, "k")
    if graph == "radius" and radius is not None:
        options["radius"] = as_positive_float(radius, "radius")
    if graph == "lattice":
        stencil = DEFAULT_STENCIL if stencil is None else stencil
        if isinstance(stencil, bool) or not isinstance(stencil, numbers.Integral) or stencil not in STENCILS:
            raise ValueError(f"stencil must be one of {', '.join(map(str, STENCILS))}, got {stencil!r}")
        options["stencil"] = int(stencil)
        default = DEFAULT_GEODESIC_RESOLUTION if method == "geodesic" else DEFAULT_RESOLUTION
        options["resolution"] = as_positive_int(default if resolution is None else resolution, "resolution")
        if options["resolution"] < 2:
            raise ValueError(f"resolution must be at least 2 grid points per side, got {resolution}")
    options["memory_budget"] = as_positive_float(
        DEFAULT_MEMORY_BUDGET if memory_budget is None else memory_budget, "memory_budget"
    )
    return options


def _edge_estimate(options: dict, n: int, area: float) -> int:
    """Edges the explicit graph will hold, at most (for the memory check)."""
    graph = options["graph"]
    if graph == "complete":
        return n * (n - 1) // 2
    if graph == "knn":
        return n * options["k"]
    if graph == "lattice":
        return options["resolution"] ** 2 * options["stencil"] // 2 + 4 * options["stencil"]
    # radius: expected pairs within r, with a margin for clustering
    r = options["radius"]
    return int(min(n * (n - 1) // 2, 2 * n * n * np.pi * r * r / (2 * max(area, 1e-300)) + n))


def _check_budget(method: str, options: dict, n: int, area: float) -> None:
    """Refuse, before any work, a run whose memory estimate exceeds the budget."""
    budget = options["memory_budget"]
    nodes_bytes = 96 * n  # node array, heights, gradients and per-node search state
    if options.get("prune"):
        check_memory(nodes_bytes + lazy_search_bytes(n, options["quadrature"]), budget,
                     f"the pruned search over {n:,} nodes", "use fewer samples or raise memory_budget")
        return
    edges = _edge_estimate(options, n, area)
    what = f"the {options['graph']} graph on {n:,} nodes ({edges:,} edges)"
    advice = COMPLETE_ADVICE if options["graph"] == "complete" else "use fewer samples or a sparser graph"
    check_memory(nodes_bytes + edges * BYTES_PER_EDGE, budget, what, advice)


def _pairs(options: dict, nodes: np.ndarray):
    graph = options["graph"]
    if graph == "complete":
        return complete_pairs(len(nodes))
    if graph == "knn":
        return knn_pairs(nodes, options["k"])
    if graph == "radius":
        return radius_pairs(nodes, options["radius"])
    return lattice_pairs(nodes, options["resolution"], options["stencil"])


def _consistent_heuristic(lifted, i, j, weights, goal):
    """The 3-D chord to the goal when it is consistent on every edge, else the plane distance.

    No surface curve is shorter than its chord, so the chord heuristic is
    consistent for exact weights; a quadrature weight could, in principle, dip
    below a chord, so every edge is checked (``w >= |h(i) - h(j)|``). The plane
    distance is consistent for every weight that is at least the plane length.
    Both are shrunk by 1e-12 relative so that rounding cannot break consistency.
    """
    chord = (1.0 - 1e-12) * np.linalg.norm(lifted - lifted[goal], axis=1)
    if np.all(weights >= np.abs(chord[i] - chord[j])):
        return chord, "chord"
    return (1.0 - 1e-12) * np.hypot(*(lifted[:, :2] - lifted[goal, :2]).T), "plane"


def _search(method, options, surface, nodes, heights):
    """Build the graph and search it: cost, path, and the seconds spent building."""
    n, goal = len(nodes), goal_index(nodes)
    if method in _RM_METHODS:
        def weigh(i, j):
            return rm_weights(surface, nodes, i, j, options["quadrature"])
    else:
        lifted = np.column_stack([nodes, heights])

        def weigh(i, j):
            return chord_weights(lifted, i, j)

    if options.get("prune"):
        cost, path, options["edges"] = shortest_on_complete(nodes, weigh, START, goal)
        return cost, path, 0.0
    began = time.perf_counter()
    i, j = _pairs(options, nodes)
    weights = weigh(i, j)
    graph = edge_graph(n, i, j, weights)
    options["edges"] = int(len(i))
    built = time.perf_counter() - began
    if method in _ASTAR_METHODS:
        heuristic, options["heuristic"] = _consistent_heuristic(np.column_stack([nodes, heights]), i, j, weights, goal)
        cost, path, options["expanded"] = astar(graph, START, goal, heuristic)
    else:
        cost, path = dijkstra(graph, START, goal)
    return cost, path, built


def _geodesic_result(surface, start, goal, bounds, params, curve_points, began, sampled):
    """Run :func:`~rmdijkstra.geodesic.find_geodesic` and wrap what it found as a PlanResult."""
    found = find_geodesic(surface, start, goal, bounds, resolution=params["resolution"], stencil=params["stencil"],
                          rtol=params["rtol"])
    searched = time.perf_counter()
    if found is None:
        raise NoPathError(start, goal, "the lattice graph is disconnected; raise resolution")
    best = found.best
    if best.curve is None:  # pressed against the bounds: a boxed polyline
        vertices = best.polyline
        curve = lift(surface, vertices, curve_points)
    else:
        # Constant speed: even steps in t are even steps along the curve.
        dense = best.curve(np.linspace(0.0, 1.0, 8 * curve_points + 1))
        dense[[0, -1]] = start, goal  # the interpolant meets them to rounding; state them exactly
        vertices = dense[::2]
        curve = np.column_stack([dense, evaluate_height(surface, dense[:, 0], dense[:, 1])])
    params.update(
        resolution=found.resolution,
        corridor_tolerance=found.tolerance,
        edges=found.edges,
        corridors=[{"graph_cost": cost, "length": length} for cost, length in found.candidates],
        quadrature=GLOBAL_QUADRATURE,  # of the global stage's lattice weights
        refined_as="smooth curve" if best.curve is not None else "boxed polyline",
        degree=best.degrees[-1],
        degrees=list(best.degrees),
        lengths=list(best.lengths),
        newton_steps=best.steps,
        converged=best.converged,
    )
    done = time.perf_counter()
    return PlanResult(
        method="geodesic",
        vertices=vertices,
        length=best.length,
        graph_cost=found.corridor_cost,
        curve=curve,
        points=found.nodes[1:-1],  # the lattice the corridor came from (it may have been refined)
        nodes=found.nodes,
        path_nodes=found.corridor,
        start=start,
        goal=goal,
        bounds=bounds,
        params=params,
        timings={
            "samples": sampled - began,
            "graph": 0.0,
            "search": searched - sampled,
            "length": done - searched,
            "total": done - began,
        },
        error_estimate=best.error_estimate,
        smooth_curve=best.curve,
        surface=surface,
    )


def _no_path_hint(options: dict, n: int) -> str:
    graph = options["graph"]
    if graph == "knn":
        return f"the {options['k']}-nearest-neighbour graph over {n} nodes is disconnected; raise k or samples"
    if graph == "radius":
        return f"the radius-{options['radius']:g} graph over {n} nodes is disconnected; raise radius or samples"
    return f"the {graph} graph over {n} nodes is disconnected; raise resolution"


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
    quadrature: int | None = None,
    prune: bool | None = None,
    memory_budget: float | None = None,
    k: int | None = None,
    radius: float | None = None,
    stencil: int | None = None,
    resolution: int | None = None,
    rtol: float | None = None,
    curve_points: int = 64,
) -> PlanResult:
    """Plan a shortest path on a surface from ``start`` to ``goal``.

    Parameters
    ----------
    surface : Surface, str or callable
        Anything with vectorised ``height(x, y)`` and ``gradient(x, y)``; or an
        expression string, or a callable ``z(x, y)`` (see :func:`as_surface`).
    start, goal : (2,) float
        Plane points, inside ``bounds``.
    method : {"rm-dijkstra", "rm-astar", "dijkstra", "astar", "geodesic"}
        How edges are weighed and searched. ``"rm-dijkstra"``: the paper's
        Algorithm 3, Riemannian (surface length) weights searched by
        Dijkstra. ``"rm-astar"``: the same weights searched by A* with the 3-D
        chord to the goal as heuristic (the plane distance where a quadrature
        weight would make the chord inconsistent). ``"dijkstra"`` and
        ``"astar"``: the paper's baselines, whose edge weight is the 3-D
        Euclidean distance between the lifted nodes, searched by Dijkstra or
        by A* with the 3-D distance to the goal. ``"geodesic"``: the truly
        shortest path, the smooth surface geodesic to about 1e-10 relative: a
        lattice graph finds the corridor(s), then each near-best corridor is
        refined (see :mod:`rmdijkstra.geodesic`); ``length`` is the surface
        length of the returned smooth curve, ``error_estimate`` its estimated
        error.
    graph : {"complete", "knn", "radius", "lattice"}, optional
        Which pairs are joined. ``"complete"`` (rm-dijkstra's default): every
        pair, as in the paper. ``"knn"`` (the others' default): each node to
        its ``k`` nearest neighbours (PRM style). ``"radius"``: all pairs
        within ``radius`` (PRM*). ``"lattice"``: a ``resolution`` x
        ``resolution`` grid over ``bounds`` joined by a ``stencil`` of 8, 16 or
        32 directions, with start and goal joined to nearby grid nodes. The
        baselines refuse ``"complete"``: with chord weights its shortest path
        is the straight chord from start to goal through the mountain.
    samples : int, optional
        Number of random samples (default 500); start and goal are added as
        two more nodes. 0 gives the straight segment. Not for lattices.
    rng : numpy.random.Generator, int or None
        Source of the samples (an int is a seed).
    bounds : (xmin, xmax, ymin, ymax), optional
        The workspace; needed to draw samples and for lattices. Defaults to
        ``surface.bounds`` when the surface has one.
    points : (n, 2) float, optional
        Your own sample points instead of random ones (not with ``samples``).
    sampler : {"uniform", "halton", "sobol"}, optional
        How samples are drawn: independent uniform (the paper's, the default)
        or scrambled low-discrepancy sequences (``scipy.stats.qmc``), seeded
        by ``rng``. Not with ``points``, lattices or ``geodesic``.
    quadrature : int, optional
        Gauss-Legendre order of the RM edge weights, 1 to 256 (default
        :data:`~rmdijkstra.metric.DEFAULT_QUADRATURE`).
    prune : bool, optional
        ``rm-dijkstra`` on the complete graph only (default True): A* on the
        implicit complete graph weighs only the edges that can lie on a
        shortest path (every weight is at least its plane length). The graph
        cost is that of the full complete graph; memory is O(N).
    memory_budget : float, optional
        Bytes the run may take (default 2 GiB), estimated before any sample is
        drawn (48 bytes an edge of an explicit graph). Over it a
        :class:`~rmdijkstra.errors.GraphTooLargeError` says what to do.
    k : int, optional
        Neighbours per node for ``graph="knn"`` (default: the PRM* value
        ``ceil(1.5 e ln N)`` for N nodes, 26 for the paper's 502).
    radius : float, optional
        Connection radius for ``graph="radius"`` (default: PRM*'s
        ``1.1 gamma* sqrt(ln N / N)``, see :func:`~rmdijkstra.graph.prm_radius`).
    stencil : {8, 16, 32}, optional
        Lattice neighbourhood (default 16).
    resolution : int, optional
        Lattice grid points per side (default 33; 25 for the global stage of
        ``geodesic``).
    rtol : float, optional
        ``geodesic`` only: the relative error of the length to aim for
        (default 1e-10); a refinement that cannot reach it warns.
    curve_points : int
        Samples per segment of the lifted curve.

    Returns
    -------
    PlanResult

    Raises
    ------
    ValueError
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
    method = choice(method, "method", METHODS)
    surface = as_surface(surface)
    start, goal = as_point(start, "start"), as_point(goal, "goal")
    if bounds is None:
        bounds = getattr(surface, "bounds", None)
    if bounds is not None:
        bounds = as_bounds(bounds)
        check_inside(start, bounds, "start")
        check_inside(goal, bounds, "goal")
    curve_points = as_positive_int(curve_points, "curve_points")
    if sampler is not None:
        choice(sampler, "sampler", SAMPLERS)
    params = _options(method, graph, quadrature, prune, k, radius, stencil, resolution, memory_budget)
    if method == "geodesic":
        params["rtol"] = 1e-10 if rtol is None else as_positive_float(rtol, "rtol")
    elif rtol is not None:
        raise ValueError(f"rtol={rtol!r} does not apply to method {method!r}; only to geodesic")
    lattice = params["graph"] == "lattice"

    seed = generator = None
    if lattice:
        if samples is not None or points is not None:
            raise ValueError("a lattice graph places its nodes on a grid; give resolution, not samples or points")
        for name, value in (("rng", rng), ("sampler", sampler)):
            if value is not None:
                raise ValueError(f"{name}={value!r} is not used on a lattice graph (no random samples); drop it")
        if bounds is None:
            raise ValueError("bounds is required for a lattice graph")
        n = params["resolution"] ** 2 + 2
    elif points is not None:
        if samples is not None:
            raise ValueError(f"give samples or points, not both (got samples={samples!r} and points)")
        for name, value in (("rng", rng), ("sampler", sampler)):
            if value is not None:
                raise ValueError(f"{name}={value!r} is not used with your own points; drop one of them")
        points = as_points(points, "points")
        if bounds is not None:
            check_inside(points, bounds, "points")
        n = len(points) + 2
    else:
        samples = as_count(DEFAULT_SAMPLES if samples is None else samples, "samples")
        generator = as_rng(rng)
        if isinstance(rng, numbers.Integral):
            seed = int(rng)
        if samples and bounds is None:
            raise ValueError(f"bounds is required to draw samples={samples} random points")
        n = samples + 2
    if bounds is not None:
        area = (bounds[1] - bounds[0]) * (bounds[3] - bounds[2])
    else:
        extent = np.ptp(np.vstack([start, goal, points]), axis=0)
        area = float(np.prod(np.maximum(extent, 1e-12)))
    if params["graph"] == "knn":
        params["k"] = params.get("k", prm_k(n))
        if k is not None and k >= n - 2:
            raise ValueError(f"k must be less than the number of samples, {n - 2}, got k={k}")
    if params["graph"] == "radius":
        params.setdefault("radius", prm_radius(n, area))
    if params["graph"] == "complete":
        params["complete_edges"] = n * (n - 1) // 2
    _check_budget(method, params, n, area)  # before drawing a single sample

    if lattice:
        points = lattice_points(bounds, params["resolution"])
    elif generator is not None:
        sampler = sampler or "uniform"
        points = draw_samples(bounds, samples, generator, sampler) if samples else np.empty((0, 2))
        params["sampler"] = sampler
    nodes = with_endpoints(start, points, goal)
    # Check the surface once on the nodes: a wrong shape or NaN fails here, clearly.
    heights = evaluate_height(surface, nodes[:, 0], nodes[:, 1])
    evaluate_gradient(surface, nodes[:, 0], nodes[:, 1])
    sampled = time.perf_counter()

    if method == "geodesic" and not np.array_equal(start, goal):
        return _geodesic_result(surface, start, goal, bounds, params, curve_points, began, sampled)
    error_estimate = None
    if np.array_equal(start, goal):
        cost, path, build_time, params["edges"] = 0.0, np.array([START]), 0.0, 0
        if method == "geodesic":  # nothing to refine: exact
            error_estimate = 0.0
            params.update(refined_as="none (start equals goal)", degree=0, corridors=[], converged=True)
    else:
        cost, path, build_time = _search(method, params, surface, nodes, heights)
    if path is None:
        raise NoPathError(start, goal, _no_path_hint(params, n))
    searched = time.perf_counter()

    vertices = nodes[path]
    # The lift checks the surface densely along the path before the length is integrated.
    curve = lift(surface, vertices, curve_points)
    length = polyline_length(surface, vertices)
    done = time.perf_counter()
    return PlanResult(
        method=method,
        vertices=vertices,
        length=length,
        graph_cost=cost,
        curve=curve,
        points=points,
        nodes=nodes,
        path_nodes=path,
        start=start,
        goal=goal,
        bounds=bounds,
        params=params,
        timings={
            "samples": sampled - began,
            "graph": build_time,  # 0 for the pruned search, which weighs edges as it goes
            "search": searched - sampled - build_time,
            "length": done - searched,
            "total": done - began,
        },
        seed=seed,
        error_estimate=error_estimate,
        surface=surface,
    )
