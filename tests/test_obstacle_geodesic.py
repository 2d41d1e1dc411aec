"""method="geodesic" round polygon obstacles: against the closed form for a disc, and a visibility graph."""

import warnings

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from shapely.affinity import affine_transform
from shapely.geometry import Point, Polygon, box

import rmdijkstra
from rmdijkstra.geodesic.refine import first_curve
from rmdijkstra.limits import as_obstacles
from support import depth_inside, hilly_ends, hilly_raster, scattered_obstacles

# A path held at a corner touches the polygon: it may lie this fraction of the workspace inside (rounding).
ROUNDING_DEPTH = 1e-9


def flat(gradient=(0.0, 0.0)):
    """The plane z = gx x + gy y: its geodesics are straight, and a segment d is |d|^2 + (g . d)^2 long, squared."""
    gx, gy = gradient
    return rmdijkstra.FunctionSurface(
        lambda x, y: gx * x + gy * y, lambda x, y: (np.full(np.shape(x), gx), np.full(np.shape(y), gy))
    )


def visibility_length(obstacles, start, goal, gradient=(0.0, 0.0)) -> float:
    """The shortest path on the plane z = g . (x, y) round polygons: the visibility graph of their vertices,
    the start and the goal (edges that enter no interior, exactly), searched by Dijkstra."""
    union = as_obstacles(obstacles)
    points = [np.array([start, goal], float)]
    for polygon in shapely.get_parts(union.geometry):
        for ring in [polygon.exterior, *polygon.interiors]:
            points.append(np.asarray(ring.coords)[:-1])
    points = np.vstack(points)
    i, j = np.triu_indices(len(points), 1)
    seen = ~union.blocks(points[i], points[j])
    d = points[j] - points[i]
    weight = np.sqrt((d**2).sum(axis=1) + (d @ np.asarray(gradient, float)) ** 2)
    graph = csr_matrix((weight[seen], (i[seen], j[seen])), shape=(len(points),) * 2)
    return float(dijkstra(graph, directed=False, indices=0)[1])


def disc_length(start, goal, centre, radius) -> float:
    """Round a disc on a flat plane, where the straight line meets it: the two tangents and the arc between."""
    s, g, c = (np.asarray(v, float) for v in (start, goal, centre))
    ds, dg = np.hypot(*(s - c)), np.hypot(*(g - c))
    angle = np.arccos(np.dot(s - c, g - c) / (ds * dg))
    arc = angle - np.arccos(radius / ds) - np.arccos(radius / dg)
    return float(np.sqrt(ds**2 - radius**2) + np.sqrt(dg**2 - radius**2) + radius * arc)


def test_round_a_disc_the_closed_form_lies_between_the_inscribed_and_circumscribed_polygons():
    start, goal, centre, radius, quad_segs = (0.0, 0.0), (10.0, 0.0), (5.0, 0.3), 2.0, 32
    inscribed = Point(centre).buffer(radius, quad_segs=quad_segs)
    circumscribed = Point(centre).buffer(radius / np.cos(np.pi / (4 * quad_segs)), quad_segs=quad_segs)
    lengths = []
    for disc in (inscribed, circumscribed):
        result = rmdijkstra.plan(flat(), start, goal, bounds=(-1, 11, -5, 5), method="geodesic", obstacles=disc)
        assert result.diagnostics["converged"] and result.error_estimate <= 1e-12
        # Each is the exact shortest path round its polygon: its visibility graph's.
        assert result.length == pytest.approx(visibility_length(disc, start, goal), rel=1e-12)
        assert depth_inside(disc, result.vertices) <= ROUNDING_DEPTH * 12
        lengths.append(result.length)
    exact = disc_length(start, goal, centre, radius)
    assert lengths[0] < exact < lengths[1]
    # ... which close on it as the square of the polygons' angle: 1.2e-4 apart at 128 sides.
    assert lengths[1] - lengths[0] < radius * np.pi * (np.pi / (4 * quad_segs)) ** 2


LAYOUTS = {
    "three blocks": (
        [box(2, -1, 3, 3), Polygon([(5, -3), (7, 1), (6, 2), (4.5, 0)]), box(8, 0.5, 9, 4)],
        (0, 0),
        (10, 1),
    ),
    "a U open away from the start": (
        Polygon([(3, -3), (7, -3), (7, 3), (3, 3), (3, 2), (6, 2), (6, -2), (3, -2)]),
        (0, 0.5),
        (10, -0.5),
    ),
    "a slot between two blocks": ([box(4, -5, 6, -0.25), box(4, 0.25, 6, 5)], (0, -2), (10, 2)),
}


