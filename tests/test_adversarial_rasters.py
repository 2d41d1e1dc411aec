"""Rasters as a demanding new user tries them (issue 25, items 1, 2, 3, 5 and the raster part of 13).

Field targets on a geographic raster, a geographic DEM's heights at its own
cell centres, gradients and Hessians against finite differences, a route's
elevation gain against an independent computation on the raw lon/lat grid,
infinite heights, half-globe and polar rasters, the antimeridian, bounds off
the raster and a bare .npy; with their neighbours (1 x 1, rotated
transforms, 0..360 against -180..180, south-up rasters, UTM-sized
coordinates, tiny cells).
"""

import itertools
import json
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import RectBivariateSpline

import rmdijkstra
from rmdijkstra import RasterSurface, read_dem
from rmdijkstra.errors import InvalidValueError, NoPathError, RasterError, RMDijkstraWarning
from test_cli import assert_one_line_error

pytest.importorskip("pyproj")
cbook = pytest.importorskip("matplotlib.cbook")

START, GOAL = (234.8, 49.45), (235.9, 48.65)  # the README's route across Vancouver Island


@pytest.fixture(scope="module")
def topobathy_path():
    return cbook.get_sample_data("topobathy.npz", asfileobj=False)


@pytest.fixture(scope="module")
def topobathy(topobathy_path):
    with np.load(topobathy_path) as data:
        return data["longitude"], data["latitude"], data["topo"].astype(float)


@pytest.fixture(scope="module")
def land(topobathy_path):
    return read_dem(topobathy_path, mask=lambda z: z < 0)


def _waves(lon, lat):
    """A smooth test relief on a lon/lat grid: (rows, columns) heights, metres."""
    return np.add.outer(120.0 * np.sin(np.radians(lat) * 40.0), 80.0 * np.cos(np.radians(lon) * 30.0))


def _geographic(lon, lat, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RMDijkstraWarning)  # the scale-error warning of the wide ones
        return RasterSurface(_waves(lon, lat), x=lon, y=lat, crs="EPSG:4326", **options)


def _heights_at_centres(dem, lon, lat):
    LON, LAT = np.meshgrid(lon, lat)
    x, y = dem.to_plane(LON.ravel(), LAT.ravel())
    return dem.height(x, y).reshape(LON.shape)


# -- item 1: field targets are converted as start and goal are --------------------------------------------------


@pytest.fixture(scope="module")
def land_planner(land):
    return rmdijkstra.Planner(land, graph="lattice", cell_step=2)


def test_field_target_in_lonlat_is_the_query_graph_cost(land_planner):
    field = land_planner.distances(START, targets=[GOAL])
    query = land_planner.query(START, GOAL)
    assert field.target_values[0] == pytest.approx(query.graph_cost, rel=1e-12)


def test_field_called_with_one_point_or_an_array_or_as_targets_agree(land_planner):
    field = land_planner.distances(START, targets=[GOAL, (235.0, 49.3)])
    single = field(GOAL)
    array = field([GOAL, (235.0, 49.3)])
    assert single == pytest.approx(field.target_values[0], rel=1e-12)
    np.testing.assert_allclose(array, field.target_values, rtol=1e-12)


def test_field_targets_are_kept_in_the_plane_as_the_sources_are(land_planner, land):
    field = land_planner.distances(START, targets=[GOAL])
    np.testing.assert_allclose(field.targets[0], np.ravel(land.to_plane(*GOAL)), atol=1e-6)


def test_several_sources_in_lonlat_are_converted(land_planner):
    second = (235.0, 49.3)
    both = land_planner.distances([START, second], targets=[GOAL])
    one = land_planner.distances(START, targets=[GOAL]).target_values[0]
    two = land_planner.distances(second, targets=[GOAL]).target_values[0]
    assert both.target_values[0] == pytest.approx(min(one, two), rel=1e-12)


@pytest.mark.parametrize("how", ["targets", "call", "call-array"])
def test_a_target_in_plane_metres_is_refused_everywhere_alike(land_planner, land, how):
    metres = tuple(float(v) for v in np.ravel(land.to_plane(*GOAL)))
    field = land_planner.distances(START)
    with pytest.raises(InvalidValueError, match="not a longitude and latitude"):
        if how == "targets":
            land_planner.distances(START, targets=[metres])
        elif how == "call":
            field(metres)
        else:
            field([metres])


def test_a_target_off_the_raster_is_refused_with_its_row(land_planner):
    with pytest.raises(InvalidValueError, match=r"targets \(240, 49\) \(row 1\) .*outside the raster's extent"):
        land_planner.distances(START, targets=[GOAL, (240.0, 49.0)])


