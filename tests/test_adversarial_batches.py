"""Adversarial batches (issue 25, items 9 and 10): a bad pair fails in its own place, wherever the batch runs;
a scheduler that accepts the connection and never answers is a clear, bounded error.

Every result kept is compared with the same query run on its own, float for float; every error by its
class and message (the index, the point, the address and the limit).
"""

import logging
import socket
import threading
import time
from contextlib import contextmanager

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

import rmdijkstra
from rmdijkstra import InvalidValueError, NoPathError, plan_many
from rmdijkstra import batch as batch_module

distributed = pytest.importorskip("dask.distributed")

BOUNDS = (0.0, 10.0, 0.0, 10.0)
GOOD = [((1.0, 1.0), (9.0, 9.0)), ((2.0, 8.0), (8.0, 2.0)), ((1.0, 5.0), (9.0, 5.0))]
NAN = float("nan")
# (a bad pair put between good ones, the message its error must carry)
BAD_PAIRS = {
    "start outside": (((12.0, 1.0), (9.0, 9.0)), r"pairs\[1\] start \(12.0, 1.0\) is outside the bounds"),
    "goal outside": (((1.0, 1.0), (5.0, -3.0)), r"pairs\[1\] goal \(5.0, -3.0\) is outside the bounds"),
    "start in an obstacle": (((5.0, 5.0), (9.0, 9.0)), r"pairs\[1\] start \(5.0, 5.0\) is inside an obstacle"),
    "goal in an obstacle": (((1.0, 1.0), (4.5, 5.5)), r"pairs\[1\] goal \(4.5, 5.5\) is inside an obstacle"),
    "NaN start": (((NAN, 1.0), (9.0, 9.0)), r"pairs\[1\] start must be finite, got \(nan, 1.0\)"),
    "NaN goal": (((1.0, 1.0), (9.0, NAN)), r"pairs\[1\] goal must be finite, got \(9.0, nan\)"),
    "infinite goal": (((1.0, 1.0), (float("inf"), 2.0)), r"pairs\[1\] goal must be finite"),
}
WHERE = {"serial": {}, "pool": {"jobs": 2}}


@pytest.fixture(scope="module")
def planner():
    return rmdijkstra.Planner(
        "sin(x / 2) * cos(y / 3)",
        bounds=BOUNDS,
        graph="knn",
        samples=300,
        rng=0,
        obstacles=[box(4.0, 4.0, 6.0, 6.0)],
        progress=False,
    )


@pytest.fixture(scope="module")
def alone(planner):
    """Each good pair's result, queried on its own."""
    return [planner.query(start, goal) for start, goal in GOOD]


def same(a, b) -> None:
    assert a.length == b.length and a.graph_cost == b.graph_cost
    np.testing.assert_array_equal(a.vertices, b.vertices)


def with_bad(pair):
    return [GOOD[0], pair, GOOD[1], GOOD[2]]


@pytest.mark.parametrize("where", list(WHERE))
@pytest.mark.parametrize("case", list(BAD_PAIRS))
def test_errors_return_puts_a_bad_pair_in_its_place(planner, alone, case, where):
    pair, message = BAD_PAIRS[case]
    results = planner.query_many(with_bad(pair), errors="return", progress=False, **WHERE[where])
    assert len(results) == 4
    assert isinstance(results[1], InvalidValueError)
    with pytest.raises(InvalidValueError, match=message):
        raise results[1]
    for kept, expected in zip([results[0], results[2], results[3]], alone):
        same(kept, expected)


@pytest.mark.parametrize("where", list(WHERE))
@pytest.mark.parametrize("case", ["start outside", "goal in an obstacle", "NaN start"])
def test_errors_raise_raises_a_bad_pair_after_the_others_ran_naming_its_index(planner, alone, case, where):
    pair, message = BAD_PAIRS[case]
    with pytest.raises(InvalidValueError, match=message + r".*; pair 1 of 4") as caught:
        planner.query_many(with_bad(pair), progress=False, **WHERE[where])
    error = caught.value
    assert error.index == 1 and error.results[1] is error
    for kept, expected in zip([error.results[0], error.results[2], error.results[3]], alone):
        same(kept, expected)


