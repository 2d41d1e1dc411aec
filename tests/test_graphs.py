"""Graphs that scale (k-nearest, radius, lattice), samplers, and RM weights searched by A*."""

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra import NoPathError, plan, scenario
from rmdijkstra.costs import SurfaceLengthCost
from rmdijkstra.roadmap import build_roadmap
from rmdijkstra.roadmap.graphs import knn_pairs, lattice_pairs, lattice_points, prm_k, prm_radius, radius_pairs
from support import DuckPeak, TiltedPlane, tilted_length

BOUNDS = (-1.0, 11.0, -1.0, 11.0)


def test_knn_pairs_by_hand():
    nodes = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [7.0, 0.0]])
    i, j = knn_pairs(nodes, 1)
    # nearest: 0->1, 1->0, 2->1, 3->2
    assert list(zip(i.tolist(), j.tolist())) == [(0, 1), (1, 2), (2, 3)]


def test_radius_pairs_by_hand():
    nodes = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [3.5, 0.0]])
    i, j = radius_pairs(nodes, 1.0)
    assert list(zip(i.tolist(), j.tolist())) == [(0, 1), (2, 3)]


def test_prm_radius_by_hand():
    # gamma = 1.1 * 2 sqrt(1.5) sqrt(144 / pi) = 18.2418..., sqrt(ln 502 / 502) = 0.111302...: 2.0303.
    assert prm_radius(502, 144.0) == pytest.approx(2.03034, abs=1e-5)
    # The radius scales with the workspace's side: four times the area, twice the radius.
    assert prm_radius(502, 4 * 144.0) == pytest.approx(2 * prm_radius(502, 144.0), rel=1e-15)


def test_prm_k_by_hand():
    # ceil(1.5 e ln 502) = ceil(25.36) = 26; never more than N - 1.
    assert prm_k(502) == 26 and prm_k(3) == 2 and prm_k(1) == 0


@pytest.mark.parametrize("stencil, degree", [(8, 8), (16, 16), (32, 32)])
def test_lattice_interior_degree_is_the_stencil(stencil, degree):
    r = 9
    i, j = lattice_pairs(r, stencil)
    counts = np.bincount(np.r_[i, j], minlength=r * r)
    assert counts[4 * r + 4] == degree  # grid node (4, 4): every step of the stencil stays inside
    assert counts[0] == {8: 3, 16: 5, 32: 9}[stencil]  # a corner keeps the steps into the first quadrant


def _lattice_roadmap(stencil):
    bounds = (0, 8, 0, 8)
    cost = SurfaceLengthCost(TiltedPlane(0.0, 0.0), 16)
    return build_roadmap(lattice_points(bounds, 9), "lattice", cost, resolution=9, stencil=stencil, bounds=bounds)


def test_lattice_joins_start_and_goal_off_the_grid():
    roadmap = _lattice_roadmap(8)
    connections = roadmap.connect(np.array([[0.5, 0.5], [7.5, 7.2]]))
    # The four corners of the start's cell: grid ids 0, 1, 9, 10.
    assert set(connections.node[connections.point == 0].tolist()) == {0, 1, 9, 10}
    # The goal joins every grid node within the 8-stencil's longest step, sqrt(2) cells: 6 of them.
    grid = roadmap.nodes
    near = np.flatnonzero(np.hypot(*(grid - [7.5, 7.2]).T) <= np.sqrt(2))
    assert set(connections.node[connections.point == 1].tolist()) == set(near.tolist()) and len(near) == 6
    # A query's edges are weighed like the roadmap's: on flat ground, the plane distance.
    np.testing.assert_allclose(
        connections.weight,
        np.hypot(*(grid[connections.node] - np.array([[0.5, 0.5], [7.5, 7.2]])[connections.point]).T),
        rtol=1e-14,
    )
    # Query points join each other on a lattice only where they coincide: otherwise via the grid.
    source, point = roadmap.joined(np.array([[0.5, 0.5]]), np.array([[0.6, 0.6], [0.5, 0.5]]))
    assert source.tolist() == [0] and point.tolist() == [1]


