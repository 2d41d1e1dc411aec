"""Rasters: RasterSurface's interpolation and geometry, no-data, CRS and units, read_dem, planning on DEMs."""

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.ndimage import binary_dilation

import rmdijkstra
from rmdijkstra import RasterSurface, read_dem
from rmdijkstra.errors import InvalidTypeError, InvalidValueError, RasterError

try:
    import pyproj
except ImportError:  # pragma: no cover - CI installs the geo extra
    pyproj = None
try:
    import rasterio
    from rasterio.transform import Affine
except ImportError:  # pragma: no cover
    rasterio = None

needs_pyproj = pytest.mark.skipif(pyproj is None, reason="needs pyproj: pip install 'rmdijkstra[geo]'")
needs_rasterio = pytest.mark.skipif(rasterio is None, reason="needs rasterio: pip install 'rmdijkstra[geo]'")

P, Q = 0.3, -0.2  # a plane's slopes


def plane_grid(n=21, extent=100.0):
    x = np.linspace(0.0, extent, n)
    X, Y = np.meshgrid(x, x)
    return x, P * X + Q * Y


def plane_length(a, b):
    d = np.subtract(b, a, dtype=float)
    return float(np.sqrt(d @ d + (P * d[0] + Q * d[1]) ** 2))


# -- interpolation and geometry ------------------------------------------------------------------------------


@pytest.mark.parametrize("interpolation", ["cubic", "linear"])
def test_a_plane_raster_is_the_plane_exactly(interpolation):
    x, z = plane_grid()
    dem = RasterSurface(z, x=x, y=x, interpolation=interpolation)
    px, py = np.random.default_rng(0).uniform(0, 100, (2, 50))
    np.testing.assert_allclose(dem.height(px, py), P * px + Q * py, atol=1e-12)
    gx, gy = dem.gradient(px, py)
    np.testing.assert_allclose(gx, P, atol=1e-13)
    np.testing.assert_allclose(gy, Q, atol=1e-13)
    hxx, hxy, hyy = dem.hessian(px, py)
    np.testing.assert_allclose(np.c_[hxx, hxy, hyy], 0.0, atol=1e-12)
    assert dem.bounds == (0.0, 100.0, 0.0, 100.0)


def test_cubic_is_exact_for_cubics_and_its_derivatives_are_exact():
    x = np.linspace(-2.0, 3.0, 11)
    y = np.linspace(0.0, 4.0, 9)  # non-square cells: 0.5 by 0.5 ... and a different count
    X, Y = np.meshgrid(x, y)
    f = lambda x, y: x**3 - 2 * x * y**2 + y  # noqa: E731
    dem = RasterSurface(f(X, Y), x=x, y=y)
    px, py = np.random.default_rng(1).uniform([-2, 0], [3, 4], (40, 2)).T
    np.testing.assert_allclose(dem.height(px, py), f(px, py), atol=1e-11)
    gx, gy = dem.gradient(px, py)
    np.testing.assert_allclose(gx, 3 * px**2 - 2 * py**2, atol=1e-10)
    np.testing.assert_allclose(gy, -4 * px * py + 1, atol=1e-10)
    hxx, hxy, hyy = dem.hessian(px, py)
    np.testing.assert_allclose(hxx, 6 * px, atol=1e-9)
    np.testing.assert_allclose(hxy, -4 * py, atol=1e-9)
    np.testing.assert_allclose(hyy, -4 * px, atol=1e-9)


def test_bilinear_heights_by_hand():
    z = np.array([[0.0, 1.0, 2.0, 3.0], [10.0, 11.0, 12.0, 13.0], [20.0, 21.0, 22.0, 24.0], [30.0, 31, 32, 33]])
    dem = RasterSurface(z, x=[0.0, 1.0, 2.0, 3.0], y=[0.0, 2.0, 4.0, 6.0], interpolation="linear")
    # In the cell x in [2, 3], y in [2, 4]: corners 12, 13, 22, 24; at (2.5, 3): (12 + 13 + 22 + 24) / 4.
    assert float(dem.height(2.5, 3.0)) == pytest.approx(71 / 4, abs=1e-14)
    gx, gy = dem.gradient(2.5, 3.0)
    assert float(gx) == pytest.approx((13 - 12 + 24 - 22) / 2, abs=1e-14)
    assert float(gy) == pytest.approx(((22 - 12) + (24 - 13)) / 2 / 2, abs=1e-14)
    assert dem.breaklines[0].tolist() == [1.0, 2.0] and dem.breaklines[1].tolist() == [2.0, 4.0]  # inner centres


def test_transform_and_centre_vectors_and_row_order_give_one_surface():
    rng = np.random.default_rng(2)
    z = rng.normal(size=(6, 8))
    # Rows run south: the transform's e is negative, its origin the north-west corner.
    north_up = RasterSurface(z, transform=(10.0, 0.0, 1000.0, 0.0, -5.0, 2030.0))
    x = 1000.0 + 10.0 * (np.arange(8) + 0.5)
    y = 2030.0 - 5.0 * (np.arange(6) + 0.5)
    from_vectors = RasterSurface(z, x=x, y=y)
    south_up = RasterSurface(z[::-1], transform=(10.0, 0.0, 1000.0, 0.0, 5.0, 2000.0))
    west = RasterSurface(z[:, ::-1], x=x[::-1], y=y)
    assert north_up.bounds == (1005.0, 1075.0, 2002.5, 2027.5)
    px, py = rng.uniform([1005, 2002.5], [1075, 2027.5], (30, 2)).T
    reference = north_up.height(px, py)
    for other in (from_vectors, south_up, west):
        assert other.bounds == north_up.bounds
        np.testing.assert_allclose(other.height(px, py), reference, rtol=1e-12, atol=1e-12)
    # The cell centres hold the raster's values: row 0 is the northernmost.
    assert float(north_up.height(1005.0, 2027.5)) == pytest.approx(z[0, 0], abs=1e-12)
    assert float(north_up.height(1075.0, 2002.5)) == pytest.approx(z[-1, -1], abs=1e-12)


def test_heights_keep_the_shape_of_their_input():
    x, z = plane_grid()
    dem = RasterSurface(z, x=x, y=x)
    assert dem.height(np.ones((3, 4)), 2.0).shape == (3, 4)
    assert dem.gradient(np.ones(5), np.ones(5))[0].shape == (5,)
    assert np.isnan(dem.height(-1.0, 50.0))  # off the raster


# -- planning on rasters -------------------------------------------------------------------------------------


@pytest.mark.parametrize("interpolation", ["cubic", "linear"])
@pytest.mark.parametrize(
    "method, options",
    [("geodesic", {}), ("rm-dijkstra", {"samples": 0}), ("rm-dijkstra", {"graph": "lattice", "resolution": 21})],
)
def test_every_method_on_a_plane_raster_gives_the_plane_length(interpolation, method, options):
    x, z = plane_grid()
    dem = RasterSurface(z, x=x, y=x, interpolation=interpolation)
    result = rmdijkstra.plan(dem, (10, 20), (90, 70), method=method, **options)
    exact = plane_length((10, 20), (90, 70))
    # The lattice's polyline may zig-zag: no shorter than the straight line, within a few 1e-3 of it.
    tolerance = 1e-12 if options.get("graph") != "lattice" else 2e-2
    assert exact * (1 - 1e-12) <= result.length <= exact * (1 + tolerance)


