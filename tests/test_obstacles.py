"""Obstacles: polygons and rules, their exact segment tests, and the errors for bad ones."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon, box, mapping

import rmdijkstra
from rmdijkstra.errors import InvalidTypeError, InvalidValueError
from rmdijkstra.limits import as_obstacles

BOUNDS = (0.0, 10.0, 0.0, 10.0)


def box_blocks(a, b, x0, x1, y0, y1) -> bool:
    """Whether the segment a -> b meets the open box (x0, x1) x (y0, y1): Liang-Barsky clipping, by hand."""
    (ax, ay), (bx, by) = a, b
    t0, t1 = 0.0, 1.0
    for p, q in ((-(bx - ax), ax - x0), (bx - ax, x1 - ax), (-(by - ay), ay - y0), (by - ay, y1 - ay)):
        if p == 0:
            if q <= 0:
                return False  # parallel to this side and on or outside it
            continue
        t = q / p
        if p < 0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
    return t1 - t0 > 1e-12


def test_segments_against_a_box_and_a_disc_by_hand():
    obstacles = as_obstacles([Point(5, 5).buffer(1.0), box(1, 1, 2, 3)], BOUNDS)
    assert obstacles.count == 2 and obstacles.kind == "polygons"
    a = np.array([[0, 5], [0, 6], [0, 0], [1, 0], [1.5, 0], [2, 0], [5, 5], [0, 3]], float)
    b = np.array([[10, 5], [10, 6], [10, 0], [1, 5], [1.5, 5], [2, 5], [5, 5], [3, 3]], float)
    # Through the disc; along its top tangent; clear; along the box's sides; through it; a point in the
    # disc; along the box's top edge.
    np.testing.assert_array_equal(obstacles.blocks(a, b), [True, False, False, False, True, False, True, False])
    np.testing.assert_array_equal(
        obstacles.contains(np.array([5.0, 1.0, 1.5, 0.0]), np.array([5.0, 1.0, 2.0, 0.0])), [True, False, True, False]
    )  # the box's corner is free


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-1, 11), min_size=4, max_size=4),
    st.floats(1, 4),
    st.floats(5, 9),
    st.floats(1, 4),
    st.floats(5, 9),
)
def test_a_box_blocks_exactly_the_segments_that_meet_its_interior(ends, x0, x1, y0, y1):
    a, b = np.array([ends[:2]]), np.array([ends[2:]])
    obstacles = as_obstacles(box(x0, y0, x1, y1), BOUNDS)
    assert obstacles.blocks(a, b)[0] == box_blocks(a[0], b[0], x0, x1, y0, y1)
    assert obstacles.blocks(b, a)[0] == obstacles.blocks(a, b)[0]  # either way along it


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1, 11), min_size=40, max_size=40))
def test_the_circle_screen_agrees_with_shapely_on_every_segment(ends):
    """Segments clear of a part's outer circle are clear, those into its inner circle blocked: the same
    answer as shapely's exact test on each (a disc's circles are a hair apart, a thin bar's far apart)."""
    import shapely

    parts = [Point(5, 5).buffer(2.0), box(1, 8, 9, 8.2), Polygon([(1, 1), (4, 1), (1, 3)])]
    obstacles = as_obstacles(parts, BOUNDS)
    points = np.array(ends).reshape(-1, 4)
    a, b = points[:, :2], points[:, 2:]
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    exact = shapely.relate_pattern(lines[:, None], np.array(parts)[None, :], "T********").any(axis=1)
    np.testing.assert_array_equal(obstacles.blocks(a, b), exact)


