"""The README's examples run as written and print what the README says they print.

Every ``rmdijkstra ...`` line of the README's bash blocks has one test of its own below, found by a phrase
only that line holds (``test_every_readme_command_has_its_own_test`` keeps the two lists in step). Each runs
the command in-process (``rmdijkstra.cli.main.main``) in one shared folder holding the README's inputs and
asserts what the README claims of it: its lengths, counts, files and their contents, or, where the README
states a property rather than a number, that property against an independent run (the library, or the same
command with another flag). The two reproductions and the python example are marked ``slow``.
"""

from __future__ import annotations

import csv
import json
import re
import shlex
import shutil
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra.cli.main import main

README = Path(__file__).resolve().parents[1] / "README.md"

pytestmark = pytest.mark.skipif(not README.exists(), reason="README.md is not beside the tests")

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

# The paper's true geodesic lengths, as the README prints them (10 decimals: half a unit of the last is the
# tolerance a printed value allows).
TRUE_LENGTH = {"one-peak": 15.1479716563, "three-peaks": 15.3431706200, "four-peaks": 15.3381636146}
TEN_DECIMALS = 5e-11

# The phrase that picks each README command out of all of them; a command equal to a phrase is picked
# by equality (``rmdijkstra plan --scenario one-peak`` is a prefix of other commands).
PHRASES = (
    "--dem topobathy.npz",
    "rmdijkstra plan --scenario one-peak",
    "--method astar --seed 3 --json",
    "--quadrature 24 --plot three.png",
    "--quadrature adaptive",
    "four-peaks --method geodesic --json",
    "--sampler sobol",
    "--stencil 32",
    "--goal 10,10 --goal 2,9 --goal 9,1",
    "field --scenario three-peaks",
    "--target 10,10 --target 2,9",
    "--obstacles docs/examples/walls.geojson",
    "--max-slope 20",
    "0.1*x",
    "rmdijkstra --version",
    "--scheduler",
    "--jobs 2",
)


def readme_commands(language: str = "bash") -> list[str]:
    """The ``rmdijkstra ...`` lines of the README's code blocks in ``language``, continuations joined."""
    commands = []
    for block in re.findall(rf"```{language}\n(.*?)```", README.read_text(), flags=re.DOTALL):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.split("  #")[0].strip().removeprefix("$ ")
            if line.startswith("rmdijkstra "):
                commands.append(" ".join(line.split()))  # a continuation leaves a run of spaces
    return commands


def _matches(phrase: str, command: str, commands: list[str]) -> bool:
    return command == phrase if phrase in commands else phrase in command


def readme_argv(phrase: str) -> list[str]:
    """The arguments (after ``rmdijkstra``) of the one README command ``phrase`` picks."""
    commands = readme_commands()
    chosen = [command for command in commands if _matches(phrase, command, commands)]
    assert len(chosen) == 1, f"{phrase!r} picks {chosen} from the README's commands"
    return shlex.split(chosen[0])[1:]


def summary(out: str) -> dict[str, str]:
    """A plan summary's labelled lines, ``{"surface length": "15.18... ", ...}`` (the first of each label)."""
    fields: dict[str, str] = {}
    for line in out.splitlines()[1:]:
        label, _, value = line.strip().partition("  ")
        if value:
            fields.setdefault(label, value.strip())
    return fields


def number(text: str) -> float:
    """The number a summary value starts with: ``"122847.0617423851 m"`` -> 122847.0617423851."""
    return float(text.split()[0].replace(",", ""))


def assert_png(path: Path) -> None:
    assert path.read_bytes()[:8] == PNG_SIGNATURE, f"{path} is not a PNG"


def test_every_readme_command_has_its_own_test():
    commands = readme_commands()
    assert len(commands) == len(PHRASES), commands
    for command in commands:
        picked = [phrase for phrase in PHRASES if _matches(phrase, command, commands)]
        assert len(picked) == 1, f"{command!r} is picked by {picked}: give it exactly one test and phrase"


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """Where the commands run: matplotlib's topobathy.npz and the checkout's docs/examples, as the README
    says (the DEM example reads topobathy.npz from the folder it runs in)."""
    from matplotlib import cbook

    here = tmp_path_factory.mktemp("readme")
    shutil.copy(cbook.get_sample_data("topobathy.npz", asfileobj=False), here)
    shutil.copytree(README.parent / "docs" / "examples", here / "docs" / "examples")
    return here