@pytest.mark.parametrize(
    "interpolation, rate, slack",
    # Bilinear: three geodesics across creases, their neighbours probed (8 s); the whole suite runs it.
    [("cubic", 4.0, 0.3), pytest.param("linear", 2.0, 0.2, marks=pytest.mark.slow)],
)
def test_the_geodesic_on_a_sampled_peak_converges_at_the_interpolants_rate(interpolation, rate, slack):
    s = rmdijkstra.scenario("one-peak")
    exact = s.plan("geodesic").length
    errors = []
    for n in (31, 61, 121):
        x = np.linspace(-0.5, 10.5, n)
        X, Y = np.meshgrid(x, x)
        dem = RasterSurface(s.surface.height(X, Y), x=x, y=x, interpolation=interpolation)
        result = rmdijkstra.plan(dem, s.start, s.goal, method="geodesic")
        assert result.diagnostics["converged"], result.diagnostics["reason"]
        assert result.error_estimate < 1e-10
        errors.append(abs(result.length - exact) / exact)
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # Bicubic h^4: measured 4.06 and 4.02 (1.2e-6, 7.2e-8, 4.5e-9); bilinear h^2 (its elements' ends held on
    # the cell lines): 1.91 and 1.97 (3.5e-4, 9.3e-5, 2.4e-5).
    assert np.all(np.abs(rates - rate) < slack), (errors, rates)


def wall_raster(interpolation="cubic"):
    """A gentle hill with a no-data wall x in [4, 6], y < 7 (a lake, say) between start and goal."""
    x = np.linspace(0.0, 10.0, 41)
    X, Y = np.meshgrid(x, x)
    z = 3 * np.exp(-((X - 5) ** 2 + (Y - 5) ** 2) / 4)
    return RasterSurface(z, x=x, y=x, mask=(np.abs(X - 5) < 1) & (Y < 7), interpolation=interpolation)


@pytest.mark.parametrize(
    "method, options",
    [
        ("rm-dijkstra", {"rng": 0}),
        ("dijkstra", {"rng": 0}),
        ("rm-astar", {"rng": 0, "graph": "knn"}),
        ("rm-dijkstra", {"graph": "lattice", "resolution": 41}),
        ("geodesic", {}),
    ],
)
def test_no_path_crosses_no_data(method, options):
    dem = wall_raster()
    result = rmdijkstra.plan(dem, (2, 2), (8, 2), method=method, **options)
    if method == "geodesic":  # round the wall's two corners at its end, converged
        assert result.diagnostics["converged"] and result.error_estimate < 1e-10
        assert result.diagnostics["contacts"] == [{"corner": (4.0, 7.0)}, {"corner": (6.0, 7.0)}]
    assert not dem.blocked_segments(result.vertices[:-1], result.vertices[1:]).any()
    # Around the wall's end at y = 7 (blocked up to the cells touching it, y < 7.25): at least the detour's
    # plane length.
    detour = 2 * math.hypot(3.0, 5.25)
    assert result.plane_length >= detour * (1 - 1e-9)
    assert np.isfinite(result.length) and np.isfinite(result.curve).all()


def test_samples_are_drawn_off_no_data():
    dem = wall_raster()
    planner = rmdijkstra.Planner(dem, samples=400, rng=0)
    assert len(planner.points) == 400
    assert dem.passable(planner.points[:, 0], planner.points[:, 1]).all()


def test_blocked_segments_is_exact():
    dem = wall_raster("linear")
    rng = np.random.default_rng(3)
    a, b = rng.uniform(0, 10, (2, 300, 2))
    t = np.linspace(0.0, 1.0, 4001)
    dense = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]
    brute = ~dem.passable(dense[..., 0], dense[..., 1]).all(axis=1)
    np.testing.assert_array_equal(dem.blocked_segments(a, b), brute)


@given(st.floats(0.1, 9.9), st.floats(0.1, 9.9), st.floats(0.1, 9.9), st.floats(0.1, 9.9))
def test_a_segment_is_blocked_when_any_of_its_points_is(x0, y0, x1, y1):
    dem = wall_raster("linear")
    t = np.linspace(0.0, 1.0, 2001)
    points_blocked = not dem.passable(x0 + t * (x1 - x0), y0 + t * (y1 - y0)).all()
    assert bool(dem.blocked_segments(np.array([[x0, y0]]), np.array([[x1, y1]]))[0]) == points_blocked


@pytest.mark.parametrize("name, point", [("start", (5.0, 3.0)), ("goal", (4.9, 1.0))])
def test_a_start_or_goal_on_no_data_is_an_error_naming_it(name, point):
    dem = wall_raster()
    ends = {"start": (2, 2), "goal": (8, 2), name: point}
    with pytest.raises(InvalidValueError, match=f"{name} .*no-data"):
        rmdijkstra.plan(dem, ends["start"], ends["goal"])


def test_fill_nodata_fills_instead():
    x = np.linspace(0, 10, 11)
    X, Y = np.meshgrid(x, x)
    z = X + Y
    z[5, 5] = np.nan
    filled = RasterSurface(z, x=x, y=x, fill_nodata=True, interpolation="linear")
    assert np.isfinite(filled.height(5.0, 5.0)) and filled.passable(5.0, 5.0)
    holed = RasterSurface(z, x=x, y=x, interpolation="linear")
    assert not holed.passable(5.0, 5.0) and np.isnan(holed.height(5.5, 4.5))
    assert holed.passable(6.5, 5.0)  # a cell away from the hole
    # A strip along the edge (the sea) stays no-data; with a size, holes up to it are filled wherever they are.
    z[:, :2] = np.nan
    coast = RasterSurface(z, x=x, y=x, fill_nodata=True, interpolation="linear")
    assert coast.passable(5.0, 5.0) and not coast.passable(0.5, 5.0)
    small = RasterSurface(z, x=x, y=x, fill_nodata=5, interpolation="linear")
    assert small.passable(5.0, 5.0) and not small.passable(0.5, 5.0)
    assert RasterSurface(z, x=x, y=x, fill_nodata=30, interpolation="linear").passable(0.5, 5.0)
    with pytest.raises(InvalidTypeError, match="fill_nodata"):
        RasterSurface(z, x=x, y=x, fill_nodata=0.5)
    with pytest.raises(InvalidValueError, match="fill_nodata"):
        RasterSurface(z, x=x, y=x, fill_nodata=0)
    # The user's mask is never filled: only the data's own holes are.
    masked = RasterSurface(
        z, x=x, y=x, fill_nodata=True, mask=(np.abs(x - 7)[None, :] < 0.5) & (x[:, None] > 3), interpolation="linear"
    )
    assert masked.passable(5.0, 5.0) and not masked.passable(7.0, 6.0)


# -- units and coordinate reference systems -------------------------------------------------------------------


def test_heights_in_feet_are_converted_to_the_planes_metres():
    x, z = plane_grid()
    feet = RasterSurface(z / 0.3048, x=x, y=x, vertical_unit="ft")
    np.testing.assert_allclose(feet.height(50.0, 40.0), P * 50 + Q * 40, rtol=1e-12)
    result = rmdijkstra.plan(feet, (10, 20), (90, 70), samples=0)
    assert result.length == pytest.approx(plane_length((10, 20), (90, 70)), rel=1e-12)


@needs_pyproj
def test_a_projected_crs_in_feet_takes_heights_in_metres_to_feet():
    x, z = plane_grid()  # heights in metres, plane in US survey feet (EPSG:2227, California zone 3)
    dem = RasterSurface(z, x=x, y=x, crs="EPSG:2227")
    assert dem.frame.metres_per_unit == pytest.approx(1200 / 3937, rel=1e-12)
    assert float(dem.height(50.0, 40.0)) == pytest.approx((P * 50 + Q * 40) / (1200 / 3937), rel=1e-12)
    assert dem.frame.crs_name == "EPSG:2227"


