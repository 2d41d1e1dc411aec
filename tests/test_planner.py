"""plan(): exact cases, invariants, agreement across methods and graphs, and bad input."""

import itertools

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra as csgraph_dijkstra

import rmdijkstra
from rmdijkstra import GraphTooLargeError, NoPathError, SurfaceError, plan, polyline_length, scenario, segment_lengths
from rmdijkstra.costs import SegmentCost
from rmdijkstra.roadmap.graphs import symmetric_graph
from rmdijkstra.search import CompleteWeigher, astar, astar_complete
from support import DuckPeak, TiltedPlane, tilted_length

# The graph-search methods; "geodesic" has its own tests (test_geodesic.py).
GRAPH_METHODS = [m for m in rmdijkstra.METHODS if m != "geodesic"]
BOUNDS = (-1.0, 11.0, -1.0, 11.0)


# ---------------------------------------------------------------- exact cases


def test_flat_surface_path_is_the_plane_distance():
    result = plan(TiltedPlane(0, 0), (0, 0), (10, 10), bounds=BOUNDS, samples=300, rng=0)
    np.testing.assert_array_equal(result.vertices, [[0, 0], [10, 10]])
    assert result.length == pytest.approx(np.sqrt(200), rel=1e-15)
    assert result.graph_cost == pytest.approx(np.sqrt(200), rel=1e-15)


@pytest.mark.parametrize("a, b", [(0.5, -0.2), (-1.0, 2.0), (3.0, 0.0)])
def test_tilted_plane_path_is_the_straight_segment(a, b):
    start, goal = (-0.5, 2.0), (10.0, 9.0)
    result = plan(TiltedPlane(a, b), start, goal, bounds=BOUNDS, samples=400, rng=1)
    expected = tilted_length(a, b, start, goal)
    np.testing.assert_array_equal(result.vertices, [start, goal])
    assert result.length == pytest.approx(expected, rel=1e-14)
    assert result.graph_cost == pytest.approx(expected, rel=1e-14)


def test_one_peak_length_lies_between_the_geodesic_and_the_bound():
    # The true geodesic is about 15.148 (issue 2); RM-Dijkstra's polyline is longer, but not by much.
    s = scenario("one-peak")
    for seed in range(5):
        result = s.plan(rng=seed)
        assert 15.147 < result.length < 15.35, seed


# ---------------------------------------------------------------- invariants


def test_swapping_start_and_goal_gives_the_same_length():
    s = scenario("three-peaks")
    points = np.random.default_rng(4).uniform(-1, 11, (300, 2))
    forward = plan(s.surface, s.start, s.goal, bounds=s.bounds, points=points)
    backward = plan(s.surface, s.goal, s.start, bounds=s.bounds, points=points)
    assert backward.graph_cost == pytest.approx(forward.graph_cost, rel=1e-13)
    assert backward.length == pytest.approx(forward.length, rel=1e-13)


def test_same_seed_same_result_and_other_seed_other_samples(one_peak):
    a, b, c = one_peak.plan(rng=7), one_peak.plan(rng=7), one_peak.plan(rng=8)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    assert a.length == b.length and a.graph_cost == b.graph_cost and a.seed == 7
    assert not np.array_equal(a.points, c.points)
    generator = np.random.default_rng(7)
    np.testing.assert_array_equal(one_peak.plan(rng=generator).points, a.points)


@pytest.mark.parametrize("method", GRAPH_METHODS)
def test_length_is_at_least_the_plane_distance_and_independent_of_the_search(method, one_peak):
    result = one_peak.plan(method, rng=3, samples=200)
    assert result.length >= np.hypot(10, 10)
    assert result.length >= result.plane_length
    assert result.length == polyline_length(one_peak.surface, result.vertices)
    np.testing.assert_array_equal(result.vertices[[0, -1]], [[0, 0], [10, 10]])
    np.testing.assert_array_equal(result.nodes[result.path_nodes], result.vertices)


def test_graph_cost_is_the_sum_of_the_quadrature_weights(one_peak):
    # Order 5 is 1.5e-6 off the measured length on this path: the planner says so.
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="differ by 1.5e-06 relative, Gauss-Legendre order 5"):
        result = one_peak.plan(rng=2, quadrature=5)
    weights = segment_lengths(one_peak.surface, result.vertices[:-1], result.vertices[1:], quadrature=5)
    assert result.graph_cost == pytest.approx(weights.sum(), rel=1e-14)
    assert result.options["quadrature"] == 5