@pytest.fixture
def cli(folder, monkeypatch, capsys):
    """``cli(argv) -> (status, out, err)`` in ``folder``: main's status (or SystemExit's code) and its output."""
    monkeypatch.chdir(folder)

    def run(argv):
        capsys.readouterr()
        try:
            status = main(list(argv))
        except SystemExit as exit_:  # --version
            status = exit_.code
        out, err = capsys.readouterr()
        assert "Traceback" not in err
        return status, out, err

    return run


def plan_json(cli, argv) -> dict:
    status, out, err = cli(argv)
    assert status == 0 and err == "", err
    return json.loads(out)


# ---------------------------------------------------------------------------------------------- python


# The README's python example shares the module's one Dask cluster with the reproduction on a scheduler: on one
# xdist worker, so that the cluster starts once.
@pytest.mark.xdist_group("readme-reproduce")
@pytest.mark.slow
def test_readme_python_example_runs(dask_cluster, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from dask import distributed

    made, closed = [], []

    def local_cluster(**options):
        made.append(options)
        return dask_cluster

    # The README starts a LocalCluster of two worker processes, one thread each: the module's is that one. Its
    # cluster.close() is recorded, and the cluster left running for the module's other tests.
    monkeypatch.setattr(distributed, "LocalCluster", local_cluster)
    monkeypatch.setattr(dask_cluster, "close", lambda *args, **kwargs: closed.append(args))
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.DOTALL)
    assert blocks, "the README has a python example"
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, str(README), "exec"), namespace)  # the README's own code, not user input
    plt.close("all")
    assert made == [{"n_workers": 2, "threads_per_worker": 1}] and closed == [()]
    assert namespace["client"].status == "closed"
    assert namespace["result"].length > 0
    assert namespace["h"].shape == (300, 2, 2)
    # The values its comments show (each name as the last block that sets it left it).
    assert abs(namespace["geodesic"].length - TRUE_LENGTH["three-peaks"]) < TEN_DECIMALS
    bound = namespace["geodesic"].lower_bound
    assert (
        bound <= namespace["geodesic"].length
        and round(bound, 5) == 15.34317
        and 1 - bound / TRUE_LENGTH["three-peaks"] < 3e-8
    )
    route = namespace["route"]  # the DEM's
    assert round(route.length, 1) == 122847.1
    statistics = route.statistics
    assert (round(statistics.elevation_gain, 1), round(statistics.elevation_loss, 1)) == (3050.0, 3206.7)
    assert round(statistics.max_slope, 1) == 10.9
    assert tuple(namespace["on_cells"].diagnostics["lattice_shape"]) == (127, 95)
    assert round(namespace["walled"].length, 4) == 15.2235
    assert round(namespace["round_it"].length, 6) == 102.439036
    flat = namespace["shortest"]
    assert round(flat.length, 12) == 10.246211251235
    assert flat.diagnostics["contacts"] == [{"corner": (4.0, -1.0)}, {"corner": (6.0, -1.0)}]
    assert round(namespace["zigzag"].length, 9) == 16.880592575
    assert round(namespace["gentle"].diagnostics["steepest_climb"], 2) == 10.81


def test_readme_sample_output_is_what_the_command_prints(capsys):
    text = README.read_text()
    block = re.search(r"```text\n\$ (rmdijkstra [^\n]*)\n(.*?)```", text, flags=re.DOTALL)
    command, shown = block.group(1), block.group(2)
    assert main(command.split()[1:]) == 0
    printed = capsys.readouterr().out
    # Everything but the time, which is a measurement.
    strip = [line for line in shown.splitlines() if not line.strip().startswith("time")]
    assert strip == [line for line in printed.splitlines() if not line.strip().startswith("time")]


# ------------------------------------------------------------------------------------------- real terrain


