"""The geodesic around a raster's no-data: corners and edges of passable terrain, against closed forms."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import shortest_path

import rmdijkstra
from rmdijkstra import RasterSurface
from rmdijkstra.geodesic.boundary import kink_holds, reflex_corners
from rmdijkstra.geodesic.impassable import enters_blocked
from rmdijkstra.geodesic.refine import first_curve, refine
from rmdijkstra.metric import polyline_length

SLOPE = np.array([0.3, 0.2])


def tilted_block(block, n=41, extent=10.0, offset=(0.0, 0.0), interpolation="linear"):
    """A plane z = 0.3 x + 0.2 y on n x n centres over [0, extent]^2 (shifted by ``offset``), no-data on
    the centres strictly inside ``block`` = (x0, x1, y0, y1), as fractions of the extent."""
    x = offset[0] + np.linspace(0.0, extent, n)
    y = offset[1] + np.linspace(0.0, extent, n)
    X, Y = np.meshgrid(x, y)
    x0, x1, y0, y1 = (
        offset[0] + block[0] * extent,
        offset[0] + block[1] * extent,
        offset[1] + block[2] * extent,
        offset[1] + block[3] * extent,
    )
    mask = (X > x0) & (X < x1) & (Y > y0) & (Y < y1)
    heights = SLOPE[0] * (X - offset[0]) + SLOPE[1] * (Y - offset[1])
    return RasterSurface(heights, x=x, y=y, mask=mask, interpolation=interpolation)


def plane_length(a, b) -> float:
    d = np.subtract(b, a, dtype=float)
    return float(np.sqrt(d @ d + (SLOPE @ d) ** 2))


def visibility_length(dem, a, b) -> float:
    """The shortest path from a to b on the plane around the blocked cells: Dijkstra over the visibility
    graph of a, b and the reflex corners (on a plane the geodesic is straight between them)."""
    points = np.vstack([a, b, reflex_corners(dem).points])
    i, j = np.triu_indices(len(points), 1)
    visible = ~dem.blocked_segments(points[i], points[j])
    weights = np.zeros((len(points), len(points)))
    weights[i[visible], j[visible]] = [plane_length(points[p], points[q]) for p, q in zip(i[visible], j[visible])]
    return float(shortest_path(weights, directed=False, indices=0)[1])


def test_reflex_corners_by_hand():
    x = np.arange(8.0)
    no_data = np.zeros((8, 8), bool)
    no_data[3, 3] = True  # blocks the four cells round centre (3, 3): the square x, y in [2, 4]
    no_data[6, 6] = True  # the square x, y in [5, 7], on the grid's edge at 7
    dem = RasterSurface(np.zeros((8, 8)), x=x, y=x, mask=no_data)
    corners = reflex_corners(dem)
    found = {tuple(p): tuple(np.flatnonzero(q)) for p, q in zip(corners.points, corners.quadrants)}
    # Each corner with its one blocked cell (0-3: south-west, south-east, north-west, north-east); a corner
    # on the grid's edge is none (passable terrain is convex there).
    assert found == {(2.0, 2.0): (3,), (4.0, 2.0): (2,), (2.0, 4.0): (1,), (4.0, 4.0): (0,), (5.0, 5.0): (3,)}
    # Where two blocked cells touch at a corner only, it holds both.
    pinch = np.zeros((7, 7), bool)
    pinch[2, 2] = pinch[4, 4] = True  # the squares [1, 3]^2 and [3, 5]^2
    corners = reflex_corners(RasterSurface(np.zeros((7, 7)), x=np.arange(7.0), y=np.arange(7.0), mask=pinch))
    found = {tuple(p): tuple(np.flatnonzero(q)) for p, q in zip(corners.points, corners.quadrants)}
    assert found[(3.0, 3.0)] == (0, 3) and len(found) == 7


def test_the_corner_rule_by_hand():
    """A corner holds the path where one of its blocked cells lies inside the path's turn."""
    north, east = np.array([0.0, 1.0]), np.array([1.0, 0.0])
    up_right, down_right = np.array([3.0, 2.0]), np.array([3.0, -2.0])
    # Up to a wall's north-west corner and east along its top: the wall (south-east of it) is inside the turn.
    assert kink_holds(up_right, east, [(1, -1)])
    # ... also where the climb is steep in one direction and the turn small: directions, not lengths, count.
    assert kink_holds(np.array([100.0, 1.0]), east, [(1, -1)])
    # Bending the other way (the cell outside the turn), it would cut inside: released.
    assert not kink_holds(down_right, east, [(1, -1)])
    assert not kink_holds(up_right, east, [(-1, 1)])
    # Over the corner and down again at 34 degrees: the turn's inside (113 degrees) holds no whole cell.
    assert not kink_holds(up_right, down_right, [(1, -1)]) and not kink_holds(up_right, down_right, [(-1, -1)])
    # Up the wall's side and over its top: the cell south-east is inside a turn of 90 degrees or more.
    assert kink_holds(north, east, [(1, -1)]) and kink_holds(north, up_right, [(1, -1)])
    assert kink_holds(north, north, [(1, 1)])  # straight on: neither needs nor minds it
    # A pinch holds where either of its two cells is inside.
    assert kink_holds(up_right, east, [(-1, 1), (1, -1)])


