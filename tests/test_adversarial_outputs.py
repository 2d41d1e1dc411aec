"""Outputs, adversarially (issue 25, items 4, 11 and 12): nothing the user has is overwritten, every file is one that
other tools read right, and every number printed says its unit.

* An output path that is an input, or another output, is refused before any work, naming both flags, whichever
  way the path is spelled (``./x``, an absolute path, ``d/../x``, a symbolic or hard link); so is the file that
  standard output is redirected to. A folder that does not exist is refused before any work. A write that fails
  leaves the earlier file as it was (no truncated file, no temporary file left behind).
* GeoJSON is RFC 7946: WGS84 longitude and latitude within [-180, 180] x [-90, 90], back through pyproj to the
  raster's CRS within 1 mm; a route across the antimeridian is a MultiLineString cut on the meridian, at the point
  where the path crosses it; ``crs="native"`` / ``--geojson-crs native`` keeps the raster's CRS; a surface without
  a CRS says that its coordinates are the plane's. The profile CSV's longitudes are -180..180 as GeoJSON's and GPX's.
* The CLI's lengths carry their unit (m on a DEM, the CRS's unit, none on an analytic surface), coordinates print in
  full, and ``field --json`` gives longitude and latitude on a geographic raster.

Rasters are small synthetic GeoTIFFs written with rasterio: UTM zone 10 (EPSG:32610) at x ~ 5e5, y ~ 5.2e6, a
state plane in US survey feet (EPSG:2227), and a geographic one across longitude 180.
"""

from __future__ import annotations

import builtins
import errno
import functools
import io
import json
import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra.errors import InvalidValueError
from test_cli import assert_one_line_error

pyproj = pytest.importorskip("pyproj", reason="needs pyproj: pip install 'rmdijkstra[geo]'")
rasterio = pytest.importorskip("rasterio", reason="needs rasterio: pip install 'rmdijkstra[geo]'")
from rasterio.transform import Affine  # noqa: E402

# A tilted plane z = P x + Q y (metres, x and y from the raster's corner): bicubic interpolation is exact on it.
P, Q = 0.02, -0.01
CELL, CELLS = 25.0, 41
UTM_WEST, UTM_NORTH = 500000.0, 5200000.0  # the raster's corner: cell centres from 500012.5 and to 5199987.5
UTM_START, UTM_GOAL = (500100.0, 5199100.0), (500900.0, 5199500.0)
# The geographic raster across the antimeridian: longitudes 179..181 (0..360), latitudes -17.5..-16.5.
ANTI_LON, ANTI_LAT = np.linspace(179.0, 181.0, 41), np.linspace(-17.5, -16.5, 21)
EAST_OF, WEST_OF = (179.5, -17.0), (180.5, -17.1)  # west and east of the antimeridian, in the raster's 0..360
LONLAT_MM = 1e-3  # metres: the round trip through pyproj, as the issue asks


def _write_tif(path, z, crs, transform):
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        height=z.shape[0],
        width=z.shape[1],
        count=1,
        dtype="float64",
        crs=crs,
        transform=transform,
    ) as out:
        out.write(z, 1)
    return path


def utm_plane(x, y):
    return P * (np.asarray(x) - UTM_WEST) + Q * (np.asarray(y) - (UTM_NORTH - CELLS * CELL))


@pytest.fixture
def utm_tif(tmp_path):
    """A 41 x 41 tilted plane in UTM zone 10, 25 m cells."""
    centres = np.arange(CELLS) * CELL + CELL / 2
    x, y = UTM_WEST + centres, UTM_NORTH - centres  # rows run south
    return _write_tif(
        tmp_path / "dem.tif",
        utm_plane(x[None, :], y[:, None]),
        "EPSG:32610",
        Affine(CELL, 0.0, UTM_WEST, 0.0, -CELL, UTM_NORTH),
    )


@pytest.fixture
def anti_tif(tmp_path):
    """Gentle hills across the antimeridian, longitudes 179..181 (a raster in 0..360)."""
    step = ANTI_LON[1] - ANTI_LON[0]
    z = 100.0 + 50.0 * np.sin(np.add.outer(3 * ANTI_LAT, 2 * ANTI_LON))[::-1]  # rows north first
    return _write_tif(
        tmp_path / "anti.tif",
        z,
        "EPSG:4326",
        Affine(step, 0.0, ANTI_LON[0] - step / 2, 0.0, -step, ANTI_LAT[-1] + step / 2),
    )


@pytest.fixture
def feet_tif(tmp_path):
    """A tilted plane in California zone 3, US survey feet (EPSG:2227); heights in metres, GeoTIFF's default."""
    cell = 50.0
    centres = np.arange(21) * cell + cell / 2
    x, y = 6000000.0 + centres, 2100000.0 - centres
    z = P * (x[None, :] - 6000000.0) + Q * (y[:, None] - 2100000.0)
    return _write_tif(tmp_path / "feet.tif", z, "EPSG:2227", Affine(cell, 0.0, 6000000.0, 0.0, -cell, 2100000.0))


def utm_route(path, **kwargs):
    return rmdijkstra.plan(rmdijkstra.read_dem(path), UTM_START, UTM_GOAL, samples=0, **kwargs)


def plan_argv(dem, *extra):
    return [
        "plan",
        "--dem",
        str(dem),
        "--start",
        "500100,5199100",
        "--goal",
        "500900,5199500",
        "--samples",
        "0",
        *extra,
    ]


# ============================================================================ item 4: the user's data kept


@pytest.fixture
def inputs(tmp_path, utm_tif):
    """Every input file of ``plan``: the DEM, obstacles (a box off the route) and a goals CSV of one goal."""
    box = [
        [500200.0, 5199700.0],
        [500300.0, 5199700.0],
        [500300.0, 5199800.0],
        [500200.0, 5199800.0],
        [500200.0, 5199700.0],
    ]
    obstacles = tmp_path / "walls.geojson"
    obstacles.write_text(json.dumps({"type": "Polygon", "coordinates": [box]}))
    goals = tmp_path / "goals.csv"
    goals.write_text("x,y\n500900,5199500\n")
    return {"--dem": utm_tif, "--obstacles": obstacles, "--goals": goals}


def full_argv(inputs, **outputs):
    argv = [
        "plan",
        "--dem",
        str(inputs["--dem"]),
        "--obstacles",
        str(inputs["--obstacles"]),
        "--goals",
        str(inputs["--goals"]),
        "--start",
        "500100,5199100",
        "--samples",
        "0",
    ]
    for flag, path in outputs.items():
        argv += [flag, str(path)]
    return argv


