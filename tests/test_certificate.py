"""result.lower_bound: two geodesic discs about start and goal that do not meet (results/certificate.py).

Checked against lengths known in closed form (a plane, a bump, a bowl, a developable sine, a cliff, a near
tie of two corridors, UTM-sized and 1e-3-wide workspaces): the bound is never above the true length and
within 1e-6 of it; on the paper's scenarios within 1e-6 of the geodesic's length (the issue's target);
random bumps (Hypothesis) never give a bound above a measured path. What is not certified says why.
"""

from __future__ import annotations

from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rmdijkstra
from exact_geodesics import CASES
from rmdijkstra.results import certificate

#: The bound's tightness asked for (issue 27: "within 1e-6 relative" on the paper's scenarios) ...
TIGHT = 1e-6
#: ... and how far above a true length rounding may put it (the lengths measured to 1e-12).
ROUNDING = 1e-12
#: The closed-form cases certified here: a second or less each (the steep sines take tens of seconds).
CERTIFIED = [
    "plane gentle",
    "plane steep slope 10",
    "bump 3*exp(-r^2/4)",
    "bowl 0.08 r^2",
    "sin A=1 k=1 along (0.6, 0.8)",
    "tanh cliff 5*tanh(4(x-y)/sqrt2)",
    "parabola 0.1*(u-u_c)^2 along (1, 2)",
    "near tie: bumps 6.0 / 6.065",
    "bump, workspace 1e-3 wide (x1e-4)",
    "bump at UTM (x100, +(5e5, 5.2e6, 1200))",
]


def _case(name):
    return next(case for case in CASES if case.name == name)


@pytest.mark.parametrize("name", CERTIFIED)
def test_the_bound_is_below_the_closed_form_length_and_within_1e_6_of_it(name):
    case = _case(name)
    found = certificate.certify(case.surface, case.start, case.goal, case.exact * (1 + 1e-12))
    assert found.lower_bound is not None, found.reason
    assert found.lower_bound <= case.exact * (1 + ROUNDING)
    assert found.lower_bound >= case.exact * (1 - TIGHT), (found.lower_bound / case.exact - 1, found.reason)
    # The discs grew together, and stopped where their fronts met within their margins.
    assert found.radii[0] == found.radii[1] and sum(found.radii) == found.lower_bound
    assert found.reason == certificate.MET and 0 < found.margin < found.gap


@pytest.mark.parametrize(
    "name",
    # three-peaks' and four-peaks' fronts fold round their hills: 2 to 6 s each, in the whole suite.
    [
        "one-peak",
        pytest.param("three-peaks", marks=pytest.mark.slow),
        pytest.param("four-peaks", marks=pytest.mark.slow),
    ],
)
def test_on_the_papers_scenarios_the_geodesic_is_certified_within_1e_6(name):
    s = rmdijkstra.scenario(name)
    result = s.plan("geodesic")
    bound = result.lower_bound
    assert bound is not None, result.certificate.reason
    assert bound <= result.length
    assert result.length - bound <= TIGHT * result.length  # measured: 1.6e-8, 2.7e-8 and 2.2e-8
    assert result.certificate is result.certificate  # computed once, and kept
    # rm-dijkstra's path is longer, and its certificate says by how much at most it can be too long.
    rm = s.plan("rm-dijkstra", rng=0)
    assert rm.lower_bound <= result.length * (1 + ROUNDING) and rm.length > result.length


@pytest.mark.slow  # (three-peaks' certificate, 2 s)
def test_where_rays_round_a_hill_meet_the_fronts_fold_and_the_bound_holds(monkeypatch):
    """On three-peaks the fronts fold inside the discs (their rings are not simple): only the envelope bounds."""
    folded = []
    front = certificate._Fan.front

    def watched(self, t):
        found = front(self, t)
        folded.append(not found[4].all())
        return found

    monkeypatch.setattr(certificate._Fan, "front", watched)
    s = rmdijkstra.scenario("three-peaks")
    result = s.plan("geodesic")
    found = certificate.certify_result(result)
    assert any(folded)
    assert result.length * (1 - TIGHT) <= found.lower_bound <= result.length


