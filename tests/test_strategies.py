"""Methods as strategies: the registry is data, the planner's one dispatch maps an entry to its strategy.

A new method is one registry entry (an existing search and cost, or a new cost class), with no edit to
the planner or the command line; each strategy's ``describe`` gives the command line's lines, checked
here whole on small problems with closed-form lengths (the plane z = x, whose surface length from (0, 0)
to (2, 2) is |(2, 2, 2)| = 2 sqrt 3, and z = 2x under a 20 degree limit, climbed at the limit: 6 / sin 20).
"""

from __future__ import annotations

import contextlib
import inspect
import io
import json
import math
import re
from dataclasses import dataclass, replace

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra import planner as facade
from rmdijkstra import workspace
from rmdijkstra.cli.main import main
from rmdijkstra.costs import SegmentCost, plane_distance
from rmdijkstra.methods import METHOD_REGISTRY, METHODS
from rmdijkstra.methods.geodesic import GeodesicMethod
from rmdijkstra.methods.graph import GraphMethod
from rmdijkstra.methods.strategy import MethodStrategy

_PLANE = "plan --surface x --bounds 0,2,0,2 --start 0,0 --goal 2,2"
_LATTICE = "--graph lattice --resolution 3 --stencil 8"
_ROOT3, _ROOT2 = "3.4641016151", "2.8284271247"  # 2 sqrt 3 and 2 sqrt 2, as the summary prints them


def _plane_lines(method: str, nodes: str, length: str, cost: str, plane: str, vertices: int) -> list[str]:
    return [
        f"{method} on x: {nodes}",
        "  goal            (2, 2)",
        f"  surface length  {length}",
        f"  graph cost      {cost}",
        f"  plane length    {plane}",
        f"  vertices        {vertices}",
    ]


_SURFACE_WEIGHTS = "surface-length weights (Gauss-Legendre order 16)"
_LATTICE_LINE = "  graph           3 x 3 lattice, 8-neighbour stencil, 28 edges, "

# Each command's summary as a5b05fa printed it (its time line left out), every method and graph; a pattern
# stands for a line whose digits rounding decides.
SUMMARIES = {
    f"{_PLANE} --method rm-dijkstra {_LATTICE}": [
        *_plane_lines("rm-dijkstra", "9 lattice nodes", _ROOT3, _ROOT3, _ROOT2, 3),
        _LATTICE_LINE + _SURFACE_WEIGHTS,
    ],
    f"{_PLANE} --method rm-astar {_LATTICE}": [
        *_plane_lines("rm-astar", "9 lattice nodes", _ROOT3, _ROOT3, _ROOT2, 3),
        _LATTICE_LINE + _SURFACE_WEIGHTS,
    ],
    f"{_PLANE} --method dijkstra {_LATTICE}": [
        *_plane_lines("dijkstra", "9 lattice nodes", _ROOT3, _ROOT3, _ROOT2, 3),
        _LATTICE_LINE + "3-D chord weights",
    ],
    f"{_PLANE} --method astar {_LATTICE}": [
        *_plane_lines("astar", "9 lattice nodes", _ROOT3, _ROOT3, _ROOT2, 3),
        _LATTICE_LINE + "3-D chord weights",
    ],
    f"{_PLANE} --samples 20 --seed 1": [
        *_plane_lines("rm-dijkstra", "20 samples (seed 1)", _ROOT3, _ROOT3, _ROOT2, 2),
        f"  graph           complete (pruned), 71 of 231 edges weighed, {_SURFACE_WEIGHTS}",
    ],
    f"{_PLANE} --samples 20 --seed 1 --no-prune": [
        *_plane_lines("rm-dijkstra", "20 samples (seed 1)", _ROOT3, _ROOT3, _ROOT2, 2),
        f"  graph           complete, 231 edges, {_SURFACE_WEIGHTS}",
    ],
    f"{_PLANE} --samples 20 --seed 1 --graph knn": [
        *_plane_lines("rm-dijkstra", "20 samples (seed 1)", "3.5018763273", "3.5018763273", "2.8621351262", 3),
        f"  graph           13-nearest neighbours, 176 edges, {_SURFACE_WEIGHTS}",
    ],
    f"{_PLANE} --samples 20 --seed 1 --graph radius --method astar": [
        *_plane_lines("astar", "20 samples (seed 1)", "3.5072105959", "3.5072105959", "2.8693914676", 4),
        "  graph           radius 1.14, 126 edges, 3-D chord weights",
    ],
    f"{_PLANE} --method geodesic": [
        *_plane_lines("geodesic", "625 lattice nodes", _ROOT3, "3.5485473885", _ROOT2, 257),
        "  graph           25 x 25 lattice, 16-neighbour stencil, 4,576 edges, surface-length weights "
        "(Gauss-Legendre order 8)",
        # The degree a straight line is refined at is whichever the coefficients' tail falls below rounding at,
        # which the CPU's rounding decides (12 where numpy's AVX2 kernels run, 18 under AVX-512): any degree.
        re.compile(
            r"  refined as      20 element\(s\) of degree \d+, relative error estimate 1\.8e-15, 4 corridor\(s\) tried"
        ),
    ],
    "plan --surface 2*x --bounds 0,10,0,10 --start 1,5 --goal 4,5 --method geodesic --max-slope 20 --resolution 9": [
        "geodesic on 2*x: 289 lattice nodes",
        "  goal            (4, 5)",
        "  surface length  17.5428264010",
        "  graph cost      17.5428264010",
        "  plane length    16.4848645167",
        "  vertices        481",
        "  graph           17 x 17 lattice, 32-neighbour stencil, switchback-length weights (Gauss-Legendre order 8)",
        "  refined as      switchback polyline, 480 legs at the limit, relative error estimate 3.8e-15",
        "  slope limit     up 20, down 20 deg (binding); steepest climb 20.0000 deg, descent 0.0000 deg",
    ],
}


