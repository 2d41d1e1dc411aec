"""Shared fixtures and surfaces for the tests."""

import numpy as np
import pytest
from hypothesis import settings

# Deterministic, database-free Hypothesis runs: CI and every developer see the same examples.
settings.register_profile("rmdijkstra", derandomize=True, database=None, deadline=None)
settings.load_profile("rmdijkstra")


@pytest.fixture
def one_peak():
    import rmdijkstra

    return rmdijkstra.scenario("one-peak")
