"""Statistics at a small fraction of the route (issue 27): the fast measurement equals the old one, computed once.

Values only, never times: the fast figures against the reference (``measure_statistics(reference=True)``, the
algorithm of before: pieces not cut at the knot lines, bisection, golden-section search) to
:data:`~rmdijkstra.results.profile.STATISTICS_RTOL` on a DEM, a sine and the paper's scenarios; the finders
and the evaluator against closed forms; how many evaluations of the surface a short route costs; and that a
result measures its statistics once, only when asked, through pickling and ``to_dict``.
"""

import math
import pickle
from dataclasses import replace

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra import plan, scenario
from rmdijkstra.numerics.curves import SpectralCurve
from rmdijkstra.numerics.quadrature import chebyshev_series
from rmdijkstra.numerics.roots import bisected_roots, bracketed_roots, golden_maxima, grid_maxima
from rmdijkstra.results import profile as profile_module
from rmdijkstra.results import result as result_module
from rmdijkstra.results.profile import STATISTICS_RTOL, measure_statistics, path_statistics

BOUNDS = (0.0, 10.0, 0.0, 10.0)
FIGURES = ("plane_length", "elevation_gain", "elevation_loss", "max_slope", "mean_slope")
SINE, SINE_START, SINE_GOAL = "3*sin(x)", (0.5, 5.0), (9.5, 5.0)
SINE_GAIN = (3 - 3 * math.sin(0.5)) + 6  # up to pi/2, then from 3 pi/2 (-3) up to 5 pi/2 (3)
SINE_LOSS = 6 + (3 - 3 * math.sin(9.5))
#: The reference's panels on a raster, refined to convergence (its default 1024 leave 3e-10 on the segment below).
CONVERGED_PANELS = 4096
#: A short route's evaluations of the surface: before, 105 (64 bisections and 65 golden-section steps).
SHORT_ROUTE_CALLS = 40


def assert_figures_agree(fast, reference, rtol=STATISTICS_RTOL):
    assert fast.surface_length == reference.surface_length
    for name in FIGURES:
        assert getattr(fast, name) == pytest.approx(getattr(reference, name), rel=rtol, abs=1e-300), name


# ----------------------------------------------------------------------- the fast figures are the old ones


@pytest.fixture(scope="module")
def jacksboro():
    """The south-west 60 x 60 cells of matplotlib's jacksboro_fault_dem.npz, a projected raster of 74 x 93 m."""
    cbook = pytest.importorskip("matplotlib.cbook")
    data = np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False))
    z = data["elevation"].astype(float)[:60, :60]
    return rmdijkstra.RasterSurface(z, x=74.0 * np.arange(60), y=93.0 * np.arange(60))


def test_on_a_dem_a_lattice_route_measures_as_before(jacksboro):
    route = plan(jacksboro, (300, 400), (4000, 5000), graph="lattice")
    assert len(route.vertices) > 20
    assert_figures_agree(measure_statistics(route), measure_statistics(route, reference=True))


def test_on_a_dem_a_straight_route_measures_as_before_converged(jacksboro, monkeypatch):
    route = plan(jacksboro, (300, 400), (4000, 5000), samples=0)
    fast = measure_statistics(route)
    before = measure_statistics(route, reference=True)
    # Across ~90 knot lines the old panels (1024 at most) leave their algebraic error: above the tolerance, ...
    assert abs(fast.elevation_gain - before.elevation_gain) > STATISTICS_RTOL * fast.elevation_gain
    monkeypatch.setattr(profile_module, "MAX_PANELS", CONVERGED_PANELS)
    # ... which the fast figures are within once the old panels converge: the cuts at the lines are right.
    assert_figures_agree(fast, measure_statistics(route, reference=True))


@pytest.mark.parametrize("how", [{"samples": 0}, {"method": "geodesic"}])
def test_on_a_sine_both_measure_the_closed_form(how):
    route = plan(SINE, SINE_START, SINE_GOAL, bounds=BOUNDS, **how)
    fast, before = measure_statistics(route), measure_statistics(route, reference=True)
    assert_figures_agree(fast, before)
    assert fast.elevation_gain == pytest.approx(SINE_GAIN, rel=1e-14)
    assert fast.elevation_loss == pytest.approx(SINE_LOSS, rel=1e-14)
    assert fast.max_slope == pytest.approx(math.degrees(math.atan(3.0)), rel=1e-12)


