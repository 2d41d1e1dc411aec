"""Behaviour the suite covered before issue 26's refactor and that no longer lies on a library path.

``benchmarks/coverage_lost.py`` (8f0cdab's suite against today's) found three lines that only a direct
caller now reaches; each is tested here at its unit, with the value it gives.
"""

from __future__ import annotations

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra.methods.registry import weights_description


def test_weights_without_a_quadrature_are_the_3d_chord():
    """The summary now names a chord cost by the registry's entry; the helper still says it for a direct caller."""
    assert weights_description(None) == "3-D chord weights"
    assert weights_description(16) == "surface-length weights (Gauss-Legendre order 16)"


def test_a_complete_graphs_planner_counts_every_pair_in_its_repr():
    """A complete graph is implicit (no adjacency): its edges are all n (n - 1) / 2 pairs of its nodes."""
    s = rmdijkstra.scenario("one-peak")
    planner = rmdijkstra.Planner(s.surface, bounds=s.bounds, method="rm-dijkstra", graph="complete", samples=30, rng=0)
    n = len(planner.points)
    assert planner.roadmap.adjacency is None
    assert planner.roadmap.edges == n * (n - 1) // 2
    assert f"edges={n * (n - 1) // 2:,})" in repr(planner)


def test_a_frame_that_wraps_without_a_centre_gives_longitudes_0_to_360():
    """``wraps`` alone (no ``centre_lon``) returns the 0..360 convention: a point west of Greenwich at 359."""
    pyproj = pytest.importorskip("pyproj")
    from rmdijkstra.surfaces.frame import CoordinateFrame, local_projection

    geographic = pyproj.CRS("EPSG:4326")
    plane = local_projection(geographic, 0.0, 45.0)
    frame = CoordinateFrame(geographic, plane, wraps=True)
    x, y = frame.to_plane(np.array([-1.0, 1.0]), np.array([45.0, 45.0]))
    lon, lat = frame.from_plane(x, y)
    np.testing.assert_allclose(lon, [359.0, 1.0], atol=1e-9)
    np.testing.assert_allclose(lat, [45.0, 45.0], atol=1e-9)
    unwrapped = CoordinateFrame(geographic, plane, wraps=False).from_plane(x, y)[0]
    np.testing.assert_allclose(unwrapped, [-1.0, 1.0], atol=1e-9)
