"""A direction-dependent cost on the cost interface, searched by every search on lattice, k-nearest and complete graphs.

The toy cost charges a segment its plane length plus ``c`` times what it climbs, ``|d| (1 + c max(0, climb
rate))`` = ``|d| + c max(0, dz)``: on the tilted plane ``z = s x`` a climb costs more than the descent back,
so ``weigh(a, b) != weigh(b, a)``. The references weigh edges with that closed form in plain Python (never with
the cost object) and search by enumerating every simple path, or by scipy's csgraph on a dense matrix built
here; the answers are exact up to the summation order of a path's weights.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra as csgraph_dijkstra

from rmdijkstra import ExpressionSurface
from rmdijkstra.costs import SegmentCost, SwitchbackCost, plane_distance
from rmdijkstra.limits import SlopeLimit
from rmdijkstra.roadmap import build_roadmap, lattice_points
from rmdijkstra.roadmap.graphs import knn_pairs
from rmdijkstra.search import CompleteWeigher, astar, dijkstra, dijkstra_both_ways, shortest_on_complete
from rmdijkstra.surfaces.protocol import evaluate_height

# Summation order of a path's weights: the search's and the reference's may differ in the last bits.
_SUM_ROUNDING = 1e-12
_BOUNDS = (0.0, 2.0, 0.0, 2.0)
# The 8-neighbour stencil's steps, each way.
_STEPS = [(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (dx, dy) != (0, 0)]


@dataclass(frozen=True, eq=False)
class ClimbCost(SegmentCost):
    """Plane length plus ``penalty`` times the height climbed: a direction-dependent cost (asymmetric)."""

    surface: object
    penalty: float
    obstacles: object = None
    slope_limit: object = None
    name = "climb"
    asymmetric = True

    def _rise(self, a, b, finite):
        za = evaluate_height(self.surface, a[:, 0], a[:, 1], finite=finite)
        zb = evaluate_height(self.surface, b[:, 0], b[:, 1], finite=finite)
        return zb - za

    def _weigh_both(self, a, b, finite):
        plane, rise = plane_distance(a, b), self._rise(a, b, finite)
        return plane + self.penalty * np.maximum(rise, 0.0), plane + self.penalty * np.maximum(-rise, 0.0)

    def _weigh(self, a, b, finite):
        return self._weigh_both(a, b, finite)[0]


@dataclass(frozen=True, eq=False)
class SymmetricClimbCost(ClimbCost):
    """Plane length plus ``penalty`` times the height climbed or descended: the same both ways."""

    asymmetric = False

    def _weigh(self, a, b, finite):
        return plane_distance(a, b) + self.penalty * np.abs(self._rise(a, b, finite))

    def _weigh_both(self, a, b, finite):
        weights = self._weigh(a, b, finite)
        return weights, weights


def _plane(slope: float) -> ExpressionSurface:
    return ExpressionSurface(f"{slope!r}*x")


def _toy_weight(p, q, slope: float, penalty: float, symmetric: bool = False) -> float:
    """The toy cost of the segment p -> q on z = slope x, in closed form."""
    rise = slope * (q[0] - p[0])
    climbed = abs(rise) if symmetric else max(rise, 0.0)
    return math.hypot(q[0] - p[0], q[1] - p[1]) + penalty * climbed


def _lattice(cost):
    nodes = lattice_points(_BOUNDS, 3)
    return nodes, build_roadmap(nodes, "lattice", cost, resolution=3, stencil=8, bounds=_BOUNDS)


def _brute_force(nodes, slope, penalty, source, target, symmetric=False) -> float:
    """The least toy cost over every simple path of the 3x3 8-neighbour lattice (grid ids iy * 3 + ix)."""
    neighbours = {
        v: [3 * (v // 3 + dy) + v % 3 + dx for dx, dy in _STEPS if 0 <= v % 3 + dx < 3 and 0 <= v // 3 + dy < 3]
        for v in range(9)
    }
    best = math.inf

    def walk(v, cost, seen):
        nonlocal best
        if v == target:
            best = min(best, cost)
            return
        for w in neighbours[v]:
            if w not in seen:
                walk(w, cost + _toy_weight(nodes[v], nodes[w], slope, penalty, symmetric), seen | {w})

    walk(source, 0.0, {source})
    return best


def test_the_toy_cost_weighs_a_climb_more_than_its_descent():
    cost = ClimbCost(_plane(0.5), penalty=3.0)
    a, b = np.array([[0.0, 0.0]]), np.array([[2.0, 0.0]])
    assert cost.directed
    assert cost.weigh(a, b)[0] == pytest.approx(2.0 + 3.0 * 1.0, rel=_SUM_ROUNDING)
    assert cost.weigh(b, a)[0] == pytest.approx(2.0, rel=_SUM_ROUNDING)
    there, back = cost.weigh_both(a, b)
    assert (there[0], back[0]) == (cost.weigh(a, b)[0], cost.weigh(b, a)[0])


def test_the_lattice_stores_both_directions_of_a_directed_cost():
    nodes, roadmap = _lattice(ClimbCost(_plane(0.5), penalty=3.0))
    graph = roadmap.adjacency.toarray()
    for i, j in zip(*np.nonzero(graph)):  # every stored edge, each way, against the closed form
        assert graph[i, j] == pytest.approx(_toy_weight(nodes[i], nodes[j], 0.5, 3.0), rel=_SUM_ROUNDING)
    assert graph[0, 1] != graph[1, 0]  # (0, 0) -> (1, 0) climbs; back it descends
    assert np.count_nonzero(graph) == 2 * 20  # the 3x3 8-neighbour lattice's 20 edges, both ways


def test_start_to_goal_and_goal_to_start_cost_what_the_climb_says():
    """Across z = x from (0, 0) to (2, 2): the diagonal, climbing 2 one way and descending it the other."""
    nodes, roadmap = _lattice(ClimbCost(_plane(1.0), penalty=3.0))
    graph = roadmap.adjacency
    forward, path = dijkstra(graph, 0, 8)
    backward, back_path = dijkstra(graph, 8, 0)
    assert forward == pytest.approx(2 * math.sqrt(2) + 3.0 * 2.0, rel=_SUM_ROUNDING)
    assert backward == pytest.approx(2 * math.sqrt(2), rel=_SUM_ROUNDING)
    assert path.tolist() == [0, 4, 8] and back_path.tolist() == [8, 4, 0]
    assert forward == pytest.approx(_brute_force(nodes, 1.0, 3.0, 0, 8), rel=_SUM_ROUNDING)
    assert backward == pytest.approx(_brute_force(nodes, 1.0, 3.0, 8, 0), rel=_SUM_ROUNDING)


def test_query_points_join_a_directed_roadmap_each_way():
    """A start and goal off the grid: their connections are weighed each way, and the direct edge too."""
    nodes, roadmap = _lattice(ClimbCost(_plane(1.0), penalty=3.0))
    start, goal = np.array([0.25, 1.0]), np.array([1.75, 1.0])
    graph = roadmap.with_ends(start, goal).toarray()
    everything = np.vstack([nodes, start, goal])
    for i, j in zip(*np.nonzero(graph)):
        assert graph[i, j] == pytest.approx(_toy_weight(everything[i], everything[j], 1.0, 3.0), rel=_SUM_ROUNDING)
    # The direct edge, straight along x: 1.5 climbed 1.5 one way, descended the other.
    assert graph[9, 10] == pytest.approx(1.5 + 3.0 * 1.5, rel=_SUM_ROUNDING)
    assert graph[10, 9] == pytest.approx(1.5, rel=_SUM_ROUNDING)
    assert dijkstra(sp.csr_array(graph), 10, 9)[0] == pytest.approx(1.5, rel=_SUM_ROUNDING)


def test_both_ways_searches_costs_to_the_goal_on_a_directed_graph():
    """dijkstra_both_ways' second row is the cost *to* the goal: each node's own search, brute force."""
    _, roadmap = _lattice(ClimbCost(_plane(0.5), penalty=2.0))
    graph = roadmap.adjacency
    dist, predecessors = dijkstra_both_ways(graph, 0, 8, directed=True)
    for v in range(9):
        assert dist[0, v] == pytest.approx(dijkstra(graph, 0, v)[0], rel=_SUM_ROUNDING)
        assert dist[1, v] == pytest.approx(dijkstra(graph, v, 8)[0], rel=_SUM_ROUNDING)
    # The tree to the goal: following successors from node 6 ((0, 2)) reaches the goal at its cost.
    successors, node, walked = predecessors[1], 6, 0.0
    dense = graph.toarray()
    while node != 8:
        walked, node = walked + dense[node, successors[node]], int(successors[node])
    assert walked == pytest.approx(dist[1, 6], rel=_SUM_ROUNDING)
    # Searched one way only, the second row would be the cost *from* the goal, which differs here.
    undirected, _ = dijkstra_both_ways(graph, 0, 8, directed=False)
    assert not np.allclose(undirected[1], dist[1])


def _dense_toy(points, slope, penalty, pairs=None):
    """The dense (N, N) matrix of toy weights, every ordered pair (or those of ``pairs`` (i, j), both ways)."""
    n = len(points)
    dense = np.zeros((n, n))
    if pairs is None:
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    for i, j in pairs:
        dense[i, j] = _toy_weight(points[i], points[j], slope, penalty)
        dense[j, i] = _toy_weight(points[j], points[i], slope, penalty)
    return dense


def test_a_knn_roadmap_searched_as_directed_matches_csgraph_on_a_dense_matrix():
    points = np.random.default_rng(3).uniform(0.0, 2.0, (40, 2))
    cost = ClimbCost(_plane(0.8), penalty=2.5)
    roadmap = build_roadmap(points, "knn", cost, k=6)
    rows, cols = roadmap.adjacency.nonzero()
    dense = _dense_toy(points, 0.8, 2.5, [(i, j) for i, j in zip(rows, cols) if i < j])
    reference = csgraph_dijkstra(dense, directed=True, indices=[0, 1])
    forward, path = dijkstra(roadmap.adjacency, 0, 1)
    backward, _ = dijkstra(roadmap.adjacency, 1, 0)
    assert forward == pytest.approx(reference[0, 1], rel=_SUM_ROUNDING)
    assert backward == pytest.approx(reference[1, 0], rel=_SUM_ROUNDING)
    assert forward != pytest.approx(backward, rel=1e-3)  # the climb's direction shows
    assert sum(dense[u, v] for u, v in itertools.pairwise(path)) == pytest.approx(forward, rel=_SUM_ROUNDING)
    # A* with the plane distance (the cost is never below it) finds the same cost, both ways.
    for source, target, expected in ((0, 1, forward), (1, 0, backward)):
        heuristic = cost.lower_bound(points, points[target])
        assert astar(roadmap.adjacency, source, target, heuristic)[0] == pytest.approx(expected, rel=_SUM_ROUNDING)


def test_the_lazy_complete_graph_search_takes_a_directed_cost():
    """The implicit complete graph's pruned A* against csgraph on the explicit complete graph, both ways."""
    points = np.random.default_rng(5).uniform(0.0, 2.0, (30, 2))
    cost = ClimbCost(_plane(1.5), penalty=4.0)
    reference = csgraph_dijkstra(_dense_toy(points, 1.5, 4.0), directed=True, indices=[0, 1])
    for source, target in ((0, 1), (1, 0)):
        found, path, _ = shortest_on_complete(CompleteWeigher(points, cost), source, target, knn_pairs)
        assert found == pytest.approx(reference[source, target], rel=_SUM_ROUNDING)
        assert path[0] == source and path[-1] == target
    assert reference[0, 1] != pytest.approx(reference[1, 0], rel=1e-3)


