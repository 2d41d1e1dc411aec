"""Shared fixtures and surfaces for the tests."""

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

# Deterministic, database-free Hypothesis runs: CI and every developer see the
# same examples; no timing-based checks, since tests never depend on wall-clock time.
settings.register_profile(
    "rmdijkstra", derandomize=True, database=None, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("rmdijkstra")


@pytest.fixture
def one_peak():
    import rmdijkstra

    return rmdijkstra.scenario("one-peak")