def test_curve_is_the_lift_of_the_polyline(one_peak):
    result = one_peak.plan(rng=0, curve_points=20)
    assert result.curve.shape == ((len(result.vertices) - 1) * 20 + 1, 3)
    np.testing.assert_array_equal(result.curve[::20, :2], result.vertices)
    np.testing.assert_array_equal(result.curve[:, 2], one_peak.surface.height(result.curve[:, 0], result.curve[:, 1]))


def test_a_duck_typed_surface_gives_the_packages_result(one_peak):
    ours = one_peak.plan(rng=5)
    duck = plan(DuckPeak(), one_peak.start, one_peak.goal, bounds=one_peak.bounds, samples=500, rng=5)
    np.testing.assert_array_equal(duck.path_nodes, ours.path_nodes)
    assert duck.length == pytest.approx(ours.length, rel=1e-13)


def test_expression_and_callable_surfaces_are_accepted(one_peak):
    by_expression = plan(one_peak.expression, (0, 0), (10, 10), bounds=BOUNDS, samples=100, rng=0)
    by_callable = plan(
        lambda x, y: 6 * np.exp(-((x - 5) ** 2 + (y - 6) ** 2) / 5), (0, 0), (10, 10), bounds=BOUNDS, samples=100, rng=0
    )
    assert by_expression.length == pytest.approx(by_callable.length, rel=1e-9)


# ---------------------------------------------------------------- agreement across methods