@pytest.mark.parametrize("name", ["one-peak", "three-peaks", "four-peaks"])
def test_on_the_papers_scenarios_the_geodesic_measures_as_before(name):
    route = scenario(name).plan("geodesic")
    assert_figures_agree(measure_statistics(route), measure_statistics(route, reference=True))


def test_on_a_papers_scenario_a_graph_route_measures_as_before():
    route = scenario("three-peaks").plan(rng=0)
    assert len(route.vertices) > 5
    assert_figures_agree(measure_statistics(route), measure_statistics(route, reference=True))


# ---------------------------------------------------------------------------- a short route, few calls


class CountingSurface:
    """3 sin x + cos 2y with knot lines every unit (as a raster's), counting its gradient's calls."""

    breaklines = (np.arange(1.0, 10.0), np.arange(1.0, 10.0))

    def __init__(self):
        self.calls = 0

    def height(self, x, y):
        return 3.0 * np.sin(x) + np.cos(2.0 * y)

    def gradient(self, x, y):
        self.calls += 1
        return 3.0 * np.cos(x) + 0.0 * y, -2.0 * np.sin(2.0 * y) + 0.0 * x


def test_a_two_vertex_route_costs_a_few_dozen_evaluations_and_measures_as_before():
    surface = CountingSurface()
    route = plan(surface, (0.5, 0.5), (9.5, 8.0), bounds=BOUNDS, samples=0)
    assert len(route.vertices) == 2
    surface.calls = 0
    fast = measure_statistics(route)
    assert 0 < surface.calls <= SHORT_ROUTE_CALLS
    surface.calls = 0
    before = measure_statistics(route, reference=True)
    assert surface.calls > 2 * SHORT_ROUTE_CALLS  # the check can fail: the old way took more
    assert_figures_agree(fast, before)


# -------------------------------------------------------------------------------- the finders, the evaluator


def test_chandrupatla_finds_roots_to_the_last_bits_in_few_steps():
    k = np.array([1.0, 2.0, 3.0, 5.0])
    steps = []

    def f(rows, s):
        steps.append(rows.size)
        return np.cos(k[rows] * s)

    a, b = np.zeros(4), np.pi / k * 0.9 + 0.1 / k * np.pi  # cos(k s) has its root pi / (2k) inside
    roots = bracketed_roots(f, a, b, np.ones(4), np.cos(k * b), 4 * np.finfo(float).eps)
    np.testing.assert_allclose(roots, np.pi / (2 * k), rtol=4e-16)
    assert len(steps) <= 12  # bisection needs about 50 to the same width
    halved = bisected_roots(lambda rows, s: np.cos(k[rows] * s), a, b, np.zeros(4, bool), 4e-16, 64)
    np.testing.assert_allclose(halved, roots, rtol=1e-15)


def test_chandrupatla_stops_once_a_cut_there_would_miss_at_most_the_area_asked():
    # A triple root: interpolation converges only linearly there, as on a rise that is rounding noise.
    calls = {0.0: [], 1e-20: []}
    for area, count in calls.items():

        def f(rows, s, count=count):
            count.append(1)
            return (s - 0.3) ** 3

        root = bracketed_roots(f, np.array([0.0]), np.array([1.0]), np.array([-0.027]), np.array([0.343]), 0.0, area)
        # int |f| from the root to the point returned: (x - 0.3)^4 / 4; twice that is what a cut there misses.
        assert 2 * (root[0] - 0.3) ** 4 / 4 <= area or abs(root[0] - 0.3) < 1e-15  # (area 0: to the last bits)
    assert len(calls[1e-20]) < len(calls[0.0]) / 2


def test_grid_and_golden_maxima_find_a_peak_to_rounding():
    centre = np.array([0.1234567, 0.5, 0.87654321])
    a, b = centre - 0.05, centre + 0.07

    def f(s):
        c = centre.reshape(centre.shape + (1,) * (s.ndim - 1))
        return 2.0 - 3.0 * (s - c) ** 2

    np.testing.assert_allclose(grid_maxima(f, a, b, 63, 6), 2.0, rtol=2e-16)
    np.testing.assert_allclose(golden_maxima(f, a, b, 64), 2.0, rtol=2e-16)


