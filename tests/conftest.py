"""Shared fixtures and surfaces for the tests."""

import warnings

import pytest
from hypothesis import HealthCheck, settings

from rmdijkstra.cli.main import main

# Deterministic, database-free Hypothesis runs: CI and every developer see the
# same examples; no timing-based checks, since tests never depend on wall-clock time.
settings.register_profile(
    "rmdijkstra", derandomize=True, database=None, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("rmdijkstra")


#: The fixture a test asks for when it runs on a real Dask cluster (directly, or through a module's ``cluster`` or
#: ``client``): such a test is end to end on purpose, so ``slow`` by the marker's definition (pyproject.toml).
CLUSTER_FIXTURE = "dask_cluster"


def pytest_collection_modifyitems(items):
    """Mark ``slow`` every test on the module's real Dask cluster of worker processes: ``-m "not slow"`` is the
    quick loop, and those two processes cost seconds to start and take a core from the other tests while they run
    (the quick loop's user time falls by a sixth without them). The Dask code path stays in the quick loop through
    the tests that start an in-process cluster of threads of their own (test_adversarial_batches.py)."""
    for item in items:
        if CLUSTER_FIXTURE in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(autouse=True, scope="session")
def _blas_on_one_thread():
    """BLAS on one thread for the whole session, as the command line runs it.

    The library never changes process-wide state; the test process, like the
    CLI, owns its process. The geodesic's dense solves are small, and some
    tests plan from two threads or beside worker processes: on a 2-core
    machine BLAS's own threads would only contend with them.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


@pytest.fixture(autouse=True, scope="session")
def _ctrl_c_raises():
    """Ctrl-C raises KeyboardInterrupt here, as in any terminal, even where the suite was started with SIGINT
    ignored (a shell starts a background job so, without job control, and Python then installs no handler).

    The interrupt tests send SIGINT to this process and to the commands it starts; a handler set here is
    reset to the default in a child at exec, so the child installs its own, as Python does in a terminal.
    """
    import signal

    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        yield
        return
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)


@pytest.fixture
def one_peak():
    import rmdijkstra

    return rmdijkstra.scenario("one-peak")


@pytest.fixture(scope="module")
def dask_cluster():
    """One real Dask LocalCluster per test module that uses it: two worker processes, one thread each.

    Starting one takes seconds, so a module's tests share it. It is not session-wide: its worker processes
    would then outlive the module, beside the interrupt tests that send this process SIGINT and check it is
    left with no child process. The tests that need a cluster of another shape (no workers, a silent
    scheduler) make their own."""
    import logging

    distributed = pytest.importorskip("dask.distributed")
    # ":0", a free port: None still serves the scheduler's HTTP routes on 8787, which a second cluster finds taken.
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.ERROR
    ) as cluster:
        yield cluster


def _show_warnings(caught) -> str:
    """What Python's default warning handler would have written to stderr."""
    return "".join(warnings.formatwarning(w.message, w.category, w.filename, w.lineno, w.line) for w in caught)


@pytest.fixture
def run(capsys):
    """``run(argv) -> (status, out, err)``: the CLI's exit status and its stdout and stderr.

    ``status`` is main's return value, or the code of a SystemExit (argparse's
    errors, --help, --version). Warnings the run emits are appended to ``err``,
    as the real command would print them on stderr (pytest captures them
    otherwise); the filters mimic Python's defaults.
    """

    def _run(argv):
        capsys.readouterr()  # drop anything earlier
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
                warnings.simplefilter("ignore", category)
            try:
                status = main(list(argv))
            except SystemExit as exit_:
                code = exit_.code
                status = 0 if code is None else code
        out, err = capsys.readouterr()
        return status, out, err + _show_warnings(caught)

    return _run