OUTPUT_FLAGS = ("--geojson", "--gpx", "--profile", "--plot")


@pytest.mark.parametrize("input_flag", ["--dem", "--obstacles", "--goals"])
@pytest.mark.parametrize("output_flag", OUTPUT_FLAGS)
def test_an_output_on_an_input_is_refused_naming_both_flags(run, inputs, tmp_path, input_flag, output_flag):
    before = {flag: path.read_bytes() for flag, path in inputs.items()}
    others = {flag: tmp_path / f"other{flag[2:]}.out" for flag in OUTPUT_FLAGS if flag != output_flag}
    others.pop("--plot", None)  # (its name needs a figure's extension)
    status, out, err = run(full_argv(inputs, **{output_flag: inputs[input_flag]}, **others))
    line = assert_one_line_error(status, out, err)
    assert output_flag in line and input_flag in line and "destroy the input" in line, line
    assert out == ""  # refused before any work
    assert {flag: path.read_bytes() for flag, path in inputs.items()} == before
    assert not any(path.exists() for path in others.values())


@pytest.mark.parametrize("first, second", [(a, b) for i, a in enumerate(OUTPUT_FLAGS) for b in OUTPUT_FLAGS[i + 1 :]])
def test_two_outputs_on_one_file_are_refused_naming_both_flags(run, inputs, tmp_path, first, second):
    shared = tmp_path / "out.png"
    status, out, err = run(full_argv(inputs, **{first: shared, second: shared}))
    line = assert_one_line_error(status, out, err)
    assert first in line and second in line and "overwrite" in line, line
    assert out == "" and not shared.exists()


def _spellings(tmp_path: Path, dem: Path) -> dict:
    """The DEM's path spelled as the OS would still find it: each a str to give --geojson."""
    (tmp_path / "sub").mkdir()
    os.symlink(dem, tmp_path / "link.tif")
    os.link(dem, tmp_path / "hard.tif")
    return {
        "dot-slash": f"./{dem.name}",
        "absolute": str(dem.resolve()),
        "dot-dot": f"sub/../{dem.name}",
        "symbolic link": "link.tif",
        "hard link": "hard.tif",
        "doubled slash": f".//{dem.name}",
    }


@pytest.mark.parametrize(
    "spelling", ["dot-slash", "absolute", "dot-dot", "symbolic link", "hard link", "doubled slash"]
)
def test_an_output_on_the_dem_is_refused_however_it_is_spelled(run, utm_tif, tmp_path, monkeypatch, spelling):
    monkeypatch.chdir(tmp_path)
    path = _spellings(tmp_path, utm_tif)[spelling]
    before = utm_tif.read_bytes()
    status, out, err = run(plan_argv(utm_tif.name, "--geojson", path))
    line = assert_one_line_error(status, out, err)
    assert "--geojson" in line and "--dem" in line, line
    assert utm_tif.read_bytes() == before


