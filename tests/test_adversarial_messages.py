"""Messages a demanding new user meets (issue 25, items 7 and 13's obstacle parts): each names the real cause
and a remedy they can type. A start or goal walled in by obstacles (not "raise resolution"), an empty
FeatureCollection (not "outside the bounds"), the plotting functions' wrong arguments (an InvalidTypeError, not
matplotlib's AttributeError), and a surface too steep to measure (a SurfaceError, with no numpy warning first)."""

import json
import re
import warnings

import matplotlib
import numpy as np
import pytest
from shapely.geometry import Point, box, mapping

import rmdijkstra
from rmdijkstra import plotting
from rmdijkstra.errors import InvalidTypeError, InvalidValueError, NoPathError, SurfaceError
from rmdijkstra.limits import as_obstacles
from test_cli import assert_one_line_error

matplotlib.use("Agg")
import matplotlib.pyplot as plt

BOUNDS = (0.0, 10.0, 0.0, 10.0)
RING = Point(8, 8).buffer(1.5).difference(Point(8, 8).buffer(1.0))  # a closed ring round (8, 8)
NOT_THE_OLD_HINT = re.compile(r"raise (resolution|samples|k)|may wall")


def slope():
    return rmdijkstra.FunctionSurface(lambda x, y: 0.1 * x, lambda x, y: (np.full(np.shape(x), 0.1), 0 * y))


# -- 13: walled in ----------------------------------------------------------------------------------------------------

GRAPHS = [
    ("geodesic", {}),
    ("rm-dijkstra", {"samples": 300, "rng": 0}),
    ("dijkstra", {"samples": 300, "rng": 0}),
    ("rm-dijkstra", {"graph": "knn", "samples": 300, "rng": 0}),
    ("rm-dijkstra", {"graph": "lattice", "resolution": 41}),
]


@pytest.mark.parametrize("method, options", GRAPHS)
def test_a_goal_inside_a_ring_is_said_to_be_enclosed_by_it(method, options):
    with pytest.raises(
        NoPathError,
        match=r"the goal \(8.0, 8.0\) is enclosed by obstacle item 1: no path reaches "
        r"it, at any resolution or samples; move it out, or open a gap",
    ) as caught:
        rmdijkstra.plan(
            slope(), (1, 1), (8, 8), bounds=BOUNDS, method=method, obstacles=[box(2, 2, 3, 3), RING], **options
        )
    assert not NOT_THE_OLD_HINT.search(str(caught.value)), str(caught.value)


def test_a_start_inside_a_ring_is_said_to_be_enclosed():
    with pytest.raises(NoPathError, match=r"the start \(8.0, 8.0\) is enclosed by the obstacle: no path"):
        rmdijkstra.plan(slope(), (8, 8), (1, 1), bounds=BOUNDS, method="geodesic", obstacles=RING)


def test_a_goal_walled_off_against_the_bounds_edge_says_so():
    with pytest.raises(
        NoPathError,
        match=r"the goal \(8.0, 8.0\) is walled off from the start by the obstacle and "
        r"the bounds' edge: .* move it, widen the bounds, or open a gap",
    ):
        rmdijkstra.plan(slope(), (1, 1), (8, 8), bounds=BOUNDS, method="geodesic", obstacles=box(5, -1, 6, 11))


def test_a_ring_of_four_boxes_names_every_one_of_them():
    walls = [box(6, 6, 10, 6.5), box(6, 9.5, 10, 10), box(6, 6, 6.5, 10), box(9.5, 6, 10, 10)]
    with pytest.raises(NoPathError, match=r"enclosed by obstacles item 0, item 1, item 2, item 3: no path"):
        rmdijkstra.plan(slope(), (1, 1), (8, 8), bounds=(0, 11, 0, 11), method="geodesic", obstacles=walls)


def test_a_goal_walled_in_by_a_geojson_feature_names_the_feature():
    collection = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "properties": {}, "geometry": mapping(box(2, 2, 3, 3))},
            {"type": "Feature", "properties": {}, "geometry": None},
            {"type": "Feature", "properties": {}, "geometry": mapping(RING)},
        ],
    }
    with pytest.raises(NoPathError, match=r"enclosed by obstacle feature 2: no path"):
        rmdijkstra.plan(slope(), (1, 1), (8, 8), bounds=BOUNDS, method="geodesic", obstacles=collection)


def test_boxes_that_meet_only_at_corners_leave_a_way_through_and_say_nothing_of_walls():
    """Free space is closed: a path may pass where two obstacles touch at a corner, so nothing is walled off."""
    diamond = [box(6, 6, 8, 8), box(8, 8, 10, 10)]
    obstacles = as_obstacles(diamond, BOUNDS)
    assert obstacles.walls_apart((9, 7), (7, 9), BOUNDS) == ""
    assert obstacles.walls_apart((1, 1), (9, 7), BOUNDS) == ""


