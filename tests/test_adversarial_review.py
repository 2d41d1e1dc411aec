"""Where two of issue 25's fixes met: faults an independent new-user review of the merged work found.

- a geographic raster without any no-data, with polygon obstacles under the geodesic (its plane rectangle's
  corners beyond the curved outline are blocked, which is not the data's no-data);
- no-data outside the bounds, which no path can reach and no method need go round;
- a no-data wall between start and goal, said to be one (not "raise resolution" or "raise --k");
- a point on the raster but outside the bounds the user gave, said to be outside those bounds.
"""

import json

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra.cli.main import main
from rmdijkstra.errors import InvalidValueError, NoPathError

pytest.importorskip("pyproj")

# A geographic raster in central Europe, every cell valid: lon 10..14, lat 48..50 at 0.05 deg.
LON, LAT = np.linspace(10, 14, 81), np.linspace(50, 48, 41)
HEIGHTS = 200 + 50 * np.sin(2 * LON[None, :]) + 30 * np.cos(3 * LAT[:, None])
TRANSFORM = (0.05, 0.0, 10 - 0.025, 0.0, -0.05, 50 + 0.025)
WALL = {
    "type": "FeatureCollection",
    "features": [
        {
            "type": "Feature",
            "properties": {},
            "geometry": {
                "type": "Polygon",
                "coordinates": [[[11.9, 48.6], [12.1, 48.6], [12.1, 49.6], [11.9, 49.6], [11.9, 48.6]]],
            },
        }
    ],
}
START, GOAL = (10.5, 49.0), (13.5, 49.2)


@pytest.fixture(scope="module")
def mid():
    return rmdijkstra.RasterSurface(HEIGHTS, transform=TRANSFORM, crs="EPSG:4326")


def test_a_geographic_raster_without_no_data_knows_its_blocked_cells_are_only_its_outline(mid):
    assert not mid.no_data_in_source
    assert mid.blocked_cells.any()  # the plane rectangle's corners beyond the curved sides


def test_geodesic_with_polygons_on_the_default_bounds_says_why_and_which_bounds_to_give(mid):
    with pytest.raises(
        InvalidValueError,
        match=r"need bounds inside this geographic raster's outline.*"
        r"give bounds inside the raster \(for example \(10\.\d+, 13\.\d+, "
        r"48\.\d+, 49\.\d+\)\), or plan with graph='lattice'",
    ):
        rmdijkstra.Planner(mid, method="geodesic", obstacles=WALL)


def _suggested_bounds(mid) -> tuple:
    with pytest.raises(InvalidValueError) as caught:
        rmdijkstra.Planner(mid, method="geodesic", obstacles=WALL)
    text = str(caught.value).split("for example (")[1].split(")")[0]
    return tuple(float(v) for v in text.split(", "))


def test_the_suggested_bounds_plan_the_geodesic_round_the_wall_and_agree_with_a_fine_graph(mid):
    bounds = _suggested_bounds(mid)
    geodesic = rmdijkstra.plan(mid, START, GOAL, bounds=bounds, method="geodesic", obstacles=WALL)
    assert geodesic.diagnostics["converged"] and geodesic.error_estimate < 1e-9
    # 6,000 samples of 70 neighbours each: within 0.38 % (20,000 at the default k: 0.40 %, twice the time).
    knn = rmdijkstra.plan(mid, START, GOAL, bounds=bounds, graph="knn", samples=6000, k=70, rng=0, obstacles=WALL)
    # The geodesic is the shortest: every graph path is longer, and a fine one within half a per cent.
    assert geodesic.length < knn.length < 1.005 * geodesic.length
    # It goes round the wall's north end (lat 49.6), not through it.
    lon, lat = mid.frame.from_plane(geodesic.vertices[:, 0], geodesic.vertices[:, 1])
    crossing = np.argmin(np.abs(np.asarray(lon) - 12.0))
    assert lat[crossing] >= 49.6 - 1e-6


