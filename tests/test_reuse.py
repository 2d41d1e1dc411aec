"""The geodesic fast the way users run it (issue 27): a minimiser's layout kept per shape, a straight free piece
started on one element, and the convex chain of a polygon's corners held at once."""

import warnings

import numpy as np
import pytest
from scipy.spatial import ConvexHull
from shapely.geometry import LineString, Point, Polygon

import rmdijkstra
from rmdijkstra.geodesic.curves import SpectralCurve
from rmdijkstra.geodesic.energy import EnergyMinimiser, _end_layout
from rmdijkstra.geodesic.impassable import _Search
from rmdijkstra.geodesic.polygons import PolygonBoundary
from rmdijkstra.geodesic.refine import first_curve, screen


def tilted(gx=0.3, gy=-0.2):
    """The plane z = gx x + gy y: its geodesics are straight, and a segment d is |d|^2 + (g . d)^2 long, squared."""
    return rmdijkstra.FunctionSurface(
        lambda x, y: gx * x + gy * y, lambda x, y: (np.full(np.shape(x), gx), np.full(np.shape(y), gy))
    )


def taut_round_convex(start, goal, vertices, gradient) -> float:
    """The shortest path on the plane z = g . (x, y) from ``start`` to ``goal`` round a convex polygon (m, 2) that
    their segment crosses: in coordinates where the plane's metric is Euclidean (a linear map, which keeps the
    polygon convex), the shorter of the two chains of the convex hull of the polygon, the start and the goal."""
    g = np.asarray(gradient, float)
    # h = I + g g^T = M^T M with M = I + c g g^T, c = (sqrt(1 + |g|^2) - 1) / |g|^2: lengths |M d|.
    c = (np.sqrt(1.0 + g @ g) - 1.0) / (g @ g)
    M = np.eye(2) + c * np.outer(g, g)
    points = np.vstack([start, goal, vertices]) @ M.T
    hull = ConvexHull(points).vertices
    assert 0 in hull and 1 in hull  # the start and the goal are outside the polygon's hull
    turn = np.roll(hull, -int(np.flatnonzero(hull == 0)[0]))
    split = int(np.flatnonzero(turn == 1)[0])
    chains = [np.r_[turn[: split + 1]], np.r_[turn[split:], turn[:1]]]
    return min(float(np.hypot(*np.diff(points[chain], axis=0).T).sum()) for chain in chains)


def test_a_minimisers_end_layout_is_the_one_it_would_compute_and_cannot_be_changed():
    K, p = 5, 6
    u, n = 2 * p + 1, 2 * (K * p + 1)
    valid, rows, ends, touched = _end_layout(K, p)
    band_rows = np.arange(n)[None, :] + np.arange(u + 1)[:, None]
    assert np.array_equal(valid, band_rows < n) and np.array_equal(rows, np.minimum(band_rows, n - 1))
    assert np.flatnonzero(ends).tolist() == [0, 1, n - 2, n - 1]
    assert np.array_equal(touched, valid & (ends[rows] | ends[None, :]))
    assert _end_layout(K, p)[0] is valid  # kept, not computed again
    with pytest.raises(ValueError, match="read-only"):
        ends[2] = True


def test_a_curve_held_on_a_crease_keeps_its_pins_in_its_own_layout():
    curve = first_curve(np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 0.0], [3.0, 1.0], [4.0, 0.0]]), degree=4)
    pins = np.full((curve.elements + 1, 2), np.nan)
    pins[1, 0] = curve.nodes[4, 0]  # the first inner break held on a vertical line
    held = SpectralCurve(curve.breaks, curve.nodes, curve.degree, pins)
    minimiser = EnergyMinimiser(tilted(), held)
    free = EnergyMinimiser(tilted(), curve)
    n = minimiser.n
    assert np.flatnonzero(minimiser.ends).tolist() == [0, 1, 8, n - 2, n - 1]  # node 4's x: coordinate 8
    assert np.flatnonzero(free.ends).tolist() == [0, 1, n - 2, n - 1]  # the kept layout is not changed
    assert minimiser.ends_touched.sum() > free.ends_touched.sum()