@pytest.mark.parametrize("name", rmdijkstra.SCENARIOS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pruned_search_equals_the_full_complete_graph(name, seed):
    s = scenario(name)
    pruned = s.plan(rng=seed, samples=250)
    full = s.plan(rng=seed, samples=250, prune=False)
    assert pruned.graph_cost == full.graph_cost
    assert pruned.diagnostics["edges"] < full.diagnostics["edges"] == 252 * 251 // 2


@pytest.mark.parametrize("name", rmdijkstra.SCENARIOS)
@pytest.mark.parametrize("seed", [0, 1])
def test_astar_and_dijkstra_baselines_agree(name, seed):
    s = scenario(name)
    d, a = s.plan("dijkstra", rng=seed), s.plan("astar", rng=seed)
    assert a.graph_cost == pytest.approx(d.graph_cost, rel=1e-13)
    assert a.diagnostics["expanded"] < len(a.nodes)  # the heuristic saved work
    # The baselines weigh 3-D chords, which are shorter than the surface length.
    assert d.graph_cost < d.length


def test_rm_dijkstra_beats_the_baselines_on_the_same_samples():
    s = scenario("four-peaks")
    rm, baseline = s.plan(rng=0), s.plan("dijkstra", rng=0)
    np.testing.assert_array_equal(rm.points, baseline.points)
    assert rm.length < baseline.length


def test_chord_weights_on_a_complete_graph_take_the_straight_chord(one_peak):
    """Why the baselines refuse the complete graph: with every pair joined, the chord s-g wins."""
    from rmdijkstra.costs import ChordCost
    from rmdijkstra.roadmap.graphs import complete_pairs, symmetric_graph
    from rmdijkstra.search import dijkstra

    nodes = one_peak.plan(rng=0, samples=100).nodes  # the samples, then start and goal
    i, j = complete_pairs(len(nodes))
    graph = symmetric_graph(len(nodes), i, j, ChordCost(one_peak.surface).weigh(nodes[i], nodes[j]))
    start, goal = len(nodes) - 2, len(nodes) - 1
    _cost, path = dijkstra(graph, start, goal)
    assert path.tolist() == [start, goal]
    with pytest.raises(ValueError, match="straight chord from start to goal through the terrain"):
        one_peak.plan("dijkstra", graph="complete", rng=0)


def random_graph(n, density, seed):
    rng = np.random.default_rng(seed)
    points = rng.uniform(0, 10, (n, 2))
    mask = np.triu(rng.random((n, n)) < density, 1)
    i, j = np.nonzero(mask)
    weights = np.hypot(*(points[i] - points[j]).T) * rng.uniform(1.0, 2.0, len(i))
    return points, symmetric_graph(n, i, j, weights)


@given(n=st.integers(2, 40), density=st.floats(0.05, 1.0), seed=st.integers(0, 10**6))
def test_astar_equals_csgraph_dijkstra_on_random_graphs(n, density, seed):
    points, graph = random_graph(n, density, seed)
    expected = csgraph_dijkstra(graph, directed=True, indices=0)[n - 1]
    heuristic = np.hypot(*(points - points[n - 1]).T)  # consistent: weights >= plane distance
    cost, path, _ = astar(graph, 0, n - 1, heuristic)
    if np.isinf(expected):
        assert path is None and np.isinf(cost)
    else:
        assert cost == pytest.approx(expected, rel=1e-12)
        dense = graph.toarray()
        assert sum(dense[u, v] for u, v in itertools.pairwise(path)) == pytest.approx(cost, rel=1e-12)


@given(n=st.integers(2, 40), seed=st.integers(0, 10**6), factor=st.floats(1.0, 1.5))
def test_lazy_complete_search_equals_dijkstra_on_the_full_graph(n, seed, factor):
    rng = np.random.default_rng(seed)
    points = rng.uniform(0, 10, (n, 2))
    direction = rng.normal(size=2)

    class BumpyCost(SegmentCost):
        """Weights >= the plane distance, symmetric in the end points: |b - a| (2 + sin(w . (a + b)))."""

        def weigh(self, a, b):
            return np.hypot(*(b - a).T) * (2.0 + np.sin((a + b) @ direction))

    i, j = np.triu_indices(n, 1)
    full = symmetric_graph(n, i, j, BumpyCost().weigh(points[i], points[j]))
    expected = csgraph_dijkstra(full, directed=True, indices=0)[n - 1]
    # Any real path's cost is a valid upper bound, e.g. the direct edge times a factor >= 1.
    upper = BumpyCost().weigh(points[[0]], points[[n - 1]])[0] * factor
    cost, path, _weighed = astar_complete(CompleteWeigher(points, BumpyCost()), 0, n - 1, upper)
    assert cost == pytest.approx(expected, rel=1e-12)
    # The path is real: its edges' weights add up to the cost, from node 0 to node n - 1.
    assert path[0] == 0 and path[-1] == n - 1
    assert BumpyCost().weigh(points[path[:-1]], points[path[1:]]).sum() == pytest.approx(cost, rel=1e-12)


# ---------------------------------------------------------------- edge cases


def test_zero_samples_is_the_straight_segment(one_peak):
    for method in GRAPH_METHODS:
        result = one_peak.plan(method, samples=0)
        np.testing.assert_array_equal(result.vertices, [[0, 0], [10, 10]])
        assert result.length == pytest.approx(polyline_length(one_peak.surface, [[0, 0], [10, 10]]), rel=1e-15)
        assert result.samples == 0


@pytest.mark.parametrize("method", GRAPH_METHODS)
def test_start_equal_to_goal_is_a_zero_length_path(method):
    result = plan(DuckPeak(), (3, 4), (3, 4), method=method, bounds=BOUNDS, samples=50, rng=0)
    assert result.length == 0.0 and result.graph_cost == 0.0
    np.testing.assert_array_equal(result.vertices, [[3, 4]])


def test_user_points_are_used_as_given():
    points = np.array([[5.0, 0.0], [10.0, 5.0]])
    result = plan(TiltedPlane(0, 0), (0, 0), (10, 10), points=points)
    np.testing.assert_array_equal(result.points, points)
    np.testing.assert_array_equal(result.nodes, [[5, 0], [10, 5], [0, 0], [10, 10]])  # points, start, goal
    assert result.bounds is None and result.seed is None


def test_disconnected_knn_graph_raises_no_path_error():
    cluster = np.random.default_rng(0).uniform(0, 1, (20, 2))
    points = np.vstack([cluster, cluster + 50])
    with pytest.raises(NoPathError, match=r"no path from start \(0.0, 0.0\) to goal \(51.0, 51.0\).*raise k"):
        plan(TiltedPlane(0, 0), (0, 0), (51, 51), method="dijkstra", points=points, k=2)


def test_complete_graph_over_the_memory_budget_is_refused(one_peak):
    with pytest.raises(GraphTooLargeError, match=r"125,751 edges.*over memory_budget = 977 KiB.*fewer samples"):
        one_peak.plan(prune=False, memory_budget=1e6)


# ---------------------------------------------------------------- bad input


class BadHeight:
    def height(self, x, y):
        return np.zeros(len(np.ravel(x)) + 1)

    def gradient(self, x, y):
        return np.zeros_like(x), np.zeros_like(y)


class NanGradient(DuckPeak):
    def gradient(self, x, y):
        gx, gy = super().gradient(x, y)
        return np.where(x > 5, np.nan, gx), gy


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"start": (np.nan, 0)}, ValueError, r"start must be finite, got \(nan, 0.0\)"),
        ({"goal": (10, np.inf)}, ValueError, r"goal must be finite, got \(10.0, inf\)"),
        ({"start": (0, 0, 0)}, ValueError, "start must be a point"),
        ({"start": (-2, 0)}, ValueError, r"start \(-2.0, 0.0\) is outside the bounds x in \[-1, 11\]"),
        ({"goal": (10, 12)}, ValueError, r"goal \(10.0, 12.0\) is outside the bounds"),
        ({"samples": -1}, ValueError, "samples must be an integer >= 0, got -1"),
        ({"samples": 2.5}, ValueError, "samples must be an integer >= 0, got 2.5"),
        ({"samples": True}, ValueError, "samples must be an integer >= 0, got True"),
        ({"bounds": (5, 1, 0, 1)}, ValueError, "bounds needs xmin < xmax, got xmin=5, xmax=1"),
        ({"bounds": (0, 11, 3, 3), "start": (0, 3), "goal": (10, 3)}, ValueError, "ymin < ymax"),
        ({"bounds": (0, np.nan, 0, 1)}, ValueError, "bounds must be finite"),
        ({"bounds": (0, 1)}, ValueError, r"bounds must be \(xmin, xmax, ymin, ymax\)"),
        ({"bounds": None, "samples": 10}, ValueError, "bounds is required to draw 10 random samples"),
        (
            {"samples": None, "rng": None, "points": np.zeros((4, 3))},
            ValueError,
            r"points must be an \(n, 2\) array, got an array of shape \(4, 3\)",
        ),
        (
            {"samples": None, "rng": None, "points": [[1, 1], [20, 1]]},
            ValueError,
            r"points \(20.0, 1.0\) \(row 1\) is outside the bounds",
        ),
        (
            {"samples": None, "rng": None, "points": [[1, np.nan]]},
            ValueError,
            r"points must be finite, got \(1.0, nan\) in row 0",
        ),
        ({"points": [[1, 1]], "rng": None}, ValueError, "give samples or points, not both"),
        ({"samples": None, "points": [[1, 1]]}, ValueError, "rng=0 is not used with your own points"),
        ({"method": "bfs"}, ValueError, "unknown method 'bfs'; valid: 'rm-dijkstra', 'rm-astar', 'dijkstra', 'astar'"),
        ({"quadrature": 0}, ValueError, "quadrature must be an integer >= 1, got 0"),
        ({"k": 5}, ValueError, "k=5 does not apply to graph 'complete'; only to knn"),
        ({"method": "astar", "quadrature": 4}, ValueError, "quadrature=4 does not apply to method 'astar'"),
        ({"method": "dijkstra", "k": 0}, ValueError, "k must be an integer >= 1, got 0"),
        ({"method": "dijkstra", "k": 30}, ValueError, "k must be less than the number of samples, 20, got 30"),
        (
            {"samples": None, "rng": None, "points": [[1, 1]], "sampler": "halton"},
            ValueError,
            "sampler=.halton. is not used with your own points",
        ),
        ({"memory_budget": -5}, ValueError, "memory_budget must be a finite number > 0, got -5"),
        ({"prune": "yes"}, TypeError, "prune must be True or False, got 'yes'"),
        ({"samples": "10"}, TypeError, "samples must be an integer >= 0, got '10'"),
        ({"memory_budget": "1G"}, TypeError, "memory_budget must be a number > 0, got '1G'"),
        ({"start": "0,0"}, TypeError, "start must be a point"),
        ({"method": 3}, TypeError, "method must be a name, one of 'rm-dijkstra'"),
        ({"rng": "seed"}, TypeError, "rng must be a numpy Generator, an int seed or None, got str"),
        ({"rng": -1}, ValueError, "rng seed must be >= 0, got -1"),
        (
            {"surface": BadHeight()},
            SurfaceError,
            r"height\(x, y\) returned an array of shape \(21,\) for inputs of shape \(20,\)",
        ),
        ({"surface": NanGradient()}, SurfaceError, "non-finite"),
        ({"surface": "x +"}, ValueError, "invalid surface expression 'x \\+'"),
        ({"surface": 3}, TypeError, "surface must have height"),
    ],
)
def test_bad_input_is_named(kwargs, error, match):
    arguments = {"surface": DuckPeak(), "start": (0, 0), "goal": (10, 10), "bounds": BOUNDS, "samples": 20, "rng": 0}
    arguments.update(kwargs)
    with pytest.raises(error, match=match):
        plan(arguments.pop("surface"), arguments.pop("start"), arguments.pop("goal"), **arguments)