def test_passable_terrain_is_closed_to_rounding():
    dem = tilted_block((0.3, 0.7, 0.2, 0.8), n=11)
    # No-data on the centres x in 4..6, y in 3..7: the blocked cells (touching them) span x in [3, 7], y in
    # [2, 8]. Their edges and corners are passable, to rounding, and their insides not.
    assert dem.passable([3.0, 7.0, 5.0, 3.0, 3.0 + 1e-12], [5.0, 5.0, 8.0, 2.0, 5.0]).all()
    assert not dem.passable([3.0 + 1e-6, 5.0], [5.0, 8.0 - 1e-6]).any()
    np.testing.assert_allclose(dem.height([3.0, 5.0], [5.0, 8.0]), [0.3 * 3 + 0.2 * 5, 0.3 * 5 + 0.2 * 8], rtol=1e-15)


@pytest.mark.parametrize(
    "offset, extent",
    [((0.0, 0.0), 10.0), pytest.param((5e5, 5e6), 1000.0, marks=pytest.mark.slow), ((0.0, 0.0), 1e-3)],
    ids=["unit", "utm", "tiny"],
)
def test_round_a_block_on_a_bilinear_plane_is_the_visibility_graphs_path(offset, extent):
    dem = tilted_block((0.32, 0.66, 0.22, 0.77), extent=extent, offset=offset)
    a = np.array(offset) + extent * np.array([0.1, 0.5])
    b = np.array(offset) + extent * np.array([0.9, 0.55])
    result = rmdijkstra.plan(dem, a, b, method="geodesic")
    exact = visibility_length(dem, a, b)
    assert result.diagnostics["converged"], result.diagnostics["reason"]
    error = abs(result.length - exact) / exact
    assert error <= 1.5 * result.error_estimate + 16 * np.finfo(float).eps, (error, result.error_estimate)
    assert result.error_estimate < (1e-10 if offset[0] else 1e-12)
    # Over the block's top, held at its two upper corners.
    corners = [tuple((np.array(c["corner"]) - offset) / extent) for c in result.diagnostics["contacts"]]
    np.testing.assert_allclose(corners, [(0.3, 0.775), (0.675, 0.775)], atol=1e-12)
    assert not dem.blocked_segments(result.vertices[:-1], result.vertices[1:]).any()


def test_round_a_block_on_a_bicubic_plane_holds_the_same_corners_and_beats_the_lattice():
    """Bicubic, the spline next to the block feels the no-data's fill: not the plane, so no closed form."""
    dem = tilted_block((0.32, 0.66, 0.22, 0.77), interpolation="cubic")
    a, b = (1.0, 5.0), (9.0, 5.5)
    result = rmdijkstra.plan(dem, a, b, method="geodesic")
    lattice = rmdijkstra.plan(dem, a, b, graph="lattice", cell_step=1)
    assert result.diagnostics["converged"] and result.error_estimate < 1e-10
    assert result.diagnostics["contacts"] == [{"corner": (3.0, 7.75)}, {"corner": (6.75, 7.75)}]
    assert result.length < lattice.length
    assert result.length == pytest.approx(visibility_length(dem, a, b), rel=1e-3)