def test_several_bad_pairs_each_in_its_place_and_the_count_of_the_others(planner, alone):
    pairs = [BAD_PAIRS["NaN start"][0], GOOD[0], BAD_PAIRS["goal outside"][0], BAD_PAIRS["start in an obstacle"][0]]
    results = planner.query_many(pairs, errors="return", progress=False)
    assert [type(r).__name__ for r in results] == [
        "InvalidValueError",
        "PlanResult",
        "InvalidValueError",
        "InvalidValueError",
    ]
    assert "pairs[0] start must be finite" in str(results[0]) and "pairs[2] goal" in str(results[2])
    assert "pairs[3] start (5.0, 5.0) is inside an obstacle" in str(results[3])
    same(results[1], alone[0])
    with pytest.raises(
        InvalidValueError,
        match=r"pairs\[0\] start must be finite.*pair 0 of 4; 2 other run\(s\) "
        r"failed too",
    ):
        planner.query_many(pairs, progress=False)


def test_every_pair_bad_runs_nothing_and_returns_every_error(planner, monkeypatch):
    def no_search(*args, **kwargs):
        raise AssertionError("a refused pair was searched")

    monkeypatch.setattr(type(planner), "_query", no_search)
    pairs = [BAD_PAIRS["NaN goal"][0], BAD_PAIRS["start outside"][0]]
    results = planner.query_many(pairs, errors="return", progress=False, jobs=2)
    assert all(isinstance(r, InvalidValueError) for r in results)
    assert "pairs[0] goal must be finite" in str(results[0]) and "pairs[1] start (12.0, 1.0)" in str(results[1])


def test_a_bad_pair_and_a_disconnected_one_with_on_no_path_none(planner):
    walled = rmdijkstra.Planner(
        "0 * x", bounds=BOUNDS, graph="knn", samples=300, rng=0, progress=False, obstacles=[box(4.0, -1.0, 6.0, 11.0)]
    )  # a wall across: no path from left to right
    pairs = [((1.0, 1.0), (9.0, 9.0)), ((1.0, 1.0), (3.0, 9.0)), ((NAN, 0.0), (1.0, 1.0))]
    results = walled.query_many(pairs, on_no_path="none", errors="return", progress=False)
    assert results[0] is None and results[1].length > 0 and isinstance(results[2], InvalidValueError)
    returned = walled.query_many(pairs, errors="return", progress=False)
    assert isinstance(returned[0], NoPathError) and isinstance(returned[2], InvalidValueError)


def test_a_malformed_pairs_array_is_still_refused_before_any_work(planner):
    with pytest.raises(InvalidValueError, match=r"pairs must be a \(q, 2, 2\) array .* got shape \(2, 3, 2\)"):
        planner.query_many(np.zeros((2, 3, 2)), errors="return")
    with pytest.raises(InvalidValueError, match=r"pairs must be a \(q, 2, 2\) array of \(start, goal\) points"):
        planner.query_many([((0, 0), (1, "a"))], errors="return")


def test_a_generator_of_pairs_with_a_bad_one(planner, alone):
    results = planner.query_many(
        (pair for pair in with_bad(BAD_PAIRS["goal outside"][0])), errors="return", progress=False
    )
    assert isinstance(results[1], InvalidValueError) and len(results) == 4
    same(results[0], alone[0])


# ---------------------------------------------------------------------------------------------- plan_many


def task(**changes):
    return {
        "surface": "sin(x / 2) * cos(y / 3)",
        "start": (1.0, 1.0),
        "goal": (9.0, 9.0),
        "bounds": BOUNDS,
        "graph": "knn",
        "samples": 200,
        "rng": 0,
        **changes,
    }


