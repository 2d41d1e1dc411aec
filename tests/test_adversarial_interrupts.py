"""Adversarial interrupts (issue 25, items 8 and 13's reproduce part): Ctrl-C and SIGTERM keep what finished.

In the library a batch stopped by Ctrl-C raises :class:`rmdijkstra.Interrupted`, a KeyboardInterrupt whose
``results`` hold every finished item's result (the same, float for float, as an uninterrupted run's)
and None for the others. On the command line every subcommand answers SIGINT with 130 and SIGTERM with
143 and one line, after printing what finished; ``reproduce --resume`` goes on from the checkpoint an
interrupted run left and writes what an uninterrupted run writes, times aside. The signals are real, and
land at a known point: the step they should interrupt sends them when it is reached, to main() run in this
process; a few run the console script in a subprocess (its exit status, a pool's whole process group).
"""

import json
import multiprocessing
import os
import pickle
import signal
import subprocess
import sys
import textwrap
import threading
import time
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rmdijkstra
import rmdijkstra.reproduce as rep
from rmdijkstra import FunctionSurface, InvalidValueError, RMDijkstraWarning, plan_many
from rmdijkstra.cli.main import main
from rmdijkstra.reproduce import reproduce

# Looked up, not imported: run against code without them (the count of cases that did not hold before),
# each case fails on its own rather than the whole module.
Interrupted = getattr(rmdijkstra, "Interrupted", type("Missing", (BaseException,), {}))
Terminated = getattr(rmdijkstra, "Terminated", type("Missing", (BaseException,), {}))
checkpoint_path = getattr(rep, "checkpoint_path", None)

# Signals sent to this process (signal.pthread_kill) and to subprocesses waited on: under pytest-xdist the whole
# module runs on one worker, one test at a time, beside the other "serial" tests (conftest.py).
pytestmark = [
    pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="POSIX signals"),
    pytest.mark.xdist_group("serial"),
]

BOUNDS = (0.0, 10.0, 0.0, 10.0)
PAIRS = [((1.0, 1.0), (9.0, 9.0)), ((2.0, 8.0), (8.0, 2.0)), ((1.0, 5.0), (9.0, 5.0)), ((5.0, 1.0), (5.0, 9.0))]


def without_times(value):
    if isinstance(value, dict):
        return {k: without_times(v) for k, v in value.items() if "time" not in k and "timing" not in k}
    if isinstance(value, list):
        return [without_times(v) for v in value]
    return value


def same(a, b) -> None:
    assert a.length == b.length and a.graph_cost == b.graph_cost
    np.testing.assert_array_equal(a.vertices, b.vertices)


def signal_here(signum: int) -> None:
    """Send ``signum`` to this (the main) thread; its handler raises from this call."""
    assert threading.current_thread() is threading.main_thread(), "a signal's handler runs in the main thread only"
    signal.pthread_kill(threading.main_thread().ident, signum)
    raise AssertionError(f"signal {signum} was sent, and its handler raised nothing")


# ---------------------------------------------------------------------------------------- the library


class Tripwire:
    """A height z = sin(x) cos(y) that raises KeyboardInterrupt on its ``at``-th call once armed (as Ctrl-C
    would land inside a query), counting its calls."""

    def __init__(self):
        self.calls, self.at = 0, None

    def __call__(self, x, y):
        self.calls += 1
        if self.at is not None and self.calls >= self.at:
            raise KeyboardInterrupt
        return np.sin(x) * np.cos(y)


@pytest.fixture
def tripwire_planner():
    wire = Tripwire()
    planner = rmdijkstra.Planner(
        FunctionSurface(wire, scale=10.0), bounds=BOUNDS, graph="knn", samples=200, rng=0, progress=False
    )
    return planner, wire


@pytest.mark.parametrize("stop_in", [0, 2, 3])
def test_ctrl_c_inside_a_serial_query_many_keeps_the_finished_queries(tripwire_planner, stop_in):
    planner, wire = tripwire_planner
    alone, calls = [], []
    for start, goal in PAIRS:  # each query alone, and how many heights it asks for
        before = wire.calls
        alone.append(planner.query(start, goal))
        calls.append(wire.calls - before)
    wire.calls, wire.at = 0, sum(calls[:stop_in]) + 1  # the first height of query ``stop_in``
    with pytest.raises(KeyboardInterrupt) as caught:  # (KeyboardInterrupt: older code too)
        planner.query_many(PAIRS, progress=False)
    assert isinstance(caught.value, Interrupted), repr(caught.value)
    stop = caught.value
    assert isinstance(stop, KeyboardInterrupt)
    assert stop.done == list(range(stop_in)) and stop.index == stop_in
    assert stop.results[stop_in:] == [None] * (len(PAIRS) - stop_in)
    for kept, expected in zip(stop.results[:stop_in], alone):
        same(kept, expected)
    assert f"interrupted after {stop_in} of 4 pairs had finished" in str(stop)


def test_ordinary_handling_still_works_and_except_exception_does_not_swallow_it(tripwire_planner):
    planner, wire = tripwire_planner
    wire.at = wire.calls + 1
    try:
        try:
            planner.query_many(PAIRS, errors="return", progress=False)
        except Exception:  # noqa: BLE001 - what must not catch an interruption
            pytest.fail("an interruption was caught by except Exception")
    except KeyboardInterrupt as stop:
        assert isinstance(stop, Interrupted) and stop.results == [None] * 4 and stop.index == 0 and stop.done == []


def test_the_interruption_pickles_with_what_it_kept():
    stop = Interrupted("interrupted after 1 of 2 pairs had finished", [3.5, None], [0], 1)
    again = pickle.loads(pickle.dumps(stop))
    assert type(again) is Interrupted and again.results == [3.5, None] and again.done == [0] and again.index == 1
    assert str(again) == str(stop)
    assert Terminated.signum == signal.SIGTERM and Interrupted.signum == signal.SIGINT
    assert (
        issubclass(Terminated, Interrupted)
        and "Interrupted" in rmdijkstra.__all__
        and "Terminated" in rmdijkstra.__all__
    )