def test_the_dem_through_a_link_and_the_output_by_its_name_are_one_file(run, utm_tif, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    os.symlink(utm_tif, tmp_path / "link.tif")
    status, out, err = run(plan_argv("link.tif", "--plot", utm_tif.name))
    line = assert_one_line_error(status, out, err)
    assert "--plot" in line and "--dem" in line and "'link.tif'" in line, line


def test_an_output_on_an_input_that_does_not_exist_yet_is_still_refused(run, inputs, tmp_path):
    missing = tmp_path / "later.csv"
    argv = full_argv(inputs, **{"--profile": missing})
    argv[argv.index("--goals") + 1] = str(missing)
    status, out, err = run(argv)
    line = assert_one_line_error(status, out, err)
    assert "--profile" in line and "--goals" in line, line


def test_a_second_goals_file_is_an_input_too(run, inputs, tmp_path):
    second = tmp_path / "more.csv"
    second.write_text("500800,5199400\n")
    argv = plan_argv(inputs["--dem"], "--goals", str(inputs["--goals"]), "--goals", str(second), "--plot", str(second))
    argv.remove("--goal"), argv.remove("500900,5199500")
    status, out, err = run(argv)
    line = assert_one_line_error(status, out, err)
    assert "--plot" in line and "--goals" in line and second.read_text() == "500800,5199400\n"


def test_an_output_on_the_file_standard_output_goes_to_is_refused(utm_tif, tmp_path):
    summary = tmp_path / "summary.txt"
    # The package this test imported (the tree under test), not necessarily the one beside the tests.
    env = {**os.environ, "PYTHONPATH": str(Path(rmdijkstra.__file__).parents[1]), "MPLBACKEND": "Agg"}
    with open(summary, "w") as stdout:
        done = subprocess.run(
            [sys.executable, "-m", "rmdijkstra", *plan_argv(utm_tif, "--geojson", str(summary))],
            stdout=stdout,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            check=False,
        )
    assert done.returncode == 2 and "standard output" in done.stderr and "--geojson" in done.stderr, done.stderr
    assert summary.read_text() == ""


@pytest.mark.parametrize(
    "argv_of",
    [
        lambda dem: [
            "field",
            "--dem",
            str(dem),
            "--source",
            "500100,5199100",
            "--samples",
            "50",
            "--seed",
            "0",
            "--plot",
            str(dem),
        ],
        lambda dem: [
            "field",
            "--dem",
            str(dem),
            "--source",
            "500100,5199100",
            "--samples",
            "50",
            "--seed",
            "0",
            "--plot",
            f"{dem.parent}/./{dem.name}",
        ],
    ],
    ids=["same name", "another spelling"],
)
def test_field_refuses_its_figure_on_its_dem(run, utm_tif, argv_of):
    before = utm_tif.read_bytes()
    status, out, err = run(argv_of(utm_tif))
    line = assert_one_line_error(status, out, err)
    assert "--plot" in line and "--dem" in line and out == "" and utm_tif.read_bytes() == before


def test_reproduce_refuses_an_output_folder_that_is_a_file_before_any_work(run, tmp_path):
    taken = tmp_path / "results"
    taken.write_text("mine")
    status, out, err = run(["reproduce", "--out", str(taken), "--quick", "--no-progress"])
    assert "--out" in assert_one_line_error(status, out, err) and taken.read_text() == "mine"


@pytest.mark.parametrize(
    "output_flag, name", [("--geojson", "r.geojson"), ("--gpx", "r.gpx"), ("--profile", "r.csv"), ("--plot", "r.png")]
)
def test_an_output_in_a_folder_that_does_not_exist_is_refused_before_any_work(
    run, utm_tif, tmp_path, output_flag, name
):
    status, out, err = run(plan_argv(utm_tif, output_flag, str(tmp_path / "missing" / name)))
    line = assert_one_line_error(status, out, err)
    assert output_flag in line and "does not exist" in line and out == ""


def test_a_read_only_output_is_refused_before_any_work(run, utm_tif, tmp_path, monkeypatch):
    kept = tmp_path / "kept.geojson"
    kept.write_text("mine")
    real_access = os.access
    # (root may write anything: the check is what matters, so the file is made to read as read-only)
    monkeypatch.setattr(
        os, "access", lambda path, mode: False if Path(path) == kept and mode == os.W_OK else real_access(path, mode)
    )
    status, out, err = run(plan_argv(utm_tif, "--geojson", str(kept)))
    assert "read-only" in assert_one_line_error(status, out, err) and kept.read_text() == "mine" and out == ""


def test_two_outputs_to_dev_null_are_fine(run, utm_tif):
    status, _out, err = run(plan_argv(utm_tif, "--geojson", os.devnull, "--gpx", os.devnull))
    assert status == 0, err
    assert Path(os.devnull).is_char_device()  # written to, not replaced by a file


def disk_full(monkeypatch, tmp_path):
    """From now on every file opened for writing in tmp_path takes half of what is written, then fails as a full
    disk does (both ``io.open``, which ``Path.write_text`` and ``os.fdopen`` use, and the builtin ``open``)."""
    real_open = io.open

    class HalfWriter:
        def __init__(self, file):
            self._file = file

        def write(self, data):
            self._file.write(data[: len(data) // 2])
            self._file.flush()
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        def __getattr__(self, name):
            return getattr(self._file, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self._file.close()

    def in_tmp(file) -> bool:
        name = os.readlink(f"/proc/self/fd/{file}") if isinstance(file, int) else os.fspath(file)
        return isinstance(name, str) and os.path.realpath(name).startswith(str(tmp_path.resolve()))

    def patched(file, mode="r", *args, **kwargs):
        opened = real_open(file, mode, *args, **kwargs)
        return HalfWriter(opened) if any(flag in mode for flag in "wax+") and in_tmp(file) else opened

    monkeypatch.setattr(io, "open", patched)
    monkeypatch.setattr(builtins, "open", patched)


@pytest.mark.parametrize(
    "write",
    [
        lambda route, path: route.to_geojson(path),
        lambda route, path: route.to_gpx(path),
        lambda route, path: route.profile(9).to_csv(path),
    ],
    ids=["geojson", "gpx", "csv"],
)
def test_a_failed_write_leaves_the_earlier_file_whole(utm_tif, tmp_path, write):
    route = utm_route(utm_tif)
    earlier = tmp_path / "route.out"
    earlier.write_text("the earlier route\n")
    files_before = sorted(os.listdir(tmp_path))
    with pytest.MonkeyPatch.context() as patch:
        disk_full(patch, tmp_path)
        with pytest.raises(InvalidValueError, match="cannot write it"):
            write(route, earlier)
    assert earlier.read_text() == "the earlier route\n"
    assert sorted(os.listdir(tmp_path)) == files_before  # no temporary file left behind


@pytest.mark.parametrize("flag, name", [("--geojson", "r.geojson"), ("--plot", "r.png")])
def test_a_failed_cli_write_keeps_the_earlier_file_and_prints_the_results(
    run, utm_tif, tmp_path, monkeypatch, flag, name
):
    earlier = tmp_path / name
    earlier.write_bytes(b"the earlier file\n")
    files_before = sorted(os.listdir(tmp_path))
    disk_full(monkeypatch, tmp_path)
    status, out, err = run(plan_argv(utm_tif, flag, str(earlier)))
    line = assert_one_line_error(status, out, err)
    assert line.startswith(f"rmdijkstra plan: error: {flag} ") and "cannot write it" in line
    assert "surface length" in out  # the results are out before any file is written
    assert earlier.read_bytes() == b"the earlier file\n"
    assert sorted(os.listdir(tmp_path)) == files_before


def test_a_rewritten_file_keeps_its_permissions_and_a_link_stays_a_link(utm_tif, tmp_path):
    route = utm_route(utm_tif)
    target = tmp_path / "route.geojson"
    target.write_text("old")
    target.chmod(0o640)
    os.symlink(target, tmp_path / "latest.geojson")
    route.to_geojson(tmp_path / "latest.geojson")
    assert (tmp_path / "latest.geojson").is_symlink() and json.loads(target.read_text())["type"] == "Feature"
    assert target.stat().st_mode & 0o777 == 0o640


# ============================================================================ item 11: RFC 7946


def test_geojson_of_a_utm_route_is_wgs84_lonlat_without_a_crs_member(utm_tif):
    feature = utm_route(utm_tif).to_geojson()
    assert "crs" not in feature
    line = np.array(feature["geometry"]["coordinates"])
    assert feature["geometry"]["type"] == "LineString"
    assert np.all(np.abs(line[:, 0]) <= 180) and np.all(np.abs(line[:, 1]) <= 90)
    assert -124 < line[0, 0] < -122 and 46 < line[0, 1] < 47  # zone 10, 47 deg N: Washington, not the Atlantic
    assert feature["properties"]["coordinates"] == "lonlat" and feature["properties"]["crs"] == "EPSG:4326"
    assert feature["properties"]["length_unit"] == "m"


@pytest.mark.parametrize("n", [None, 2, 33])
def test_geojson_lonlat_goes_back_to_the_rasters_crs_within_a_millimetre(utm_tif, n):
    route = utm_route(utm_tif)
    line = np.array(route.to_geojson(n=n)["geometry"]["coordinates"])
    back = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32610", always_xy=True)
    x, y = back.transform(line[:, 0], line[:, 1])
    plane = route.vertices if n is None else np.column_stack([route.profile(n).x, route.profile(n).y])
    assert np.max(np.hypot(x - plane[:, 0], y - plane[:, 1])) < LONLAT_MM
    np.testing.assert_allclose(line[:, 2], utm_plane(plane[:, 0], plane[:, 1]), atol=1e-9)  # heights, metres


def test_geojson_native_keeps_the_rasters_crs_exactly(utm_tif):
    route = utm_route(utm_tif)
    feature = route.to_geojson(crs="native")
    np.testing.assert_array_equal(np.array(feature["geometry"]["coordinates"])[:, :2], route.vertices)
    assert feature["crs"]["properties"]["name"] == "urn:ogc:def:crs:EPSG::32610"
    assert feature["properties"]["coordinates"] == "native" and feature["properties"]["crs"] == "EPSG:32610"


@pytest.mark.parametrize(
    "extra, kind", [([], "lonlat"), (["--geojson-crs", "lonlat"], "lonlat"), (["--geojson-crs", "native"], "native")]
)
def test_cli_geojson_crs(run, utm_tif, tmp_path, extra, kind):
    out_file = tmp_path / "r.geojson"
    status, _out, err = run(plan_argv(utm_tif, "--geojson", str(out_file), *extra))
    assert status == 0, err
    feature = json.loads(out_file.read_text())
    assert feature["properties"]["coordinates"] == kind
    first = feature["geometry"]["coordinates"][0]
    assert (abs(first[0]) <= 180) == (kind == "lonlat")
    if kind == "native":
        assert first[:2] == list(UTM_START)


def test_geojson_heights_are_metres_on_a_crs_in_feet(feet_tif):
    dem = rmdijkstra.read_dem(feet_tif)
    start, goal = (6000100.0, 2099100.0), (6000900.0, 2099500.0)
    route = rmdijkstra.plan(dem, start, goal, samples=0)
    line = np.array(route.to_geojson()["geometry"]["coordinates"])
    metres = P * (np.array([start[0], goal[0]]) - 6e6) + Q * (np.array([start[1], goal[1]]) - 2.1e6)
    np.testing.assert_allclose(line[:, 2], metres, atol=1e-9)
    native = np.array(route.to_geojson(crs="native")["geometry"]["coordinates"])
    np.testing.assert_allclose(native[:, 2], metres * 3937.0 / 1200.0, rtol=1e-12)  # the plane's US feet


def test_geojson_of_an_analytic_surface_is_the_plane_and_says_so(run, tmp_path):
    route = rmdijkstra.plan(rmdijkstra.ExpressionSurface("0.5*x"), (0, 0), (3, 4), bounds=(0, 5, 0, 5), samples=0)
    feature = route.to_geojson()
    assert feature["geometry"]["coordinates"] == [[0.0, 0.0, 0.0], [3.0, 4.0, 1.5]]
    assert feature["properties"]["coordinates"] == "plane" and feature["properties"]["crs"] is None
    assert feature["properties"]["length_unit"] is None and "crs" not in feature
    assert route.to_geojson(crs="native")["geometry"] == feature["geometry"]


def test_geojson_lonlat_is_refused_on_a_surface_without_a_crs():
    route = rmdijkstra.plan(rmdijkstra.ExpressionSurface("0.5*x"), (0, 0), (3, 4), bounds=(0, 5, 0, 5), samples=0)
    with pytest.raises(InvalidValueError, match="crs='lonlat' needs a surface with a CRS"):
        route.to_geojson(crs="lonlat")
    with pytest.raises(InvalidValueError, match="unknown crs 'wgs84'"):
        route.to_geojson(crs="wgs84")


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["plan", "--scenario", "one-peak", "--samples", "0", "--geojson", "r.geojson", "--geojson-crs", "lonlat"],
            "--geojson-crs lonlat needs longitudes and latitudes",
        ),
        (
            ["plan", "--scenario", "one-peak", "--samples", "0", "--geojson-crs", "native"],
            "--geojson-crs native applies only to --geojson",
        ),
        (
            ["plan", "--scenario", "one-peak", "--samples", "0", "--geojson", "r.geojson", "--geojson-crs", "utm"],
            "--geojson-crs",
        ),
    ],
)
def test_cli_geojson_crs_misused_is_one_line_before_any_work(run, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    status, out, err = run(argv)
    assert message in assert_one_line_error(status, out, err) and out == "" and not (tmp_path / "r.geojson").exists()


def test_cli_geojson_on_an_analytic_surface_is_plane_coordinates(run, tmp_path):
    path = tmp_path / "r.geojson"
    status, _out, err = run(
        [
            "plan",
            "--surface",
            "0.5*x",
            "--bounds",
            "0,5,0,5",
            "--start",
            "0,0",
            "--goal",
            "3,4",
            "--samples",
            "0",
            "--geojson",
            str(path),
        ]
    )
    assert status == 0, err
    feature = json.loads(path.read_text())
    assert feature["properties"]["coordinates"] == "plane"
    assert feature["geometry"]["coordinates"] == [[0.0, 0.0, 0.0], [3.0, 4.0, 1.5]]


@pytest.mark.parametrize("start, goal", [(EAST_OF, WEST_OF), (WEST_OF, EAST_OF)], ids=["eastward", "westward"])
@pytest.mark.parametrize("crs", [None, "native"])
def test_a_route_across_the_antimeridian_is_cut_there_on_the_path(anti_tif, start, goal, crs):
    dem = rmdijkstra.read_dem(anti_tif)
    route = rmdijkstra.plan(dem, start, goal, samples=0)  # one straight plane segment
    geometry = route.to_geojson(crs=crs)["geometry"]
    assert geometry["type"] == "MultiLineString" and len(geometry["coordinates"]) == 2
    first, second = (np.array(part) for part in geometry["coordinates"])
    side = 180.0 if start[0] < 180 else -180.0
    assert first[-1, 0] == side and second[0, 0] == -side and first[-1, 1] == second[0, 1]
    for part in (first, second):
        assert np.all(np.abs(part[:, 0]) <= 180) and np.all(np.abs(part[:, 1]) <= 90)
    # The crossing lies on the planned segment itself, within a millimetre.
    (cx,), (cy,) = dem.frame.to_plane(np.array([180.0]), np.array([first[-1, 1]]))
    a, b = route.vertices
    t = np.dot([cx, cy] - a, b - a) / np.dot(b - a, b - a)
    assert 0 < t < 1 and np.hypot(*(a + t * (b - a) - [cx, cy])) < LONLAT_MM
    assert first[-1, 2] == pytest.approx(float(dem.height(cx, cy)), abs=1e-9)
    assert first[0, :2] == pytest.approx([start[0] - (360 if start[0] > 180 else 0), start[1]], abs=1e-8)


def test_a_resampled_route_across_the_antimeridian_has_each_part_on_one_side(anti_tif):
    route = rmdijkstra.plan(rmdijkstra.read_dem(anti_tif), EAST_OF, WEST_OF, samples=0)
    parts = [np.array(part) for part in route.to_geojson(n=50)["geometry"]["coordinates"]]
    assert len(parts) == 2 and sum(map(len, parts)) == 52  # every point, and the crossing twice
    assert np.all(parts[0][:, 0] > 179) and np.all(parts[1][:, 0] < -179)
    assert np.all(np.diff(parts[0][:, 0]) > 0) and np.all(np.diff(parts[1][:, 0]) > 0)


def test_a_geographic_route_that_does_not_cross_is_one_linestring_in_minus_180_to_180(anti_tif):
    route = rmdijkstra.plan(rmdijkstra.read_dem(anti_tif), (180.2, -17.0), (180.8, -16.8), samples=0)
    geometry = route.to_geojson()["geometry"]
    assert geometry["type"] == "LineString"
    np.testing.assert_allclose(
        np.array(geometry["coordinates"])[[0, -1], :2], [[-179.8, -17.0], [-179.2, -16.8]], atol=1e-9
    )


def test_a_route_across_the_antimeridian_in_gpx_and_csv_is_minus_180_to_180(anti_tif):
    route = rmdijkstra.plan(rmdijkstra.read_dem(anti_tif), EAST_OF, WEST_OF, samples=0)
    points = ET.fromstring(route.to_gpx(n=9)).iter("{http://www.topografix.com/GPX/1/1}trkpt")
    lon = np.array([float(p.get("lon")) for p in points])
    rows = route.profile(9).to_csv().splitlines()
    header = rows[0].split(",")
    csv_lon = np.array([float(row.split(",")[header.index("longitude")]) for row in rows[1:]])
    assert np.all(np.abs(csv_lon) <= 180) and np.all(np.abs(lon) <= 180)
    np.testing.assert_allclose(csv_lon, lon, atol=1e-9)


def test_the_profile_csv_of_topobathy_uses_the_geojson_longitudes(run, tmp_path):
    import matplotlib.cbook as cbook

    topobathy = cbook.get_sample_data("topobathy.npz", asfileobj=False)
    files = {"--profile": tmp_path / "r.csv", "--geojson": tmp_path / "r.geojson"}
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
        "31",
    ]
    for flag, path in files.items():
        argv += [flag, str(path)]
    status, _out, err = run(argv)
    assert status == 0, err
    rows = files["--profile"].read_text().splitlines()
    assert rows[0] == "distance,x,y,longitude,latitude,z,slope"
    first, last = (list(map(float, row.split(","))) for row in (rows[1], rows[-1]))
    assert first[3:5] == pytest.approx([234.8 - 360, 49.45], abs=1e-9)
    assert last[3:5] == pytest.approx([235.9 - 360, 48.65], abs=1e-9)
    line = json.loads(files["--geojson"].read_text())["geometry"]["coordinates"]
    assert line[0][:2] == pytest.approx(first[3:5], abs=1e-8)


def test_geojson_of_start_equal_to_goal_is_still_a_valid_linestring_in_lonlat(utm_tif):
    route = rmdijkstra.plan(rmdijkstra.read_dem(utm_tif), UTM_START, UTM_START, samples=0)
    coordinates = route.to_geojson()["geometry"]["coordinates"]
    assert len(coordinates) == 2 and coordinates[0] == coordinates[1] and abs(coordinates[0][0]) <= 180


# ============================================================================ item 12: units and coordinates


def _line(out: str, label: str) -> str:
    """The summary's line whose label (the text before its column of values) is ``label``, stripped."""
    return next(line.strip() for line in out.splitlines() if line.strip().split("  ")[0] == label)


@pytest.mark.parametrize("label", ["surface length", "graph cost", "plane length"])
def test_plan_summary_lengths_on_a_utm_dem_are_metres(run, utm_tif, label):
    status, out, err = run(plan_argv(utm_tif))
    assert status == 0, err
    value, unit = _line(out, label).split()[-2:]
    assert unit == "m"
    if label == "plane length":
        assert float(value) == pytest.approx(math.dist(UTM_START, UTM_GOAL), abs=1e-9)


def test_plan_summary_prints_utm_coordinates_in_full(run, utm_tif):
    status, out, err = run(plan_argv(utm_tif))
    assert status == 0, err
    assert "(500900, 5199500)" in _line(out, "goal") and "e+06" not in out


def test_plan_summary_on_a_crs_in_us_feet_says_so(run, feet_tif):
    status, out, err = run(
        ["plan", "--dem", str(feet_tif), "--start", "6000100,2099100", "--goal", "6000900,2099500", "--samples", "0"]
    )
    assert status == 0, err
    assert _line(out, "surface length").endswith(" US ft") and "(6000900, 2099500)" in out


def test_plan_summary_on_a_dem_without_a_crs_is_metres(run, tmp_path):
    x = np.linspace(0.0, 100.0, 11)
    np.savez(tmp_path / "plain.npz", elevation=np.add.outer(0.0 * x, 0.1 * x), x=x, y=x)
    status, out, err = run(
        ["plan", "--dem", str(tmp_path / "plain.npz"), "--start", "10,10", "--goal", "90,40", "--samples", "0"]
    )
    assert status == 0, err
    assert _line(out, "surface length").endswith(" m")


def test_plan_summary_on_an_analytic_surface_has_no_unit(run):
    status, out, err = run(
        ["plan", "--surface", "0.5*x", "--bounds", "0,5,0,5", "--start", "0,0", "--goal", "3,4", "--samples", "0"]
    )
    assert status == 0, err
    assert _line(out, "surface length").split()[-1] == f"{math.sqrt(25 + 1.5**2):.10f}"


def test_plan_summary_radius_on_a_dem_is_metres(run, utm_tif):
    argv = plan_argv(utm_tif, "--graph", "radius", "--radius", "300", "--seed", "0")
    argv[argv.index("--samples") + 1] = "200"
    status, out, err = run(argv)
    assert status == 0, err
    assert "radius 300 m," in _line(out, "graph")


def test_field_summary_on_a_utm_dem_prints_metres_and_full_coordinates(run, utm_tif):
    status, out, err = run(
        [
            "field",
            "--dem",
            str(utm_tif),
            "--source",
            "500100,5199100",
            "--target",
            "500900,5199500",
            "--samples",
            "200",
            "--seed",
            "0",
        ]
    )
    assert status == 0, err
    assert _line(out, "farthest").endswith(" m")
    target = next(line.strip() for line in out.splitlines() if line.strip().startswith("to ("))
    assert target.startswith("to (500900, 5199500)") and target.endswith(" m") and "e+06" not in out


def test_field_summary_on_an_analytic_surface_is_unchanged(run):
    status, out, err = run(["field", "--scenario", "one-peak", "--source", "0,0", "--target", "10,10", "--seed", "0"])
    assert status == 0, err
    target = next(line.strip() for line in out.splitlines() if line.strip().startswith("to ("))
    assert target.startswith("to (10, 10) ") and target.split()[-1].replace(".", "").isdigit()


def test_field_json_on_a_geographic_dem_gives_lonlat(run):
    import matplotlib.cbook as cbook

    status, out, err = run(
        [
            "field",
            "--dem",
            cbook.get_sample_data("topobathy.npz", asfileobj=False),
            "--mask-below",
            "0",
            "--source",
            "234.8,49.45",
            "--samples",
            "300",
            "--seed",
            "0",
            "--json",
        ]
    )
    assert status == 0, err
    record = json.loads(out)
    lonlat = record["lonlat"]
    assert lonlat["crs"] == "EPSG:4326"
    np.testing.assert_allclose(lonlat["sources"], [[234.8 - 360, 49.45]], atol=1e-9)  # -180..180, as files are
    nodes = np.array(lonlat["nodes"])
    assert nodes.shape == (len(record["nodes"]), 2)
    assert np.all(
        (nodes[:, 0] > 233.5 - 360) & (nodes[:, 0] < 238.5 - 360) & (nodes[:, 1] > 47.5) & (nodes[:, 1] < 50.5)
    )


def test_field_json_on_a_projected_dem_has_no_lonlat_record(run, utm_tif):
    status, out, err = run(
        ["field", "--dem", str(utm_tif), "--source", "500100,5199100", "--samples", "50", "--seed", "0", "--json"]
    )
    assert status == 0, err
    record = json.loads(out)
    assert "lonlat" not in record and record["sources"] == [list(UTM_START)]


@pytest.fixture
def holed_tif(tmp_path):
    """The UTM raster's grid, flat, with a square of no-data cells (columns and rows 10 to 19)."""
    z = np.ones((CELLS, CELLS))
    z[10:20, 10:20] = np.nan
    with rasterio.open(
        tmp_path / "holed.tif",
        "w",
        driver="GTiff",
        height=CELLS,
        width=CELLS,
        count=1,
        dtype="float64",
        crs="EPSG:32610",
        transform=Affine(CELL, 0.0, UTM_WEST, 0.0, -CELL, UTM_NORTH),
        nodata=np.nan,
    ) as out:
        out.write(z, 1)
    return tmp_path / "holed.tif"


@pytest.mark.parametrize("command, flag", [("plan", "--start"), ("field", "--source")])
def test_a_point_on_no_data_is_named_with_its_utm_coordinates_in_full(run, holed_tif, command, flag):
    argv = [command, "--dem", str(holed_tif), flag, "500375.5,5199650.25", "--samples", "10"]
    if command == "plan":
        argv += ["--goal", "500900,5199500"]
    status, out, err = run(argv)
    line = assert_one_line_error(status, out, err)
    assert f"{flag} (500375.5, 5199650.25) is on impassable terrain" in line, line


def test_bounds_in_the_wrong_order_are_named_in_full(run, utm_tif):
    argv = plan_argv(utm_tif, "--bounds", "500000,500500,5199000.5,5198000")
    status, out, err = run(argv)
    assert "got ymin=5199000.5, ymax=5198000" in assert_one_line_error(status, out, err)


def test_a_roadmap_point_in_an_obstacle_is_named_in_full(utm_tif):
    box = {
        "type": "Polygon",
        "coordinates": [[[500200.0, 5199700.0], [500300.0, 5199700.0], [500300.0, 5199800.0], [500200.0, 5199700.0]]],
    }
    dem = rmdijkstra.read_dem(utm_tif)
    with pytest.raises(InvalidValueError, match=r"point 1 \(500280\.125, 5199750\) is inside an obstacle"):
        rmdijkstra.Planner(dem, obstacles=box, points=[(500100.0, 5199100.0), (500280.125, 5199750.0)])


# ============================================================================ invariants (Hypothesis)

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@pytest.fixture(scope="module")
def anti_surface():
    z = 100.0 + 50.0 * np.sin(np.add.outer(3 * ANTI_LAT, 2 * ANTI_LON))
    return rmdijkstra.RasterSurface(z, x=ANTI_LON, y=ANTI_LAT, crs="EPSG:4326")


@pytest.fixture(scope="module")
def utm_surface():
    centres = UTM_WEST + np.arange(CELLS) * CELL + CELL / 2
    y = UTM_NORTH - CELLS * CELL + np.arange(CELLS) * CELL + CELL / 2
    return rmdijkstra.RasterSurface(utm_plane(centres[None, :], y[:, None]), x=centres, y=y, crs="EPSG:32610")


west_lon, east_lon = st.floats(179.2, 179.95), st.floats(180.05, 180.8)
lats = st.floats(-17.4, -16.6)


# Ten examples each below (were 25): each one's cost is to_geojson's path statistics (about 0.1 s), and ten still
# draw both directions, n absent and given, and ends across the whole of each side's range.
@settings(max_examples=10)
@given(
    west=st.tuples(west_lon, lats),
    east=st.tuples(east_lon, lats),
    eastward=st.booleans(),
    n=st.one_of(st.none(), st.integers(2, 40)),
)
def test_every_route_across_the_antimeridian_is_two_valid_parts_meeting_on_it(anti_surface, west, east, eastward, n):
    start, goal = (west, east) if eastward else (east, west)
    route = rmdijkstra.plan(anti_surface, start, goal, samples=0)
    geometry = route.to_geojson(n=n)["geometry"]
    assert geometry["type"] == "MultiLineString"
    parts = [np.array(part) for part in geometry["coordinates"]]
    assert len(parts) == 2 and all(len(part) >= 2 for part in parts)
    assert sum(map(len, parts)) == (len(route.vertices) if n is None else n) + 2
    for part in parts:
        assert np.all(np.abs(part[:, 0]) <= 180) and np.all(np.abs(part[:, 1]) <= 90)
        assert np.all(np.abs(np.diff(part[:, 0])) < 180)  # no jump within a part
    side = 180.0 if eastward else -180.0
    assert parts[0][-1, 0] == side and parts[1][0, 0] == -side and parts[0][-1, 1] == parts[1][0, 1]
    (cx,), (cy,) = anti_surface.frame.to_plane(np.array([180.0]), np.array([parts[0][-1, 1]]))
    a, b = route.vertices
    t = np.dot([cx, cy] - a, b - a) / np.dot(b - a, b - a)
    assert 0 <= t <= 1 and np.hypot(*(a + t * (b - a) - [cx, cy])) < LONLAT_MM


@settings(max_examples=10)
@given(start=st.tuples(west_lon, lats), goal=st.tuples(west_lon, lats))
def test_a_route_on_one_side_of_the_antimeridian_is_one_linestring(anti_surface, start, goal):
    geometry = rmdijkstra.plan(anti_surface, start, goal, samples=0).to_geojson()["geometry"]
    assert geometry["type"] == "LineString" and np.all(np.array(geometry["coordinates"])[:, 0] > 179)


@settings(max_examples=10)
@given(
    start=st.tuples(st.floats(500020, 501000), st.floats(5199000, 5199980)),
    goal=st.tuples(st.floats(500020, 501000), st.floats(5199000, 5199980)),
)
def test_every_utm_route_goes_back_from_lonlat_within_a_millimetre(utm_surface, start, goal):
    route = rmdijkstra.plan(utm_surface, start, goal, samples=0)
    line = np.array(route.to_geojson()["geometry"]["coordinates"])
    assert np.all(np.abs(line[:, 0]) <= 180) and np.all(np.abs(line[:, 1]) <= 90)
    x, y = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32610", always_xy=True).transform(line[:, 0], line[:, 1])
    assert np.max(np.hypot(x - route.vertices[:, 0], y - route.vertices[:, 1])) < LONLAT_MM


@given(st.floats(-1e4, 1e4))
def test_wrapped_longitudes_are_minus_180_to_180_and_the_same_meridian(lon):
    from rmdijkstra.export import wrap_longitude

    wrapped = float(wrap_longitude(lon))
    assert -180 <= wrapped < 180
    turns = (lon - wrapped) / 360
    assert abs(turns - round(turns)) < 1e-9


def test_an_output_on_a_npy_dems_georeferencing_file_is_refused(run, tmp_path):
    x = np.linspace(0.0, 100.0, 11)
    np.save(tmp_path / "plain.npy", np.add.outer(0.0 * x, 0.1 * x))
    side = tmp_path / "plain.json"
    side.write_text(json.dumps({"x": x.tolist(), "y": x.tolist()}))
    before = side.read_text()
    status, out, err = run(
        [
            "plan",
            "--dem",
            str(tmp_path / "plain.npy"),
            "--start",
            "10,10",
            "--goal",
            "90,40",
            "--samples",
            "0",
            "--geojson",
            str(side),
        ]
    )
    line = assert_one_line_error(status, out, err)
    assert "--geojson" in line and "--dem's georeferencing file" in line and side.read_text() == before


def test_a_folder_given_for_a_file_is_refused_with_an_example_name(run, utm_tif, tmp_path):
    for flag, example in (("--plot", "plan.png"), ("--gpx", "route.gpx")):
        status, out, err = run(plan_argv(utm_tif, flag, str(tmp_path)))
        assert f"give a file name such as '{tmp_path / example}'" in assert_one_line_error(status, out, err)


def test_native_geojson_of_another_datums_lonlat_names_it_and_lonlat_is_wgs84():
    lon, lat = np.linspace(-120.5, -120.0, 11), np.linspace(45.0, 45.5, 11)
    dem = rmdijkstra.RasterSurface(np.zeros((11, 11)), x=lon, y=lat, crs="EPSG:4267")  # NAD27
    route = rmdijkstra.plan(dem, (-120.4, 45.1), (-120.1, 45.4), samples=0)
    native = route.to_geojson(crs="native")
    assert native["crs"]["properties"]["name"] == "urn:ogc:def:crs:EPSG::4267"
    np.testing.assert_allclose(native["geometry"]["coordinates"][0][:2], [-120.4, 45.1], atol=1e-9)
    wgs84 = route.to_geojson()["geometry"]["coordinates"][0][:2]
    expected = pyproj.Transformer.from_crs("EPSG:4267", "EPSG:4326", always_xy=True).transform(-120.4, 45.1)
    assert math.dist(wgs84, expected) < 1e-8 and math.dist(wgs84, (-120.4, 45.1)) > 1e-5  # the datum shift


# ======================================= a reviewer's faults after issue 25 (F6, F10, minor): one system per key


def _topobathy() -> str:
    import matplotlib.cbook as cbook

    return cbook.get_sample_data("topobathy.npz", asfileobj=False)


@functools.cache
def _frame(dem_path):
    """The frame of the DEM at ``dem_path``, read once for the tests that compare the CLI's output with it."""
    return rmdijkstra.read_dem(dem_path).frame


def _typed_to_plane(dem_path, points):
    frame = _frame(dem_path)
    points = np.asarray(points, float)
    return np.column_stack(frame.to_plane(points[:, 0], points[:, 1]))


@pytest.fixture
def minus_tif(tmp_path):
    """Gentle hills at longitudes -180.5..-179.5 (a raster west of -180: its convention gives -180.2)."""
    lon, lat = np.linspace(-180.5, -179.5, 21), np.linspace(-17.5, -16.5, 21)
    step = lon[1] - lon[0]
    z = 100.0 + 50.0 * np.sin(np.add.outer(3 * lat, 2 * lon))[::-1]
    return _write_tif(
        tmp_path / "minus.tif", z, "EPSG:4326", Affine(step, 0.0, lon[0] - step / 2, 0.0, -step, lat[-1] + step / 2)
    )


def test_plan_json_no_path_goals_are_in_plane_metres_like_reached_ones(run, tmp_path):
    """F6: a goal not reached wrote the typed lon/lat under "goal", where a reached one writes plane metres."""
    goals = [(-124.1, 48.65), (237.5, 49.5)]  # the first reached, the second not (across the sea)
    path = tmp_path / "g.csv"
    path.write_text("lon,lat\n" + "".join(f"{x},{y}\n" for x, y in goals))
    status, out, err = run(
        [
            "plan",
            "--dem",
            _topobathy(),
            "--mask-below",
            "0",
            "--start",
            "234.8,49.45",
            "--goals",
            str(path),
            "--graph",
            "lattice",
            "--cell-step",
            "3",
            "--json",
        ]
    )
    assert status == 1, err
    routes = json.loads(out)["routes"]
    assert "no_path" not in routes[0] and routes[1]["no_path"] is True
    plane = _typed_to_plane(_topobathy(), [(234.8, 49.45), *goals])
    for route, goal, typed in zip(routes, plane[1:], goals):
        np.testing.assert_allclose(route["goal"], goal, atol=1e-6)  # metres, one system under "goal"
        np.testing.assert_allclose(route["start"], plane[0], atol=1e-6)
        np.testing.assert_allclose(route["lonlat"]["goal"], [((typed[0] + 180) % 360) - 180, typed[1]], atol=1e-9)
        assert route["lonlat"]["crs"] == "EPSG:4326"
        assert route["given"] == {"start": [234.8, 49.45], "goal": list(typed)}


def test_plan_json_one_goal_with_no_path_is_in_plane_metres_too(run):
    status, out, err = run(
        [
            "plan",
            "--dem",
            _topobathy(),
            "--mask-below",
            "0",
            "--start",
            "234.8,49.45",
            "--goal",
            "237.5,49.5",
            "--graph",
            "lattice",
            "--cell-step",
            "3",
            "--json",
        ]
    )
    assert status == 1, err
    record = json.loads(out)
    assert record["no_path"] is True
    np.testing.assert_allclose(
        [record["start"], record["goal"]], _typed_to_plane(_topobathy(), [(234.8, 49.45), (237.5, 49.5)]), atol=1e-6
    )
    np.testing.assert_allclose(
        [record["lonlat"]["start"], record["lonlat"]["goal"]], [[234.8 - 360, 49.45], [237.5 - 360, 49.5]], atol=1e-9
    )
    assert record["given"] == {"start": [234.8, 49.45], "goal": [237.5, 49.5]}


def test_plan_json_on_an_analytic_surface_has_no_given_and_no_lonlat(run):
    status, out, err = run(["plan", "--scenario", "one-peak", "--samples", "300", "--seed", "0", "--json"])
    assert status == 0, err
    record = json.loads(out)
    assert "given" not in record and "lonlat" not in record
    assert record["crs"] is None and record["length_unit"] is None


def test_plan_json_across_the_antimeridian_gives_lonlat_in_minus_180_to_180(run, anti_tif):
    """F10: lonlat followed the raster's 0..360 where every file writes -180..180."""
    status, out, err = run(
        [
            "plan",
            "--dem",
            str(anti_tif),
            "--start",
            "{!r},{!r}".format(*EAST_OF),
            "--goal",
            "{!r},{!r}".format(*WEST_OF),
            "--graph",
            "lattice",
            "--json",
        ]
    )
    assert status == 0, err
    record = json.loads(out)
    lon = np.array(record["lonlat"]["vertices"])[:, 0]
    assert np.all((lon >= -180) & (lon < 180))
    np.testing.assert_allclose(record["lonlat"]["start"], EAST_OF, atol=1e-9)
    np.testing.assert_allclose(record["lonlat"]["goal"], [WEST_OF[0] - 360, WEST_OF[1]], atol=1e-9)
    assert record["given"] == {"start": list(EAST_OF), "goal": list(WEST_OF)}  # as typed, recognisable


def test_to_dict_lonlat_west_of_minus_180_is_wrapped_east(minus_tif):
    dem = rmdijkstra.read_dem(minus_tif)
    result = rmdijkstra.plan(dem, (179.8, -17.0), (-179.7, -16.8), graph="lattice")
    assert dem.from_plane(*result.vertices[0])[0] == pytest.approx(-180.2, abs=1e-9)  # the raster's convention
    lonlat = result.to_dict()["lonlat"]
    np.testing.assert_allclose(lonlat["start"], [179.8, -17.0], atol=1e-9)  # -180..180, not -180.2
    np.testing.assert_allclose(lonlat["goal"], [-179.7, -16.8], atol=1e-9)
    lon = np.array(lonlat["vertices"])[:, 0]
    assert np.all((lon >= -180) & (lon < 180))


def test_to_dict_lonlat_matches_the_csv_profiles_longitudes(anti_tif, tmp_path):
    """One convention: the JSON's lonlat and the CSV's longitude columns agree at the vertices."""
    import csv
    import io

    result = rmdijkstra.plan(rmdijkstra.read_dem(anti_tif), EAST_OF, WEST_OF, graph="lattice")
    rows = list(csv.DictReader(io.StringIO(result.profile(len(result.vertices)).to_csv())))
    lonlat = np.array(result.to_dict()["lonlat"]["vertices"])
    np.testing.assert_allclose(
        [float(rows[0]["longitude"]), float(rows[-1]["longitude"])], lonlat[[0, -1], 0], atol=1e-6
    )


def test_field_json_across_the_antimeridian_gives_lonlat_in_minus_180_to_180(run, anti_tif):
    status, out, err = run(
        [
            "field",
            "--dem",
            str(anti_tif),
            "--source",
            "{!r},{!r}".format(*WEST_OF),
            "--target",
            "{!r},{!r}".format(*EAST_OF),
            "--samples",
            "200",
            "--seed",
            "0",
            "--json",
        ]
    )
    assert status == 0, err
    lonlat = json.loads(out)["lonlat"]
    np.testing.assert_allclose(lonlat["sources"], [[WEST_OF[0] - 360, WEST_OF[1]]], atol=1e-9)
    np.testing.assert_allclose(lonlat["targets"], [EAST_OF], atol=1e-9)
    nodes = np.array(lonlat["nodes"])
    assert np.all((nodes[:, 0] >= -180) & (nodes[:, 0] < 180))
    assert json.loads(out)["targets"][0]["point"] == list(EAST_OF)  # as typed


@pytest.mark.parametrize("fixture", ["utm_tif", "feet_tif"])
def test_plan_json_on_a_projected_dem_names_its_crs_and_length_unit(run, request, fixture):
    from rmdijkstra.export import length_unit

    path = request.getfixturevalue(fixture)
    dem = rmdijkstra.read_dem(path)
    ends = (
        ["--start", "500100,5199100", "--goal", "500900,5199500"]
        if fixture == "utm_tif"
        else ["--start", "6000100,2099900", "--goal", "6000900,2099500"]
    )
    status, out, err = run(["plan", "--dem", str(path), *ends, "--samples", "0", "--json"])
    assert status == 0, err
    record = json.loads(out)
    assert (
        record["crs"] == dem.frame.crs_name
        and record["crs"] == {"utm_tif": "EPSG:32610", "feet_tif": "EPSG:2227"}[fixture]
    )
    assert record["length_unit"] == length_unit(dem) == {"utm_tif": "m", "feet_tif": "US ft"}[fixture]


def test_plan_json_on_a_geographic_dem_names_its_local_projection_in_metres(run):
    status, out, err = run(
        [
            "plan",
            "--dem",
            _topobathy(),
            "--mask-below",
            "0",
            "--start",
            "234.8,49.45",
            "--goal",
            "235.9,48.65",
            "--graph",
            "lattice",
            "--cell-step",
            "3",
            "--json",
        ]
    )
    assert status == 0, err
    record = json.loads(out)
    assert record["crs"] == _frame(_topobathy()).plane_crs.name and record["length_unit"] == "m"