def test_no_data_outside_the_bounds_is_not_gone_round(mid):
    bounds = _suggested_bounds(mid)
    planner = rmdijkstra.Planner(mid, bounds=bounds, graph="lattice")
    assert planner.surface.without_no_data is None  # the twin with every cell passable
    whole = rmdijkstra.Planner(mid, graph="lattice")
    assert whole.surface.without_no_data is not None  # the default bounds do reach the blocked corners


def test_the_same_heights_inside_the_bounds_when_the_outside_no_data_is_dropped(mid):
    bounds = _suggested_bounds(mid)
    planner = rmdijkstra.Planner(mid, bounds=bounds, graph="lattice")
    x0, x1, y0, y1 = planner.bounds
    x, y = np.meshgrid(np.linspace(x0, x1, 37), np.linspace(y0, y1, 29))
    np.testing.assert_array_equal(planner.surface.height(x, y), mid.height(x, y))


@pytest.fixture()
def nan_wall(tmp_path):
    """A projected raster at UTM scale with a no-data column across it: the east half cannot be reached."""
    z = np.add.outer(np.linspace(0, 10, 40), np.linspace(0, 10, 40))
    z[:, 20] = np.nan
    path = tmp_path / "wall.npy"
    np.save(path, z)
    (tmp_path / "wall.json").write_text(
        json.dumps({"transform": [10.0, 0, 500000.0, 0, -10.0, 5200000.0], "crs": "EPSG:32610"})
    )
    return path


WEST, EAST = (500050.0, 5199950.0), (500350.0, 5199750.0)


@pytest.mark.parametrize(
    "options",
    [dict(method="geodesic"), dict(graph="knn", samples=300, rng=0), dict(graph="lattice"), dict(samples=200, rng=0)],
    ids=["geodesic", "knn", "lattice", "complete"],
)
def test_a_no_data_wall_is_said_to_wall_the_goal_off_in_every_method(nan_wall, options):
    dem = rmdijkstra.read_dem(nan_wall)
    with pytest.raises(
        NoPathError,
        match=r"no-data .* walls the goal off from the start: no path joins them, at "
        r"any resolution or sample count.*fill_nodata=True",
    ):
        rmdijkstra.plan(dem, WEST, EAST, **options)


def test_the_cli_says_the_no_data_wall_with_its_flag(nan_wall, capsys):
    status = main(
        [
            "plan",
            "--dem",
            str(nan_wall),
            "--start",
            "500050,5199950",
            "--goal",
            "500350,5199750",
            "--method",
            "geodesic",
        ]
    )
    err = capsys.readouterr().err
    assert status == 1 and len(err.strip().splitlines()) == 1
    assert "walls the goal off" in err and "(--fill-nodata)" in err and "raise" not in err


def test_the_same_side_of_a_no_data_wall_still_plans(nan_wall):
    dem = rmdijkstra.read_dem(nan_wall)
    result = rmdijkstra.plan(dem, WEST, (500150.0, 5199650.0), method="geodesic")
    assert result.diagnostics["converged"] and result.length > 300


def test_a_point_on_the_raster_but_outside_the_given_bounds_names_the_bounds():
    surface = rmdijkstra.RasterSurface(HEIGHTS, transform=TRANSFORM, crs="EPSG:4326")
    with pytest.raises(
        InvalidValueError,
        match=r"goal \(13\.5, 49\.2\) \(longitude, latitude\) is on the raster "
        r"but outside bounds",
    ):
        rmdijkstra.plan(surface, START, GOAL, bounds=(10.2, 12.5, 48.2, 49.8), graph="lattice")
    with pytest.raises(
        InvalidValueError,
        match=r"goal \(15\.5, 49\.2\) \(longitude, latitude\) is outside the "
        r"raster's extent",
    ):
        rmdijkstra.plan(surface, START, (15.5, 49.2), bounds=(10.2, 12.5, 48.2, 49.8), graph="lattice")
