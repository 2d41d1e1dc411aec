"""The error contract: every error that bad input causes, from every public entry point, is an RMDijkstraError
(a bad value also a ValueError, a bad type also a TypeError) that names the parameter; every warning is an
RMDijkstraWarning that points at the caller's line."""

import warnings

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra import InvalidTypeError, InvalidValueError, Planner, RMDijkstraError, RMDijkstraWarning
from support import DuckPeak

BOUNDS = (-1.0, 11.0, -1.0, 11.0)
PEAK = DuckPeak()


def knn_planner():
    return Planner(PEAK, bounds=BOUNDS, graph="knn", samples=60, rng=0)


CASES = [
    # plan and Planner
    ("plan samples=-1", lambda: rmdijkstra.plan(PEAK, (0, 0), (1, 1), bounds=BOUNDS, samples=-1), "samples"),
    ("plan method", lambda: rmdijkstra.plan(PEAK, (0, 0), (1, 1), bounds=BOUNDS, method="bfs"), "method"),
    (
        "plan k >= samples",
        lambda: rmdijkstra.plan(PEAK, (0, 0), (1, 1), bounds=BOUNDS, graph="knn", samples=5, k=5),
        "k",
    ),
    ("plan start outside", lambda: rmdijkstra.plan(PEAK, (0, 20), (1, 1), bounds=BOUNDS), "start"),
    ("plan rng", lambda: rmdijkstra.plan(PEAK, (0, 0), (1, 1), bounds=BOUNDS, rng="x"), "rng"),
    ("plan surface", lambda: rmdijkstra.plan(42, (0, 0), (1, 1), bounds=BOUNDS), "surface"),
    ("plan curve_points", lambda: rmdijkstra.plan(PEAK, (0, 0), (1, 1), bounds=BOUNDS, curve_points=0), "curve_points"),
    ("Planner graph", lambda: Planner(PEAK, bounds=BOUNDS, graph="tree"), "graph"),
    ("Planner bounds", lambda: Planner(PEAK, bounds=(1, 0, 0, 1)), "bounds"),
    ("Planner points", lambda: Planner(PEAK, points=[[0, 0, 0]]), "points"),
    ("Planner memory_budget", lambda: Planner(PEAK, bounds=BOUNDS, memory_budget="lots"), "memory_budget"),
    ("Planner sampler", lambda: Planner(PEAK, bounds=BOUNDS, sampler="grid"), "sampler"),
    ("Planner radius", lambda: Planner(PEAK, bounds=BOUNDS, graph="radius", radius=np.nan), "radius"),
    ("query goal", lambda: knn_planner().query((0, 0), (np.nan, 1)), "goal"),
    ("query_many", lambda: knn_planner().query_many("pairs"), "pairs"),
    ("distances source", lambda: knn_planner().distances([[0, 0, 0]]), "source"),
    ("field point", lambda: knn_planner().distances((0, 0))((99, 0)), "point"),
    ("path_to point", lambda: knn_planner().distances((0, 0)).path_to((0, np.inf)), "point"),
    # the building blocks
    (
        "segment_lengths quadrature",
        lambda: rmdijkstra.segment_lengths(PEAK, [[0, 0]], [[1, 1]], quadrature=10**6),
        "quadrature",
    ),
    ("segment_lengths shapes", lambda: rmdijkstra.segment_lengths(PEAK, [[0, 0]], [[1, 1], [2, 2]]), "a and b"),
    ("gauss_legendre", lambda: rmdijkstra.gauss_legendre(0), "quadrature"),
    ("polyline_length", lambda: rmdijkstra.polyline_length(PEAK, np.zeros((0, 2))), "vertices"),
    ("surface_length rtol", lambda: rmdijkstra.surface_length(PEAK, [[0, 0], [1, 1]], rtol=0), "rtol"),
    ("lift", lambda: rmdijkstra.lift(PEAK, [[0, 0], [1, 1]], points_per_segment=-3), "points_per_segment"),
    ("metric_tensor", lambda: rmdijkstra.metric_tensor("a", [1.0]), "gx"),
    ("metric_tensor nan", lambda: rmdijkstra.metric_tensor([np.nan], [1.0]), "gx"),
    ("as_surface", lambda: rmdijkstra.as_surface(3.5), "surface"),
    ("GaussianPeaks sigmas", lambda: rmdijkstra.GaussianPeaks([1], [(0, 0)], sigmas=[(1, 2)]), "sigmas"),
    ("ExpressionSurface", lambda: rmdijkstra.ExpressionSurface("x +"), "expression"),
    ("scenario", lambda: rmdijkstra.scenario("five-peaks"), "scenario"),
    ("Scenario.plan", lambda: rmdijkstra.scenario("one-peak").plan(stencil=8), "stencil"),
    (
        "surface output",
        lambda: rmdijkstra.plan(
            lambda x, y: np.where(x > 2, np.nan, 0 * x), (1, 1), (2, 2), bounds=(0, 3, 0, 3), samples=20, rng=0
        ),
        "surface",
    ),
    ("FunctionSurface scale", lambda: rmdijkstra.FunctionSurface(lambda x, y: x, scale=-1.0), "scale"),
    ("FunctionSurface.scaled", lambda: rmdijkstra.FunctionSurface(lambda x, y: x).scaled(np.inf), "scale"),
    (
        "gradient inconsistent with height",
        lambda: rmdijkstra.plan(
            rmdijkstra.FunctionSurface(PEAK.height, lambda x, y: (0 * x, 0 * y)),
            (0, 0),
            (1, 1),
            bounds=BOUNDS,
            samples=20,
            rng=0,
        ),
        "gradient",
    ),
]


