"""Slope limits: the check along segments, every method's feasibility, the switchback bound, bad input."""

from __future__ import annotations

import itertools
import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rmdijkstra
from rmdijkstra.limits import as_obstacles, as_slope_limit
from rmdijkstra.surfaces import as_surface
from support import depth_inside

ONE_PEAK = rmdijkstra.scenario("one-peak")
TAN30 = math.tan(math.radians(30))


def switchback_bound(rise: float, limit: float) -> float:
    """The least surface length that climbs ``rise`` at ``limit`` degrees at most: rise / sin(limit)."""
    return rise / math.sin(math.radians(limit))


def dense_steepest(surface, vertices, per_segment=20001):
    """The steepest climb and descent along a polyline, as tangents, from the gradient at many points."""
    climb = descent = 0.0
    for a, b in itertools.pairwise(vertices):
        d = b - a
        if not np.any(d):
            continue
        t = np.linspace(0, 1, per_segment)[:, None]
        p = a + t * d
        gx, gy = surface.gradient(p[:, 0], p[:, 1])
        g = (gx * d[0] + gy * d[1]) / np.hypot(*d)
        climb, descent = max(climb, g.max()), max(descent, -g.min())
    return climb, descent


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0, 10), min_size=4, max_size=4))
def test_the_steepest_slope_along_a_segment_is_found_between_its_points(ends):
    a, b = np.array([ends[:2]]), np.array([ends[2:]])
    limit = as_slope_limit(20).checked_in(ONE_PEAK.bounds)
    climb, descent = limit.steepest(ONE_PEAK.surface, a, b)
    reference = dense_steepest(ONE_PEAK.surface, np.vstack([a, b]))
    assert climb[0] == pytest.approx(reference[0], abs=1e-7)
    assert descent[0] == pytest.approx(reference[1], abs=1e-7)


def test_a_steep_stretch_between_two_points_is_not_missed():
    # A step 0.02 wide: no Gauss-Legendre-16 node of the segment lands on it, the check's points do.
    wall = as_surface("0.5 * tanh((x - 5.2) / 0.01)")
    a, b = np.array([[0.0, 0.0]]), np.array([[10.0, 0.0]])
    nodes = np.polynomial.legendre.leggauss(16)[0] * 5 + 5
    gx, _ = wall.gradient(nodes, np.zeros_like(nodes))
    assert gx.max() < 0.2  # seen only at the nodes, the segment would be gentle
    limit = as_slope_limit(45).checked_in((0, 10, -5, 5))
    climb, _ = limit.steepest(wall, a, b)
    assert climb[0] > 40  # the wall's 50 (0.5 / 0.01)
    assert not limit.allowed(wall, a, b)[0][0]


def test_a_lattice_on_an_inclined_plane_climbs_by_its_stencils_gentlest_feasible_steps():
    # z = tan(30 deg) x, climbing 10 in x with a 20 deg limit: the 8-stencil has no feasible climb, the
    # 16-stencil zig-zags along (1, +-2), the 32-stencil along (2, +-3), each measured in closed form.
    plane = f"{TAN30!r} * x"
    with pytest.raises(rmdijkstra.NoPathError, match="first step"):
        rmdijkstra.plan(
            plane, (0, 0), (10, 0), bounds=(0, 10, -5, 5), graph="lattice", resolution=41, stencil=8, max_slope=20
        )
    expected = {16: 10 * math.sqrt(5 + TAN30**2), 32: 10 * math.sqrt(13 + 4 * TAN30**2) / 2}
    for stencil, length in expected.items():
        result = rmdijkstra.plan(
            plane, (0, 0), (10, 0), bounds=(0, 10, -5, 5), graph="lattice", resolution=41, stencil=stencil, max_slope=20
        )
        assert result.length == pytest.approx(length, rel=1e-12)
        assert result.length > switchback_bound(10 * TAN30, 20)
        assert result.diagnostics["steepest_climb"] <= 20


