"""Path statistics, the elevation profile and the GIS exports, against closed forms and independent measures."""

import json
import math
import pickle
import xml.etree.ElementTree as ET
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.special import ellipeinc

import rmdijkstra
from rmdijkstra import InvalidTypeError, InvalidValueError, plan, polyline_length, scenario
from rmdijkstra.geodesic import PolylineCurve, SpectralCurve
from rmdijkstra.profile import PathStatistics, Profile
from support import TiltedPlane, tilted_length

BOUNDS = (0.0, 10.0, 0.0, 10.0)
GRAPH_METHODS = [m for m in rmdijkstra.METHODS if m != "geodesic"]
GPX = "{http://www.topografix.com/GPX/1/1}"

# z = 3 sin x along y = 5, from x = 0.5 to 9.5: a developable surface whose straight segment is the geodesic.
SINE, SINE_START, SINE_GOAL = "3*sin(x)", (0.5, 5.0), (9.5, 5.0)
# Its rises between the extrema pi/2 (z = 3), 3 pi/2 (-3), 5 pi/2 (3): up, down, up, down.
SINE_GAIN = (3 - 3 * math.sin(0.5)) + 6
SINE_LOSS = 6 + (3 - 3 * math.sin(9.5))


def sine_arc(x):
    """Closed-form surface distance along z = 3 sin x from x = 0.5: int sqrt(1 + 9 cos^2) = sqrt(10) E(x | 9/10)."""
    return math.sqrt(10.0) * (ellipeinc(x, 0.9) - ellipeinc(0.5, 0.9))


def sine_mean_slope():
    """Mean of atan(3 |cos x|) over [0.5, 9.5] in degrees, by scipy's adaptive quadrature, split at the kinks."""
    kinks = [math.pi / 2, 3 * math.pi / 2, 5 * math.pi / 2]
    value, _ = quad(
        lambda x: math.atan(3 * abs(math.cos(x))), 0.5, 9.5, points=kinks, epsabs=0, epsrel=1e-13, limit=200
    )
    return math.degrees(value / 9.0)


@pytest.fixture(scope="module")
def sine_segment():
    return plan(SINE, SINE_START, SINE_GOAL, bounds=BOUNDS, samples=0)


@pytest.fixture(scope="module")
def sine_geodesic():
    return plan(SINE, SINE_START, SINE_GOAL, bounds=BOUNDS, method="geodesic")


@pytest.fixture(scope="module")
def peak_geodesic():
    return scenario("one-peak").plan("geodesic")


class FakeFrame:
    """The duck-typed frame of a georeferenced raster: a shifted UTM-like CRS and a linear lon/lat."""

    crs_name = "EPSG:32610"
    geographic = False

    def from_plane(self, x, y):
        return np.asarray(x) + 500000.0, np.asarray(y) + 4100000.0

    def to_plane(self, x, y):
        return np.asarray(x) - 500000.0, np.asarray(y) - 4100000.0

    def to_lonlat(self, x, y):
        return -123.0 + np.asarray(x) / 1000.0, 37.0 + np.asarray(y) / 2000.0

    def elevation_in_metres(self, z):
        return 0.3048 * np.asarray(z)


class FramedSine:
    """3 sin x with a frame, as a georeferenced raster surface would have."""

    def __init__(self, frame):
        self.frame = frame

    def height(self, x, y):
        return 3.0 * np.sin(x) + 0.0 * y

    def gradient(self, x, y):
        return 3.0 * np.cos(x) + 0.0 * y, 0.0 * x


def framed(frame, **kwargs):
    return plan(FramedSine(frame), SINE_START, SINE_GOAL, bounds=BOUNDS, samples=0, **kwargs)


# ---------------------------------------------------------------- closed forms