# Ends anywhere from the raster's sides to a fifth in: a corridor between a block and a side hugs the side
# (its refinement once stepped off the raster there, between two nodes on it, and failed).
@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(
    st.floats(0.2, 0.45),
    st.floats(0.55, 0.8),
    st.floats(0.2, 0.45),
    st.floats(0.55, 0.8),
    st.floats(0.0, 0.2),
    st.sampled_from([0.0, 0.3, 0.5, 0.7, 1.0]),
    st.floats(0.8, 1.0),
    st.sampled_from([0.0, 0.25, 0.5, 0.75, 1.0]),
)
def test_round_any_block_the_geodesic_is_passable_and_no_longer_than_the_cells_lattice(x0, x1, y0, y1, ax, ay, bx, by):
    dem = tilted_block((x0, x1, y0, y1), n=21, interpolation="cubic")
    a, b = np.array([ax, ay]) * 10, np.array([bx, by]) * 10
    result = rmdijkstra.plan(dem, a, b, method="geodesic")
    assert result.diagnostics["converged"], result.diagnostics["reason"]
    assert not dem.blocked_segments(result.vertices[:-1], result.vertices[1:]).any()
    lattice = rmdijkstra.plan(dem, a, b, graph="lattice", cell_step=1)
    assert result.length <= lattice.length
    # Every contact is a corner of the block (on a plane nothing pulls the path along an edge but the fill's
    # pull next to the no-data, which the bicubic spline feels).
    corners = {tuple(p) for p in reflex_corners(dem).points}
    assert all(tuple(c["corner"]) in corners for c in result.diagnostics["contacts"] if "corner" in c)


def blobs_and_hills(seed, n, scale):
    """Random no-data blobs (a fifth of the cells) over six random hills, on an n x n raster ``scale`` wide,
    and two far-apart passable centres in the largest passable region."""
    from scipy.ndimage import binary_dilation, gaussian_filter, label

    rng = np.random.default_rng(seed)
    u = np.linspace(0, 1, n)
    U, V = np.meshgrid(u, u)
    hills = sum(
        rng.uniform(0.05, 0.3)
        * np.exp(-((U - rng.uniform()) ** 2 + (V - rng.uniform()) ** 2) / rng.uniform(0.005, 0.05))
        for _ in range(6)
    )
    noise = gaussian_filter(rng.standard_normal((n, n)), n / 15)
    mask = noise > np.quantile(noise, 0.8)
    regions, _ = label(~mask)
    largest = np.argmax(np.bincount(regions.ravel())[1:]) + 1
    centres = np.argwhere((regions == largest) & ~binary_dilation(mask, np.ones((3, 3), bool)))
    for _ in range(50):
        a, b = centres[rng.integers(len(centres))], centres[rng.integers(len(centres))]
        if np.hypot(*(a - b)) > 0.6 * n:
            break
    x = u * scale
    return RasterSurface(hills * scale, x=x, y=x, mask=mask), (x[a[1]], x[a[0]]), (x[b[1]], x[b[0]])


def test_round_a_chain_of_blobs_in_a_tiny_workspace_the_contacts_come_in_order():
    """A millimetre-wide raster whose route threads past a long blob. A piece cutting one end of the blob
    once took a corner from the blob's far end (the corners between the whole path and the corridor), the
    contacts came out of order, and the search failed; the corners a piece may take are those between it
    and the corridor between its own ends."""
    dem, a, b = blobs_and_hills(12, 50, 1e-3)
    result = rmdijkstra.plan(dem, a, b, method="geodesic")
    assert result.diagnostics["converged"], result.diagnostics["reason"]
    assert result.error_estimate < 1e-10
    assert not dem.blocked_segments(result.vertices[:-1], result.vertices[1:]).any()
    lattice = rmdijkstra.plan(dem, a, b, graph="lattice", cell_step=1)
    assert result.length < lattice.length
    assert len(result.diagnostics["contacts"]) >= 3
    # Each contact lies on the path, further along it than the one before.
    vertices = result.vertices
    along = np.r_[0.0, np.cumsum(np.hypot(*np.diff(vertices, axis=0).T))]
    reached = []
    for contact in result.diagnostics["contacts"]:
        point = np.asarray(contact.get("corner", contact.get("edge", [None])[0]), float).reshape(2)
        nearest = np.argmin(np.hypot(*(vertices - point).T))
        assert np.hypot(*(vertices[nearest] - point)) < 1e-9 * 1e-3
        reached.append(along[nearest])
    assert np.all(np.diff(reached) > 0)


