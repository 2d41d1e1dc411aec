"""method="geodesic" against geodesic lengths known in closed form (tests/exact_geodesics.py).

The cases: developable sines, a tanh cliff, a parabola and a ramp (unrolled),
planes (the straight segment), surfaces of revolution (Clairaut), scaled and
UTM-shifted copies, a near tie of two corridors (shooting), and random hills
and pits (no closed form: checked against rm-dijkstra with 2000 samples).
Each case is planned once per session (the results are cached, and under xdist
a case's tests share one worker: its xdist_group), so the many checks of one
case cost one geodesic. The amplitude-100 sine, slow for every
method, has ``expensive`` in its test ids and is marked ``slow``: it runs in
the whole suite (CI runs it), in the tests of the geodesic's own result only;
``-m "not slow"`` leaves it out locally, with the rm-dijkstra comparisons that
take seconds (``RM_SLOW``).
"""

from __future__ import annotations

import re
import warnings

import pytest

import rmdijkstra
from exact_geodesics import CASES, ScaledSurface

#: rm-dijkstra's comparison run: samples on the complete graph, and the seed.
RM_SAMPLES, RM_SEED = 2000, 0
#: How much longer than the geodesic rm-dijkstra's 2000-sample path may be on a closed-form case
#: ("within a few per cent"; measured 0 (planes) to 1.04 % (the near tie), see benchmarks/bench_geodesic.py) ...
RM_SLACK = 0.05
#: ... and on the random hills: "within about 1 %" (measured: 0.99 % and 0.86 %, seed 0), with room for
#: rm-dijkstra's sampling, which a change to its search or quadrature may move by a few tenths of a per cent.
CROSS_SLACK = 0.015
#: The bound on the real error is the estimate plus this (the references' own accuracy).
REFERENCE_RTOL = 1e-13
#: Two measurements of one smooth curve's length agree to this.
LENGTH_RTOL = 1e-12

ANALYTIC = [case for case in CASES if case.exact is not None]
CROSS = [case for case in CASES if case.kind == "cross-method"]
# The expensive case (the amplitude-100 sine) runs in the three tests of the geodesic's length only ...
CHEAP = [case for case in CASES if not case.expensive]
# ... and rm-dijkstra is compared on the cases at their own scale, not on the scaled copies.
RM_CASES = [case for case in CHEAP if not isinstance(case.surface, ScaledSurface)]


def _case_id(case) -> str:
    slug = re.sub(r"[^a-z0-9.=]+", "-", case.name.lower()).strip("-")
    return f"expensive-{slug}" if case.expensive else slug


#: The cases whose rm-dijkstra run on 2000 samples takes seconds (1.9 to 2.7 s each, measured): on steep sines and
#: random hills the plane-distance bound prunes few of the complete graph's 2 million edges. Their rm-dijkstra
#: comparisons are ``slow``: the whole suite runs them, ``-m "not slow"`` keeps the cheaper cases' comparisons.
RM_SLOW = {
    "sin 3*sin(3x)",
    "sin A=5 k=1",
    "sin A=10 k=1 along (0.8, -0.6)",
    "sin A=10 k=3",
    "random 30 hills and pits, seed 1",
    "random 40 hills and pits, seed 2",
}


def _params(cases, slow=lambda case: False):
    # One xdist_group per case: under -n its tests share one worker, so the case's cached geodesic (and
    # rm-dijkstra path) is computed once in the session, not once per worker that happens to run one of them.
    # The expensive case's geodesic (seconds of Newton steps on slopes of 1000) is slow, as are ``slow(case)``.
    return [
        pytest.param(
            case,
            id=_case_id(case),
            marks=[pytest.mark.xdist_group(f"geodesic-case-{_case_id(case)}")]
            + ([pytest.mark.slow] if case.expensive or slow(case) else []),
        )
        for case in cases
    ]


def _rm_slow(case) -> bool:
    return case.name in RM_SLOW


_CACHE: dict[tuple[str, str], object] = {}


def _cached(kind: str, case, run):
    """``run()`` once per (kind, case) in the session; a failure is cached and raised again."""
    key = (kind, case.name)
    if key not in _CACHE:
        try:
            _CACHE[key] = run()
        except Exception as exc:  # noqa: BLE001 - whatever the case raises, every test of the case reports it
            _CACHE[key] = exc
    value = _CACHE[key]
    if isinstance(value, Exception):
        raise value
    return value


def geodesic(case):
    return _cached(
        "geodesic",
        case,
        lambda: rmdijkstra.plan(case.surface, case.start, case.goal, bounds=case.bounds, method="geodesic"),
    )