def test_among_thousands_of_obstacles_a_goal_in_a_rings_hole_is_named_quickly_and_islands_are_not():
    """Above the count whose free space is worth computing, a hole closed round the goal still tells."""
    rng = np.random.default_rng(0)
    centres = rng.uniform(0, 10, (3000, 2))
    posts = [
        box(x - 0.01, y - 0.01, x + 0.01, y + 0.01)
        for x, y in centres
        if np.hypot(x - 8, y - 8) > 1.7 and np.hypot(x - 1, y - 1) > 0.1
    ]
    island = box(7.7, 7.7, 7.8, 7.8)  # inside the ring, not round the goal
    obstacles = as_obstacles([*posts, RING, island], BOUNDS)
    assert obstacles.count > 2000
    assert obstacles.walls_apart((1, 1), (8.5, 8), BOUNDS) == (
        f"the goal (8.5, 8.0) is enclosed by obstacle item {len(posts)}: no path reaches it, at any resolution or "
        "samples; move it out, or open a gap in the obstacle"
    )
    assert obstacles.walls_apart((8.5, 8), (8, 8.5), BOUNDS) == ""  # both in the hole: not walled apart


def test_an_island_inside_the_enclosure_is_not_named_as_walling_it_in():
    with pytest.raises(NoPathError, match=r"enclosed by obstacle item 1: no path") as caught:
        rmdijkstra.plan(
            slope(),
            (1, 1),
            (8.5, 8),
            bounds=BOUNDS,
            method="geodesic",
            obstacles=[box(2, 2, 3, 3), RING, box(7.7, 7.7, 7.8, 7.8)],
        )
    assert "item 2" not in str(caught.value)


def test_a_goal_cut_off_only_by_too_few_samples_keeps_the_graphs_hint():
    with pytest.raises(NoPathError, match=r"the complete graph over 2 nodes is disconnected; raise samples"):
        rmdijkstra.plan(slope(), (1, 5), (9, 5), bounds=BOUNDS, samples=0, obstacles=box(4, 2, 6, 8))


def test_cli_a_walled_in_goal_is_one_line_saying_so(run, tmp_path):
    path = tmp_path / "ring.geojson"
    path.write_text(json.dumps({"type": "Feature", "properties": {}, "geometry": mapping(RING)}))
    line = assert_one_line_error(
        *run(
            [
                "plan",
                "--surface",
                "0.1*x",
                "--bounds",
                "0,10,0,10",
                "--start",
                "1,1",
                "--goal",
                "8,8",
                "--method",
                "geodesic",
                "--obstacles",
                str(path),
            ]
        ),
        expected_status=1,
    )
    assert "the goal (8.0, 8.0) is enclosed by the obstacle" in line and "resolution;" not in line, line


# -- 13: an empty FeatureCollection -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "value",
    [
        {"type": "FeatureCollection", "features": []},
        {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, "geometry": None}]},
        {"type": "Feature", "properties": {}, "geometry": None},
    ],
)
def test_a_collection_without_geometries_is_refused_not_said_to_be_outside(value):
    with pytest.raises(
        InvalidValueError,
        match=r"obstacles: the FeatureCollection has no features with a geometry; "
        r"add polygons to it, or give no obstacles \(obstacles=None\)",
    ):
        rmdijkstra.plan(slope(), (1, 1), (9, 9), bounds=BOUNDS, obstacles=value)


def test_an_empty_collection_among_others_is_named_by_its_place():
    with pytest.raises(InvalidValueError, match=r"obstacles item 1: the FeatureCollection has no features"):
        as_obstacles([box(1, 1, 2, 2), {"type": "FeatureCollection", "features": []}], BOUNDS)


def test_a_features_member_that_is_not_a_list_is_refused():
    with pytest.raises(InvalidValueError, match=r"obstacles: 'features' must be a list, got"):
        as_obstacles({"type": "FeatureCollection", "features": {"type": "Feature"}}, BOUNDS)


def test_cli_an_empty_feature_collection_is_one_line_saying_to_leave_out_the_flag(run, tmp_path):
    path = tmp_path / "empty.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": []}))
    line = assert_one_line_error(
        *run(
            [
                "plan",
                "--surface",
                "0.1*x",
                "--bounds",
                "0,10,0,10",
                "--start",
                "1,1",
                "--goal",
                "9,9",
                "--obstacles",
                str(path),
            ]
        )
    )
    assert line == (
        "rmdijkstra plan: error: --obstacles: the FeatureCollection has no features with a geometry; "
        "add polygons to it, or give no obstacles (leave out --obstacles)"
    ), line