@pytest.mark.slow
def test_round_an_l_shaped_block_on_a_bilinear_plane_the_estimate_stays_below_rtol():
    """The path passes 1e-6 from a cell's centre, where the bilinear creases cross: a break held at that
    corner once took its cost from a split 1e-6 from it (a lever of 1e-6) and claimed 6e-8, on a path exact
    to 1e-15, so it said it had not converged. The lever reaches the next break that holds something."""
    x = np.linspace(0, 10, 41)
    X, Y = np.meshgrid(x, x)
    ell = ((X > 3) & (X < 7) & (Y > 3) & (Y < 4.4)) | ((X > 5.6) & (X < 7) & (Y > 3) & (Y < 8))
    dem = RasterSurface(SLOPE[0] * X + SLOPE[1] * Y, x=x, y=x, mask=ell, interpolation="linear")
    a, b = (0.5, 9.0), (9.5, 0.5)
    result = rmdijkstra.plan(dem, a, b, method="geodesic")
    assert result.diagnostics["converged"], result.diagnostics["reason"]
    assert result.error_estimate < 1e-10
    exact = visibility_length(dem, a, b)
    assert abs(result.length - exact) <= max(result.error_estimate * exact, 1e-13 * exact)


def test_the_narrowest_passage_between_blocked_regions_by_hand():
    from rmdijkstra.geodesic.boundary import narrowest_passage

    def columns(blocked_columns):
        cells = np.zeros((8, 9), bool)
        cells[:, blocked_columns] = True
        return cells

    assert narrowest_passage(columns([0, 1, 5, 6])) == 3.0  # three passable columns between two walls
    assert narrowest_passage(columns([0, 1, 4, 5])) == 2.0
    assert narrowest_passage(columns([0, 1, 3, 4])) == 1.0
    assert narrowest_passage(columns([0])) == np.inf  # one region: no passage between two
    pinch = np.zeros((8, 8), bool)
    pinch[:4, :4] = pinch[4:, 4:] = True
    assert narrowest_passage(pinch) == 1.0


def test_the_geodesics_lattice_resolves_the_narrowest_passage():
    """Two walls on a raster of 1/6 cells with one passable cell between them, x in [5, 5 1/6]: the first
    lattice's spacing is half a cell at most (the terrain, a plane, would have it at 25 points a side)."""
    x = np.linspace(0, 10, 61)
    X, Y = np.meshgrid(x, x)
    walls = ((X > 1) & (X < 4.9) & (np.abs(Y - 5) < 1)) | ((X > 5.3) & (X < 9) & (np.abs(Y - 5) < 1))
    dem = RasterSurface(0.2 * X + 0.1 * Y, x=x, y=x, mask=walls)
    result = rmdijkstra.plan(dem, (5, 1), (5.1, 9), method="geodesic")
    assert 10 / (result.diagnostics["resolution"] - 1) <= 0.5 * 10 / 60
    assert result.diagnostics["converged"]
    assert not dem.blocked_segments(result.vertices[:-1], result.vertices[1:]).any()
    crossing = result.vertices[np.argmin(np.abs(result.vertices[:, 1] - 5))]
    assert 5.0 <= crossing[0] <= 5 + 1 / 6