@pytest.mark.parametrize(
    ("offset", "scale"), [((0.0, 0.0), 1.0), pytest.param((5e5, 5e6), 1.0, marks=pytest.mark.slow), ((0.0, 0.0), 1e-3)]
)
def test_the_geodesic_on_an_inclined_plane_reaches_the_switchback_bound(offset, scale):
    x0, y0 = offset
    plane = f"{TAN30!r} * (x - {x0!r})"
    bounds = (x0, x0 + 10 * scale, y0 - 5 * scale, y0 + 5 * scale)
    result = rmdijkstra.plan(plane, (x0, y0), (x0 + 10 * scale, y0), bounds=bounds, method="geodesic", max_slope=20)
    bound = switchback_bound(10 * scale * TAN30, 20)
    assert abs(result.length - bound) <= 1e-6 * bound
    assert result.diagnostics["slope_limit"] == "binding"
    assert result.diagnostics["switchback_legs"] > 0
    climb, _descent = dense_steepest(as_surface(plane), result.vertices[:60], per_segment=101)
    assert climb <= math.tan(math.radians(20)) * (1 + 1e-9)
    assert result.error_estimate <= 1e-6


#: The tests of one_peak_geodesic share one xdist worker, so that under -n it is planned once, not once a worker.
ON_THE_FREE_GEODESICS_WORKER = pytest.mark.xdist_group("slopes-one-peak-geodesic")


@pytest.fixture(scope="module")
def one_peak_geodesic():
    """one-peak's unconstrained geodesic: three tests compare a limited or kept-out one with it."""
    return rmdijkstra.plan(ONE_PEAK.surface, ONE_PEAK.start, ONE_PEAK.goal, bounds=ONE_PEAK.bounds, method="geodesic")


@ON_THE_FREE_GEODESICS_WORKER
def test_where_the_unconstrained_geodesic_is_drivable_it_is_the_answer(one_peak_geodesic):
    free = one_peak_geodesic
    limited = rmdijkstra.plan(
        ONE_PEAK.surface, ONE_PEAK.start, ONE_PEAK.goal, bounds=ONE_PEAK.bounds, method="geodesic", max_slope=30
    )
    assert limited.length == free.length
    assert limited.diagnostics["slope_limit"] == "not binding"
    assert limited.diagnostics["steepest_climb"] < 30


@pytest.fixture(scope="module")
def geodesic_at_ten_degrees():
    """one-peak's geodesic under a 10 degree limit on its coarsest switchback lattice (resolution 13: 25 points a
    side, spacing 0.5), shared by two tests: (the planner, its result, the warnings it gave, and what the method's
    own polish_levels was called with and returned)."""
    from rmdijkstra.geodesic import switchbacks

    polish_levels, calls = switchbacks.polish_levels, []

    def recorded(*args, **kwargs):
        found = polish_levels(*args, **kwargs)
        calls.append((args, kwargs, found))
        return found

    s = ONE_PEAK
    planner = rmdijkstra.Planner(s.surface, bounds=s.bounds, method="geodesic", max_slope=10, resolution=13)
    with pytest.MonkeyPatch.context() as patch, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        patch.setattr(switchbacks, "polish_levels", recorded)  # find_switchback_path looks it up when called
        result = planner.query(s.start, s.goal)
    return planner, result, caught, calls


@ON_THE_FREE_GEODESICS_WORKER
@pytest.mark.slow
def test_the_geodesic_under_a_binding_limit_is_drivable_and_no_longer_than_the_lattices(
    geodesic_at_ten_degrees, one_peak_geodesic
):
    (_, result, _, _), free = geodesic_at_ten_degrees, one_peak_geodesic
    climb, descent = dense_steepest(ONE_PEAK.surface, result.vertices, per_segment=41)
    assert max(climb, descent) <= math.tan(math.radians(10)) * (1 + 1e-9)
    lattice = rmdijkstra.plan(
        ONE_PEAK.surface,
        ONE_PEAK.start,
        ONE_PEAK.goal,
        bounds=ONE_PEAK.bounds,
        graph="lattice",
        resolution=97,
        stencil=32,
        max_slope=10,
    )
    assert free.length < result.length < lattice.length
    # The estimate covers the distance to a finer answer: the geodesic on the lattice twice as fine (49 points a
    # side, the default resolution's).
    assert result.error_estimate < 2e-3
    finer = rmdijkstra.plan(
        ONE_PEAK.surface,
        ONE_PEAK.start,
        ONE_PEAK.goal,
        bounds=ONE_PEAK.bounds,
        method="geodesic",
        max_slope=10,
        resolution=25,
    )
    assert finer.diagnostics["resolution"] == 2 * result.diagnostics["resolution"] - 1 == 49
    assert finer.length <= result.length
    assert (result.length - finer.length) / finer.length <= result.error_estimate