def test_cli_obstacles_outside_the_bounds_still_warn_naming_the_flag(run, tmp_path):
    path = tmp_path / "far.geojson"
    path.write_text(json.dumps({"type": "Feature", "properties": {}, "geometry": mapping(box(20, 20, 21, 21))}))
    status, _, err = run(
        [
            "plan",
            "--surface",
            "0.1*x",
            "--bounds",
            "0,10,0,10",
            "--start",
            "1,1",
            "--goal",
            "9,9",
            "--samples",
            "50",
            "--seed",
            "0",
            "--obstacles",
            str(path),
        ]
    )
    assert status == 0 and "--obstacles lie entirely outside the bounds" in err


# -- 7: the plotting functions' arguments ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def result():
    return rmdijkstra.plan("x*y", (0, 0), (1, 1), bounds=(0, 1, 0, 1), samples=50, rng=0)


@pytest.fixture(scope="module")
def field():
    return rmdijkstra.Planner("x*y", bounds=(0, 1, 0, 1), samples=50, rng=0).distances((0, 0))


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.mark.parametrize(
    "call, match",
    [
        (
            lambda r, f: r.plot(fig=5),
            r"fig must be a matplotlib Figure \(or None for a new one\), got int 5; for figure "
            r"number 5, pass plt.figure\(5\)",
        ),
        (lambda r, f: r.plot(fig="big"), r"fig must be a matplotlib Figure .* got str 'big'"),
        (lambda r, f: r.plot(fig=plt.gca()), r"fig must be a matplotlib Figure .* got Axes"),
        (
            lambda r, f: r.plot(ax=plt.gca()),
            r"result.plot\(\) takes the keywords fig=, resolution=, got ax=; to draw into "
            r"axes of your own, use rmdijkstra.plotting.plot_plane_path\(result, ax\)",
        ),
        (lambda r, f: plotting.plot_result(r, fig=5), "fig must be a matplotlib Figure"),
        (lambda r, f: plotting.plot_comparison(r, r, r, fig=5), "fig must be a matplotlib Figure"),
        (lambda r, f: plotting.plot_comparison(r, None, r), "dijkstra must be a PlanResult"),
        (lambda r, f: plotting.plot_comparison(r, r, r, geodesic=3), "geodesic must be a PlanResult"),
        (
            lambda r, f: plotting.plot_surface_path(r, plt.figure().add_subplot()),
            r"ax must be a 3-D Axes, got a 'rectilinear' one; make it with fig.add_subplot\(projection='3d'\)",
        ),
        (lambda r, f: plotting.plot_surface_path(r, 5), "ax must be a matplotlib Axes .* got int 5"),
        (lambda r, f: plotting.plot_plane_path(r, "ax"), "ax must be a matplotlib Axes .* got str 'ax'"),
        (lambda r, f: plotting.plot_plane_path(r, reference=42), "reference must be a PlanResult"),
        (lambda r, f: plotting.plot_plane_path(r, title=7), "title must be a str .* got int 7"),
        (
            lambda r, f: plotting.plot_plane_path(42),
            r"result must be a PlanResult \(what plan\(\) or a Planner returns\), "
            "got int 42",
        ),
        (lambda r, f: r.plot_profile(ax=5), "ax must be a matplotlib Axes .* got int 5"),
        (lambda r, f: r.plot_profile(title=["a"]), "title must be a str"),
        (lambda r, f: f.plot(5), "ax must be a matplotlib Axes .* got int 5"),
        (lambda r, f: plotting.plot_field(r), "field must be a DistanceField"),
        (lambda r, f: plotting.plot_routes(r), "results must be a sequence of PlanResult, got PlanResult"),
        (lambda r, f: plotting.plot_routes([r, 3]), r"results\[1\] must be a PlanResult"),
        (lambda r, f: plotting.plot_routes([r], ax=5), "ax must be a matplotlib Axes"),
        (lambda r, f: plotting.plot_convergence({}, axes=plt.gca()), "axes must be a pair of matplotlib Axes"),
        (lambda r, f: plotting.plot_convergence({}, axes=(plt.gca(), 5)), r"axes\[1\] must be a matplotlib Axes"),
        (lambda r, f: plotting.plot_raster_result(r, fig=5), "fig must be a matplotlib Figure"),
        (lambda r, f: plotting.plot_raster_map(r, ax=5), "ax must be a matplotlib Axes"),
    ],
)
def test_a_plotting_argument_of_the_wrong_type_is_an_invalid_type_error_naming_it(result, field, call, match):
    with pytest.raises(InvalidTypeError, match=match):
        call(result, field)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda r: r.plot(resolution=0), "resolution must be an integer >= 1, got 0"),
        (lambda r: plotting.plot_plane_path(r, resolution=-3), "resolution must be an integer >= 1, got -3"),
        (lambda r: plotting.plot_routes([]), "results must hold at least one route"),
    ],
)
def test_a_plotting_argument_of_a_bad_value_is_an_invalid_value_error_naming_it(result, call, match):
    with pytest.raises(InvalidValueError, match=match):
        call(result)


