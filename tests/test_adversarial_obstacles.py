"""Obstacles as a demanding new user gives them (issue 25, items 6, 14, 15): NaN and infinite vertices, GeoJSON
altitudes, a GeoJSON crs member, lon/lat on a projected raster, object arrays of geometries, many boxes on the
complete graph (the same edges blocked as shapely's exact test on every candidate), and the shipped walls file."""

import json
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon, box, mapping

import rmdijkstra
from rmdijkstra.errors import InvalidValueError
from rmdijkstra.limits import as_obstacles
from test_cli import assert_one_line_error

BOUNDS = (0.0, 10.0, 0.0, 10.0)
PLANE = ["plan", "--surface", "0.3*x+0.2*y", "--bounds", "0,10,0,10", "--start", "1,5", "--goal", "9,5"]
ROOT = Path(__file__).resolve().parents[1]
WALL = box(4, 2, 6, 8)


def plane():
    """z = 0.3 x + 0.2 y: every straight segment is a geodesic."""
    return rmdijkstra.FunctionSurface(
        lambda x, y: 0.3 * x + 0.2 * y, lambda x, y: (np.full(np.shape(x), 0.3), np.full(np.shape(y), 0.2))
    )


def round_the_wall():
    """The shortest path from (1, 5) to (9, 5) round WALL on the plane: over its far corners (by hand)."""

    def length(*points):
        d = np.diff(np.array(points, float), axis=0)
        return float(np.sum(np.sqrt((d**2).sum(axis=1) + (d @ [0.3, 0.2]) ** 2)))

    return min(length((1, 5), (4, 8), (6, 8), (9, 5)), length((1, 5), (4, 2), (6, 2), (9, 5)))


def feature_collection(*geometries, crs=None) -> dict:
    collection = {
        "type": "FeatureCollection",
        "features": [{"type": "Feature", "properties": {}, "geometry": g} for g in geometries],
    }
    if crs is not None:
        collection["crs"] = {"type": "name", "properties": {"name": crs}}
    return collection


def as_lists(value):
    """A GeoJSON mapping with lists, not tuples (what json writes)."""
    return json.loads(json.dumps(value))


def with_z(geometry: dict, z: float = 12.5) -> dict:
    """A GeoJSON Polygon mapping with an altitude on every position (valid RFC 7946)."""
    rings = [[[*position, z] for position in ring] for ring in as_lists(geometry)["coordinates"]]
    return {"type": "Polygon", "coordinates": rings}


# -- item 6: NaN and infinite coordinates, every input path --------------------------------------------------------

NAN_POLYGON = {"type": "Polygon", "coordinates": [[[4, 2], [6, 2], [float("nan"), 8], [4, 8], [4, 2]]]}


def bad_polygon(value, index=2, axis=0):
    """WALL with one vertex's coordinate ``value`` (shapely warns on NaN as it builds it: not this test's point)."""
    coordinates = [[4.0, 2.0], [6.0, 2.0], [6.0, 8.0], [4.0, 8.0]]
    coordinates[index][axis] = value
    with np.errstate(invalid="ignore"):
        return Polygon(coordinates)


@pytest.mark.parametrize(
    "value, named",
    [
        (lambda: bad_polygon(math.nan), r"the geometry \(Polygon\)"),
        (lambda: bad_polygon(math.inf), r"the geometry \(Polygon\)"),
        (lambda: [box(0, 0, 1, 1), bad_polygon(math.nan, 2, 1)], r"item 1 \(Polygon\)"),
        (lambda: NAN_POLYGON, r"the geometry \(Polygon\)"),
        (lambda: feature_collection(mapping(box(0, 0, 1, 1)), NAN_POLYGON), r"feature 1 \(Polygon\)"),
        (lambda: np.array([box(0, 0, 1, 1), bad_polygon(-math.inf)], dtype=object), r"item 1 \(Polygon\)"),
    ],
)
def test_a_nan_or_infinite_vertex_is_refused_naming_the_obstacle(value, named):
    given = value()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing from numpy or shapely first: the error says it all
        with pytest.raises(
            InvalidValueError,
            match=rf"obstacles: {named} has a coordinate that is not a finite "
            r"number, \(.*(nan|inf).*\); every vertex needs two finite numbers",
        ):
            as_obstacles(given, BOUNDS)


@pytest.mark.parametrize("method", ["rm-dijkstra", "geodesic"])
def test_a_nan_vertex_is_refused_by_plan_before_any_work(method):
    with pytest.raises(InvalidValueError, match="not a finite number"):
        rmdijkstra.plan(plane(), (1, 5), (9, 5), bounds=BOUNDS, method=method, obstacles=NAN_POLYGON)


