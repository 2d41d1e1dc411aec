"""Record the inputs of tests/test_obstacle_regressions.py from the end-to-end runs, and check that each of its
tests fails with its fix reverted.

    python tests/data/record_obstacle_regressions.py record    # rewrites tests/data/obstacle_regressions/*.npz
    python tests/data/record_obstacle_regressions.py reverts   # each test with its fix undone: every one must fail

(with ``PYTHONPATH=src``). Each case is one call of
:func:`~rmdijkstra.geodesic.impassable.around_impassable` (a corridor's screening among the hundred polygons)
in the plan of test_obstacle_geodesic's hilly-raster test on an n x n raster among the obstacles of ``seed``: the
``call``-th one. Kept: the corridor's lattice path (its points, (m, 2)), the screening's options, and what the
call gives on its own (a fresh cache of pieces): its length, its contacts (the polygon corners and edges that
hold it) and whether they settled. The raster and the
polygons are regenerated from (n, seed) by tests/support.py.
"""

from __future__ import annotations

import inspect
import sys
import traceback
import warnings
from dataclasses import replace
from pathlib import Path
from unittest import mock

import numpy as np
import pytest

TESTS = Path(__file__).resolve().parents[1]
DATA = TESTS / "data" / "obstacle_regressions"
sys.path.insert(0, str(TESTS))

# name: (n, seed, call)
CASES = {
    "hilly200-seed0-call0": (200, 0, 0),
    "hilly200-seed0-call11": (200, 0, 11),
    "hilly250-seed4-call0": (250, 4, 0),
    "hilly250-seed4-call1": (250, 4, 1),
    "hilly300-seed5-call0": (300, 5, 0),
    "hilly400-seed0-call1": (400, 0, 1),
}


def _calls(n: int, seed: int) -> list:
    """Every around_impassable call of the end-to-end plan: (how, options, corridor, start nodes, contacts given)."""
    import rmdijkstra
    import rmdijkstra.geodesic.candidates as candidates
    from support import hilly_ends, hilly_raster, scattered_obstacles

    calls = []
    original = candidates.around_impassable

    def hooked(boundary, how, curve, corridor, bounds=None, *, contacts=None, pieces=None, **options):
        calls.append((how.__name__, dict(options), np.array(corridor, float), curve.nodes.copy(), contacts is not None))
        return original(boundary, how, curve, corridor, bounds, contacts=contacts, pieces=pieces, **options)

    dem = hilly_raster(n)
    start, goal = hilly_ends(dem)
    with mock.patch.object(candidates, "around_impassable", hooked), warnings.catch_warnings():
        warnings.simplefilter("error")  # the end-to-end test's own check: converged, no warning
        rmdijkstra.plan(dem, start, goal, method="geodesic", obstacles=scattered_obstacles([start, goal], seed=seed))
    return calls


def record() -> None:
    import test_obstacle_regressions as regressions

    DATA.mkdir(parents=True, exist_ok=True)
    for name, (n, seed, call) in CASES.items():
        how, options, corridor, nodes, given = _calls(n, seed)[call]
        assert how == "screen" and not given, (name, how, given)  # a screening from the corridor's own curve
        names, values = zip(*sorted(options.items()))
        np.savez_compressed(
            DATA / f"{name}.npz",
            n=n,
            seed=seed,
            call=call,
            corridor=corridor,
            option_names=np.array(names),
            option_values=np.array(values, float),
            length=np.nan,
            settled=False,
            contacts=np.empty((0, 4)),
        )
        found, _, pieces, case = regressions.screening(name)
        assert np.array_equal(regressions.start_curve(case).nodes, nodes)  # the pipeline's own first curve
        with np.load(DATA / f"{name}.npz") as saved:
            kept = dict(saved)
        kept.update(
            length=np.nan if found is None else found.length,
            settled=regressions.settled(found, pieces),
            contacts=regressions.contact_rows(found),
        )
        np.savez_compressed(DATA / f"{name}.npz", **kept)
        print(f"{name}: {len(corridor)} corridor points, length {kept['length']!r}, settled {kept['settled']}")


def _old_unsettled(best, reason):
    """_unsettled before 2f66d18: a screening whose contacts did not settle gave its best with the reason, and
    the corridor was dropped to its lattice polyline."""
    if best is None:
        return None, reason
    return replace(best, converged=False, error_estimate=np.inf, reason=reason), ""