@needs_pyproj
@pytest.mark.parametrize("east", [-123.0, 237.0])
def test_on_flat_ground_a_geographic_raster_gives_the_ellipsoidal_distance(east):
    lon = np.linspace(east - 1.0, east + 1.0, 61)
    lat = np.linspace(47.0, 48.5, 46)
    dem = RasterSurface(np.zeros((46, 61)), x=lon, y=lat, crs="EPSG:4326")
    start, goal = (east - 0.7, 47.2), (east + 0.6, 48.3)
    result = rmdijkstra.plan(dem, start, goal, samples=0)
    geod = pyproj.Geod(ellps="WGS84")
    _, _, distance = geod.inv(start[0], start[1], goal[0], goal[1])
    assert abs(result.length - distance) / distance < 1e-3
    back = np.column_stack(dem.from_plane(*result.vertices[[0, -1]].T))
    np.testing.assert_allclose(back, [start, goal], atol=1e-9)
    lonlat = np.column_stack(dem.frame.to_lonlat(*result.vertices[[0, -1]].T))
    np.testing.assert_allclose(lonlat[:, 0], np.array([start[0], goal[0]]) - (360 if east > 180 else 0), atol=1e-9)


@needs_pyproj
def test_longitudes_0_to_360_give_the_same_route_as_minus_180_to_180():
    lon = np.linspace(-124.0, -122.0, 41)
    lat = np.linspace(47.0, 48.0, 21)
    Lon, Lat = np.meshgrid(lon, lat)
    z = 500 * np.exp(-((Lon + 123) ** 2 + (Lat - 47.5) ** 2) / 0.1)
    west = RasterSurface(z, x=lon, y=lat, crs="EPSG:4326")
    east = RasterSurface(z, x=lon + 360, y=lat, crs="EPSG:4326")
    a = rmdijkstra.plan(west, (-123.8, 47.1), (-122.2, 47.9), method="geodesic")
    b = rmdijkstra.plan(east, (236.2, 47.1), (237.8, 47.9), method="geodesic")
    assert a.length == pytest.approx(b.length, rel=1e-9)


# -- bad input -----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"elevation": np.zeros((3, 8))}, "at least 4 x 4"),
        ({"elevation": np.zeros((4, 4, 2))}, "2-D"),
        ({"elevation": [["a"] * 4] * 4}, "numbers"),
        ({"transform": (1, 0.1, 0, 0, -1, 4)}, "rotated or sheared"),
        ({"transform": (0, 0, 0, 0, -1, 4)}, "zero size"),
        ({"transform": None}, "needs its coordinates"),
        ({"transform": (1, 0, 0, 0, -1, 4), "x": np.arange(6.0)}, "not both"),
        ({"transform": None, "x": np.arange(5.0), "y": np.arange(6.0)}, "x must be a 1-D array of 6"),
        ({"transform": None, "x": [0, 1, 1, 2, 3, 4], "y": np.arange(6.0)}, "strictly"),
        ({"mask": np.zeros((5, 5), bool)}, "mask must have the elevation's shape"),
        ({"mask": np.zeros((6, 6))}, "boolean"),
        ({"vertical_unit": "furlong"}, "vertical_unit"),
        ({"interpolation": "nearest"}, "interpolation"),
        ({"elevation": np.full((6, 6), np.nan)}, "no-data everywhere"),
        ({"nodata": 0.0}, "no-data everywhere"),
        ({"nodata": "x"}, "nodata"),
    ],
)
def test_bad_rasters_are_clear_errors(kwargs, match):
    arguments = {"elevation": np.zeros((6, 6)), "transform": (1.0, 0, 0, 0, -1.0, 6.0), **kwargs}
    if arguments["transform"] is None:
        del arguments["transform"]
    with pytest.raises((InvalidValueError, InvalidTypeError), match=match):
        RasterSurface(arguments.pop("elevation"), **arguments)


@needs_pyproj
def test_a_crs_neither_projected_nor_geographic_is_refused():
    with pytest.raises(InvalidValueError, match="neither projected nor geographic"):
        RasterSurface(np.zeros((6, 6)), transform=(1.0, 0, 0, 0, -1.0, 6.0), crs="EPSG:4978")  # geocentric
    with pytest.raises(InvalidValueError, match="crs must be"):
        RasterSurface(np.zeros((6, 6)), transform=(1.0, 0, 0, 0, -1.0, 6.0), crs="EPSG:99999999")


# -- read_dem ------------------------------------------------------------------------------------------------


def test_read_dem_npy_with_a_json_side_file(tmp_path):
    _x, z = plane_grid(n=11, extent=50.0)
    np.save(tmp_path / "dem.npy", z[::-1])  # rows running south, as a GeoTIFF's
    (tmp_path / "dem.json").write_text(json.dumps({"transform": [5.0, 0, -2.5, 0, -5.0, 52.5]}))
    dem = read_dem(tmp_path / "dem.npy")
    assert dem.bounds == (0.0, 50.0, 0.0, 50.0)
    assert float(dem.height(20.0, 30.0)) == pytest.approx(P * 20 + Q * 30, abs=1e-12)


def test_read_dem_npz_with_coordinates_and_keyword_overrides(tmp_path):
    x, z = plane_grid(n=11, extent=50.0)
    np.savez(tmp_path / "dem.npz", elevation=z, x=x, y=x)
    dem = read_dem(tmp_path / "dem.npz", interpolation="linear")
    assert dem.interpolation == "linear"
    assert float(dem.height(20.0, 30.0)) == pytest.approx(P * 20 + Q * 30, abs=1e-12)


@needs_pyproj
def test_read_dem_reads_matplotlibs_topobathy_as_geographic():
    import matplotlib.cbook as cbook

    path = cbook._get_data_path("sample_data", "topobathy.npz")
    dem = read_dem(path, mask=np.load(path)["topo"] < 0)
    assert dem.frame.geographic and dem.frame.wraps
    result = rmdijkstra.plan(dem, (234.8, 49.45), (235.9, 48.65), graph="lattice", resolution=61)
    assert not dem.blocked_segments(result.vertices[:-1], result.vertices[1:]).any()
    geod = pyproj.Geod(ellps="WGS84")
    straight = geod.inv(234.8, 49.45, 235.9, 48.65)[2]
    assert straight < result.length < 1.2 * straight  # over the island's hills, not across the sea


@needs_rasterio
def test_read_dem_geotiff_through_rasterio(tmp_path):
    x, _z = plane_grid(n=11, extent=50.0)
    path = tmp_path / "dem.tif"
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        height=11,
        width=11,
        count=1,
        dtype="float64",
        crs="EPSG:32610",
        transform=Affine(5.0, 0.0, 500000.0 - 2.5, 0.0, -5.0, 5200052.5),
        nodata=-9999.0,
    ) as out:
        data = P * (x[None, :]) + Q * (50.0 - x[:, None])
        data[0, 0] = -9999.0
        out.write(data, 1)
    dem = read_dem(path)
    assert dem.frame.crs_name == "EPSG:32610"
    assert dem.bounds == pytest.approx((500000.0, 500050.0, 5200000.0, 5200050.0))
    assert float(dem.height(500020.0, 5200030.0)) == pytest.approx(P * 20 + Q * 30, abs=1e-9)
    assert not dem.passable(500000.0, 5200050.0)  # the no-data corner


