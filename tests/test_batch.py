"""Batches: Planner.query_many and plan_many on a local pool and on a real Dask LocalCluster (two worker
processes), against serial runs float for float; failures by index with nothing lost; the extra missing."""

import json
import logging
import sys

import numpy as np
import pytest
from shapely.geometry import box

import rmdijkstra
from rmdijkstra import InvalidTypeError, InvalidValueError, MissingExtraError, NoPathError, plan_many
from rmdijkstra import batch as batch_module

distributed = pytest.importorskip("dask.distributed")

# The module's tests share one LocalCluster (conftest's dask_cluster, module-scoped): under xdist they run on one
# worker, so that it starts once and not once on each worker.
pytestmark = pytest.mark.xdist_group("batch-cluster")

BOUNDS = (-1.0, 11.0, -1.0, 11.0)
PAIRS = np.array(
    [
        [(0.0, 0.0), (10.0, 10.0)],
        [(10.0, 0.0), (0.5, 9.5)],
        [(2.0, 8.0), (9.0, 3.0)],
        [(1.0, 1.0), (1.0, 1.0)],
        [(5.0, 0.0), (5.0, 10.0)],
        [(0.0, 10.0), (10.0, 0.0)],
    ]
)
PLANNERS = {
    "complete": {"samples": 150, "rng": 0},
    "knn": {"graph": "knn", "samples": 800, "rng": 1},
    "geodesic": {"method": "geodesic"},
}


class FakeTerminal:
    """A stderr that says it is a terminal, keeping what is written to it."""

    def __init__(self):
        self.text = ""

    def write(self, text):
        self.text += text

    def flush(self):
        pass

    def isatty(self):
        return True


@pytest.fixture(scope="module")
def cluster(dask_cluster):
    """A real LocalCluster: two worker processes, one thread each (the session's one, see conftest.py)."""
    return dask_cluster


@pytest.fixture(scope="module")
def client(cluster):
    with distributed.Client(cluster) as connected:
        yield connected


@pytest.fixture(scope="module")
def local_one_peak(tmp_path_factory):
    """A local quick reproduction of one-peak with two seeds, its figures skipped, run once for the module:
    what a reproduction on a cluster must write. Its seed-0 runs are a one-seed run's, in order (each run plans
    with its own seed). (document, the folders whose figures were reached)."""
    import rmdijkstra.reproduce as rep

    drawn = []
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(rep, "_figures", lambda folder, *args, **kwargs: drawn.append(folder))
        document = rep.reproduce(
            tmp_path_factory.mktemp("local") / "results", scenarios=["one-peak"], seeds=2, quick=True, progress=False
        )
    return document, drawn


def first_seed_lengths(document) -> list[float]:
    """The lengths of a reproduction's seed-0 runs, in order: a one-seed reproduction's."""
    return [run["length"] for run in document["runs"] if run["seed"] == 0]


@pytest.fixture
def no_figures(monkeypatch):
    """Skip a reproduction's figures (most of a quick run's time), drawn in this process after the runs
    wherever they ran: the tests that use it compare documents, not figures (test_reproduce.py checks those)."""
    import rmdijkstra.reproduce as rep

    drawn = []
    monkeypatch.setattr(rep, "_figures", lambda folder, *args, **kwargs: drawn.append(folder))
    return drawn


def same(a, b) -> None:
    """Two results of one query are equal float for float (times aside)."""
    assert (a is None) == (b is None)
    if a is None:
        return
    assert a.length == b.length and a.graph_cost == b.graph_cost
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.curve, b.curve)
    assert a.error_estimate == b.error_estimate or (np.isnan(a.error_estimate) and np.isnan(b.error_estimate))


@pytest.mark.parametrize("name", list(PLANNERS))
def test_queries_on_a_pool_and_on_the_cluster_equal_serial_ones_float_for_float(one_peak, client, name):
    planner = one_peak.planner(**PLANNERS[name])
    serial = [planner.query(start, goal) for start, goal in PAIRS]
    for results in (planner.query_many(PAIRS, jobs=2), planner.query_many(PAIRS, client=client)):
        assert len(results) == len(PAIRS)
        for a, b in zip(serial, results):
            same(a, b)
    assert serial[3].length == 0.0 and serial[0].length > 14.14  # the start-equals-goal pair and a real one