def test_geojson_features_and_geo_interface_are_read():
    square = box(3, 3, 4, 4)
    collection = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "properties": {}, "geometry": mapping(square)},
            {"type": "Feature", "properties": {}, "geometry": mapping(Point(8, 8).buffer(0.5))},
        ],
    }

    class Interfaced:
        __geo_interface__ = mapping(square)

    assert as_obstacles(collection, BOUNDS).count == 2
    assert as_obstacles(Interfaced(), BOUNDS).count == 1
    overlapping = as_obstacles([box(0, 0, 2, 2), box(1, 1, 3, 3)], BOUNDS)
    assert overlapping.count == 1  # one obstacle, their union


def test_a_rule_checks_segments_at_points_along_them():
    disc = as_obstacles(lambda x, y: (x - 5) ** 2 + (y - 5) ** 2 < 1, BOUNDS)
    a, b = np.array([[0, 5], [0, 6.001], [5, 5]], float), np.array([[10, 5], [10, 6.001], [5, 5]], float)
    np.testing.assert_array_equal(disc.blocks(a, b), [True, False, True])
    assert disc.count is None and "rule" in repr(disc)


def test_a_rules_segments_checked_in_pieces_are_checked_the_same(monkeypatch):
    from rmdijkstra.limits import _along as module

    rng = np.random.default_rng(3)
    a, b = rng.uniform(0, 10, (400, 2)), rng.uniform(0, 10, (400, 2))
    disc = as_obstacles(lambda x, y: (x - 5) ** 2 + (y - 5) ** 2 < 1, BOUNDS)
    whole = disc.blocks(a, b)
    monkeypatch.setattr(module, "CHUNK_POINTS", 1000)  # a few segments a piece
    np.testing.assert_array_equal(disc.blocks(a, b), whole)
    assert 0 < whole.sum() < len(whole)


def test_an_invalid_polygon_is_repaired_with_a_warning():
    bow_tie = Polygon([(0, 0), (2, 2), (2, 0), (0, 2)])
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="make_valid"):
        repaired = as_obstacles(bow_tie, BOUNDS)
    np.testing.assert_array_equal(
        repaired.contains(np.array([1.7, 0.3, 1.0]), np.array([1.0, 1.0, 0.3])), [True, True, False]
    )  # both triangles of the bow tie, not between them


@pytest.mark.parametrize(
    "value, error, match",
    [
        ([], InvalidValueError, "empty sequence"),
        (Point(1, 1), InvalidValueError, "no area: buffer"),
        (LineString([(0, 0), (1, 1)]), InvalidValueError, "no area"),
        (42, InvalidTypeError, "shapely polygons, GeoJSON-like"),
        ({"type": "Polygon", "coordinates": "nonsense"}, InvalidValueError, "not a GeoJSON geometry"),
        (lambda x, y: x, InvalidValueError, r"bool array of the points' shape"),
        (lambda x, y: np.zeros(3, bool), InvalidValueError, "shape"),
        (lambda x: x > 0, InvalidValueError, r"obstacles\(x, y\) raised TypeError"),
    ],
)
def test_bad_obstacles_name_the_parameter(value, error, match):
    with pytest.raises(error, match=match):
        as_obstacles(value, BOUNDS)


def test_obstacles_outside_the_bounds_warn():
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="entirely outside the bounds .* in the planner's"):
        as_obstacles(box(20, 20, 21, 21), BOUNDS)


def test_obstacles_in_longitude_and_latitude_on_a_projected_raster_are_refused_with_how_to_mark_them():
    """Outside the raster as UTM metres, inside it read as lon/lat: the classic mistake, refused (not guessed)."""
    x = 500_000.0 + 30.0 * np.arange(21)
    y = 4_100_000.0 + 30.0 * np.arange(21)
    dem = rmdijkstra.RasterSurface(np.zeros((21, 21)), x=x, y=y, crs="EPSG:32610")
    with pytest.raises(
        InvalidValueError,
        match=r"inside them read as WGS 84 longitude and latitude: .* "
        r'"crs": \{"type": "name", "properties": \{"name": "OGC:CRS84"\}\}',
    ):
        rmdijkstra.plan(dem, (x[1], y[1]), (x[-2], y[-2]), graph="lattice", obstacles=box(-123.0, 37.0, -122.9, 37.1))