@needs_rasterio
def test_read_dem_errors_name_the_file(tmp_path):
    with pytest.raises(RasterError, match="does not exist"):
        read_dem(tmp_path / "missing.tif")
    bogus = tmp_path / "bogus.tif"
    bogus.write_text("not a raster")
    with pytest.raises(RasterError, match=r"bogus\.tif.*not a raster"):
        read_dem(bogus)
    two = tmp_path / "two.tif"
    with rasterio.open(
        two,
        "w",
        driver="GTiff",
        height=6,
        width=6,
        count=2,
        dtype="float64",
        transform=Affine(1.0, 0.0, 0.0, 0.0, -1.0, 6.0),
    ) as out:
        out.write(np.zeros((2, 6, 6)))
    with pytest.raises(RasterError, match="2 bands; choose one with band"):
        read_dem(two)
    assert read_dem(two, band=2).bounds == (0.5, 5.5, 0.5, 5.5)
    with pytest.raises(RasterError, match="band must be an integer from 1 to 2"):
        read_dem(two, band=3)


def test_read_dem_numpy_errors(tmp_path):
    bad = tmp_path / "bad.npy"
    bad.write_text("nope")
    with pytest.raises(RasterError, match=r"bad\.npy"):
        read_dem(bad)
    np.savez(tmp_path / "many.npz", a=np.zeros((5, 5)), b=np.zeros((5, 5)))
    with pytest.raises(RasterError, match="name the elevation array"):
        read_dem(tmp_path / "many.npz")
    np.save(tmp_path / "plain.npy", np.zeros((5, 5)))
    with pytest.raises(InvalidValueError, match="needs its coordinates"):
        read_dem(tmp_path / "plain.npy")


# -- the command line ----------------------------------------------------------------------------------------

import itertools  # noqa: E402 - the command line's tests, with their own imports

from test_cli import assert_one_line_error  # noqa: E402


@pytest.fixture
def wall_npz(tmp_path):
    x = np.linspace(0.0, 10.0, 41)
    X, Y = np.meshgrid(x, x)
    z = 3 * np.exp(-((X - 5) ** 2 + (Y - 5) ** 2) / 4)
    z[(np.abs(X - 5) < 1) & (Y < 7)] = -1.0  # below --mask-below 0: the wall
    path = tmp_path / "wall.npz"
    np.savez(path, elevation=z, x=x, y=x)
    return path


def test_cli_plans_on_a_dem_and_writes_every_route_file(run, wall_npz, tmp_path):
    files = {
        flag: tmp_path / name
        for flag, name in (("--geojson", "r.geojson"), ("--profile", "r.csv"), ("--plot", "r.png"))
    }
    argv = ["plan", "--dem", str(wall_npz), "--mask-below", "0", "--start", "2,2", "--goal", "8,2", "--seed", "0"]
    for flag, path in files.items():
        argv += [flag, str(path)]
    status, out, err = run(argv)
    assert status == 0, err
    assert "surface length" in out
    feature = json.loads(files["--geojson"].read_text())
    line = np.array(feature["geometry"]["coordinates"])
    dem = read_dem(wall_npz, mask=lambda z: z < 0)
    assert not dem.blocked_segments(line[:-1, :2], line[1:, :2]).any()
    np.testing.assert_allclose(line[:, 2], dem.height(line[:, 0], line[:, 1]), atol=1e-12)
    rows = files["--profile"].read_text().splitlines()
    assert rows[0] == "distance,x,y,z,slope" and len(rows) == 201
    assert files["--plot"].stat().st_size > 10_000


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--start", "5,3"], "--start (5, 3) is on impassable terrain"),
        (["--goal", "20,2"], "--goal"),
        (["--band", "2"], "band"),
        (["--gpx", "route.gpx"], "--gpx"),
    ],
)
def test_cli_dem_errors_are_one_line(run, wall_npz, tmp_path, monkeypatch, extra, message):
    monkeypatch.chdir(tmp_path)
    argv = ["plan", "--dem", str(wall_npz), "--mask-below", "0", "--start", "2,2", "--goal", "8,2", "--seed", "0"]
    for flag, value in zip(extra[::2], extra[1::2]):
        at = argv.index(flag) if flag in argv else None
        if at is None:
            argv += [flag, value]
        else:
            argv[at + 1] = value
    status, out, err = run(argv)
    assert message in assert_one_line_error(status, out, err)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["plan", "--dem", "missing.tif", "--start", "1,1", "--goal", "2,2"], "does not exist"),
        (
            ["plan", "--surface", "x", "--bounds", "0,1,0,1", "--mask-below", "0", "--start", "0,0", "--goal", "1,1"],
            "--mask-below applies only to --dem",
        ),
        (["plan", "--scenario", "one-peak", "--dem", "x.npz"], "give --dem or --scenario"),
    ],
)
def test_cli_dem_flags_misused_are_one_line(run, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "x.npz").write_bytes(b"")
    status, out, err = run(argv)
    assert message in assert_one_line_error(status, out, err)


def test_a_raster_result_plots_its_map_and_profile():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dem = wall_raster()
    result = rmdijkstra.plan(dem, (2, 2), (8, 2), graph="lattice", resolution=41)
    fig, (map_ax, profile_ax) = result.plot()
    assert len(map_ax.images) == 1 and map_ax.get_aspect() == 1.0
    assert profile_ax.get_xlim()[1] == pytest.approx(result.length)
    plt.close(fig)


# -- fast evaluation and piecewise quadrature -----------------------------------------------------------------


def test_the_vectorised_bicubic_equals_fitpack():
    from scipy.interpolate import RectBivariateSpline

    from rmdijkstra.surfaces.bspline import BicubicSpline

    rng = np.random.default_rng(5)
    x = np.cumsum(rng.uniform(0.5, 2.0, 23))  # uneven spacing
    y = np.cumsum(rng.uniform(0.5, 2.0, 17))
    fitted = RectBivariateSpline(y, x, rng.normal(size=(17, 23)), kx=3, ky=3, s=0)
    spline = BicubicSpline.from_scipy(fitted)
    px = np.r_[rng.uniform(x[0], x[-1], 500), x[0], x[-1], x[7]]
    py = np.r_[rng.uniform(y[0], y[-1], 500), y[0], y[-1], y[3]]
    orders = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)]
    for order, value in zip(orders, spline.evaluate_vectorised(px, py, orders)):
        np.testing.assert_allclose(value, fitted.ev(py, px, dx=order[1], dy=order[0]), rtol=1e-12, atol=1e-12)


