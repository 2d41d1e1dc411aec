"""A corridor that did not converge, measured a rounding shorter than a converged corridor on its own curve,
is certified by that corridor's estimate (corridors._certifier).

Found on a bilinear peak sampled 121 x 121 with numpy's default BLAS threads: a neighbour's refinement whose
corners did not settle measured 1.2e-15 below the converged refinement of the same curve, was returned as
the shortest, and the result said it did not converge. The rounding that made it shorter depends on the
BLAS threads, which the test session holds at one; so the twin is made here: the best corridor of a real
run, copied as an unconverged refinement a few ulps shorter.
"""

import importlib
from dataclasses import replace

import numpy as np
import pytest

import rmdijkstra
from exact_geodesics import CASES

corridors = importlib.import_module("rmdijkstra.geodesic.corridors")

#: A twin this much shorter than the converged corridor: rounding, far inside its estimate.
ROUNDING = 1.2e-15


def _one_peak():
    s = rmdijkstra.scenario("one-peak")
    return s.surface, s.start, s.goal, s.bounds


def _bump_at_utm():
    """A closed-form case at UTM-sized coordinates, 100 m to the unit (tests/exact_geodesics.py)."""
    case = next(case for case in CASES if case.name.startswith("bump at UTM"))
    return case.surface, case.start, case.goal, case.bounds


@pytest.fixture(scope="module", params=[_one_peak, _bump_at_utm], ids=["one-peak", "bump-at-utm"])
def found(request):
    """(the stages of a geodesic's search, its best corridor, the arguments find_geodesic gave to _found, and
    the searched lattice's spacing), captured from a real run: one-peak, and a bump at UTM coordinates."""
    surface, start, goal, bounds = request.param()
    captured = {}
    real = corridors._found

    def capture(surface, stages, best, converged, rtol, tolerance, left, probed=None, certifier=None):
        captured.update(
            surface=surface, stages=stages, best=best, rtol=rtol, tolerance=tolerance, left=left, probed=probed
        )
        return real(surface, stages, best, converged, rtol, tolerance, left, probed, certifier)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(corridors, "_found", capture)
        result = rmdijkstra.plan(surface, start, goal, bounds=bounds, method="geodesic")
    assert result.diagnostics["converged"] and result.diagnostics["certified_by"] is None
    resolution = next(stage for stage in captured["stages"] if captured["best"] in stage[0])[3]
    captured["bounds"] = bounds
    captured["spacing"] = max(bounds[1] - bounds[0], bounds[3] - bounds[2]) / (resolution - 1)
    return captured


def _twin(best, shorter=ROUNDING, shift=0.0):
    """``best`` as a refinement that did not converge, ``shorter`` (relative) below it, its curve moved by ``shift``
    in x."""
    curve = best.refined.curve
    moved = curve if shift == 0.0 else (lambda t: curve(t) + np.array([shift, 0.0]))
    refined = replace(
        best.refined,
        curve=moved,
        length=best.length * (1.0 - shorter),
        error_estimate=np.inf,
        converged=False,
        reason="the path's corners did not settle",
    )
    return replace(best, refined=refined, neighbour=True)


def _with(found, twin):
    """The stages with ``twin`` added to the best corridor's stage."""
    stages = []
    for candidates, *rest in found["stages"]:
        stages.append(([*candidates, twin], *rest) if found["best"] in candidates else (candidates, *rest))
    return stages


def test_the_shorter_twin_is_returned_converged_with_the_converged_corridors_estimate(found):
    best, rtol = found["best"], found["rtol"]
    twin = _twin(best)
    stages = _with(found, twin)
    assert corridors._best_of(stages) is twin  # the shortest measured, as before
    certifier = corridors._certifier(stages, twin, rtol, found["bounds"])
    assert certifier is best
    with_twin = corridors._found(
        found["surface"], stages, twin, True, rtol, found["tolerance"], found["left"], found["probed"], certifier
    )
    assert with_twin.converged and with_twin.reason == ""
    assert with_twin.length == twin.length < best.length  # never longer than a candidate it measured
    assert with_twin.error_estimate == best.refined.error_estimate <= rtol
    holding = next(candidates for candidates, *_ in stages if twin in candidates)
    assert holding[with_twin.certified_by] is best
    # Within half a lattice spacing everywhere, a curve is the same one.
    near = _twin(best, shift=0.3 * found["spacing"])
    assert corridors._certifier(_with(found, near), near, rtol, found["bounds"]) is best


@pytest.mark.parametrize(
    "twin_of, why",
    [
        (
            lambda best, spacing: _twin(best, shorter=1e3 * best.refined.error_estimate + 1e-12),
            "shorter beyond the estimate",
        ),
        (lambda best, spacing: _twin(best, shift=0.9 * spacing), "another curve, 0.9 lattice spacings to the side"),
    ],
)
def test_no_certificate_for_a_twin_shorter_than_the_estimate_allows_or_on_another_curve(found, twin_of, why):
    twin = twin_of(found["best"], found["spacing"])
    stages = _with(found, twin)
    assert corridors._certifier(stages, twin, found["rtol"], found["bounds"]) is None, why


def test_no_certificate_from_a_corridor_that_did_not_converge_itself(found):
    best, rtol = found["best"], found["rtol"]
    unconverged = replace(best, refined=replace(best.refined, converged=False, error_estimate=np.inf))
    twin = _twin(best)
    stages = [
        ([unconverged, twin] if best in candidates else candidates, *rest) for candidates, *rest in found["stages"]
    ]
    assert corridors._certifier(stages, twin, rtol, found["bounds"]) is None