# ---------------------------------------------------------------- found in review


def test_astar_keeps_zero_weight_edges_between_coincident_points(one_peak):
    rng = np.random.default_rng(51)
    points = rng.uniform(-1, 11, (15, 2))
    points = np.vstack([points, points, points[:5]])
    rng.shuffle(points)
    d = plan(one_peak.surface, (0, 0), (10, 10), method="dijkstra", points=points, k=4)
    a = plan(one_peak.surface, (0, 0), (10, 10), method="astar", points=points, k=4)
    assert a.graph_cost == pytest.approx(d.graph_cost, rel=1e-13)
    # The minimal case: 0 -1- 1 -0- 2 -1- 3, where the middle edge joins coincident nodes.
    graph = sp.csr_array((np.array([1.0, 0.0, 1.0]), (np.array([0, 1, 2]), np.array([1, 2, 3]))), shape=(4, 4))
    assert astar(graph, 0, 3, np.zeros(4))[0] == 2.0


def test_pruned_equals_full_on_ties_of_a_flat_diagonal():
    """Many equal-cost paths: the pruned search must still find the float-exact optimum."""
    points = np.column_stack([np.linspace(0.05, 9.95, 200)] * 2)
    pruned = plan(TiltedPlane(0, 0), (0, 0), (10, 10), points=points)
    full = plan(TiltedPlane(0, 0), (0, 0), (10, 10), points=points, prune=False)
    assert pruned.graph_cost == full.graph_cost
    grid = np.stack(np.meshgrid(np.arange(21.0), np.arange(21.0)), -1).reshape(-1, 2) / 2
    for quadrature in (1, 3, 5, 16):
        kw = {"points": grid, "quadrature": quadrature}
        assert (
            plan(DuckPeak(), (0, 0), (10, 10), **kw).graph_cost
            == plan(DuckPeak(), (0, 0), (10, 10), prune=False, **kw).graph_cost
        )