def rm_dijkstra(case):
    def run():
        # Its warning that 16-point quadrature misjudges edges across steep sines is expected here:
        # what is compared is the path's measured length, which does not depend on those weights.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", rmdijkstra.RMDijkstraWarning)
            return rmdijkstra.plan(
                case.surface, case.start, case.goal, bounds=case.bounds, samples=RM_SAMPLES, rng=RM_SEED
            )

    return _cached("rm-dijkstra", case, run)


def _is_smooth(curve) -> bool:
    """A smooth curve (a SpectralCurve) rather than a polyline (a PolylineCurve, where a lattice polyline won)."""
    return isinstance(curve, rmdijkstra.geodesic.SpectralCurve)


def relative_error(case, length: float) -> float:
    return abs(length - case.exact) / case.exact


@pytest.mark.parametrize("case", _params(ANALYTIC))
def test_geodesic_length_is_exact(case):
    result = geodesic(case)
    error = relative_error(case, result.length)
    assert error <= case.rtol, f"relative error {error:.2e} > {case.rtol:g} ({result.length!r} vs {case.exact!r})"


@pytest.mark.parametrize("case", _params(ANALYTIC))
def test_error_estimate_bounds_the_real_error(case):
    result = geodesic(case)
    error = relative_error(case, result.length)
    assert result.error_estimate is not None
    assert error <= result.error_estimate + REFERENCE_RTOL, (
        f"relative error {error:.2e} above the estimate {result.error_estimate:.2e}"
    )


@pytest.mark.parametrize("case", _params(CASES))
def test_geodesic_converged(case):
    result = geodesic(case)
    assert result.diagnostics["converged"], {k: v for k, v in result.diagnostics.items() if k != "corridors"}
    assert not result.diagnostics["reason"]
    # Never longer than any candidate the method measured.
    assert result.length == min(c["length"] for c in result.diagnostics["corridors"])


@pytest.mark.parametrize("case", _params(CHEAP))
def test_not_longer_than_the_lattice_corridor(case):
    result = geodesic(case)
    corridor = rmdijkstra.polyline_length(case.surface, result.nodes[result.path_nodes])
    assert result.length <= corridor


@pytest.mark.parametrize("case", _params(CHEAP))
def test_length_is_the_smooth_curves_surface_length(case):
    result = geodesic(case)
    if not _is_smooth(result.smooth_curve):
        pytest.skip(f"refined as {result.diagnostics.get('refined_as')!r}, not a smooth curve")
    measured, _ = rmdijkstra.surface_length(case.surface, result.smooth_curve)
    assert measured == pytest.approx(result.length, rel=LENGTH_RTOL, abs=0)


@pytest.mark.parametrize("case", _params(RM_CASES, slow=_rm_slow))
def test_rm_dijkstra_2000_is_longer_but_close(case):
    result, rm = geodesic(case), rm_dijkstra(case)
    slack = case.rm_slack or (CROSS_SLACK if case.kind == "cross-method" else RM_SLACK)
    # rm-dijkstra's length bounds the geodesic's from above, and the geodesic is within its estimate of that
    # (on a plane rm-dijkstra's segment is the geodesic, and the refined curve may be an ulp or two longer).
    assert result.length <= rm.length * (1 + result.error_estimate), (
        f"geodesic {result.length!r} > rm-dijkstra {rm.length!r}"
    )
    assert rm.length <= result.length * (1 + slack), f"rm-dijkstra {rm.length / result.length - 1:.2%} longer"


@pytest.mark.parametrize("case", _params([c for c in RM_CASES if c.exact is not None], slow=_rm_slow))
def test_no_path_is_shorter_than_a_reference(case):
    """The references themselves, without the geodesic: a sampled path is never below the true length."""
    assert rm_dijkstra(case).length >= case.exact * (1 - REFERENCE_RTOL)


@pytest.mark.parametrize("case", _params(CROSS))
def test_random_hills_not_above_a_known_geodesic(case):
    """The shortest geodesic that shooting found from several rm-dijkstra paths bounds the true length."""
    assert geodesic(case).length <= case.upper_bound * (1 + case.rtol)


@pytest.mark.parametrize("case", _params([c for c in RM_CASES if c.other_side is not None]))
def test_the_shorter_corridor_wins(case):
    """Two corridors (either side of a bump; the near tie's 1e-3): the geodesic takes the shorter."""
    result = geodesic(case)
    gap = case.other_side - case.exact
    assert gap > 0
    assert abs(result.length - case.exact) < 0.01 * gap, (
        f"{result.length!r}: {case.exact!r} is the shorter corridor, {case.other_side!r} the other"
    )
