"""The hilly rasters among a hundred polygons on which the search round obstacles once failed to settle, each
tested at the unit where its bug lived: one corridor's screening (:func:`~rmdijkstra.geodesic.impassable.
around_impassable` with :func:`~rmdijkstra.geodesic.refine.screen`, as the corridor ranking runs it).

Each input was recorded once from the end-to-end plan of test_obstacle_geodesic's hilly-raster test (the
corridor's lattice path and the screening's options, in tests/data/obstacle_regressions/; the raster and the
polygons are regenerated from their size and seed): ``python tests/data/record_obstacle_regressions.py record``.
Each test fails with its fix reverted: ``python tests/data/record_obstacle_regressions.py reverts`` undoes each
fix in turn (the replacements are there, named by the fix's commit) and runs the test against it.

What a screening of these corridors must do, as the end-to-end test asked of the plan: settle (its contacts
hold the path: the search is kept among the query's settled ones; on 300^2, seed 5, they do not, and the path
must be handed on all the same), keep out of the polygons to rounding, bend only round polygon vertices, and
come out shorter than the corridor's lattice path, on the same path as recorded: held by the same polygon
corners, along the same polygon edges, and as long to the screening's own tolerance. (Its length alone cannot
tell: where numpy's AVX-512 kernels round differently from the AVX2 ones the cases were recorded with, the 400^2
case stops 1.6e-7 shorter, and another path between the same contacts differs by 1e-7 and more.)

Beside them: the search's stop where its contacts come back (which only the end-to-end cases once here reached),
and the ranking's count of the costlier nodes a ring encloses (:class:`~rmdijkstra.geodesic.finder._RowIndex`).
Each test takes under 2 s.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
import shapely

from rmdijkstra.geodesic.candidates import corridor_start, screened
from rmdijkstra.geodesic.impassable import _SETTLED, _End, around_impassable
from rmdijkstra.geodesic.polygons import polygon_boundary
from rmdijkstra.geodesic.refine import screen
from rmdijkstra.limits import as_obstacles
from rmdijkstra.metric import polyline_length
from support import hilly_ends, hilly_raster, scattered_obstacles

DATA = Path(__file__).parent / "data" / "obstacle_regressions"
EXTENT = 5000.0
BOUNDS = (0.0, EXTENT, 0.0, EXTENT)
# A path held at a corner touches the polygon: it may lie this fraction of the workspace inside (rounding).
ROUNDING_DEPTH = 1e-9
# Points along a screened curve at which it is checked against the polygons.
CHECK_POINTS = 4001


@functools.cache
def terrain(n: int, seed: int) -> tuple:
    """The hilly n x n raster, its hundred polygons (Obstacles) and their boundary, as the planner builds them (once
    per case)."""
    dem = hilly_raster(n)
    obstacles = as_obstacles(scattered_obstacles(hilly_ends(dem), seed=seed), BOUNDS)
    return dem, obstacles, polygon_boundary(dem, obstacles, BOUNDS)


def recorded(name: str) -> dict:
    """A recorded case: n, seed, call, corridor (m, 2), options (a dict), length, settled, contacts (k, 4)."""
    with np.load(DATA / f"{name}.npz") as saved:
        case = dict(saved)
    case["options"] = dict(zip(case.pop("option_names").tolist(), case.pop("option_values").tolist()))
    return case


def start_curve(case: dict):
    """The screening's first curve: along the corridor's polyline at its surface arc length, as the ranking lays it."""
    dem = terrain(int(case["n"]), int(case["seed"]))[0]
    return corridor_start(dem, case["corridor"])[1]


def screening(name: str) -> tuple:
    """The recorded corridor screened round the polygons with a fresh cache: (found, failure, pieces, case)."""
    case = recorded(name)
    boundary = terrain(int(case["n"]), int(case["seed"]))[2]
    pieces: dict = {}
    found, failure = around_impassable(
        boundary, screen, start_curve(case), case["corridor"], BOUNDS, pieces=pieces, **case["options"]
    )
    return found, failure, pieces, case


def contact_rows(found) -> np.ndarray:
    """What holds a screened path, (k, 4) in lexicographic order: a polygon corner as (x, y, NaN, NaN), a polygon
    edge it runs along as that edge's two vertices (x0, y0, x1, y1), not where the path meets and leaves it (which
    the screening's tolerance decides); (0, 4) when nothing holds it."""
    rows = []
    for entry in [] if found is None or found.contacts is None else found.contacts.entries[1:-1]:
        if isinstance(entry, _End):
            if not entry.leaving:
                edge = entry.edge
                rows.append((*edge.point(edge.ends[0]), *edge.point(edge.ends[1])))
        else:
            rows.append((*entry.point, np.nan, np.nan))
    rows_array = np.array(rows, float).reshape(-1, 4)
    return rows_array[np.lexsort(rows_array.T[::-1])]