def test_the_cell_polynomials_equal_fitpack():
    """The spline cell by cell (16 power coefficients a cell; each axis's B-splines a cell) against FITPACK:
    every derivative the planner asks for, on uneven cells, on cell edges and corners and just outside."""
    from scipy.interpolate import RectBivariateSpline

    from rmdijkstra.surfaces.bspline import BicubicSpline

    rng = np.random.default_rng(6)
    x = np.cumsum(rng.uniform(0.5, 2.0, 19))
    y = np.cumsum(rng.uniform(0.5, 2.0, 14))
    fitted = RectBivariateSpline(y, x, rng.normal(size=(14, 19)), kx=3, ky=3, s=0)
    from rmdijkstra.surfaces.bspline import CellBases

    spline = BicubicSpline.from_scipy(fitted)
    cells, bases = spline.cell_polynomials(x, y), CellBases(spline, x, y)
    px = np.r_[rng.uniform(x[0], x[-1], 400), x[0], x[-1], x[7], x[2], x[0] - 1e-9]
    py = np.r_[rng.uniform(y[0], y[-1], 400), y[0], y[-1], y[3], y[12], y[5]]
    j = np.clip(np.searchsorted(x, px, side="right") - 1, 0, len(x) - 2)
    i = np.clip(np.searchsorted(y, py, side="right") - 1, 0, len(y) - 2)
    width_x, width_y = x[j + 1] - x[j], y[i + 1] - y[i]
    orders = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (2, 1), (2, 2)]
    # FITPACK clamps a point outside its knots onto them; the B-spline, like the cells, extrapolates.
    outside = spline.evaluate_vectorised(px[-1:], py[-1:], orders)
    for form in (cells, bases):
        values = form.evaluate(i, j, (px - x[j]) / width_x, (py - y[i]) / width_y, width_x, width_y, orders)
        for order, value, beyond in zip(orders, values, outside):
            expected = np.r_[fitted.ev(py[:-1], px[:-1], dx=order[1], dy=order[0]), beyond]
            np.testing.assert_allclose(value, expected, rtol=1e-11, atol=1e-11 * np.abs(expected).max())


def test_a_bicubic_raster_evaluates_the_same_by_its_cell_table_and_by_its_axis_tables(monkeypatch):
    from rmdijkstra.surfaces import raster as raster_module

    dem = wall_raster()
    px, py = np.random.default_rng(7).uniform(0, 10, (2, 300))
    with_table = dem.gradient(px, py), dem.hessian(px, py), dem.height(px, py)
    monkeypatch.setattr(raster_module, "CELL_TABLE_BYTES", 0)
    spline_only = wall_raster()
    from rmdijkstra.surfaces.bspline import CellBases, CellPolynomials

    assert isinstance(spline_only._grid._polynomials, CellBases)
    assert isinstance(dem._grid._polynomials, CellPolynomials)
    without = spline_only.gradient(px, py), spline_only.hessian(px, py), spline_only.height(px, py)
    flat = [
        np.concatenate([np.ravel(part) for part in (*gradient, *hessian, height)])
        for gradient, hessian, height in (with_table, without)
    ]
    assert np.isnan(flat[0]).any()  # the wall's points are NaN both ways
    np.testing.assert_allclose(flat[0], flat[1], rtol=1e-11, atol=1e-11, equal_nan=True)


@given(
    st.lists(
        st.tuples(st.floats(-1, 11), st.floats(-1, 11), st.floats(-1, 11), st.floats(-1, 11)), min_size=1, max_size=30
    )
)
def test_the_blocked_segments_prefilter_misses_none(ends):
    """A segment the summed-area prefilter passes enters no blocked cell: the exact traversal agrees."""
    from rmdijkstra.surfaces.raster import _cell_pieces

    grid = wall_raster()._grid
    ends = np.array(ends, float)
    a, b = ends[:, :2], ends[:, 2:]
    owner, points = _cell_pieces(grid, a, b)
    exact = np.zeros(len(a), bool)
    np.logical_or.at(exact, owner, grid.blocked(points[:, 0], points[:, 1]))
    exact |= grid.blocked(a[:, 0], a[:, 1]) | grid.blocked(b[:, 0], b[:, 1])
    assert not (exact & ~grid.near_blocked(a, b)).any()
    np.testing.assert_array_equal(wall_raster().blocked_segments(a, b), exact)


def kinked_raster():
    """Bilinear z = 3 |x - 5.2| sampled at integer x: slopes -3, 1.8 in the cell [5, 6], then +3."""
    x = np.arange(0.0, 11.0)
    y = np.arange(0.0, 11.0)
    return RasterSurface(np.tile(3 * np.abs(x - 5.2), (11, 1)), x=x, y=y, interpolation="linear")


def kinked_length(a, b):
    """The straight segment's length on :func:`kinked_raster`, piece by piece in closed form."""
    (x0, y0), (x1, y1) = a, b
    cuts = np.unique(np.r_[x0, x1, [c for c in (5.0, 6.0) if min(x0, x1) < c < max(x0, x1)]])
    total = 0.0
    for u, v in itertools.pairwise(cuts):
        slope = -3.0 if v <= 5.0 else (1.8 if v <= 6.0 else 3.0)
        dx, dy = v - u, (v - u) * (y1 - y0) / (x1 - x0)
        total += math.sqrt(dx * dx + dy * dy + (slope * dx) ** 2)
    return total


def test_lengths_across_a_bilinear_rasters_kinks_are_exact():
    from rmdijkstra.geodesic.curves import SpectralCurve
    from rmdijkstra.metric import curve_integral

    dem = kinked_raster()
    a, b = (1.0, 1.0), (9.0, 8.0)
    exact = kinked_length(a, b)
    assert rmdijkstra.surface_length(dem, [a, b])[0] == pytest.approx(exact, rel=1e-13)
    vertices = np.array([a, b])
    curve = SpectralCurve.through(vertices, np.array([0.0, 1.0]), np.linspace(0.0, 1.0, 4), 16)  # 3 elements
    length, _, converged = curve_integral(dem, curve, rtol=1e-12)
    assert converged and length == pytest.approx(exact, rel=1e-13)


@needs_pyproj
def test_raster_planners_and_results_pickle_with_their_frame():
    import pickle

    lon, lat = np.linspace(-124.0, -122.0, 21), np.linspace(47.0, 48.0, 11)
    Lon, Lat = np.meshgrid(lon, lat)
    dem = RasterSurface(100 * np.sin(Lon) * np.cos(Lat), x=lon, y=lat, crs="EPSG:4326")
    planner = rmdijkstra.Planner(dem, samples=200, rng=0)
    result = planner.query((-123.5, 47.2), (-122.5, 47.8))
    copy = pickle.loads(pickle.dumps(planner)).query((-123.5, 47.2), (-122.5, 47.8))
    assert copy.length == result.length
    again = pickle.loads(pickle.dumps(result))
    np.testing.assert_allclose(
        np.column_stack(again.surface.from_plane(*again.vertices[[0, -1]].T)),
        [(-123.5, 47.2), (-122.5, 47.8)],
        atol=1e-9,
    )


@needs_pyproj
def test_a_geographic_rasters_profile_has_longitude_and_latitude():
    lon, lat = np.linspace(-124.0, -122.0, 21), np.linspace(47.0, 48.0, 11)
    dem = RasterSurface(np.zeros((11, 21)), x=lon, y=lat, crs="EPSG:4326")
    profile = rmdijkstra.plan(dem, (-123.5, 47.2), (-122.5, 47.8), samples=0).profile(5)
    assert profile.longitude[0] == pytest.approx(-123.5, abs=1e-9) and profile.latitude[-1] == pytest.approx(47.8)
    rows = profile.to_csv().splitlines()
    assert rows[0] == "distance,x,y,longitude,latitude,z,slope" and len(rows) == 6


@needs_pyproj
def test_bounds_on_a_geographic_raster_are_longitudes_and_latitudes():
    lon, lat = np.linspace(-124.0, -122.0, 41), np.linspace(47.0, 48.0, 21)
    dem = RasterSurface(np.zeros((21, 41)), x=lon, y=lat, crs="EPSG:4326")
    planner = rmdijkstra.Planner(dem, bounds=(-123.5, -122.5, 47.2, 47.8), samples=300, rng=0)
    lon_s, lat_s = dem.from_plane(planner.points[:, 0], planner.points[:, 1])
    assert lon_s.min() >= -123.5 and lon_s.max() <= -122.5 and lat_s.min() >= 47.2 and lat_s.max() <= 47.8
    inner = dem.frame.inner_rectangle((-123.5, -122.5, 47.2, 47.8))
    assert planner.bounds == pytest.approx(inner)
    with pytest.raises(InvalidValueError, match="outside"):
        planner.query((-123.9, 47.5), (-122.6, 47.6))