@ON_THE_FREE_GEODESICS_WORKER
@pytest.mark.slow
def test_the_switchback_error_estimate_bounds_the_distance_to_a_much_finer_polish(geodesic_at_ten_degrees):
    # No closed form here: the same lattice path polished on cuts 16 times finer than its lattice's spacing
    # (the method stops at 4), its first-order tail taken off, stands for the constrained geodesic. The method's
    # own three levels are continued to two finer ones (as polishing five from the lattice path would give them).
    from rmdijkstra.geodesic import switchbacks

    s = ONE_PEAK
    limited, result, caught, calls = geodesic_at_ten_degrees
    # not to rtol: it says so
    assert any(
        issubclass(w.category, rmdijkstra.RMDijkstraWarning) and "F-lengths polished" in str(w.message) for w in caught
    )
    assert len(calls) == 1
    (lattice, _, _, bounds, spacing, levels, *_), _, (polished, first, held) = calls[0]
    assert tuple(bounds) == s.bounds and spacing == 0.5 and levels == switchbacks.POLISH_LEVELS == 3
    assert len(lattice) < len(polished) and not held  # the lattice path, polished (no obstacles)
    _, finer, held = switchbacks.polish_levels(
        polished, s.surface, limited.slope_limit, s.bounds, 0.5, 5, first_level=3
    )
    assert not held  # no obstacles
    lengths = np.concatenate([first, finer])
    assert len(lengths) == 5
    assert np.all(np.diff(lengths) < 0)  # each finer polish is shorter
    reference = lengths[-1] - (lengths[-2] - lengths[-1])
    actual = (result.length - reference) / reference
    assert 0 < actual <= result.error_estimate <= 4 * actual
    assert result.diagnostics["finsler_length"] == lengths[2]  # the method's own last level


@pytest.mark.parametrize(
    ("method", "graph"),
    [
        ("rm-dijkstra", "knn"),
        ("rm-astar", "radius"),
        ("rm-dijkstra", "complete"),
        ("dijkstra", "knn"),
        ("astar", "lattice"),
    ],
)
def test_every_graph_method_stays_within_the_limit(method, graph):
    options = {"resolution": 41, "stencil": 32} if graph == "lattice" else {"samples": 600, "rng": 2}
    free = rmdijkstra.plan(
        ONE_PEAK.surface, ONE_PEAK.start, ONE_PEAK.goal, bounds=ONE_PEAK.bounds, method=method, graph=graph, **options
    )
    result = rmdijkstra.plan(
        ONE_PEAK.surface,
        ONE_PEAK.start,
        ONE_PEAK.goal,
        bounds=ONE_PEAK.bounds,
        method=method,
        graph=graph,
        max_slope=12,
        **options,
    )
    climb, descent = dense_steepest(ONE_PEAK.surface, result.vertices, per_segment=2001)
    assert max(climb, descent) <= math.tan(math.radians(12)) * (1 + 1e-7)
    assert max(dense_steepest(ONE_PEAK.surface, free.vertices, per_segment=2001)) > math.tan(math.radians(12))
    assert result.graph_cost >= free.graph_cost


@pytest.mark.slow
def test_separate_climb_and_descent_limits_make_the_way_there_differ_from_the_way_back():
    options = dict(bounds=ONE_PEAK.bounds, graph="lattice", resolution=41, stencil=32, max_uphill=15, max_downhill=40)
    there = rmdijkstra.plan(ONE_PEAK.surface, (0, 0), (3, 3), **options)
    back = rmdijkstra.plan(ONE_PEAK.surface, (3, 3), (0, 0), **options)
    for result in (there, back):
        climb, descent = dense_steepest(ONE_PEAK.surface, result.vertices, per_segment=2001)
        assert climb <= math.tan(math.radians(15)) * (1 + 1e-7)
        assert descent <= math.tan(math.radians(40)) * (1 + 1e-7)
    assert there.length > back.length * 1.1  # climbing the peak's flank gently takes a longer road than coming down
    assert there.options["max_uphill"] == 15 and there.options["max_downhill"] == 40
    # The complete graph's lazy search weighs each edge from the node it expands: the straight road climbs too
    # steeply to be driven there, not back, so weighed from its far end it (and edges like it) would pass. 150
    # samples (the full graph checks all their 11,175 pairs both ways, a quarter of 300's).
    limit = as_slope_limit(None, 15, 40).checked_in(ONE_PEAK.bounds)
    there_ok, back_ok = limit.allowed(ONE_PEAK.surface, np.array([[0.0, 0.0]]), np.array([[3.0, 3.0]]))
    assert not there_ok[0] and back_ok[0]
    complete = dict(options, graph="complete", resolution=None, stencil=None)
    lazy = rmdijkstra.plan(ONE_PEAK.surface, (0, 0), (3, 3), samples=150, rng=4, **complete)
    full = rmdijkstra.plan(ONE_PEAK.surface, (0, 0), (3, 3), samples=150, rng=4, prune=False, **complete)
    assert lazy.graph_cost == pytest.approx(full.graph_cost, rel=1e-12)
    assert dense_steepest(ONE_PEAK.surface, lazy.vertices, per_segment=2001)[0] <= math.tan(math.radians(15)) * (
        1 + 1e-7
    )