def test_a_scheduler_address_works_like_a_client(one_peak, cluster):
    planner = one_peak.planner(graph="knn", samples=500, rng=3)
    by_address = planner.query_many(PAIRS[:3], client=cluster.scheduler_address)
    for a, b in zip(planner.query_many(PAIRS[:3]), by_address):
        same(a, b)


def test_the_planner_is_scattered_once_and_each_query_carries_only_its_points(one_peak, client, monkeypatch):
    planner = one_peak.planner(graph="knn", samples=500, rng=3)
    scattered, mapped = [], []
    scatter, map_ = client.scatter, client.map

    def counting_scatter(data, **options):
        scattered.append((data, options))
        return scatter(data, **options)

    def counting_map(function, *iterables, **options):
        mapped.append(iterables)
        return map_(function, *iterables, **options)

    monkeypatch.setattr(client, "scatter", counting_scatter)
    monkeypatch.setattr(client, "map", counting_map)
    planner.query_many(PAIRS, client=client)
    assert len(scattered) == 1 and scattered[0][0].value is planner and scattered[0][1]["broadcast"] is True
    ((_, planners, chunks),) = mapped
    assert len({id(p) for p in planners}) == 1 and not isinstance(planners[0], rmdijkstra.Planner)  # a future
    items = [item for chunk in chunks for item in chunk.value]
    assert len(items) == len(PAIRS) and all(len(item) == 3 and item[0].shape == (2,) for item in items)


def test_a_result_comes_back_without_the_planners_own_arrays_and_gets_them_back(one_peak):
    """What a worker sends is the result less the planner's samples, surface and the nodes made of them; once
    back, the result holds this process's planner's own objects, and equals the serial one."""
    import pickle

    from rmdijkstra.planner import _packed, _unpacked

    planner = one_peak.planner(graph="knn", samples=4000, rng=0)
    result = planner.query((0.0, 0.0), (10.0, 10.0))
    sent = pickle.dumps(_packed(planner, result))
    assert len(sent) < len(pickle.dumps(result)) - 4000 * 2 * 8 * 2  # neither points nor nodes travel
    back = _unpacked(planner, pickle.loads(sent))
    same(back, result)
    assert back.points is planner.points and back.surface is planner.surface
    np.testing.assert_array_equal(back.nodes, result.nodes)
    assert _packed(planner, None) is None and _unpacked(planner, None) is None


def test_a_local_pool_pickles_the_planner_once_for_all_its_workers(one_peak, monkeypatch):
    planner = one_peak.planner(graph="knn", samples=500, rng=3)
    sent = []
    dumps = batch_module._dumps
    monkeypatch.setattr(batch_module, "_dumps", lambda value: sent.append(value) or dumps(value))
    results = planner.query_many(np.repeat(PAIRS, 4, axis=0), jobs=2)  # 24 queries in several chunks
    assert sum(value is planner for value in sent) == 1 and len(sent) > 2 and len(results) == 24


def walled():
    """A planner whose roadmap a wall at x = 5 splits in two: pairs across it have no path."""
    wall = box(4.5, -2.0, 5.5, 12.0)
    return rmdijkstra.Planner(
        rmdijkstra.scenario("one-peak").surface, bounds=BOUNDS, graph="knn", samples=600, rng=0, obstacles=wall
    )


ACROSS = np.array([[(1.0, 1.0), (2.0, 9.0)], [(1.0, 1.0), (9.0, 9.0)], [(8.0, 1.0), (9.0, 9.0)]])