@settings(max_examples=25, deadline=None)
@given(slope=st.floats(-2.0, 2.0), penalty=st.floats(0.0, 5.0), ends=st.permutations(range(9)))
def test_the_directed_search_is_never_worse_than_any_lattice_path(slope, penalty, ends):
    """On the 3x3 lattice the search's cost is the least over every simple path (it is one of them)."""
    source, target = ends[0], ends[1]
    nodes, roadmap = _lattice(ClimbCost(_plane(slope), penalty=penalty))
    found, path = dijkstra(roadmap.adjacency, source, target)
    best = _brute_force(nodes, slope, penalty, source, target)
    assert found == pytest.approx(best, rel=_SUM_ROUNDING, abs=_SUM_ROUNDING)
    walked = sum(_toy_weight(nodes[u], nodes[v], slope, penalty) for u, v in itertools.pairwise(path))
    assert walked == pytest.approx(found, rel=_SUM_ROUNDING, abs=_SUM_ROUNDING)


@settings(max_examples=25, deadline=None)
@given(slope=st.floats(-2.0, 2.0), penalty=st.floats(0.0, 5.0), ends=st.permutations(range(9)))
def test_a_symmetric_cost_costs_the_same_both_ways(slope, penalty, ends):
    source, target = ends[0], ends[1]
    nodes, roadmap = _lattice(SymmetricClimbCost(_plane(slope), penalty=penalty))
    assert not roadmap.cost.directed
    there, back = dijkstra(roadmap.adjacency, source, target)[0], dijkstra(roadmap.adjacency, target, source)[0]
    assert there == pytest.approx(back, rel=_SUM_ROUNDING, abs=_SUM_ROUNDING)
    assert there == pytest.approx(
        _brute_force(nodes, slope, penalty, source, target, symmetric=True), rel=_SUM_ROUNDING, abs=_SUM_ROUNDING
    )


