"""The global stage's ranking: corridors the lattice's error cannot exclude are refined, or said to be left.

The surface: one peak a hair above the route from (0, 0) to (10, 0), so the two valleys either side of it
differ by 0.17 % in length (the lower one is shorter), on bounds whose lattice sits differently on either
side (its rows are not symmetric about the route): the lattice's errors there differ by more than that, and
its costs rank the longer valley first. With the global stage's first search cut to one corridor
(``_MAX_CORRIDORS``), only the ranking past it (:func:`~rmdijkstra.geodesic.corridors.could_be_shorter`) can
find the shorter valley.
"""

import importlib

import numpy as np
import pytest
from matplotlib.path import Path

from rmdijkstra import GaussianPeaks, RMDijkstraWarning, plan
from rmdijkstra.geodesic.finder import encloses

corridors = importlib.import_module("rmdijkstra.geodesic.corridors")

PEAK = GaussianPeaks([6.0], [(5.0, 0.01)], sigmas=np.sqrt(2.5))
START, GOAL = (0.0, 0.0), (10.0, 0.0)
BOUNDS = (-1.0, 11.0, -5.29, 5.0)  # the lattice's rows offset differently below the route than above it


def _geodesic(**options):
    return plan(PEAK, START, GOAL, method="geodesic", bounds=BOUNDS, **options)


@pytest.fixture(scope="module")
def full():
    """The default run: its first search finds both valleys (and a third, round the far side) and refines them."""
    return _geodesic()


def test_the_lattice_ranks_the_longer_valley_first(full):
    found = full.diagnostics["corridors"]
    assert found[0]["graph_cost"] < found[1]["graph_cost"]
    assert found[0]["length"] > found[1]["length"] * (1 + 1e-3)  # 0.17 % longer, in truth
    assert full.length == pytest.approx(found[1]["length"], rel=1e-12)
    assert full.diagnostics["converged"] and full.diagnostics["unrefined_corridors"] == []


def test_the_ranking_refines_the_valley_the_lattice_ranked_second(full, monkeypatch):
    monkeypatch.setattr(corridors, "_MAX_CORRIDORS", 1)  # the first search takes the lattice's best only
    result = _geodesic()
    found = result.diagnostics["corridors"]
    assert len(found) == 2  # the second found by the ranking past the first
    assert result.length == pytest.approx(full.length, rel=1e-10)
    assert result.length < found[0]["length"] * (1 - 1e-3)
    assert result.diagnostics["converged"] and result.diagnostics["unrefined_corridors"] == []
    # lower_bound_estimate is the lattice cost over 1 + 2.5 times the best corridor's own lattice excess.
    best = min(found, key=lambda c: c["length"])
    factor = 1 + 2.5 * (best["graph_cost"] / best["length"] - 1)
    for c in found:
        assert c["lower_bound_estimate"] == pytest.approx(c["graph_cost"] / factor, rel=1e-12)
    assert found[0]["lower_bound_estimate"] < result.length  # why the second had to be looked at


def test_a_corridor_left_by_the_cap_is_listed_and_the_result_is_not_converged(full, monkeypatch):
    monkeypatch.setattr(corridors, "_MAX_CORRIDORS", 1)
    monkeypatch.setattr(corridors, "_MAX_REFINED_CORRIDORS", 1)  # nothing past the first may be refined
    with pytest.warns(RMDijkstraWarning, match="unrefined_corridors"):
        result = _geodesic()
    diagnostics = result.diagnostics
    assert not diagnostics["converged"]
    assert "may hold a shorter geodesic" in diagnostics["reason"]
    assert len(diagnostics["corridors"]) == 1
    assert result.length == pytest.approx(full.diagnostics["corridors"][0]["length"], rel=1e-10)  # the longer
    (left,) = diagnostics["unrefined_corridors"]
    shorter = full.diagnostics["corridors"][1]
    assert left["graph_cost"] == pytest.approx(shorter["graph_cost"], rel=1e-12)  # the shorter valley's
    assert left["lower_bound_estimate"] < result.length
    assert "not a bound" in left["why"]
    assert left["via"][1] < 0  # below the peak: the lower valley


def test_encloses_agrees_with_matplotlib_on_random_polygons():
    rng = np.random.default_rng(5)
    grid = np.linspace(-1.1, 1.1, 11)
    points = np.column_stack([c.ravel() for c in np.meshgrid(grid, grid)]) * 1e3 + (7e5, 4e6)
    for trial in range(12):
        k = int(rng.integers(3, 40))
        if trial % 2:  # star-shaped
            angle, radius = np.sort(rng.uniform(0, 2 * np.pi, k)), rng.uniform(0.2, 1.0, k)
            ring = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
        else:  # self-intersecting: the even-odd rule
            ring = rng.uniform(-1, 1, (k, 2))
        ring = ring * 1e3 + (7e5, 4e6)  # UTM-sized coordinates
        inside = Path(ring).contains_points(points)
        assert [encloses(ring, p[None]) for p in points] == inside.tolist()
        assert encloses(ring, points) == inside.any()
    assert not encloses(ring, points[:0])