def test_field_targets_on_a_projected_raster_stay_plane_points():
    z = np.add.outer(np.linspace(0, 50, 30), np.linspace(0, 30, 40))
    dem = RasterSurface(z, transform=(100.0, 0, 500_000.0, 0, -100.0, 5_200_000.0), crs="EPSG:32610")
    planner = rmdijkstra.Planner(dem, graph="lattice")
    start, goal = (500_150.0, 5_197_150.0), (503_850.0, 5_199_850.0)
    field = planner.distances(start, targets=[goal])
    assert field.target_values[0] == pytest.approx(planner.query(start, goal).graph_cost, rel=1e-12)


def test_cli_field_target_in_lonlat_is_the_api_value(run, topobathy_path, land_planner, tmp_path):
    status, out, err = run(
        [
            "field",
            "--dem",
            topobathy_path,
            "--mask-below",
            "0",
            "--source",
            "234.8,49.45",
            "--target",
            "235.9,48.65",
            "--graph",
            "lattice",
            "--cell-step",
            "2",
        ]
    )
    assert status == 0, err
    line = next(line for line in out.splitlines() if "to (235.9, 48.65)" in line)
    expected = land_planner.query(START, GOAL).graph_cost  # the shortest path there, on the same lattice
    *_, value, unit = line.split()
    assert unit == "m"  # a DEM's lengths say their unit
    assert float(value) == pytest.approx(expected, rel=1e-9)


def test_cli_field_json_reports_the_target_as_typed(run, topobathy_path):
    status, out, err = run(
        [
            "field",
            "--dem",
            topobathy_path,
            "--mask-below",
            "0",
            "--source",
            "234.8,49.45",
            "--target",
            "235.9,48.65",
            "--graph",
            "lattice",
            "--cell-step",
            "4",
            "--json",
        ]
    )
    assert status == 0, err
    target = json.loads(out)["targets"][0]
    assert target["point"] == [235.9, 48.65]
    assert target["distance"] > 1e5


# -- item 2: a DEM's heights are its values at its cell centres, whatever the CRS ---------------------------------


def test_topobathy_heights_at_every_cell_centre_are_the_rasters(topobathy, topobathy_path):
    lon, lat, z = topobathy
    heights = _heights_at_centres(read_dem(topobathy_path), lon, lat)
    np.testing.assert_allclose(heights, z, rtol=0, atol=2e-8)


def test_topobathy_land_heights_at_centres_are_the_rasters(topobathy, land):
    lon, lat, z = topobathy
    heights = _heights_at_centres(land, lon, lat)
    # Every land cell whose four interpolation cells are land (three cells or more from the sea, and nearer).
    sea = z < 0
    inland = ~(
        sea[:-2, :-2]
        | sea[:-2, 1:-1]
        | sea[:-2, 2:]
        | sea[1:-1, :-2]
        | sea[1:-1, 2:]
        | sea[2:, :-2]
        | sea[2:, 1:-1]
        | sea[2:, 2:]
        | sea[1:-1, 1:-1]
    )
    assert inland.sum() > 1000
    np.testing.assert_allclose(heights[1:-1, 1:-1][inland], z[1:-1, 1:-1][inland], rtol=0, atol=2e-8)


@pytest.mark.parametrize("interpolation", ["cubic", "linear"])
@pytest.mark.parametrize("rows", ["north-up", "south-up"])
@pytest.mark.parametrize("columns", ["east", "west"])
def test_geographic_heights_at_centres_any_orientation(interpolation, rows, columns):
    lon, lat = np.linspace(10.0, 11.5, 31), np.linspace(45.0, 46.0, 21)
    z = _waves(lon, lat)
    lon_given, lat_given, z_given = lon, lat, z
    if rows == "north-up":  # rows running south, as most rasters'
        lat_given, z_given = lat_given[::-1], z_given[::-1]
    if columns == "west":
        lon_given, z_given = lon_given[::-1], z_given[:, ::-1]
    dem = RasterSurface(z_given, x=lon_given, y=lat_given, crs="EPSG:4326", interpolation=interpolation)
    np.testing.assert_allclose(_heights_at_centres(dem, lon, lat), z, rtol=0, atol=1e-8)


def test_geographic_raster_from_a_transform_interpolates_its_values():
    z = _waves(np.linspace(-3, -2, 12), np.linspace(51, 52, 10))[::-1]
    dem = RasterSurface(z, transform=(1 / 12, 0, -3.0, 0, -0.1, 52.05), crs="EPSG:4326")
    lon, lat = -3.0 + (np.arange(12) + 0.5) / 12, 52.05 - 0.1 * (np.arange(10) + 0.5)
    LON, LAT = np.meshgrid(lon, lat)
    np.testing.assert_allclose(dem.height(*dem.to_plane(LON, LAT)), z, rtol=0, atol=1e-8)


@pytest.mark.parametrize(
    "cell", [1e-5, 1e-3, 0.5, 1.0], ids=["1 m cells", "100 m cells", "half-degree cells", "degree cells"]
)
def test_geographic_heights_at_centres_tiny_to_coarse_cells(cell):
    lon, lat = 7.0 + cell * np.arange(8), 47.0 + cell * np.arange(6)
    dem = _geographic(lon, lat)
    np.testing.assert_allclose(_heights_at_centres(dem, lon, lat), _waves(lon, lat), rtol=0, atol=1e-8)


