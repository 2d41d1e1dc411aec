"""Planner: one roadmap, many queries; distance fields; pickling; two threads; closed-form and real-world scales."""

import pickle
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

import rmdijkstra
from rmdijkstra import DistanceField, GraphTooLargeError, InvalidValueError, NoPathError, Planner, plan
from support import DuckPeak, TiltedPlane, tilted_length

BOUNDS = (-1.0, 11.0, -1.0, 11.0)
PAIRS = [((0.0, 0.0), (10.0, 10.0)), ((10.0, 0.0), (0.5, 9.5)), ((2.0, 8.0), (9.0, 3.0))]
GRAPH_OPTIONS = {
    "complete": {"samples": 150, "rng": 0},
    "complete, unpruned": {"samples": 150, "rng": 0, "prune": False},
    "knn": {"graph": "knn", "samples": 600, "rng": 1},
    "radius": {"graph": "radius", "samples": 600, "rng": 2},
    "lattice": {"graph": "lattice", "resolution": 21},
}


class Cliff:
    """A developable surface z = A tanh((a x + b y - c) / w) with (a, b) a unit vector: a smooth cliff.

    Unrolled along u = a x + b y its geodesics are straight lines in (s(u), v),
    s the profile's arc length, so every geodesic length is known in closed form.
    """

    def __init__(self, amplitude=2.0, width=1.5, direction=(0.6, 0.8), centre=7.0):
        self.A, self.w, self.c = amplitude, width, centre
        self.a, self.b = direction

    def _slope(self, u):
        return self.A / self.w / np.cosh((u - self.c) / self.w) ** 2

    def height(self, x, y):
        return self.A * np.tanh((self.a * x + self.b * y - self.c) / self.w)

    def gradient(self, x, y):
        slope = self._slope(self.a * x + self.b * y)
        return self.a * slope, self.b * slope

    def geodesic_length(self, p, q):
        """The exact geodesic length from p to q, by the unrolling (scipy's quad for the profile's arc length)."""
        u0, u1 = (self.a * p[0] + self.b * p[1]), (self.a * q[0] + self.b * q[1])
        v0, v1 = (-self.b * p[0] + self.a * p[1]), (-self.b * q[0] + self.a * q[1])
        arc = quad(lambda u: np.sqrt(1.0 + self._slope(u) ** 2), u0, u1, epsabs=0, epsrel=1e-13, limit=200)[0]
        return float(np.hypot(arc, v1 - v0))


# ---------------------------------------------------------------- one roadmap, many queries


@pytest.mark.parametrize("name", list(GRAPH_OPTIONS))
def test_a_query_equals_plan_on_the_planners_points(name):
    options = dict(GRAPH_OPTIONS[name])
    planner = Planner(DuckPeak(), bounds=BOUNDS, **options)
    if options.get("graph") != "lattice":
        options.pop("rng"), options.pop("samples")
        options["points"] = planner.points
    for start, goal in PAIRS:
        query = planner.query(start, goal)
        once = plan(DuckPeak(), start, goal, bounds=BOUNDS, **options)
        assert query.graph_cost == once.graph_cost  # the same floats
        np.testing.assert_array_equal(query.vertices, once.vertices)
        assert query.length == once.length


def test_the_complete_graph_reuses_the_edges_weighed_by_earlier_queries():
    surface = CountingPeak()
    planner = Planner(surface, bounds=BOUNDS, samples=300, rng=3)
    CountingPeak.points = 0
    first = planner.query((0, 0), (10, 10))
    cold = CountingPeak.points
    CountingPeak.points = 0
    again = planner.query((0, 0), (10, 10))
    warm = CountingPeak.points
    assert again.graph_cost == first.graph_cost
    np.testing.assert_array_equal(again.path_nodes, first.path_nodes)
    # Only the edges to the two query points (and the path's length) are weighed again.
    assert warm < cold / 3
    fresh = Planner(DuckPeak(), bounds=BOUNDS, samples=300, rng=3).query((0, 0), (10, 10))
    assert fresh.graph_cost == first.graph_cost


class CountingPeak(DuckPeak):
    points = 0

    def gradient(self, x, y):
        CountingPeak.points += np.size(x)
        return super().gradient(x, y)


