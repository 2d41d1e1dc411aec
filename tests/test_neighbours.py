"""A raster's neighbouring local geodesics: the best curve shifted a cell or so sideways, screened, refined."""

import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra.geodesic import neighbours
from rmdijkstra.geodesic.neighbours import NEIGHBOUR_OFFSETS, NEIGHBOUR_ROUNDS, cell_size, probe, shifted_polylines
from rmdijkstra.geodesic.refine import first_curve

try:
    import rasterio
except ImportError:  # the geo extra
    rasterio = None


def test_a_shift_keeps_the_ends_and_moves_the_middle_by_its_offset_square_to_the_curve():
    # A straight curve along x: its shifts are parallel lines at +-offset cells in y, tapered to the fixed ends.
    curve = first_curve(np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]]))
    cell, bounds = 0.2, (0.0, 10.0, -5.0, 5.0)
    shifted = shifted_polylines(curve, cell, bounds)
    assert len(shifted) == 2 * len(NEIGHBOUR_OFFSETS)
    for (offset, side), polyline in zip([(o, s) for o in NEIGHBOUR_OFFSETS for s in (1.0, -1.0)], shifted, strict=True):
        np.testing.assert_array_equal(polyline[[0, -1]], [[0.0, 0.0], [10.0, 0.0]])
        middle = polyline[len(polyline) // 2]
        assert middle[0] == pytest.approx(5.0, abs=1e-12)
        assert middle[1] == pytest.approx(side * offset * cell, rel=1e-12)
        assert np.all(np.abs(polyline[:, 1]) <= offset * cell * (1 + 1e-12))  # never further than its offset


def test_a_shift_stays_in_the_bounds():
    curve = first_curve(np.array([[0.0, 0.0], [5.0, 0.01], [10.0, 0.0]]))
    for polyline in shifted_polylines(curve, 1.0, (0.0, 10.0, 0.0, 5.0)):
        assert polyline[:, 1].min() >= 0.0 and polyline[:, 1].max() <= 5.0


def test_only_a_raster_has_cells_to_probe_by():
    raster = rmdijkstra.RasterSurface(np.zeros((4, 5)), x=np.arange(5) * 2.0, y=np.arange(4) * 3.0)
    assert cell_size(raster) == 3.0
    assert cell_size(rmdijkstra.FunctionSurface(lambda x, y: 0 * x)) is None


@dataclass
class _Found:
    length: float
    curve: object = None

    @property
    def shortest_curve(self):
        return self.curve

    @property
    def refined(self):
        return self


def _straight():
    return first_curve(np.array([[0.0, 0.0], [10.0, 0.0]]))


def test_probing_stops_at_the_first_round_that_finds_nothing_shorter():
    candidates = [_Found(10.0, _straight())]
    screened = []
    found = probe(candidates, 0.1, (0, 10, -1, 1), lambda p: screened.append(p) or _Found(10.5, _straight()), None)
    assert found == {"rounds": 1, "probes": 2 * len(NEIGHBOUR_OFFSETS), "shorter": 0, "settled": True}
    assert len(candidates) == 1 and len(screened) == 2 * len(NEIGHBOUR_OFFSETS)


def test_a_shorter_neighbour_is_refined_becomes_the_best_and_is_probed_round():
    lengths = iter([9.0, 9.5, 9.0, 9.0] + [9.0] * 8)  # round 1: the first shift screens shorter, the rest not
    refined = []

    def refine_fully(candidate):
        refined.append(candidate.length)
        return _Found(candidate.length - 0.5, _straight())  # refined: shorter still

    candidates = [_Found(10.0, _straight())]
    found = probe(candidates, 0.1, (0, 10, -1, 1), lambda p: _Found(next(lengths), _straight()), refine_fully)
    # Round 1 refines 9.0 -> 8.5 (the best now); nothing else screens below 8.5, so round 2 finds none.
    assert refined == [9.0] and [c.length for c in candidates] == [10.0, 8.5]
    assert found == {"rounds": 2, "probes": 4 * len(NEIGHBOUR_OFFSETS), "shorter": 1, "settled": True}


def test_neighbours_that_keep_getting_shorter_leave_it_unsettled():
    best = [10.0]

    def screened(polyline):
        best[0] -= 1.0
        return _Found(best[0], _straight())

    candidates = [_Found(10.0, _straight())]
    found = probe(candidates, 0.1, (0, 10, -1, 1), screened, lambda c: c)
    assert found["rounds"] == NEIGHBOUR_ROUNDS and not found["settled"]
    assert found["shorter"] == NEIGHBOUR_ROUNDS * 2 * len(NEIGHBOUR_OFFSETS)


def test_a_polyline_best_is_not_probed():
    assert probe([_Found(10.0, None)], 0.1, (0, 10, -1, 1), None, None) == {
        "rounds": 0,
        "probes": 0,
        "shorter": 0,
        "settled": False,
    }


# jacksboro, route 14 of benchmarks/real_terrain.py (seed 27): the corridor's geodesic, converged to 8e-13,
# was 11492.64 m; MMP's exact polyhedral path, re-measured on the same spline, 11491.82 m; refined from MMP's
# path, or from the geodesic shifted half a cell to its right, 11488.57 m.
ROUTE_14 = ((732613.893, 4068316.905), (740205.749, 4060087.479))
MMP_REMEASURED_14 = 11491.815598704163


@pytest.fixture(scope="module")
def jacksboro(tmp_path_factory):
    if rasterio is None:
        pytest.skip("needs rasterio: pip install 'rmdijkstra[geo]'")
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from bench_cli import write_dem

    path, _ = write_dem(tmp_path_factory.mktemp("jacksboro"))
    return rmdijkstra.read_dem(path)


@pytest.mark.slow
def test_on_a_real_dem_a_neighbour_a_cell_away_is_shorter_than_the_corridors_own_geodesic(jacksboro, monkeypatch):
    planner = rmdijkstra.Planner(jacksboro, method="geodesic")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # converged: no warning
        found = planner.query(*ROUTE_14)
    assert found.diagnostics["converged"] and found.error_estimate < 1e-10
    probed = found.diagnostics["neighbours"]
    assert probed["settled"] and probed["shorter"] >= 1
    assert found.length < MMP_REMEASURED_14 - 3.0  # MMP's path is no longer the witness that ours is not shortest
    assert any(c["started_from"] == "a neighbour of the best curve" for c in found.diagnostics["corridors"])
    # Without the probing, the corridor's own geodesic: 4 m longer, a cell or so to the side.
    monkeypatch.setattr(neighbours, "NEIGHBOUR_OFFSETS", ())
    own = rmdijkstra.Planner(jacksboro, method="geodesic").query(*ROUTE_14)
    assert own.length > MMP_REMEASURED_14 > found.length
    assert own.length - found.length == pytest.approx(4.07, abs=0.01)
    cell = max(jacksboro.spacing)
    apart = np.max(np.min(np.hypot(*(own.vertices[:, None, :] - found.vertices[None, :, :]).T), axis=0))
    assert 0.2 * cell < apart < 3 * cell