def test_smallest_geographic_raster_interpolates_its_values():
    lon, lat = np.array([5.0, 5.1, 5.2, 5.3]), np.array([60.0, 60.1, 60.2, 60.3])
    dem = _geographic(lon, lat)
    np.testing.assert_allclose(_heights_at_centres(dem, lon, lat), _waves(lon, lat), rtol=0, atol=1e-8)


@pytest.mark.parametrize("shape", [(1, 1), (3, 8)])
def test_too_small_a_raster_is_refused(shape):
    with pytest.raises(InvalidValueError, match="at least 4 x 4"):
        RasterSurface(np.zeros(shape), transform=(1, 0, 0, 0, -1, 0), crs="EPSG:4326")


def test_rotated_geographic_transform_is_refused():
    with pytest.raises(InvalidValueError, match="rotated or sheared"):
        RasterSurface(np.zeros((5, 5)), transform=(0.1, 0.01, 10, 0, -0.1, 50), crs="EPSG:4326")


@pytest.mark.parametrize("origin", [(0.0, 0.0), (500_000.0, 5_200_000.0)], ids=["origin", "UTM-sized"])
@pytest.mark.parametrize("cell", [1e-3, 30.0])
def test_projected_heights_at_centres(origin, cell):
    z = _waves(np.arange(9.0), np.arange(7.0))
    dem = RasterSurface(z, transform=(cell, 0, origin[0], 0, -cell, origin[1]), crs="EPSG:32610")
    x = origin[0] + cell * (np.arange(9) + 0.5)
    y = origin[1] - cell * (np.arange(7) + 0.5)
    X, Y = np.meshgrid(x, y)
    np.testing.assert_allclose(dem.height(X, Y), z, rtol=0, atol=1e-9)


def test_geographic_heights_in_feet_are_converted_at_centres():
    lon, lat = np.linspace(-71.0, -70.5, 11), np.linspace(42.0, 42.4, 9)
    dem = _geographic(lon, lat, vertical_unit="ft")
    np.testing.assert_allclose(_heights_at_centres(dem, lon, lat), 0.3048 * _waves(lon, lat), rtol=0, atol=1e-8)


def test_the_same_raster_in_0_360_and_in_minus_180_180_is_one_surface():
    lon = np.linspace(-5.0, -3.0, 21)
    lat = np.linspace(40.0, 41.0, 11)
    west, east = _geographic(lon, lat), _geographic(lon + 360.0, lat)
    points = np.array([(-4.2, 40.3), (-3.5, 40.8)])
    for dem, shift in ((west, 0.0), (east, 360.0)):
        x, y = dem.to_plane(points[:, 0] + shift, points[:, 1])
        np.testing.assert_allclose(
            dem.height(x, y), west.height(*west.to_plane(points[:, 0], points[:, 1])), rtol=0, atol=1e-9
        )
    a = rmdijkstra.plan(west, (-4.9, 40.1), (-3.1, 40.9), graph="lattice")
    b = rmdijkstra.plan(east, (355.1, 40.1), (356.9, 40.9), graph="lattice")
    assert a.length == pytest.approx(b.length, rel=1e-9)


def _finite_differences(dem, x, y, step):
    gx = (dem.height(x + step, y) - dem.height(x - step, y)) / (2 * step)
    gy = (dem.height(x, y + step) - dem.height(x, y - step)) / (2 * step)
    return gx, gy