def test_query_many_answers_in_order_and_checks_every_pair_first():
    planner = Planner(DuckPeak(), bounds=BOUNDS, graph="knn", samples=400, rng=0)
    results = planner.query_many(PAIRS)
    for (start, goal), result in zip(PAIRS, results):
        assert result.graph_cost == planner.query(start, goal).graph_cost
        np.testing.assert_array_equal(result.start, start)
    CountingPeak.points = 0
    counting = Planner(CountingPeak(), bounds=BOUNDS, graph="knn", samples=50, rng=0)
    before = CountingPeak.points
    with pytest.raises(InvalidValueError, match=r"pairs\[1\] goal \(20.0, 0.0\) is outside the bounds") as caught:
        counting.query_many([PAIRS[0], ((0, 0), (20, 0)), ((0, 0), (30, 0))])
    # Every pair is checked before the first search: the bad ones are never searched, the good one is kept.
    searched = CountingPeak.points - before
    CountingPeak.points = 0
    alone = counting.query(*PAIRS[0])
    assert searched == CountingPeak.points
    assert caught.value.results[0].graph_cost == alone.graph_cost
    assert [type(r).__name__ for r in caught.value.results[1:]] == ["InvalidValueError"] * 2
    with pytest.raises(InvalidValueError, match=r"pairs must be a \(q, 2, 2\) array.*shape \(3, 2\)"):
        planner.query_many([(0, 0), (1, 1), (2, 2)])


def test_query_many_can_give_none_for_a_disconnected_pair():
    cluster = np.random.default_rng(0).uniform(0, 1, (20, 2))
    planner = Planner(TiltedPlane(0, 0), graph="knn", k=2, points=np.vstack([cluster, cluster + 50]))
    pairs = [((0, 0), (1, 1)), ((0, 0), (51, 51)), ((50, 50), (51, 51))]
    results = planner.query_many(pairs, on_no_path="none")
    assert results[1] is None and results[0] is not None and results[2] is not None
    with pytest.raises(NoPathError, match="raise k or samples"):
        planner.query_many(pairs)
    with pytest.raises(InvalidValueError, match="unknown on_no_path 'skip'"):
        planner.query_many(pairs, on_no_path="skip")


def test_the_geodesic_keeps_its_lattices_for_later_queries():
    s = rmdijkstra.scenario("one-peak")
    planner = s.planner("geodesic")
    assert set(planner._lattices) == {25}
    first = planner.query(s.start, s.goal)
    again = planner.query(s.start, s.goal)
    assert again.length == first.length and again.error_estimate == first.error_estimate
    assert first.length == pytest.approx(15.1479716563, rel=1e-10)
    assert plan(s.surface, s.start, s.goal, method="geodesic", bounds=s.bounds).length == first.length


# ---------------------------------------------------------------- distance fields


@pytest.mark.parametrize("name", ["knn", "radius", "lattice", "complete"])
def test_a_field_at_a_goal_is_the_querys_graph_cost(name):
    planner = Planner(DuckPeak(), bounds=BOUNDS, **GRAPH_OPTIONS[name])
    for start, goal in PAIRS:
        field = planner.distances(start)
        assert field(goal) == planner.query(start, goal).graph_cost  # the same float
        route = field.path_to(goal)
        assert route.graph_cost == field(goal)
        np.testing.assert_array_equal(route.vertices[[0, -1]], [start, goal])
        assert route.length == rmdijkstra.polyline_length(DuckPeak(), route.vertices)
        assert route.length == pytest.approx(planner.query(start, goal).length, rel=1e-6)


def test_a_field_at_many_points_equals_one_query_each():
    planner = Planner(DuckPeak(), bounds=BOUNDS, graph="knn", samples=500, rng=4)
    field = planner.distances((0, 0))
    points = np.random.default_rng(5).uniform(-1, 11, (25, 2))
    values = field(points)
    assert values.shape == (25,)
    np.testing.assert_array_equal(values, [planner.query((0, 0), p).graph_cost for p in points])
    assert field((0.0, 0.0)) == 0.0 and field.values.min() > 0


def test_with_several_sources_the_nearest_wins():
    planner = Planner(DuckPeak(), bounds=BOUNDS, graph="knn", samples=500, rng=6)
    sources = np.array([[0.0, 0.0], [10.0, 0.0]])
    both = planner.distances(sources)
    one, other = planner.distances(sources[0]), planner.distances(sources[1])
    np.testing.assert_array_equal(both.values, np.minimum(one.values, other.values))
    np.testing.assert_array_equal(both.nearest, np.where(one.values <= other.values, 0, 1))
    route = both.path_to((9.0, 1.0))
    np.testing.assert_array_equal(route.start, sources[1])
    assert route.graph_cost == other((9.0, 1.0))