@needs_pyproj
@pytest.mark.parametrize("south, cells", [(48.0, 26), (65.0, 60)])
def test_every_point_of_a_geographic_raster_can_be_planned_from(south, cells):
    # Its outline's sides are curves in the plane: the plane grid holds the whole outline, its cells beyond
    # it no-data but for a band at the outline's heights. Inside the largest plane rectangle only (before),
    # 97.8 % and 97.1 % of these points were refused-free, and 96.5 % of topobathy's.
    lon, lat = np.linspace(10.0, 12.0, cells), np.linspace(south, south + 1.0, cells)
    dem = RasterSurface(np.add.outer(np.sin(3 * lat), np.cos(2 * lon)) * 100, x=lon, y=lat, crs="EPSG:4326")
    L, B = np.meshgrid(np.linspace(lon[0], lon[-1], 121), np.linspace(lat[0], lat[-1], 121))
    x, y = dem.frame.to_plane(L.ravel(), B.ravel())
    xmin, xmax, ymin, ymax = dem.bounds
    assert x.min() >= xmin and x.max() <= xmax and y.min() >= ymin and y.max() <= ymax
    assert dem.passable(x, y).all()
    corner = (lon[0] + 1e-6, lat[-1] - 1e-6)  # the outline's corner, outside the largest inner rectangle
    route = rmdijkstra.plan(dem, corner, (11.0, south + 0.5), graph="lattice")
    assert np.allclose(dem.from_plane(*route.vertices[0]), corner, atol=1e-9)


@needs_pyproj
def test_a_point_beyond_a_geographic_rasters_cells_is_outside_it_not_on_no_data():
    lon, lat = np.linspace(10.0, 12.0, 21), np.linspace(60.0, 61.0, 11)
    dem = RasterSurface(np.zeros((11, 21)), x=lon, y=lat, crs="EPSG:4326")
    # Its cells reach half a cell (0.05 degrees) beyond the centres: 0.04 is on it, 0.06 is not.
    rmdijkstra.plan(dem, (9.96, 60.5), (11.0, 60.5), graph="lattice")
    with pytest.raises(InvalidValueError, match=r"start \(9.94, 60.5\) \(longitude, latitude\) is outside the raster"):
        rmdijkstra.plan(dem, (9.94, 60.5), (11.0, 60.5), graph="lattice")


def test_a_length_that_cannot_converge_on_a_raster_stops_unconverged(monkeypatch):
    from rmdijkstra import piecewise
    from rmdijkstra.geodesic.curves import SpectralCurve
    from rmdijkstra.metric import curve_integral

    dem = kinked_raster()
    # x(s) = 2 + (s - 0.3)^2 turns back at s = 0.3 (a kink in |x'|, so in the integrand): the bisections home
    # in on that point, one piece per level, until the pieces' halves agree.
    s = np.array([0.0, 0.5, 1.0])
    curve = SpectralCurve.single(np.column_stack([2.0 + (s - 0.3) ** 2, np.full(3, 5.5)]))
    length, _, converged = curve_integral(dem, curve, rtol=1e-12)
    plane = 0.3**2 + 0.7**2  # there and back in x, at the slope -3 of the cell [2, 3]
    assert converged and length == pytest.approx(plane * math.sqrt(1 + 3.0**2), rel=1e-11)
    # With room for no piece to bisect it stops at once, unconverged, and says so.
    monkeypatch.setattr(piecewise, "_MAX_PIECES", 1)
    capped, change, converged = curve_integral(dem, curve, rtol=1e-12)
    assert not converged and capped == pytest.approx(length, rel=1e-2) and change > 0


# -- found by trying it as a new user would ------------------------------------------------------------------


@needs_rasterio
def test_a_packed_geotiff_is_scaled_and_its_unit_read(tmp_path):
    path = tmp_path / "packed.tif"
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        height=6,
        width=6,
        count=1,
        dtype="int16",
        crs="EPSG:32610",
        transform=Affine(10.0, 0.0, 500000.0, 0.0, -10.0, 5200060.0),
    ) as out:
        out.write(np.full((6, 6), 100, dtype="int16"), 1)
        out.scales, out.offsets, out.units = (0.1,), (5.0,), ("meters",)
    dem = read_dem(path)
    assert float(dem.height(500030.0, 5200030.0)) == pytest.approx(15.0, abs=1e-12)  # 100 * 0.1 + 5


@needs_pyproj
def test_points_on_a_geographic_raster_are_longitudes_and_latitudes(recwarn):
    lon, lat = np.linspace(-124.0, -122.0, 21), np.linspace(47.0, 48.0, 11)
    dem = RasterSurface(np.zeros((11, 21)), x=lon, y=lat, crs="EPSG:4326")
    mine = np.array([[-123.0, 47.5], [-122.8, 47.6]])
    planner = rmdijkstra.Planner(dem, points=mine)
    np.testing.assert_allclose(np.column_stack(dem.from_plane(*planner.points.T)), mine, atol=1e-9)


@needs_pyproj
def test_a_raster_too_wide_for_one_projection_warns():
    lon, lat = np.linspace(0.0, 20.0, 41), np.linspace(40.0, 50.0, 21)
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="too long"):
        RasterSurface(np.zeros((21, 41)), x=lon, y=lat, crs="EPSG:4326")


def test_slopes_too_steep_to_measure_are_an_error_not_a_traceback():
    x = np.linspace(0.0, 100.0, 11)
    dem = RasterSurface(1e200 * np.add.outer(x, x), x=x, y=x)
    with pytest.raises(rmdijkstra.RMDijkstraError, match="too steep"):
        rmdijkstra.plan(dem, (20, 50), (80, 60), method="geodesic")


def test_geojson_longitudes_are_minus_180_to_180_and_every_route_file_is_tried(run, tmp_path):
    import matplotlib.cbook as cbook

    topobathy = cbook.get_sample_data("topobathy.npz", asfileobj=False)
    dem = read_dem(topobathy, mask=lambda z: z < 0)
    result = rmdijkstra.plan(dem, (234.8, 49.45), (235.9, 48.65), graph="lattice", resolution=61)
    line = np.array(result.to_geojson()["geometry"]["coordinates"])
    assert line[0, 0] == pytest.approx(234.8 - 360) and line[0, 1] == pytest.approx(49.45)
    argv = [
        "plan",
        "--dem",
        topobathy,
        "--mask-below",
        "0",
        "--start",
        "234.8,49.45",
        "--goal",
        "235.9,48.65",
        "--graph",
        "lattice",
        "--resolution",
        "61",
        "--gpx",
        str(tmp_path / "r.gpx"),
        "--profile",
        str(tmp_path / "r.csv"),
        "--geojson",
        "/dev/full",
    ]
    status, out, err = run(argv)
    assert "--geojson '/dev/full'" in assert_one_line_error(status, out, err)
    assert "surface length" in out and (tmp_path / "r.gpx").exists() and (tmp_path / "r.csv").exists()
    status, out, err = run([*argv[:3], "--mask-below", "nan", *argv[5:13]])
    assert "--mask-below must be a finite height" in assert_one_line_error(status, out, err)


def test_a_distance_field_on_a_raster_with_no_data_plots():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    field = rmdijkstra.Planner(wall_raster(), graph="knn", samples=300, rng=0).distances((2, 2))
    fig, ax = plt.subplots()
    field.plot(ax)
    assert ax.collections
    plt.close(fig)