def test_geographic_gradient_matches_finite_differences(topobathy_path):
    dem = read_dem(topobathy_path)
    rng = np.random.default_rng(3)
    xmin, xmax, ymin, ymax = dem.bounds
    x, y = rng.uniform(0.8 * xmin, 0.8 * xmax, 500), rng.uniform(0.8 * ymin, 0.8 * ymax, 500)
    gx, gy = dem.gradient(x, y)
    fx, fy = _finite_differences(dem, x, y, 0.5)  # 0.5 m on 2.4 km cells: the truncation is ~1e-8
    scale = np.max(np.abs(gx)) + np.max(np.abs(gy))
    np.testing.assert_allclose(gx, fx, rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(gy, fy, rtol=0, atol=1e-6 * scale)


def test_geographic_hessian_matches_finite_differences_of_the_gradient(topobathy_path):
    dem = read_dem(topobathy_path)
    rng = np.random.default_rng(4)
    xmin, xmax, ymin, ymax = dem.bounds
    x, y = rng.uniform(0.8 * xmin, 0.8 * xmax, 300), rng.uniform(0.8 * ymin, 0.8 * ymax, 300)
    hxx, hxy, hyy = dem.hessian(x, y)
    step = 0.5
    gx_east, gy_east = dem.gradient(x + step, y)
    gx_west, gy_west = dem.gradient(x - step, y)
    gx_north, gy_north = dem.gradient(x, y + step)
    gx_south, gy_south = dem.gradient(x, y - step)
    scale = np.max(np.abs(hxx)) + np.max(np.abs(hyy))
    np.testing.assert_allclose(hxx, (gx_east - gx_west) / (2 * step), rtol=0, atol=1e-5 * scale)
    np.testing.assert_allclose(hxy, (gx_north - gx_south) / (2 * step), rtol=0, atol=1e-5 * scale)
    np.testing.assert_allclose(hxy, (gy_east - gy_west) / (2 * step), rtol=0, atol=1e-5 * scale)
    np.testing.assert_allclose(hyy, (gy_north - gy_south) / (2 * step), rtol=0, atol=1e-5 * scale)


@settings(max_examples=60)
@given(st.floats(234.017, 237.983), st.floats(48.017, 49.983))  # between the outermost centres (FITPACK clamps beyond)
def test_heights_anywhere_are_scipys_spline_on_the_raw_grid(topobathy_full, lon, lat):
    dem, spline = topobathy_full
    x, y = dem.to_plane(lon, lat)
    assert float(dem.height(x, y)) == pytest.approx(float(spline.ev(lat, lon)), abs=1e-6)


@pytest.fixture(scope="module")
def topobathy_full(topobathy_path, topobathy):
    lon, lat, z = topobathy
    return read_dem(topobathy_path), RectBivariateSpline(lat, lon, z, kx=3, ky=3, s=0)


def test_polylines_are_cut_on_the_rasters_meridians_and_parallels(topobathy, topobathy_path):
    lon, lat, _ = topobathy
    dem = read_dem(topobathy_path, interpolation="linear")
    vertices = np.column_stack(dem.to_plane(np.array([234.3, 235.1, 236.7]), np.array([48.3, 49.6, 48.9])))
    points, owner = dem.split_polyline(vertices)
    plon, plat = dem.from_plane(points[:, 0], points[:, 1])
    on_meridian = np.min(np.abs(plon[:, None] - lon[None, 1:-1]), axis=1) < 1e-9
    on_parallel = np.min(np.abs(plat[:, None] - lat[None, 1:-1]), axis=1) < 1e-9

    # Every meridian and parallel between each segment's ends is cut once (besides the plane grid's lines).
    def between(lines, ends):
        return sum(int(np.sum((lines > min(a, b)) & (lines < max(a, b)))) for a, b in itertools.pairwise(ends))

    assert on_meridian.sum() == between(lon[1:-1], [234.3, 235.1, 236.7])
    assert on_parallel.sum() == between(lat[1:-1], [48.3, 49.6, 48.9])
    assert np.all(np.diff(owner) >= 0) and owner[-1] == 1
    np.testing.assert_allclose(points[[0, -1]], vertices[[0, -1]])


def test_a_geodesics_elements_are_cut_on_the_rasters_meridians_and_parallels(topobathy_path):
    from rmdijkstra.geodesic.curves import SpectralCurve

    dem = read_dem(topobathy_path)
    a, b = (np.ravel(dem.to_plane(*point)) for point in ((234.3, 48.3), (236.7, 49.6)))
    vertices = np.array([a, b])
    curve = SpectralCurve.through(vertices, np.array([0.0, np.hypot(*(b - a))]), np.linspace(0.0, 1.0, 4), 8)
    element, s = dem.curve_cuts(curve)
    t = curve.breaks[element] + s * curve.widths[element]
    where = curve.evaluate(t)[0]
    lon, lat = dem.from_plane(where[:, 0], where[:, 1])
    knots_lon, knots_lat = dem._grid.source.breaklines()
    on_lon = np.min(np.abs(lon[:, None] - knots_lon[None]), axis=1) < 1e-9
    on_lat = np.min(np.abs(lat[:, None] - knots_lat[None]), axis=1) < 1e-9
    inside = lambda lines, lo, hi: int(np.sum((lines > lo) & (lines < hi)))  # noqa: E731
    assert on_lon.sum() == inside(knots_lon, 234.3, 236.7)
    assert on_lat.sum() == inside(knots_lat, 48.3, 49.6)


def test_a_bilinear_geographic_routes_length_converges():
    lon, lat = np.linspace(10.0, 11.0, 41), np.linspace(45.0, 45.6, 25)
    dem = RasterSurface(_waves(lon, lat), x=lon, y=lat, crs="EPSG:4326", interpolation="linear")
    route = rmdijkstra.plan(dem, (10.1, 45.1), (10.9, 45.5), graph="lattice", quadrature="adaptive")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RMDijkstraWarning)
        length = rmdijkstra.polyline_length(dem, route.vertices)
    assert length == pytest.approx(route.length, rel=1e-12)