@pytest.mark.parametrize("extra", [[], ["--method", "geodesic"]])
def test_cli_a_nan_vertex_in_the_file_is_one_line_naming_the_flag(run, tmp_path, extra):
    path = tmp_path / "nan.geojson"
    path.write_text(json.dumps(feature_collection(NAN_POLYGON)))  # json writes NaN, and reads it back
    line = assert_one_line_error(*run([*PLANE, "--obstacles", str(path), *extra]))
    assert re.search(
        r"--obstacles: feature 0 \(Polygon\) has a coordinate that is not a finite number, "
        r"\([-\d.e]+|nan, [-\d.e]+|nan\)",
        line,
    ), line
    assert "np.float64" not in line  # the coordinate as the user wrote it, not numpy's repr


def test_an_object_array_of_geometries_is_polygons_not_a_mask():
    boxes = shapely.box([4.0, 0.0], [2.0, 0.0], [6.0, 1.0], [8.0, 1.0])  # what shapely's vectorised box gives
    obstacles = as_obstacles(boxes, BOUNDS)
    assert obstacles.kind == "polygons" and obstacles.count == 2
    result = rmdijkstra.plan(plane(), (1, 5), (9, 5), bounds=BOUNDS, method="geodesic", obstacles=boxes)
    assert result.length == pytest.approx(round_the_wall(), rel=1e-12)


@pytest.mark.parametrize("raster", [False, True])
def test_an_array_of_vertices_is_refused_with_the_polygon_to_make_of_it(raster):
    vertices = np.array([[4, 2], [6, 2], [6, 8], [4, 8]], float)
    surface = rmdijkstra.RasterSurface(np.zeros((11, 11)), x=np.arange(11.0), y=np.arange(11.0)) if raster else plane()
    with pytest.raises(
        rmdijkstra.InvalidTypeError,
        match=r"an array of shape \(4, 2\) of float64 looks like a "
        r"polygon's vertices: give shapely.Polygon\(vertices\)",
    ):
        rmdijkstra.plan(surface, (1, 5), (9, 5), bounds=BOUNDS, graph="lattice", obstacles=vertices)


# -- item 6: [x, y, z] positions -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "method, options",
    [
        ("geodesic", {}),
        ("rm-dijkstra", {"graph": "lattice", "resolution": 41}),
        ("rm-dijkstra", {"samples": 600, "rng": 0}),
    ],
)
def test_positions_with_an_altitude_plan_as_the_footprint_does(method, options):
    flat = rmdijkstra.plan(plane(), (1, 5), (9, 5), bounds=BOUNDS, method=method, obstacles=mapping(WALL), **options)
    raised = rmdijkstra.plan(
        plane(),
        (1, 5),
        (9, 5),
        bounds=BOUNDS,
        method=method,
        obstacles=feature_collection(with_z(mapping(WALL))),
        **options,
    )
    assert raised.length == flat.length
    np.testing.assert_array_equal(raised.vertices, flat.vertices)


def test_the_geodesic_round_a_3d_shapely_polygon_is_the_exact_path():
    wall = Polygon([(4, 2, 1.0), (6, 2, 1.0), (6, 8, 3.0), (4, 8, 3.0)])
    result = rmdijkstra.plan(plane(), (1, 5), (9, 5), bounds=BOUNDS, method="geodesic", obstacles=wall)
    assert result.length == pytest.approx(round_the_wall(), rel=1e-12)


def test_cli_the_geodesic_round_a_file_with_altitudes(run, tmp_path):
    path = tmp_path / "walls-z.geojson"
    path.write_text(json.dumps(feature_collection(with_z(mapping(WALL)))))
    status, out, err = run([*PLANE, "--method", "geodesic", "--obstacles", str(path), "--json"])
    assert status == 0, err
    assert json.loads(out)["length"] == pytest.approx(round_the_wall(), rel=1e-12)


# -- item 6: a GeoJSON crs member ----------------------------------------------------------------------------------

UTM_X = 500_000.0 + 10.0 * np.arange(41)
UTM_Y = 4_100_000.0 + 10.0 * np.arange(41)
UTM_WALL = box(UTM_X[15] + 3.3, UTM_Y[8] + 3.3, UTM_X[25] - 3.3, UTM_Y[32] - 3.3)  # off the lattice's lines
UTM_ENDS = ((float(UTM_X[5]), float(UTM_Y[20])), (float(UTM_X[35]), float(UTM_Y[20])))


def utm_dem():
    return rmdijkstra.RasterSurface(np.zeros((41, 41)), x=UTM_X, y=UTM_Y, crs="EPSG:32610")


def in_crs(geometry, crs: str) -> dict:
    """``geometry`` (UTM 10N) as a GeoJSON mapping in ``crs`` (pyproj), lists of floats."""
    import pyproj

    transformer = pyproj.Transformer.from_crs("EPSG:32610", crs, always_xy=True)
    moved = shapely.transform(geometry, lambda xy: np.column_stack(transformer.transform(xy[:, 0], xy[:, 1])))
    return as_lists(mapping(moved))