@pytest.fixture(scope="module")
def three_blocks():
    """A planner round the three blocks on the flat plane, its polygon boundary (fetched before any query) and
    its geodesic from start to goal: the flat three-blocks case below and the planner's test share them."""
    from rmdijkstra.geodesic.polygons import polygon_boundary

    obstacles, start, goal = LAYOUTS["three blocks"]
    planner = rmdijkstra.Planner(flat(), bounds=(-1, 11, -5, 5), method="geodesic", obstacles=obstacles)
    first = polygon_boundary(planner.surface, planner.obstacles, planner.bounds)
    return planner, first, planner.query(start, goal)


@pytest.mark.xdist_group("three-blocks-planner")
@pytest.mark.parametrize("gradient", [(0.0, 0.0), (0.8, -0.5)], ids=["flat", "inclined"])
@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_round_polygons_the_geodesic_is_the_visibility_graphs_path(layout, gradient, request):
    obstacles, start, goal = LAYOUTS[layout]
    if layout == "three blocks" and gradient == (0.0, 0.0):  # plan() is Planner(...).query(...): shared
        result = request.getfixturevalue("three_blocks")[2]
    else:
        result = rmdijkstra.plan(
            flat(gradient), start, goal, bounds=(-1, 11, -5, 5), method="geodesic", obstacles=obstacles
        )
    assert result.diagnostics["converged"]
    assert result.length == pytest.approx(visibility_length(obstacles, start, goal, gradient), rel=1e-12)
    assert depth_inside(obstacles, result.vertices) <= ROUNDING_DEPTH * 12
    if layout.startswith("a U"):  # only convex corners hold it: the U's inner corners never do
        held = [contact["corner"] for contact in result.diagnostics["contacts"]]
        assert held and not set(held) & {(3.0, 2.0), (6.0, 2.0), (6.0, -2.0), (3.0, -2.0)}


@pytest.mark.parametrize(
    "scale, offset",
    [(100.0, (500_000.0, 4_000_000.0)), (1e-3, (0.0, 0.0))],
    ids=["metres at UTM coordinates", "a millimetre workspace"],
)
def test_the_exact_path_at_real_world_scales(scale, offset):
    obstacles, start, goal = LAYOUTS["three blocks"]
    moved = [affine_transform(p, [scale, 0, 0, scale, *offset]) for p in obstacles]
    start, goal = (np.array(start) * scale + offset, np.array(goal) * scale + offset)
    bounds = (offset[0] - scale, offset[0] + 11 * scale, offset[1] - 5 * scale, offset[1] + 5 * scale)
    result = rmdijkstra.plan(flat((0.3, 0.1)), start, goal, bounds=bounds, method="geodesic", obstacles=moved)
    assert result.diagnostics["converged"]
    assert result.length == pytest.approx(visibility_length(moved, start, goal, (0.3, 0.1)), rel=1e-10)


@settings(max_examples=8, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(1.5, 7.5), st.floats(-4, 3), st.floats(0.3, 1.5), st.floats(0.3, 2.5)),
        min_size=1,
        max_size=4,
    )
)
def test_round_random_boxes_the_geodesic_is_never_longer_than_the_visibility_graph(boxes):
    obstacles = [box(x, y, x + w, y + h) for x, y, w, h in boxes]
    start, goal = (0.0, 0.0), (10.0, 0.5)
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        result = rmdijkstra.plan(flat(), start, goal, bounds=(-1, 11, -5, 5), method="geodesic", obstacles=obstacles)
    exact = visibility_length(obstacles, start, goal)
    assert depth_inside(obstacles, result.vertices) <= ROUNDING_DEPTH * 12
    # The exact path where it converged; never shorter than it (it keeps out), and never claimed converged
    # when it is longer.
    assert result.length >= exact * (1 - 1e-12)
    if result.diagnostics["converged"]:
        assert result.length == pytest.approx(exact, rel=1e-12) and not said


def test_on_a_hill_the_geodesic_round_a_disc_beats_every_graph_and_keeps_out():
    peak = rmdijkstra.scenario("one-peak")
    free = rmdijkstra.plan(peak.surface, peak.start, peak.goal, bounds=peak.bounds, method="geodesic")
    disc = Point(*free.smooth_curve(np.array([0.5]))[0]).buffer(1.0, quad_segs=16)
    result = rmdijkstra.plan(peak.surface, peak.start, peak.goal, bounds=peak.bounds, method="geodesic", obstacles=disc)
    assert result.diagnostics["converged"] and result.error_estimate <= 1e-10
    assert depth_inside(disc, result.vertices) <= ROUNDING_DEPTH * 10
    assert result.diagnostics["contacts"] and all("corner" in c or "edge" in c for c in result.diagnostics["contacts"])
    # Longer than without the disc, shorter than every graph's path round it (each is a path that keeps out).
    assert result.length > free.length
    for options in ({"graph": "lattice", "resolution": 101}, {"samples": 3000, "rng": 0}):
        graph = rmdijkstra.plan(peak.surface, peak.start, peak.goal, bounds=peak.bounds, obstacles=disc, **options)
        assert result.length < graph.length
    # The same path from the other end.
    back = rmdijkstra.plan(peak.surface, peak.goal, peak.start, bounds=peak.bounds, method="geodesic", obstacles=disc)
    assert back.length == pytest.approx(result.length, rel=1e-10)