def settled(found, pieces: dict) -> bool:
    """Whether the search that gave ``found`` settled: it is kept among the query's settled searches."""
    return found is not None and any(kept is found for kept in pieces.get(_SETTLED, {}).values())


def assert_a_passable_path_shorter_than_the_lattices(found, case: dict) -> None:
    """Held by the polygons, out of them to rounding, bent round their vertices only, shorter than the corridor's
    lattice path, and the path recorded."""
    dem, obstacles, _ = terrain(int(case["n"]), int(case["seed"]))
    assert found is not None and found.contacts is not None and found.contacts.key  # the polygons hold it
    # Its points, not the chords between them (a chord across a corner it bends round cuts the polygon).
    points = np.vstack([found.curve(np.linspace(0.0, 1.0, CHECK_POINTS)), found.curve.nodes])
    assert not shapely.contains_xy(obstacles.geometry.buffer(-ROUNDING_DEPTH * EXTENT), *points.T).any()
    rings = [ring for part in shapely.get_parts(obstacles.geometry) for ring in (part.exterior, *part.interiors)]
    vertices = np.vstack([np.asarray(ring.coords) for ring in rings])
    corners = np.array([c["corner"] for c in found.contacts.described() if "corner" in c]).reshape(-1, 2)
    assert all(np.min(np.hypot(*(vertices - c).T)) == 0.0 for c in corners)
    assert found.length < polyline_length(dem, case["corridor"], warn=False)
    assert np.array_equal(contact_rows(found), case["contacts"], equal_nan=True)
    assert found.length == pytest.approx(float(case["length"]), rel=case["options"]["rtol"])


def test_a_new_edges_end_that_turns_the_next_piece_back_in_slides_first():
    """200^2, seed 0, the first corridor (6d4dabf): a new edge's ends are where the piece it replaced crossed it,
    at an angle, and the free piece from there turned straight back into the obstacle where no corner or edge
    could hold it; the search gave up (and the plan kept the lattice's path) until that edge's ends slid first.
    With ``_slid_beside`` giving None (the fix undone) the screening returns None, "no corner or edge ... could
    hold it" (checked by ``record_obstacle_regressions.py reverts``)."""
    found, failure, pieces, case = screening("hilly200-seed0-call0")
    assert failure == "" and settled(found, pieces)
    assert_a_passable_path_shorter_than_the_lattices(found, case)


def test_two_stretches_of_one_run_side_by_side_are_one_contact():
    """250^2, seed 4, the first corridor (39b53a2, the search's half; the polygon boundary's half is
    test_obstacle_geodesic's test_a_vertex_on_a_straight_run_...): an edge found where the path leaves a stretch
    of the same run of a polygon's boundary lengthens that stretch; two stretches side by side were slid one by
    one, through paths up to 0.3 % longer, and never settled (28 s, unconverged). With ``_same_run`` always False
    (the fix undone) this screening does not settle (checked by ``record_obstacle_regressions.py reverts``)."""
    found, failure, pieces, case = screening("hilly250-seed4-call0")
    assert failure == "" and settled(found, pieces)
    assert_a_passable_path_shorter_than_the_lattices(found, case)