@pytest.mark.parametrize("where", ["here", "pool", "cluster"])
def test_a_failed_query_is_raised_with_its_index_once_the_others_are_done(client, where):
    planner = walled()
    options = {"here": {}, "pool": {"jobs": 2}, "cluster": {"client": client}}[where]
    with pytest.raises(NoPathError, match=r"pair 1 of 3 \(pass on_no_path='none'") as caught:
        planner.query_many(ACROSS, **options)
    error = caught.value
    assert error.index == 1 and len(error.results) == 3 and error.results[1] is error
    assert error.start == (1.0, 1.0) and error.goal == (9.0, 9.0)
    for got, (start, goal) in zip([error.results[0], error.results[2]], ACROSS[[0, 2]]):
        same(got, planner.query(start, goal))
    returned = planner.query_many(ACROSS, errors="return", **options)
    assert isinstance(returned[1], NoPathError)
    same(returned[0], error.results[0])
    assert planner.query_many(ACROSS, on_no_path="none", **options)[1] is None


def test_plan_many_equals_plan_on_every_task_and_sends_each_surface_once(one_peak, client, monkeypatch):
    tasks = [
        dict(
            surface=one_peak.surface,
            start=one_peak.start,
            goal=one_peak.goal,
            bounds=one_peak.bounds,
            samples=200,
            rng=seed,
        )
        for seed in range(4)
    ]
    tasks.append(
        dict(surface="sin(x) * cos(y)", start=(0, 0), goal=(3, 2), bounds=(0, 3, 0, 2), graph="knn", samples=300, rng=5)
    )
    serial = [rmdijkstra.plan(**task) for task in tasks]
    scattered = []
    scatter = client.scatter
    monkeypatch.setattr(client, "scatter", lambda data, **options: scattered.append(data) or scatter(data, **options))
    for results in (plan_many(tasks), plan_many(tasks, jobs=2), plan_many(tasks, client=client)):
        for a, b in zip(serial, results):
            same(a, b)
    assert [shipped.value for shipped in scattered] == [(one_peak.surface, "sin(x) * cos(y)")]  # two, once


def test_a_failed_task_keeps_the_others_and_names_its_index(one_peak, client):
    good = dict(
        surface=one_peak.surface, start=one_peak.start, goal=one_peak.goal, bounds=one_peak.bounds, samples=200, rng=0
    )
    tasks = [good, dict(good, start=(50.0, 50.0)), dict(good, rng=1)]
    for options in ({}, {"jobs": 2}, {"client": client}):
        with pytest.raises(
            InvalidValueError, match=r"start \(50.0, 50.0\) is outside the bounds.*; task 1 of 3"
        ) as caught:
            plan_many(tasks, **options)
        assert caught.value.index == 1
        same(caught.value.results[2], rmdijkstra.plan(**tasks[2]))
        returned = plan_many(tasks, errors="return", **options)
        assert isinstance(returned[1], InvalidValueError) and returned[0].length == caught.value.results[0].length


def test_reproduce_on_the_cluster_writes_what_a_local_run_writes_times_aside(
    cluster, tmp_path, no_figures, local_one_peak
):
    from rmdijkstra.reproduce import reproduce

    local, drawn = local_one_peak
    options = dict(scenarios=["one-peak"], seeds=2, quick=True, progress=False)
    remote = reproduce(tmp_path / "remote", scheduler=cluster.scheduler_address, **options)

    def timeless(value):
        if isinstance(value, dict):
            return {k: timeless(v) for k, v in value.items() if "time" not in k}
        return [timeless(v) for v in value] if isinstance(value, list) else value

    assert timeless(local) == timeless(remote) and len(local["runs"]) == 30
    assert len(no_figures) == len(drawn) == 1  # each reproduction still reached its figures
    assert local["runs"][0]["time_s"] > 0.0 and "mean_time_s" in local["summary"]["paper"]["one-peak"]["dijkstra"]
    written = json.loads((tmp_path / "remote" / "results.json").read_text())
    assert [run["length"] for run in written["runs"]] == [run["length"] for run in local["runs"]]