class CountingSurface(DuckPeak):
    calls = 0

    def height(self, x, y):
        CountingSurface.calls += 1
        return super().height(x, y)


@pytest.mark.parametrize("method, kwargs", [("rm-dijkstra", {}), ("rm-dijkstra", {"prune": False}), ("astar", {})])
def test_memory_budget_is_checked_before_any_work(method, kwargs):
    CountingSurface.calls = 0
    with pytest.raises(GraphTooLargeError, match="over memory_budget = 100 bytes"):
        plan(
            CountingSurface(),
            (0, 0),
            (10, 10),
            method=method,
            bounds=BOUNDS,
            samples=10**9,
            rng=0,
            memory_budget=100,
            **kwargs,
        )
    assert CountingSurface.calls == 0


def test_a_user_gradient_returning_three_arrays_is_a_surface_error():
    surface = rmdijkstra.FunctionSurface(lambda x, y: x, lambda x, y: (x, y, x))
    with pytest.raises(SurfaceError, match="must return the pair"):
        plan(surface, (0, 0), (10, 10), bounds=BOUNDS, samples=5, rng=0)


def test_options_are_recorded_even_for_a_zero_length_path():
    result = plan(DuckPeak(), (1, 1), (1, 1), bounds=BOUNDS, samples=5, rng=0, quadrature=7)
    assert result.options["quadrature"] == 7 and result.options["prune"] is True and result.diagnostics["edges"] == 0


def test_quadrature_order_is_capped():
    with pytest.raises(ValueError, match="quadrature must be at most 256, got 100000"):
        plan(DuckPeak(), (0, 0), (10, 10), bounds=BOUNDS, samples=5, rng=0, quadrature=100000)