@needs_pyproj
def test_a_geographic_rasters_own_corner_is_a_valid_goal():
    lon, lat = np.linspace(10.0, 10.5, 26), np.linspace(45.0, 45.5, 26)
    dem = RasterSurface(np.zeros((26, 26)), x=lon, y=lat, crs="EPSG:4326")
    # Its cells' own corner, half a cell beyond the centres: through the projection it is off by rounding.
    start, corner = (lon[0], lat[0]), (lon[-1] + 0.01, lat[-1] + 0.01)
    result = rmdijkstra.plan(dem, start, corner, samples=0)
    (x0, x1), (y0, y1) = dem.frame.to_plane(np.array([start[0], corner[0]]), np.array([start[1], corner[1]]))
    assert result.length == pytest.approx(math.hypot(x1 - x0, y1 - y0), rel=1e-9)


@needs_pyproj
def test_the_json_of_a_geographic_route_carries_its_lonlat(run):
    import matplotlib.cbook as cbook

    status, out, err = run(
        [
            "plan",
            "--dem",
            cbook.get_sample_data("topobathy.npz", asfileobj=False),
            "--mask-below",
            "0",
            "--start",
            "234.8,49.45",
            "--goal",
            "235.9,48.65",
            "--graph",
            "lattice",
            "--resolution",
            "61",
            "--json",
        ]
    )
    assert status == 0, err
    record = json.loads(out)
    assert record["lonlat"]["crs"] == "EPSG:4326"
    # -180..180, as every file writes them (topobathy's own convention is 0..360); as typed under "given".
    np.testing.assert_allclose(record["lonlat"]["start"], [234.8 - 360, 49.45], atol=1e-9)
    np.testing.assert_allclose(record["lonlat"]["vertices"][-1], [235.9 - 360, 48.65], atol=1e-9)
    assert record["given"] == {"start": [234.8, 49.45], "goal": [235.9, 48.65]}


@needs_pyproj
def test_a_point_that_is_no_longitude_is_refused_not_wrapped():
    lon, lat = np.linspace(10.0, 10.5, 11), np.linspace(45.0, 45.5, 11)
    dem = RasterSurface(np.zeros((11, 11)), x=lon, y=lat, crs="EPSG:4326")
    with pytest.raises(InvalidValueError, match=r"start .*not a longitude and latitude"):
        rmdijkstra.plan(dem, (370.2, 45.2), (10.3, 45.3), samples=0)


def test_a_route_file_that_cannot_be_written_names_its_path(tmp_path):
    dem = wall_raster()
    result = rmdijkstra.plan(dem, (2, 2), (8, 2), graph="lattice", resolution=41)
    with pytest.raises(InvalidValueError, match="cannot write it"):
        result.to_geojson(tmp_path / "missing" / "x.geojson")
    with pytest.raises(InvalidValueError, match="path must be a file name"):
        result.profile().to_csv(123.5)


def test_read_dem_refuses_an_unknown_option_and_mask_below_everything_names_its_flag(run, wall_npz):
    with pytest.raises(InvalidTypeError, match="unknown option 'colour'"):
        read_dem(wall_npz, colour="red")
    status, out, err = run(["plan", "--dem", str(wall_npz), "--mask-below", "1e9", "--start", "2,2", "--goal", "8,2"])
    assert "--mask-below 1e+09 masks every cell" in assert_one_line_error(status, out, err)


# -- the lattice on the raster's own grid ----------------------------------------------------------------------


def tilted_cells():
    """A plane z = 0.3 x - 0.2 y + 5 on cells 2 wide and 3 tall (51 x 21 centres over 100 x 60)."""
    x, y = np.linspace(0.0, 100.0, 51), np.linspace(0.0, 60.0, 21)
    X, Y = np.meshgrid(x, y)
    return RasterSurface(0.3 * X - 0.2 * Y + 5, x=x, y=y)


def test_the_lattice_on_a_raster_is_its_cell_centres_every_kth():
    dem = tilted_cells()
    every = rmdijkstra.Planner(dem, graph="lattice")
    assert every.options.cell_step == 1 and every.options.resolution is None
    assert len(every.points) == 51 * 21
    np.testing.assert_array_equal(np.unique(every.points[:, 0]), dem.x)
    np.testing.assert_array_equal(np.unique(every.points[:, 1]), dem.y)
    third = rmdijkstra.Planner(dem, graph="lattice", cell_step=3)
    np.testing.assert_array_equal(np.unique(third.points[:, 0]), dem.x[::3])
    np.testing.assert_array_equal(np.unique(third.points[:, 1]), dem.y[::3])
    # Inside narrower bounds only the centres there: x from 10 to 50 (21 centres), y from 9 to 30 (8).
    inside = rmdijkstra.Planner(dem, graph="lattice", bounds=(10, 50, 9, 30))
    assert len(inside.points) == 21 * 8 and inside.points[:, 0].min() == 10 and inside.points[:, 1].max() == 30
    # The user's square grid when asked for.
    square = rmdijkstra.Planner(dem, graph="lattice", resolution=9)
    assert len(square.points) == 81 and square.options.cell_step is None


def test_a_route_along_a_stencil_step_of_the_cells_is_the_straight_segment():
    """From (10, 9) to (70, 54): 30 cells by 15, the stencil's (2, 1) step repeated, on the tilted plane:
    sqrt(60^2 + 45^2 + (0.3 * 60 - 0.2 * 45)^2) = sqrt(5706) exactly. A square lattice over the same bounds
    has no nodes there: its path zig-zags and is longer."""
    dem = tilted_cells()
    result = rmdijkstra.plan(dem, (10, 9), (70, 54), graph="lattice")
    assert result.length == pytest.approx(math.sqrt(5706.0), rel=1e-13)
    assert result.diagnostics["lattice_shape"] == (51, 21)
    nodes = result.nodes[result.path_nodes]  # all on the segment: cross products with (60, 45) vanish
    np.testing.assert_allclose(60 * (nodes[:, 1] - 9) - 45 * (nodes[:, 0] - 10), 0.0, atol=1e-9)
    square = rmdijkstra.plan(dem, (10, 9), (70, 54), graph="lattice", resolution=33)
    assert square.length > result.length * (1 + 1e-3)


def test_a_large_raster_is_stepped_to_at_most_257_squared_nodes_by_default():
    x = np.linspace(0.0, 1000.0, 600)
    dem = RasterSurface(np.zeros((600, 600)), x=x, y=x)
    planner = rmdijkstra.Planner(dem, graph="lattice")
    assert planner.options.cell_step == 3  # 600^2 / 257^2 = 5.45 cells a node: every 3rd on each axis
    assert len(planner.points) == 200 * 200 <= rmdijkstra.planner.DEFAULT_RASTER_LATTICE_NODES