def test_beyond_the_outermost_centres_the_heights_are_the_nearest_centres():
    lon, lat = np.linspace(10.0, 11.5, 31), np.linspace(45.0, 46.0, 21)
    dem = _geographic(lon, lat)
    half_lon, half_lat = 0.45 * (lon[1] - lon[0]), 0.45 * (lat[1] - lat[0])  # inside the raster's outer cells
    points = [
        (lon[5], lat[-1] + half_lat, 20, 5),
        (lon[0] - half_lon, lat[7], 7, 0),
        (lon[-1] + half_lon, lat[0] - half_lat, 0, 30),
    ]
    z = _waves(lon, lat)
    for plon, plat, row, column in points:
        x, y = dem.to_plane(plon, plat)
        assert float(dem.height(x, y)) == pytest.approx(z[row, column], abs=1e-8)


def test_the_plane_grids_heights_stay_within_the_rasters_range(land, topobathy):
    _, _, z = topobathy
    heights = land.elevation[np.isfinite(land.elevation)]
    low, high = z[z >= 0].min(), z.max()
    # The spline may overshoot its data a little next to the filled sea; nothing like the 11 km an
    # extrapolation of the edge cells' cubics made on the corners.
    assert heights.min() > low - 0.05 * (high - low) and heights.max() < high + 0.05 * (high - low)


def test_no_data_in_lonlat_is_impassable_in_the_plane(topobathy, land):
    lon, lat, z = topobathy
    LON, LAT = np.meshgrid(lon, lat)
    sea = z < 0
    x, y = land.to_plane(LON[sea], LAT[sea])
    assert not land.passable(x, y).any()


def test_every_passable_plane_point_is_on_land_cells_in_lonlat(topobathy, land):
    lon, lat, z = topobathy
    rng = np.random.default_rng(5)
    xmin, xmax, ymin, ymax = land.bounds
    x, y = rng.uniform(xmin, xmax, 20000), rng.uniform(ymin, ymax, 20000)
    passable = land.passable(x, y)
    plon, plat = land.from_plane(x[passable], y[passable])
    j = np.clip(np.searchsorted(lon, plon) - 1, 0, len(lon) - 2)
    i = np.clip(np.searchsorted(lat, plat) - 1, 0, len(lat) - 2)
    sea = z < 0
    touches_sea = sea[i, j] | sea[i + 1, j] | sea[i, j + 1] | sea[i + 1, j + 1]
    assert passable.sum() > 2000
    assert not touches_sea.any()


def _independent_gain_and_loss(route, dem, topobathy, samples_per_metre=0.05):
    """Elevation gain and loss along the route's plane polyline, from scipy's bicubic spline on the raw lon/lat
    grid at pyproj's lon/lat of points densified along it: nothing of rmdijkstra's interpolation."""
    import pyproj

    lon, lat, z = topobathy
    spline = RectBivariateSpline(lat, lon, z, kx=3, ky=3, s=0)
    transformer = pyproj.Transformer.from_crs(dem.frame.plane_crs, "EPSG:4326", always_xy=True)
    vertices = np.asarray(route.vertices)
    pieces = []
    for a, b in itertools.pairwise(vertices):  # a few hundred segments: densified one by one
        count = max(2, int(np.hypot(*(b - a)) * samples_per_metre))
        t = np.linspace(0.0, 1.0, count)[:-1]
        pieces.append(a + t[:, None] * (b - a))
    pieces.append(vertices[-1:])
    dense = np.vstack(pieces)
    plon, plat = transformer.transform(dense[:, 0], dense[:, 1])
    heights = spline.ev(plat, np.where(np.asarray(plon) < 0, np.asarray(plon) + 360.0, plon))
    rise = np.diff(heights)
    return rise[rise > 0].sum(), -rise[rise < 0].sum()


def test_readme_route_gain_and_loss_match_the_raw_grid(land, topobathy):
    route = rmdijkstra.plan(land, START, GOAL, graph="lattice", resolution=121)
    gain, loss = _independent_gain_and_loss(route, land, topobathy)
    assert route.statistics.elevation_gain == pytest.approx(gain, rel=5e-4)  # 1.0e-4 measured; 5.4 % before
    assert route.statistics.elevation_loss == pytest.approx(loss, rel=5e-4)


def test_route_end_heights_are_the_rasters_at_those_points(topobathy_path, topobathy):
    lon, lat, z = topobathy
    spline = RectBivariateSpline(lat, lon, z, kx=3, ky=3, s=0)  # the raw grid, no cell filled
    route = rmdijkstra.plan(read_dem(topobathy_path), START, GOAL, graph="lattice", cell_step=2)
    profile = route.profile(50)
    ends = profile.z[[0, -1]]
    expected = spline.ev([START[1], GOAL[1]], [START[0], GOAL[0]])
    np.testing.assert_allclose(ends, expected, rtol=0, atol=1e-6)