def test_obstacles_in_longitude_and_latitude_elsewhere_are_said_to_be_in_the_wrong_crs():
    x = 500_000.0 + 30.0 * np.arange(21)
    y = 4_100_000.0 + 30.0 * np.arange(21)
    dem = rmdijkstra.RasterSurface(np.zeros((21, 21)), x=x, y=y, crs="EPSG:32610")
    with pytest.warns(
        rmdijkstra.RMDijkstraWarning,
        match="look like longitude and latitude, but the raster's CRS is 'WGS 84 / UTM zone 10N'",
    ):
        result = rmdijkstra.plan(
            dem, (x[1], y[1]), (x[-2], y[-2]), graph="lattice", obstacles=box(-121.0, 37.0, -120.9, 37.1)
        )  # 180 km east of the raster
    assert result.length == pytest.approx(np.hypot(x[-2] - x[1], y[-2] - y[1]), rel=1e-12)  # changed nothing


# -- planning round obstacles ---------------------------------------------------------------------------------


def plane():
    """z = 0.3 x + 0.2 y over [0, 10]^2: every straight segment is a geodesic."""
    return rmdijkstra.FunctionSurface(
        lambda x, y: 0.3 * x + 0.2 * y, lambda x, y: (np.full(np.shape(x), 0.3), np.full(np.shape(y), 0.2))
    )


def round_the_wall_exactly():
    """The shortest path from (1, 5) to (9, 5) on the plane round the wall box(4, 2, 6, 8): over one of its
    two far corners' pairs, straight between (a visibility graph, by hand)."""

    def length(*points):
        d = np.diff(np.array(points, float), axis=0)
        return float(np.sum(np.sqrt((d**2).sum(axis=1) + (d @ [0.3, 0.2]) ** 2)))

    return min(length((1, 5), (4, 8), (6, 8), (9, 5)), length((1, 5), (4, 2), (6, 2), (9, 5)))


WALL = box(4, 2, 6, 8)


@pytest.mark.parametrize(
    "method, options",
    [
        ("rm-dijkstra", {"samples": 500, "rng": 0}),  # within 2.3 % (1500 samples: 1.1 %, four times the time)
        ("dijkstra", {"samples": 1500, "rng": 0}),
        ("rm-astar", {"samples": 1500, "rng": 0, "graph": "knn"}),
        ("rm-dijkstra", {"graph": "lattice", "resolution": 41}),
        ("rm-dijkstra", {"graph": "radius", "samples": 1500, "rng": 0, "radius": 1.5}),
    ],
)
def test_every_graph_method_goes_round_a_wall(method, options):
    result = rmdijkstra.plan(plane(), (1, 5), (9, 5), bounds=BOUNDS, method=method, obstacles=WALL, **options)
    vertices = result.vertices
    assert not as_obstacles(WALL).blocks(vertices[:-1], vertices[1:]).any()
    exact = round_the_wall_exactly()
    assert exact * (1 - 1e-12) <= result.length < exact * 1.05
    free = rmdijkstra.plan(plane(), (1, 5), (9, 5), bounds=BOUNDS, method=method, **options)
    assert free.length < exact  # without it, straight through


def test_a_lattice_edge_along_a_boundary_is_kept():
    """The lattice's nodes on the wall's sides (x = 4 and 6 at resolution 41) join along them: the path round
    the wall is the lattice's exactly where its edges can follow the tangents."""
    result = rmdijkstra.plan(
        plane(), (1, 5), (9, 5), bounds=BOUNDS, graph="lattice", resolution=41, stencil=8, obstacles=WALL
    )
    on_sides = np.isclose(result.vertices[:, 0], 4) | np.isclose(result.vertices[:, 0], 6)
    assert on_sides.any()