@pytest.mark.parametrize("p, q", [(0.5, -0.2), (-1.0, 2.0), (0.0, 0.0)])
@pytest.mark.parametrize("method", ["rm-dijkstra", "geodesic"])
def test_plane_statistics_and_profile_are_the_closed_form(p, q, method):
    start, goal = np.array([0.5, 2.0]), np.array([9.0, 7.5])
    result = plan(
        TiltedPlane(p, q), start, goal, bounds=BOUNDS, method=method, **({} if method == "geodesic" else {"samples": 0})
    )
    d = goal - start
    rise = p * d[0] + q * d[1]
    stats = result.statistics
    assert stats.surface_length == result.length == pytest.approx(tilted_length(p, q, start, goal), rel=1e-12)
    assert stats.plane_length == pytest.approx(np.hypot(*d), rel=1e-12)
    assert stats.elevation_gain == pytest.approx(max(rise, 0.0), abs=1e-12)
    assert stats.elevation_loss == pytest.approx(max(-rise, 0.0), abs=1e-12)
    slope = math.degrees(math.atan(abs(rise) / np.hypot(*d)))
    # The slope is first order in the direction: the geodesic's direction wobbles by about 1e-12 rad (its length,
    # second order, is exact to rounding), which shows in its steepest slope as a few 1e-10 degrees.
    assert stats.max_slope == pytest.approx(slope, abs=1e-9)
    assert stats.mean_slope == pytest.approx(slope, abs=1e-10)
    profile = result.profile(7)
    fraction = np.linspace(0, 1, 7)
    np.testing.assert_allclose(profile.distance, fraction * result.length, rtol=0, atol=1e-13)
    np.testing.assert_allclose(profile.x, start[0] + fraction * d[0], rtol=0, atol=1e-11)
    np.testing.assert_allclose(profile.y, start[1] + fraction * d[1], rtol=0, atol=1e-11)
    np.testing.assert_allclose(profile.z, p * profile.x + q * profile.y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(profile.slope, math.copysign(slope, rise), rtol=0, atol=1e-9)  # the same wobble


def test_a_bent_polyline_on_a_plane_weighs_each_segment_by_its_plane_length():
    """Up one segment, down the next: gain, loss and the slopes per segment, the mean by plane distance."""
    surface = TiltedPlane(1.0, 0.0)  # z = x
    base = plan(surface, (0, 0), (1, 1), bounds=BOUNDS, samples=0)
    vertices = np.array([[1.0, 1.0], [4.0, 5.0], [2.0, 5.0]])  # rise 3 over 5, then fall 2 over 2
    bent = replace(
        base,
        vertices=vertices,
        smooth_curve=PolylineCurve(vertices),
        length=polyline_length(surface, vertices),
        start=vertices[0],
        goal=vertices[-1],
    )
    stats = bent.statistics
    assert stats.elevation_gain == pytest.approx(3.0, rel=1e-14)
    assert stats.elevation_loss == pytest.approx(2.0, rel=1e-14)
    assert stats.plane_length == pytest.approx(7.0, rel=1e-14)
    up, down = math.degrees(math.atan(3 / 5)), 45.0
    assert stats.max_slope == pytest.approx(down, rel=1e-13)
    assert stats.mean_slope == pytest.approx((5 * up + 2 * down) / 7, rel=1e-13)
    assert stats.surface_length == pytest.approx(math.sqrt(34) + math.sqrt(8), rel=1e-13)


@pytest.mark.parametrize("which", ["sine_segment", "sine_geodesic"])
def test_sine_gain_loss_and_slopes_are_the_closed_form(which, request):
    result = request.getfixturevalue(which)
    assert isinstance(result.smooth_curve, SpectralCurve if which == "sine_geodesic" else PolylineCurve)
    stats = result.statistics
    # Found at the sign changes of dz/ds (bisected), these are exact to rounding: measured 2e-16 and 2e-15.
    assert stats.elevation_gain == pytest.approx(SINE_GAIN, rel=1e-12)
    assert stats.elevation_loss == pytest.approx(SINE_LOSS, rel=1e-12)
    # |cos x| = 1 at x = pi, 2 pi, 3 pi on the path: the steepest slope is atan(3).
    assert stats.max_slope == pytest.approx(math.degrees(math.atan(3.0)), rel=1e-12)
    assert stats.mean_slope == pytest.approx(sine_mean_slope(), rel=1e-11)
    assert stats.plane_length == pytest.approx(9.0, rel=1e-12)
    assert stats.surface_length == pytest.approx(sine_arc(9.5), rel=1e-12)


@pytest.mark.parametrize("which", ["sine_segment", "sine_geodesic"])
def test_sine_profile_is_equally_spaced_in_the_closed_form_distance(which, request):
    result = request.getfixturevalue(which)
    profile = result.profile(101)
    assert len(profile) == 101
    np.testing.assert_array_equal(profile.distance, np.linspace(0, result.length, 101))
    # The inversion of the cumulative length: measured 5e-16 (segment) and 5e-15 (geodesic) of the length.
    exact = np.array([sine_arc(x) for x in profile.x])
    np.testing.assert_allclose(profile.distance, exact, rtol=0, atol=1e-12 * result.length)
    np.testing.assert_allclose(profile.y, 5.0, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(profile.z, 3 * np.sin(profile.x))
    np.testing.assert_allclose(profile.slope, np.degrees(np.arctan(3 * np.cos(profile.x))), rtol=0, atol=1e-9)
    np.testing.assert_array_equal([profile.x[0], profile.x[-1]], [0.5, 9.5])


def test_a_kinked_surface_gains_exactly_at_its_crease():
    """z = |x - 5|: dz/ds jumps from -1 to +1 at x = 5; the cut is put there and the totals are exact."""
    result = plan("abs(x-5)+0*y", (0, 0), (10, 3), bounds=BOUNDS, samples=0)
    stats = result.statistics
    assert stats.elevation_gain == pytest.approx(5.0, rel=1e-13)
    assert stats.elevation_loss == pytest.approx(5.0, rel=1e-13)
    slope = math.degrees(math.atan(10 / math.hypot(10, 3)))
    assert stats.max_slope == pytest.approx(slope, rel=1e-13)
    assert stats.mean_slope == pytest.approx(slope, rel=1e-13)


# ---------------------------------------------------------------- independent measures


def test_curved_geodesic_statistics_match_a_dense_sampling(peak_geodesic):
    """No closed form: the smooth curve at 2e5 + 1 points, differences of the heights (error ~h^2, ~1e-12)."""
    result = peak_geodesic
    curve, surface = result.smooth_curve, result.surface
    assert isinstance(curve, SpectralCurve)
    t = np.linspace(0, 1, 200_001)
    points, velocities = curve.evaluate(t)
    z = surface.height(points[:, 0], points[:, 1])
    dz = np.diff(z)
    stats = result.statistics
    assert stats.elevation_gain == pytest.approx(dz[dz > 0].sum(), rel=1e-10)
    assert stats.elevation_loss == pytest.approx(-dz[dz < 0].sum(), rel=1e-10)
    assert stats.plane_length == pytest.approx(np.hypot(*np.diff(points, axis=0).T).sum(), rel=1e-10)
    gx, gy = surface.gradient(points[:, 0], points[:, 1])
    sampled = np.degrees(np.arctan(np.abs(gx * velocities[:, 0] + gy * velocities[:, 1]) / np.hypot(*velocities.T)))
    # The refined maximum is the curve's (a real point of it): at least the samples', and close to it.
    assert sampled.max() - 1e-12 <= stats.max_slope <= sampled.max() + 1e-8
    # The geodesic's plane length is its smooth curve's, not the sampled polyline's (a little shorter).
    assert stats.plane_length >= result.plane_length


@pytest.mark.parametrize("method", rmdijkstra.METHODS)
def test_gain_minus_loss_is_the_net_rise_for_every_method(method, peak_geodesic):
    s = scenario("one-peak")
    result = peak_geodesic if method == "geodesic" else s.plan(method, rng=2, samples=150)
    stats = result.statistics
    ends = s.surface.height(np.array([s.start[0], s.goal[0]]), np.array([s.start[1], s.goal[1]]))
    assert stats.elevation_gain >= 0 and stats.elevation_loss >= 0
    assert stats.elevation_gain - stats.elevation_loss == pytest.approx(ends[1] - ends[0], abs=1e-14)
    if method != "geodesic":  # the polyline's heights, densely: the sum of positive differences
        dz = np.diff(rmdijkstra.lift(s.surface, result.vertices, 20_000)[:, 2])
        assert stats.elevation_gain == pytest.approx(dz[dz > 0].sum(), abs=1e-8)
        assert stats.plane_length == pytest.approx(result.plane_length, rel=1e-14)
    assert stats.surface_length == result.length > stats.plane_length
    assert 0 < stats.mean_slope <= stats.max_slope < 90
    assert stats.to_dict() == {
        "surface_length": stats.surface_length,
        "plane_length": stats.plane_length,
        "elevation_gain": stats.elevation_gain,
        "elevation_loss": stats.elevation_loss,
        "max_slope": stats.max_slope,
        "mean_slope": stats.mean_slope,
    }


WAVY = "sin(x)*cos(0.7*y) + 0.3*x"
points_in_bounds = st.tuples(st.floats(0, 10), st.floats(0, 10))


@settings(max_examples=40)
@given(start=points_in_bounds, goal=points_in_bounds, method=st.sampled_from(GRAPH_METHODS), n=st.integers(2, 60))
def test_profile_invariants_on_a_wavy_surface(start, goal, method, n):
    result = plan(WAVY, start, goal, bounds=BOUNDS, method=method, samples=60, rng=0)
    surface, vertices = result.surface, result.vertices
    profile = result.profile(n)
    assert profile.distance[0] == 0 and profile.distance[-1] == result.length
    assert np.all(np.diff(profile.distance) >= 0)
    np.testing.assert_array_equal(profile.z, surface.height(profile.x, profile.y))
    np.testing.assert_array_equal([[profile.x[0], profile.y[0]], [profile.x[-1], profile.y[-1]]], [start, goal])
    stats = result.statistics
    z0, z1 = surface.height(np.array([start[0], goal[0]]), np.array([start[1], goal[1]]))
    assert min(stats.elevation_gain, stats.elevation_loss) >= 0
    assert stats.elevation_gain - stats.elevation_loss == pytest.approx(z1 - z0, abs=1e-13)
    assert stats.max_slope >= np.abs(profile.slope).max() - 1e-9
    if len(vertices) < 2 or result.length == 0:
        return
    # Each profile point lies on the polyline, at its distance: checked by polyline_length of the part up to it.
    _, per_segment = polyline_length(surface, vertices, per_segment=True)
    before = np.r_[0.0, np.cumsum(per_segment)]
    for k in (1, n // 2, n - 2):  # a few points: each check is an adaptive quadrature
        point = np.array([profile.x[k], profile.y[k]])
        segment = min(int(np.searchsorted(before, profile.distance[k], side="right")) - 1, len(vertices) - 2)
        a, b = vertices[segment], vertices[segment + 1]
        cross = (b - a)[0] * (point - a)[1] - (b - a)[1] * (point - a)[0]
        assert abs(cross) <= 1e-9 * max(np.hypot(*(b - a)), 1.0)
        part = before[segment] + polyline_length(surface, np.vstack([a, point]))
        assert part == pytest.approx(profile.distance[k], abs=1e-9 * result.length)


def test_start_equal_to_goal_has_zero_statistics_and_a_standing_profile():
    result = plan(WAVY, (3, 4), (3, 4), bounds=BOUNDS, samples=20, rng=0)
    assert result.statistics == PathStatistics(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    profile = result.profile(3)
    np.testing.assert_array_equal(profile.distance, [0, 0, 0])
    np.testing.assert_array_equal(profile.x, [3, 3, 3])
    assert len(result.to_geojson()["geometry"]["coordinates"]) == 2  # a LineString needs two positions


# ---------------------------------------------------------------- bad input and missing surfaces


@pytest.mark.parametrize("n", [1, 0, -5, True, False, 2.5, float("nan"), float("inf")])
def test_bad_profile_size_is_an_error_naming_it(n, sine_segment):
    with pytest.raises(InvalidValueError, match=rf"^n must be an integer >= 2, got {n!r}$"):
        sine_segment.profile(n)
    with pytest.raises(InvalidValueError, match=r"^n must be an integer >= 2"):
        sine_segment.to_geojson(n=n)


@pytest.mark.parametrize("n", ["3", None, [3]])
def test_a_profile_size_that_is_not_a_number_is_a_type_error(n, sine_segment):
    with pytest.raises(InvalidTypeError, match=r"^n must be an integer >= 2"):
        sine_segment.profile(n)


def test_numpy_integers_are_profile_sizes(sine_segment):
    assert len(sine_segment.profile(np.int64(5))) == 5


def test_without_a_surface_statistics_say_why_and_to_dict_leaves_them_out():
    result = plan(lambda x, y: np.sin(x) + y, (1, 1), (8, 2), bounds=BOUNDS, samples=30, rng=0)
    assert "statistics" in result.to_dict()
    clone = pickle.loads(pickle.dumps(result))
    assert clone.surface is None
    for attempt in (
        lambda: clone.statistics,
        lambda: clone.profile(),
        lambda: clone.to_geojson(),
        lambda: clone.to_gpx(),
        lambda: clone.plot_profile(),
    ):
        with pytest.raises(InvalidValueError, match="no surface to measure its path on"):
            attempt()
    record = clone.to_dict()
    assert "statistics" not in record and record["length"] == result.length


class Cone:
    """z = |(x, y)|: its gradient is not finite at the apex, where the path starts."""

    def height(self, x, y):
        return np.hypot(x, y)

    def gradient(self, x, y):
        r = np.hypot(x, y)
        with np.errstate(invalid="ignore", divide="ignore"):
            return x / r, y / r


def test_a_path_from_a_singular_point_has_no_statistics_and_to_dict_leaves_them_out():
    result = plan(Cone(), (0, 0), (5, 5), bounds=BOUNDS, samples=0)
    assert result.length == pytest.approx(10.0, rel=1e-14)
    with pytest.raises(rmdijkstra.SurfaceError, match="non-finite"):
        _ = result.statistics  # the property raises
    record = result.to_dict()
    assert "statistics" not in record and record["length"] == result.length


def test_to_dict_holds_the_statistics_and_pickles_with_them(sine_geodesic):
    record = sine_geodesic.to_dict()
    assert record["statistics"] == sine_geodesic.statistics.to_dict()
    json.dumps(record["statistics"], allow_nan=False)
    clone = pickle.loads(pickle.dumps(sine_geodesic))  # an expression surface pickles
    assert clone.statistics == sine_geodesic.statistics


# ---------------------------------------------------------------- GeoJSON


def test_geojson_round_trips_without_nan(sine_segment, tmp_path):
    feature = sine_segment.to_geojson(tmp_path / "path.geojson")
    assert json.loads(json.dumps(feature, allow_nan=False)) == feature
    assert json.loads((tmp_path / "path.geojson").read_text()) == feature
    assert feature["type"] == "Feature" and feature["geometry"]["type"] == "LineString"
    coordinates = np.array(feature["geometry"]["coordinates"])
    np.testing.assert_array_equal(coordinates[:, :2], sine_segment.vertices)
    np.testing.assert_array_equal(coordinates[:, 2], 3 * np.sin(sine_segment.vertices[:, 0]))
    properties = feature["properties"]
    assert properties["method"] == "rm-dijkstra" and properties["length"] == sine_segment.length
    assert properties["graph_cost"] == sine_segment.graph_cost
    assert properties["error_estimate"] is None and "converged" not in properties
    assert properties["statistics"] == sine_segment.statistics.to_dict()
    assert "crs" not in feature


def test_geojson_of_a_geodesic_resampled_and_an_infinite_estimate_as_null(sine_geodesic):
    feature = sine_geodesic.to_geojson(n=17)
    assert len(feature["geometry"]["coordinates"]) == 17
    assert feature["properties"]["converged"] is True
    assert feature["properties"]["error_estimate"] == sine_geodesic.error_estimate
    assert len(sine_geodesic.to_geojson()["geometry"]["coordinates"]) == len(sine_geodesic.vertices)
    failed = replace(sine_geodesic, error_estimate=float("inf"), graph_cost=float("nan"))
    properties = json.loads(json.dumps(failed.to_geojson(n=3), allow_nan=False))["properties"]
    assert properties["error_estimate"] is None and properties["graph_cost"] is None


def test_geojson_with_a_frame_is_in_its_crs_when_asked_and_in_lonlat_by_default():
    result = framed(FakeFrame())
    feature = result.to_geojson(n=5, crs="native")
    assert feature["crs"] == {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32610"}}
    assert feature["properties"]["coordinates"] == "native" and feature["properties"]["crs"] == "EPSG:32610"
    coordinates = np.array(feature["geometry"]["coordinates"])
    profile = result.profile(5)
    np.testing.assert_array_equal(coordinates[:, 0], profile.x + 500000.0)
    np.testing.assert_array_equal(coordinates[:, 1], profile.y + 4100000.0)
    np.testing.assert_array_equal(coordinates[:, 2], profile.z)
    # RFC 7946: WGS84 longitude and latitude (the frame's to_lonlat), heights in metres, no crs member.
    feature = result.to_geojson(n=5)
    assert "crs" not in feature and feature["properties"]["coordinates"] == "lonlat"
    coordinates = np.array(feature["geometry"]["coordinates"])
    np.testing.assert_allclose(coordinates[:, 0], -123.0 + profile.x / 1000.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(coordinates[:, 1], 37.0 + profile.y / 2000.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(coordinates[:, 2], 0.3048 * profile.z, rtol=1e-15)


class GeographicFrame(FakeFrame):
    """Longitude and latitude are the plane here (the planner converts a geographic frame's query points)."""

    crs_name = "EPSG:4326"
    geographic = True

    def from_plane(self, x, y):
        return np.asarray(x, float), np.asarray(y, float)

    to_plane = from_plane

    def inner_rectangle(self, box):
        return tuple(float(v) for v in box)


@pytest.mark.parametrize(
    "frame, name, expected",
    [
        (GeographicFrame(), "EPSG:4326", None),  # longitude and latitude: GeoJSON's default, no member
        (FakeFrame(), None, None),
        (FakeFrame(), "Local grid", "Local grid"),
        (FakeFrame(), "epsg:2227", "urn:ogc:def:crs:EPSG::2227"),
    ],
)
def test_geojson_crs_member_only_for_a_named_projected_crs(frame, name, expected):
    frame.crs_name = name
    feature = framed(frame).to_geojson(crs="native")
    assert feature.get("crs", {}).get("properties", {}).get("name") == expected


# ---------------------------------------------------------------- GPX


def test_gpx_parses_with_the_frames_longitude_latitude_and_metres(tmp_path):
    result = framed(FakeFrame())
    text = result.to_gpx(tmp_path / "path.gpx", n=9)
    assert (tmp_path / "path.gpx").read_text(encoding="utf-8") == text
    root = ET.fromstring(text)
    assert root.tag == f"{GPX}gpx" and root.get("version") == "1.1" and root.get("creator") == "rmdijkstra"
    tracks = root.findall(f"{GPX}trk")
    assert len(tracks) == 1
    points = tracks[0].findall(f"{GPX}trkseg/{GPX}trkpt")
    assert len(points) == 9
    profile = result.profile(9)
    lat = np.array([float(p.get("lat")) for p in points])
    lon = np.array([float(p.get("lon")) for p in points])
    ele = np.array([float(p.find(f"{GPX}ele").text) for p in points])
    np.testing.assert_allclose(lon, -123.0 + profile.x / 1000.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(lat, 37.0 + profile.y / 2000.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ele, 0.3048 * profile.z, rtol=0, atol=1e-6)
    assert "e" not in "".join(p.get("lat") + p.get("lon") for p in points).lower()  # xsd:decimal, no exponent
    assert len(ET.fromstring(result.to_gpx()).findall(f"{GPX}trk/{GPX}trkseg/{GPX}trkpt")) == len(result.vertices)


def test_gpx_without_elevation_in_metres_takes_the_heights():
    class Frame(FakeFrame):
        elevation_in_metres = None

    points = ET.fromstring(framed(Frame()).to_gpx(n=3)).findall(f"{GPX}trk/{GPX}trkseg/{GPX}trkpt")
    assert float(points[0].find(f"{GPX}ele").text) == pytest.approx(3 * math.sin(0.5), abs=1e-6)


def test_gpx_needs_a_georeferenced_surface(sine_segment):
    with pytest.raises(InvalidValueError, match=r"GPX needs .* georeferenced raster surface .*CRS"):
        sine_segment.to_gpx()

    class NoCRS(FakeFrame):
        crs_name = None

        def to_lonlat(self, x, y):
            raise InvalidValueError("the raster has no crs")

    with pytest.raises(InvalidValueError, match=r"GPX needs .* georeferenced.*the raster has no crs"):
        framed(NoCRS()).to_gpx()

    class NoLonLat:
        crs_name, geographic = None, False

        def from_plane(self, x, y):
            return x, y

    with pytest.raises(InvalidValueError, match=r"GPX needs .* georeferenced"):
        framed(NoLonLat()).to_gpx()


# ---------------------------------------------------------------- CSV and the figure


def test_profile_csv_has_the_header_and_a_row_per_point(sine_segment, tmp_path):
    profile = sine_segment.profile(12)
    assert isinstance(profile, Profile)
    text = profile.to_csv(tmp_path / "profile.csv")
    assert (tmp_path / "profile.csv").read_text() == text
    lines = text.splitlines()
    assert lines[0] == "distance,x,y,z,slope" and len(lines) == 13
    table = np.loadtxt(lines[1:], delimiter=",")
    for column, name in enumerate(["distance", "x", "y", "z", "slope"]):
        np.testing.assert_array_equal(table[:, column], getattr(profile, name))  # round-trip precision


def test_plot_profile_draws_elevation_against_distance(sine_segment):
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    fig, returned = sine_segment.plot_profile(ax, n=50, slope=True)
    assert returned is ax and fig is ax.figure and len(fig.axes) == 2  # the slope's twin axes
    assert ax.get_xlabel() == "distance along the surface" and ax.get_ylabel() == "elevation z"
    x, z = ax.get_lines()[0].get_data()
    profile = sine_segment.profile(50)
    np.testing.assert_array_equal(x, profile.distance)
    np.testing.assert_array_equal(z, profile.z)
    assert "gain 7.562" in ax.get_title()
    with pytest.raises(InvalidTypeError, match="ax must be a matplotlib Axes"):
        sine_segment.plot_profile(ax="not axes")


def test_plot_profile_makes_its_own_figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    result = plan(SINE, SINE_START, SINE_GOAL, bounds=BOUNDS, samples=0)
    fig, ax = result.plot_profile(title="profile")
    try:
        assert ax.get_title() == "profile" and len(ax.get_lines()) == 1
    finally:
        plt.close(fig)