@pytest.fixture(scope="module")
def utm_wall_lengths() -> tuple[float, float]:
    """The lattice path's length on utm_dem() round UTM_WALL given in the raster's own CRS, and with no wall:
    what each CRS's case below is compared with, planned once for all of them."""
    dem = utm_dem()
    mine = rmdijkstra.plan(dem, *UTM_ENDS, graph="lattice", obstacles=UTM_WALL)
    free = rmdijkstra.plan(dem, *UTM_ENDS, graph="lattice")
    return mine.length, free.length


@pytest.mark.parametrize("crs", ["EPSG:3857", "OGC:CRS84", "EPSG:4326", "EPSG:32610", "urn:ogc:def:crs:EPSG::3857"])
def test_a_crs_member_is_honoured_by_transforming_into_the_rasters_crs(crs, utm_wall_lengths):
    """The wall given in another CRS, marked so: the same path as the wall given in the raster's own."""
    dem = utm_dem()
    mine_length, free_length = utm_wall_lengths
    if crs == "EPSG:4326":  # its axes are latitude, longitude; GeoJSON's positions are longitude, latitude all the same
        given = feature_collection(in_crs(UTM_WALL, "OGC:CRS84"), crs="EPSG:4326")
    else:
        given = feature_collection(in_crs(UTM_WALL, crs.replace("urn:ogc:def:crs:EPSG::", "EPSG:")), crs=crs)
    theirs = rmdijkstra.plan(dem, *UTM_ENDS, graph="lattice", obstacles=given)
    assert theirs.length == pytest.approx(mine_length, rel=1e-9) and theirs.length > 1.2 * free_length


class GeoFrameLike:
    """What a GeoDataFrame offers: __geo_interface__ without a crs member (RFC 7946), and .crs beside it."""

    def __init__(self, collection, crs):
        import pyproj

        self.__geo_interface__, self.crs = collection, pyproj.CRS(crs)


def test_a_geodataframes_own_crs_is_honoured_as_a_member_would_be(utm_wall_lengths):
    dem = utm_dem()
    frame = GeoFrameLike(feature_collection(in_crs(UTM_WALL, "EPSG:3857")), "EPSG:3857")
    theirs = rmdijkstra.plan(dem, *UTM_ENDS, graph="lattice", obstacles=frame)
    assert theirs.length == pytest.approx(utm_wall_lengths[0], rel=1e-9)
    with pytest.raises(
        InvalidValueError,
        match=r"carry a CRS \('WGS 84 / Pseudo-Mercator'\) but the surface has no "
        "CRS to transform them into",
    ):
        rmdijkstra.plan(plane(), (1, 5), (9, 5), bounds=BOUNDS, obstacles=frame)


def test_a_crs_member_on_a_feature_is_honoured_too():
    dem = utm_dem()
    feature = {
        "type": "Feature",
        "properties": {},
        "geometry": in_crs(UTM_WALL, "EPSG:3857"),
        "crs": {"type": "name", "properties": {"name": "EPSG:3857"}},
    }
    obstacles = as_obstacles(feature, (UTM_X[0], UTM_X[-1], UTM_Y[0], UTM_Y[-1]), surface=dem)
    assert shapely.hausdorff_distance(obstacles.geometry, UTM_WALL) < 1e-6  # metres
    assert shapely.hausdorff_distance(obstacles.geometry, shapely.geometry.shape(feature["geometry"])) > 1e5


@pytest.mark.parametrize(
    "member, match",
    [
        ({"type": "name", "properties": {"name": "EPSG:999999"}}, "names 'EPSG:999999', which pyproj does not know"),
        (
            {"type": "link", "properties": {"href": "http://example.com/crs", "type": "proj4"}},
            r"the GeoJSON crs member must be named",
        ),
        ("EPSG:3857", "the GeoJSON crs member must be named"),
    ],
)
def test_a_crs_member_pyproj_cannot_read_is_refused_by_name(member, match):
    collection = feature_collection(in_crs(UTM_WALL, "EPSG:3857"))
    collection["crs"] = member
    with pytest.raises(InvalidValueError, match=match):
        rmdijkstra.plan(utm_dem(), *UTM_ENDS, graph="lattice", obstacles=collection)


def test_a_crs_member_on_a_surface_without_a_crs_is_refused_with_the_reason():
    collection = feature_collection(mapping(WALL), crs="EPSG:3857")
    with pytest.raises(
        InvalidValueError,
        match=r"carry a GeoJSON crs member .* but the surface has no CRS to "
        r"transform them into: remove it if the coordinates are the planner's x and y",
    ):
        rmdijkstra.plan(plane(), (1, 5), (9, 5), bounds=BOUNDS, obstacles=collection)