@pytest.mark.xdist_group("three-blocks-planner")
def test_a_planners_polygon_boundary_is_built_once_and_serves_every_query(three_blocks):
    from rmdijkstra.geodesic.polygons import polygon_boundary

    obstacles, start, goal = LAYOUTS["three blocks"]
    planner, first, there = three_blocks  # the boundary fetched before the first query, and that query's path
    back = planner.query(goal, start)
    assert polygon_boundary(planner.surface, planner.obstacles, planner.bounds) is first
    assert there.length == pytest.approx(back.length, rel=1e-12)
    assert there.length == pytest.approx(visibility_length(obstacles, start, goal), rel=1e-12)
    other = flat((0.1, 0.0))
    assert polygon_boundary(other, planner.obstacles, planner.bounds).free is other


# Rasters and obstacle layouts each of which the search once failed to settle on, returning the lattice's path:
# (200, 0) a new edge's end turned the next piece back in, and a screening's slide to tangent points measured
# 4e-6 longer; (300, 5) a screening's contacts did not settle and the corridor was dropped; (400, 0) a sliding
# end's trial piece jumped to another geodesic between the same ends; (450, 10) a piece from one corner to the
# next crossed their edge at one end only, to rounding; (250, 4) two stretches of one edge side by side were slid
# one by one (28 s, unconverged). Each is tested where its bug lived, each failing with its fix undone: the
# search's slides and screenings on the corridor each failed on (recorded from this test's plan) in
# tests/test_obstacle_regressions.py (end to end, 250^2 and 400^2 had come to pass with their fixes undone, and
# 200^2 with the screening's allowance undone: the search has changed since); (450, 10) in
# test_a_piece_from_corner_to_corner_is_tested_from_exactly_its_contacts; the half of (250, 4) in PolygonBoundary
# in test_a_vertex_on_a_straight_run_... One stays end to end, the cheapest: the whole plan among a hundred
# polygons, and the half of (300, 5)'s bug that spans two units (the unsettled screening's path starts the full
# refinement, which settles and converges; with that fix undone this case fails). (100, 0), once here, held no
# bug of its own: it passed with every one of these fixes undone.
ONCE_UNSETTLED = [(300, 5)]