def test_a_screenings_settled_path_may_measure_up_to_its_rtol_longer():
    """250^2, seed 4, the second corridor (6d4dabf, the second half of 200^2 seed 0's fix): a screening's pieces
    are resolved to its rtol only, and its slide to the tangent points settled on a path that measured longer
    than one it had measured before by less than that (here 1.3e-7; 4e-6 on a 1000^2 raster), which the search
    took for a path that did not settle. With ``_allowance`` the rounding for screenings too (the fix undone) this
    search does not settle (checked by ``record_obstacle_regressions.py reverts``)."""
    found, failure, pieces, case = screening("hilly250-seed4-call1")
    assert failure == "" and settled(found, pieces)
    assert_a_passable_path_shorter_than_the_lattices(found, case)


def test_a_screening_whose_contacts_do_not_settle_hands_on_its_shortest_passable_path():
    """300^2, seed 5, the best corridor (2f66d18): this screening's contacts do not settle, and the ranking dropped
    its corridor to its lattice polyline (0.4 % longer); the screening now hands its shortest passable path to the
    full refinement, which searches the contacts again from it (and converges: test_obstacle_geodesic's end-to-end
    case 300^2-seed5 holds that). Tested through the ranking's screen of one corridor
    (:func:`~rmdijkstra.geodesic.candidates.screened`). With ``_unsettled`` as before (the fix undone) it gives
    None and the reason the contacts did not settle (checked by ``record_obstacle_regressions.py reverts``)."""
    case = recorded("hilly300-seed5-call0")
    dem, _, boundary = terrain(int(case["n"]), int(case["seed"]))
    length, curve = corridor_start(dem, case["corridor"])
    pieces: dict = {}
    found, failure = screened(dem, curve, length, BOUNDS, case["corridor"], pieces, boundary)
    assert failure == "" and found is not None and found.reason == ""
    assert not settled(found, pieces)  # (the case in point: the screening's own search did not settle)
    assert_a_passable_path_shorter_than_the_lattices(found, case)


def test_a_sliding_ends_trial_pieces_start_from_the_piece_they_move():
    """400^2, seed 0, the second corridor (2f66d18): an edge end's trial pieces, while it slides, start from the
    piece they move; from the gap's first shape, on rippled terrain, one refined onto another geodesic between
    the same ends, which comes at the edge from inside, and the search cycled. With the trial pieces started from
    the gaps' first shapes (the fix undone) this search does not settle (checked by
    ``record_obstacle_regressions.py reverts``)."""
    found, failure, pieces, case = screening("hilly400-seed0-call1")
    assert failure == "" and settled(found, pieces)
    assert_a_passable_path_shorter_than_the_lattices(found, case)


def test_a_search_whose_contacts_come_back_stops_there(monkeypatch):
    """200^2, seed 0, the twelfth corridor: its screening's contacts come back to a set it met before, and the
    search stops there (a cycle would only repeat; the stop is reached by no other test), unsettled, with the
    shortest passable path it measured. No set of contacts (with the corners held from then on) is built twice.
    With every state made new (``frozenset`` in geodesic.impassable replaced, so none is met twice) the search
    goes on round the cycle and builds a state again (checked by ``record_obstacle_regressions.py reverts``)."""
    from rmdijkstra.geodesic import impassable

    built = []

    class Counted(impassable._Path):
        def __init__(self, search, contacts):
            built.append((contacts.key, tuple(sorted(search.returned))))
            super().__init__(search, contacts)

    monkeypatch.setattr(impassable, "_Path", Counted)
    found, failure, pieces, case = screening("hilly200-seed0-call11")
    assert failure == "" and found is not None and found.reason == "" and not settled(found, pieces)
    assert len(built) == len(set(built))
    assert_a_passable_path_shorter_than_the_lattices(found, case)