def test_a_field_on_a_tilted_plane_is_exact_on_the_complete_graph():
    """Every straight segment is a geodesic of a plane: the field is the closed form at every node."""
    a, b = 0.3, -0.2
    planner = Planner(TiltedPlane(a, b), bounds=BOUNDS, samples=80, rng=7)
    field = planner.distances((0.0, 0.0))
    exact = [tilted_length(a, b, (0.0, 0.0), p) for p in field.nodes]
    np.testing.assert_allclose(field.values, exact, rtol=1e-13)
    assert field((10.0, 10.0)) == pytest.approx(tilted_length(a, b, (0, 0), (10, 10)), rel=1e-13)


def test_a_field_on_a_developable_cliff_is_bounded_below_by_the_closed_form():
    """Graph paths lie on the surface, so no node is nearer than the geodesic; a fine lattice comes close."""
    cliff = Cliff()
    planner = Planner(cliff, bounds=(0, 12, 0, 12), graph="lattice", resolution=49, stencil=32)
    source = np.array([1.0, 1.0])
    field = planner.distances(source)
    picks = np.random.default_rng(8).choice(len(field.nodes), 40, replace=False)
    exact = np.array([cliff.geodesic_length(source, field.nodes[i]) for i in picks])
    ratio = field.values[picks] / exact
    assert np.all(ratio >= 1 - 1e-12)
    assert np.all(ratio[exact > 6] < 1.01) and np.median(ratio) < 1.004


def test_a_field_refuses_the_geodesic_and_a_complete_graph_over_the_budget():
    s = rmdijkstra.scenario("one-peak")
    with pytest.raises(InvalidValueError, match="distances\\(\\) needs a graph method"):
        s.planner("geodesic").distances(s.start)
    planner = s.planner(samples=2000, rng=0, memory_budget=50 * 2**20)
    with pytest.raises(GraphTooLargeError, match="one-to-all search needs the whole complete graph on 2,000 nodes"):
        planner.distances(s.start)
    assert planner.query(s.start, s.goal).length > 15.14  # the planner still answers queries


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda p: p.distances((np.nan, 0)), r"source must be finite"),
        (lambda p: p.distances((20, 0)), r"source \(20.0, 0.0\) is outside the bounds"),
        (lambda p: p.distances(np.zeros((0, 2))), r"source must hold at least one point"),
        (lambda p: p.distances((0, 0), targets=[[1, 1, 1]]), r"targets must be an \(n, 2\) array"),
        (lambda p: p.distances((0, 0))((30, 30)), r"point \(30.0, 30.0\) is outside the bounds"),
        (lambda p: p.distances((0, 0))([[1, 1], [1, np.inf]]), r"points must be finite, got \(1.0, inf\) in row 1"),
        (lambda p: p.query((0, 0, 0), (1, 1)), r"start must be a point"),
        (lambda p: p.query((0, 0), [1, np.nan]), r"goal must be finite"),
        (lambda p: p.distances([(0, 0), (1,)]), r"source must be a point \(x, y\) or an \(s, 2\) array"),
    ],
)
def test_bad_points_are_named(call, match):
    planner = Planner(DuckPeak(), bounds=BOUNDS, graph="knn", samples=50, rng=0)
    with pytest.raises(InvalidValueError, match=match):
        call(planner)


def test_targets_are_read_off_the_field():
    planner = Planner(DuckPeak(), bounds=BOUNDS, graph="radius", samples=400, rng=9)
    field = planner.distances((0, 0), targets=[[10, 10], [5, 5]])
    np.testing.assert_array_equal(field.target_values, field(np.array([[10.0, 10.0], [5.0, 5.0]])))


# ---------------------------------------------------------------- real-world scales