def test_the_full_graph_is_weighed_when_the_planner_is_built_not_per_query(one_peak):
    """prune=False weighs all N(N - 1)/2 roadmap edges at construction; a query weighs only its 2N connections."""
    surface = CountingGradient()
    planner = rmdijkstra.Planner(surface, bounds=BOUNDS, samples=100, rng=0, prune=False, quadrature=4)
    built = CountingGradient.points
    assert built >= 100 * 99 // 2 * 4
    CountingGradient.points = 0
    result = planner.query((0, 0), (10, 10))
    # Connections: 2 x 100 edges + the direct one, 4 quadrature points each; then the path's length.
    # The rest is the path's accurate length, a few hundred points per segment at most.
    assert 2 * 100 * 4 <= CountingGradient.points < built / 10
    assert result.diagnostics["edges"] == 102 * 101 // 2


class CountingGradient(DuckPeak):
    """Counts the points at which the gradient is evaluated."""

    points = 0

    def gradient(self, x, y):
        CountingGradient.points += np.size(x)
        return super().gradient(x, y)


# ---------------------------------------------------------------- singular points on lattices

SINGULAR_BOUNDS = (0.0, 10.0, 0.0, 10.0)
SINGULAR_START, SINGULAR_GOAL = (1.0, 1.0), (9.0, 8.0)


def cone_length(p, q, apex=(5.0, 5.0)):
    """The geodesic on the cone z = |(x, y) - apex|: unrolled, a sector of angle 2 pi / sqrt(2), radii sqrt(2) r."""
    u, v = np.subtract(p, apex), np.subtract(q, apex)
    turn = abs(np.arctan2(u[1], u[0]) - np.arctan2(v[1], v[0]))
    turn = min(turn, 2 * np.pi - turn) / np.sqrt(2)  # below pi here: the unrolled chord
    r, s = np.sqrt(2) * np.hypot(*u), np.sqrt(2) * np.hypot(*v)
    return float(np.sqrt(r * r + s * s - 2 * r * s * np.cos(turn)))


def root_length(p, q):
    """The geodesic on z = sqrt(x), developable: unrolled along x,
    s(x) = sqrt(x (x + 1/4)) + log(sqrt(x) + sqrt(x + 1/4)) / 4."""
    s = lambda x: np.sqrt(x * (x + 0.25)) + 0.25 * np.log(np.sqrt(x) + np.sqrt(x + 0.25))  # noqa: E731
    return float(np.hypot(s(q[0]) - s(p[0]), q[1] - p[1]))


SINGULAR = [("hypot(x-5,y-5)", cone_length, 1), ("sqrt(x)", root_length, 33)]  # nodes dropped at resolution 33


@pytest.mark.parametrize("expression, exact, dropped", SINGULAR, ids=["cone apex on a node", "sqrt on the bounds"])
@pytest.mark.parametrize("method", GRAPH_METHODS)
def test_a_lattice_drops_the_nodes_and_edges_where_the_surface_is_singular(expression, exact, dropped, method):
    result = plan(expression, SINGULAR_START, SINGULAR_GOAL, bounds=SINGULAR_BOUNDS, method=method, graph="lattice")
    truth = exact(SINGULAR_START, SINGULAR_GOAL)
    assert truth * (1 - 1e-12) < result.length < 1.02 * truth  # a lattice path, a little longer than the geodesic
    assert result.diagnostics["dropped_nodes"] == dropped
    # Exactly the dropped nodes' edges (the edges between the others miss the singular points).
    from rmdijkstra.roadmap.graphs import lattice_pairs, lattice_points

    grid = lattice_points(SINGULAR_BOUNDS, 33)
    singular = (grid[:, 0] == 0) if expression == "sqrt(x)" else np.all(grid == 5.0, axis=1)
    i, j = lattice_pairs(33, 16)
    assert result.diagnostics["dropped_edges"] == np.count_nonzero(singular[i] | singular[j])
    if method.startswith("rm-"):
        assert result.graph_cost == pytest.approx(result.length, rel=1e-8)
    # The path keeps off the singular points: none is a vertex.
    assert not np.any(np.all(result.vertices[:, None, :] == grid[singular][None], axis=2))