def test_a_start_on_terrain_steeper_than_the_limit_is_allowed_where_a_first_step_is_feasible():
    # z = 2x (63 deg) under a 20 deg limit: no 32-stencil step climbs gently enough (the gentlest, (1, 3), is
    # 32 deg), so the lattice says the start has no first step; the geodesic's switchbacks climb at the limit.
    steep = "2 * x"
    with pytest.raises(rmdijkstra.NoPathError, match="no first step within the limit"):
        rmdijkstra.plan(
            steep, (1, 5), (4, 5), bounds=(0, 10, 0, 10), graph="lattice", resolution=41, stencil=32, max_slope=20
        )
    result = rmdijkstra.plan(steep, (1, 5), (4, 5), bounds=(0, 10, 0, 10), method="geodesic", max_slope=20)
    assert result.length == pytest.approx(switchback_bound(6.0, 20), rel=1e-9)
    assert result.diagnostics["steepest_climb"] <= 20 + 1e-9


@pytest.mark.parametrize(
    ("keywords", "message"),
    [
        ({"max_slope": -5}, "max_slope must be between 0 and 90 degrees .* got -5"),
        ({"max_slope": 90}, "max_slope must be between 0 and 90 degrees .* got 90"),
        ({"max_uphill": float("nan")}, "max_uphill must be between 0 and 90 degrees .* got nan"),
        ({"max_downhill": "steep"}, "max_downhill must be a number of degrees, got 'steep'"),
        ({"max_slope": True}, "max_slope must be a number of degrees"),
    ],
)
def test_bad_slope_limits_are_named(keywords, message):
    with pytest.raises((rmdijkstra.InvalidValueError, rmdijkstra.InvalidTypeError), match=message):
        rmdijkstra.plan(ONE_PEAK.surface, ONE_PEAK.start, ONE_PEAK.goal, bounds=ONE_PEAK.bounds, **keywords)


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--max-slope", "95"], "--max-slope must be between 0 and 90 degrees (exclusive), got 95"),
        (["--max-uphill", "abc"], "--max-uphill: invalid float value: 'abc'"),
    ],
)
def test_the_cli_names_a_bad_slope_flag_in_one_line(run, flags, message):
    status, _, err = run(["plan", "--scenario", "one-peak", *flags])  # in-process: the exit code, stderr
    assert status == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1


def test_the_cli_plans_within_a_slope_limit(run):
    status, out, err = run(
        ["plan", "--scenario", "one-peak", "--graph", "lattice", "--stencil", "32", "--max-slope", "12", "--json"]
    )
    assert status == 0, err
    found = json.loads(out)
    routes = found["routes"] if "routes" in found else [found]
    assert routes[0]["diagnostics"]["steepest_climb"] <= 12
    assert routes[0]["options"]["max_uphill"] == 12


# Obstacles and a slope limit together: the switchback geodesic's polish touches the polygons it meets.


def test_round_a_box_on_a_plane_within_the_limits_cone_the_switchback_bound_still_holds():
    # Every direction within 50.9 degrees of the uphill one is steeper than 20 on a 30 degree plane: the path
    # over the box's top stays in that cone, and costs dz / sin(20), as the straight climb would.
    from shapely.geometry import box

    plane = f"{TAN30!r} * x"
    wall = box(4, -4, 6, 3)
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="met an obstacle"):  # exact, but not known to be
        result = rmdijkstra.plan(
            plane, (0, 0), (10, 0), bounds=(0, 10, -5, 5), method="geodesic", max_slope=20, obstacles=wall
        )
    bound = switchback_bound(10 * TAN30, 20)
    assert abs(result.length - bound) <= 1e-9 * bound
    assert depth_inside(wall, result.vertices) <= 1e-9 * 10