def test_the_command_line_runs_reproduce_on_a_scheduler(cluster, tmp_path, capsys, no_figures, local_one_peak):
    from rmdijkstra.cli.main import main

    out = tmp_path / "results"
    code = main(
        [
            "reproduce",
            "--quick",
            "--scenario",
            "one-peak",
            "--seeds",
            "1",
            "--no-progress",
            "--scheduler",
            cluster.scheduler_address,
            "--out",
            str(out),
        ]
    )
    assert code == 0 and (out / "results.json").exists()
    assert "15 runs (1 seeds) written" in capsys.readouterr().out
    written = json.loads((out / "results.json").read_text())
    assert [run["length"] for run in written["runs"]] == first_seed_lengths(local_one_peak[0])


def test_a_bar_shows_on_a_terminal_only(monkeypatch):
    terminal = FakeTerminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    assert batch_module.run_batch(lambda shared, item: item * shared, [1, 2, 3], shared=2, what="pair") == [2, 4, 6]
    assert "pairs:" in terminal.text and "/3 [" in terminal.text  # (tqdm redraws at most every 0.1 s)
    quiet = FakeTerminal()
    monkeypatch.setattr(sys, "stderr", quiet)
    batch_module.run_batch(lambda shared, item: item, [1, 2], progress=False)
    assert quiet.text == ""


def test_bad_batch_options_are_clear_errors_before_any_work(one_peak, client):
    planner = one_peak.planner(graph="knn", samples=300, rng=0)
    with pytest.raises(InvalidValueError, match="jobs must be an integer >= 1, got 0"):
        planner.query_many(PAIRS, jobs=0)
    with pytest.raises(InvalidValueError, match="unknown errors 'ignore'"):
        planner.query_many(PAIRS, errors="ignore")
    with pytest.raises(InvalidValueError, match=r"give client .* or jobs .*, not both"):
        planner.query_many(PAIRS, client=client, jobs=2)
    with pytest.raises(InvalidTypeError, match=r"client must be a dask\.distributed\.Client .* got 42"):
        planner.query_many(PAIRS, client=42)
    for empty in ([], np.empty((0, 2, 2))):  # the options are checked with no pair to run too
        with pytest.raises(InvalidValueError, match="jobs must be an integer >= 1, got 0"):
            planner.query_many(empty, jobs=0)
        with pytest.raises(InvalidTypeError, match="client must be"):
            planner.query_many(empty, client=123)
    with pytest.raises(InvalidTypeError, match="progress must be True or False, got 'no'"):
        planner.query_many(PAIRS, progress="no")
    with pytest.raises(InvalidTypeError, match="progress must be True or False, got None"):
        plan_many([], progress=None)
    with pytest.raises(InvalidValueError, match=r"pairs\[1\] start .* outside"):
        planner.query_many([PAIRS[0], [(40.0, 0.0), (1.0, 1.0)]], client=client)
    with pytest.raises(InvalidValueError, match="client 'notanaddress' is not a Dask scheduler's address"):
        planner.query_many(PAIRS, client="notanaddress")
    good = dict(surface=one_peak.surface, start=one_peak.start, goal=one_peak.goal)
    with pytest.raises(InvalidTypeError, match=r"tasks\[1\] must be a dict"):
        plan_many([good, 3])
    with pytest.raises(InvalidValueError, match=r"tasks\[0\] has no 'goal'"):
        plan_many([{"surface": one_peak.surface, "start": (0, 0)}])
    with pytest.raises(InvalidValueError, match=r"tasks\[0\] has 'sample', which is not a parameter of plan"):
        plan_many([dict(good, sample=3)])
    for wrong in (good, None, 5, "tasks"):
        with pytest.raises(InvalidTypeError, match="tasks must be a sequence of dicts"):
            plan_many(wrong)
    with pytest.raises(InvalidValueError, match=r"tasks\[0\] goal must be finite.*task 0 of 1"):
        plan_many([dict(good, goal=(1.0, float("nan")))])  # (it fails in its place: the others would run)
    with pytest.raises(InvalidValueError, match=r"tasks\[0\] gives 'progress'"):
        plan_many([dict(good, progress=True)])
    shared = np.random.default_rng(4)
    with pytest.raises(InvalidValueError, match=r"tasks\[2\] and tasks\[0\] share one numpy random generator"):
        plan_many([dict(good, rng=shared), dict(good, rng=5), dict(good, rng=shared)])
    assert plan_many([]) == [] and planner.query_many([], client=client) == []