def test_the_raster_lattice_avoids_no_data_and_its_nodes_there():
    dem = wall_raster()
    planner = rmdijkstra.Planner(dem, graph="lattice", cell_step=1)
    result = planner.query((2, 2), (8, 2))
    assert not dem.blocked_segments(result.vertices[:-1], result.vertices[1:]).any()
    # The centres on impassable terrain are the wall's no-data cells: passable terrain is closed, and a
    # centre beside them is on its edge.
    X, Y = np.meshgrid(dem.x, dem.y)
    assert planner.roadmap.dropped_nodes == int((~dem.passable(X, Y)).sum()) == int(dem.no_data.sum()) > 0
    beside = ~dem.no_data & binary_dilation(dem.no_data)
    assert beside.any() and dem.passable(X[beside], Y[beside]).all()


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"cell_step": 0}, InvalidValueError, "cell_step must be"),
        ({"cell_step": 2.5}, InvalidValueError, "cell_step must be an integer >= 1, got 2.5"),
        ({"cell_step": "2"}, InvalidTypeError, "cell_step must be an integer"),
        ({"cell_step": 2, "resolution": 9}, InvalidValueError, "give resolution .* or cell_step .*, not both"),
        ({"cell_step": 40}, InvalidValueError, "cell_step 40 leaves a lattice of 2 x 1 cell centres"),
        ({"cell_step": 2, "method": "geodesic"}, InvalidValueError, "cell_step=2 does not apply to method 'geodesic'"),
        ({"cell_step": 2, "graph": "knn"}, InvalidValueError, "cell_step=2 does not apply to graph 'knn'"),
    ],
)
def test_bad_cell_steps_are_clear_errors(kwargs, error, match):
    options = {"graph": "lattice", **kwargs}
    if options.get("method") == "geodesic":
        options.pop("graph")
    with pytest.raises(error, match=match):
        rmdijkstra.Planner(tilted_cells(), **options)


def test_cell_step_on_a_surface_without_cells_is_refused():
    with pytest.raises(InvalidValueError, match=r"cell_step lays the lattice on a raster's cells.*give resolution"):
        rmdijkstra.Planner("x*y", bounds=(0, 1, 0, 1), graph="lattice", cell_step=2)


def test_cli_lattice_on_the_dems_cells(run, wall_npz, tmp_path):
    status, out, err = run(
        [
            "plan",
            "--dem",
            str(wall_npz),
            "--mask-below",
            "0",
            "--start",
            "2,2",
            "--goal",
            "8,2",
            "--graph",
            "lattice",
            "--cell-step",
            "2",
        ]
    )
    assert status == 0, err
    assert "lattice on the raster's cell centres (one in every 2 cells)" in out
    status, out, err = run(
        ["plan", "--dem", str(wall_npz), "--start", "2,2", "--goal", "8,2", "--graph", "lattice", "--cell-step", "0"]
    )
    assert "--cell-step must be" in assert_one_line_error(status, out, err)


def test_a_refinement_error_is_called_impassable_only_where_it_is_on_no_data():
    """Before, any SurfaceError on a raster was reported as running into no-data."""
    import importlib

    candidates = importlib.import_module("rmdijkstra.geodesic.candidates")
    dem = wall_raster()

    def failing_at(point):
        def how(*args, **kwargs):
            raise rmdijkstra.SurfaceError(f"surface height(x, y) returned a non-finite value at {point}", point)

        return how

    found, reason = candidates.refined_with(failing_at((5.0, 2.0)), dem, None, None, None)  # inside the wall
    assert found is None and reason == candidates.IMPASSABLE_REASON
    found, reason = candidates.refined_with(failing_at((2.0, 9.0)), dem, None, None, None)  # on valid cells
    assert found is None and reason == "surface height(x, y) returned a non-finite value at (2.0, 9.0)"


@given(
    st.integers(6, 30),
    st.integers(6, 30),
    st.floats(0.5, 4.0),
    st.floats(0.5, 4.0),
    st.integers(1, 3),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
)
def test_a_lattice_on_any_rasters_cells_is_its_centres_and_no_shorter_than_the_plane(nx, ny, dx, dy, step, a, b):
    """On a tilted plane any raster's cell lattice holds exactly its centres every step-th, and its path is
    never shorter than the straight segment (the plane's geodesic), its graph cost its measured length."""
    x, y = 100.0 + dx * np.arange(nx), -50.0 + dy * np.arange(ny)
    X, Y = np.meshgrid(x, y)
    dem = RasterSurface(a * X + b * Y, x=x, y=y)
    planner = rmdijkstra.Planner(dem, graph="lattice", cell_step=step)
    np.testing.assert_array_equal(np.unique(planner.points[:, 0]), x[::step])
    np.testing.assert_array_equal(np.unique(planner.points[:, 1]), y[::step])
    start, goal = (x[1], y[-2]), (x[-2], y[1])
    result = planner.query(start, goal)
    d = np.subtract(goal, start)
    straight = math.sqrt(d @ d + (a * d[0] + b * d[1]) ** 2)
    assert result.length >= straight * (1 - 1e-12)
    assert result.graph_cost == pytest.approx(result.length, rel=1e-12)


def test_the_default_cell_step_keeps_the_lattice_within_its_node_cap(monkeypatch):
    """21 x 19 centres under a cap of 100: sqrt(399 / 100) rounds up to 2, but 11 x 10 = 110 nodes would
    exceed it; the step is 3 (7 x 7 = 49)."""
    monkeypatch.setattr(rmdijkstra.planner, "DEFAULT_RASTER_LATTICE_NODES", 100)
    x, y = np.linspace(0.0, 20.0, 21), np.linspace(0.0, 18.0, 19)
    planner = rmdijkstra.Planner(RasterSurface(np.zeros((19, 21)), x=x, y=y), graph="lattice")
    assert planner.options.cell_step == 3 and len(planner.points) == 49


def test_bounds_within_one_cell_get_the_square_lattice_unless_a_cell_step_is_given():
    dem = tilted_cells()  # cells 2 wide
    narrow = rmdijkstra.Planner(dem, graph="lattice", bounds=(10.5, 11.5, 3, 30))
    assert narrow.options.cell_step is None and len(narrow.points) == 33 * 33
    with pytest.raises(
        InvalidValueError,
        match=r"cell_step 1 leaves a lattice of 0 x 10 .*widen the bounds, or give "
        r"resolution",
    ):
        rmdijkstra.Planner(dem, graph="lattice", bounds=(10.5, 11.5, 3, 30), cell_step=1)


def test_start_equal_to_goal_on_a_cell_lattice_is_described(run, wall_npz):
    status, out, err = run(["plan", "--dem", str(wall_npz), "--start", "2,2", "--goal", "2,2", "--graph", "lattice"])
    assert status == 0, err
    assert "41 x 41 lattice on the raster's cell centres (every cell)" in out
    assert rmdijkstra.plan(wall_raster(), (2, 2), (2, 2), graph="lattice").diagnostics["lattice_shape"] == (41, 41)


def test_a_cell_lattice_cut_by_no_data_says_to_lower_the_cell_step():
    x = np.linspace(0.0, 10.0, 41)
    X, Y = np.meshgrid(x, x)
    wall = np.abs(X - 5) < 1
    dem = RasterSurface(np.zeros_like(X), x=x, y=x, mask=wall)  # a wall from edge to edge: no step can help
    with pytest.raises(rmdijkstra.NoPathError, match=r"no-data .* walls the goal off from the start"):
        rmdijkstra.plan(dem, (2, 2), (8, 2), graph="lattice", cell_step=2)
    # A gap in the wall a fine lattice passes and a coarse one misses: lowering the step is the remedy.
    gap = RasterSurface(np.zeros_like(X), x=x, y=x, mask=wall & (np.abs(Y - 5.375) > 0.2))
    with pytest.raises(
        rmdijkstra.NoPathError, match=r"lattice on the raster's cells .* is disconnected; lower cell_step"
    ):
        rmdijkstra.plan(gap, (2, 2), (8, 2), graph="lattice", cell_step=4)
    assert rmdijkstra.plan(gap, (2, 2), (8, 2), graph="lattice", cell_step=1).length > 6