def test_knn_connection_is_the_symmetric_rule():
    """A query point joins its k nearest nodes and every node that would take it among its own k nearest."""
    nodes = np.array([[0.0, 0.0], [1.0, 0.0], [10.0, 0.0], [10.5, 0.0]])
    roadmap = build_roadmap(nodes, "knn", SurfaceLengthCost(TiltedPlane(0.0, 0.0), 16), k=1)
    # Point (4, 0): its nearest node is 1 (distance 3); node 2's nearest is node 3 (0.5 away), so 2 does not
    # take it; node 1's nearest is node 0 (distance 1), so node 1 does not either. One edge.
    connections = roadmap.connect(np.array([[4.0, 0.0]]))
    assert connections.node.tolist() == [1]
    # Point (5.8, 0) is nearest node 2 (4.2 away) and nobody's nearest: one edge, to node 2.
    assert roadmap.connect(np.array([[5.8, 0.0]])).node.tolist() == [2]
    # Point (0.4, 0): nearest is node 0; node 1 (whose nearest is 1.0 away) takes it too, at 0.6.
    assert sorted(roadmap.connect(np.array([[0.4, 0.0]])).node.tolist()) == [0, 1]
    # Two query points join each other when one is among the other's k nearest of the roadmap and it:
    # (0.3, 0) is nearer (0.2, 0) than its nearest node; (5, 0) is not, nor is (0.2, 0) nearer (5, 0) than node 2.
    _source, point = roadmap.joined(np.array([[0.2, 0.0]]), np.array([[0.3, 0.0], [5.0, 0.0]]))
    assert point.tolist() == [0]
    # Many points: the reverse neighbours come from the per-node balls; the same pairs as one point at a time.
    many = np.column_stack([np.linspace(-1, 12, 40), np.zeros(40)])
    together = roadmap.connect(many)
    one_by_one = [roadmap.connect(p[None]).node.tolist() for p in many]
    assert [sorted(together.node[together.point == i].tolist()) for i in range(40)] == [sorted(x) for x in one_by_one]


@pytest.mark.parametrize("graph", ["knn", "radius", "lattice"])
def test_rm_astar_equals_rm_dijkstra_on_every_graph(graph):
    s = scenario("three-peaks")
    kwargs = {"graph": graph} if graph == "lattice" else {"graph": graph, "samples": 400, "rng": 3}
    d = s.plan("rm-dijkstra", **kwargs)
    a = s.plan("rm-astar", **kwargs)
    assert a.graph_cost == pytest.approx(d.graph_cost, rel=1e-13)
    assert a.diagnostics["heuristic"] == "chord"
    assert a.diagnostics["expanded"] < len(a.nodes)


def test_rm_astar_on_the_complete_graph_equals_the_pruned_search():
    s = scenario("four-peaks")
    a = s.plan("rm-astar", graph="complete", samples=200, rng=1)
    d = s.plan("rm-dijkstra", samples=200, rng=1)
    assert a.graph_cost == pytest.approx(d.graph_cost, rel=1e-13)


@pytest.mark.parametrize("method", ["dijkstra", "astar"])
@pytest.mark.parametrize("graph", ["radius", "lattice"])
def test_baselines_on_other_graphs_agree(method, graph):
    s = scenario("one-peak")
    kwargs = {"graph": graph} if graph == "lattice" else {"graph": graph, "samples": 300, "rng": 0}
    assert s.plan(method, **kwargs).graph_cost == pytest.approx(s.plan("dijkstra", **kwargs).graph_cost, rel=1e-13)


def test_a_finer_lattice_is_closer_to_the_geodesic():
    s = scenario("one-peak")
    coarse = s.plan(graph="lattice", resolution=13, stencil=16)
    fine = s.plan(graph="lattice", resolution=49, stencil=16)
    assert 15.1479 < fine.length < coarse.length


def test_lattice_on_a_tilted_plane_along_a_lattice_direction_is_exact():
    plane = TiltedPlane(0.3, -0.2)
    result = plan(plane, (0, 0), (8, 8), graph="lattice", bounds=(0, 8, 0, 8), resolution=9, stencil=8)
    assert result.length == pytest.approx(tilted_length(0.3, -0.2, (0, 0), (8, 8)), rel=1e-13)