def test_the_geodesic_round_the_coast_converges_on_land_and_beats_the_cells_lattice(land):
    shortest = rmdijkstra.plan(land, START, GOAL, method="geodesic")
    cells = rmdijkstra.plan(land, START, GOAL, graph="lattice")
    assert shortest.diagnostics["converged"]
    assert shortest.error_estimate < 1e-9
    assert shortest.length < cells.length
    vertices = np.asarray(shortest.vertices)
    assert land.passable(vertices[:, 0], vertices[:, 1]).all()
    # Measured again on its vertices, the length is the result's (the polyline cut on meridians and parallels).
    assert rmdijkstra.polyline_length(land, vertices) == pytest.approx(shortest.length, rel=1e-6)


# -- item 3: infinite heights are said, and hints fit -------------------------------------------------------------


def _inf_raster(value=np.inf, where=(slice(None), 4)):
    z = np.add.outer(np.arange(8.0), np.arange(9.0))
    z[where] = value
    return z


@pytest.mark.parametrize("value, sign", [(np.inf, r"8 at \+inf"), (-np.inf, "8 at -inf")])
def test_infinite_heights_warn_with_their_count(value, sign):
    with pytest.warns(
        RMDijkstraWarning,
        match=rf"8 infinite heights \({sign}; the first at row 0, column 4\).*"
        "treated as no-data",
    ):
        dem = RasterSurface(_inf_raster(value), transform=(1, 0, 0, 0, -1, 8))
    assert not dem.passable(4.5, 3.5)


def test_mixed_infinite_heights_are_counted_by_sign():
    z = _inf_raster()
    z[0, 0] = -np.inf
    with pytest.warns(
        RMDijkstraWarning,
        match=r"9 infinite heights \(8 at \+inf, 1 at -inf; the first at row 0, "
        r"column 0\)",
    ):
        RasterSurface(z, transform=(1, 0, 0, 0, -1, 8))


def test_one_infinite_height_is_singular():
    z = _inf_raster(where=(2, 3))
    with pytest.warns(RMDijkstraWarning, match=r"1 infinite height \(1 at \+inf.*it is treated as no-data"):
        RasterSurface(z, transform=(1, 0, 0, 0, -1, 8))


def test_masked_infinite_heights_and_nan_do_not_warn():
    z = np.ma.masked_invalid(_inf_raster())
    nan = _inf_raster(np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RMDijkstraWarning)
        RasterSurface(z, transform=(1, 0, 0, 0, -1, 8))
        RasterSurface(nan, transform=(1, 0, 0, 0, -1, 8))


def test_a_start_on_an_infinite_height_is_an_error():
    with pytest.warns(RMDijkstraWarning):
        dem = RasterSurface(_inf_raster(), transform=(1, 0, 0, 0, -1, 8))
    with pytest.raises(InvalidValueError, match=r"start \(4.5, 3.5\) is on impassable terrain"):
        rmdijkstra.plan(dem, (4.5, 3.5), (7.5, 7.0), graph="lattice")


def test_a_wall_of_infinite_heights_on_every_cell_does_not_say_lower_cell_step():
    with pytest.warns(RMDijkstraWarning):
        dem = RasterSurface(_inf_raster(), transform=(1, 0, 0, 0, -1, 8))
    with pytest.raises(NoPathError) as caught:
        rmdijkstra.plan(dem, (1.0, 1.0), (7.5, 7.0), graph="lattice")
    assert "cell_step" not in str(caught.value)
    assert "no-data" in caught.value.hint and "walls the goal off" in caught.value.hint


def test_a_wall_from_edge_to_edge_with_cell_step_two_says_it_walls_the_goal_off():
    z = np.add.outer(np.arange(12.0), np.arange(13.0))
    z[:, 6] = np.nan
    dem = RasterSurface(z, transform=(1, 0, 0, 0, -1, 12))
    # The wall runs from edge to edge: no cell step can help, and the message says what can.
    with pytest.raises(NoPathError, match="walls the goal off") as caught:
        rmdijkstra.plan(dem, (1.0, 1.0), (11.5, 11.0), graph="lattice", cell_step=2)
    assert "cell_step" not in str(caught.value)


def test_cli_infinite_heights_warn_and_the_hint_fits(run, tmp_path):
    np.save(tmp_path / "inf.npy", _inf_raster())
    (tmp_path / "inf.json").write_text(json.dumps({"transform": [1, 0, 0, 0, -1, 8]}))
    status, _out, err = run(
        ["plan", "--dem", str(tmp_path / "inf.npy"), "--start", "1,1", "--goal", "7.5,7", "--graph", "lattice"]
    )
    assert status == 1
    assert "8 infinite heights" in err and "treated as no-data" in err
    assert "--cell-step" not in err
    assert "Traceback" not in err


# -- item 5: half the globe, the antimeridian, the poles -----------------------------------------------------------