def _run(command: str) -> str:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(command.split()) == 0
    return out.getvalue()


@pytest.mark.parametrize("command", list(SUMMARIES))
def test_every_methods_describe_gives_the_summary_it_gave(command):
    lines = _run(command).splitlines()
    assert lines[-1].startswith("  time            ")
    expected = SUMMARIES[command]
    assert len(lines) - 1 == len(expected)
    for line, want in zip(lines, expected):
        assert want.fullmatch(line) if isinstance(want, re.Pattern) else line == want


def test_the_closed_forms_behind_the_summaries():
    assert f"{2 * math.sqrt(3):.10f}" == _ROOT3 and f"{2 * math.sqrt(2):.10f}" == _ROOT2
    assert f"{6 / math.sin(math.radians(20)):.10f}" == "17.5428264010"  # dz / sin(limit): the climb at the limit


def test_describe_is_the_strategys_own():
    result = rmdijkstra.plan("x", (0, 0), (2, 2), bounds=(0, 2, 0, 2), graph="lattice", resolution=3, stencil=8)
    nodes, lines = facade.describe(result)
    assert (nodes, lines) == (GraphMethod().nodes_text(result), GraphMethod().describe(result, None))
    assert nodes == "9 lattice nodes" and lines == [_LATTICE_LINE + _SURFACE_WEIGHTS]
    assert result.length == pytest.approx(2 * math.sqrt(3), rel=1e-15)


def test_every_registered_method_has_a_strategy_and_the_dispatch_is_by_the_entry():
    for name in METHODS:
        strategy = facade.strategy_for(name)
        assert isinstance(strategy, MethodStrategy)
        assert isinstance(strategy, GeodesicMethod if METHOD_REGISTRY[name].strategy == "geodesic" else GraphMethod)
    assert facade.field_methods() == ("rm-dijkstra", "rm-astar", "dijkstra", "astar")


def test_a_new_method_made_of_an_existing_search_and_cost_is_one_registry_entry(monkeypatch):
    monkeypatch.setitem(
        METHOD_REGISTRY,
        "chord-copy",
        replace(METHOD_REGISTRY["dijkstra"], name="chord-copy", summary="dijkstra, again"),
    )
    s = rmdijkstra.scenario("one-peak")
    given = dict(bounds=s.bounds, graph="knn", samples=300, rng=3)
    copy = rmdijkstra.plan(s.surface, s.start, s.goal, method="chord-copy", **given)
    original = rmdijkstra.plan(s.surface, s.start, s.goal, method="dijkstra", **given)
    assert copy.method == "chord-copy" and copy.length == original.length == 15.351924928709881
    assert copy.graph_cost == original.graph_cost
    np.testing.assert_array_equal(copy.vertices, original.vertices)
    assert facade.describe(copy)[1] == facade.describe(original)[1]


@dataclass(frozen=True, eq=False)
class _PlaneCost(SegmentCost):
    """A toy cost: the plane length of a segment, blind to the terrain."""

    surface: object
    obstacles: object = None
    slope_limit: object = None
    name = "plane length"

    def _weigh(self, a, b, finite):
        return plane_distance(a, b)


def _plane_cost(surface, quadrature, obstacles, slope_limit):
    return _PlaneCost(surface, obstacles, slope_limit)


