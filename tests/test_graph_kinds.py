"""Graph kinds are data: one table entry (and its rules) per kind, read instead of tested by name."""

from __future__ import annotations

import dataclasses
import functools
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from rmdijkstra._validation import parameter_names
from rmdijkstra.costs import SurfaceLengthCost
from rmdijkstra.memory_booking import PlannerBudget
from rmdijkstra.methods.registry import GRAPH_OPTIONS
from rmdijkstra.roadmap import build_roadmap
from rmdijkstra.roadmap.budget import GRAPH_BYTES_PER_EDGE, estimated_edges, explicit_edges, roadmap_bytes
from rmdijkstra.roadmap.graphs import GRAPH_KINDS, GRAPHS, GraphKind, lattice_points
from rmdijkstra.roadmap.roadmap import ROADMAP_RULES, RoadmapRule
from support import TiltedPlane

ROOT = Path(__file__).resolve().parents[1]
#: The modules this table replaced the string tests of.
KIND_READERS = ("rmdijkstra.roadmap.roadmap", "rmdijkstra.roadmap.budget", "rmdijkstra.memory_booking")
SIZES = {"k": 12, "radius": 0.3, "resolution": 20, "stencil": 16, "area": 2.0}


@functools.cache
def _string_tests() -> tuple:
    """benchmarks/house.py's string tests on names in this tree's src: (module, line, names) each."""
    spec = importlib.util.spec_from_file_location("_house", ROOT / "benchmarks" / "house.py")
    assert spec is not None and spec.loader is not None
    house = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = house  # its dataclasses look their module up while they are made
    try:
        spec.loader.exec_module(house)
    finally:
        del sys.modules[spec.name]
    return tuple(house.measure(house.read_tree(str(ROOT / "src")))["tests"])


def test_every_graph_has_every_field():
    assert tuple(GRAPH_KINDS) == GRAPHS
    for name, kind in GRAPH_KINDS.items():
        assert isinstance(kind, GraphKind) and kind.name == name
        for f in dataclasses.fields(GraphKind):
            value = getattr(kind, f.name)
            assert value is not None or f.name == "cells_advice", (name, f.name)
        assert kind.options and all(isinstance(option, str) for option in kind.options)
        assert isinstance(kind.bytes_per_edge, int) and kind.bytes_per_edge > 0
        assert callable(kind.edges) and isinstance(kind.advice, str)


def test_every_graph_has_its_roadmap_rules():
    assert tuple(ROADMAP_RULES) == GRAPHS
    for rule in ROADMAP_RULES.values():
        assert isinstance(rule, RoadmapRule)
        assert callable(rule.build) and callable(rule.connect) and callable(rule.joined)


def test_the_registry_options_are_the_tables():
    assert {name: kind.options for name, kind in GRAPH_KINDS.items()} == GRAPH_OPTIONS


def test_bytes_per_edge_come_from_the_table_unchanged():
    assert GRAPH_BYTES_PER_EDGE == {"complete": 32, "knn": 27, "radius": 27, "lattice": 34}


def test_edge_bounds_are_each_kinds_closed_form():
    assert explicit_edges("complete", 10, **SIZES) == 12 * 11 // 2
    assert explicit_edges("knn", 10, **SIZES) == 10 * 12
    assert explicit_edges("lattice", 400, **SIZES) == 400 * 16 // 2
    expected = 100 * 100 * np.pi * 0.3 * 0.3 / (2 * 2.0)
    assert explicit_edges("radius", 100, **SIZES) == int(min(100 * 99 // 2, 2 * expected + 100))
    # Only the k-NN graph counts a share of its bound.
    assert estimated_edges("knn", 10, knn_share=0.5, **SIZES) == 60
    for graph in ("complete", "radius", "lattice"):
        assert estimated_edges(graph, 10, knn_share=0.5, **SIZES) == explicit_edges(graph, 10, **SIZES)


def test_only_the_complete_graph_is_searched_lazily_when_pruned():
    for graph in GRAPHS:
        pruned = roadmap_bytes(graph, 50, prune=True, quadrature=8, **SIZES)
        assert (pruned == roadmap_bytes(graph, 50, **SIZES)) == (graph != "complete")


def test_budget_advice_names_each_kinds_options():
    advice = PlannerBudget._budget_advice
    assert advice("complete") == ("use fewer samples, raise memory_budget, or graph 'knn' or 'radius' (sparse graphs)")
    assert advice("knn") == advice("radius") == "use fewer samples, a sparser graph, or raise memory_budget"
    assert advice("knn", True) == advice("knn")
    assert advice("lattice") == "use a lower resolution or raise memory_budget"
    with parameter_names({"cell_step": "--cell-step", "memory_budget": "--memory-budget"}):
        assert advice("lattice", True) == "use a larger --cell-step or raise --memory-budget"


def test_a_new_kind_is_one_table_entry(monkeypatch):
    kind = GraphKind("ring", ("k",), 10, lambda count, **_: count, advice="use fewer {samples}")
    monkeypatch.setitem(GRAPH_KINDS, "ring", kind)
    assert explicit_edges("ring", 7) == 7
    assert roadmap_bytes("ring", 7) == roadmap_bytes("radius", 7, radius=0.0) - 7 * (27 - 10)
    assert PlannerBudget._budget_advice("ring") == "use fewer samples"


def test_the_rules_join_query_points_as_before():
    cost = SurfaceLengthCost(TiltedPlane(0.0, 0.0), 16)
    bounds = (0.0, 1.0, 0.0, 1.0)
    grid = lattice_points(bounds, 3)
    lattice = build_roadmap(grid, "lattice", cost, resolution=3, stencil=8, bounds=bounds)
    complete = build_roadmap(grid, "complete", cost)
    points = np.array([[0.0, 0.0], [0.25, 0.25], [0.0, 0.0]])
    # A lattice joins query points only where they coincide; the complete graph joins every pair.
    assert [a.tolist() for a in lattice.joined(points[:1], points)] == [[0, 0], [0, 2]]
    assert [a.tolist() for a in complete.joined(points[:1], points)] == [[0, 0, 0], [0, 1, 2]]
    assert complete.connect(points[1:2]).node.tolist() == list(range(9))
    # Within the lattice's longest step (the diagonal, 0.5 sqrt 2 = 0.707), (0.25, 0.25) reaches the four
    # corners of its cell; the next nodes, at (0.25^2 + 0.75^2)^0.5 = 0.79, are out of reach.
    assert sorted(lattice.connect(points[1:2]).node.tolist()) == [0, 1, 3, 4]


@pytest.mark.parametrize("module", KIND_READERS)
def test_no_string_test_on_a_graph_name(module):
    assert [t for t in _string_tests() if t[0] == module] == []