def test_a_rule_obstacle_keeps_paths_out():
    inside = lambda x, y: (x - 5) ** 2 + (y - 5) ** 2 < 4  # noqa: E731 - the user's rule
    # 300 samples: the rule is asked along every edge of the complete graph, and the path keeps out at any size.
    result = rmdijkstra.plan(plane(), (1, 5), (9, 5), bounds=BOUNDS, samples=300, rng=0, obstacles=inside)
    dense = np.linspace(result.vertices[:-1], result.vertices[1:], 50).reshape(-1, 2)
    assert not inside(dense[:, 0], dense[:, 1]).any()
    assert result.length > np.hypot(8, 8 * 0.3)  # longer than the straight line through the disc


def test_a_walled_off_goal_is_no_path_and_says_which_obstacle_walls_it_off():
    walls = [box(2, -1, 3, 11)]
    with pytest.raises(
        rmdijkstra.NoPathError,
        match=r"the goal \(9.0, 5.0\) is walled off from the start by the "
        r"obstacle and the bounds' edge: no path reaches it",
    ):
        rmdijkstra.plan(plane(), (1, 5), (9, 5), bounds=BOUNDS, samples=300, rng=0, obstacles=walls)


@pytest.mark.parametrize(
    "name, call",
    [
        ("start", lambda: rmdijkstra.plan(plane(), (5, 5), (9, 5), bounds=BOUNDS, samples=100, rng=0, obstacles=WALL)),
        ("goal", lambda: rmdijkstra.plan(plane(), (1, 5), (5, 3), bounds=BOUNDS, samples=100, rng=0, obstacles=WALL)),
        (
            "points",
            lambda: rmdijkstra.plan(plane(), (1, 5), (9, 5), bounds=BOUNDS, points=[(1, 1), (5, 5)], obstacles=WALL),
        ),
    ],
)
def test_a_point_inside_an_obstacle_is_refused_by_name(name, call):
    with pytest.raises(InvalidValueError, match=rf"^{name}\b.*inside an obstacle"):
        call()


def test_samples_are_drawn_outside_the_obstacles():
    planner = rmdijkstra.Planner(plane(), bounds=BOUNDS, samples=2000, rng=0, obstacles=WALL)
    assert len(planner.points) == 2000
    assert not as_obstacles(WALL).contains(planner.points[:, 0], planner.points[:, 1]).any()


def test_the_geodesic_round_a_wall_is_the_exact_path():
    result = rmdijkstra.plan(plane(), (1, 5), (9, 5), bounds=BOUNDS, method="geodesic", obstacles=WALL)
    assert result.length == pytest.approx(round_the_wall_exactly(), rel=1e-12)
    assert result.diagnostics["converged"]
    assert [next(iter(c.values())) for c in result.diagnostics["contacts"]] in (
        [(4.0, 2.0), (6.0, 2.0)],
        [(4.0, 8.0), (6.0, 8.0)],
    )


def test_the_geodesic_refuses_rules_and_polygons_over_no_data_by_name():
    with pytest.raises(InvalidValueError, match=r"obstacles given as a rule .* have no boundary"):
        rmdijkstra.plan(
            plane(),
            (1, 5),
            (9, 5),
            bounds=BOUNDS,
            method="geodesic",
            obstacles=lambda x, y: (x - 5) ** 2 + (y - 5) ** 2 < 1,
        )
    holes = np.zeros((11, 11), bool)
    holes[0, 0] = True
    dem = rmdijkstra.RasterSurface(np.zeros((11, 11)), x=np.arange(11.0), y=np.arange(11.0), mask=holes)
    with pytest.raises(InvalidValueError, match="obstacles as polygons on a raster with no-data"):
        rmdijkstra.plan(dem, (1, 5), (9, 5), method="geodesic", obstacles=WALL)


