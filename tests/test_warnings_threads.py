"""Warnings are per query: a query that holds its own back never takes another thread's with it.

The planner holds a slope-limited geodesic's free-geodesic warnings back until it knows whether that
geodesic is the answer. It used to do that with ``warnings.catch_warnings(record=True)``, which swaps the
warning machinery of the whole process: a warning said in another thread meanwhile went into the held
list and was dropped with it. The tests below force exactly that interleaving (a surface that stops the
geodesic's thread inside the held stretch until the other thread has warned) and record in the main thread,
as a user's logging would.
"""

from __future__ import annotations

import threading
import warnings

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra import _held_warnings
from rmdijkstra.surfaces import ExpressionSurface

# How long a thread waits for the other before the test fails instead of hanging.
_PATIENCE = 120.0

# z = 2x (63 deg) under a 20 deg limit binds: the answer is the switchback path, and the free geodesic's
# warnings are dropped. At rtol 1e-16 the switchback's own estimate (9e-15 there) misses it: it warns, once.
_STEEP, _ENDS, _BOUNDS = "2 * x", ((1.0, 5.0), (4.0, 5.0)), (0.0, 10.0, 0.0, 10.0)
_SWITCHBACK_WARNING = "the geodesic under the slope limit did not reach rtol=1e-16"
_GRAPH_WARNING = "rm-dijkstra: the path's graph cost"


class _Gated:
    """A surface that, once armed, stops the first thread that evaluates it until ``release`` is set."""

    def __init__(self, expression: str) -> None:
        self._surface = ExpressionSurface(expression)
        self.armed = False
        self.inside = threading.Event()
        self.release = threading.Event()

    def _gate(self) -> None:
        if self.armed:
            self.armed = False
            self.inside.set()
            assert self.release.wait(_PATIENCE), "the other thread never warned"

    def height(self, x, y):
        self._gate()
        return self._surface.height(x, y)

    def gradient(self, x, y):
        self._gate()
        return self._surface.gradient(x, y)


def _graph_query_that_warns() -> rmdijkstra.PlanResult:
    """Order-1 weights misjudge the one-peak's edges: the planner says the cost and the length differ."""
    s = rmdijkstra.scenario("one-peak")
    return rmdijkstra.plan(s.surface, s.start, s.goal, bounds=s.bounds, graph="knn", samples=200, rng=2, quadrature=1)