def test_the_envelope_of_a_folded_front_is_its_outside():
    """A front that crosses itself (a swallowtail, as where rays round either side of a hill meet): its envelope
    is the outline it leaves outside, and the swallowtail's inner edge is not on it."""
    import shapely

    ring = np.array([[0, 0], [4, 0], [4, 4], [3, 4], [1, 2], [3, 2], [1, 4], [0, 4]], float)
    points = np.empty((2 * len(ring), 2))
    points[0::2], points[1::2] = ring, 0.5 * (ring + np.roll(ring, -1, axis=0))  # middle rays on the edges
    fan = certificate._Fan.__new__(certificate._Fan)  # no rays shot: the front's positions given
    fan.states = lambda t, loose=False: np.stack([points[:, 0], points[:, 1], 0 * points[:, 0], 0 * points[:, 1]])
    _, margin, sagitta, envelope, touching = fan.front(1.0)
    outline = shapely.Polygon([(0, 0), (4, 0), (4, 4), (3, 4), (2, 3), (1, 4), (0, 4)])
    assert envelope.equals(outline) and envelope.area == 15.0
    assert np.all(sagitta == 0) and np.all(margin == 0)
    assert touching.tolist() == [True, True, True, True, False, True, True, True]  # edge 4: (1, 2) to (3, 2)


def test_what_is_not_certified_by_discs_says_why_and_gets_the_bounds_that_hold_everywhere():
    peak = rmdijkstra.scenario("one-peak")
    x = np.linspace(0.0, 10.0, 41)
    X, Y = np.meshgrid(x, x)
    dem = rmdijkstra.RasterSurface(peak.surface.height(X, Y), x=x, y=x)
    on_raster = rmdijkstra.plan(dem, (1.0, 1.0), (9.0, 9.0), method="geodesic")
    found = on_raster.certificate
    assert "a raster gets no geodesic discs" in found.reason and found.by == certificate.BY_CHORD
    # The chord in space between the ends, on the raster's own heights (the peak's at the two cell centres).
    rise = float(dem.height(np.array([9.0]), np.array([9.0]))[0] - dem.height(np.array([1.0]), np.array([1.0]))[0])
    assert found.lower_bound == pytest.approx(np.sqrt(8.0**2 + 8.0**2 + rise**2), rel=1e-14)
    assert found.lower_bound < on_raster.length
    assert certificate.certify(peak.surface, (3.0, 3.0), (3.0, 3.0), 0.0).lower_bound == 0.0
    assert rmdijkstra.plan(dem, (1.0, 1.0), (1.0, 1.0), method="geodesic").lower_bound == 0.0


#: A plane rising at 30 degrees along x, climbed and descended under a limit of 20 degrees: too steep to go
#: straight, so the shortest path zig-zags at the limit, and its length is the rise over sin(20 degrees).
STEEP_PLANE, STEEP_RISE = "0.5773502691896257 * x", 10 * 0.5773502691896257


@pytest.mark.parametrize(
    "start, goal, limits",
    [
        ((0.0, 0.0), (10.0, 0.0), {"max_slope": 20}),
        ((10.0, 0.0), (0.0, 0.0), {"max_uphill": 40, "max_downhill": 20}),  # down: the descent's limit
        ((0.0, 0.0), (10.0, 0.0), {"max_uphill": 20, "max_downhill": 40}),  # up: the climb's
    ],
)
def test_under_a_slope_limit_the_climbs_bound_certifies_the_switchback_geodesic(start, goal, limits):
    result = rmdijkstra.plan(STEEP_PLANE, start, goal, bounds=(0, 10, -5, 5), method="geodesic", **limits)
    exact = STEEP_RISE / np.sin(np.radians(20.0))
    found = result.certificate
    assert found.by == certificate.BY_CLIMB and found.leaves_out == ""  # the climb sees the limit
    # The climb at the limit as the planner holds it (SLOPE_TOLERANCE, 1e-9 on its tangent): the closed form
    # less 1e-9 cos^2(20 degrees), and the result within that of its bound.
    assert found.lower_bound == pytest.approx(exact * (1 - 1e-9 * np.cos(np.radians(20.0)) ** 2), rel=1e-14)
    assert found.lower_bound <= result.length <= found.lower_bound * (1 + 1e-9)  # the result, certified


def test_round_an_obstacle_the_bound_is_the_free_surfaces_and_says_so():
    import shapely

    # On a plane the free geodesic is the chord in space: that bound is exact, and the discs' only near it.
    plane = "0.5*x + 0.2*y"
    box = [shapely.box(4, 4, 6, 6)]
    result = rmdijkstra.plan(plane, (1.0, 1.0), (9.0, 9.0), bounds=(0, 10, 0, 10), method="geodesic", obstacles=box)
    found = result.certificate
    assert found.by == certificate.BY_CHORD and found.leaves_out == "obstacles"
    assert found.lower_bound == pytest.approx(np.sqrt(8.0**2 + 8.0**2 + (0.5 * 8 + 0.2 * 8) ** 2), rel=1e-14)
    assert found.lower_bound < result.length  # the detour round the box: the bound holds, loosely
    # On one-peak, the discs: the free geodesic's length (1e-11), below the detour round a box on its way.
    peak = rmdijkstra.scenario("one-peak")
    free = peak.plan("geodesic").length
    result = peak.plan("geodesic", obstacles=[shapely.box(4.0, 1.0, 5.0, 4.0)])
    found = result.certificate
    assert found.by == certificate.BY_DISCS and found.leaves_out == "obstacles"
    assert free * (1 - TIGHT) <= found.lower_bound <= free * (1 + ROUNDING) < result.length