@pytest.mark.slow
@pytest.mark.parametrize(
    ("offset", "scale"),
    [((0.0, 0.0), 1.0), ((5e5, 5e6), 100.0), ((0.0, 0.0), 1e-3)],
    ids=["unit", "utm-1km", "millimetres"],
)
def test_round_a_box_on_a_plane_out_of_the_limits_cone_the_switchback_geodesic_nears_the_closed_form(offset, scale):
    # The box leaves a way past its top-left corner (3, 4.5) only at 56 degrees from uphill: gentler than the
    # limit there, so the shortest path runs straight to that corner (its surface length), climbs along the
    # box's top at the limit (dz / sin(20)), and straight down to the goal: 18.110053721568 (times the scale).
    from shapely.affinity import affine_transform
    from shapely.geometry import box

    x0, y0 = offset
    plane = f"{TAN30!r} * (x - {x0!r})"
    wall = affine_transform(box(3, -5, 7, 4.5), [scale, 0, 0, scale, x0, y0])
    bounds = (x0, x0 + 10 * scale, y0 - 5 * scale, y0 + 5 * scale)
    side = math.sqrt(3**2 + 4.5**2 + (TAN30 * 3) ** 2)
    closed = scale * (2 * side + switchback_bound(4 * TAN30, 20))
    ends = (x0, y0), (x0 + 10 * scale, y0)
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="met an obstacle"):  # no estimate: it says so
        result = rmdijkstra.plan(plane, *ends, bounds=bounds, method="geodesic", max_slope=20, obstacles=wall)
    assert result.error_estimate == math.inf and not result.diagnostics["converged"]
    assert 0 <= result.length / closed - 1 <= 2e-4  # 1.2e-5, 3.4e-5 and 9.0e-5 measured
    climb, _ = dense_steepest(as_surface(plane), result.vertices, per_segment=11)
    assert climb <= math.tan(math.radians(20)) * (1 + 1e-9)
    assert depth_inside(wall, result.vertices) <= 1e-9 * 10 * scale
    lattice = rmdijkstra.plan(
        plane, *ends, bounds=bounds, graph="lattice", resolution=97, stencil=32, max_slope=20, obstacles=wall
    )
    assert result.length < lattice.length  # 18.93 at unit scale: 4.5 % over


@ON_THE_FREE_GEODESICS_WORKER
@pytest.mark.slow
def test_round_a_disc_on_one_peak_under_a_binding_limit_the_geodesic_keeps_out_and_beats_the_lattice(
    one_peak_geodesic,
):
    from shapely.geometry import Point

    s, free = ONE_PEAK, one_peak_geodesic
    disc = Point(*free.smooth_curve(np.array([0.5]))[0]).buffer(1.0, quad_segs=64)
    with pytest.warns(rmdijkstra.RMDijkstraWarning):
        limited = rmdijkstra.plan(
            s.surface, s.start, s.goal, bounds=s.bounds, method="geodesic", obstacles=disc, max_slope=10
        )
    assert limited.diagnostics["slope_limit"] == "binding"
    assert depth_inside(disc, limited.vertices) <= 1e-9 * 10
    climb, descent = dense_steepest(s.surface, limited.vertices, per_segment=11)
    assert max(climb, descent) <= math.tan(math.radians(10)) * (1 + 1e-9)
    round_disc = rmdijkstra.plan(s.surface, s.start, s.goal, bounds=s.bounds, method="geodesic", obstacles=disc)
    lattice = rmdijkstra.plan(
        s.surface,
        s.start,
        s.goal,
        bounds=s.bounds,
        graph="lattice",
        resolution=129,
        stencil=32,
        obstacles=disc,
        max_slope=10,
    )
    assert round_disc.length <= limited.length < lattice.length  # 15.58955 <= 15.58967 < 15.63931


