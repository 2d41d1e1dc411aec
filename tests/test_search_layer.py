"""The search layer: the only place that runs a shortest-path search, and the only one that knows csgraph's -9999.

Exact answers on graphs small enough to read, and the layering read from the source with ``ast``.
"""

from __future__ import annotations

import ast
import functools
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

import rmdijkstra
from _shared_tail import parsed
from rmdijkstra.search import NO_NODE, dijkstra, dijkstra_all, dijkstra_both_ways, dijkstra_from
from rmdijkstra.search.dijkstra import path_from_predecessors

_PACKAGE = Path(rmdijkstra.__file__).parent
# csgraph's shortest-path routines: called from search/ only.
_SEARCHES = {"dijkstra", "shortest_path", "bellman_ford", "johnson", "floyd_warshall", "yen"}
# csgraph's "no node".
_CSGRAPH_SENTINEL = 9999
# Modules outside search/ that still translate csgraph's sentinel themselves, pending their owner's change:
# planner.py's distances() (the facade's); empty this once it reads search's -1.
_PENDING_SENTINEL: set[str] = set()  # nothing outside search/ knows the sentinel


def _chain() -> sp.csr_array:
    """0 -> 1 (weight 1), 1 -> 2 (weight 2), 2 -> 1 (weight 5), and node 3 on its own: directed."""
    dense = np.zeros((4, 4))
    dense[0, 1], dense[1, 2], dense[2, 1] = 1.0, 2.0, 5.0
    return sp.csr_array(dense)


def test_dijkstra_all_says_no_node_with_minus_one():
    dist, predecessors, nearest = dijkstra_all(_chain(), [0])
    np.testing.assert_array_equal(dist, [0.0, 1.0, 3.0, np.inf])
    np.testing.assert_array_equal(predecessors, [NO_NODE, 0, 1, NO_NODE])
    np.testing.assert_array_equal(nearest, [0, 0, 0, NO_NODE])
    assert NO_NODE == -1


def test_dijkstra_all_takes_the_nearest_of_several_sources_along_directed_edges():
    dist, predecessors, nearest = dijkstra_all(_chain(), [0, 2])
    np.testing.assert_array_equal(dist, [0.0, 1.0, 0.0, np.inf])
    np.testing.assert_array_equal(predecessors, [NO_NODE, 0, NO_NODE, NO_NODE])
    np.testing.assert_array_equal(nearest, [0, 0, 2, NO_NODE])


def test_dijkstra_from_keeps_one_row_per_source():
    dist, predecessors = dijkstra_from(_chain(), [0, 2])
    np.testing.assert_array_equal(dist, [[0.0, 1.0, 3.0, np.inf], [np.inf, 5.0, 0.0, np.inf]])
    np.testing.assert_array_equal(predecessors, [[NO_NODE, 0, 1, NO_NODE], [NO_NODE, 2, NO_NODE, NO_NODE]])
    assert path_from_predecessors(predecessors[0], 0, 2).tolist() == [0, 1, 2]


def test_both_ways_on_a_directed_graph_is_the_cost_to_the_target():
    """Row 1 is each node's cost to node 2: 3 from node 0 (0 -> 1 -> 2), 2 from node 1, none from node 3."""
    dist, predecessors = dijkstra_both_ways(_chain(), 0, 2, directed=True)
    np.testing.assert_array_equal(dist, [[0.0, 1.0, 3.0, np.inf], [3.0, 2.0, 0.0, np.inf]])
    # Row 1's tree points towards the target: node 0's successor is 1, node 1's is 2.
    np.testing.assert_array_equal(predecessors[1], [1, 2, NO_NODE, NO_NODE])
    via = path_from_predecessors(predecessors[1], 2, 0)[::-1]
    assert via.tolist() == [0, 1, 2]
    # One search of the graph as given would give the costs *from* node 2 instead.
    one_way, _ = dijkstra_both_ways(_chain(), 0, 2, directed=False)
    np.testing.assert_array_equal(one_way[1], [np.inf, 5.0, 0.0, np.inf])


def test_both_ways_on_a_symmetric_graph_is_one_search_from_both_ends():
    dense = np.zeros((3, 3))
    dense[0, 1] = dense[1, 0] = 1.5
    dense[1, 2] = dense[2, 1] = 2.5
    graph = sp.csr_array(dense)
    for directed in (False, True):
        dist, _ = dijkstra_both_ways(graph, 0, 2, directed=directed)
        np.testing.assert_array_equal(dist, [[0.0, 1.5, 4.0], [4.0, 2.5, 0.0]])


def test_dijkstra_one_to_one_on_directed_edges():
    assert dijkstra(_chain(), 0, 2)[0] == 3.0
    assert dijkstra(_chain(), 2, 1)[0] == 5.0
    cost, path = dijkstra(_chain(), 2, 0)  # no edge into node 0
    assert math.isinf(cost) and path is None


@functools.cache
def _modules() -> tuple[tuple[Path, tuple[ast.AST, ...]], ...]:
    """(path in the package, every node of its tree) of each source file: parsed and walked once a session."""
    return tuple(
        (path.relative_to(_PACKAGE), tuple(ast.walk(parsed(path.resolve())))) for path in sorted(_PACKAGE.rglob("*.py"))
    )


def _imported_names(nodes):
    """(module, name) of every ``from module import name`` among the nodes, function-level imports included."""
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.module:
            for alias in node.names:
                yield node.module, alias.name
        elif isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, ""


def test_only_search_imports_csgraphs_shortest_path_routines():
    offenders = sorted(
        str(relative)
        for relative, nodes in _modules()
        if relative.parts[0] != "search"
        for module, name in _imported_names(nodes)
        if module.startswith("scipy.sparse.csgraph") and (name in _SEARCHES or name in ("", "*"))
    )
    assert offenders == []


def test_only_search_knows_csgraphs_sentinel():
    def has_sentinel(nodes):
        return any(
            isinstance(node, ast.UnaryOp)
            and isinstance(node.op, ast.USub)
            and isinstance(node.operand, ast.Constant)
            and node.operand.value == _CSGRAPH_SENTINEL
            for node in nodes
        )

    holding = {str(relative) for relative, nodes in _modules() if has_sentinel(nodes)}
    assert "search/dijkstra.py" in holding  # the test sees it where it is
    assert holding - {"search/dijkstra.py"} <= _PENDING_SENTINEL


@pytest.mark.parametrize("forbidden", ["methods", "planner"])
def test_no_geodesic_module_imports_the_registry_or_the_planner(forbidden):
    offenders = []
    for relative, nodes in _modules():
        if relative.parts[0] != "geodesic":
            continue
        for node in nodes:
            if isinstance(node, ast.ImportFrom) and node.level and (node.module or "").split(".")[0] == forbidden:
                offenders.append(str(relative))
            if isinstance(node, ast.ImportFrom) and (node.module or "") == f"rmdijkstra.{forbidden}":
                offenders.append(str(relative))
    assert offenders == []