def test_through_a_pinch_of_no_data_the_geodesic_finds_the_corridor():
    """Blobs on a millimetre-wide raster: the short route squeezes through a point where two blocked cells
    touch. No square lattice passes that point; the lattice on the cells does, and the geodesic takes it
    (it once took the only corridor a square lattice had, 14 % longer than the cells' lattice path)."""
    dem, a, b = blobs_and_hills(26, 70, 1e-3)
    result = rmdijkstra.plan(dem, a, b, method="geodesic")
    assert result.diagnostics["converged"] and result.error_estimate < 1e-10
    lattice = rmdijkstra.plan(dem, a, b, graph="lattice", cell_step=1)
    assert result.length < lattice.length
    corners = reflex_corners(dem)
    (pinch,) = corners.points[corners.quadrants.sum(axis=1) == 2]
    assert np.min(np.hypot(*(result.vertices - pinch).T)) < 1e-9 * 1e-3  # through that very point
    assert not dem.blocked_segments(result.vertices[:-1], result.vertices[1:]).any()


def test_a_corner_the_screening_released_and_needed_again_is_held():
    """The free path clips a blob's corner by 0.06 of a cell; the screened pieces' tangents there are off by
    0.7 degrees, enough to turn the 0.5-degree bend at the corner the wrong way: released, the path cut the
    cell, and it cycled. A corner that comes back is held; the full refinement bends round it."""
    dem, a, b = blobs_and_hills(30, 70, 10.0)
    result = rmdijkstra.plan(dem, a, b, method="geodesic")
    assert result.diagnostics["converged"] and result.error_estimate < 1e-10
    assert result.diagnostics["contacts"] == [{"corner": pytest.approx((6.376811594202899, 7.391304347826088))}]
    lattice = rmdijkstra.plan(dem, a, b, graph="lattice", cell_step=1)
    assert result.length < lattice.length


def test_a_corridor_that_failed_round_no_data_leaves_the_result_unconverged(monkeypatch):
    """Two blocks on a bicubic plane: between them is shortest. Made to fail there, the path round their
    top is the shortest measured, but not claimed converged: the failed corridor may hold a shorter one."""
    import importlib

    candidates = importlib.import_module("rmdijkstra.geodesic.candidates")
    impassable = importlib.import_module("rmdijkstra.geodesic.impassable")
    x = np.linspace(0, 10, 41)
    X, Y = np.meshgrid(x, x)
    blocks = ((X > 2.6) & (X < 4.4) & (Y > 1) & (Y < 6)) | ((X > 5.6) & (X < 7.4) & (Y > 4) & (Y < 9.2))
    dem = RasterSurface(0.3 * X + 0.1 * Y, x=x, y=x, mask=blocks)
    between = rmdijkstra.plan(dem, (1, 1), (9, 9), method="geodesic")
    assert between.diagnostics["converged"]
    assert between.diagnostics["contacts"] == [{"corner": (4.5, 1.0)}, {"corner": (7.5, 4.0)}]
    real = impassable.around_impassable

    def failing_between(surface, how, curve, corridor, *args, **kwargs):
        if corridor[np.argmin(np.abs(corridor[:, 0] - 5.0)), 1] < 8.0:  # between the blocks at x = 5
            return None, impassable.FAILURES[1]
        return real(surface, how, curve, corridor, *args, **kwargs)

    monkeypatch.setattr(candidates, "around_impassable", failing_between)
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="could not be refined"):
        over = rmdijkstra.plan(dem, (1, 1), (9, 9), method="geodesic")
    assert over.length > between.length and not over.diagnostics["converged"]
    assert not dem.blocked_segments(over.vertices[:-1], over.vertices[1:]).any()


def hill_beside_a_block():
    """A hill above a block's top edge (y = 5): the geodesic below the hill would dip into the block."""
    x = np.linspace(0, 10, 81)
    X, Y = np.meshgrid(x, x)
    heights = 4.0 * np.exp(-((X - 5) ** 2 + (Y - 6.3) ** 2) / 2.0)
    mask = (X > 2.9) & (X < 7.1) & (Y > 1.9) & (Y < 5.0)
    return RasterSurface(heights, x=x, y=x, mask=mask)