@pytest.mark.parametrize("origin, size", [((500_000.0, 4_200_000.0), 2000.0), ((0.0, 0.0), 1e-3)])
def test_utm_sized_and_tiny_workspaces(origin, size):
    """A tilted plane in metres at UTM coordinates, and a workspace a millimetre wide: exact straight paths."""
    x0, y0 = origin
    bounds = (x0, x0 + size, y0, y0 + size)
    a, b = 0.1, -0.05
    surface = TiltedPlane(a, b)
    start, goal = (x0 + 0.1 * size, y0 + 0.2 * size), (x0 + 0.9 * size, y0 + 0.7 * size)
    expected = tilted_length(a, b, np.subtract(start, origin), np.subtract(goal, origin))
    # The complete graph holds the straight segment itself: exact.
    complete = Planner(surface, bounds=bounds, samples=200, rng=0)
    result = complete.query(start, goal)
    np.testing.assert_array_equal(result.vertices, [start, goal])
    assert result.length == pytest.approx(expected, rel=1e-12)
    assert result.graph_cost == pytest.approx(expected, rel=1e-12)
    assert complete.distances(start)(goal) == result.graph_cost
    # A k-NN roadmap's path zigzags a little: never shorter than the segment, and close to it.
    knn = Planner(surface, bounds=bounds, graph="knn", samples=2000, rng=0)
    result = knn.query(start, goal)
    assert expected * (1 - 1e-12) <= result.length < 1.01 * expected
    assert knn.distances(start)(goal) == result.graph_cost


@settings(max_examples=25)
@given(scale=st.floats(1e-3, 1e5), seed=st.integers(0, 1000))
def test_scaling_the_terrain_scales_every_length(scale, seed):
    """x, y and z scaled by one factor: the same path, every cost scaled by it (the slope is unchanged)."""
    points = np.random.default_rng(seed).uniform(-1, 11, (120, 2))
    base = Planner(DuckPeak(), points=points).query((0, 0), (10, 10))
    scaled = Planner(ScaledPeak(scale), points=points * scale).query((0, 0), (10 * scale, 10 * scale))
    assert scaled.graph_cost == pytest.approx(scale * base.graph_cost, rel=1e-11)
    assert scaled.length == pytest.approx(scale * base.length, rel=1e-11)


class ScaledPeak:
    """DuckPeak with x, y and z scaled by ``c``: z_c(x, y) = c z(x / c, y / c), the same slopes."""

    def __init__(self, c):
        self.c, self.peak = c, DuckPeak()

    def height(self, x, y):
        return self.c * self.peak.height(x / self.c, y / self.c)

    def gradient(self, x, y):
        return self.peak.gradient(x / self.c, y / self.c)


# ---------------------------------------------------------------- pickling and threads


def test_results_planners_and_fields_pickle():
    s = rmdijkstra.scenario("one-peak")
    planner = s.planner(graph="knn", rng=0)
    result = planner.query(s.start, s.goal)
    field = planner.distances(s.start)
    again = pickle.loads(pickle.dumps(planner))
    assert again.query(s.start, s.goal).graph_cost == result.graph_cost
    copy = pickle.loads(pickle.dumps(result))
    assert copy.length == result.length and copy.surface is not None
    np.testing.assert_array_equal(copy.vertices, result.vertices)
    assert pickle.loads(pickle.dumps(field))(s.goal) == field(s.goal)


def test_a_result_on_a_lambda_surface_pickles_without_its_surface():
    result = plan(lambda x, y: 0.1 * x * y, (0, 0), (10, 10), bounds=BOUNDS, samples=50, rng=0)
    copy = pickle.loads(pickle.dumps(result))
    assert copy.surface is None and result.surface is not None
    assert copy.length == result.length and copy.options == result.options
    field = Planner(lambda x, y: 0.1 * x * y, bounds=BOUNDS, graph="knn", samples=50, rng=0).distances((0, 0))
    with pytest.raises(InvalidValueError, match="planner does not pickle"):
        pickle.dumps(field)


def _work():
    s = rmdijkstra.scenario("three-peaks")
    return [
        lambda: s.plan(rng=1).graph_cost,
        lambda: s.plan("geodesic").length,
        lambda: s.plan("astar", rng=2, sampler="sobol").graph_cost,
        lambda: s.plan("rm-astar", graph="lattice").graph_cost,
    ]


def test_two_threads_give_what_the_same_calls_give_one_after_the_other():
    sequential = [call() for call in _work()]
    with ThreadPoolExecutor(max_workers=2) as pool:
        threaded = list(pool.map(lambda call: call(), _work() + _work()))
    assert threaded == sequential + sequential


def test_two_threads_can_query_one_planner():
    planner = Planner(DuckPeak(), bounds=BOUNDS, samples=400, rng=5)
    reference = Planner(DuckPeak(), bounds=BOUNDS, samples=400, rng=5)
    pairs = [((0, 0), (10, 10)), ((10, 0), (0, 10)), ((0, 5), (10, 6)), ((3, 0), (7, 10))] * 2
    barrier = threading.Barrier(2)

    def half(offset):
        barrier.wait()
        return [planner.query(s, g).graph_cost for s, g in pairs[offset::2]]

    with ThreadPoolExecutor(max_workers=2) as pool:
        evens, odds = pool.map(half, (0, 1))
    expected = [reference.query(s, g).graph_cost for s, g in pairs]
    assert evens == expected[0::2] and odds == expected[1::2]