def test_plan_many_interrupted_keeps_the_finished_tasks(monkeypatch):
    import rmdijkstra.planner as planner_module

    tasks = [
        dict(surface="sin(x) * cos(y)", start=start, goal=goal, bounds=BOUNDS, graph="knn", samples=150, rng=0)
        for start, goal in PAIRS
    ]
    alone = [rmdijkstra.plan(**t) for t in tasks]
    original, seen = planner_module._plan_task, []

    def stopping(surfaces, item):
        seen.append(item)
        if len(seen) == 3:
            raise KeyboardInterrupt
        return original(surfaces, item)

    monkeypatch.setattr(planner_module, "_plan_task", stopping)
    with pytest.raises(KeyboardInterrupt) as caught:  # (KeyboardInterrupt: older code too)
        plan_many(tasks, progress=False)
    assert isinstance(caught.value, Interrupted), repr(caught.value)
    assert caught.value.done == [0, 1] and caught.value.results[2:] == [None, None]
    for kept, expected in zip(caught.value.results[:2], alone):
        same(kept, expected)


def test_a_refused_pair_counts_as_finished_when_interrupted(tripwire_planner):
    planner, wire = tripwire_planner
    wire.at = wire.calls + 1
    with pytest.raises(KeyboardInterrupt) as caught:  # (KeyboardInterrupt: older code too)
        planner.query_many([((float("nan"), 1.0), (2.0, 2.0)), PAIRS[0]], errors="return", progress=False)
    assert isinstance(caught.value, Interrupted), repr(caught.value)
    assert caught.value.done == [0] and isinstance(caught.value.results[0], InvalidValueError)
    assert caught.value.results[1] is None and caught.value.index == 1


# A slow surface for a pool: the worker that meets a height in the corner beyond (SLOW_X, SLOW_X) marks it,
# and sleeps; the other pairs lie far from that corner.
SLOW_X = 9.0


class Sleepy:
    """z = sin(x) cos(y); once ``marker`` is set, a call with a point in the corner touches it and sleeps."""

    def __init__(self):
        self.marker = None

    def __call__(self, x, y):
        if self.marker is not None and np.any((np.asarray(x) > SLOW_X) & (np.asarray(y) > SLOW_X)):
            open(self.marker, "w").close()
            time.sleep(60)
        return np.sin(x) * np.cos(y)


def test_ctrl_c_during_a_pool_query_many_keeps_the_finished_chunks_and_ends_the_workers(tmp_path, monkeypatch):
    from rmdijkstra import batch as batch_module

    sleepy = Sleepy()
    planner = rmdijkstra.Planner(
        FunctionSurface(sleepy, scale=10.0), bounds=BOUNDS, graph="knn", samples=200, rng=0, progress=False
    )
    pairs = [((1.0, 1.0), (5.0, 5.0)), ((1.0, 4.0), (4.0, 1.0)), ((5.0, 5.0), (9.9, 9.9))]  # the last: in the corner
    alone = [planner.query(start, goal) for start, goal in pairs[:2]]
    sleepy.marker = str(tmp_path / "slow")
    original, waits = batch_module.wait, []

    def waited(pending, **kwargs):  # the pool's wait for its next chunk: Ctrl-C in it, once only the slow one is left
        waits.append(len(pending))
        if len(pending) == 1:  # the other two chunks are recorded; the last one's worker sleeps in the corner
            deadline = time.monotonic() + 30
            while not os.path.exists(sleepy.marker) and time.monotonic() < deadline:
                time.sleep(0.01)
            signal_here(signal.SIGINT)
        return original(pending, **kwargs)

    monkeypatch.setattr(batch_module, "wait", waited)
    began = time.monotonic()
    with pytest.raises(KeyboardInterrupt) as caught:  # (KeyboardInterrupt: older code too)
        planner.query_many(pairs, jobs=2, progress=False)
    assert isinstance(caught.value, Interrupted), repr(caught.value)
    stop = caught.value
    assert waits[-1] == 1 and os.path.exists(sleepy.marker)
    assert stop.results[2] is None and 2 not in stop.done and stop.done == [0, 1]
    for kept, expected in zip(stop.results[:2], alone):
        same(kept, expected)
    assert multiprocessing.active_children() == []  # no orphan worker left sleeping
    assert time.monotonic() - began < 20


# ------------------------------------------------------------------------------------------ the command line
#
# main() answers a signal in the process that runs it: it turns SIGTERM into an exception (sigterm_raises)
# while it runs, as Ctrl-C is. So these tests call main in this process, and the step the signal should
# interrupt sends the real signal to this thread when it is reached (signal.pthread_kill runs the handler
# before it returns): the point is exact, and no subprocess or sleep is needed. The console script's own
# exit statuses are tested for real, in subprocesses, further down (the field's build, a pool's group).


def signal_at_query(monkeypatch, call: int, signum: int) -> list:
    """Make Planner._query's ``call``-th call (the goals before it are done) receive ``signum``."""
    from rmdijkstra.planner import Planner

    original, calls = Planner._query, []

    def signalled_query(self, *args, **kwargs):
        calls.append(1)
        if len(calls) == call:
            signal_here(signum)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Planner, "_query", signalled_query)
    return calls


PLAN_ARGS = [
    "plan",
    "--scenario",
    "one-peak",
    "--graph",
    "knn",
    "--samples",
    "300",
    "--seed",
    "1",
    "--no-progress",
    "--goal",
    "10,10",
    "--goal",
    "2,9",
    "--goal",
    "9,1",
]