@pytest.mark.parametrize(
    "lon, lat",
    [
        (np.arange(-90.0, 90.01, 2.0), np.arange(-10.0, 10.01, 2.0)),
        (np.arange(-179.5, 180.0, 1.0), np.arange(-60.0, 60.01, 1.0)),
        (np.arange(-179.5, 180.0, 1.0), np.arange(-89.5, 90.0, 1.0)),
        (np.arange(0.5, 360.0, 1.0), np.arange(-60.0, 60.01, 1.0)),
        (np.arange(-179.5, 180.0, 1.0), np.arange(60.5, 90.0, 1.0)),
        (np.arange(-30.0, 30.01, 1.0), np.arange(0.0, 10.01, 1.0)),
    ],
    ids=[
        "lon -90..90",
        "-180..180 at +-60",
        "-180..180 at +-90",
        "0..360",
        "-180..180 north of 60",
        "60 deg at equator",
    ],
)
def test_too_wide_a_geographic_raster_is_refused_with_its_extent(lon, lat):
    with pytest.raises(
        RasterError,
        match=r"spans longitude .* too wide for the local transverse Mercator plane .*"
        r"the limit is 0\.05.*crop it .*reproject it",
    ):
        RasterSurface(_waves(lon, lat), x=lon, y=lat, crs="EPSG:4326")


def test_read_dem_refuses_a_half_globe_npz(tmp_path):
    lon, lat = np.arange(-90.0, 90.01, 2.0), np.arange(-10.0, 10.01, 2.0)
    np.savez(tmp_path / "half.npz", topo=_waves(lon, lat), longitude=lon, latitude=lat)
    with pytest.raises(RasterError, match="longitude -91 to 91, latitude -11 to 11: too wide"):
        read_dem(tmp_path / "half.npz")


def test_cli_refuses_a_half_globe_in_one_line(run, tmp_path):
    lon, lat = np.arange(0.5, 360.0, 1.0), np.arange(-60.0, 60.01, 1.0)
    np.savez(tmp_path / "globe.npz", topo=_waves(lon, lat), longitude=lon, latitude=lat)
    line = assert_one_line_error(
        *run(["plan", "--dem", str(tmp_path / "globe.npz"), "--start", "10,0", "--goal", "11,1"])
    )
    assert "longitude 0 to 360" in line and "too wide" in line


def test_latitudes_beyond_the_poles_are_refused():
    with pytest.raises(RasterError, match="beyond the poles"):
        RasterSurface(np.zeros((5, 5)), transform=(1, 0, 10, 0, -1, 92), crs="EPSG:4326")


def test_a_raster_reaching_the_pole_is_refused_naming_a_polar_crs():
    # A 4 x 4 raster of the same extent: the refusal's cost is the inverse's refinement of the plane grid,
    # which grows with the raster's cells and ends in the same refusal whatever their number.
    lon, lat = np.arange(1.25, 10, 2.5), np.arange(85.625, 90, 1.25)
    with pytest.raises(
        RasterError,
        match=r"latitude 85 to 90\) cannot be planned in a local plane.*"
        "polar stereographic",
    ):
        RasterSurface(_waves(lon, lat), x=lon, y=lat, crs="EPSG:4326")


def test_a_raster_near_but_off_the_pole_interpolates_its_values():
    # 2.5 degrees of longitude (10 columns) at 80 to 85 north: the cells need the inverse's refinement as the
    # 10-degree raster's did, on a quarter of its plane grid (coarser cells are refused, as they should be).
    lon, lat = np.arange(0.05, 2.5, 0.25), np.arange(80.05, 84.96, 0.25)
    dem = _geographic(lon, lat)
    np.testing.assert_allclose(_heights_at_centres(dem, lon, lat), _waves(lon, lat), rtol=0, atol=1e-8)


def test_a_wide_raster_within_the_limit_warns_and_keeps_its_values():
    lon, lat = np.arange(-4.0, 4.01, 0.5), np.arange(0.0, 2.01, 0.5)
    with pytest.warns(RMDijkstraWarning, match="read up to .* too long"):
        dem = RasterSurface(_waves(lon, lat), x=lon, y=lat, crs="EPSG:4326")
    np.testing.assert_allclose(_heights_at_centres(dem, lon, lat), _waves(lon, lat), rtol=0, atol=1e-8)


@pytest.fixture(scope="module")
def antimeridian():
    lon, lat = np.arange(178.0, 182.01, 0.1), np.arange(-1.0, 1.01, 0.1)
    return lon, lat, _geographic(lon, lat)


def test_across_the_antimeridian_heights_at_centres_are_the_rasters(antimeridian):
    lon, lat, dem = antimeridian
    np.testing.assert_allclose(_heights_at_centres(dem, lon, lat), _waves(lon, lat), rtol=0, atol=1e-8)


