"""``plan``: surface -> samples -> graph -> search -> result, in one call."""

from __future__ import annotations

import numbers
import time
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike

from ._validation import as_bounds, as_count, as_point, as_points, as_positive_float, as_positive_int, check_inside, choice
from .errors import NoPathError
from .graph import (
    BYTES_PER_EDGE,
    COMPLETE_ADVICE,
    DEFAULT_MEMORY_BUDGET,
    chord_weights,
    check_memory,
    complete_pairs,
    edge_graph,
    knn_pairs,
    lazy_search_bytes,
    prm_k,
    rm_weights,
)
from .metric import DEFAULT_QUADRATURE, lift, polyline_length
from .result import PlanResult
from .samples import START, as_rng, goal_index, uniform_samples, with_endpoints
from .search import astar, astar_complete, dijkstra
from .surfaces.protocol import Surface, as_surface, evaluate_gradient, evaluate_height

__all__ = ["METHODS", "DEFAULT_SAMPLES", "MAX_QUADRATURE", "plan"]

#: Planning methods: the paper's RM-Dijkstra and its two baselines.
METHODS = ("rm-dijkstra", "dijkstra", "astar")

#: Highest Gauss-Legendre order accepted (more costs time and buys nothing in double precision).
MAX_QUADRATURE = 256

#: Sample count when neither ``samples`` nor ``points`` is given (the paper's one-peak run).
DEFAULT_SAMPLES = 500

# The pruned search needs the cost of some real start-goal path, as close to
# the optimum as is cheap. Up to this many nodes it comes from a k-nearest
# graph plus the direct edge; above, from the same search on every 4th sample.
_PILOT_NODES = 200
_PILOT_K = 12
_PILOT_STRIDE = 4