def test_one_evaluator_gives_the_points_and_velocities_of_numpys_chebyshev_series():
    rng = np.random.default_rng(1)
    coefficients = rng.standard_normal((5, 13, 2))
    coefficients[:, 0] += 5e5  # a UTM-sized origin in the constant term
    rows, x = rng.integers(0, 5, 40), rng.uniform(-1, 1, 40)
    values, derivatives = chebyshev_series(coefficients, rows, x)
    cheb = np.polynomial.chebyshev
    expected = np.array([[cheb.chebval(xi, coefficients[r, :, c]) for c in range(2)] for r, xi in zip(rows, x)])
    slopes = np.array(
        [[cheb.chebval(xi, cheb.chebder(coefficients[r, :, c])) for c in range(2)] for r, xi in zip(rows, x)]
    )
    np.testing.assert_allclose(values, expected, rtol=1e-15)
    np.testing.assert_allclose(derivatives, slopes, rtol=1e-12, atol=1e-12)


def test_evaluate_elements_is_the_curve_by_its_global_parameter():
    curve = SpectralCurve(np.array([0.0, 0.4, 1.0]), np.random.default_rng(2).uniform(0, 9, (2 * 8 + 1, 2)), 8)
    element, s = np.array([0, 0, 1, 1]), np.array([0.1, 0.7, 0.25, 0.9])
    points, velocities = curve.evaluate_elements(element, s)
    where, speed = curve.evaluate(curve.breaks[element] + s * curve.widths[element])
    np.testing.assert_allclose(points, where, rtol=0, atol=1e-13)  # coordinates of size 9
    np.testing.assert_allclose(velocities, speed * curve.widths[element][:, None], rtol=0, atol=1e-11)


# ----------------------------------------------------------------------------------- lazily, and once


@pytest.fixture
def counted(monkeypatch):
    """How often PlanResult.statistics measures."""
    calls = []
    measure = result_module.measure_statistics

    def counting(result, reference=False):
        calls.append(result)
        return measure(result, reference)

    monkeypatch.setattr(result_module, "measure_statistics", counting)
    return calls


def test_a_result_whose_statistics_nobody_asks_for_measures_none(counted):
    route = plan(SINE, SINE_START, SINE_GOAL, bounds=BOUNDS, samples=0)
    repr(route), route.profile(5), pickle.loads(pickle.dumps(route))
    assert counted == [] and "_statistics" not in vars(route)


def test_asked_for_again_and_again_the_statistics_are_measured_once(counted):
    route = plan(SINE, SINE_START, SINE_GOAL, bounds=BOUNDS, samples=0)
    first = route.statistics
    record, feature = route.to_dict(), route.to_geojson()
    assert route.statistics is first and path_statistics(route) is first
    assert len(counted) == 1
    assert record["statistics"] == first.to_dict() == feature["properties"]["statistics"]
    assert first.elevation_gain == pytest.approx(SINE_GAIN, rel=1e-14)


def test_pickled_after_measuring_the_statistics_are_measured_again_equal(counted):
    route = plan(SINE, SINE_START, SINE_GOAL, bounds=BOUNDS, samples=0)
    record = route.to_dict()
    clone = pickle.loads(pickle.dumps(route))
    assert "_statistics" not in vars(clone)  # the surface might not have travelled: nothing kept from it
    assert clone.to_dict() == record and len(counted) == 2
    other = replace(route, vertices=route.vertices[::-1].copy(), start=route.goal, goal=route.start)
    assert other.statistics.elevation_gain == pytest.approx(route.statistics.elevation_loss, rel=1e-13)
    assert len(counted) == 3  # a replaced result measures its own


def test_an_unpickled_result_without_its_surface_still_says_why(counted):
    route = plan(lambda x, y: np.sin(x) + y, (1, 1), (8, 2), bounds=BOUNDS, samples=30, rng=0)
    assert "statistics" in route.to_dict()
    clone = pickle.loads(pickle.dumps(route))
    with pytest.raises(rmdijkstra.InvalidValueError, match="no surface to measure its path on"):
        _ = clone.statistics
    assert "statistics" not in clone.to_dict()