def test_planner_attributes_and_repr():
    planner = Planner(DuckPeak(), bounds=BOUNDS, graph="knn", samples=100, rng=0)
    assert planner.points.shape == (100, 2) and not planner.points.flags.writeable
    assert planner.options.k == rmdijkstra.roadmap.prm_k(102)
    assert repr(planner).startswith("Planner(method='rm-dijkstra', graph='knn', nodes=100")
    assert isinstance(planner.distances((0, 0)), DistanceField)


# ---------------------------------------------------------------- Hessians and non-square workspaces


def test_analytic_and_finite_difference_hessians_agree_with_the_closed_form():
    from rmdijkstra.surfaces.protocol import evaluate_hessian

    x, y = np.random.default_rng(3).uniform(0, 10, (2, 50))
    # DuckPeak z = 6 exp(-r^2 / 5), r^2 = (x - 5)^2 + (y - 6)^2:
    # z_xx = z (0.16 (x - 5)^2 - 0.4), z_xy = 0.16 z (x - 5)(y - 6).
    z = DuckPeak().height(x, y)
    exact = (z * (0.16 * (x - 5) ** 2 - 0.4), 0.16 * z * (x - 5) * (y - 6), z * (0.16 * (y - 6) ** 2 - 0.4))
    by_differences = evaluate_hessian(DuckPeak(), x, y)  # no hessian method: central differences of the gradient
    peaks = rmdijkstra.GaussianPeaks([6.0], [(5.0, 6.0)], np.sqrt(2.5))  # the same surface, analytic Hessian
    analytic = evaluate_hessian(peaks, x, y)
    for a, d, e in zip(analytic, by_differences, exact):
        np.testing.assert_allclose(a, e, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(d, e, rtol=0, atol=1e-7)


@pytest.mark.parametrize(
    "method, options",
    [
        ("rm-dijkstra", {"graph": "lattice", "resolution": 21}),
        ("geodesic", {}),
        ("rm-dijkstra", {"samples": 300, "rng": 0}),
    ],
)
def test_a_long_narrow_workspace(method, options):
    """Bounds 40 x 3: lattice cells are not square, and every node stays inside."""
    a, b = 0.2, -0.5
    bounds = (0.0, 40.0, -1.0, 2.0)
    planner = Planner(TiltedPlane(a, b), bounds=bounds, method=method, **options)
    assert np.all((planner.points >= [0, -1]) & (planner.points <= [40, 2]))
    result = planner.query((0.5, 0.0), (39.0, 1.5))
    exact = tilted_length(a, b, (0.5, 0.0), (39.0, 1.5))
    assert exact * (1 - 1e-12) <= result.length <= exact * (1 + (1e-10 if method == "geodesic" else 2e-3))


@settings(max_examples=15)
@given(seed=st.integers(0, 10**6))
def test_the_edge_cache_never_changes_a_result(seed):
    """A sequence of queries on one complete-graph planner gives what a fresh planner gives for each."""
    rng = np.random.default_rng(seed)
    points = rng.uniform(-1, 11, (80, 2))
    pairs = rng.uniform(-1, 11, (4, 2, 2))
    shared = Planner(DuckPeak(), bounds=BOUNDS, points=points)
    # A fresh planner's answer for each of the four pairs, asked once: the second pass meets them again.
    fresh_results = [Planner(DuckPeak(), bounds=BOUNDS, points=points).query(start, goal) for start, goal in pairs]
    for fresh, (start, goal) in zip([*fresh_results, *fresh_results[::-1]], [*pairs, *pairs[::-1]]):
        again = shared.query(start, goal)
        assert again.graph_cost == fresh.graph_cost
        np.testing.assert_array_equal(again.path_nodes, fresh.path_nodes)


@pytest.mark.parametrize("method", ["rm-dijkstra", "rm-astar", "dijkstra", "astar"])
def test_zero_samples_without_bounds_is_the_straight_segment(method):
    """No bounds and no samples: start and goal are the only nodes, and every graph joins them."""
    result = plan(TiltedPlane(0.2, 0.1), (0, 0), (3, 4), method=method, samples=0)
    np.testing.assert_array_equal(result.vertices, [[0, 0], [3, 4]])
    assert result.length == pytest.approx(tilted_length(0.2, 0.1, (0, 0), (3, 4)), rel=1e-14)
    assert result.bounds is None and result.samples == 0


@settings(max_examples=40)
@given(seed=st.integers(0, 10**6), name=st.sampled_from(["knn", "radius", "lattice", "complete", "complete, unpruned"]))
def test_a_field_equals_queries_at_random_points_on_every_graph(seed, name):
    """Float for float, at random sources and points: the field read at a point is the query's graph cost."""
    planner = _planner(name)
    rng = np.random.default_rng(seed)
    source, points = rng.uniform(-1, 11, 2), rng.uniform(-1, 11, (6, 2))
    field = planner.distances(source)
    np.testing.assert_array_equal(field(points), [planner.query(source, p).graph_cost for p in points])
    assert field(source) == 0.0 == planner.query(source, source).graph_cost
    np.testing.assert_array_equal(field.path_to(source).vertices, [source])


@settings(max_examples=50)
@given(seed=st.integers(0, 10**6))
def test_the_pruned_search_equals_the_full_complete_graph_at_random_pairs(seed):
    pruned, full = _planner("complete"), _planner("complete, unpruned")
    start, goal = np.random.default_rng(seed).uniform(-1, 11, (2, 2))
    assert pruned.query(start, goal).graph_cost == full.query(start, goal).graph_cost


_PLANNERS: dict = {}


def _planner(name):
    """One planner per graph for the Hypothesis tests above (building them once keeps the examples fast)."""
    if name not in _PLANNERS:
        _PLANNERS[name] = Planner(DuckPeak(), bounds=BOUNDS, **GRAPH_OPTIONS[name])
    return _PLANNERS[name]


def test_points_exactly_at_the_k_th_neighbour_distance_are_joined():
    """Integer points make exact ties: |(1, 5) - (4, 3)| = sqrt(13) is also (1, 5)'s 4th-nearest distance.

    The k-d tree rounds its own way; the rule is applied with the plane distance
    every weight uses, so the direct start-goal edge is there, whatever other
    points a field is read at.
    """
    nodes = [[0, 0], [0, 3], [2, 1], [3, 2], [3, 3], [4, 1], [4, 2], [4, 5], [5, 0], [5, 1], [5, 3]]
    planner = Planner("0.5*sin(2*x)*cos(3*y)", points=nodes, graph="knn", k=4, bounds=(0, 5, 0, 5))
    source, point = (1.0, 5.0), (4.0, 3.0)
    direct = rmdijkstra.segment_lengths(planner.surface, [source], [point])[0]
    field = planner.distances(source)
    assert planner.query(source, point).graph_cost == field(point) == direct
    assert field([point, (0.0, 5.0)])[0] == field([point, (0.0, 0.0)])[0] == direct


def test_memory_is_booked_as_it_is_used_and_given_back():
    s = rmdijkstra.scenario("one-peak")
    # An empty edge cache takes nothing from the budget: the complete graph for a field fits.
    budget = 2 * 300 * 299 // 2 * 72 + 10**6
    planner = s.planner(samples=300, rng=0, memory_budget=budget)
    field = planner.distances(s.start)
    held = planner._held
    copy = pickle.loads(pickle.dumps(planner))  # the complete graph is dropped, and so is its booking
    assert copy._complete_adjacency is None and copy._held < held
    assert copy.distances(s.start)(s.goal) == field(s.goal)

    # A build that fails gives its booking back.
    class Interrupt(Exception):
        pass

    fresh = s.planner(samples=300, rng=0, memory_budget=budget)
    before = fresh._held
    original = fresh._build
    fresh._build = lambda *a, **k: (_ for _ in ()).throw(Interrupt())
    with pytest.raises(Interrupt):
        fresh.distances(s.start)
    assert fresh._held == before and fresh._complete_adjacency is None
    fresh._build = original
    assert fresh.distances(s.start)(s.goal) == field(s.goal)


def test_chord_weights_that_overflow_are_a_surface_error(recwarn):
    with pytest.raises(rmdijkstra.SurfaceError, match="too steep to measure: the chord"):
        plan("1e200*x", (0, 0), (1, 1), bounds=(0, 1, 0, 1), method="dijkstra", samples=30, rng=1)
    # The SurfaceError says it all: numpy's overflow warning must not come before it (issue 25, item 7).
    assert not [w for w in recwarn if "overflow" in str(w.message)]