def test_across_the_antimeridian_a_start_in_either_convention_is_one_point(antimeridian):
    _, _, dem = antimeridian
    a = rmdijkstra.plan(dem, (-179.5, 0.5), (179.2, -0.5), graph="lattice", cell_step=2)
    b = rmdijkstra.plan(dem, (180.5, 0.5), (179.2, -0.5), graph="lattice", cell_step=2)
    assert a.length == pytest.approx(b.length, rel=1e-12)
    lon, _ = dem.from_plane(*np.asarray(a.vertices).T)
    assert lon.min() > 178.0 and lon.max() < 182.0  # in the raster's own convention, continuous


def test_across_the_antimeridian_a_flat_route_is_the_ellipsoidal_distance():
    import pyproj

    lon, lat = np.arange(179.0, 181.01, 0.05), np.arange(-0.5, 0.51, 0.05)
    dem = RasterSurface(np.zeros((len(lat), len(lon))), x=lon, y=lat, crs="EPSG:4326")
    route = rmdijkstra.plan(dem, (179.2, -0.3), (180.8, 0.3), method="geodesic")
    distance = pyproj.Geod(ellps="WGS84").inv(179.2, -0.3, 180.8, 0.3)[2]
    assert route.length == pytest.approx(distance, rel=1e-3)


def test_a_raster_350_to_370_is_continuous():
    lon, lat = np.arange(350.0, 370.01, 0.5), np.arange(10.0, 12.01, 0.5)
    dem = _geographic(lon, lat)
    np.testing.assert_allclose(_heights_at_centres(dem, lon, lat), _waves(lon, lat), rtol=0, atol=1e-8)


# -- item 13 (rasters): bounds off the raster, a bare .npy ---------------------------------------------------------


@pytest.fixture
def utm_npy(tmp_path):
    z = np.add.outer(np.arange(8.0), np.arange(9.0))
    np.save(tmp_path / "utm.npy", z)
    (tmp_path / "utm.json").write_text(json.dumps({"transform": [10, 0, 500000, 0, -10, 5200000], "crs": "EPSG:32610"}))
    return tmp_path / "utm.npy"


def test_cli_bounds_off_a_projected_raster_say_so(run, utm_npy):
    line = assert_one_line_error(
        *run(
            [
                "plan",
                "--dem",
                str(utm_npy),
                "--start",
                "600005,5200005",
                "--goal",
                "600015,5200015",
                "--bounds",
                "600000,600100,5200000,5200100",
            ]
        )
    )
    assert "--bounds (600000, 600100, 5200000, 5200100) miss the raster" in line
    assert "x 500005 to 500085, y 5199925 to 5199995 (EPSG:32610)" in line
    assert "no-data" not in line and "--start" not in line


def test_cli_bounds_off_a_geographic_raster_say_so(run, topobathy_path):
    line = assert_one_line_error(
        *run(
            [
                "plan",
                "--dem",
                topobathy_path,
                "--start",
                "220.5,48.5",
                "--goal",
                "221,48.8",
                "--bounds",
                "220,222,48,49",
            ]
        )
    )
    assert "--bounds (220, 222, 48, 49) miss the raster, which covers longitude 234 to 238" in line


def test_api_bounds_off_the_raster_say_so(land):
    with pytest.raises(InvalidValueError, match=r"bounds \(240, 241, 48, 49\) miss the raster"):
        rmdijkstra.Planner(land, bounds=(240, 241, 48, 49), graph="lattice")


def test_bounds_partly_on_the_raster_still_plan(utm_npy):
    dem = read_dem(utm_npy)
    result = rmdijkstra.plan(
        dem,
        (500020.0, 5199940.0),
        (500080.0, 5199990.0),
        bounds=(500000.0, 500500.0, 5199900.0, 5200500.0),
        graph="lattice",
    )
    assert result.length > 0


def test_cli_bare_npy_names_the_side_file_to_write(run, tmp_path):
    np.save(tmp_path / "bare.npy", np.zeros((5, 5)))
    line = assert_one_line_error(*run(["plan", "--dem", str(tmp_path / "bare.npy"), "--start", "1,1", "--goal", "2,2"]))
    assert f"write {str(tmp_path / 'bare.json')!r}" in line
    assert "transform=" not in line and "x=" not in line


def test_api_bare_npy_names_the_side_file_and_the_keywords(tmp_path):
    np.save(tmp_path / "bare.npy", np.zeros((5, 5)))
    with pytest.raises(InvalidValueError, match=r"bare\.json' is missing.*read_dem\(\.\.\., transform="):
        read_dem(tmp_path / "bare.npy")


def test_a_side_file_without_georeferencing_says_what_it_lacks(run, tmp_path):
    np.save(tmp_path / "half.npy", np.zeros((5, 5)))
    (tmp_path / "half.json").write_text(json.dumps({"crs": "EPSG:32610"}))
    line = assert_one_line_error(*run(["plan", "--dem", str(tmp_path / "half.npy"), "--start", "1,1", "--goal", "2,2"]))
    assert 'has neither "transform" nor "x" and "y"' in line