def test_a_warning_said_in_another_thread_while_a_geodesic_holds_its_own_back_arrives():
    surface = _Gated(_STEEP)
    planner = rmdijkstra.Planner(surface, bounds=_BOUNDS, method="geodesic", max_slope=20, rtol=1e-16)
    results, failures = {}, []

    def geodesic():
        try:
            surface.armed = True  # the query's first evaluation is inside its free geodesic
            results["geodesic"] = planner.query(*_ENDS)
        except BaseException as error:  # noqa: BLE001 - reported by the main thread
            failures.append(error)
            surface.inside.set()

    def graph():
        try:
            assert surface.inside.wait(_PATIENCE), "the geodesic never started"
            results["graph"] = _graph_query_that_warns()
        except BaseException as error:  # noqa: BLE001 - reported by the main thread
            failures.append(error)
        finally:
            surface.release.set()

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        threads = [threading.Thread(target=geodesic), threading.Thread(target=graph)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(2 * _PATIENCE)
    assert not failures, failures
    assert results["geodesic"].diagnostics["slope_limit"] == "binding"
    said = [str(w.message) for w in caught if issubclass(w.category, rmdijkstra.RMDijkstraWarning)]
    assert sum(m.startswith(_GRAPH_WARNING) for m in said) == 1, said  # the other thread's: lost before
    assert sum(m.startswith(_SWITCHBACK_WARNING) for m in said) == 1, said  # the geodesic's own
    assert len(said) == 2, said


def test_a_binding_limit_drops_the_free_geodesics_warnings_and_says_its_own():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = rmdijkstra.plan(_STEEP, *_ENDS, bounds=_BOUNDS, method="geodesic", max_slope=20, rtol=1e-16)
    assert result.diagnostics["slope_limit"] == "binding"
    assert [str(w.message)[: len(_SWITCHBACK_WARNING)] for w in caught] == [_SWITCHBACK_WARNING]
    assert caught[0].category is rmdijkstra.RMDijkstraWarning


def test_a_limit_that_does_not_bind_says_the_free_geodesics_warning_once_at_the_users_line():
    s = rmdijkstra.scenario("one-peak")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        limited = rmdijkstra.plan(
            s.surface, s.start, s.goal, bounds=s.bounds, method="geodesic", max_slope=60, rtol=1e-17
        )
    with warnings.catch_warnings(record=True) as free_caught:
        warnings.simplefilter("always")
        free = rmdijkstra.plan(s.surface, s.start, s.goal, bounds=s.bounds, method="geodesic", rtol=1e-17)
    assert limited.diagnostics["slope_limit"] == "not binding"
    assert limited.length == free.length
    assert [(w.category, str(w.message)) for w in caught] == [(w.category, str(w.message)) for w in free_caught]
    assert len(caught) == 1 and str(caught[0].message).startswith("geodesic refinement did not reach rtol=1e-17")
    assert caught[0].filename == __file__  # said again by the planner, still pointing at the user's line


def test_held_warnings_belong_to_their_own_thread():
    other_said, release = [], threading.Event()

    def other():
        _held_warnings.warn("from the other thread")
        release.set()

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with _held_warnings.held() as kept:
            _held_warnings.warn("held here")
            thread = threading.Thread(target=other)
            thread.start()
            assert release.wait(_PATIENCE)
            thread.join()
            other_said.extend(str(w.message) for w in caught)
        assert [w.message for w in kept] == ["held here"]
        assert other_said == ["from the other thread"]  # said at once, not held with this thread's
        _held_warnings.say(kept)
    assert [str(w.message) for w in caught] == ["from the other thread", "held here"]
    assert np.all([w.category is rmdijkstra.RMDijkstraWarning for w in caught])


def test_nested_holds_keep_to_the_innermost():
    with _held_warnings.held() as outer:
        with _held_warnings.held() as inner:
            _held_warnings.warn("inner")
        _held_warnings.say(inner)  # said again: into the outer hold
    assert [w.message for w in inner] == ["inner"] and [w.message for w in outer] == ["inner"]
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="^outer$"):
        _held_warnings.say([_held_warnings.HeldWarning("outer")])


def test_a_reproduction_run_keeps_its_own_warnings_and_not_another_threads(monkeypatch):
    """``run_task`` records its run's warnings as data (the JSON's ``warnings``); it used ``catch_warnings``
    too, so a warning another thread said meanwhile went into the run's record and never reached its own
    thread's handler. Here the run is held inside its plan until the other thread has warned."""
    from types import SimpleNamespace

    from rmdijkstra.errors import RMDijkstraWarning
    from rmdijkstra.paper import reproduce

    inside, release = threading.Event(), threading.Event()

    def plan(*_args, **_kwargs):
        inside.set()
        assert release.wait(_PATIENCE), "the other thread never warned"
        _held_warnings.warn("the run's own warning")
        return SimpleNamespace(length=2.0, graph_cost=2.0, timings={"total": 0.0})

    monkeypatch.setattr(reproduce, "scenario", lambda name: SimpleNamespace(plan=plan, samples=10))
    task = reproduce.Task("paper", "one-peak", "dijkstra", "knn", 0, 10, None)
    records, failures = [], []

    def run():
        try:
            records.append(reproduce.run_task(task))
        except BaseException as error:  # noqa: BLE001 - reported by the main thread
            failures.append(error)
            inside.set()

    def other():
        assert inside.wait(_PATIENCE), "the run never started"
        warnings.warn("another thread's warning", RMDijkstraWarning, stacklevel=1)
        release.set()

    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        threads = [threading.Thread(target=run), threading.Thread(target=other)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(_PATIENCE)
    assert not failures, failures
    assert records[0]["warnings"] == ["the run's own warning"]
    assert [str(w.message) for w in seen] == ["another thread's warning"]