@pytest.mark.parametrize("where", list(WHERE))
@pytest.mark.parametrize(
    "bad, message",
    [
        ({"goal": (1.0, NAN)}, r"tasks\[1\] goal must be finite"),
        ({"start": (1.0, 2.0, 3.0)}, r"tasks\[1\] start must be a point \(x, y\) of two numbers"),
        ({"start": (50.0, 50.0)}, r"start \(50.0, 50.0\) is outside the bounds"),
    ],
    ids=["NaN goal", "three coordinates", "outside"],
)
def test_plan_many_puts_a_bad_task_in_its_place_too(bad, message, where):
    tasks = [task(), task(**bad), task(rng=1)]
    results = plan_many(tasks, errors="return", progress=False, **WHERE[where])
    assert isinstance(results[1], InvalidValueError)
    with pytest.raises(InvalidValueError, match=message):
        raise results[1]
    assert results[2].length == rmdijkstra.plan(**tasks[2]).length
    with pytest.raises(InvalidValueError, match=message + r".*task 1 of 3") as caught:
        plan_many(tasks, progress=False, **WHERE[where])
    assert caught.value.index == 1 and caught.value.results[0].length == results[0].length


# ------------------------------------------------------------------------------------ item 9: hanging schedulers


@contextmanager
def silent_listener():
    """A TCP listener on 127.0.0.1 that accepts every connection and never answers; closed at the end."""
    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    server.settimeout(0.05)  # how soon the accepting thread sees the stop
    accepted, stop = [], threading.Event()

    def serve():
        while not stop.is_set():
            try:
                accepted.append(server.accept()[0])
            except (TimeoutError, OSError):
                continue

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.getsockname()[1]}", accepted
    finally:
        stop.set()
        thread.join(5)
        for connection in accepted:
            connection.close()
        server.close()


@pytest.fixture
def short_timeout(monkeypatch):
    """The library's limits for a scheduler to answer, made short: the silent one is waited for that long."""
    monkeypatch.setattr(batch_module, "_CONNECT_SECONDS", 0.25)  # the connection, and each step of the handshake
    monkeypatch.setattr(batch_module, "_HANDSHAKE_SECONDS", 0.25)  # beyond the connection's limit, Dask's handshake
    return 0.25


def bounded(call, limit: float):
    """Run ``call`` in a thread and fail the test (rather than hang it) if it takes longer than ``limit``."""
    outcome = []

    def run():
        try:
            outcome.append(("returned", call()))
        except BaseException as error:  # noqa: BLE001 - handed to the test
            outcome.append(("raised", error))

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(limit)
    assert outcome, f"still waiting after {limit} s: the connection was not timed out"
    return outcome[0]


@pytest.mark.parametrize("entry", ["query_many", "plan_many", "reproduce", "connect"])
def test_a_scheduler_that_accepts_and_never_answers_times_out_naming_address_and_limit(
    planner, short_timeout, entry, tmp_path
):
    from rmdijkstra.reproduce import reproduce

    with silent_listener() as (address, accepted):
        calls = {
            "query_many": lambda: planner.query_many(GOOD, client=address, progress=False),
            "plan_many": lambda: plan_many([task()], client=address, progress=False),
            "reproduce": lambda: reproduce(tmp_path / "r", scheduler=address, quick=True, progress=False),
            "connect": lambda: batch_module.connect(address),
        }
        began = time.monotonic()
        kind, value = bounded(calls[entry], 8.0)
        took = time.monotonic() - began
    assert kind == "raised" and isinstance(value, InvalidValueError), value
    name = "scheduler" if entry == "reproduce" else "client"
    assert str(value).startswith(f"{name} {address!r}: no Dask scheduler answered there within 0.25 s")
    assert "accepted the connection" in str(value) and accepted  # it did connect: the handshake was the wait
    assert took < 6.0
    assert list(tmp_path.iterdir()) == []  # reproduce left nothing behind