def test_cli_a_crs_member_on_a_surface_without_a_crs_is_one_line(run, tmp_path):
    path = tmp_path / "walls-3857.geojson"
    path.write_text(json.dumps(feature_collection(mapping(WALL), crs="EPSG:3857")))
    line = assert_one_line_error(*run([*PLANE, "--obstacles", str(path)]))
    assert "--obstacles carry a GeoJSON crs member" in line and "has no CRS" in line, line


def utm_dem_file(tmp_path) -> str:
    """utm_dem() as a .npy with its JSON side file (transform and CRS), for the command line."""
    np.save(tmp_path / "utm.npy", np.zeros((41, 41)))
    (tmp_path / "utm.json").write_text(
        json.dumps({"transform": [10.0, 0, UTM_X[0] - 5, 0, -10.0, UTM_Y[-1] + 5], "crs": "EPSG:32610"})
    )
    return str(tmp_path / "utm.npy")


def test_cli_a_file_in_web_mercator_with_its_crs_member_goes_round_the_wall(run, tmp_path):
    dem = utm_dem_file(tmp_path)
    mine, theirs = tmp_path / "utm.geojson", tmp_path / "mercator.geojson"
    mine.write_text(json.dumps(feature_collection(as_lists(mapping(UTM_WALL)))))
    theirs.write_text(json.dumps(feature_collection(in_crs(UTM_WALL, "EPSG:3857"), crs="EPSG:3857")))
    lengths = []
    for path in (mine, theirs):
        status, out, err = run(
            [
                "plan",
                "--dem",
                dem,
                "--start",
                f"{UTM_ENDS[0][0]!r},{UTM_ENDS[0][1]!r}",
                "--goal",
                f"{UTM_ENDS[1][0]!r},{UTM_ENDS[1][1]!r}",
                "--graph",
                "lattice",
                "--obstacles",
                str(path),
                "--json",
            ]
        )
        assert status == 0, err
        lengths.append(json.loads(out)["length"])
    assert lengths[1] == pytest.approx(lengths[0], rel=1e-9)


def test_lonlat_inside_a_projected_raster_is_refused_with_the_member_to_type():
    lonlat = in_crs(UTM_WALL, "OGC:CRS84")
    with pytest.raises(
        InvalidValueError,
        match=r"obstacles lie entirely outside the bounds .* in the raster's CRS "
        r"'WGS 84 / UTM zone 10N', but inside them read as WGS 84 longitude "
        r"and latitude: .*\"crs\": \{\"type\": \"name\", \"properties\": "
        r"\{\"name\": \"OGC:CRS84\"\}\}.*EPSG:32610",
    ):
        rmdijkstra.plan(utm_dem(), *UTM_ENDS, graph="lattice", obstacles=lonlat)


def test_cli_lonlat_inside_a_projected_raster_is_one_line_and_the_marked_file_runs(run, tmp_path):
    dem = utm_dem_file(tmp_path)
    path = tmp_path / "lonlat.geojson"
    ends = [
        "--start",
        f"{UTM_ENDS[0][0]!r},{UTM_ENDS[0][1]!r}",
        "--goal",
        f"{UTM_ENDS[1][0]!r},{UTM_ENDS[1][1]!r}",
        "--graph",
        "lattice",
    ]
    path.write_text(json.dumps(feature_collection(in_crs(UTM_WALL, "OGC:CRS84"))))
    line = assert_one_line_error(*run(["plan", "--dem", dem, *ends, "--obstacles", str(path)]))
    assert (
        line.startswith("rmdijkstra plan: error: --obstacles lie entirely outside the bounds") and "OGC:CRS84" in line
    )
    path.write_text(json.dumps(feature_collection(in_crs(UTM_WALL, "OGC:CRS84"), crs="OGC:CRS84")))  # the remedy
    status, _, err = run(["plan", "--dem", dem, *ends, "--obstacles", str(path)])
    assert status == 0, err


def test_obstacles_outside_and_not_lonlat_inside_still_only_warn():
    far = box(UTM_X[0] + 5000, UTM_Y[0], UTM_X[0] + 5100, UTM_Y[0] + 100)
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="entirely outside the bounds"):
        result = rmdijkstra.plan(utm_dem(), *UTM_ENDS, graph="lattice", obstacles=far)
    assert result.length == pytest.approx(UTM_ENDS[1][0] - UTM_ENDS[0][0], rel=1e-12)