@pytest.mark.slow
@pytest.mark.parametrize("n, seed", ONCE_UNSETTLED, ids=[f"{n}^2-seed{seed}" for n, seed in ONCE_UNSETTLED])
def test_on_hilly_terrain_among_a_hundred_polygons_the_geodesic_settles_and_beats_the_lattice(n, seed):
    dem = hilly_raster(n)
    start, goal = hilly_ends(dem)
    shapes = scattered_obstacles([start, goal], seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # converged: no warning
        found = rmdijkstra.plan(dem, start, goal, method="geodesic", obstacles=shapes)
    assert found.diagnostics["converged"] and found.error_estimate < 1e-9
    assert found.diagnostics["contacts"]  # the obstacles hold it
    assert depth_inside(shapes, found.vertices) <= ROUNDING_DEPTH * 5000.0
    lattice = rmdijkstra.plan(dem, start, goal, graph="lattice", obstacles=shapes)
    free = rmdijkstra.plan(dem, start, goal, method="geodesic")
    assert free.length < found.length < lattice.length
    # Every corner it bends round is a polygon's vertex.
    vertices = np.vstack([np.asarray(part.exterior.coords) for part in shapely.get_parts(shapely.union_all(shapes))])
    corners = np.array([c["corner"] for c in found.diagnostics["contacts"] if "corner" in c]).reshape(-1, 2)
    assert all(np.min(np.hypot(*(vertices - c).T)) == 0.0 for c in corners)


def test_two_corridors_searching_round_obstacles_each_keep_to_their_own_side_of_a_hill():
    # The searches of one query share their free pieces by their ends; every corridor's whole free curve runs
    # between the same two ends, and shared it made a second corridor start from the first one's curve (and
    # take its answer for its own).
    from rmdijkstra.geodesic.impassable import around_impassable
    from rmdijkstra.geodesic.polygons import polygon_boundary
    from rmdijkstra.geodesic.refine import first_curve, screen

    hill = rmdijkstra.FunctionSurface(
        lambda x, y: 4 * np.exp(-(x**2 + y**2) / 2),
        lambda x, y: (-4 * x * np.exp(-(x**2 + y**2) / 2), -4 * y * np.exp(-(x**2 + y**2) / 2)),
    )
    bounds = (-5.0, 5.0, -5.0, 5.0)
    obstacles = as_obstacles([box(-0.3, 1.2, 0.3, 3.0), box(-0.3, -3.4, 0.3, -1.2)], bounds)  # one on each side
    boundary = polygon_boundary(hill, obstacles, bounds)
    shared = {}
    sides = []
    for side in (1.0, -1.0):  # a corridor over the hill's north flank, then one over its south flank
        corridor = np.array([[-4.0, 0.0], [-2.0, 3.5 * side], [2.0, 3.5 * side], [4.0, 0.0]])
        found, reason = around_impassable(
            boundary, screen, first_curve(corridor, degree=10), corridor, bounds, pieces=shared, rtol=1e-5, xtol=1e-5
        )
        assert reason == "" and found.contacts is not None
        middle = found.curve(np.linspace(0.3, 0.7, 41))
        sides.append(np.sign(middle[:, 1]))
        points = found.curve(np.linspace(0, 1, 2001))
        assert not shapely.contains_xy(obstacles.geometry.buffer(-ROUNDING_DEPTH * 10), *points.T).any()
    assert np.all(sides[0] == 1.0) and np.all(sides[1] == -1.0)


# ---------------------------------------------------------------- the units the hilly-raster regressions lived in

TOP = ((0.0, 1.0), (2.0, 1.0))  # the top edge of a 2 x 1 box, corner to corner (left to right)
# A piece dipping into the box under its top edge, from left of it to right of it.
DIPPING = np.array([[-0.5, 1.2], [0.5, 0.9], [1.5, 0.9], [2.5, 1.2]])


@pytest.mark.parametrize(
    "drawn",
    [Polygon([(0, 0), (2, 0), (2, 1), (1, 1), (0, 1)]), shapely.union_all([box(0, 0, 1, 1), box(1, 0, 2, 1)])],
    ids=["a box drawn with a vertex on its top", "a union's seam"],
)
def test_a_vertex_on_a_straight_run_is_no_corner_and_does_not_cut_the_edge(drawn):
    # (250^2, seed 4: two stretches of one run side by side were slid one by one, 28 s, unconverged.)
    from rmdijkstra.geodesic.polygons import PolygonBoundary

    boundary = PolygonBoundary(flat(), drawn, (-1, 3, -1, 2))
    assert sorted(map(tuple, boundary.corner_points.tolist())) == [(0, 0), (0, 1), (2, 0), (2, 1)]
    _, owners = boundary.blocked_points(DIPPING[:-1], DIPPING[1:])
    edge = boundary.crossed_edge(DIPPING, owners)
    # One edge, the whole run: met a sixth of the way along and left a sixth before its end.
    assert (edge.origin, edge.far, edge.ends) == (*TOP, (0.0, 2.0))
    assert (edge.enter, edge.leave) == (pytest.approx(1 / 6, rel=1e-12), pytest.approx(2 - 1 / 6, rel=1e-12))


def test_a_piece_from_corner_to_corner_is_tested_from_exactly_its_contacts():
    # (450^2, seed 10: a piece from one corner to the next, bowed into the obstacle, ended inside it to
    # rounding, crossed their edge at one end only, and no edge could hold it.)
    from rmdijkstra.geodesic.impassable import _Piece, _Search
    from rmdijkstra.geodesic.polygons import PolygonBoundary
    from rmdijkstra.geodesic.refine import Refined

    boundary = PolygonBoundary(flat(), box(0, 0, 2, 1), (-1, 3, -1, 2))
    a, b = TOP
    rounding = 1e-15  # the refined ends lie this far inside the box
    bowed = first_curve(
        np.array([[a[0] + rounding, a[1] - rounding], [1.0, 0.9], [b[0] - rounding, b[1] - rounding]]), degree=10
    )
    piece = Refined(bowed, 0.0, 0.0, 1, 10, (0.0,), 0, True)
    search = _Search(boundary, flat(), None, (-1, 3, -1, 2), {}, np.empty((0, 2)), 10, 4.0, own={(a, b): _Piece(piece)})
    dense, inside, owners = search.entries(a, b)
    assert tuple(dense[0]) == a and tuple(dense[-1]) == b and len(inside)
    edge = boundary.crossed_edge(dense, owners)
    assert (edge.origin, edge.far, edge.enter, edge.leave) == (*TOP, 0.0, 2.0)