def _old_slid(search, path, k):
    """_slid before 2f66d18: the trial pieces start from the gaps' first shapes, not from the pieces they move."""
    from rmdijkstra.geodesic import impassable as imp

    contacts = path.contacts
    edge = contacts.entries[k].edge
    before, after = path.points[k - 1], path.points[k + 2]
    shape_in, shape_out = contacts.shapes[k - 1], contacts.shapes[k + 1]  # (the fix: _dense(path.curve(k +- 1)))

    def arriving(s):
        piece = search.piece(before, edge.point(s), shape_in)
        return edge.across(-imp._unit(search.free, edge.point(s), -piece.curve.derivative(1.0), search.extent))

    def leaving(s):
        piece = search.piece(edge.point(s), after, shape_out)
        return edge.across(-imp._unit(search.free, edge.point(s), piece.curve.derivative(0.0), search.extent))

    enter = imp._tangent_point(arriving, edge.enter, edge.ends[0], edge.leave, search.extent)
    leave = imp._tangent_point(leaving, edge.leave, edge.ends[1], edge.enter, search.extent)
    if enter is None or leave is None:
        return imp._without_edge(contacts, k)
    (enter, enter_cost), (leave, leave_cost) = enter, leave
    if (leave - enter) * (edge.ends[1] - edge.ends[0]) <= 0:
        return imp._without_edge(contacts, k)
    if enter == edge.enter and leave == edge.leave:
        return None
    contacts = contacts.copy()
    moved = contacts.entries[k].edge
    moved.enter, moved.leave, moved.cost = enter, leave, enter_cost + leave_cost
    contacts.shapes[k] = np.array([moved.point(enter), moved.point(leave)])
    return contacts


def _reverts() -> dict:
    """Each test's fix undone, as replacements of geodesic.impassable's functions (the code moved on since the
    fixes; each replacement is the fixed line's old form)."""
    from rmdijkstra.geodesic import impassable as imp

    return {
        # 6d4dabf: a gap that crosses no run, beside an edge, slides that edge's ends first (it gave up before).
        "test_a_new_edges_end_that_turns_the_next_piece_back_in_slides_first": {"_slid_beside": lambda *a: None},
        # 39b53a2: an edge found beside a stretch of the same run lengthens that stretch.
        "test_two_stretches_of_one_run_side_by_side_are_one_contact": {"_same_run": lambda a, b: False},
        # 6d4dabf: a screening's settled path may measure up to its rtol longer than one it measured before.
        "test_a_screenings_settled_path_may_measure_up_to_its_rtol_longer": {
            "_allowance": lambda search, found: imp._SAME_LENGTH
        },
        # 2f66d18: a screening whose contacts did not settle hands on its shortest passable path.
        "test_a_screening_whose_contacts_do_not_settle_hands_on_its_shortest_passable_path": {
            "_unsettled": _old_unsettled
        },
        # 2f66d18: a sliding end's trial pieces start from the piece they move.
        "test_a_sliding_ends_trial_pieces_start_from_the_piece_they_move": {"_slid": _old_slid},
        # (no fix: the stop at contacts met twice, which only the dropped end-to-end cases reached) every state
        # made new, so that none is ever met twice.
        "test_a_search_whose_contacts_come_back_stops_there": {"frozenset": lambda returned: object()},
    }


def reverts() -> int:
    import test_obstacle_regressions as regressions
    from rmdijkstra.geodesic import impassable as imp

    failures = 0
    for test, patches in _reverts().items():
        function = getattr(regressions, test)
        with pytest.MonkeyPatch.context() as monkeypatch:  # (for the tests that take one)
            arguments = {"monkeypatch": monkeypatch} if "monkeypatch" in inspect.signature(function).parameters else {}
            function(**arguments)  # passes as it is
        with mock.patch.multiple(imp, create=True, **patches), pytest.MonkeyPatch.context() as monkeypatch:
            arguments = {"monkeypatch": monkeypatch} if arguments else {}
            try:
                function(**arguments)
            except AssertionError as error:
                frames = [f for f in traceback.extract_tb(error.__traceback__) if f.filename == regressions.__file__]
                print(f"{test}: fails with its fix reverted, at line {frames[-1].lineno}: {frames[-1].line}")
                continue
        failures += 1
        print(f"{test}: PASSES WITH ITS FIX REVERTED")
    return failures


if __name__ == "__main__":
    if sys.argv[1:] == ["record"]:
        record()
    elif sys.argv[1:] == ["reverts"]:
        sys.exit(reverts())
    else:
        sys.exit(__doc__)