@pytest.mark.parametrize("call, name", [pytest.param(c, n, id=i) for i, c, n in CASES])
def test_every_entry_point_raises_an_rmdijkstra_error_naming_the_parameter(call, name):
    with pytest.raises(RMDijkstraError) as caught:
        call()
    error = caught.value
    assert isinstance(error, (ValueError, TypeError)), type(error).__mro__
    assert name in str(error), str(error)


def test_type_errors_are_type_errors_too():
    with pytest.raises(InvalidTypeError):
        rmdijkstra.plan(42, (0, 0), (1, 1), bounds=BOUNDS)
    with pytest.raises(InvalidTypeError, match="rng must be a numpy Generator"):
        Planner(PEAK, bounds=BOUNDS, rng=1.5)
    assert issubclass(InvalidTypeError, TypeError) and issubclass(InvalidValueError, ValueError)


def test_warnings_are_rmdijkstra_warnings_pointing_at_the_callers_line():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rmdijkstra.scenario("one-peak").plan("geodesic", rtol=1e-17)  # cannot be reached: warns
        rmdijkstra.polyline_length("maximum(0, 1 - hypot(x, y))", [[-2, -0.3], [2, 0.7]], max_panels=4)
    assert len(caught) == 2
    for warning in caught:
        assert issubclass(warning.category, RMDijkstraWarning), warning.category
        assert warning.filename == __file__, warning.filename  # this test's line, not the package's


def test_a_surface_too_steep_to_measure_is_a_surface_error_not_no_path(capsys):
    import warnings

    with pytest.raises(rmdijkstra.SurfaceError, match="too steep to measure"), warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow warning before it: the error says what it means
        rmdijkstra.plan("x**1000", (-0.5, 0.5), (1.5, 0.5), bounds=(-1, 2, -1, 2), samples=50, rng=0)
    from rmdijkstra.cli.main import main

    status = main(
        [
            "plan",
            "--surface",
            "x**1000",
            "--bounds",
            "-1,2,-1,2",
            "--start",
            "-0.5,0.5",
            "--goal",
            "1.5,0.5",
            "--seed",
            "0",
        ]
    )
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and "too steep to measure" in err, err


def test_absurd_curve_points_and_rtol_are_refused_before_any_work():
    with pytest.raises(InvalidValueError, match="curve_points must be at most 10,000"):
        rmdijkstra.scenario("one-peak").plan(curve_points=10**9)
    with pytest.raises(InvalidValueError, match="rtol is a relative error, below 1, got 2"):
        rmdijkstra.scenario("one-peak").plan("geodesic", rtol=2)
    with pytest.raises(InvalidTypeError, match="rtol must be a number > 0, got 'x'"):
        rmdijkstra.surface_length(PEAK, [[0, 0], [1, 1]], rtol="x")


def test_prune_accepts_numpy_booleans_and_scenarios_take_their_own_end_points():
    s = rmdijkstra.scenario("one-peak")
    assert s.plan(samples=30, rng=0, prune=np.False_).options["prune"] is False
    moved = s.plan(samples=30, rng=0, start=(5, 5), goal=(9, 1))
    np.testing.assert_array_equal(moved.vertices[[0, -1]], [(5, 5), (9, 1)])
    assert rmdijkstra.METHOD_REGISTRY["dijkstra"].refusal("complete").startswith("with 3-D chord weights")
    assert hash(rmdijkstra.METHOD_REGISTRY["geodesic"])  # the registry's entries are plain frozen values