def test_the_dem_route_is_the_readmes_and_its_files_say_so(cli, folder):
    """README: 122847.1 m along the ground, 122568 m in the plane, gain 3050.0, loss 3206.7, steepest 10.9;
    RFC 7946 GeoJSON (lon -180..180, lat, heights; statistics as properties), a GPX track, a profile CSV
    with longitude and latitude, and the figure."""
    status, out, err = cli(readme_argv("--dem topobathy.npz"))
    assert status == 0 and err == "", err
    assert out.splitlines()[0] == "rm-dijkstra on topobathy.npz: 14,641 lattice nodes"
    shown = summary(out)
    assert shown["goal"].startswith("(235.900000, 48.650000) (longitude, latitude")
    assert shown["graph"].startswith("121 x 121 lattice, 16-neighbour stencil")
    length, plane = number(shown["surface length"]), number(shown["plane length"])
    assert round(length, 1) == 122847.1 and round(plane) == 122568
    assert shown["surface length"].endswith(" m") and shown["figure"] == "topobathy.png"
    vertices = int(shown["vertices"])

    feature = json.loads((folder / "route.geojson").read_text())
    assert feature["type"] == "Feature" and feature["geometry"]["type"] == "LineString"
    coordinates = np.array(feature["geometry"]["coordinates"])
    assert coordinates.shape == (vertices, 3)  # longitude, latitude, height
    np.testing.assert_allclose(coordinates[[0, -1], :2], [[234.8 - 360, 49.45], [235.9 - 360, 48.65]], atol=1e-9)
    properties = feature["properties"]
    assert properties["coordinates"] == "lonlat" and properties["length_unit"] == "m"
    assert properties["length"] == pytest.approx(length, abs=1e-10 * length)
    statistics = properties["statistics"]
    assert (
        round(statistics["elevation_gain"], 1),
        round(statistics["elevation_loss"], 1),
        round(statistics["max_slope"], 1),
    ) == (3050.0, 3206.7, 10.9)
    assert statistics["surface_length"] == properties["length"]

    track = ElementTree.parse(folder / "route.gpx").getroot()
    points = track.findall(".//{http://www.topografix.com/GPX/1/1}trkpt")
    assert len(points) == vertices
    gpx = np.array([[float(p.get("lon")), float(p.get("lat"))] for p in points])
    np.testing.assert_allclose(gpx, coordinates[:, :2], atol=1e-9)

    with open(folder / "route.csv", newline="") as file:
        rows = list(csv.DictReader(file))
    assert list(rows[0]) == ["distance", "x", "y", "longitude", "latitude", "z", "slope"]
    distance = np.array([float(row["distance"]) for row in rows])
    longitude = np.array([float(row["longitude"]) for row in rows])
    assert distance[0] == 0.0 and np.all(np.diff(distance) > 0)
    assert distance[-1] == pytest.approx(length, rel=1e-9)  # the profile runs the whole route
    assert np.all((-180 <= longitude) & (longitude <= 180))
    assert_png(folder / "topobathy.png")


# ---------------------------------------------------------------------------------------- command line


def test_a_readable_summary_with_a_fresh_seed_that_repeats_the_run(cli):
    """README: without --seed a fresh seed is drawn and printed, so every run can be repeated."""
    status, out, err = cli(readme_argv("rmdijkstra plan --scenario one-peak"))
    assert status == 0 and err == "", err
    header = re.fullmatch(r"rm-dijkstra on one-peak: 500 samples \(seed (\d+)\)", out.splitlines()[0])
    assert header, out
    shown = summary(out)
    assert list(shown) == ["goal", "surface length", "graph cost", "plane length", "vertices", "graph", "time"]
    assert shown["goal"] == "(10, 10)" and number(shown["surface length"]) > TRUE_LENGTH["one-peak"]
    status, again, _ = cli(["plan", "--scenario", "one-peak", "--seed", header.group(1)])
    assert status == 0
    assert {**summary(again), "time": None} == {**shown, "time": None}