def test_on_a_geographic_raster_a_mercator_member_is_brought_to_its_lonlat():
    """topobathy (lon/lat): a lake given in Web Mercator with its member blocks as the lake in lon/lat does."""
    import matplotlib.cbook as cbook
    import pyproj

    dem = rmdijkstra.read_dem(cbook.get_sample_data("topobathy.npz", asfileobj=False))
    lake = box(235.2 - 360, 48.9, 235.5 - 360, 49.2)
    mercator = pyproj.Transformer.from_crs("OGC:CRS84", "EPSG:3857", always_xy=True)
    given = shapely.transform(lake, lambda xy: np.column_stack(mercator.transform(xy[:, 0], xy[:, 1])))
    bounds = rmdijkstra.planner.plane_bounds(dem, None)
    mine = rmdijkstra.planner.plane_obstacles(dem, bounds, lake)
    theirs = rmdijkstra.planner.plane_obstacles(
        dem, bounds, feature_collection(as_lists(mapping(given)), crs="EPSG:3857")
    )
    assert shapely.hausdorff_distance(theirs.geometry, mine.geometry) < 1e-6  # plane metres


# -- item 14: many polygons, the same edges blocked ------------------------------------------------------------------


def reference_blocks(parts, a, b) -> np.ndarray:
    """The exact test the old code made: every part the segment's tree query meets, shapely's relate_pattern."""
    tree = shapely.STRtree(parts)
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    blocked = np.zeros(len(a), bool)
    line, part = tree.query(lines, predicate="intersects")
    enters = shapely.relate_pattern(lines[line], parts[part], "T********")
    blocked[np.unique(line[enters])] = True
    points = np.hypot(*(b - a).T) == 0
    blocked[points] = shapely.contains_xy(shapely.union_all(parts), a[points, 0], a[points, 1])
    return blocked


def random_boxes(rng, count, side, extent=10.0, origin=(0.0, 0.0)):
    centres = rng.uniform(0, extent, (count, 2)) + origin
    return shapely.box(*(centres - side / 2).T, *(centres + side / 2).T)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(17, 120), st.floats(0.05, 1.5))
def test_among_many_boxes_the_pieces_block_exactly_what_shapely_does(seed, count, side):
    """More parts than the circle screen takes: every segment (long, short, along sides, through corners)
    blocked or not exactly as shapely's test of the whole segment against every part says."""
    rng = np.random.default_rng(seed)
    boxes = random_boxes(rng, count, side)
    obstacles = as_obstacles(list(boxes), BOUNDS)
    parts = shapely.get_parts(obstacles.geometry)
    a, b = rng.uniform(-1, 11, (300, 2)), rng.uniform(-1, 11, (300, 2))
    # Segments along the boxes' sides and from corner to corner, where touching is not entering.
    corners = shapely.get_coordinates(shapely.get_exterior_ring(boxes[:20])).reshape(-1, 5, 2)[:, :4]
    a = np.vstack([a, corners[:, 0], corners[:, 0], corners[:, 1], a[:10]])
    b = np.vstack([b, corners[:, 1], corners[:, 2], corners[:, 3], a[:10]])  # (the last ten: points)
    expected = reference_blocks(parts, a, b)
    np.testing.assert_array_equal(obstacles.blocks(a, b), expected)
    np.testing.assert_array_equal(obstacles.blocks(b, a), expected)  # either way along it


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_among_discs_and_rings_the_pieces_block_exactly_what_shapely_does(seed):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0, 10, (40, 2))
    radii = rng.uniform(0.05, 0.6, 40)
    shapes = [
        Point(*c).buffer(r) if i % 3 else Point(*c).buffer(r).difference(Point(*c).buffer(r / 2))
        for i, (c, r) in enumerate(zip(centres, radii))
    ]
    obstacles = as_obstacles(shapes, BOUNDS)
    parts = shapely.get_parts(obstacles.geometry)
    a, b = rng.uniform(-1, 11, (400, 2)), rng.uniform(-1, 11, (400, 2))
    np.testing.assert_array_equal(obstacles.blocks(a, b), reference_blocks(parts, a, b))


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_long_segments_past_a_small_cluster_are_cut_only_where_it_is(seed):
    """A cluster of 100 boxes in a unit square and segments up to 10^5 long across and past it: the pieces
    cover only the stretch inside the cluster's box (not 10^5 / piece of them), with the same answers."""
    rng = np.random.default_rng(seed)
    boxes = random_boxes(rng, 100, 0.03, 1.0)
    obstacles = as_obstacles(list(boxes), (-1e5, 1e5, -1e5, 1e5))
    a = rng.uniform(-1e5, 1e5, (200, 2))
    b = np.vstack([-a[:100] + rng.uniform(0, 1, (100, 2)), rng.uniform(0, 1, (100, 2))])  # through it, into it
    corners = shapely.get_coordinates(shapely.get_exterior_ring(boxes[:10])).reshape(-1, 5, 2)
    a = np.vstack([a, corners[:, 0] + (corners[:, 0] - corners[:, 2]) * 1e5])  # along a diagonal, into a corner
    b = np.vstack([b, corners[:, 0]])
    pieces = pieces_per_segment_inside(obstacles, a, b)
    assert pieces.max() < 100
    np.testing.assert_array_equal(obstacles.blocks(a, b), reference_blocks(shapely.get_parts(obstacles.geometry), a, b))


