"""Shared fixtures and surfaces for the tests."""

import pytest
from hypothesis import HealthCheck, settings

# Deterministic, database-free Hypothesis runs: CI and every developer see the
# same examples; no timing-based checks, since tests never depend on wall-clock time.
settings.register_profile(
    "rmdijkstra", derandomize=True, database=None, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("rmdijkstra")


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
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
    ) as cluster:
        yield cluster