def test_a_silent_scheduler_address_is_a_clear_error_within_the_connect_timeout(one_peak, monkeypatch):
    # The wait is connect's _CONNECT_SECONDS (10 s): made short here, the message is the same and names it.
    monkeypatch.setattr(batch_module, "_CONNECT_SECONDS", 0.5)
    planner = one_peak.planner(graph="knn", samples=300, rng=0)
    with pytest.raises(
        InvalidValueError, match=r"client 'tcp://127\.0\.0\.1:9': no Dask scheduler answered there within 0\.5 s \("
    ):
        planner.query_many(PAIRS, client="tcp://127.0.0.1:9")


def test_a_planner_that_cannot_be_pickled_is_a_clear_error_for_a_pool(monkeypatch):
    import threading

    planner = rmdijkstra.Planner("x * y", bounds=(0, 1, 0, 1), graph="knn", samples=50, rng=0)
    planner.held = threading.Lock()  # something no pickler can send
    with pytest.raises(InvalidValueError, match=r"cannot be sent to worker processes.*jobs=1"):
        planner.query_many([((0, 0), (1, 1))] * 3, jobs=2)


def test_without_dask_a_client_names_the_extra(one_peak, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails as if it were not installed
    planner = one_peak.planner(graph="knn", samples=300, rng=0)
    with pytest.raises(MissingExtraError, match=r'pip install "rmdijkstra\[dask\]"'):
        planner.query_many(PAIRS, client="tcp://127.0.0.1:8786")
    from rmdijkstra.reproduce import reproduce

    with pytest.raises(MissingExtraError, match=r"scheduler .*rmdijkstra\[dask\]"):
        reproduce("unused", scheduler="tcp://127.0.0.1:8786")


@pytest.mark.slow
def test_the_readmes_cluster_recipe_dask_scheduler_and_dask_worker_then_reproduce(tmp_path, local_one_peak):
    """The README's three lines, as processes of their own: `dask scheduler`, `dask worker ADDRESS`, and
    `rmdijkstra reproduce --scheduler ADDRESS` (on the quick settings, one scenario and one seed)."""
    import shutil
    import subprocess
    import time
    from pathlib import Path

    dask = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
    if dask is None:
        pytest.skip("the dask command is not installed beside this Python")
    information = tmp_path / "scheduler.json"
    scheduler = subprocess.Popen(
        [dask, "scheduler", "--port", "0", "--no-dashboard", "--scheduler-file", str(information)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    processes = [scheduler]
    try:
        for _ in range(600):  # it writes the file once it listens
            if information.exists() and information.stat().st_size:
                break
            time.sleep(0.05)
        address = json.loads(information.read_text())["address"]
        processes.append(
            subprocess.Popen(
                [dask, "worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard"],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        with distributed.Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        out = tmp_path / "results"
        command = [
            str(Path(sys.executable).parent / "rmdijkstra"),
            "reproduce",
            "--quick",
            "--scenario",
            "one-peak",
            "--seeds",
            "1",
            "--no-progress",
            "--out",
            str(out),
            "--scheduler",
            address,
        ]
        if not Path(command[0]).exists():
            command[:1] = [sys.executable, "-m", "rmdijkstra"]
        # A guard against a hang, not a measure: a busy machine (under -n, beside the other tests) takes minutes.
        finished = subprocess.run(command, capture_output=True, text=True, timeout=900)
        assert finished.returncode == 0, finished.stderr
        assert "15 runs (1 seeds) written" in finished.stdout
        remote = json.loads((out / "results.json").read_text())
        assert [run["length"] for run in remote["runs"]] == first_seed_lengths(local_one_peak[0])
    finally:
        for process in reversed(processes):
            process.terminate()
        for process in processes:
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:  # never leave a worker behind
                process.kill()
                process.wait()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--scheduler", "notanaddress"], "--scheduler 'notanaddress' is not a Dask scheduler's address"),
        (["--scheduler", "tcp://127.0.0.1:9", "--jobs", "2"], "give --scheduler (a Dask cluster) or --jobs"),
    ],
)
def test_the_command_line_names_the_scheduler_flag_in_one_line(tmp_path, capsys, argv, message):
    from rmdijkstra.cli.main import main

    code = main(["reproduce", "--quick", "--out", str(tmp_path / "r"), *argv])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "r").exists()


# With SHOW_AFTER at 0 every stage shows at once, and each stage ends with done == total whatever its size:
# a small roadmap shows (or hides) the same stages as a long build.
STAGES_SAMPLES = 500


def test_a_long_build_shows_its_stages_on_a_terminal_and_nothing_when_told_not_to(one_peak, monkeypatch):
    from rmdijkstra import _progress

    monkeypatch.setattr(_progress, "SHOW_AFTER", 0.0)  # every stage counts as long, however small the roadmap
    terminal = FakeTerminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    planner = one_peak.planner(graph="knn", samples=STAGES_SAMPLES, rng=0)
    planner.query(one_peak.start, one_peak.goal)
    assert "k-NN query" in terminal.text and "weighing edges" in terminal.text and "search" in terminal.text
    quiet = FakeTerminal()
    monkeypatch.setattr(sys, "stderr", quiet)
    rmdijkstra.plan(
        one_peak.surface,
        one_peak.start,
        one_peak.goal,
        bounds=one_peak.bounds,
        graph="knn",
        samples=STAGES_SAMPLES,
        rng=0,
        progress=False,
    )
    assert quiet.text == ""
    with pytest.raises(InvalidTypeError, match="progress must be True or False, got 'yes'"):
        one_peak.planner(graph="knn", samples=100, rng=0, progress="yes")


def _lambda_surface_planner():
    surface = rmdijkstra.FunctionSurface(
        lambda x, y: np.sin(x) * np.cos(y), lambda x, y: (np.cos(x) * np.cos(y), -np.sin(x) * np.sin(y))
    )
    return rmdijkstra.Planner(surface, bounds=(0, 3, 0, 2), graph="knn", samples=400, rng=0)


def test_a_surface_and_a_rule_defined_by_lambdas_go_to_a_pool_and_a_cluster(client):
    """cloudpickle (which Dask brings) sends what pickle cannot; the results keep their surface, as serial ones do."""
    planner = _lambda_surface_planner()
    pairs = [((0.2, 0.2), (2.8, 1.8)), ((2.5, 0.1), (0.1, 1.9)), ((1.0, 1.0), (2.0, 0.5))]
    serial = [planner.query(*pair) for pair in pairs]
    for results in (planner.query_many(pairs, jobs=2), planner.query_many(pairs, client=client)):
        for a, b in zip(serial, results):
            same(a, b)
            assert b.surface is planner.surface
    rule = dict(
        surface=planner.surface,
        start=(0.2, 0.2),
        goal=(2.8, 1.8),
        bounds=(0, 3, 0, 2),
        graph="knn",
        samples=300,
        rng=1,
        obstacles=lambda x, y: (x - 1.5) ** 2 + (y - 1.0) ** 2 < 0.09,
    )
    tasks = [rule, dict(rule, rng=2)]
    serial = [rmdijkstra.plan(**task) for task in tasks]
    for results in (plan_many(tasks, jobs=2), plan_many(tasks, client=client)):
        for a, b in zip(serial, results):
            same(a, b)
            assert b.surface is not None and b.to_dict()["statistics"] == a.to_dict()["statistics"]


def test_a_batchs_error_pickles_with_its_index_and_results(client):
    import pickle

    with pytest.raises(NoPathError) as caught:
        walled().query_many(ACROSS)
    copy = pickle.loads(pickle.dumps(caught.value))
    assert type(copy) is NoPathError and copy.index == 1 and copy.results[1] is copy
    assert copy.start == (1.0, 1.0) and copy.goal == (9.0, 9.0) and copy.hint == caught.value.hint
    assert str(copy) == str(caught.value)


def _dies_at_the_third(shared, item):
    import os

    if item == 3:
        os._exit(1)  # the worker process dies under its chunk
    return item * shared


def test_a_worker_that_dies_fails_its_own_chunk_and_the_rest_is_kept(monkeypatch):
    monkeypatch.setattr(batch_module, "CHUNKS_PER_WORKER", 4)  # 16 items: chunks of 2
    items = list(range(16))
    outcome = batch_module.run_batch(_dies_at_the_third, items, shared=10, jobs=2, errors="return", progress=False)
    lost = [index for index, value in enumerate(outcome) if isinstance(value, rmdijkstra.RMDijkstraError)]
    assert lost == [2, 3] and "worker process running it failed" in str(outcome[3])  # its chunk, and only it
    assert [outcome[index] for index in items if index not in lost] == [10 * i for i in items if i not in lost]
    with pytest.raises(rmdijkstra.RMDijkstraError, match=r"task 2 of 16; 1 other run\(s\) failed too") as caught:
        batch_module.run_batch(_dies_at_the_third, items, shared=10, jobs=2, progress=False)
    assert caught.value.index == 2 and caught.value.results[15] == 150


def test_a_cluster_without_workers_is_a_clear_error(monkeypatch):
    scheduler = distributed.LocalCluster(n_workers=0, dashboard_address=":0", silence_logs=logging.ERROR)
    monkeypatch.setattr(batch_module, "_WORKER_WAIT_SECONDS", 0.5)
    try:
        with pytest.raises(InvalidValueError, match=r"scheduler: the Dask cluster at .* has no workers .* dask worker"):
            from rmdijkstra.reproduce import _run_all, tasks

            _run_all(tasks(["one-peak"], 1, (100,))[:2], 1, False, scheduler.scheduler_address)
    finally:
        scheduler.close()


def test_pairs_may_come_from_a_generator(one_peak):
    planner = one_peak.planner(graph="knn", samples=300, rng=0)
    from_generator = planner.query_many(((start, goal) for start, goal in PAIRS[:3]))
    for a, b in zip(planner.query_many(PAIRS[:3]), from_generator):
        same(a, b)


@pytest.mark.parametrize("origin, extent", [((500_000.0, 5_000_000.0), 1000.0), ((0.0, 0.0), 1e-3)])
def test_batches_at_utm_sized_and_tiny_scales_on_a_plane_keep_to_its_closed_form(client, origin, extent):
    """On z = 0.3 x + 0.2 y every straight segment is a geodesic of known length: each route of a k-NN roadmap,
    at UTM-sized coordinates in metres and in a millimetre workspace, measures within 1 % above it, and the
    pool's and the cluster's routes are the serial ones, float for float."""
    from support import TiltedPlane, tilted_length

    x0, y0 = origin
    plane = TiltedPlane(0.3, 0.2)
    surface = rmdijkstra.FunctionSurface(plane.height, plane.gradient)
    planner = rmdijkstra.Planner(surface, bounds=(x0, x0 + extent, y0, y0 + extent), graph="knn", samples=3000, rng=0)
    pairs = [
        ((x0 + f * extent, y0 + g * extent), (x0 + h * extent, y0 + e * extent))
        for f, g, h, e in [(0.05, 0.05, 0.95, 0.95), (0.9, 0.1, 0.1, 0.8), (0.5, 0.02, 0.5, 0.98)]
    ]
    serial = planner.query_many(pairs)
    for (start, goal), result in zip(pairs, serial):
        exact = tilted_length(0.3, 0.2, start, goal)
        assert exact * (1 - 1e-9) <= result.length <= exact * 1.01
    for results in (planner.query_many(pairs, jobs=2), planner.query_many(pairs, client=client)):
        for a, b in zip(serial, results):
            same(a, b)
    tasks = [
        dict(
            surface=surface,
            start=pairs[0][0],
            goal=pairs[0][1],
            bounds=planner.bounds,
            graph="knn",
            samples=500,
            rng=seed,
        )
        for seed in range(3)
    ]
    for a, b in zip([rmdijkstra.plan(**task) for task in tasks], plan_many(tasks, client=client)):
        same(a, b)