def signalled(tmp_path, script: str, args: list[str], signum: int, group: bool = False):
    """Run ``script`` with ``args`` in a subprocess, send ``signum`` once it touches its marker; return
    (returncode, stdout, stderr)."""
    path, marker = tmp_path / "script.py", tmp_path / "marker"
    path.write_text(textwrap.dedent(script))
    process = subprocess.Popen(
        [sys.executable, str(path), str(marker), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    try:
        deadline = time.monotonic() + 60
        while not marker.exists() and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert marker.exists(), process.communicate(timeout=5)
        if group:
            os.killpg(process.pid, signum)
        else:
            process.send_signal(signum)
        out, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    return process.returncode, out, err


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The three goals' summaries and JSON routes of the run that is not interrupted."""
    import contextlib
    import io

    texts = {}
    for name, extra in (("text", []), ("json", ["--json"])):
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):
            assert main(PLAN_ARGS + extra) == 0
        texts[name] = buffer.getvalue()
    return texts


def summaries(text: str) -> list[str]:
    """The route summaries in plan's output, without their times (each starts with the method's line)."""
    blocks, current = [], []
    for line in text.splitlines():
        if line.startswith("rm-dijkstra on "):
            current = [line]
            blocks.append(current)
        elif line.startswith("  ") and current and not line.startswith("  time"):
            current.append(line)
        else:
            current = []
    return ["\n".join(block) for block in blocks]


SIGNALS = pytest.mark.parametrize(
    "signum, status, word",
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")],
    ids=["SIGINT", "SIGTERM"],
)


@SIGNALS
def test_plan_with_three_goals_prints_the_two_done_when_signalled(
    run, monkeypatch, uninterrupted, signum, status, word
):
    calls, handler = signal_at_query(monkeypatch, 3, signum), signal.getsignal(signal.SIGTERM)
    code, out, err = run(PLAN_ARGS)
    assert len(calls) == 3 and code == status, err
    assert err == (
        f"rmdijkstra plan: {word}; 2 of 3 goals were planned before it, and are printed above; 1 not planned\n"
    )
    assert summaries(out) == summaries(uninterrupted["text"])[:2]
    assert "goal (9.0, 1.0) not planned: interrupted" in out
    assert "2 of 3 goals reached on one planner" in out and "1 not planned (interrupted)" in out
    assert signal.getsignal(signal.SIGTERM) is handler  # main put back the handler it replaced


def test_plan_json_with_three_goals_is_valid_json_of_the_two_done_when_signalled(run, monkeypatch, uninterrupted):
    signal_at_query(monkeypatch, 3, signal.SIGINT)
    code, out, err = run([*PLAN_ARGS, "--json"])
    assert code == 130 and err.count("\n") == 1 and "Traceback" not in err
    record, whole = json.loads(out), json.loads(uninterrupted["json"])
    assert record["interrupted"] is True
    assert without_times(record["routes"][:2]) == without_times(whole["routes"][:2])
    # start and goal as in the reached ones' records
    assert record["routes"][2] == {"start": [0.0, 0.0], "goal": [9.0, 1.0], "not_planned": "interrupted"}


def test_plan_with_three_goals_and_a_plot_says_the_figure_was_not_written(run, monkeypatch, tmp_path):
    figure = tmp_path / "routes.png"
    signal_at_query(monkeypatch, 3, signal.SIGINT)
    code, _out, err = run([*PLAN_ARGS, "--plot", str(figure)])
    assert code == 130 and not figure.exists()
    assert err == (
        f"rmdijkstra plan: interrupted; 2 of 3 goals were planned before it, and are printed above; "
        f"1 not planned; --plot {str(figure)!r} was not written\n"
    )


@SIGNALS
def test_plan_with_one_goal_says_nothing_had_finished(run, monkeypatch, signum, status, word):
    calls = signal_at_query(monkeypatch, 1, signum)
    code, out, err = run(["plan", "--scenario", "one-peak", "--no-progress"])
    assert len(calls) == 1 and code == status and out == ""
    assert err == f"rmdijkstra plan: {word}; nothing had finished, and nothing was written\n"


@SIGNALS
def test_field_answers_the_signal_with_one_line_and_its_status(run, monkeypatch, signum, status, word):
    from rmdijkstra.planner import Planner

    calls = []

    def signalled_distances(self, *args, **kwargs):
        calls.append(1)
        signal_here(signum)

    monkeypatch.setattr(Planner, "distances", signalled_distances)
    handler = signal.getsignal(signal.SIGTERM)
    code, out, err = run(["field", "--scenario", "one-peak", "--no-progress"])
    assert calls == [1] and code == status and out == ""
    assert err == f"rmdijkstra field: {word}; nothing had finished, and nothing was written\n"
    assert signal.getsignal(signal.SIGTERM) is handler


POOL_SCRIPT = """
import sys, time
from pathlib import Path

import rmdijkstra.reproduce as rep
from rmdijkstra.cli.main import main

marker, *argv = sys.argv[1:]
original, add = rep.run_task, rep._Checkpoint.add


def slow(task):
    if (task.method, task.samples, task.seed) == ("astar", 400, 0):  # the last run, on a worker
        Path(marker).touch()
        time.sleep(60)
    return original(task)


def adding(self, index, record):
    add(self, index, record)
    Path(marker + ".kept").touch()  # the command holds a finished run


rep.run_task = slow
rep._Checkpoint.add = adding
rep._figures = lambda *args, **kwargs: None
sys.exit(main(argv))
"""


def group_gone(pgid: int, limit: float = 10.0) -> bool:
    """Whether every process of the group (the command and its workers) has ended within ``limit`` s."""
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


@pytest.mark.slow
@pytest.mark.parametrize(
    "signum, status, word",
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")],
    ids=["Ctrl-C to the group", "SIGTERM to the group"],
)
def test_a_pools_whole_group_signalled_keeps_the_runs_one_line_no_orphans(tmp_path, whole, signum, status, word):
    out = tmp_path / "results"
    path, marker = tmp_path / "pool.py", tmp_path / "marker"
    path.write_text(POOL_SCRIPT)
    process = subprocess.Popen(
        [sys.executable, str(path), str(marker), *CLI, "--jobs", "2", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        deadline, kept_one = time.monotonic() + 60, tmp_path / "marker.kept"
        # a worker is busy with the last run, and the command holds at least one other's result
        while not (marker.exists() and kept_one.exists()) and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert marker.exists() and kept_one.exists(), process.communicate(timeout=5)
        os.killpg(process.pid, signum)  # as a terminal's Ctrl-C, timeout(1) or a batch system does
        _, err = process.communicate(timeout=30)
        assert group_gone(process.pid), "a worker outlived the command"
    finally:
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        process.wait()
    kept = checkpoint_path(out)
    assert process.returncode == status and err.count("\n") == 1 and "Traceback" not in err, err
    runs = len(json.loads(kept.read_text())["runs"])
    assert 1 <= runs <= 14
    assert err == (
        f"rmdijkstra reproduce: {word}; {runs} of 15 runs are kept in {str(kept)!r}: run the same "
        "command with --resume to go on from them\n"
    )
    with pytest.MonkeyPatch.context() as mp, warnings.catch_warnings():
        mp.setattr(rep, "_figures", lambda *args, **kwargs: None)
        warnings.simplefilter("ignore", RMDijkstraWarning)
        document = reproduce(out, resume=True, **OPTIONS)
    assert without_times(document) == without_times(whole)


# ------------------------------------------------------------------------------------- reproduce --resume

OPTIONS = dict(scenarios=["four-peaks"], seeds=1, quick=True, progress=False)
CLI = ["reproduce", "--quick", "--scenario", "four-peaks", "--seeds", "1", "--no-progress"]


@pytest.fixture
def no_figures(monkeypatch):
    monkeypatch.setattr(rep, "_figures", lambda *args, **kwargs: None)


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    """The uninterrupted reproduction's document (figures aside)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rep, "_figures", lambda *args, **kwargs: None)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RMDijkstraWarning)
            return reproduce(tmp_path_factory.mktemp("whole") / "results", **OPTIONS)


def stop_at(monkeypatch, call: int, signal_type=KeyboardInterrupt):
    original, calls = rep.run_task, []

    def stopping(task):
        calls.append(task)
        if len(calls) == call:
            raise signal_type()
        return original(task)

    monkeypatch.setattr(rep, "run_task", stopping)
    return calls


@pytest.mark.parametrize("stop_after", [1, 6, 14])
def test_reproduce_interrupted_then_resumed_writes_what_an_uninterrupted_run_writes(
    tmp_path, monkeypatch, capsys, no_figures, whole, stop_after
):
    out = tmp_path / "results"
    stop_at(monkeypatch, stop_after + 1)
    status = main([*CLI, "--out", str(out)])
    err = capsys.readouterr().err
    kept = checkpoint_path(out)
    assert status == 130
    assert err.endswith(
        f"rmdijkstra reproduce: interrupted; {stop_after} of 15 runs are kept in {str(kept)!r}: "
        "run the same command with --resume to go on from them\n"
    )
    assert len(json.loads(kept.read_text())["runs"]) == stop_after and not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [kept.name]  # no staging folder, no temporary file
    monkeypatch.undo()
    monkeypatch.setattr(rep, "_figures", lambda *args, **kwargs: None)
    ran = stop_at(monkeypatch, 10**6)
    assert main([*CLI, "--out", str(out), "--resume"]) == 0
    assert len(ran) == 15 - stop_after  # only the runs the checkpoint lacked
    written = json.loads((out / "results.json").read_text())
    assert without_times(written) == without_times(whole)
    assert not kept.exists()  # the results are in place: nothing left to resume


def test_reproduce_sigterm_keeps_the_runs_and_resume_finishes(tmp_path, monkeypatch, capsys, no_figures, whole):
    original, calls = rep.run_task, []

    def signalled(task):  # SIGTERM while the fifth run runs
        calls.append(task)
        if len(calls) == 5:
            signal_here(signal.SIGTERM)
        return original(task)

    monkeypatch.setattr(rep, "run_task", signalled)
    out = tmp_path / "results"
    code = main([*CLI, "--out", str(out)])
    err = capsys.readouterr().err
    kept = checkpoint_path(out)
    assert (
        len(calls) == 5
        and code == 143
        and err.endswith(
            f"rmdijkstra reproduce: terminated; 4 of 15 runs are kept in {str(kept)!r}: "
            "run the same command with --resume to go on from them\n"
        )
    ), err
    assert "Traceback" not in err and len(json.loads(kept.read_text())["runs"]) == 4
    monkeypatch.setattr(rep, "run_task", original)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RMDijkstraWarning)
        document = reproduce(out, resume=True, **OPTIONS)
    assert without_times(document) == without_times(whole) and not kept.exists()


@pytest.fixture(scope="module")
def left_once(tmp_path_factory) -> str:
    """The checkpoint of 3 runs that an interrupted reproduction leaves, made once (its text)."""
    out = tmp_path_factory.mktemp("left") / "results"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rep, "_figures", lambda *args, **kwargs: None)
        stop_at(mp, 4)
        with pytest.raises(KeyboardInterrupt):
            reproduce(out, **OPTIONS)
    assert not out.exists() and len(json.loads(checkpoint_path(out).read_text())["runs"]) == 3
    return checkpoint_path(out).read_text()


@pytest.fixture
def left(tmp_path, left_once, no_figures):
    """A checkpoint of 3 runs, as an interrupted reproduction leaves it (a copy of the one made once: the
    checkpoint holds the options and the runs, not where it is)."""
    out = tmp_path / "results"
    checkpoint_path(out).write_text(left_once)
    return out


@pytest.mark.parametrize(
    "changed, said",
    [
        (["--seeds", "2"], "--seeds 1, not 2"),
        (["--scenario", "one-peak"], "--scenario four-peaks, not one-peak"),
        (["--quadrature", "adaptive"], "--quadrature the paper's, not adaptive"),
    ],
    ids=["seeds", "scenario", "quadrature"],
)
def test_resume_refuses_a_checkpoint_made_with_other_options_and_says_which(left, capsys, changed, said):
    argv = [*CLI, "--out", str(left), "--resume"]
    for flag, value in zip(changed[::2], changed[1::2]):
        if flag in argv:
            argv[argv.index(flag) + 1] = value
        else:
            argv += [flag, value]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--resume: the checkpoint" in err and "was made with other options" in err
    assert said in err and checkpoint_path(left).exists()


def test_resume_refuses_without_quick_naming_it(left, capsys):
    argv = [a for a in CLI if a != "--quick"] + ["--out", str(left), "--resume"]
    assert main(argv) == 2
    assert "--quick on, not off" in capsys.readouterr().err


def test_library_resume_names_the_parameters(left):
    with pytest.raises(InvalidValueError, match=r"^resume: the checkpoint .* other options: seeds 1, not 3"):
        reproduce(left, **{**OPTIONS, "seeds": 3}, resume=True)


def test_a_fresh_run_does_not_overwrite_a_checkpoint(left, capsys):
    assert main([*CLI, "--out", str(left)]) == 2
    err = capsys.readouterr().err
    assert "an interrupted reproduction left 3 finished run(s)" in err and "add --resume" in err
    assert len(json.loads(checkpoint_path(left).read_text())["runs"]) == 3


def test_resume_without_a_checkpoint_is_refused(tmp_path, capsys):
    assert main([*CLI, "--out", str(tmp_path / "results"), "--resume"]) == 2
    err = capsys.readouterr().err
    assert "--resume: no checkpoint of an interrupted reproduction into --out" in err and "run without --resume" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("content", ["{not json", json.dumps({"format": 1}), json.dumps([1, 2])])
def test_a_damaged_checkpoint_is_refused_naming_it(left, capsys, content):
    checkpoint_path(left).write_text(content)
    assert main([*CLI, "--out", str(left), "--resume"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot be read" in err and "delete it to start again" in err


def test_a_checkpoint_of_another_version_is_refused(left):
    held = json.loads(checkpoint_path(left).read_text())
    checkpoint_path(left).write_text(json.dumps({**held, "version": "0.0.1"}))
    with pytest.raises(InvalidValueError, match=r"written by rmdijkstra 0\.0\.1"):
        reproduce(left, **OPTIONS, resume=True)


def test_the_checkpoint_is_replaced_atomically_a_failed_write_leaves_the_earlier_one(left, monkeypatch):
    before = checkpoint_path(left).read_text()
    checkpoint = rep._Checkpoint(checkpoint_path(left), json.loads(before)["config"])
    checkpoint.runs = {0: {"length": 1.0}}

    def broken(*args, **kwargs):
        raise KeyboardInterrupt  # mid-write

    monkeypatch.setattr(rep.json, "dump", broken)
    with pytest.raises(KeyboardInterrupt):
        checkpoint.write()
    assert checkpoint_path(left).read_text() == before
    assert [p.name for p in left.parent.iterdir()] == [checkpoint_path(left).name]  # no temporary file left


def test_runs_are_kept_as_they_finish_not_only_at_the_end(tmp_path, monkeypatch, no_figures):
    out = tmp_path / "results"
    monkeypatch.setattr(rep, "CHECKPOINT_SECONDS", 0.0)
    original, seen = rep.run_task, []

    def watching(task):
        if seen:  # the runs before this one are in the checkpoint already
            assert len(json.loads(checkpoint_path(out).read_text())["runs"]) == len(seen)
        seen.append(task)
        return original(task)

    monkeypatch.setattr(rep, "run_task", watching)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RMDijkstraWarning)
        reproduce(out, **OPTIONS)
    assert len(seen) == 15 and not checkpoint_path(out).exists()


# ----------------------------------------------------------------------- item 13: reproduce's warnings

DISAGREES = rep.Task("convergence", "four-peaks", "rm-dijkstra", "complete", 0, 100)


def test_a_run_whose_cost_and_length_disagree_is_flagged_in_its_record():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the run's own warning is kept in the record, not shown from a worker
        record = rep.run_task(DISAGREES)
    assert record["cost_agrees"] is False and record["warnings"] == []
    assert abs(record["graph_cost"] - record["length"]) > 1e-6 * record["length"]
    assert rep.run_task(rep.Task("paper", "four-peaks", "dijkstra", "knn", 0, 100))["cost_agrees"] is None


def test_the_command_lines_warning_names_scenario_seed_method_and_a_flag_reproduce_takes(tmp_path, capsys, no_figures):
    assert main([*CLI, "--out", str(tmp_path / "r")]) == 0
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if "graph cost" in line]
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith(
        "rmdijkstra: warning: scenario 'four-peaks', seed 0, rm-dijkstra on the complete graph "
        "with 100 samples (convergence experiment)"
    )
    assert "rerun with --quadrature adaptive" in line and "quadrature='adaptive'" not in line
    assert '"cost_agrees": false' in line
    rows = (tmp_path / "r" / "results.csv").read_text().splitlines()
    assert rows[0].split(",").count("cost_agrees") == 1 and sum(",False," in row for row in rows) == 1


def test_the_librarys_warning_names_its_parameter(tmp_path, no_figures):
    with pytest.warns(
        RMDijkstraWarning,
        match=r"scenario 'four-peaks', seed 0, rm-dijkstra .*rerun with "
        r"quadrature='adaptive'",
    ):
        reproduce(tmp_path / "r", **OPTIONS)


def test_the_remedy_the_warning_names_is_taken_and_recorded(tmp_path, capsys, no_figures):
    assert main([*CLI, "--out", str(tmp_path / "r"), "--quadrature", "adaptive"]) == 0
    captured = capsys.readouterr()
    assert "graph cost" not in captured.err
    document = json.loads((tmp_path / "r" / "results.json").read_text())
    assert document["config"]["quadrature"] == "adaptive"
    assert all(run["cost_agrees"] is not False for run in document["runs"])


def test_a_bad_quadrature_names_the_flag(tmp_path, capsys):
    assert main([*CLI, "--out", str(tmp_path / "r"), "--quadrature", "fast"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--quadrature" in err and "'fast'" in err
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_after_every_run_during_the_figures_keeps_them_all_and_resume_runs_none(
    tmp_path, monkeypatch, capsys, whole
):
    out = tmp_path / "results"

    def interrupted_figures(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(rep, "_figures", interrupted_figures)
    assert main([*CLI, "--out", str(out)]) == 130
    assert f"interrupted; 15 of 15 runs are kept in {str(checkpoint_path(out))!r}" in capsys.readouterr().err
    monkeypatch.setattr(rep, "_figures", lambda *args, **kwargs: None)
    ran = stop_at(monkeypatch, 10**6)
    assert main([*CLI, "--out", str(out), "--resume"]) == 0 and ran == []
    assert without_times(json.loads((out / "results.json").read_text())) == without_times(whole)


def test_resume_on_a_pool_after_a_serial_interruption_equals_the_whole_run(left, whole):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RMDijkstraWarning)
        document = reproduce(left, resume=True, jobs=2, **OPTIONS)  # where the runs go is no option of theirs
    assert without_times(document) == without_times(whole) and not checkpoint_path(left).exists()


def test_earlier_results_stay_until_the_resumed_run_replaces_them(tmp_path, monkeypatch, no_figures, whole):
    out = tmp_path / "results"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RMDijkstraWarning)
        reproduce(out, **{**OPTIONS, "scenarios": ["one-peak"]})
    earlier = (out / "results.json").read_text()
    stop_at(monkeypatch, 3)
    with pytest.raises(KeyboardInterrupt):
        reproduce(out, **OPTIONS)
    assert (out / "results.json").read_text() == earlier  # the interrupted run replaced nothing
    monkeypatch.undo()
    monkeypatch.setattr(rep, "_figures", lambda *args, **kwargs: None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RMDijkstraWarning)
        reproduce(out, resume=True, **OPTIONS)
    assert without_times(json.loads((out / "results.json").read_text())) == without_times(whole)


def test_ctrl_c_before_any_run_of_a_resumed_reproduction_keeps_the_checkpoint_as_it_was(left, monkeypatch, capsys):
    before = checkpoint_path(left).read_text()
    original = rep.scenario

    class Interrupting:  # the geodesics come first: Ctrl-C while they are computed
        def __init__(self, name):
            self.wrapped = original(name)

        def __getattr__(self, attribute):
            return getattr(self.wrapped, attribute)

        def plan(self, method, **kwargs):
            if method == "geodesic":
                raise KeyboardInterrupt
            return self.wrapped.plan(method, **kwargs)

    monkeypatch.setattr(rep, "scenario", Interrupting)
    assert main([*CLI, "--out", str(left), "--resume"]) == 130
    err = capsys.readouterr().err
    assert err == (
        f"rmdijkstra reproduce: interrupted; 3 of 15 runs are kept in {str(checkpoint_path(left))!r}: "
        "run the same command with --resume to go on from them\n"
    )
    assert checkpoint_path(left).read_text() == before
    monkeypatch.setattr(rep, "scenario", original)


def test_ctrl_c_before_any_run_keeps_nothing_and_says_so(tmp_path, monkeypatch, capsys):
    def interrupted(staging, *args):
        raise KeyboardInterrupt  # while the geodesics are computed, before the first run

    monkeypatch.setattr(rep, "_reproduce_into", interrupted)
    assert main([*CLI, "--out", str(tmp_path / "results")]) == 130
    assert (
        capsys.readouterr().err == "rmdijkstra reproduce: interrupted; nothing had finished, and nothing was written\n"
    )
    assert list(tmp_path.iterdir()) == []


def test_an_interruption_with_errors_raise_keeps_a_finished_failure_in_its_place(tripwire_planner):
    planner, wire = tripwire_planner
    pairs = [PAIRS[0], ((50.0, 50.0), (1.0, 1.0)), PAIRS[1], PAIRS[2]]
    before = wire.calls
    planner.query(*PAIRS[0])
    planner.query(*PAIRS[1])
    per_two = wire.calls - before
    wire.calls, wire.at = 0, per_two + 1  # pairs 0 and 2 (1 is refused, no heights): stop inside pair 3
    with pytest.raises(KeyboardInterrupt) as caught:
        planner.query_many(pairs, progress=False)  # errors="raise": the refused pair is not raised over the stop
    assert isinstance(caught.value, Interrupted), repr(caught.value)
    stop = caught.value
    assert stop.done == [0, 1, 2] and stop.index == 3 and stop.results[3] is None
    assert isinstance(stop.results[1], InvalidValueError) and "pairs[1] start (50.0, 50.0)" in str(stop.results[1])


# ------------------------------------------------------------------------------------------ invariants


def _square_or_stop(stop_at_item, item):
    """A batch's function: item squared, but Ctrl-C on item ``stop_at_item``."""
    if item == stop_at_item:
        raise KeyboardInterrupt
    if item < 0:
        raise ValueError(f"negative {item}")
    return item * item


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 30).flatmap(lambda n: st.tuples(st.just(n), st.integers(0, n - 1))), st.booleans())
def test_a_serial_batch_stopped_at_any_item_keeps_exactly_the_items_before_it(size_and_stop, with_failure):
    from rmdijkstra.batch import run_batch

    size, stop = size_and_stop
    items = list(range(size))
    if with_failure and stop > 0:
        items[0] = -1  # a failed item that had finished: kept as its exception
    with pytest.raises(KeyboardInterrupt) as caught:
        run_batch(_square_or_stop, items, shared=stop, errors="return", progress=False)
    assert isinstance(caught.value, Interrupted), repr(caught.value)
    error = caught.value
    assert error.done == list(range(stop)) and error.index == stop
    assert error.results[stop:] == [None] * (size - stop)
    for item, result in zip(items[:stop], error.results[:stop]):
        if item < 0:
            assert isinstance(result, ValueError) and str(result) == "negative -1"
        else:
            assert result == item * item


# ------------------------------------------- no helper thread outlives an interrupt (the SIGSEGV at exit)
#
# scipy's cKDTree.query(workers=-1) joins daemon threads of its own; an interrupt of that join left them
# running in C code into the interpreter's finalisation (rc -11 after the one-line message). The roadmap's
# helper threads (the k-NN query's, the CSR layout's) are now joined before an interrupt leaves the call.

import rmdijkstra.roadmap.graphs as graphs_module  # noqa: E402
import rmdijkstra.roadmap.roadmap as roadmap_module  # noqa: E402


def _live_threads_besides(before: set) -> list[str]:
    """Names of the live threads not in ``before`` (timers the test started are joined first by the caller)."""
    return sorted(t.name for t in threading.enumerate() if t not in before and t.is_alive())


# The reviewer's crash (SIGSEGV after the one-line message) needed 200000 samples for the signal to land in
# the k-NN query's threads by chance. Here it lands there at any size: each k-NN helper thread begins by
# signalling the main thread and ends STALL s later, so the main thread is stopped while they still run;
# in the weighing (the main thread's, at its start) the CSR's layout thread is still running for STALL s.
# A helper thread alive once main has returned is what crashed the exit: the script says so, status 99.
_STAGE_HOOKS = """
import os
import signal
import sys
import threading
import time

import rmdijkstra.roadmap.graphs as graphs
import rmdijkstra.roadmap.helpers as helpers
import rmdijkstra.roadmap.roadmap as roadmap

STALL = 0.3
sent, ended, waiting, once = [], [], threading.Event(), threading.Lock()


def signal_main(signum):
    with once:  # once: the first helper's
        if sent:
            return
        sent.append(signum)
    signal.pthread_kill(threading.main_thread().ident, signum)


def stalled(function, signum=None):
    def call(*args, **kwargs):
        if signum is not None:
            waiting.wait(10)  # the main thread waits for the helpers' results: the signal interrupts that wait
            signal_main(signum)
        time.sleep(STALL)
        try:
            return function(*args, **kwargs)
        finally:
            ended.append(threading.current_thread().name)

    return call


def install(setattr, stage, signum):
    setattr(graphs, "cores", lambda: 2)  # the k-NN query in two helper threads, whatever the machine
    if stage == "knn_pairs":
        wait = helpers.wait

        def waited(*args, **kwargs):
            waiting.set()
            return wait(*args, **kwargs)

        setattr(helpers, "wait", waited)

        class Signalling(helpers.HelperThreads):
            def submit(self, function, *args, **kwargs):
                return super().submit(stalled(function, signum), *args, **kwargs)

        setattr(graphs, "HelperThreads", Signalling)
    else:
        weigh_pairs = roadmap.weigh_pairs

        def signalled_weighing(*args, **kwargs):
            signal_main(signum)  # its handler raises here, in the main thread
            return weigh_pairs(*args, **kwargs)

        setattr(roadmap, "weigh_pairs", signalled_weighing)
        setattr(roadmap, "symmetric_layout", stalled(roadmap.symmetric_layout))


def helpers_alive():
    return sorted(t.name for t in threading.enumerate() if t.name.startswith("rmdijkstra-") and t.is_alive())
"""

# the helper threads that must have ended before main returns: the k-NN query's two, or the layout's one
ENDED = {"knn_pairs": ["rmdijkstra-knn_0", "rmdijkstra-knn_1"], "weigh_pairs": ["rmdijkstra-layout_0"]}


def stage_hooks(monkeypatch, stage: str, signum: int) -> dict:
    """_STAGE_HOOKS installed in this process (monkeypatch undoes them): its ``sent``, ``ended``, ``helpers_alive``."""
    hooks: dict = {}
    exec(_STAGE_HOOKS, hooks)
    hooks["install"](monkeypatch.setattr, stage, signum)
    return hooks


def test_ctrl_c_during_the_knn_query_leaves_no_thread_running(monkeypatch):
    from scipy.spatial import cKDTree

    nodes = np.random.default_rng(3).uniform(0.0, 10.0, (3000, 2))
    tree = cKDTree(nodes)  # built first, so that the signal lands in the query, not in the build
    monkeypatch.setattr(graphs_module, "KNN_QUERY_CHUNK", len(nodes))  # one query of every node, in two threads
    hooks = stage_hooks(monkeypatch, "knn_pairs", signal.SIGINT)  # Ctrl-C while the main thread waits for them
    before = set(threading.enumerate())
    with pytest.raises(KeyboardInterrupt):
        graphs_module.knn_pairs(nodes, 24, tree=tree)
    assert hooks["sent"] == [signal.SIGINT] and sorted(hooks["ended"]) == ENDED["knn_pairs"]  # waited for
    assert _live_threads_besides(before) == []
    monkeypatch.undo()
    # The interpreter is still usable, and the same query (now whole) finds every node's 24 neighbours.
    monkeypatch.setattr(graphs_module, "KNN_QUERY_CHUNK", 1 << 12)
    i, j = graphs_module.knn_pairs(nodes[:2000], 5)
    expected = cKDTree(nodes[:2000]).query(nodes[:2000], k=6)[1][:, 1:]
    degree = np.bincount(np.r_[i, j], minlength=2000)
    assert np.all(degree >= 5) and len(i) <= 2000 * 5
    for node in (0, 999, 1999):
        assert set(expected[node]) <= set(j[i == node]) | set(i[j == node])


def test_ctrl_c_in_planner_construction_during_the_knn_build_leaves_no_thread_and_a_usable_session(monkeypatch):
    hooks = stage_hooks(monkeypatch, "knn_pairs", signal.SIGINT)  # the signal comes while the k-NN query runs
    one_peak = rmdijkstra.scenario("one-peak")
    before = set(threading.enumerate())
    with pytest.raises(KeyboardInterrupt):
        rmdijkstra.Planner(one_peak.surface, bounds=one_peak.bounds, graph="knn", samples=3000, rng=1, progress=False)
    assert hooks["sent"] == [signal.SIGINT] and sorted(hooks["ended"]) == ENDED["knn_pairs"]
    assert _live_threads_besides(before) == []
    monkeypatch.undo()
    planner = rmdijkstra.Planner(
        one_peak.surface, bounds=one_peak.bounds, graph="knn", samples=2000, rng=0, progress=False
    )
    assert 15.14 < planner.query((0, 0), (10, 10)).length < 15.4  # the docstring's example, as if never stopped


class _SlowLayout:
    """symmetric_layout, begun at once but ended only once the main thread waits for it (the weighing has
    stopped), 0.1 s later; with ``second``, it sends a second Ctrl-C to the main thread in that wait."""

    def __init__(self, second: bool):
        self.second, self.sent = second, []
        self.started, self.main_waits, self.ended = threading.Event(), threading.Event(), threading.Event()

    def __call__(self, *args):
        self.started.set()
        if self.main_waits.wait(10) and self.second:  # (never into a test that went on without waiting)
            self.sent.append(signal.SIGINT)
            signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
        time.sleep(0.1)
        try:
            return graphs_module.symmetric_layout(*args)
        finally:
            self.ended.set()


def _weighing_stops(monkeypatch, wire: Tripwire, layout: _SlowLayout):
    """Arm ``wire`` to raise on its third height once the weighing begins, and tell ``layout`` when the main
    thread waits for it (HelperThreads' wait, once the layout has begun)."""
    import rmdijkstra.roadmap.helpers as helpers_module

    original, wait = roadmap_module.weigh_pairs, helpers_module.wait

    def arming(*args, **kwargs):
        wire.at = wire.calls + 3
        return original(*args, **kwargs)

    def waited(*args, **kwargs):
        if layout.started.is_set():
            layout.main_waits.set()
        return wait(*args, **kwargs)

    monkeypatch.setattr(roadmap_module, "weigh_pairs", arming)
    monkeypatch.setattr(helpers_module, "wait", waited)


@pytest.mark.parametrize("graph", ["knn", "radius", "lattice"])
@pytest.mark.parametrize("second", [False, True], ids=["one Ctrl-C", "a second Ctrl-C while waiting"])
def test_ctrl_c_in_the_weighing_waits_for_the_layout_thread_and_leaves_none(monkeypatch, graph, second):
    wire, layout = Tripwire(), _SlowLayout(second)
    monkeypatch.setattr(roadmap_module, "symmetric_layout", layout)
    _weighing_stops(monkeypatch, wire, layout)
    options = {"resolution": 40} if graph == "lattice" else {"samples": 3000, "rng": 2}
    before = set(threading.enumerate())
    with pytest.raises(KeyboardInterrupt) as caught:
        rmdijkstra.Planner(FunctionSurface(wire, scale=10.0), bounds=BOUNDS, graph=graph, progress=False, **options)
    assert layout.ended.is_set()  # waited for, not abandoned
    assert layout.main_waits.is_set() and layout.sent == ([signal.SIGINT] if second else [])
    assert _live_threads_besides(before) == []
    # The interrupt raised is the surface's own (inside the weighing), not the second Ctrl-C.
    assert isinstance(caught.traceback[-1].locals.get("self"), Tripwire)


def cli_knn(samples: int) -> list[str]:
    return [
        "field",
        "--scenario",
        "one-peak",
        "--graph",
        "knn",
        "--samples",
        str(samples),
        "--seed",
        "1",
        "--source",
        "1,1",
        "--no-progress",
    ]


_STAGE_SCRIPT = (
    _STAGE_HOOKS
    + """
from rmdijkstra.cli.main import main

stage, signum, *argv = sys.argv[1:]
install(setattr, stage, int(signum))
status = main(argv)
if helpers_alive() or not ended:
    print(f"helper threads alive when main returned: {helpers_alive()}; ended: {ended}", file=sys.stderr)
    os._exit(99)
sys.exit(status)
"""
)

STAGES = pytest.mark.parametrize("stage", ["knn_pairs", "weigh_pairs"], ids=["k-NN query", "weighing"])


@STAGES
@pytest.mark.parametrize("signum, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130)], ids=["SIGTERM", "SIGINT"])
def test_a_knn_field_signalled_mid_build_waits_for_its_threads_and_says_one_line(
    run, monkeypatch, stage, signum, status
):
    hooks = stage_hooks(monkeypatch, stage, signum)
    before = set(threading.enumerate())
    code, _out, err = run(cli_knn(3000))
    assert hooks["sent"] == [signum] and sorted(hooks["ended"]) == ENDED[stage]  # waited for, not abandoned
    assert _live_threads_besides(before) == [] and hooks["helpers_alive"]() == []
    word = "terminated" if signum == signal.SIGTERM else "interrupted"
    assert code == status and err == f"rmdijkstra field: {word}; nothing had finished, and nothing was written\n"


@pytest.mark.slow
@pytest.mark.parametrize(
    "stage, signum, status",
    [("knn_pairs", signal.SIGTERM, 143), ("weigh_pairs", signal.SIGINT, 130)],
    ids=["k-NN query-SIGTERM", "weighing-SIGINT"],
)
def test_a_knn_field_signalled_mid_build_exits_with_its_status_never_a_crash(tmp_path, stage, signum, status):
    """The console script for real: its exit status, its one line, no thread left into the interpreter's exit."""
    path = tmp_path / "stage.py"
    path.write_text(_STAGE_SCRIPT)
    done = subprocess.run(
        [sys.executable, str(path), stage, str(int(signum)), *cli_knn(3000)],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    word = "terminated" if signum == signal.SIGTERM else "interrupted"
    assert done.returncode == status, (done.returncode, done.stderr)
    assert done.stderr.splitlines() == [f"rmdijkstra field: {word}; nothing had finished, and nothing was written"]


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 60), st.integers(1, 9), st.integers(1, 6), st.integers(0, 2**32 - 1))
def test_the_knn_query_in_our_threads_is_scipys_query(count, pieces, k, seed):
    """Split into pieces (more pieces than points too), the query returns what one scipy query returns."""
    from scipy.spatial import cKDTree

    from rmdijkstra.roadmap.helpers import HelperThreads, query_in_threads

    rng = np.random.default_rng(seed)
    nodes = rng.uniform(0.0, 1.0, (count + k, 2))
    points = rng.uniform(0.0, 1.0, (count, 2))
    tree = cKDTree(nodes)
    before = set(threading.enumerate())
    with HelperThreads(pieces, "rmdijkstra-test") as threads:
        distance, near = query_in_threads(threads, tree, points, k, pieces)
    expected_distance, expected_near = tree.query(points, k=k)
    np.testing.assert_array_equal(distance, np.reshape(expected_distance, (count, k)))
    np.testing.assert_array_equal(near, np.reshape(expected_near, (count, k)))
    assert _live_threads_besides(before) == []