@settings(max_examples=6, deadline=None)
@given(
    slope=st.floats(0.05, 1.5),
    limit=st.floats(5.0, 60.0),
    ends=st.tuples(*[st.floats(0.5, 9.5)] * 4),
)
def test_under_any_limit_on_a_plane_the_bound_is_the_closed_forms_and_never_above_the_path(slope, limit, ends):
    """On a plane rising ``slope`` along x, a lattice path under the limit: the certificate, without discs, is the
    chord in space or the climb at the limit (each in closed form), and never above the path's measured length
    (the discs' own bound is test_the_bound_is_never_above_a_measured_path's)."""
    x0, y0, x1, y1 = ends
    try:
        result = rmdijkstra.plan(
            f"{slope!r} * x",
            (x0, y0),
            (x1, y1),
            bounds=(0, 10, 0, 10),
            graph="lattice",
            resolution=33,
            max_slope=limit,
        )
    except rmdijkstra.NoPathError:
        return
    rise = slope * (x1 - x0)
    chord = np.sqrt((x1 - x0) ** 2 + (y1 - y0) ** 2 + rise**2)
    climb = abs(rise) / np.sin(np.arctan(np.tan(np.radians(limit)) * (1 + 1e-9)))
    with mock.patch.object(certificate, "certify", _no_discs):  # the bounds that hold everywhere, alone
        found = certificate.certify_result(result)
    assert found.lower_bound <= result.length
    assert found.lower_bound >= max(chord, climb) * (1 - 1e-14) or found.lower_bound == result.length


def test_a_bound_that_reaches_the_measured_length_is_held_there():
    """Two cases where a bound that holds came out above the measured length (found in review): a switchback
    path of 2752 legs whose lengths' rounding adds up, and a straight line in space on a cubic raster whose
    quadrature measures it 2.6e-13 short. The bound is held at the length, and says so."""
    plane = rmdijkstra.plan(
        "-0.3913910681933799*x + -1.488797273843772*y",
        (8.300477298017455, 1.5446108106143985),
        (2.6759930456378545, 8.803321539808287),
        bounds=(0, 10, 0, 10),
        method="geodesic",
        max_slope=33.038494542763274,
    )
    assert plane.certificate.by == certificate.BY_CLIMB
    assert plane.length * (1 - 1e-9) <= plane.lower_bound <= plane.length
    x = np.linspace(0.0, 10.0, 41)
    X, Y = np.meshgrid(x, x)
    dem = rmdijkstra.RasterSurface(0.6 * X + 0.3 * np.sin(Y), x=x, y=x)
    line = rmdijkstra.plan(dem, (1.0, 5.0), (9.0, 5.0), method="geodesic")  # along y = 5: straight in space
    found = line.certificate
    assert found.by == certificate.BY_CHORD and found.lower_bound == line.length
    assert found.lower_bound == pytest.approx(np.hypot(8.0, 0.6 * 8.0), rel=1e-12)
    assert "held there" in found.reason


def _no_discs(surface, start, goal, length):
    """certify as it answers where no disc could be grown: no bound."""
    return certificate.Certificate(None, (0.0, 0.0), (0, 0), 0.0, 0.0, "no disc could be grown (a stand-in)")


def _close_discs(surface, start, goal, length):
    """certify as it answers where the discs come within 1e-3 of the length (a stand-in, at no cost)."""
    bound = length * (1 - 1e-3)
    return certificate.Certificate(bound, (bound / 2, bound / 2), (128, 128), 0.1, 0.01, "", by=certificate.BY_DISCS)