def pieces_per_segment_inside(obstacles, a, b) -> np.ndarray:
    """How many pieces the march cuts each segment into (its stretch in the obstacles' box)."""
    from rmdijkstra.limits._along import pieces_per_segment

    enter, leave = obstacles._inside_envelope(a, b)
    d = b - a
    return np.where(
        leave >= enter, pieces_per_segment(a + enter[:, None] * d, a + leave[:, None] * d, obstacles._piece), 0
    )


def test_the_complete_graphs_edges_among_2000_boxes_are_blocked_as_before():
    """Every edge of a 100-node complete graph among 2,000 boxes: the same as the old whole-segment test.

    (4,950 edges; the reference's whole-segment test is nearly all the time, so 100 nodes rather than 150.)"""
    rng = np.random.default_rng(7)
    obstacles = as_obstacles(list(random_boxes(rng, 2000, 0.03)), BOUNDS)
    nodes = rng.uniform(0, 10, (100, 2))
    i, j = np.triu_indices(len(nodes), 1)
    blocked = obstacles.blocks(nodes[i], nodes[j])
    assert 0.2 < blocked.mean() < 0.95  # a field where both answers are common
    np.testing.assert_array_equal(blocked, reference_blocks(shapely.get_parts(obstacles.geometry), nodes[i], nodes[j]))


@pytest.mark.parametrize("origin, extent", [((500_000.0, 5_200_000.0), 1000.0), ((500_000.0, 5_200_000.0), 0.01)])
def test_among_many_boxes_at_utm_coordinates_the_same_edges_are_blocked(origin, extent):
    rng = np.random.default_rng(3)
    boxes = random_boxes(rng, 200, 0.04 * extent, extent, origin)
    bounds = (origin[0], origin[0] + extent, origin[1], origin[1] + extent)
    obstacles = as_obstacles(list(boxes), bounds)
    a = rng.uniform(0, extent, (2000, 2)) + origin
    b = rng.uniform(0, extent, (2000, 2)) + origin
    corners = shapely.get_coordinates(shapely.get_exterior_ring(boxes[:50])).reshape(-1, 5, 2)
    a, b = np.vstack([a, corners[:, 0]]), np.vstack([b, corners[:, 1]])  # along a side: touching
    np.testing.assert_array_equal(obstacles.blocks(a, b), reference_blocks(shapely.get_parts(obstacles.geometry), a, b))


def test_many_polygons_union_as_union_all_does_overlaps_merged_and_the_rest_as_given():
    rng = np.random.default_rng(11)
    boxes = list(random_boxes(rng, 600, 0.3))  # above the direct union's count; some overlap
    obstacles = as_obstacles(boxes, BOUNDS)
    reference = shapely.union_all(boxes)
    assert obstacles.count == len(shapely.get_parts(reference))
    assert shapely.area(shapely.symmetric_difference(obstacles.geometry, reference)) < 1e-12
    assert shapely.is_valid(obstacles.geometry)
    x, y = rng.uniform(0, 10, (2, 5000))
    np.testing.assert_array_equal(obstacles.contains(x, y), shapely.contains_xy(reference, x, y))


def test_the_complete_graph_plans_round_3000_boxes_as_it_does_round_their_union():
    """Thousands of boxes on the default graph: the path keeps out, and is the one the union gives (the same
    obstacle, one polygon per part), so the pieces changed no answer.

    3,000 boxes (about as much area as 20,000 of side 0.012 covered; more parts than ``_WALLED_PARTS``):
    the scale itself is benchmarks/bench_limits.py's ``boxes`` table, not a test's."""
    s = rmdijkstra.scenario("one-peak")
    rng = np.random.default_rng(0)
    boxes = random_boxes(rng, 3000, 0.03, 12.0, (-1.0, -1.0))
    ends = shapely.points(np.array([s.start, s.goal]))
    boxes = boxes[~shapely.dwithin(boxes[:, None], ends[None, :], 0.05).any(axis=1)]
    result = rmdijkstra.plan(s.surface, s.start, s.goal, bounds=s.bounds, rng=0, obstacles=list(boxes))
    obstacles = as_obstacles(list(boxes), s.bounds)
    assert obstacles.count > 2000  # thousands of parts, past the free-space-regions test of walled ends
    assert not obstacles.blocks(result.vertices[:-1], result.vertices[1:]).any()
    free = rmdijkstra.plan(s.surface, s.start, s.goal, bounds=s.bounds, rng=0)
    assert result.length > free.length


# -- item 15: the README's walls file ---------------------------------------------------------------------------------