def test_the_right_arguments_still_draw_into_what_was_given(result, field):
    fig = plt.figure()
    got, (ax3d, ax2d) = result.plot(fig=fig, resolution=20)
    assert got is fig and ax3d.name == "3d" and ax2d.figure is fig
    ax = plt.figure().add_subplot()
    assert plotting.plot_plane_path(result, ax, resolution=20)["path"].axes is ax
    assert result.plot_profile(ax=ax)[1] is ax and field.plot(plt.figure().add_subplot())["sources"] is not None
    pair = plt.figure().subplots(1, 2)
    assert (
        plotting.plot_convergence({"m": (np.array([10, 20]), np.ones((2, 2)) * 1e-2, np.ones((2, 2)))}, axes=pair)
        is pair
    )


def test_a_raster_results_plot_checks_its_figure_too():
    dem = rmdijkstra.RasterSurface(np.zeros((11, 11)), x=np.arange(11.0), y=np.arange(11.0))
    route = rmdijkstra.plan(dem, (1, 1), (9, 9), graph="lattice")
    with pytest.raises(InvalidTypeError, match=r"fig must be a matplotlib Figure .* pass plt.figure\(5\)"):
        route.plot(fig=5)
    with pytest.raises(InvalidTypeError, match=r"result.plot\(\) takes the keywords fig=, got resolution="):
        route.plot(resolution=10)


# -- 7: a surface too steep to measure, with no numpy warning first ----------------------------------------------------


@pytest.mark.parametrize(
    "surface, method, options, match",
    [
        ("1e300*x", "rm-dijkstra", {"samples": 50, "rng": 0}, "the length of the segment .* overflows"),
        ("1e200*x**2", "rm-dijkstra", {"samples": 50, "rng": 0}, "the length of the segment .* overflows"),
        (
            "1e160*sin(x)",
            "rm-dijkstra",
            {"graph": "lattice", "resolution": 17},
            "the length of the segment .* overflows",
        ),
        ("1e300*x", "dijkstra", {"samples": 50, "rng": 0}, "the chord from .* overflows"),
        ("1e155*x", "astar", {"samples": 50, "rng": 0}, "the chord from .* overflows"),
        ("1e300*x", "geodesic", {}, "the length of the segment .* overflows"),
    ],
)
def test_a_surface_too_steep_to_measure_is_a_surface_error_and_nothing_before_it(surface, method, options, match):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's "overflow encountered in multiply" would be raised here
        with pytest.raises(SurfaceError, match=rf"the surface is too steep to measure: {match}"):
            rmdijkstra.plan(surface, (1, 1), (9, 9), bounds=BOUNDS, method=method, **options)


def test_a_raster_of_huge_heights_is_a_surface_error_and_nothing_before_it():
    z = np.outer(np.arange(11.0), np.ones(11)) * 1e300
    dem = rmdijkstra.RasterSurface(z, x=np.arange(11.0), y=np.arange(11.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(SurfaceError, match="too steep to measure"):
            rmdijkstra.plan(dem, (1, 1), (9, 9), samples=50, rng=0)


@pytest.mark.parametrize("method", ["rm-dijkstra", "dijkstra"])
def test_cli_a_surface_too_steep_to_measure_is_one_line(run, method):
    line = assert_one_line_error(
        *run(
            [
                "plan",
                "--surface",
                "1e300*x",
                "--bounds",
                "0,10,0,10",
                "--start",
                "1,1",
                "--goal",
                "9,9",
                "--method",
                method,
                "--samples",
                "50",
                "--seed",
                "0",
            ]
        )
    )
    assert "the surface is too steep to measure" in line and "RuntimeWarning" not in line, line


def test_a_steep_but_measurable_surface_still_plans_quietly():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = rmdijkstra.plan("1e150*x", (1, 1), (9, 9), bounds=BOUNDS, samples=50, rng=0)
    assert result.length == pytest.approx(8e150, rel=1e-9)  # straight across the contours: 8 * 1e150