def test_singular_lattice_nodes_are_unreachable_from_queries_and_fields():
    planner = rmdijkstra.Planner("hypot(x-5,y-5)", bounds=SINGULAR_BOUNDS, graph="lattice", resolution=33)
    apex = int(np.flatnonzero(np.all(planner.points == (5.0, 5.0), axis=1))[0])
    assert planner.roadmap.dropped[apex] and planner.roadmap.dropped_nodes == 1
    assert planner.roadmap.adjacency[[apex]].nnz == 0  # no edges
    near = planner.roadmap.connect(np.array([[5.1, 5.1]]))
    assert apex not in near.node and np.all(np.isfinite(near.weight))
    field = planner.distances(SINGULAR_START)
    assert np.isinf(field.values[apex]) and np.isfinite(np.delete(field.values, apex)).all()
    assert field(SINGULAR_GOAL) == planner.query(SINGULAR_START, SINGULAR_GOAL).graph_cost


def test_the_geodesics_lattices_drop_singular_points_too():
    for expression, exact, _ in SINGULAR:
        planner = rmdijkstra.Planner(expression, bounds=SINGULAR_BOUNDS, method="geodesic")
        assert planner._lattice_at(25).dropped_nodes == (1 if expression.startswith("hypot") else 25)
        result = planner.query(SINGULAR_START, SINGULAR_GOAL)
        assert result.length == pytest.approx(exact(SINGULAR_START, SINGULAR_GOAL), rel=1e-9)


@pytest.mark.parametrize(
    "expression, match",
    [
        (
            "sqrt(x - 5)",
            r"height\(x, y\) returned a non-finite value, nan, at \(x, y\) = \(0.3125, 0.3125\), and at the "
            r"lattice node next to it, \(0.625, 0.3125\): the surface is not finite on a curve or a region",
        ),
        (
            "1/(x - 5)",
            r"height\(x, y\) returned a non-finite value, inf, at \(x, y\) = \(5, 0.3125\), and at the lattice "
            r"node next to it, \(5, 0.625\)",
        ),  # a pole across the workspace: no edge may jump it
        (
            "log(x - 0.001)",
            r"non-finite value, nan, at \(x, y\) = \(0, 0\), and next to it too: the surface is not "
            r"finite on a region",
        ),
    ],
)
def test_a_surface_singular_on_a_curve_or_region_inside_is_still_an_error_naming_the_node(expression, match):
    with pytest.raises(SurfaceError, match=match):
        plan(expression, (6, 1), (9, 8), bounds=SINGULAR_BOUNDS, graph="lattice")


# ---------------------------------------------------------------- thin walls: the warning and adaptive quadrature

WALL = "50*exp(-((x-5)/0.1)**2)*(1-exp(-((y-5)/0.5)**2))"  # a wall along x = 5 with a gap at y = 5
WALL_PROBLEM = dict(bounds=(0, 10, 0, 10), samples=500, rng=0)


def test_a_path_whose_graph_cost_misstates_its_length_warns_and_names_the_remedy():
    with pytest.warns(rmdijkstra.RMDijkstraWarning) as caught:
        jumped = plan(WALL, (1, 1), (9, 1), **WALL_PROBLEM)
    assert jumped.graph_cost == pytest.approx(8.0, rel=1e-6) and jumped.length > 100  # the edge stepped over it
    (warning,) = [w for w in caught if "graph cost" in str(w.message)]
    assert str(warning.message) == (
        f"rm-dijkstra: the path's graph cost, {jumped.graph_cost:.10g}, and its measured length, {jumped.length:.10g}, "
        f"differ by {abs(jumped.graph_cost - jumped.length) / jumped.length:.2g} relative, Gauss-Legendre order 16 "
        "misjudges some of its edges (it sees the surface only at its nodes, and steps over a feature between them, "
        "such as a thin wall), so the path may be far from the shortest; use quadrature='adaptive' to weigh each "
        "edge to a tolerance"
    )
    assert warning.filename == __file__  # the caller's line