WALLS = ROOT / "docs" / "examples" / "walls.geojson"


def test_the_shipped_walls_file_holds_the_readmes_two_obstacles():
    collection = json.loads(WALLS.read_text())
    assert collection["type"] == "FeatureCollection" and len(collection["features"]) == 2
    obstacles = as_obstacles(collection, (-1, 11, -1, 11))
    expected = shapely.union_all([box(1, 3, 6, 4), Point(7, 6).buffer(1.5)])
    assert shapely.area(shapely.symmetric_difference(obstacles.geometry, expected)) == 0.0
    assert "--obstacles docs/examples/walls.geojson" in (ROOT / "README.md").read_text()


def test_cli_the_walls_file_gives_the_python_examples_length(run):
    from shapely.geometry import Point as P

    peak = rmdijkstra.scenario("one-peak")
    python = rmdijkstra.plan(
        peak.surface,
        peak.start,
        peak.goal,
        bounds=peak.bounds,
        samples=2000,
        rng=0,
        obstacles=[box(1, 3, 6, 4), P(7, 6).buffer(1.5)],
    )
    status, out, err = run(
        ["plan", "--scenario", "one-peak", "--samples", "2000", "--seed", "0", "--obstacles", str(WALLS), "--json"]
    )
    assert status == 0, err
    assert json.loads(out)["length"] == python.length and round(python.length, 4) == 15.2235


# -- a reviewer's faults after issue 25 (F3, F11, F7): lat/lon order, the warning's extent, CLI words -------------

TOPO_LAKE = box(235.2, 48.9, 235.5, 49.2)  # a lake on topobathy's land, in its longitudes (0..360)
TOPO_ENDS = ["--start", "234.8,49.45", "--goal", "235.9,48.65", "--graph", "lattice", "--cell-step", "2"]


def topobathy_path() -> str:
    import matplotlib.cbook as cbook

    return cbook.get_sample_data("topobathy.npz", asfileobj=False)


@pytest.fixture(scope="module")
def topo_dem():
    """topobathy read once for the tests below that plan on it (a RasterSurface is not changed by planning)."""
    return rmdijkstra.read_dem(topobathy_path())


def swapped(geometry) -> dict:
    """A polygon's GeoJSON with its positions [y, x]: [lat, lon], the classic mistake."""
    return as_lists(mapping(shapely.transform(geometry, lambda xy: xy[:, ::-1])))