@pytest.mark.parametrize("sampler", ["halton", "sobol"])
def test_low_discrepancy_samplers(sampler):
    s = scenario("one-peak")
    a, b = s.plan(sampler=sampler, rng=2, samples=300), s.plan(sampler=sampler, rng=2, samples=300)
    np.testing.assert_array_equal(a.points, b.points)  # seeded
    assert a.options["sampler"] == sampler
    lo, hi = a.points.min(axis=0), a.points.max(axis=0)
    assert np.all(lo >= -1) and np.all(hi <= 11)
    # Low discrepancy: every cell of a 6 x 6 grid gets close to its share of 300 / 36 points.
    counts = np.histogram2d(*a.points.T, bins=6, range=[[-1, 11], [-1, 11]])[0]
    assert counts.min() >= 5 and counts.max() <= 12
    assert 15.1479 < a.length < 15.5


def test_uniform_sampler_is_the_default_and_matches_the_paper_runs(one_peak):
    assert one_peak.plan(rng=4).options["sampler"] == "uniform"
    np.testing.assert_array_equal(one_peak.plan(rng=4).points, one_peak.plan(rng=4, sampler="uniform").points)


def test_disconnected_radius_graph_says_what_to_raise():
    points = np.array([[1.0, 1.0], [9.0, 9.0]])
    with pytest.raises(NoPathError, match="raise radius or samples"):
        plan(DuckPeak(), (0, 0), (10, 10), graph="radius", radius=0.5, points=points)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"graph": "tree"}, "unknown graph 'tree'; valid: 'complete', 'knn', 'radius', 'lattice'"),
        ({"sampler": "grid"}, "unknown sampler 'grid'; valid: 'uniform', 'halton', 'sobol'"),
        ({"graph": "knn", "k": 0}, "k must be an integer >= 1, got 0"),
        ({"graph": "knn", "k": 22}, "k must be less than the number of samples, 20, got 22"),
        ({"graph": "knn", "k": 20}, "k must be less than the number of samples, 20, got 20"),
        (
            {"graph": "lattice", "samples": None, "rng": None, "stencil": 16.0},
            "stencil must be one of 8, 16, 32, got 16.0",
        ),
        ({"graph": "lattice", "samples": None, "rng": 3}, "rng=3 is not used on a lattice graph"),
        (
            {"graph": "lattice", "samples": None, "rng": None, "sampler": "sobol"},
            "sampler=.sobol. is not used on a lattice graph",
        ),
        ({"graph": "radius", "radius": 0}, "radius must be a finite number > 0, got 0"),
        ({"graph": "radius", "radius": -1.5}, "radius must be a finite number > 0, got -1.5"),
        ({"graph": "lattice", "samples": None, "rng": None, "stencil": 12}, "stencil must be one of 8, 16, 32, got 12"),
        ({"graph": "lattice"}, "a lattice graph places its nodes on a grid; give resolution, not samples"),
        ({"graph": "lattice", "samples": None, "rng": None, "resolution": 1}, "resolution must be at least 2"),
        ({"method": "dijkstra", "graph": "complete"}, "graph 'complete' does not make sense for method 'dijkstra'"),
        ({"graph": "knn", "radius": 2.0}, "radius=2.0 does not apply to graph 'knn'; only to radius"),
        ({"graph": "knn", "prune": False}, "prune=False does not apply to graph 'knn'; only to complete"),
        ({"method": "astar", "stencil": 8}, "stencil=8 does not apply to graph 'knn'; only to lattice"),
    ],
)
def test_bad_graph_options_are_named(kwargs, match):
    arguments = {"samples": 20, "rng": 0, **kwargs}
    with pytest.raises(ValueError, match=match):
        plan(DuckPeak(), (0, 0), (10, 10), bounds=BOUNDS, **arguments)


def test_every_method_has_a_registry_entry_that_plan_follows():
    for name in rmdijkstra.METHODS:
        info = rmdijkstra.METHOD_REGISTRY[name]
        assert info.default_graph in info.graphs
        kwargs = {} if not info.draws_samples else {"samples": 30, "rng": 0}
        result = plan(DuckPeak(), (0, 0), (10, 10), bounds=BOUNDS, method=name, **kwargs)
        assert result.options["graph"] == info.default_graph and result.method == name
        for graph in set(rmdijkstra.roadmap.GRAPHS) - set(info.graphs):
            with pytest.raises(rmdijkstra.InvalidValueError, match=f"does not make sense for method '{name}'"):
                plan(DuckPeak(), (0, 0), (10, 10), bounds=BOUNDS, method=name, graph=graph)