def _pilot_cost(nodes, weigh) -> float:
    """The cost of a real start-goal path of the complete graph over ``nodes``, near its optimum."""
    n = len(nodes)
    goal = goal_index(nodes)
    if n <= _PILOT_NODES:
        i, j = knn_pairs(nodes, min(_PILOT_K, n - 1))
        key = np.union1d(i.astype(np.int64) * n + j, [START * n + goal])  # and the direct edge
        i, j = (key // n).astype(np.int32), (key % n).astype(np.int32)
        return dijkstra(edge_graph(n, i, j, weigh(i, j)), START, goal)[0]
    # A path through a subset of the nodes is a path of the complete graph,
    # and the subset's optimum is close to the whole set's.
    keep = np.r_[START, 1:goal:_PILOT_STRIDE, goal]
    subset = nodes[keep]

    def weigh_subset(i, j):
        return weigh(keep[i], keep[j])

    return astar_complete(subset, weigh_subset, START, goal_index(subset), _pilot_cost(subset, weigh_subset))[0]


def _rm_search(surface, nodes, quadrature, prune):
    """The paper's Algorithm 3: the complete graph with Riemannian weights, shortest path.

    With ``prune``, A* on the implicit complete graph weighs only the edges that
    can matter (:func:`~rmdijkstra.search.astar_complete`): the same cost as
    Dijkstra on the full complete graph, in O(N) memory. Without, the full
    graph is built and searched by Dijkstra.

    Returns the cost, the path, the number of edges weighed and the seconds
    spent building a graph (0 for the pruned search, which weighs as it goes).
    """
    n = len(nodes)
    goal = goal_index(nodes)

    def weigh(i, j):
        return rm_weights(surface, nodes, i, j, quadrature)

    if prune:
        cost, path, weighed = astar_complete(nodes, weigh, START, goal, _pilot_cost(nodes, weigh))
        return cost, path, weighed, 0.0
    began = time.perf_counter()
    i, j = complete_pairs(n)
    graph = edge_graph(n, i, j, weigh(i, j))
    built = time.perf_counter() - began
    cost, path = dijkstra(graph, START, goal)
    return cost, path, len(i), built


def _baseline_graph(lifted, k):
    """The paper's baselines' graph: 3-D chord weights on a k-nearest-neighbour graph."""
    i, j = knn_pairs(lifted[:, :2], k)
    return edge_graph(len(lifted), i, j, chord_weights(lifted, i, j))


def _check_budget(method, n, params):
    """Refuse, before any work, a run whose memory estimate exceeds ``params["memory_budget"]``."""
    budget = params["memory_budget"]
    # The node array, heights, gradients and per-node search state.
    nodes_bytes = 96 * n
    if method != "rm-dijkstra":
        edges = n * params["k"]
        what = f"the {params['k']}-nearest-neighbour graph over {n:,} nodes ({edges:,} edges at most)"
        check_memory(nodes_bytes + edges * BYTES_PER_EDGE, budget, what, "use fewer samples or a smaller k")
    elif params["prune"]:
        check_memory(nodes_bytes + lazy_search_bytes(n, params["quadrature"]), budget,
                     f"the pruned search over {n:,} nodes", "use fewer samples or raise memory_budget")
    else:
        edges = n * (n - 1) // 2
        check_memory(nodes_bytes + edges * BYTES_PER_EDGE, budget,
                     f"the complete graph on {n:,} nodes ({edges:,} edges)", COMPLETE_ADVICE)


def _method_params(method, quadrature, prune, k):
    """The method's options with their defaults, after refusing those it does not use."""
    for name, value, users in (
        ("quadrature", quadrature, ("rm-dijkstra",)),
        ("prune", prune, ("rm-dijkstra",)),
        ("k", k, ("dijkstra", "astar")),
    ):
        if value is not None and method not in users:
            raise ValueError(f"{name}={value!r} does not apply to method {method!r}; only to {' and '.join(users)}")
    if method != "rm-dijkstra":
        return {"graph": "knn", "k": k}
    quadrature = as_positive_int(DEFAULT_QUADRATURE if quadrature is None else quadrature, "quadrature")
    if quadrature > MAX_QUADRATURE:
        raise ValueError(f"quadrature must be at most {MAX_QUADRATURE}, got {quadrature}")
    prune = True if prune is None else prune
    if not isinstance(prune, (bool, np.bool_)):
        raise ValueError(f"prune must be True or False, got {prune!r}")
    return {"graph": "complete", "quadrature": quadrature, "prune": bool(prune)}


def plan(
    surface: Surface | str | Callable,
    start: ArrayLike,
    goal: ArrayLike,
    *,
    method: str = "rm-dijkstra",
    samples: int | None = None,
    rng: np.random.Generator | int | None = None,
    bounds: ArrayLike | None = None,
    points: ArrayLike | None = None,
    quadrature: int | None = None,
    prune: bool | None = None,
    memory_budget: float | None = None,
    k: int | None = None,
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
    method : {"rm-dijkstra", "dijkstra", "astar"}
        ``"rm-dijkstra"``: the paper's Algorithm 3, the complete graph over the
        nodes with Riemannian (surface length) edge weights, searched by
        Dijkstra. ``"dijkstra"`` and ``"astar"``: the paper's baselines, whose
        edge weight is the 3-D Euclidean distance between the lifted nodes; on
        a complete graph such a search would take the straight chord from
        start to goal through the mountain, so the baselines join each node to
        its ``k`` nearest neighbours in the plane (PRM style) and search by
        Dijkstra or by A* with the 3-D distance to the goal as heuristic.
    samples : int, optional
        Number of uniform random samples (default 500); start and goal are
        added as two more nodes. 0 gives the straight segment.
    rng : numpy.random.Generator, int or None
        Source of the samples (an int is a seed).
    bounds : (xmin, xmax, ymin, ymax), optional
        The workspace; needed to draw samples. Defaults to ``surface.bounds``
        when the surface has one.
    points : (n, 2) float, optional
        Your own sample points instead of random ones (not with ``samples``).
    quadrature : int, optional
        Gauss-Legendre order of the RM edge weights, 1 to 256 (default
        :data:`~rmdijkstra.metric.DEFAULT_QUADRATURE`); ``rm-dijkstra`` only.
    prune : bool, optional
        ``rm-dijkstra`` only (default True): weigh only the edges of the
        complete graph that can lie on a shortest path, as bounded by plane
        distances (every weight is at least its plane length) and the cost of
        a pilot path. The graph cost is that of the full complete graph.
    memory_budget : float, optional
        Bytes the run may take (default 2 GiB), estimated before any sample is
        drawn: the full complete graph with ``prune=False`` (48 bytes an
        edge), the pruned search's per-node arrays and weighing buffers, or
        the baselines' k-nearest graph. Over it a
        :class:`~rmdijkstra.errors.GraphTooLargeError` says what to do.
    k : int, optional
        Neighbours per node of the baselines' graph (default: the PRM* value
        ``ceil(1.5 e ln N)`` for N nodes, 26 for the paper's 502).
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
        If the graph leaves start and goal disconnected.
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
    params = _method_params(method, quadrature, prune, k)
    params["memory_budget"] = as_positive_float(
        DEFAULT_MEMORY_BUDGET if memory_budget is None else memory_budget, "memory_budget"
    )

    seed = generator = None
    if points is not None:
        if samples is not None:
            raise ValueError(f"give samples or points, not both (got samples={samples!r} and points)")
        if rng is not None:
            raise ValueError(f"rng={rng!r} is not used with your own points; drop one of them")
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
    if method != "rm-dijkstra":
        params["k"] = prm_k(n) if k is None else as_positive_int(k, "k")
        if params["k"] > n - 1:
            raise ValueError(f"k must be at most the number of other nodes, {n - 1}, got k={params['k']}")
    if method == "rm-dijkstra":
        params["complete_edges"] = n * (n - 1) // 2
    _check_budget(method, n, params)  # before drawing a single sample

    if generator is not None:
        points = uniform_samples(bounds, samples, generator) if samples else np.empty((0, 2))
    nodes = with_endpoints(start, points, goal)
    goal_id = goal_index(nodes)
    # Check the surface once on the nodes: a wrong shape or NaN fails here, clearly.
    heights = evaluate_height(surface, nodes[:, 0], nodes[:, 1])
    evaluate_gradient(surface, nodes[:, 0], nodes[:, 1])
    sampled = time.perf_counter()

    build_time = 0.0
    if np.array_equal(start, goal):
        cost, path, params["edges"] = 0.0, np.array([START]), 0
    elif method == "rm-dijkstra":
        cost, path, params["edges"], build_time = _rm_search(surface, nodes, params["quadrature"], params["prune"])
    else:
        lifted = np.column_stack([nodes, heights])
        graph = _baseline_graph(lifted, params["k"])
        params["edges"] = int(graph.nnz)
        build_time = time.perf_counter() - sampled
        if method == "astar":
            heuristic = np.linalg.norm(lifted - lifted[goal_id], axis=1)
            cost, path, params["expanded"] = astar(graph, START, goal_id, heuristic)
        else:
            cost, path = dijkstra(graph, START, goal_id)
    if path is None:
        raise NoPathError(
            start, goal,
            f"the {params['k']}-nearest-neighbour graph over {n} nodes is disconnected; raise k or samples",
        )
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
        surface=surface,
    )