def test_a_straight_free_piece_starts_on_one_element_and_a_curved_one_on_several():
    disc = Point(5.0, 0.0).buffer(1.0, quad_segs=16)
    bounds = (-1.0, 11.0, -4.0, 4.0)
    boundary = PolygonBoundary(tilted(), disc, bounds)
    starts = []

    def recording(surface, start, **options):
        starts.append(start.elements)
        return screen(surface, start, **options)

    search = _Search(boundary, tilted(), recording, bounds, {}, np.empty((0, 2)), 10, 10.0)
    x = np.linspace(0, 10, 200)
    bowed = np.column_stack([x, -2.0 - 0.5 * np.sin(np.pi * x / 10)])  # a dense curved shape, as a screening leaves
    a, b = tuple(boundary.corner_points[0]), tuple(boundary.corner_points[1])  # neighbouring corners
    short = search.piece(a, b, np.linspace(a, b, 50))
    long = search.piece((0.0, -2.0), (10.0, -2.0), bowed)
    assert starts == [1, 8]  # a straight shape starts on one element, a curved one from 15 inner points
    d = np.subtract(b, a)
    assert short.length == pytest.approx(np.sqrt(d @ d + (d @ (0.3, -0.2)) ** 2), rel=1e-9)  # straight too
    assert long.length == pytest.approx(np.sqrt(100 + 9.0), rel=1e-9)  # straight: |d|^2 + (g . d)^2


def test_a_polygons_ring_run_is_its_convex_chain_between_two_corners():
    # An L-shaped obstacle: one reflex vertex at (1, 1); every other vertex a convex corner.
    shape = Polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    boundary = PolygonBoundary(tilted(), shape, (-1, 3, -1, 3))
    at = {tuple(map(float, p)): i for i, p in enumerate(boundary.corner_points.tolist())}
    assert (1.0, 1.0) not in at and len(at) == 5
    everything = np.arange(len(at))
    run = boundary.ring_run(at[(0.0, 0.0)], at[(2.0, 1.0)], everything)
    assert [tuple(boundary.corner_points[c]) for c in run] == [(2.0, 0.0)]  # the short way, through (2, 0)
    assert boundary.ring_run(at[(2.0, 0.0)], at[(0.0, 0.0)], everything).size == 0  # neighbours: none between
    # From (2, 1) to (1, 2) the short way passes the reflex vertex, the other way is half the ring.
    assert boundary.ring_run(at[(2.0, 1.0)], at[(1.0, 2.0)], everything) is None
    assert boundary.ring_run(at[(0.0, 0.0)], at[(2.0, 1.0)], np.array([at[(0.0, 2.0)]])) is None  # not allowed
    assert boundary.corner_at((2.0, 1.0)) == at[(2.0, 1.0)] and boundary.corner_at((2.0, 1.5)) is None


@pytest.mark.parametrize("quad_segs", [8, 16])
def test_round_a_polygon_disc_on_a_tilted_plane_the_geodesic_is_the_taut_string(quad_segs):
    gradient = (0.3, -0.2)
    disc = Point(5.0, 0.2).buffer(1.5, quad_segs=quad_segs)
    start, goal = (0.5, 0.0), (9.5, 0.4)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # converged: no warning
        result = rmdijkstra.plan(
            tilted(*gradient), start, goal, bounds=(-1, 11, -4, 4), method="geodesic", obstacles=disc
        )
    exact = taut_round_convex(start, goal, np.asarray(disc.exterior.coords)[:-1], gradient)
    assert result.diagnostics["converged"]
    assert result.length == pytest.approx(exact, rel=1e-11)
    corners = {tuple(map(float, p)) for p in np.asarray(disc.exterior.coords)}
    held = [c["corner"] for c in result.diagnostics["contacts"]]
    assert held and all(tuple(map(float, c)) in corners for c in held)  # held at the polygon's corners only


def test_a_planner_answers_round_a_disc_as_plan_does_float_for_float():
    gradient, bounds = (0.3, -0.2), (-1, 11, -1, 11)
    disc = Point(5.0, 5.2).buffer(1.5, quad_segs=8)
    pairs = [((0.0, 0.0), (10.0, 10.0)), ((0.0, 10.0), (10.0, 0.0))]
    planner = rmdijkstra.Planner(tilted(*gradient), bounds=bounds, method="geodesic", obstacles=disc)
    answered = [planner.query(a, b) for a, b in pairs]
    planned = [
        rmdijkstra.plan(tilted(*gradient), a, b, bounds=bounds, method="geodesic", obstacles=disc) for a, b in pairs
    ]
    assert [r.length for r in answered] == [r.length for r in planned]
    vertices = np.asarray(disc.exterior.coords)[:-1]
    for (a, b), result in zip(pairs, answered):
        assert result.length == pytest.approx(taut_round_convex(a, b, vertices, gradient), rel=1e-11)
        assert not disc.buffer(-1e-9).intersects(LineString(result.vertices))  # it keeps out