def test_astar_json_has_the_readmes_fields_and_dijkstras_cost(cli):
    """README: --json prints one object (method, length, graph_cost, samples, seed, vertices, time_s, options,
    diagnostics, timings, crs and length_unit null on an analytic surface); A*'s consistent heuristic gives
    the same cost as Dijkstra's."""
    argv = readme_argv("--method astar --seed 3 --json")
    record = plan_json(cli, argv)
    assert {
        "method",
        "length",
        "graph_cost",
        "samples",
        "seed",
        "vertices",
        "time_s",
        "options",
        "diagnostics",
        "timings",
        "crs",
        "length_unit",
    } <= set(record)
    assert (record["method"], record["seed"], record["samples"]) == ("astar", 3, 700)
    assert record["crs"] is None and record["length_unit"] is None
    assert record["vertices"][0] == [0.0, 0.0] and record["vertices"][-1] == [10.0, 10.0]
    dijkstra = plan_json(cli, [("dijkstra" if a == "astar" else a) for a in argv])
    assert dijkstra["method"] == "dijkstra"
    assert record["graph_cost"] == dijkstra["graph_cost"]
    assert record["length"] > TRUE_LENGTH["four-peaks"]


def test_a_higher_quadrature_order_and_a_figure(cli, folder):
    status, out, err = cli(readme_argv("--quadrature 24 --plot three.png"))
    assert status == 0 and err == "", err
    assert re.fullmatch(r"rm-dijkstra on three-peaks: 2,000 samples \(seed \d+\)", out.splitlines()[0]), out
    shown = summary(out)
    assert shown["graph"].endswith("surface-length weights (Gauss-Legendre order 24)")
    assert shown["graph"].startswith("complete (pruned)") and "of 2,003,001 edges weighed" in shown["graph"]
    assert shown["figure"] == "three.png"
    assert number(shown["surface length"]) > TRUE_LENGTH["three-peaks"]
    assert_png(folder / "three.png")


def test_adaptive_quadrature_on_the_thin_wall_makes_the_graph_cost_the_measured_length(cli):
    """README: with --quadrature adaptive each edge is weighed to 1e-8 and the graph cost is the measured
    length (and so no warning)."""
    status, out, err = cli(readme_argv("--quadrature adaptive"))
    assert status == 0 and err == "", err
    shown = summary(out)
    assert shown["graph"].endswith("(adaptive Gauss-Legendre, each edge to rtol 1e-08)")
    assert shown["graph cost"] == shown["surface length"]
    assert out.splitlines()[0].endswith(": 500 samples (seed 0)") and shown["goal"] == "(9, 1)"


def test_the_geodesic_json_is_the_true_length_within_its_estimate(cli):
    """README: on the paper's scenarios the geodesic is within 1.5e-12 of the true lengths, each below its
    estimate (four-peaks: 15.3381636146, printed to 10 decimals)."""
    record = plan_json(cli, readme_argv("four-peaks --method geodesic --json"))
    assert record["method"] == "geodesic" and record["diagnostics"]["converged"] is True
    assert abs(record["length"] - TRUE_LENGTH["four-peaks"]) < TEN_DECIMALS
    assert 0 < record["error_estimate"] < 1e-10  # rtol, the default
    assert record["statistics"]["surface_length"] == record["length"]


def test_knn_on_sobol_samples(cli):
    status, out, err = cli(readme_argv("--sampler sobol"))
    assert status == 0 and err == "", err
    assert re.fullmatch(r"rm-dijkstra on one-peak: 20,000 samples \(seed \d+\)", out.splitlines()[0]), out
    shown = summary(out)
    assert shown["graph"].startswith("20-nearest neighbours, ")
    assert shown["graph cost"] == shown["surface length"]
    assert TRUE_LENGTH["one-peak"] < number(shown["surface length"]) < 1.02 * TRUE_LENGTH["one-peak"]


def test_a_32_neighbour_lattice(cli):
    status, out, err = cli(readme_argv("--stencil 32"))
    assert status == 0 and err == "", err
    assert out.splitlines()[0] == "rm-dijkstra on one-peak: 4,225 lattice nodes"
    shown = summary(out)
    assert shown["graph"].startswith("65 x 65 lattice, 32-neighbour stencil, ")
    assert shown["graph cost"] == shown["surface length"]
    assert TRUE_LENGTH["one-peak"] < number(shown["surface length"]) < 1.01 * TRUE_LENGTH["one-peak"]