def test_a_closed_port_is_refused_within_the_limit(planner, short_timeout):
    with socket.socket() as probe:  # a port just freed: nothing listens there
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    kind, value = bounded(lambda: planner.query_many(GOOD, client=f"tcp://127.0.0.1:{port}"), 8.0)
    assert kind == "raised" and isinstance(value, InvalidValueError)
    assert f"client 'tcp://127.0.0.1:{port}': no Dask scheduler answered there within 0.25 s" in str(value)


def test_the_command_line_says_the_silent_scheduler_in_one_line(short_timeout, tmp_path, capsys):
    from rmdijkstra.cli.main import main

    with silent_listener() as (address, _):
        kind, status = bounded(
            lambda: main(
                ["reproduce", "--quick", "--no-progress", "--scheduler", address, "--out", str(tmp_path / "r")]
            ),
            8.0,
        )
    err = capsys.readouterr().err
    assert kind == "returned" and status == 2
    assert err.count("\n") == 1 and f"--scheduler {address!r}: no Dask scheduler answered there within 0.25 s" in err
    assert "Traceback" not in err


def test_a_cluster_without_workers_is_said_after_the_worker_wait(planner, monkeypatch):
    monkeypatch.setattr(batch_module, "_WORKER_WAIT_SECONDS", 0.2)
    with distributed.LocalCluster(
        n_workers=0, processes=False, dashboard_address=":0", silence_logs=logging.ERROR
    ) as cluster:
        kind, value = bounded(lambda: planner.query_many(GOOD, client=cluster.scheduler_address), 15.0)
    assert kind == "raised" and isinstance(value, InvalidValueError)
    assert "has no workers (waited 0.2 s); start some with: dask worker" in str(value)


def test_errors_return_on_a_dask_cluster_keeps_a_bad_pair_in_its_place(planner, alone):
    # The bad pair is refused here, before the batch (run_batch's Refused), and the good ones run on the cluster:
    # a cluster of threads, which starts at once. Results and errors carried back from worker processes are
    # test_batch.py's (test_a_failed_query_is_raised_with_its_index_once_the_others_are_done[cluster], and others).
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0", silence_logs=logging.ERROR
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        results = planner.query_many(
            with_bad(BAD_PAIRS["goal in an obstacle"][0]), client=client, errors="return", progress=False
        )
    assert isinstance(results[1], InvalidValueError) and "pairs[1] goal (4.5, 5.5) is inside an obstacle" in str(
        results[1]
    )
    for kept, expected in zip([results[0], results[2], results[3]], alone):
        same(kept, expected)


# ------------------------------------------------------------------------------------------ invariants


KINDS = sorted(BAD_PAIRS)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.one_of(st.integers(0, len(GOOD) - 1), st.sampled_from(KINDS)), min_size=1, max_size=6))
def test_every_bad_pair_lands_where_it_was_and_every_good_one_equals_its_query_alone(planner, alone, layout):
    pairs = [GOOD[entry] if isinstance(entry, int) else BAD_PAIRS[entry][0] for entry in layout]
    results = planner.query_many(pairs, errors="return", progress=False)
    assert len(results) == len(layout)
    for index, (entry, result) in enumerate(zip(layout, results)):
        if isinstance(entry, int):
            same(result, alone[entry])
        else:
            assert isinstance(result, InvalidValueError)
            # its own index, whatever the pattern's
            assert str(result).startswith(f"pairs[{index}] "), str(result)
    bad = [index for index, entry in enumerate(layout) if not isinstance(entry, int)]
    if bad:
        with pytest.raises(InvalidValueError) as caught:
            planner.query_many(pairs, progress=False)
        assert caught.value.index == bad[0] and f"pair {bad[0]} of {len(layout)}" in str(caught.value)
        assert len(caught.value.results) == len(layout)