def test_adaptive_quadrature_weighs_the_wall_and_goes_around_it():
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        around = plan(WALL, (1, 1), (9, 1), quadrature="adaptive", **WALL_PROBLEM)
    assert not [w for w in caught if "graph cost" in str(w.message)]
    assert around.options["quadrature"] == "adaptive"
    assert around.graph_cost == pytest.approx(around.length, rel=1e-6)
    # Through the gap at (5, 5): at least the two plane legs (1, 1) -> (5, 5) -> (9, 1), and not much more.
    assert 2 * np.hypot(4, 4) < around.length < 12
    x, y = around.vertices.T
    crossing = np.flatnonzero(np.diff(np.sign(x - 5)))[0]
    t = (5 - x[crossing]) / (x[crossing + 1] - x[crossing])
    assert abs(y[crossing] + t * (y[crossing + 1] - y[crossing]) - 5) < 0.5


def test_adaptive_edge_weights_are_accurate_exact_per_edge_and_bound_below_by_the_plane():
    from scipy.integrate import quad

    from rmdijkstra.metric import ADAPTIVE_RTOL, adaptive_lengths

    wall = rmdijkstra.ExpressionSurface(WALL)
    a = np.array([[1.0, 1.0], [4.0, 2.0], [1.0, 4.9], [2.0, 2.0], [3.0, 7.0]])
    b = np.array([[9.0, 1.0], [6.0, 3.0], [9.0, 5.05], [3.0, 3.0], [3.0, 7.0]])  # the last one a point
    weights = segment_lengths(wall, a, b, quadrature="adaptive")
    for p, q, w in zip(a, b, weights):
        d = q - p
        integrand = lambda t: np.sqrt(d @ d + (np.dot(wall.gradient(*(p + t * d)), d)) ** 2)  # noqa: E731, B023 - quad calls it within this iteration
        breaks = [(5 - p[0]) / d[0]] if d[0] and 0 < (5 - p[0]) / d[0] < 1 else None
        exact = quad(integrand, 0, 1, points=breaks, limit=500, epsabs=0, epsrel=1e-13)[0]
        assert w == pytest.approx(exact, rel=10 * ADAPTIVE_RTOL, abs=1e-300)
    assert weights[0] > 100  # the wall that order 16 steps over
    assert segment_lengths(wall, a[:1], b[:1])[0] == pytest.approx(8.0, rel=1e-6)
    # A segment's weight is its own, to the last bit, whatever it is weighed with.
    alone = np.array([adaptive_lengths(wall, a[i : i + 1], b[i : i + 1])[0] for i in range(len(a))])
    np.testing.assert_array_equal(weights, alone)
    assert np.all(weights >= np.hypot(*(b - a).T) * (1 - 1e-12))


def test_adaptive_quadrature_on_every_surface_length_method_and_graph():
    pruned = plan(DuckPeak(), (0, 0), (10, 10), bounds=BOUNDS, samples=60, rng=2, quadrature="adaptive")
    full = plan(DuckPeak(), (0, 0), (10, 10), bounds=BOUNDS, samples=60, rng=2, quadrature="adaptive", prune=False)
    assert pruned.graph_cost == full.graph_cost  # the lazy search is exact with adaptive weights too
    for method, graph in (("rm-astar", "knn"), ("rm-dijkstra", "lattice"), ("rm-dijkstra", "radius")):
        kw = {} if graph == "lattice" else {"samples": 200, "rng": 0}
        result = plan(
            DuckPeak(), (0, 0), (10, 10), bounds=BOUNDS, method=method, graph=graph, quadrature="adaptive", **kw
        )
        assert result.graph_cost == pytest.approx(result.length, rel=1e-8)


@pytest.mark.parametrize(
    "value, error, match",
    [
        (
            "adaptve",
            rmdijkstra.InvalidValueError,
            r"^quadrature must be a Gauss-Legendre order from 1 to 256 or 'adaptive', got 'adaptve'$",
        ),
        ("16", rmdijkstra.InvalidValueError, r"^quadrature must be a Gauss-Legendre order .* got '16'$"),
        (2.5, rmdijkstra.InvalidValueError, r"^quadrature must be an integer >= 1, got 2.5$"),
    ],
)
def test_bad_quadrature_values_are_named(value, error, match):
    with pytest.raises(error, match=match):
        plan(DuckPeak(), (0, 0), (10, 10), bounds=BOUNDS, samples=10, rng=0, quadrature=value)
    with pytest.raises(rmdijkstra.InvalidValueError, match="quadrature='adaptive' does not apply to method 'dijkstra'"):
        plan(DuckPeak(), (0, 0), (10, 10), bounds=BOUNDS, samples=10, rng=0, method="dijkstra", quadrature="adaptive")