def test_on_a_geographic_raster_obstacles_are_in_longitude_and_latitude():
    import matplotlib.cbook as cbook

    dem = rmdijkstra.read_dem(cbook.get_sample_data("topobathy.npz", asfileobj=False))
    start, goal = (234.8, 49.45), (235.9, 48.65)
    lake = box(235.2, 48.9, 235.5, 49.2)  # lon/lat, across the straight route
    result = rmdijkstra.plan(dem, start, goal, graph="lattice", obstacles=lake)
    lon, lat = dem.from_plane(result.vertices[:, 0], result.vertices[:, 1])
    geographic = np.column_stack([lon, lat])
    # The plane's straight sides stand for the polygon's: within rounding of a metre, no vertex inside.
    assert not as_obstacles(lake.buffer(-1e-4)).contains(geographic[:, 0], geographic[:, 1]).any()
    free = rmdijkstra.plan(dem, start, goal, graph="lattice")
    assert result.length > free.length


# -- the command line -----------------------------------------------------------------------------------------

from test_cli import assert_one_line_error  # noqa: E402

PLANE = ["plan", "--surface", "0.3*x+0.2*y", "--bounds", "0,10,0,10"]


@pytest.fixture
def wall_file(tmp_path):
    path = tmp_path / "wall.geojson"
    path.write_text(json.dumps({"type": "Feature", "properties": {}, "geometry": mapping(WALL)}))
    return str(path)


def test_cli_plans_round_the_obstacles_in_a_geojson_file(run, wall_file):
    status, out, _ = run(
        [
            *PLANE,
            "--start",
            "1,5",
            "--goal",
            "9,5",
            "--samples",
            "300",
            "--seed",
            "0",
            "--obstacles",
            wall_file,
            "--json",
        ]
    )
    assert status == 0
    result = json.loads(out)
    vertices = np.array(result["vertices"])
    assert not as_obstacles(WALL).blocks(vertices[:-1], vertices[1:]).any()
    assert result["length"] >= round_the_wall_exactly() * (1 - 1e-12)


def test_cli_plans_the_geodesic_round_the_obstacles_in_a_geojson_file(run, wall_file):
    status, out, _ = run(
        [*PLANE, "--start", "1,5", "--goal", "9,5", "--method", "geodesic", "--obstacles", wall_file, "--json"]
    )
    assert status == 0
    assert json.loads(out)["length"] == pytest.approx(round_the_wall_exactly(), rel=1e-12)


@pytest.mark.parametrize(
    "content, extra, match",
    [
        (None, [], "--obstacles '.*missing.geojson': cannot read it"),
        ("{bad", [], "--obstacles '.*': not a GeoJSON file"),
        (json.dumps({"type": "Point", "coordinates": [1, 1]}), [], "--obstacles: Point has no area"),
        ("wall", ["--start", "5,5"], r"--start \(5.0, 5.0\) is inside an obstacle"),
    ],
)
def test_cli_bad_obstacles_are_one_line_naming_the_flag(run, tmp_path, wall_file, content, extra, match):
    path = wall_file if content == "wall" else str(tmp_path / "missing.geojson")
    if content not in (None, "wall"):
        path = str(tmp_path / "given.geojson")
        Path(path).write_text(content)
    argv = [*PLANE, "--start", "1,5", "--goal", "9,5", "--obstacles", path, *extra]
    if "--method" not in extra:
        argv += ["--samples", "100", "--seed", "0"]
    if "--start" in extra:
        argv = [*PLANE, *extra, "--goal", "9,5", "--obstacles", path, "--samples", "100", "--seed", "0"]
    line = assert_one_line_error(*run(argv))
    assert re.search(match, line), line