def test_what_a_bound_leaves_out_is_named_in_every_combination():
    import shapely

    peak = rmdijkstra.scenario("one-peak")
    box = [shapely.box(4.0, 1.0, 5.0, 4.0)]
    # one-peak's gentle slopes under a 30 degree limit: the discs win (here a stand-in within 1e-3 of the
    # length, above the chord's 2 %), and see neither rule.
    with mock.patch.object(certificate, "certify", _close_discs):
        both = peak.plan(rng=0, max_slope=30, obstacles=box).certificate
        limited = peak.plan(rng=0, max_slope=30).certificate
    assert both.by == certificate.BY_DISCS and both.leaves_out == "obstacles and a slope limit"
    assert limited.by == certificate.BY_DISCS and limited.leaves_out == "a slope limit"
    with mock.patch.object(certificate, "certify", _no_discs):  # no discs: the chord, which sees neither either
        chord = peak.plan(rng=0, max_slope=30, obstacles=box).certificate
    assert chord.by == certificate.BY_CHORD and chord.leaves_out == "obstacles and a slope limit"
    assert chord.reason == "no disc could be grown (a stand-in)"
    # A raster with no-data under a slope limit too gentle to climb straight: the climb, which sees the limit.
    x = np.linspace(0.0, 1000.0, 51)
    X, Y = np.meshgrid(x, x)
    heights = np.where((X > 800) & (Y > 800), np.nan, 0.3 * X)  # a corner of no-data, off the way
    dem = rmdijkstra.RasterSurface(heights, x=x, y=x)
    route = rmdijkstra.plan(dem, (100.0, 500.0), (600.0, 500.0), graph="lattice", max_slope=10)
    found = route.certificate
    rise = float(
        dem.height(np.array([600.0]), np.array([500.0]))[0] - dem.height(np.array([100.0]), np.array([500.0]))[0]
    )
    assert found.by == certificate.BY_CLIMB and found.leaves_out == "no-data"
    expected = rise / np.sin(np.arctan(np.tan(np.radians(10.0)) * (1 + 1e-9)))
    assert found.lower_bound == pytest.approx(expected, rel=1e-14) and found.lower_bound <= route.length


def test_rays_that_meet_a_point_where_the_surface_is_not_defined_give_no_bound():
    class Hole:  # a plane whose heights stop at x = 6: rays from (4, 5) reach it before the discs meet
        def height(self, x, y):
            return np.where(np.asarray(x) < 6.0, 0.1 * np.asarray(x), np.nan)

        def gradient(self, x, y):
            x = np.asarray(x, float)
            return np.where(x < 6.0, 0.1, np.nan), 0.0 * x

    found = certificate.certify(Hole(), (4.0, 5.0), (5.0, 5.0), 20.0)
    assert found.lower_bound is None and "singular point" in found.reason


def test_past_the_integration_budget_there_is_no_bound_or_no_finer_one(monkeypatch):
    peak = rmdijkstra.scenario("one-peak")
    length = 15.147971656274603  # its geodesic's
    monkeypatch.setattr(certificate, "MOST_POINT_EVALUATIONS", 100_000)  # not even the first fans' rays
    found = certificate.certify(peak.surface, peak.start, peak.goal, length)
    assert found.lower_bound is None and "would evaluate the surface at over 1e+05 points" in found.reason
    monkeypatch.setattr(certificate, "MOST_POINT_EVALUATIONS", 400_000)  # the first fans (236,032 points each)
    found = certificate.certify(peak.surface, peak.start, peak.goal, length)
    assert "no finer" in found.reason and found.lower_bound <= length
    assert min(found.rays) == 256  # (a fan whose first cut passed the budget kept its first rays)


@pytest.mark.parametrize(
    "start, goal, length, match",
    [
        ((0.0, np.nan), (1.0, 1.0), 2.0, r"start must be finite"),
        ((0.0, 0.0), (1.0, 1.0, 1.0), 2.0, r"goal must be a point \(x, y\) of two numbers"),
        ((0.0, 0.0), (1.0, 1.0), np.nan, r"length must be a finite number > 0, got nan"),
        ((0.0, 0.0), (1.0, 1.0), -1.0, r"length must be a finite number > 0, got -1.0"),
        ((0.0, 0.0), (1.0, 1.0), "2", r"length must be a number > 0, got '2'"),
    ],
)
def test_bad_ends_or_length_are_refused_naming_them(start, goal, length, match):
    with pytest.raises(rmdijkstra.RMDijkstraError, match=match):
        certificate.certify(rmdijkstra.scenario("one-peak").surface, start, goal, length)


def test_the_certificate_is_not_pickled_and_is_measured_again():
    import pickle

    result = rmdijkstra.scenario("one-peak").plan("geodesic")
    bound = result.lower_bound
    copy = pickle.loads(pickle.dumps(result))
    assert "_certificate" not in copy.__dict__
    assert copy.lower_bound == bound
    assert result.certificate.to_dict()["radii"] == list(result.certificate.radii)


@settings(max_examples=4, deadline=None)
@given(
    height=st.floats(0.5, 4.0),
    centre=st.tuples(st.floats(3.0, 7.0), st.floats(3.0, 7.0)),
    width=st.floats(1.0, 3.0),
)
def test_the_bound_is_never_above_a_measured_path(height, centre, width):
    bump = rmdijkstra.GaussianPeaks([height], [centre], sigmas=width)
    result = rmdijkstra.plan(bump, (1.0, 1.0), (9.0, 8.0), bounds=(0, 10, 0, 10), method="geodesic")
    bound = result.lower_bound
    assert bound is not None, result.certificate.reason
    assert bound <= result.length * (1 + ROUNDING)
    assert bound >= result.length * (1 - TIGHT)