def test_a_new_cost_is_a_cost_class_and_a_registry_entry(monkeypatch):
    for search in ("dijkstra", "astar"):
        entry = replace(
            METHOD_REGISTRY["dijkstra"],
            name=f"plane-{search}",
            search=search,
            cost="plane length",
            weigh_with=_plane_cost,
        )
        monkeypatch.setitem(METHOD_REGISTRY, entry.name, entry)
    # On the 3 x 3 lattice the plane cost's best path is the diagonal: two steps of sqrt 2, the plane z = x's
    # surface length 2 sqrt 3 along it.
    result = rmdijkstra.plan(
        "x", (0, 0), (2, 2), bounds=(0, 2, 0, 2), method="plane-dijkstra", graph="lattice", resolution=3, stencil=8
    )
    assert result.graph_cost == 2 * math.sqrt(2) and result.length == pytest.approx(2 * math.sqrt(3), rel=1e-15)
    np.testing.assert_array_equal(result.vertices, [[0, 0], [1, 1], [2, 2]])
    assert facade.describe(result) == ("9 lattice nodes", [_LATTICE_LINE + "plane length weights"])
    # Dijkstra and A* (its heuristic checked against the new weights) agree on a bumpy surface.
    bumpy = dict(bounds=(0, 10, 0, 10), graph="lattice", resolution=15, stencil=16)
    peak = "3 * exp(-((x - 5)**2 + (y - 5)**2) / 4)"
    dijkstra = rmdijkstra.plan(peak, (0, 0), (10, 10), method="plane-dijkstra", **bumpy)
    astar = rmdijkstra.plan(peak, (0, 0), (10, 10), method="plane-astar", **bumpy)
    assert dijkstra.graph_cost == pytest.approx(10 * math.sqrt(2), rel=1e-14)  # the plane's straight diagonal
    assert astar.graph_cost == pytest.approx(dijkstra.graph_cost, rel=1e-14)
    assert astar.diagnostics["heuristic"] in ("chord", "plane")


def test_the_field_command_takes_every_method_planner_distances_takes():
    common = "field --surface x --bounds 0,2,0,2 --source 0,0 --target 2,2 --target 1,2 --graph lattice --resolution 3"
    records = {
        method: json.loads(_run(f"{common} --method {method} --json"))
        for method in ("dijkstra", "astar", "rm-dijkstra", "rm-astar")
    }
    planner = rmdijkstra.Planner("x", bounds=(0, 2, 0, 2), method="astar", graph="lattice", resolution=3)
    field = planner.distances((0, 0), targets=[(2, 2), (1, 2)])
    # A field is one Dijkstra search whatever the query's search: A*'s field is Dijkstra's, float for float.
    for method, record in records.items():
        distances = [t["distance"] for t in record["targets"]]  # chords exact, quadrature to rounding
        assert distances == pytest.approx([2 * math.sqrt(3), math.sqrt(6)], rel=1e-15, abs=0), method
    assert records["astar"]["values"] == records["dijkstra"]["values"] == field.values.tolist()
    assert records["astar"]["method"] == "astar"
    with pytest.raises(rmdijkstra.InvalidValueError, match="distances\\(\\) needs a graph method"):
        rmdijkstra.Planner("x", bounds=(0, 2, 0, 2), method="geodesic").distances((0, 0))


def test_plan_is_planners_query_with_planners_keywords():
    parameters = inspect.signature(rmdijkstra.plan).parameters
    keywords = [
        name
        for name, p in inspect.signature(rmdijkstra.Planner).parameters.items()
        if p.kind is inspect.Parameter.KEYWORD_ONLY
    ]
    assert list(parameters) == ["surface", "start", "goal", *keywords]
    with pytest.raises(TypeError, match="plan\\(\\) got an unexpected keyword argument 'sample'"):
        rmdijkstra.plan("x", (0, 0), (2, 2), bounds=(0, 2, 0, 2), sample=3)
    given = dict(bounds=(0, 2, 0, 2), graph="lattice", resolution=5)
    assert (
        rmdijkstra.plan("x", (0, 0), (2, 1), **given).length
        == rmdijkstra.Planner("x", **given).query((0, 0), (2, 1)).length
    )


def test_end_points_are_checked_by_the_workspace_the_planner_and_the_command_line_share():
    for name in ("plane_bounds", "plane_point", "plane_points", "plane_obstacles", "check_outside"):
        assert getattr(facade, name) is getattr(workspace, name)  # the old import path, the same function
    with pytest.raises(rmdijkstra.InvalidValueError, match=r"^start \(3\.0, 0\.0\) is outside the bounds"):
        workspace.end_point(rmdijkstra.as_surface("x"), (0, 2, 0, 2), None, (3, 0), "start")
    point = workspace.end_point(rmdijkstra.as_surface("x"), (0, 2, 0, 2), None, (1, 2), "goal")
    np.testing.assert_array_equal(point, [1.0, 2.0])