def test_the_switchback_cost_is_a_directed_cost_in_closed_form_on_a_plane():
    """On z = x/2 under 10 degrees up and 20 down: F = max(surface length, rise / sin(limit)) each way."""
    cost = SwitchbackCost(_plane(0.5), SlopeLimit(uphill=10.0, downhill=20.0, step=math.nan))
    assert cost.directed
    a, b = np.array([[0.0, 0.0], [0.0, 0.0]]), np.array([[2.0, 0.0], [0.0, 2.0]])
    there, back = cost.weigh_both(a, b)
    climb, surface_length = 1.0, 2.0 * math.hypot(1.0, 0.5)
    assert there[0] == pytest.approx(climb / math.sin(math.radians(10.0)), rel=_SUM_ROUNDING)
    assert back[0] == pytest.approx(max(surface_length, climb / math.sin(math.radians(20.0))), rel=_SUM_ROUNDING)
    assert there[1] == back[1] == pytest.approx(2.0, rel=_SUM_ROUNDING)  # along the contour: level both ways
    _, roadmap = _lattice(cost)
    dense = roadmap.adjacency.toarray()
    assert dense[0, 2] == 0.0 and dense[0, 1] == pytest.approx(0.5 / math.sin(math.radians(10.0)), rel=_SUM_ROUNDING)
    assert dense[1, 0] == pytest.approx(
        max(math.hypot(1.0, 0.5), 0.5 / math.sin(math.radians(20.0))), rel=_SUM_ROUNDING
    )