def test_a_segment_cutting_a_discs_cap_is_replaced_by_the_corners_it_cut_off():
    import shapely
    from shapely.geometry import Point

    from rmdijkstra.geodesic.keep_out import round_corners

    disc = Point(0, 0).buffer(1.0, quad_segs=16)
    vertices = np.array([[-2.0, 0.9], [-0.6, 0.9], [0.6, 0.9], [2.0, 0.9]])  # the middle segment cuts the cap
    lines = shapely.linestrings(np.stack([vertices[:-1], vertices[1:]], axis=1))
    blocked = shapely.relate_pattern(lines, disc, "T********")
    assert blocked.tolist() == [False, True, False]
    rounded = round_corners(vertices, blocked, disc)
    after = shapely.linestrings(np.stack([rounded[:-1], rounded[1:]], axis=1))
    assert not shapely.relate_pattern(after, disc, "T********").any()
    ring = np.asarray(disc.exterior.coords)[:-1]
    inserted = rounded[2:-2]
    assert len(inserted) == 5 and all(np.min(np.hypot(*(ring - c).T)) == 0.0 for c in inserted)  # its corners
    # Taut: from (-0.6, 0.9) to (0.6, 0.9) it bends the same way (round the disc) at every corner.
    d = np.diff(rounded[1:-1], axis=0)
    assert np.all(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0] < 0)


@pytest.mark.parametrize(
    ("lengths", "expected"),
    [
        ((10.004, 10.002, 10.001), 2 * 0.001),  # first order: the tail is the last difference, twice
        ((10.004, 10.000, 9.999), 2 * 0.001),  # faster than first order is not trusted further
        ((10.008, 10.002, 9.998), 2 * 0.004 * 2.0),  # ratio 2/3: tail d r / (1 - r) = 2 d, twice
        ((10.000, 10.001, 10.0005), 2 * 0.001),  # not falling: the larger difference, twice
        ((10.0100, 10.0050, 10.0003), math.inf),  # ratio 0.94: not converging, no estimate
    ],
)
def test_the_polish_levels_error_is_their_geometric_tail_claimed_twice(lengths, expected):
    from rmdijkstra.geodesic.switchbacks import level_error

    assert level_error(np.array(lengths)) == pytest.approx(expected, rel=1e-9)


def test_a_polish_that_still_enters_an_obstacle_after_taking_corners_in_gives_way_to_its_start():
    # round_corners adds vertices: with the polish still blocked there is nothing to move back along, and the
    # cut polyline (which keeps out) is kept.
    from shapely.geometry import box

    from rmdijkstra.geodesic.switchbacks import SwitchbackCost, _blocked, _kept_out

    obstacles = as_obstacles(box(4, -1, 6, 1), (0, 10, -5, 5))
    probe = SwitchbackCost(as_surface("0 * x"), as_slope_limit(20, None, None), obstacles)
    dense = np.array([[0.0, 0.0], [5.0, 2.0], [10.0, 0.0]])
    crossing = np.array([[0.0, 0.0], [3.0, 0.0], [7.0, 0.0], [10.0, 0.0]])  # one more vertex, through the box
    blocked = _blocked(probe, crossing[:-1], crossing[1:])
    assert blocked.tolist() == [False, True, False]
    assert np.array_equal(_kept_out(dense, crossing, blocked, probe), dense)
    # With the same vertices, those of the blocked segments give way, halfway each time: to y = 1 (its edges then
    # still cut the box's top corners), then to y = 1.5, clear.
    through = np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]])
    kept = _kept_out(dense, through, _blocked(probe, through[:-1], through[1:]), probe)
    assert np.allclose(kept, [[0.0, 0.0], [5.0, 1.5], [10.0, 0.0]])


@pytest.mark.slow
def test_a_climb_too_steep_to_zig_zag_within_reason_is_no_path_not_a_path_over_the_limit():
    # At 5 degrees up a paraboloid that steepens to 88, the switchbacks would take 1e8 legs (a lift onto the
    # surface asked for 95 GiB), and no 32-direction lattice edge stays within 5 degrees near the start: it was
    # a path climbing at 86 degrees, with a warning. (Before that, the legs' second count failed to broadcast.)
    with pytest.raises(rmdijkstra.NoPathError, match="could not be zig-zagged within slopes up to 5 deg"):
        rmdijkstra.plan(
            "3*((x-5)**2+(y-5)**2)", (5.5, 5), (9, 9), bounds=(0, 10, 0, 10), method="geodesic", max_slope=5
        )
