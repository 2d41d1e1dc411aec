"""Tests of the ``rmdijkstra`` command line (rmdijkstra.cli).

Contract: success exits 0; bad input prints ONE line on stderr and exits 2,
never a traceback; "no path" exits 1 with one line on stderr.

Most tests call ``rmdijkstra.cli.main.main(argv)`` in-process; one runs
``python -m rmdijkstra --version`` in a subprocess.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra.cli.main import main

SRC = Path(__file__).resolve().parents[1] / "src"

# The graph-search methods; "geodesic" has its own tests (test_geodesic.py and below).
GRAPH_METHODS = [m for m in rmdijkstra.METHODS if m != "geodesic"]

# A tilted plane z = A x + B y and a problem on it (negative values as typed).
A, B = -0.1, 0.05
PLANE = "-0.1*x + 0.05*y"
PLANE_START, PLANE_GOAL = (-0.5, 2.0), (10.0, 10.0)
PLANE_ARGS = [
    "plan",
    "--surface",
    PLANE,
    "--bounds",
    "-1,11,-1,11",
    "--start",
    "-0.5,2",
    "--goal",
    "10,10",
    "--samples",
    "50",
    "--seed",
    "1",
    "--json",
]


def run_json(run, argv):
    """Run with --json; check exit 0, one JSON object on one line, nothing on stderr; return it."""
    status, out, err = run(argv)
    assert status == 0, err
    assert err == ""
    lines = out.strip().splitlines()
    assert len(lines) == 1, out
    record = json.loads(lines[0])
    assert isinstance(record, dict)
    return record


def assert_one_line_error(status, out, err, expected_status=2):
    """The failure contract: the status, exactly one non-empty line on stderr, no traceback."""
    assert status == expected_status, (status, err)
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}:\n{err}"
    assert lines[0].strip(), "the stderr line is empty"
    assert err.endswith("\n")
    return lines[0]


# 1. A scenario, as JSON ------------------------------------------------------------------------


def test_scenario_json(run):
    record = run_json(run, ["plan", "--scenario", "one-peak", "--seed", "0", "--json"])
    for key in ("method", "length", "graph_cost", "samples", "seed", "vertices", "time_s"):
        assert key in record, key
    assert record["method"] == "rm-dijkstra"
    assert record["samples"] == 500
    assert record["seed"] == 0
    expected = rmdijkstra.scenario("one-peak").plan(rng=0)
    assert record["length"] == pytest.approx(expected.length, abs=1e-12)
    assert record["graph_cost"] == pytest.approx(expected.graph_cost, abs=1e-12)
    assert record["vertices"][0] == [0.0, 0.0]
    assert record["vertices"][-1] == [10.0, 10.0]
    assert record["vertices"] == expected.vertices.tolist()
    assert isinstance(record["time_s"], float) and record["time_s"] >= 0
    # The surface length is at least the plane length of the same polyline.
    assert record["length"] >= record["plane_length"] > 0


def test_same_seed_same_result(run):
    argv = ["plan", "--scenario", "one-peak", "--seed", "7", "--samples", "100", "--json"]
    first, second = run_json(run, argv), run_json(run, argv)
    assert first["length"] == second["length"]
    assert first["vertices"] == second["vertices"]


# 2. The baselines ------------------------------------------------------------------------------


def test_baselines_on_three_peaks(run):
    records = {}
    for method in ("dijkstra", "astar"):
        record = run_json(
            run, ["plan", "--scenario", "three-peaks", "--method", method, "--samples", "200", "--seed", "3", "--json"]
        )
        assert record["method"] == method
        assert record["samples"] == 200
        assert record["seed"] == 3
        assert record["vertices"][0] == [0.0, 0.0]
        assert record["vertices"][-1] == [10.0, 10.0]
        assert record["options"]["graph"] == "knn"
        expected = rmdijkstra.scenario("three-peaks").plan(method=method, samples=200, rng=3)
        assert record["length"] == pytest.approx(expected.length, abs=1e-12)
        assert record["graph_cost"] == pytest.approx(expected.graph_cost, abs=1e-12)
        records[method] = record
    # A* with an admissible heuristic finds a shortest path of the same graph.
    assert records["dijkstra"]["graph_cost"] == pytest.approx(records["astar"]["graph_cost"], abs=1e-12)
    assert records["dijkstra"]["options"]["k"] == records["astar"]["options"]["k"]


def test_method_options_are_passed_through(run):
    base = ["plan", "--scenario", "three-peaks", "--samples", "200", "--seed", "3", "--json"]
    pruned = run_json(run, base)
    full = run_json(run, [*base, "--no-prune"])
    # Pruning weighs fewer edges but gives the same shortest path.
    assert pruned["options"]["prune"] is True and full["options"]["prune"] is False
    assert full["diagnostics"]["edges"] == full["diagnostics"]["complete_edges"] == 202 * 201 // 2
    assert pruned["diagnostics"]["edges"] < full["diagnostics"]["edges"]
    assert full["graph_cost"] == pytest.approx(pruned["graph_cost"], rel=1e-12)
    assert full["vertices"] == pruned["vertices"]
    status, out, err = run([*base, "--quadrature", "4"])
    assert status == 0 and json.loads(out)["options"]["quadrature"] == 4
    # Order 4 misjudges this path's edges: one warning line says so and names the remedy.
    assert len(err.splitlines()) == 1 and "Gauss-Legendre order 4 misjudges" in err and "--quadrature adaptive" in err
    assert run_json(run, [*base, "--method", "dijkstra", "--k", "7"])["options"]["k"] == 7


# 3. Negative numbers as users type them ---------------------------------------------------------


def _plane_length(start, goal):
    d = np.subtract(goal, start)
    return math.sqrt(float(d @ d) + (A * d[0] + B * d[1]) ** 2)


def test_negative_values_as_typed(run):
    record = run_json(run, PLANE_ARGS)
    assert record["start"] == list(PLANE_START)
    assert record["bounds"] == [-1.0, 11.0, -1.0, 11.0]
    # On a plane the straight segment is the geodesic.
    assert record["length"] == pytest.approx(_plane_length(PLANE_START, PLANE_GOAL), abs=1e-9)
    assert record["vertices"] == [list(PLANE_START), list(PLANE_GOAL)]


def test_negative_values_with_equals_sign(run):
    argv = [
        "plan",
        f"--surface={PLANE}",
        "--bounds=-1,11,-1,11",
        "--start=-0.5,2",
        "--goal=10,10",
        "--samples",
        "50",
        "--seed",
        "1",
        "--json",
    ]
    record = run_json(run, argv)
    assert record["length"] == pytest.approx(_plane_length(PLANE_START, PLANE_GOAL), abs=1e-9)
    assert record["vertices"] == [list(PLANE_START), list(PLANE_GOAL)]
    assert record == {**run_json(run, PLANE_ARGS), "timings": record["timings"], "time_s": record["time_s"]}


def test_expression_starting_with_minus(run):
    record = run_json(
        run,
        [
            "plan",
            "--surface",
            "-x",
            "--bounds",
            "0,1,0,1",
            "--start",
            "0,0",
            "--goal",
            "1,0",
            "--samples",
            "0",
            "--json",
        ],
    )
    assert record["length"] == pytest.approx(math.sqrt(2.0), abs=1e-12)


# 4. The summary, and the chosen seed ------------------------------------------------------------


def test_summary(run):
    status, out, err = run(["plan", "--scenario", "one-peak", "--seed", "5", "--samples", "100"])
    assert status == 0, err
    assert err == ""
    assert "surface length" in out
    assert "graph cost" in out
    assert "seed 5" in out
    assert "one-peak" in out and "rm-dijkstra" in out
    expected = rmdijkstra.scenario("one-peak").plan(samples=100, rng=5)
    assert f"{expected.length:.10f}" in out
    with pytest.raises(json.JSONDecodeError):
        json.loads(out)


def test_seed_is_chosen_and_printed(run):
    # Weighed adaptively: a fresh seed's 50 samples can draw an edge order 16 misjudges, and its warning on
    # stderr is not what this test is about (CI failed on one, 2.2e-6).
    argv = ["plan", "--scenario", "one-peak", "--samples", "50", "--quadrature", "adaptive"]
    first = run_json(run, [*argv, "--json"])
    seed = first["seed"]
    assert isinstance(seed, int) and not isinstance(seed, bool)
    assert 0 <= seed < 2**32
    again = run_json(run, [*argv, "--seed", str(seed), "--json"])
    assert again["seed"] == seed
    assert again["length"] == first["length"]
    assert again["vertices"] == first["vertices"]
    # Fresh seeds differ from run to run (a collision has probability 2**-32).
    assert run_json(run, [*argv, "--json"])["seed"] != seed


def test_summary_prints_chosen_seed(run):
    status, out, err = run(["plan", "--scenario", "one-peak", "--samples", "50"])
    assert status == 0, err
    match = re.search(r"\(seed (\d+)\)", out)
    assert match, out
    seed = int(match.group(1))
    length = re.search(r"surface length\s+([0-9.]+)", out).group(1)
    status, again, _ = run(["plan", "--scenario", "one-peak", "--samples", "50", "--seed", str(seed)])
    assert status == 0
    assert re.search(r"surface length\s+([0-9.]+)", again).group(1) == length


# 5. The figure ---------------------------------------------------------------------------------


def test_plot_writes_png(run, tmp_path):
    target = tmp_path / "fig.png"
    status, out, err = run(["plan", "--scenario", "one-peak", "--seed", "0", "--samples", "100", "--plot", str(target)])
    assert status == 0, err
    assert target.exists()
    data = target.read_bytes()
    assert data.startswith(b"\x89PNG")
    assert len(data) > 10_000
    assert str(target) in out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png"]


def test_plot_with_json(run, tmp_path):
    target = tmp_path / "fig.svg"
    record = run_json(
        run, ["plan", "--scenario", "one-peak", "--seed", "0", "--samples", "20", "--json", "--plot", str(target)]
    )
    assert record["samples"] == 20
    assert target.read_bytes().lstrip().startswith((b"<?xml", b"<svg"))


def test_plot_reports_the_file_it_wrote(run, tmp_path):
    target = tmp_path / "fig"
    status, out, err = run(["plan", "--scenario", "one-peak", "--seed", "0", "--samples", "20", "--plot", str(target)])
    assert status == 0, err
    written = sorted(tmp_path.iterdir())
    assert len(written) == 1
    reported = re.search(r"figure\s+(\S.*)$", out, re.MULTILINE).group(1).strip()
    assert Path(reported).exists(), f"summary says {reported!r}, but the file written is {written[0]}"


# 6. --version, --help, no command --------------------------------------------------------------


def test_version(run):
    status, out, err = run(["--version"])
    assert status == 0
    assert out.strip() == f"rmdijkstra {rmdijkstra.__version__}"
    assert err == ""


def test_version_raises_system_exit_0(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.startswith("rmdijkstra ")


@pytest.mark.slow
def test_version_subprocess():
    env = dict(os.environ)
    package_file = Path(rmdijkstra.__file__).resolve()
    if SRC in package_file.parents:
        # Imported from the source tree: the child needs src on its path (only that).
        env["PYTHONPATH"] = str(SRC)
    done = subprocess.run(
        [sys.executable, "-m", "rmdijkstra", "--version"], capture_output=True, text=True, env=env, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"rmdijkstra {rmdijkstra.__version__}"
    assert done.stderr == ""


PLAN_OPTIONS = (
    "--scenario",
    "--surface",
    "--bounds",
    "--start",
    "--goal",
    "--method",
    "--samples",
    "--seed",
    "--quadrature",
    "--k",
    "--graph",
    "--sampler",
    "--radius",
    "--stencil",
    "--resolution",
    "--no-prune",
    "--memory-budget",
    "--json",
    "--plot",
)


def test_plan_help_lists_every_option(run):
    status, out, err = run(["plan", "--help"])
    assert status == 0
    assert err == ""
    for option in PLAN_OPTIONS:
        assert re.search(rf"(?<![\w-]){re.escape(option)}(?![\w-])", out), option
    for name in rmdijkstra.SCENARIOS + rmdijkstra.METHODS:
        assert name in out


def test_top_level_help(run):
    status, out, _err = run(["--help"])
    assert status == 0
    assert "plan" in out and "--version" in out


def test_no_command_exits_2(run):
    status, out, err = run([])
    assert status == 2
    assert out == ""
    assert "Traceback" not in err
    assert "plan" in err  # it says which commands there are
    assert len(err.strip().splitlines()) == 1


# 7. Degenerate problems ------------------------------------------------------------------------


@pytest.mark.parametrize("method", GRAPH_METHODS)
def test_zero_samples_gives_straight_segment(run, method):
    record = run_json(run, ["plan", "--scenario", "one-peak", "--samples", "0", "--method", method, "--json"])
    assert record["samples"] == 0
    assert record["vertices"] == [[0.0, 0.0], [10.0, 10.0]]
    assert record["length"] > record["plane_length"] == pytest.approx(math.sqrt(200.0), rel=1e-12)


def test_zero_samples_on_plane_is_exact(run):
    argv = [a for a in PLANE_ARGS]
    argv[argv.index("--samples") + 1] = "0"
    record = run_json(run, argv)
    assert record["vertices"] == [list(PLANE_START), list(PLANE_GOAL)]
    assert record["length"] == pytest.approx(_plane_length(PLANE_START, PLANE_GOAL), abs=1e-9)


@pytest.mark.parametrize("method", GRAPH_METHODS)
def test_start_equal_to_goal(run, method):
    record = run_json(
        run,
        [
            "plan",
            "--scenario",
            "one-peak",
            "--start",
            "10,10",
            "--samples",
            "20",
            "--seed",
            "0",
            "--method",
            method,
            "--json",
        ],
    )
    assert record["length"] == 0.0
    assert record["graph_cost"] == 0.0
    assert record["vertices"][0] == record["vertices"][-1] == [10.0, 10.0]


def test_start_equal_to_goal_summary(run):
    status, out, err = run(["plan", "--scenario", "one-peak", "--start", "10,10", "--samples", "0"])
    assert status == 0, err
    assert re.search(r"surface length\s+0\.000000", out)


# 8. Bad input: exit 2, one line, names the parameter and/or the value ----------------------------

GOOD_SURFACE = ["--bounds", "-1,11,-1,11", "--start", "1,1", "--goal", "10,10", "--samples", "20", "--seed", "0"]
ONE_PEAK = ["plan", "--scenario", "one-peak", "--samples", "20", "--seed", "0"]

# (id, argv, regexes the error line must match, case-insensitive)
BAD_INPUTS = [
    ("unknown-scenario", ["plan", "--scenario", "nope"], [r"scenario", r"'nope'", r"one-peak", r"three-peaks"]),
    ("unknown-method", [*ONE_PEAK, "--method", "foo"], [r"method", r"'foo'", r"rm-dijkstra", r"astar"]),
    ("malformed-expression", ["plan", "--surface", "x +", *GOOD_SURFACE], [r"surface", r"'x \+'"]),
    (
        "unsafe-expression",
        ["plan", "--surface", "__import__('os').system('echo hi')", *GOOD_SURFACE],
        [r"surface", r"__import__"],
    ),
    ("xor-expression", ["plan", "--surface", "x^2", *GOOD_SURFACE], [r"surface", r"x\^2", r"\*\*"]),
    ("unknown-name", ["plan", "--surface", "z*x", *GOOD_SURFACE], [r"surface", r"'z'"]),
    ("empty-expression", ["plan", "--surface", "", *GOOD_SURFACE], [r"surface", r"empty"]),
    ("start-one-number", [*ONE_PEAK, "--start", "1"], [r"--start", r"'1'"]),
    ("start-not-numbers", [*ONE_PEAK, "--start", "a,b"], [r"--start", r"a,b"]),
    ("start-three-numbers", [*ONE_PEAK, "--start", "1,2,3"], [r"--start", r"1,2,3"]),
    ("start-nan", [*ONE_PEAK, "--start", "nan,0"], [r"start", r"nan"]),
    ("goal-inf", [*ONE_PEAK, "--goal", "inf,1"], [r"goal", r"inf"]),
    ("start-outside-bounds", [*ONE_PEAK, "--start", "20,0"], [r"start", r"20", r"outside|bounds"]),
    ("goal-outside-bounds", [*ONE_PEAK, "--goal", "-5,3"], [r"goal", r"-5", r"outside|bounds"]),
    ("bounds-xmin-ge-xmax", [*ONE_PEAK, "--bounds", "5,1,0,1"], [r"bounds", r"xmin", r"5"]),
    ("bounds-ymin-ge-ymax", [*ONE_PEAK, "--bounds", "0,11,3,3"], [r"bounds", r"ymin"]),
    ("bounds-two-numbers", [*ONE_PEAK, "--bounds", "0,1"], [r"--bounds", r"'0,1'"]),
    ("bounds-nan", [*ONE_PEAK, "--bounds", "nan,11,-1,11"], [r"bounds", r"nan"]),
    ("samples-negative", ["plan", "--scenario", "one-peak", "--samples", "-1"], [r"samples", r"-1"]),
    ("samples-fraction", [*ONE_PEAK, "--samples", "2.5"], [r"--samples", r"2\.5"]),
    ("samples-word", [*ONE_PEAK, "--samples", "many"], [r"--samples", r"many"]),
    ("seed-negative", ["plan", "--scenario", "one-peak", "--seed", "-1"], [r"seed", r"-1"]),
    ("seed-twice", [*ONE_PEAK, "--seed", "1"], [r"--seed was given twice"]),
    ("plot-twice", [*ONE_PEAK, "--plot", "a.png", "--plot", "b.png"], [r"--plot was given twice"]),
    ("seed-fraction", [*ONE_PEAK, "--seed", "0.5"], [r"--seed", r"0\.5"]),
    ("missing-goal", ["plan", "--surface", "x", "--bounds", "0,1,0,1", "--start", "0,0"], [r"--goal"]),
    ("missing-bounds", ["plan", "--surface", "x", "--start", "0,0", "--goal", "1,1"], [r"--bounds"]),
    ("no-problem", ["plan"], [r"--scenario", r"--surface"]),
    ("scenario-and-surface", ["plan", "--scenario", "one-peak", "--surface", "x"], [r"--scenario", r"--surface"]),
    ("quadrature-0", [*ONE_PEAK, "--quadrature", "0"], [r"quadrature", r"\b0\b"]),
    ("quadrature-for-dijkstra", [*ONE_PEAK, "--method", "dijkstra", "--quadrature", "4"], [r"quadrature", r"dijkstra"]),
    ("k-0", [*ONE_PEAK, "--k", "0", "--method", "dijkstra"], [r"\bk\b", r"\b0\b"]),
    ("k-too-large", [*ONE_PEAK, "--k", "1000", "--method", "astar"], [r"\bk\b", r"1000"]),
    ("k-for-the-complete-graph", [*ONE_PEAK, "--k", "5"], [r"\bk\b", r"5", r"complete"]),
    ("no-prune-for-astar", [*ONE_PEAK, "--method", "astar", "--no-prune"], [r"prune", r"astar"]),
    (
        "memory-budget-exceeded",
        [
            "plan",
            "--scenario",
            "one-peak",
            "--seed",
            "0",
            "--method",
            "rm-dijkstra",
            "--no-prune",
            "--memory-budget",
            "0.001",
        ],
        [r"memory[_-]budget"],
    ),
    ("memory-budget-negative", [*ONE_PEAK, "--memory-budget", "-1"], [r"memory[_-]budget", r"-1"]),
    ("memory-budget-zero", [*ONE_PEAK, "--memory-budget", "0"], [r"memory[_-]budget", r"\b0\b"]),
    ("memory-budget-nan", [*ONE_PEAK, "--memory-budget", "nan"], [r"memory[_-]budget", r"nan"]),
    ("plot-missing-directory", [*ONE_PEAK, "--plot", "/nonexistent_dir/x.png"], [r"/nonexistent_dir/x\.png"]),
    ("plot-unknown-format", [*ONE_PEAK, "--plot", "/nonexistent_dir/x.txt"], [r"txt"]),
    (
        "surface-nan-in-region",
        [
            "plan",
            "--surface",
            "log(x)",
            "--bounds",
            "-1,11,-1,11",
            "--start",
            "1,1",
            "--goal",
            "10,10",
            "--samples",
            "50",
            "--seed",
            "1",
        ],
        [r"surface", r"non-finite|nan"],
    ),
    (
        "surface-inf-at-start",
        [
            "plan",
            "--surface",
            "log(x)",
            "--bounds",
            "-1,11,-1,11",
            "--start",
            "0,0",
            "--goal",
            "10,10",
            "--samples",
            "0",
        ],
        [r"surface", r"non-finite|inf"],
    ),
    ("surface-overflow", ["plan", "--surface", "10.0**400 + x", *GOOD_SURFACE], [r"surface", r"non-finite|inf"]),
    ("unknown-option", [*ONE_PEAK, "--bogus"], [r"--bogus"]),
    ("option-without-value", ["plan", "--scenario"], [r"--scenario"]),
    ("unknown-command", ["route"], [r"route"]),
]


@pytest.mark.parametrize("argv, patterns", [pytest.param(a, p, id=i) for i, a, p in BAD_INPUTS])
def test_bad_input(run, argv, patterns):
    status, out, err = run(argv)
    line = assert_one_line_error(status, out, err)
    assert out == ""
    assert line.startswith("rmdijkstra")
    assert "error" in line
    for pattern in patterns:
        assert re.search(pattern, line, re.IGNORECASE), f"{pattern!r} not in {line!r}"


def test_unsafe_expression_runs_nothing(run):
    status, out, err = run(["plan", "--surface", "__import__('os').system('echo hi')", *GOOD_SURFACE])
    assert_one_line_error(status, out, err)
    assert "hi" not in out
    assert out == ""


def test_bad_plot_path_writes_nothing_to_stdout(run, tmp_path):
    status, out, err = run([*ONE_PEAK, "--json", "--plot", str(tmp_path / "missing" / "x.png")])
    assert_one_line_error(status, out, err)
    assert out == ""
    assert not (tmp_path / "missing").exists()


def test_memory_budget_error_shows_the_budget_given(run):
    status, out, err = run(["plan", "--scenario", "one-peak", "--seed", "0", "--no-prune", "--memory-budget", "0.001"])
    line = assert_one_line_error(status, out, err)
    assert not re.search(r"memory[_-]budget\s*=?\s*0 MiB", line), line
    assert "over --memory-budget = 1.02 KiB" in line  # the flag, and the 0.001 MiB given


def test_surface_non_finite_between_nodes_is_one_line(run):
    status, out, err = run(
        ["plan", "--surface", "1/x", "--bounds", "-1,1,-1,1", "--start", "-1,-1", "--goal", "1,1", "--samples", "0"]
    )
    line = assert_one_line_error(status, out, err)
    assert re.search(r"non-finite|inf", line, re.IGNORECASE)


# 9. No path ------------------------------------------------------------------------------------

NO_PATH = [
    "plan",
    "--surface",
    "0*x",
    "--bounds",
    "0,100,0,100",
    "--start",
    "0,0",
    "--goal",
    "100,100",
    "--method",
    "dijkstra",
    "--k",
    "1",
    "--samples",
    "6",
]


def test_no_path_exit_1(run):
    # A 1-nearest-neighbour roadmap on 6 samples is often disconnected; find a seed that shows it.
    for seed in range(50):
        status, out, err = run([*NO_PATH, "--seed", str(seed)])
        if status == 1:
            break
        assert status == 0, err
    else:
        pytest.fail("no seed in 0..49 gave a disconnected graph")
    line = assert_one_line_error(status, out, err, expected_status=1)
    assert out == ""
    assert "no path" in line
    assert "(0.0, 0.0)" in line and "(100.0, 100.0)" in line
    assert "start" in line and "goal" in line
    # Seeded, so it is reproducible.
    assert run([*NO_PATH, "--seed", str(seed)])[0] == 1


def test_no_path_api():
    rng = np.random.default_rng(0)
    near_start = rng.uniform(0, 1, size=(5, 2))
    near_goal = rng.uniform(99, 100, size=(5, 2))
    with pytest.raises(rmdijkstra.NoPathError) as caught:
        rmdijkstra.plan(
            "0*x",
            (0, 0),
            (100, 100),
            method="dijkstra",
            k=1,
            points=np.vstack([near_start, near_goal]),
            bounds=(0, 100, 0, 100),
        )
    message = str(caught.value)
    assert "no path" in message
    assert "(0.0, 0.0)" in message and "(100.0, 100.0)" in message
    assert caught.value.start == (0.0, 0.0) and caught.value.goal == (100.0, 100.0)


def test_negative_memory_budget_in_exponent_form_is_read_as_a_value(run):
    status, _out, err = run(["plan", "--scenario", "one-peak", "--seed", "0", "--memory-budget", "-1e-3"])
    assert status == 2 and len(err.strip().splitlines()) == 1
    assert "--memory-budget must be a finite number of MiB > 0, got -0.001" in err


def test_memory_budget_applies_to_the_pruned_search_too(run):
    status, _out, err = run(["plan", "--scenario", "one-peak", "--seed", "0", "--memory-budget", "0.001"])
    assert status == 2 and "the pruned search over 502 nodes needs about" in err
    assert "over --memory-budget = 1.02 KiB" in err


@pytest.mark.parametrize(
    "extra, expected",
    [
        (["--plot", "out.pgf"], "--plot 'out.pgf': unknown figure format"),
        (["--plot", "/tmp"], "--plot '/tmp' is a folder"),
        (["--quadrature", "100000"], "--quadrature must be at most 256, got 100000"),
        (
            ["--method", "astar", "--no-prune"],
            "--no-prune applies only to --method rm-dijkstra on --graph complete, not astar",
        ),
        (
            ["--method", "dijkstra", "--quadrature", "4"],
            "--quadrature=4 does not apply to method 'dijkstra'; only to rm-dijkstra and rm-astar",
        ),
    ],
)
def test_bad_options_are_named_by_their_flags_before_any_work(run, extra, expected, tmp_path):
    status, out, err = run(["plan", "--scenario", "one-peak", "--samples", "20", "--seed", "0", *extra])
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and expected in err, err


@pytest.mark.parametrize(
    "extra, summary",
    [
        (["--graph", "lattice", "--resolution", "17", "--stencil", "32"], "17 x 17 lattice, 32-neighbour stencil"),
        (["--graph", "knn", "--k", "12"], "12-nearest neighbours"),
        (["--graph", "radius", "--radius", "2.5"], "radius 2.5,"),
        (["--method", "rm-astar", "--sampler", "halton", "--samples", "200"], "surface-length weights"),
    ],
)
def test_graph_and_sampler_options(run, extra, summary):
    seed = [] if "lattice" in extra else ["--seed", "0"]  # a lattice draws no samples
    status, out, err = run(["plan", "--scenario", "one-peak", *seed, *extra])
    assert status == 0, err
    assert summary in out


def test_graph_options_reach_the_planner_as_json(run):
    _status, out, _err = run(["plan", "--scenario", "four-peaks", "--graph", "lattice", "--resolution", "21", "--json"])
    record = json.loads(out)
    assert record["options"]["graph"] == "lattice" and record["options"]["resolution"] == 21
    expected = rmdijkstra.scenario("four-peaks").plan(graph="lattice", resolution=21)
    assert record["length"] == pytest.approx(expected.length, rel=1e-14)


def test_geodesic_method_from_the_command_line(run):
    status, out, err = run(["plan", "--scenario", "one-peak", "--method", "geodesic", "--json"])
    assert status == 0, err
    record = json.loads(out)
    assert record["method"] == "geodesic"
    assert record["length"] == pytest.approx(15.1479716562735, rel=1e-10)
    assert 0 < record["error_estimate"] < 1e-9 and record["diagnostics"]["refined_as"] == "spectral elements"
    status, out, err = run(["plan", "--scenario", "one-peak", "--method", "geodesic", "--rtol", "1e-6"])
    assert status == 0 and "element(s) of degree" in out and "relative error estimate" in out


@pytest.mark.parametrize(
    "extra, expected",
    [
        (["--samples", "100"], "a lattice graph places its nodes on a grid"),
        (
            ["--graph", "knn"],
            "--graph 'knn' does not make sense for --method 'geodesic': it finds its corridors on a lattice graph",
        ),
        (["--rtol", "0"], "rtol must be a finite number > 0, got 0"),
    ],
)
def test_bad_geodesic_options_from_the_command_line(run, extra, expected):
    status, _out, err = run(["plan", "--scenario", "one-peak", "--method", "geodesic", *extra])
    assert status == 2 and err.count("\n") == 1 and expected in err, err


def test_geodesic_start_equal_to_goal_and_no_seed(run):
    status, out, err = run(
        ["plan", "--scenario", "one-peak", "--method", "geodesic", "--start", "5,5", "--goal", "5,5"]
    )
    assert status == 0, err
    assert "surface length  0.0000000000" in out
    status, out, err = run(["plan", "--scenario", "one-peak", "--method", "geodesic", "--seed", "3"])
    assert status == 2 and "--seed 3 is not used" in err


# 10. Several goals on one planner, and distance fields ---------------------------------------------

KNN = ["plan", "--scenario", "one-peak", "--graph", "knn", "--samples", "400", "--seed", "2"]


def test_several_goals_are_answered_on_one_planner(run):
    record = run_json(run, [*KNN, "--goal", "10,10", "--goal", "2,9", "--json"])
    assert record["problem"] == "one-peak" and record["planner"]["k"] == rmdijkstra.roadmap.prm_k(402)
    routes = record["routes"]
    assert [r["goal"] for r in routes] == [[10.0, 10.0], [2.0, 9.0]]
    # Each equals the single-goal run with the same seed: the same roadmap, the same floats.
    for route in routes:
        alone = run_json(run, [*KNN, "--goal", ",".join(f"{v:g}" for v in route["goal"]), "--json"])
        assert route["graph_cost"] == alone["graph_cost"] and route["vertices"] == alone["vertices"]


def test_goals_from_a_csv_file(run, tmp_path):
    goals = tmp_path / "goals.csv"
    goals.write_text("x,y\n10,10\n2,9\n\n9,1\n")
    record = run_json(run, [*KNN, "--goals", str(goals), "--json"])
    assert [r["goal"] for r in record["routes"]] == [[10.0, 10.0], [2.0, 9.0], [9.0, 1.0]]
    status, out, _err = run([*KNN, "--goals", str(goals), "--plot", str(tmp_path / "routes.png")])
    assert status == 0 and out.count("surface length") == 3 and "3 of 3 goals reached on one planner" in out
    assert (tmp_path / "routes.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "content, expected",
    [
        ("x,y\n10,10\n2,nine\n", "--goals '{path}' line 3: expected two numbers x,y, got '2,nine'"),
        ("10,10,3\n", "--goals '{path}' line 1: expected two numbers x,y, got '10,10,3'"),
        ("10,1O\n2,9\n", "--goals '{path}' line 1: expected two numbers x,y, got '10,1O'"),  # a typo, not a header
        ("x;y\n10;10\n", "--goals '{path}' line 2: separate x and y by a comma, got '10;10'"),
        ("\n\nx,y\n\n10,inf\n", "--goals '{path}' line 5: expected two finite numbers x,y, got '10,inf'"),
        ("x,y\n", "--goals '{path}' holds no points"),
        ("x,y\n10,10\n20,20\n", "--goals '{path}' line 3 (20.0, 20.0) is outside the bounds"),
    ],
)
def test_bad_goal_files_are_one_line_naming_the_flag(run, tmp_path, content, expected):
    path = tmp_path / "goals.csv"
    path.write_text(content)
    status, out, err = run([*KNN, "--goals", str(path)])
    line = assert_one_line_error(status, out, err)
    assert out == "" and expected.format(path=path) in line, line


def test_a_missing_goal_file_is_one_line(run, tmp_path):
    status, out, err = run([*KNN, "--goals", str(tmp_path / "nope.csv")])
    line = assert_one_line_error(status, out, err)
    assert "--goals" in line and "nope.csv" in line and "cannot read it" in line


def test_a_goal_without_a_path_exits_1_after_the_others(run):
    argv = [
        "plan",
        "--surface",
        "0*x",
        "--bounds",
        "0,100,0,100",
        "--start",
        "0,0",
        "--method",
        "dijkstra",
        "--k",
        "1",
        "--samples",
        "6",
    ]
    for seed in range(50):
        status, out, err = run([*argv, "--goal", "1,1", "--goal", "100,100", "--seed", str(seed)])
        if status == 1:
            break
    else:
        pytest.fail("no seed in 0..49 left (100, 100) disconnected")
    assert "no path to goal (100.0, 100.0)" in out and "1 of 2 goals reached" in out
    line = assert_one_line_error(status, "", err, expected_status=1)
    assert "no path from start (0.0, 0.0) to goal (100.0, 100.0)" in line


@pytest.mark.slow  # two goals' failing zig-zags, 4 to 5 s each, searched once each
def test_no_path_prints_the_errors_own_reason_not_only_the_planners_hint(run, monkeypatch):
    """A climb too steep to zig-zag within the limit: the switchback geodesic's own reason is what is printed,
    for one goal (stderr) and for each of several (stdout, and stderr for the first).

    The three runs ask five times for two goals' switchback paths, each seconds of failing zig-zags: each goal's
    search runs once, really, and its NoPathError is raised again where it is asked again (what is tested is how
    the command line prints it, in each of the three runs)."""
    from rmdijkstra.methods import geodesic as geodesic_method

    searched, real = {}, geodesic_method.find_switchback_path

    def once_per_goal(surface, start, goal, bounds, limit, resolution, obstacles=None):
        key = (tuple(start), tuple(goal), tuple(bounds), resolution)
        if key not in searched:
            try:
                searched[key] = real(surface, start, goal, bounds, limit, resolution, obstacles)
            except rmdijkstra.NoPathError as error:
                searched[key] = error
        if isinstance(searched[key], Exception):
            raise searched[key]
        return searched[key]

    monkeypatch.setattr(geodesic_method, "find_switchback_path", once_per_goal)
    argv = [
        "plan",
        "--surface",
        "3*((x-5)**2+(y-5)**2)",
        "--bounds",
        "0,10,0,10",
        "--start",
        "5.5,5",
        "--method",
        "geodesic",
        "--max-slope",
        "5",
    ]
    status, out, err = run([*argv, "--goal", "9,9"])
    line = assert_one_line_error(status, out, err, expected_status=1)
    assert "to goal (9.0, 9.0): some steep stretch could not be zig-zagged within slopes up to 5 deg" in line
    status, out, err = run([*argv, "--goal", "5.6,5", "--goal", "9,9"])  # both as steep from the start
    for goal in ("(5.6, 5.0)", "(9.0, 9.0)"):
        assert f"no path to goal {goal}: some steep stretch could not be zig-zagged" in out
    assert status == 1 and "0 of 2 goals reached" in out and "could not be zig-zagged" in err
    status, out, err = run([*argv, "--goal", "5.6,5", "--goal", "9,9", "--json"])
    routes = json.loads(out)["routes"]
    assert status == 1 and [route["no_path"] for route in routes] == [True, True]
    assert all("could not be zig-zagged within slopes up to 5 deg" in route["reason"] for route in routes)
    assert len(searched) == 2 and all(isinstance(found, rmdijkstra.NoPathError) for found in searched.values())


def test_field_from_the_command_line(run, tmp_path):
    base = ["field", "--scenario", "one-peak", "--samples", "400", "--seed", "2"]
    record = run_json(run, [*base, "--source", "0,0", "--target", "10,10", "--target", "2,9", "--json"])
    assert record["sources"] == [[0.0, 0.0]] and len(record["nodes"]) == len(record["values"]) == 400
    assert record["options"]["graph"] == "knn" and record["reached"] == 400
    # The field at a target is the graph cost of the route there, on the same roadmap.
    route = run_json(run, [*KNN, "--goal", "2,9", "--json"])
    assert record["targets"][1] == {"point": [2.0, 9.0], "distance": route["graph_cost"]}
    figure = tmp_path / "field.png"
    status, out, err = run([*base, "--source", "0,0", "--source", "10,0", "--plot", str(figure)])
    assert status == 0, err
    assert "2 sources" in out and "400 of 400 nodes" in out and str(figure) in out
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "extra, expected",
    [
        (
            ["--method", "geodesic"],
            "unknown --method 'geodesic'; valid: 'rm-dijkstra', 'rm-astar', 'dijkstra', 'astar'",
        ),
        (["--source", "20,0"], "--source (20.0, 0.0) is outside the bounds"),
        (
            ["--graph", "complete", "--samples", "3000", "--memory-budget", "100"],
            "a one-to-all search needs the whole complete graph on 3,000 nodes",
        ),
        (["--plot", "-"], "--plot -: a figure is not written to standard output"),
        (["--target", "5,50"], "--target (5.0, 50.0) (row 0) is outside the bounds"),
    ],
)
def test_bad_field_input_is_one_line(run, extra, expected):
    status, out, err = run(["field", "--scenario", "one-peak", "--seed", "0", *extra])
    line = assert_one_line_error(status, out, err)
    assert expected in line, line


def test_messages_name_the_flags_typed(run):
    status, out, err = run([*ONE_PEAK, "--k", "5"])
    assert "--k=5 does not apply to graph 'complete'; only to knn" in assert_one_line_error(status, out, err)
    status, out, err = run(["plan", "--scenario", "one-peak", "--graph", "knn", "--samples", "10", "--k", "10"])
    assert "--k must be less than the number of samples, 10, got 10" in assert_one_line_error(status, out, err)
    status, out, err = run(["plan", "--scenario", "one-peak", "--graph", "lattice", "--samples", "10"])
    assert "give --resolution, not --samples or --points" not in err  # no flag that does not exist
    assert "a lattice graph places its nodes on a grid; give --resolution, not --samples" in err
    status, out, err = run(["plan", "--scenario", "one-peak", "--plot", "-"])
    assert "--plot -" in assert_one_line_error(status, out, err)


def test_one_sample_is_singular(run):
    status, out, _err = run(["plan", "--scenario", "one-peak", "--samples", "1", "--seed", "0"])
    assert status == 0 and "on one-peak: 1 sample (seed 0)" in out


def test_a_figure_that_cannot_be_written_loses_no_result(run, tmp_path):
    if not Path("/dev/full").exists():
        pytest.skip("needs /dev/full")
    status, out, err = run(
        ["plan", "--scenario", "one-peak", "--samples", "50", "--seed", "0", "--json", "--plot", "/dev/full"]
    )
    line = assert_one_line_error(status, "", err)
    assert json.loads(out)["length"] > 14 and "--plot '/dev/full': cannot write it" in line


@pytest.mark.slow
def test_a_closed_pipe_is_not_an_error():
    # A field's JSON of 5,000 nodes (300 kB) is over four times a pipe's buffer (64 KiB on Linux): whatever the
    # reader let through before it closed, the writer meets the closed end.
    command = [
        sys.executable,
        "-m",
        "rmdijkstra",
        "field",
        "--scenario",
        "one-peak",
        "--samples",
        "5000",
        "--seed",
        "0",
        "--json",
    ]
    reader = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env={**os.environ, "PYTHONPATH": str(SRC)}
    )
    reader.stdout.read(5)
    reader.stdout.close()  # as `| head -c 5` does
    _, err = reader.communicate(timeout=120)
    assert reader.returncode == 141 and b"Traceback" not in err and b"error" not in err


def test_goals_are_named_as_the_user_gave_them(run, tmp_path):
    status, out, err = run([*KNN, "--goal", "10,10", "--goal", "50,50"])
    assert "--goal (50.0, 50.0) is outside the bounds" in assert_one_line_error(status, out, err)
    status, out, err = run(["plan", "--scenario", "one-peak", "--bounds", "0,5,0,5", "--start", "1,1"])
    assert "the scenario's goal (give --goal) (10.0, 10.0) is outside" in assert_one_line_error(status, out, err)
    first, second = tmp_path / "a.csv", tmp_path / "b.csv"
    first.write_text("10,10\n")
    second.write_text("2,9\n")
    record = run_json(run, [*KNN, "--goals", str(first), "--goals", str(second), "--json"])
    assert [r["goal"] for r in record["routes"]] == [[10.0, 10.0], [2.0, 9.0]]
    status, out, err = run([*KNN, "--plot", ""])
    assert "--plot '': give a file name" in assert_one_line_error(status, out, err)


def test_a_single_goal_without_a_path_says_its_seed_and_prints_json(run):
    argv = [
        "plan",
        "--surface",
        "0*x",
        "--bounds",
        "0,100,0,100",
        "--start",
        "0,0",
        "--goal",
        "100,100",
        "--method",
        "dijkstra",
        "--k",
        "1",
        "--samples",
        "6",
    ]
    for seed in range(50):
        status, out, err = run([*argv, "--seed", str(seed), "--json"])
        if status == 1:
            break
    else:
        pytest.fail("no seed in 0..49 gave a disconnected graph")
    record = json.loads(out)
    assert record == {
        "problem": "0*x",
        "crs": None,
        "length_unit": None,
        "start": [0.0, 0.0],
        "goal": [100.0, 100.0],
        "no_path": True,
        "reason": record["reason"],
        "seed": seed,
    }  # an analytic surface: no CRS, no unit
    assert "raise --k or --samples" in record["reason"]  # the error's own reason, as on stderr
    assert f"(seed {seed})" in assert_one_line_error(status, "", err, expected_status=1)
    assert "raise --k or --samples" in err


def test_field_reports_its_seed(run):
    record = run_json(run, ["field", "--scenario", "one-peak", "--samples", "100", "--seed", "7", "--json"])
    assert record["seed"] == 7
    status, out, _err = run(["field", "--scenario", "one-peak", "--samples", "100", "--seed", "7"])
    assert status == 0 and "100 nodes (seed 7)" in out


def test_figure_failures_and_repeated_reproduce_flags(run, tmp_path):
    status, out, err = run(
        [
            "plan",
            "--surface",
            "log(x)",
            "--bounds",
            "0,1,0,1",
            "--start",
            "0.5,0.5",
            "--goal",
            "1,1",
            "--seed",
            "0",
            "--samples",
            "20",
            "--plot",
            str(tmp_path / "x.png"),
        ]
    )
    line = assert_one_line_error(status, "", err)
    assert "surface length" in out and "the results are printed, but the figure failed" in line
    status, out, err = run(["reproduce", "--quick", "--seeds", "1", "--seeds", "2"])
    assert "--seeds was given twice" in assert_one_line_error(status, out, err)
    semicolons = tmp_path / "goals.csv"
    semicolons.write_text("1;1\n")
    status, out, err = run([*KNN, "--goals", str(semicolons)])
    assert "line 1: separate x and y by a comma, got '1;1'" in assert_one_line_error(status, out, err)


# Singular points: a lattice drops them ----------------------------------------------------------

SINGULAR_PROBLEM = ["--bounds", "0,10,0,10", "--start", "1,1", "--goal", "9,8", "--json"]


@pytest.mark.parametrize("surface, dropped", [("hypot(x-5,y-5)", 1), ("sqrt(x)", 33)])
@pytest.mark.parametrize("method", ["rm-dijkstra", "dijkstra"])
def test_lattices_plan_on_surfaces_with_singular_points(run, surface, dropped, method):
    record = run_json(run, ["plan", "--surface", surface, *SINGULAR_PROBLEM, "--graph", "lattice", "--method", method])
    assert record["diagnostics"]["dropped_nodes"] == dropped
    assert math.isfinite(record["length"]) and record["length"] > math.hypot(8, 7)


def test_a_surface_singular_across_the_workspace_is_one_line_naming_the_node(run):
    status, out, err = run(["plan", "--surface", "1/(x-5)", *SINGULAR_PROBLEM, "--graph", "lattice"])
    line = assert_one_line_error(status, out, err)
    assert "non-finite value, inf, at (x, y) = (5, 0.3125), and at the lattice node next to it" in line


# Thin walls: the warning names --quadrature adaptive ---------------------------------------------

WALL_ARGS = [
    "plan",
    "--surface",
    "50*exp(-((x-5)/0.1)**2)*(1-exp(-((y-5)/0.5)**2))",
    "--bounds",
    "0,10,0,10",
    "--start",
    "1,1",
    "--goal",
    "9,1",
    "--samples",
    "500",
    "--seed",
    "0",
]


def test_a_misjudged_path_warns_naming_the_flag_and_adaptive_quadrature_fixes_it(run):
    status, out, err = run(WALL_ARGS)
    assert status == 0 and "graph cost      8.0000031154" in out
    assert "differ by 0.93 relative" in err and "use --quadrature adaptive to weigh each edge" in err
    status, out, err = run([*WALL_ARGS, "--quadrature", "adaptive"])
    assert status == 0 and "graph cost" not in err, err
    assert "surface-length weights (adaptive Gauss-Legendre, each edge to rtol 1e-08)" in out
    printed = {line[:18].strip(): line[18:].strip() for line in out.splitlines()[1:]}
    assert printed["surface length"] == printed["graph cost"]  # equal to the ten digits shown
    assert 11 < float(printed["surface length"]) < 12  # around the wall, through its gap


@pytest.mark.parametrize("value", ["adaptve", "2.5", "-3"])
def test_a_bad_quadrature_is_one_line_naming_the_flag(run, value):
    status, out, err = run([*WALL_ARGS, "--quadrature", value])
    line = assert_one_line_error(status, out, err)
    assert "--quadrature" in line and value in line


#: A plane rising at 30 degrees along x, climbed under a limit of 20 degrees: the shortest path zig-zags at the
#: limit, and its length (the rise over sin 20 degrees) is what --certify's climb bound gives.
STEEP = ["--surface", "0.5773502691896257*x", "--bounds", "0,10,-5,5", "--start", "0,0", "--method", "geodesic"]
STEEP_LENGTH = 10 * 0.5773502691896257 / math.sin(math.radians(20.0))
WALLS = Path(__file__).resolve().parents[1] / "docs" / "examples" / "walls.geojson"


def test_certify_prints_the_lower_bound_and_what_it_stands_on(run):
    status, out, err = run(["plan", *STEEP, "--goal", "10,0", "--max-slope", "20", "--certify"])
    assert status == 0, err
    line = next(line for line in out.splitlines() if line.startswith("  lower bound"))
    bound = float(line.split()[2].rstrip(":"))
    # The climb at the limit as the planner holds it (to SLOPE_TOLERANCE, 1e-9): 8.8e-10 below the closed form.
    assert STEEP_LENGTH * (1 - 1e-9) <= bound <= STEEP_LENGTH
    assert re.search(r"relative too long \(by the rise at the steepest slope allowed; \d+\.\d{3} s\)$", line), line
    assert float(re.search(r"at most (\S+) relative", line).group(1)) < 1e-9
    status, out, err = run(["plan", *STEEP, "--goal", "10,0", "--max-slope", "20", "--certify", "--json"])
    record = json.loads(out)
    assert record["length"] * (1 - 1e-9) <= record["certificate"]["lower_bound"] <= record["length"]
    assert record["certificate"]["leaves_out"] == "" and record["certificate"]["time_s"] >= 0
    # Round walls, the discs of the free surface: the line names what the bound leaves out.
    status, out, err = run(
        ["plan", "--scenario", "one-peak", "--method", "geodesic", "--certify", "--obstacles", str(WALLS)]
    )
    assert status == 0, err
    assert "(by geodesic discs, leaving out obstacles; " in out
    status, out, err = run(["plan", *STEEP, "--goal", "10,0", "--max-slope", "20", "--certify", "--json"])
    record = json.loads(out)
    assert record["length"] * (1 - 1e-9) <= record["certificate"]["lower_bound"] <= record["length"]
    assert record["certificate"]["leaves_out"] == "" and record["certificate"]["time_s"] >= 0


def test_the_certificates_line_says_what_it_stands_on_leaves_out_and_when_there_is_none():
    from rmdijkstra.cli.plan import _certificate_line
    from rmdijkstra.results.certificate import BY_DISCS, Certificate

    discs = Certificate(99.0, (49.5, 49.5), (128, 128), 0.1, 0.01, "", leaves_out="obstacles", by=BY_DISCS)
    assert _certificate_line(discs, 1.25, 100.0, "m") == (
        "  lower bound     99.0000000000 m: no path is shorter; this one is at most 1.00e-02 relative too long "
        "(by geodesic discs, leaving out obstacles; 1.250 s)"
    )
    none = Certificate(None, (0.0, 0.0), (0, 0), 0.0, 0.0, "the rays' integration failed")
    assert _certificate_line(none, 0.5, 100.0, None) == "  lower bound     none: the rays' integration failed"
    assert _certificate_line(None, 0.0, 100.0, None) == "  lower bound     not found: interrupted"


def test_certify_gives_every_goal_its_certificate_and_without_it_none_is_computed(run, monkeypatch):
    from rmdijkstra.results import result as result_module

    argv = ["plan", *STEEP, "--goal", "10,0", "--goal", "10,3", "--max-slope", "20", "--json"]
    status, out, err = run([*argv, "--certify"])
    assert status == 0, err
    routes = json.loads(out)["routes"]
    assert [route["certificate"]["by"] for route in routes] == ["the rise at the steepest slope allowed"] * 2
    assert all(route["certificate"]["lower_bound"] <= route["length"] for route in routes)
    monkeypatch.setattr(result_module, "certify_result", lambda result: pytest.fail("certified unasked"))
    status, out, err = run(argv)
    assert status == 0 and all("certificate" not in route for route in json.loads(out)["routes"])


def test_ctrl_c_while_certifying_keeps_the_routes_and_says_how_many_were_certified(run, monkeypatch, tmp_path):
    from rmdijkstra.results import result as result_module

    real, calls = result_module.certify_result, []

    def interrupted_second(result):
        calls.append(result)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(result)

    monkeypatch.setattr(result_module, "certify_result", interrupted_second)
    status, out, err = run(["plan", *STEEP, "--goal", "10,0", "--goal", "10,3", "--max-slope", "20", "--certify"])
    assert status == 130
    assert out.count("surface length") == 2 and out.count("  lower bound     16.88059") == 1
    assert out.count("  lower bound     not found: interrupted") == 1
    assert err.strip().splitlines()[-1] == (
        "rmdijkstra plan: interrupted; the routes are printed above, 1 of 2 with its --certify bound"
    )
    calls.clear()
    profile = tmp_path / "route.csv"
    status, out, err = run(["plan", *STEEP, "--goal", "10,0", "--max-slope", "20", "--certify", "--json"])
    assert status == 0 and json.loads(out)["certificate"] is not None  # one route: the first call, certified
    calls.clear()
    calls.append(None)  # the next call is the second: interrupted
    status, out, err = run(
        ["plan", *STEEP, "--goal", "10,0", "--max-slope", "20", "--certify", "--json", "--profile", str(profile)]
    )
    record = json.loads(out)
    assert status == 130 and record["interrupted"] is True and record["certificate"] is None
    assert record["length"] == pytest.approx(STEEP_LENGTH, rel=1e-10) and profile.exists()
    assert err.strip().splitlines()[-1] == (
        "rmdijkstra plan: interrupted; the routes are printed above and --profile written, 0 of 1 with its "
        "--certify bound"
    )
