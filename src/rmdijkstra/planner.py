"""``plan``: surface -> samples -> graph -> search -> result, in one call."""

from __future__ import annotations

import numbers
import time

import numpy as np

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
from .surfaces.protocol import as_surface, evaluate_gradient, evaluate_height

__all__ = ["METHODS", "DEFAULT_SAMPLES", "plan"]

#: Planning methods: the paper's RM-Dijkstra and its two baselines.
METHODS = ("rm-dijkstra", "dijkstra", "astar")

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


def _rm_search(surface, nodes, quadrature, prune, memory_budget):
    """The paper's Algorithm 3: the complete graph with Riemannian weights, shortest path.

    With ``prune``, A* on the implicit complete graph weighs only the edges that
    can matter (:func:`~rmdijkstra.search.astar_complete`): the same cost as
    Dijkstra on the full graph, in O(N) memory. Without, the full graph is
    built (within ``memory_budget``) and searched by Dijkstra.
    """
    n = len(nodes)
    goal = goal_index(nodes)
    complete = n * (n - 1) // 2

    def weigh(i, j):
        return rm_weights(surface, nodes, i, j, quadrature)

    params = {
        "graph": "complete",
        "quadrature": quadrature,
        "prune": bool(prune),
        "memory_budget": memory_budget,
        "complete_edges": complete,
    }
    if prune:
        check_memory(lazy_search_bytes(n, quadrature), memory_budget, f"the pruned search over {n} nodes",
                     "pass a larger memory_budget or use fewer samples")
        cost, path, params["edges"] = astar_complete(nodes, weigh, START, goal, _pilot_cost(nodes, weigh))
        return cost, path, params
    check_memory(complete * BYTES_PER_EDGE, memory_budget, f"the complete graph on {n} nodes ({complete:,} edges)",
                 COMPLETE_ADVICE)
    i, j = complete_pairs(n)
    cost, path = dijkstra(edge_graph(n, i, j, weigh(i, j)), START, goal)
    params["edges"] = complete
    return cost, path, params


def _baseline_graph(lifted, k):
    """The paper's baselines' graph: 3-D chord weights on a k-nearest-neighbour graph."""
    i, j = knn_pairs(lifted[:, :2], k)
    graph = edge_graph(len(lifted), i, j, chord_weights(lifted, i, j))
    return graph, {"graph": "knn", "k": k, "edges": int(len(i))}


def plan(
    surface,
    start,
    goal,
    *,
    method: str = "rm-dijkstra",
    samples: int | None = None,
    rng=None,
    bounds=None,
    points=None,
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
        Gauss-Legendre order of the RM edge weights (default
        :data:`~rmdijkstra.metric.DEFAULT_QUADRATURE`); ``rm-dijkstra`` only.
    prune : bool, optional
        ``rm-dijkstra`` only (default True): weigh only the edges of the
        complete graph that can lie on a shortest path, as bounded by plane
        distances (every weight is at least its plane length) and the cost of
        a pilot path. The graph cost is that of the full complete graph.
    memory_budget : float, optional
        Bytes the run may take (default 2 GiB): the full complete graph with
        ``prune=False`` (48 bytes an edge), the pruned search's per-node
        arrays and weighing buffers otherwise. Over it a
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
        If the complete graph exceeds ``memory_budget``.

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

    is_rm = method == "rm-dijkstra"
    # An option the method does not use is an error, not silently ignored.
    for name, value, users in (
        ("quadrature", quadrature, ("rm-dijkstra",)),
        ("prune", prune, ("rm-dijkstra",)),
        ("memory_budget", memory_budget, ("rm-dijkstra",)),
        ("k", k, ("dijkstra", "astar")),
    ):
        if value is not None and method not in users:
            raise ValueError(
                f"{name}={value!r} does not apply to method {method!r}; only to {' and '.join(users)}"
            )
    if is_rm:
        quadrature = as_positive_int(DEFAULT_QUADRATURE if quadrature is None else quadrature, "quadrature")
        prune = True if prune is None else prune
        if not isinstance(prune, (bool, np.bool_)):
            raise ValueError(f"prune must be True or False, got {prune!r}")
        memory_budget = as_positive_float(
            DEFAULT_MEMORY_BUDGET if memory_budget is None else memory_budget, "memory_budget"
        )

    seed = None
    if points is not None:
        if samples is not None:
            raise ValueError(f"give samples or points, not both (got samples={samples!r} and points)")
        if rng is not None:
            raise ValueError(f"rng={rng!r} is not used with your own points; drop one of them")
        points = as_points(points, "points")
        if bounds is not None:
            check_inside(points, bounds, "points")
    else:
        samples = as_count(DEFAULT_SAMPLES if samples is None else samples, "samples")
        generator = as_rng(rng)
        if isinstance(rng, numbers.Integral):
            seed = int(rng)
        if samples and bounds is None:
            raise ValueError(f"bounds is required to draw samples={samples} random points")
        points = uniform_samples(bounds, samples, generator) if samples else np.empty((0, 2))
    nodes = with_endpoints(start, points, goal)
    n = len(nodes)
    if not is_rm:
        k = prm_k(n) if k is None else as_positive_int(k, "k")
        if k > n - 1:
            raise ValueError(f"k must be at most the number of other nodes, {n - 1}, got k={k}")
    sampled = time.perf_counter()

    # Check the surface once on the nodes: a wrong shape or NaN fails here, clearly.
    heights = evaluate_height(surface, nodes[:, 0], nodes[:, 1])
    evaluate_gradient(surface, nodes[:, 0], nodes[:, 1])
    goal_id = goal_index(nodes)
    built = sampled
    if np.array_equal(start, goal):
        cost, path, params = 0.0, np.array([START]), {"graph": "none"}
    elif is_rm:
        cost, path, params = _rm_search(surface, nodes, quadrature, prune, memory_budget)
    else:
        lifted = np.column_stack([nodes, heights])
        graph, params = _baseline_graph(lifted, k)
        built = time.perf_counter()
        if method == "astar":
            heuristic = np.linalg.norm(lifted - lifted[goal_id], axis=1)
            cost, path, params["expanded"] = astar(graph, START, goal_id, heuristic)
        else:
            cost, path = dijkstra(graph, START, goal_id)
    if path is None:
        raise NoPathError(
            start, goal, f"the {k}-nearest-neighbour graph over {n} nodes is disconnected; raise k or samples"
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
            "graph": built - sampled,  # 0 where weighing happens inside the search
            "search": searched - built,
            "length": done - searched,
            "total": done - began,
        },
        seed=seed,
        surface=surface,
    )