def test_at_utm_coordinates_the_lattice_round_a_wall_is_the_exact_path():
    """The plane and the wall shifted to (5e5, 5e6) m: the lattice at resolution 41 has nodes on the wall's
    corners, and its path round them is the visibility graph's, to rounding at those coordinates."""
    from shapely import affinity

    x0, y0 = 5e5, 5e6
    shifted = rmdijkstra.FunctionSurface(
        lambda x, y: 0.3 * (x - x0) + 0.2 * (y - y0),
        lambda x, y: (np.full(np.shape(x), 0.3), np.full(np.shape(y), 0.2)),
    )
    wall = affinity.translate(WALL, x0, y0)
    result = rmdijkstra.plan(
        shifted,
        (x0 + 1, y0 + 5),
        (x0 + 9, y0 + 5),
        bounds=(x0, x0 + 10, y0, y0 + 10),
        graph="lattice",
        resolution=41,
        obstacles=wall,
    )
    assert result.length == pytest.approx(round_the_wall_exactly(), rel=1e-9)
    assert not as_obstacles(wall).blocks(result.vertices[:-1], result.vertices[1:]).any()


def _walled_raster():
    """A flat 101 x 101 raster of 1 m cells whose rows run south, and a mask of a wall at x = 50 from
    y = 10 to y = 95: its blocked interpolation cells span x in (49, 51), y in (9, 96)."""
    dem = rmdijkstra.RasterSurface(np.zeros((101, 101)), transform=(1.0, 0, -0.5, 0, -1.0, 100.5))
    mask = np.zeros((101, 101), bool)
    mask[5:91, 50] = True  # rows 5..90 are y = 95..10
    return dem, mask


def test_a_raster_mask_is_kept_out_of_by_every_method_and_the_geodesic_is_exact():
    dem, mask = _walled_raster()
    start, goal = np.array([20.0, 50.0]), np.array([80.0, 50.0])
    # By hand: under the wall's lower end, touching the blocked cells' corners (49, 9) and (51, 9).
    exact = float(np.hypot(*(np.array([49.0, 9.0]) - start)) + 2.0 + np.hypot(*(goal - np.array([51.0, 9.0]))))
    geodesic = rmdijkstra.plan(dem, start, goal, method="geodesic", obstacles=mask)
    assert geodesic.length == pytest.approx(exact, rel=1e-9)
    for method in ("rm-dijkstra", "astar"):
        result = rmdijkstra.plan(dem, start, goal, method=method, graph="lattice", obstacles=mask)
        assert exact <= result.length <= 1.03 * exact
        assert not dem.with_obstacle_cells(mask).blocked_segments(result.vertices[:-1], result.vertices[1:]).any()
        assert result.vertices[:, 1].min() <= 9.0  # round the lower end, not through the wall


def test_a_raster_mask_of_the_wrong_shape_or_type_and_a_start_on_it_are_named():
    dem, mask = _walled_raster()
    with pytest.raises(
        rmdijkstra.InvalidValueError,
        match=r"obstacles as a mask must have the elevation's shape \(101, 101\), got \(100, 101\)",
    ):
        rmdijkstra.plan(dem, (20, 50), (80, 50), obstacles=mask[:-1])
    with pytest.raises(rmdijkstra.InvalidValueError, match="must be a boolean array"):
        rmdijkstra.plan(dem, (20, 50), (80, 50), obstacles=mask.astype(int))
    with pytest.raises(rmdijkstra.InvalidValueError, match=r"start \(50.0, 50.0\) is inside an obstacle"):
        rmdijkstra.plan(dem, (50, 50), (80, 50), obstacles=mask)
    with pytest.raises(rmdijkstra.InvalidTypeError, match="mask of a raster's cells"):
        rmdijkstra.plan("x", (2, 5), (8, 5), bounds=(0, 10, 0, 10), obstacles=mask)
    walled_off = mask.copy()
    walled_off[:, 50] = True
    with pytest.raises(
        rmdijkstra.NoPathError,
        match=r"no-data \(NaN, infinite heights, its nodata value or the mask\) walls the goal off",
    ):
        rmdijkstra.plan(dem, (20, 50), (80, 50), graph="lattice", obstacles=walled_off)