@pytest.mark.parametrize("crs", [None, "EPSG:4326", "OGC:CRS84"])
@pytest.mark.parametrize(
    "lake", [TOPO_LAKE, shapely.affinity.translate(TOPO_LAKE, -360.0)], ids=["0..360", "-180..180"]
)
def test_lat_lon_swapped_obstacles_on_a_geographic_raster_are_refused_naming_the_feature(crs, lake, topo_dem):
    """[lat, lon] positions (latitude 235 out of range) were projected to NaN and dropped with numpy warnings."""
    dem = topo_dem
    collection = feature_collection(box(235.0, 48.7, 235.1, 48.8).__geo_interface__, swapped(lake), crs=crs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy "invalid value" on the way
        with pytest.raises(
            InvalidValueError,
            match=r"^obstacles: feature 1 has the vertex \((48\.9|49\.2), "
            r"-?\d+\.?\d*\), which is not a longitude and latitude .*"
            r"\[longitude, latitude\].*\[latitude, longitude\]\?",
        ):
            rmdijkstra.plan(
                dem, (234.8, 49.45), (235.9, 48.65), graph="lattice", cell_step=2, obstacles=as_lists(collection)
            )


def test_a_latitude_out_of_range_that_does_not_read_as_swapped_gets_no_swap_hint(topo_dem):
    dem = topo_dem
    wild = box(235.2, 95.0, 235.5, 96.0)  # no latitude either way round
    with pytest.raises(
        InvalidValueError,
        match=r"^obstacles: the geometry has the vertex \(235\.\d+, 9[56]\), which "
        r"is not a longitude and latitude",
    ) as caught:
        rmdijkstra.plan(dem, (234.8, 49.45), (235.9, 48.65), graph="lattice", cell_step=2, obstacles=wild)
    assert "swapped" not in str(caught.value)


def test_the_right_order_of_the_same_lake_still_blocks_it(topo_dem):
    """The neighbour of the refused case: [lon, lat] positions, with or without the EPSG:4326 member, block."""
    dem = topo_dem
    bounds = rmdijkstra.planner.plane_bounds(dem, None)
    plain = rmdijkstra.planner.plane_obstacles(dem, bounds, TOPO_LAKE)
    marked = rmdijkstra.planner.plane_obstacles(
        dem, bounds, feature_collection(as_lists(mapping(TOPO_LAKE)), crs="EPSG:4326")
    )
    assert shapely.hausdorff_distance(plain.geometry, marked.geometry) < 1e-6  # lon, lat for both (always_xy)
    assert plain.geometry.area > 0


@pytest.mark.parametrize("crs", [None, "EPSG:4326"])
def test_cli_lat_lon_swapped_obstacles_are_one_line_rc_2(run, tmp_path, crs):
    path = tmp_path / "swapped.geojson"
    path.write_text(json.dumps(feature_collection(swapped(TOPO_LAKE), crs=crs)))
    line = assert_one_line_error(
        *run(["plan", "--dem", topobathy_path(), "--mask-below", "0", *TOPO_ENDS, "--obstacles", str(path)])
    )
    assert line.startswith("rmdijkstra plan: error: --obstacles: feature 0 has the vertex (")
    assert "[longitude, latitude]" in line and "[latitude, longitude]" in line


@pytest.mark.parametrize("crs", [None, "EPSG:4326"])
def test_obstacles_outside_a_geographic_raster_warn_with_its_lonlat_extent(crs, topo_dem):
    """F11: the warning gave the local projection's metres (-149233...), which the user never typed."""
    dem = topo_dem
    lon0, lon1, lat0, lat1 = dem.footprint
    far = shapely.affinity.translate(TOPO_LAKE, 10.0)  # ten degrees east of the raster
    given = far if crs is None else feature_collection(as_lists(mapping(far)), crs=crs)
    with pytest.warns(rmdijkstra.RMDijkstraWarning) as caught:
        rmdijkstra.plan(dem, (234.8, 49.45), (235.9, 48.65), graph="lattice", cell_step=2, obstacles=given)
    message = next(str(w.message) for w in caught if "entirely outside" in str(w.message))
    assert message.startswith(
        f"obstacles lie entirely outside the raster's extent, longitude {lon0:.12g} to "
        f"{lon1:.12g} and latitude {lat0:.12g} to {lat1:.12g}: they change nothing"
    )
    assert "-149233" not in message and "bounds" not in message
    # The CRS question only where no crs member said which CRS they are in.
    assert ("CRS" in message.split("nothing", 1)[1]) is (crs is None)


def test_obstacles_outside_a_projected_raster_with_a_member_are_not_asked_their_crs(tmp_path):
    far = box(UTM_X[0] + 5000, UTM_Y[0], UTM_X[0] + 5100, UTM_Y[0] + 100)
    given = feature_collection(as_lists(mapping(far)), crs="EPSG:32610")
    with pytest.warns(
        rmdijkstra.RMDijkstraWarning,
        match=r"entirely outside the bounds \(.*\): they change "
        r"nothing$",
    ):
        rmdijkstra.plan(utm_dem(), *UTM_ENDS, graph="lattice", obstacles=given)


def test_a_crs_member_on_a_surface_without_one_names_the_api_words_in_python():
    member = feature_collection(as_lists(mapping(WALL)), crs="EPSG:3857")
    with pytest.raises(
        InvalidValueError,
        match=r"^obstacles carry a GeoJSON crs member .* plan on a raster with a "
        r"CRS \(read_dem\(path\)\)$",
    ):
        rmdijkstra.plan(plane(), (1, 5), (9, 5), bounds=BOUNDS, obstacles=member)


def test_cli_a_crs_member_with_surface_names_the_flags_not_read_dem(run, tmp_path):
    """F7: the command-line user was told "(read_dem, --dem)": an API word they cannot type."""
    path = tmp_path / "m.geojson"
    path.write_text(json.dumps(feature_collection(as_lists(mapping(WALL)), crs="EPSG:3857")))
    line = assert_one_line_error(*run([*PLANE, "--obstacles", str(path)]))
    assert line.endswith("plan on a raster with a CRS (--dem instead of --surface)") and "read_dem" not in line


@pytest.mark.parametrize("crs", ["EPSG:4326", "OGC:CRS84"])
def test_lat_lon_swapped_obstacles_with_a_member_on_a_projected_raster_say_the_order(crs):
    """The same mistake on a projected raster: the transform fails, and the message says why it most likely did."""
    lonlat = shapely.transform(
        UTM_WALL,
        lambda xy: np.column_stack(pyproj_transformer("EPSG:32610", "OGC:CRS84").transform(xy[:, 0], xy[:, 1])),
    )
    given = feature_collection(swapped(lonlat), crs=crs)
    with pytest.raises(
        InvalidValueError,
        match=r"cannot be transformed .*\[longitude, latitude\], even for EPSG:4326: "
        r"are these \[latitude, longitude\]\?$",
    ):
        rmdijkstra.plan(utm_dem(), *UTM_ENDS, graph="lattice", obstacles=given)


def pyproj_transformer(source, target):
    import pyproj

    return pyproj.Transformer.from_crs(source, target, always_xy=True)