def test_the_rankings_costlier_nodes_inside_a_ring_are_counted_by_row_as_matplotlib_finds_them():
    """The corridor ranking indexes its lattice's nodes once (:class:`~rmdijkstra.geodesic.finder._RowIndex`) and
    asks, for each path and curve, whether the ring they make encloses any of the costlier nodes (a subset of the
    keys, sorted): against matplotlib's point-in-polygon test of those nodes, on rings through lattice nodes (a
    lattice path's vertices lie on the rows) and through points between them (a refined curve's)."""
    from matplotlib.path import Path as Ring

    from rmdijkstra.geodesic.finder import _RowIndex

    rng = np.random.default_rng(7)
    grid = np.linspace(0.0, 5000.0, 41)
    ends = [[251.3, 262.9], [4750.1, 4500.7]]  # a start and a goal off the lattice, as the ranking's nodes end
    nodes = np.vstack([np.column_stack([c.ravel() for c in np.meshgrid(grid, grid)]), ends])
    index = _RowIndex(nodes)
    for _ in range(40):
        costlier = rng.random(len(nodes)) < 0.3
        lattice_path = nodes[np.sort(rng.choice(len(grid) ** 2, int(rng.integers(2, 12)), replace=False))]
        curve = rng.uniform(0.0, 5000.0, (int(rng.integers(2, 30)), 2))
        ring = np.vstack([lattice_path, curve])
        # Nodes on the ring count either way: none is asked about here.
        on_ring = (nodes[:, None, :] == lattice_path[None]).all(axis=2).any(axis=1)
        asked = costlier & ~on_ring
        inside = Ring(ring).contains_points(nodes[asked])
        assert index.encloses(ring, np.sort(index.keys[asked])) == inside.any()
        for node in np.flatnonzero(asked)[:20]:  # one node at a time
            assert index.encloses(ring, index.keys[node : node + 1]) == Ring(ring).contains_point(nodes[node])
    # No costlier node, or no ring (a path and a curve that meet in one segment): nothing is enclosed.
    assert not index.encloses(ring, index.keys[:0])
    assert not index.encloses(ring[:2], np.sort(index.keys))


def test_the_rankings_uncovered_nodes_are_those_farther_than_the_separation_from_every_covered_point():
    """The corridor ranking measures each open node only against the points covered since it was last measured
    (:meth:`~rmdijkstra.geodesic.finder.CorridorFinder._uncovered`), the nodes measured last in a tree of those
    alone, others (under a threshold that rose) against every batch: against every node's distance to every
    covered point, with thresholds that rise and fall and covers between them."""
    from scipy.sparse import coo_matrix
    from scipy.spatial.distance import cdist

    from rmdijkstra.geodesic.finder import CorridorFinder, _dense

    side = 25
    x, y = np.meshgrid(np.arange(side, dtype=float), np.arange(side, dtype=float))
    nodes = np.column_stack([x.ravel(), y.ravel()])
    i, j = np.nonzero(cdist(nodes, nodes) <= np.sqrt(2.0) + 1e-9)  # the 8-neighbour lattice, both ways
    keep = i != j
    i, j = i[keep], j[keep]
    middle = 0.5 * (nodes[i] + nodes[j])  # a cost that varies over the lattice, the same each way
    weights = np.hypot(*(nodes[i] - nodes[j]).T) * (1.0 + 0.3 * np.sin(middle[:, 0]) * np.cos(middle[:, 1] / 3))
    graph = coo_matrix((weights, (i, j)), shape=(len(nodes),) * 2).tocsr()
    finder = CorridorFinder(nodes, graph, 0, len(nodes) - 1, 1.0)
    separation = 2.5  # _CORRIDOR_SEPARATION lattice spacings
    rng = np.random.default_rng(3)
    covered = []
    for step in range(40):
        for _ in range(max(int(step == 0), int(rng.integers(0, 3)))):  # none, one or two covers between queries
            line = rng.uniform(0.0, side - 1.0, (int(rng.integers(2, 5)), 2))
            finder.cover(line)
            covered.append(_dense(line, 0.5))
        threshold = finder.best * (1.0 + rng.uniform(0.0, 0.6))
        points = np.vstack(covered)
        nearest = cdist(nodes, points).min(axis=1)
        # Far where no covered point lies within the separation.
        far = (finder.through <= threshold) & (nearest > separation)
        assert finder._uncovered(threshold).tolist() == np.flatnonzero(far).tolist()