@pytest.mark.slow
def test_along_an_edge_the_path_meets_and_leaves_it_tangentially():
    dem = hill_beside_a_block()
    a, b = np.array([1.0, 5.3]), np.array([9.0, 5.3])
    result = rmdijkstra.plan(dem, a, b, method="geodesic")
    assert result.diagnostics["converged"] and result.error_estimate < 1e-10
    (contact,) = result.diagnostics["contacts"]
    (x1, y1), (x2, y2) = contact["edge"]
    assert y1 == y2 == 5.0 and 3.0 < x1 < 5.0 < x2 < 7.0  # inside the block's top edge, not at its corners
    free = dem.without_no_data

    def total(s1, s2):
        """The free pieces to and from the edge at s1 and s2, and the edge between: length, and whether
        the pieces stay on passable terrain."""
        into = refine(free, first_curve(np.array([a, (s1, 5.0)])), rtol=1e-12)
        out = refine(free, first_curve(np.array([(s2, 5.0), b])), rtol=1e-12)
        along = polyline_length(dem, np.array([[s1, 5.0], [s2, 5.0]]))
        passable = not enters_blocked(dem, into.curve) and not enters_blocked(dem, out.curve)
        return into.length + along + out.length, passable

    length, passable = total(x1, x2)
    assert passable and length == pytest.approx(result.length, rel=1e-11)
    # Meeting the edge earlier is longer; later, the pieces dip into the block.
    for step in (1e-2, 1e-3):
        earlier, passable = total(x1 - step, x2 + step)
        assert passable and earlier > result.length * (1 + 1e-12)
        _later, passable = total(x1 + step, x2 - step)
        assert not passable


@pytest.mark.slow
def test_the_readme_route_across_vancouver_island_converges_round_the_sea():
    import matplotlib.cbook as cbook

    dem = rmdijkstra.read_dem(cbook.get_sample_data("topobathy.npz", asfileobj=False), mask=lambda z: z < 0)
    start, goal = (234.8, 49.45), (235.9, 48.65)
    result = rmdijkstra.plan(dem, start, goal, method="geodesic")
    assert result.diagnostics["converged"] and result.error_estimate < 1e-10
    assert result.diagnostics["contacts"], "the straight route runs into the sea"
    assert not dem.blocked_segments(result.vertices[:-1], result.vertices[1:]).any()
    lattice = rmdijkstra.plan(dem, start, goal, graph="lattice")
    assert result.length < lattice.length < result.length * 1.03
    assert np.isfinite(result.profile(50).z).all()


def test_a_start_on_the_edge_of_no_data_and_a_goal_at_its_corner():
    dem = tilted_block((0.32, 0.66, 0.22, 0.77))
    a, b = np.array([3.0, 4.0]), np.array([6.75, 7.75])  # on the block's west edge; its north-east corner
    result = rmdijkstra.plan(dem, a, b, method="geodesic")
    assert result.diagnostics["converged"]
    assert result.length == pytest.approx(visibility_length(dem, a, b), rel=1e-12)


# -- the command line ----------------------------------------------------------------------------------------

from test_cli import run_json  # noqa: E402


@pytest.mark.slow
def test_cli_plans_the_geodesic_round_no_data_and_says_where(run, tmp_path):
    x = np.linspace(0.0, 10.0, 41)
    X, Y = np.meshgrid(x, x)
    heights = 0.3 * X + 0.2 * Y
    heights[(X > 3.2) & (X < 6.6) & (Y > 2.2) & (Y < 7.7)] = -1.0  # below --mask-below 0
    path = tmp_path / "block.npz"
    np.savez(path, elevation=heights, x=x, y=x)
    argv = [
        "plan",
        "--dem",
        str(path),
        "--mask-below",
        "0",
        "--interpolation",
        "linear",
        "--method",
        "geodesic",
        "--start",
        "1,5",
        "--goal",
        "9,5.5",
    ]
    status, out, err = run(argv)
    assert status == 0 and err == "", err
    assert "round no-data   2 corner(s), 0 edge(s) of impassable terrain" in out
    found = run_json(run, [*argv, "--json"])
    dem = tilted_block((0.32, 0.66, 0.22, 0.77))
    assert found["length"] == pytest.approx(visibility_length(dem, (1, 5), (9, 5.5)), rel=1e-13)
    assert [tuple(c["corner"]) for c in found["diagnostics"]["contacts"]] == [(3.0, 7.75), (6.75, 7.75)]