def test_several_goals_on_one_planner_are_the_librarys_queries(cli, one_peak):
    """README: several goals are answered from the one start on one planner."""
    status, out, err = cli(readme_argv("--goal 10,10 --goal 2,9 --goal 9,1"))
    assert status == 0 and err == "", err
    assert out.splitlines()[-1].startswith("3 of 3 goals reached on one planner (built in ")
    planner = one_peak.planner(graph="knn", samples=2000, rng=0)
    goals = [line.split(None, 1)[1] for line in out.splitlines() if line.strip().startswith("goal ")]
    lengths = [number(line.split("surface length")[1]) for line in out.splitlines() if "surface length" in line]
    assert goals == ["(10, 10)", "(2, 9)", "(9, 1)"]
    for goal, printed in zip([(10, 10), (2, 9), (9, 1)], lengths, strict=True):
        assert printed == round(planner.query(one_peak.start, goal).length, 10)


def test_a_field_from_two_sources_and_its_figure(cli, folder):
    status, out, err = cli(readme_argv("field --scenario three-peaks"))
    assert status == 0 and err == "", err
    lines = out.splitlines()
    assert lines[0] == "distance field on three-peaks: 5,000 nodes (seed 0), 2 sources, rm-dijkstra on graph knn"
    shown = summary(out)
    assert shown["reached"] == "5,000 of 5,000 nodes" and shown["figure"] == "field.png"
    assert_png(folder / "field.png")


def test_a_fields_targets_are_the_queries_graph_costs(cli):
    """README: a distance field read at a goal equals the query's graph cost, to the last bit."""
    argv = readme_argv("--target 10,10 --target 2,9")
    record = plan_json(cli, argv)
    assert record["seed"] == 0 and record["sources"] == [[0.0, 0.0]] and record["reached"] == 500
    distances = [target["distance"] for target in record["targets"]]
    assert [target["point"] for target in record["targets"]] == [[10.0, 10.0], [2.0, 9.0]]
    routes = plan_json(
        cli,
        [
            "plan",
            "--scenario",
            "one-peak",
            "--graph",
            "knn",
            "--seed",
            "0",
            "--start",
            "0,0",
            "--goal",
            "10,10",
            "--goal",
            "2,9",
            "--json",
        ],
    )["routes"]
    assert distances == [route["graph_cost"] for route in routes]


def test_walls_from_geojson_give_the_readmes_length(cli):
    """README: the command gives the same 15.2235 as the Python example with the two obstacles."""
    status, out, err = cli(readme_argv("--obstacles docs/examples/walls.geojson"))
    assert status == 0 and err == "", err
    assert round(number(summary(out)["surface length"]), 4) == 15.2235


def test_switchbacks_under_a_slope_limit_climb_at_the_limit(cli):
    """README: switchbacks where it is too steep, on the Python example's 30 degree plane under a 20 degree limit:
    the summary names the limit and the climb at it, and the length is the closed form dz / sin(20 deg), as in
    Python (16.8805925749), certified by the climb's lower bound."""
    status, out, err = cli(readme_argv("--max-slope 20"))
    assert status == 0 and err == "", err
    shown = summary(out)
    assert shown["slope limit"] == "up 20, down 20 deg (binding); steepest climb 20.0000 deg, descent 0.0000 deg"
    assert shown["refined as"].startswith("switchback polyline, ")
    closed_form = 10 * 0.5773502691896257 / np.sin(np.radians(20))
    assert number(shown["surface length"]) == round(closed_form, 10) == 16.8805925749
    # --certify: the climb at the limit bounds every path from below, and this one is that long to 1e-9 (the limit
    # is held to SLOPE_TOLERANCE, 1e-9 relative, so the bound is the climb at a hair steeper).
    assert closed_form * (1 - 1e-9) <= number(shown["lower bound"].replace(":", " ")) <= closed_form
    assert ": no path is shorter; this one is at most " in shown["lower bound"]
    assert re.search(r"relative too long \(by the rise at the steepest slope allowed; \S+ s\)$", shown["lower bound"])
    assert float(re.search(r"at most (\S+) relative", shown["lower bound"]).group(1)) < 1e-9


def test_negative_values_as_typed_are_the_librarys_problem(cli):
    """README: negative values follow their option as typed (--start -0.5,2)."""
    argv = readme_argv("0.1*x")
    status, out, err = cli(argv)
    assert status == 0 and err == "", err
    assert out.splitlines()[0].endswith(": 800 samples (seed 1)")
    expression = argv[argv.index("--surface") + 1]
    result = rmdijkstra.plan(
        rmdijkstra.ExpressionSurface(expression), (-0.5, 2), (10, 10), bounds=(-1, 11, -1, 11), samples=800, rng=1
    )
    assert number(summary(out)["surface length"]) == round(result.length, 10)


def test_the_version(cli):
    status, out, err = cli(readme_argv("rmdijkstra --version"))
    assert (status, out, err) == (0, f"rmdijkstra {rmdijkstra.__version__}\n", "")


# -------------------------------------------------------------------------------------------- reproduce


def without_times(value):
    """A reproduction's document with every measured time removed."""
    if isinstance(value, dict):
        return {k: without_times(v) for k, v in value.items() if "time" not in k}
    if isinstance(value, list):
        return [without_times(v) for v in value]
    return value


def quick(argv: list[str]) -> list[str]:
    """The README's reproduction on the quick settings and one seed (the full one takes a minute)."""
    return [*argv, "--quick", "--seeds", "1", "--no-progress"]


@pytest.fixture(scope="module")
def local_reproduction(folder):
    """``reproduce --out results --jobs 2``, quick, run once for the module: (status, out, err, folder)."""
    import contextlib
    import io
    import os

    out, err = io.StringIO(), io.StringIO()
    before = Path.cwd()
    os.chdir(folder)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            status = main(quick(readme_argv("--jobs 2")))
    finally:
        os.chdir(before)
    return status, out.getvalue(), err.getvalue(), folder / "results"


@pytest.mark.xdist_group("readme-reproduce")
@pytest.mark.slow
def test_the_reproduction_writes_the_readmes_files(local_reproduction):
    """README: writes results.json, results.csv, summary.md and the figures; the geodesic is the yardstick."""
    status, out, err, results = local_reproduction
    assert status == 0 and "Traceback" not in err, err
    names = {path.name for path in results.iterdir()}
    assert {"results.json", "results.csv", "summary.md"} <= names
    figures = sorted(results.glob("*.png"))
    assert figures
    for figure in figures:
        assert_png(figure)
    document = json.loads((results / "results.json").read_text())
    for scenario, length in TRUE_LENGTH.items():
        assert f"{scenario}: geodesic {length:.6f}" in out
    assert all(run["length"] >= TRUE_LENGTH[run["scenario"]] * (1 - TEN_DECIMALS) for run in document["runs"])
    with open(results / "results.csv", newline="") as file:
        assert len(list(csv.DictReader(file))) == len(document["runs"])


@pytest.mark.xdist_group("readme-reproduce")
@pytest.mark.slow
def test_the_reproduction_on_a_scheduler_equals_the_local_one_times_aside(
    cli, folder, dask_cluster, local_reproduction, monkeypatch
):
    """README: on a cluster, with --scheduler instead of --jobs, its results.json equals a local run's.

    Its figures are skipped: they are drawn in this process after the runs, wherever the runs ran, and
    test_the_reproduction_writes_the_readmes_files checks the local run's."""
    import rmdijkstra.reproduce as rep

    drawn = []
    monkeypatch.setattr(rep, "_figures", lambda staging, *args, **kwargs: drawn.append(staging))
    argv = readme_argv("--scheduler")
    argv[argv.index("--scheduler") + 1] = dask_cluster.scheduler_address
    argv[argv.index("--out") + 1] = "results-on-the-cluster"
    status, _, err = cli(quick(argv))
    assert status == 0, err
    local = json.loads((local_reproduction[3] / "results.json").read_text())
    remote = json.loads((folder / "results-on-the-cluster" / "results.json").read_text())
    assert without_times(remote) == without_times(local)
    assert len(drawn) == 1  # the reproduction reached its figures
