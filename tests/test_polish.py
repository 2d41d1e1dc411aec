"""The switchback polish's damped Newton solver (rmdijkstra.geodesic.newton_polish): it converges on cases with
known answers, keeps to the box, says when it did not converge, and polishes one-peak at 10 degrees lower than
the L-BFGS-B it replaced."""

from __future__ import annotations

import math

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra.geodesic import newton_polish, switchbacks
from rmdijkstra.limits import as_slope_limit
from rmdijkstra.surfaces import as_surface

TAN30 = math.tan(math.radians(30))
PLANE = as_surface(f"{TAN30!r} * x")
BOX = (0.0, 10.0, -5.0, 5.0)


def f_length(vertices, surface, limit) -> float:
    """The reported F-length (no smoothing)."""
    return newton_polish.smoothed_f_length(vertices, surface, limit, 0.0)


def zigzag(start, goal, pieces: int, amplitude: float) -> np.ndarray:
    """A polyline from start to goal whose inner vertices swing ``amplitude`` either side of the chord."""
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    along = start + np.linspace(0.0, 1.0, pieces + 1)[:, None] * (goal - start)
    normal = np.array([-(goal - start)[1], (goal - start)[0]]) / np.hypot(*(goal - start))
    swing = amplitude * np.where(np.arange(pieces + 1) % 2 == 0, 1.0, -1.0)
    swing[[0, -1]] = 0.0
    return along + swing[:, None] * normal


def test_straight_up_a_plane_steeper_than_the_limit_the_polish_reaches_the_switchback_bound():
    # Up a 30 degree plane under 20: any path steeper than the limit everywhere costs dz / sin(20); a zig-zag
    # swinging 76 degrees off the uphill way is gentler than the limit on every segment, and costs more.
    limit = as_slope_limit(20).checked_in(BOX)
    start = zigzag((0, 0), (10, 0), 10, 2.0)
    bound = 10 * TAN30 / math.sin(math.radians(20))
    assert f_length(start, PLANE, limit) > 1.2 * bound
    found = newton_polish.polish(start, PLANE, limit, BOX)
    assert found.converged
    assert abs(f_length(found.vertices, PLANE, limit) - bound) <= 1e-9 * bound
    # What it says of itself: at most CONVERGED of F left, and the rounding's excess within its bound.
    assert 0 <= found.remaining <= newton_polish.CONVERGED * bound
    assert 0 <= found.excess <= newton_polish.smoothing_bound(start)


def test_across_a_plane_where_the_limit_does_not_bind_the_polish_is_the_straight_line():
    # Along the level direction of the plane the straight line is the geodesic (10 long); the zig-zag's segments
    # climb and descend at 22 degrees, over the limit: they cost their switchbacks.
    limit = as_slope_limit(20).checked_in(BOX)
    start = zigzag((5, -5), (5, 5), 10, 1.0)
    assert f_length(start, PLANE, limit) > 10.5
    found = newton_polish.polish(start, PLANE, limit, BOX)
    assert found.converged
    assert abs(f_length(found.vertices, PLANE, limit) - 10.0) <= 1e-10 * 10
    assert np.abs(found.vertices[:, 0] - 5.0).max() <= 1e-6  # on the line x = 5


def test_round_a_hill_hemmed_in_by_the_bounds_the_polish_runs_along_them_and_is_a_local_minimum():
    # A hill on the chord: the geodesic would swing wide round it, and the box (|y| <= 0.8) holds it back, so the
    # polished path lies on the bound where it would leave; no feasible nudge of it is shorter.
    hill = as_surface("3 * exp(-((x - 5)**2 + y**2) / 2)")
    bounds = (0.0, 10.0, -0.8, 0.8)
    limit = as_slope_limit(80).checked_in(bounds)
    start = zigzag((0, 0), (10, 0), 20, 0.05)
    found = newton_polish.polish(start, hill, limit, bounds)
    vertices = found.vertices
    assert found.converged
    assert np.all((vertices[:, 1] >= -0.8) & (vertices[:, 1] <= 0.8))
    on_bound = np.abs(np.abs(vertices[:, 1]) - 0.8) == 0.0
    assert on_bound.sum() >= 3
    best = f_length(vertices, hill, limit)
    assert best < f_length(start, hill, limit) - 0.5
    rng = np.random.default_rng(7)
    for _ in range(20):  # every nudge, projected into the box, is no shorter (to rounding)
        nudged = vertices.copy()
        nudged[1:-1] += rng.normal(0.0, 1e-4, nudged[1:-1].shape)
        nudged[:, 1] = np.clip(nudged[:, 1], -0.8, 0.8)
        assert f_length(nudged, hill, limit) >= best - 1e-12 * best


def test_a_polish_given_too_few_iterations_says_it_did_not_converge():
    limit = as_slope_limit(20).checked_in(BOX)
    start = zigzag((0, 0), (10, 0), 10, 2.0)
    # One stage, from the zig-zag straight at the narrowest rounding: a step is not enough, a thousand are.
    cut_short = newton_polish.polish(start, PLANE, limit, BOX, smoothings=(1e-6,), last_iterations=1)
    assert not cut_short.converged and cut_short.iterations == 1
    assert f_length(cut_short.vertices, PLANE, limit) < f_length(start, PLANE, limit)  # it only descends
    assert newton_polish.polish(start, PLANE, limit, BOX, smoothings=(1e-6,)).converged


def test_a_last_stage_cut_short_keeps_the_wider_stage_that_converged_with_its_proven_bound():
    """The narrowest stage may crawl on the kink (three-peaks at 10 degrees: 1000 steps, unconverged); a wider
    stage that converged is within 3 w L / 2 of F's minimum, and that bound is what the polish reports."""
    limit = as_slope_limit(20).checked_in(BOX)
    start = zigzag((0, 0), (10, 0), 10, 2.0)
    wide, narrow = 1e-3, 1e-6
    cut_short = newton_polish.polish(start, PLANE, limit, BOX, smoothings=(wide, narrow), last_iterations=0)
    assert cut_short.converged and cut_short.remaining == 0.0
    plane_length = float(np.hypot(*np.diff(start, axis=0).T).sum())
    assert cut_short.excess >= 1.5 * wide * plane_length  # the wide stage's bound (and what it had left)
    full = newton_polish.polish(start, PLANE, limit, BOX, smoothings=(wide, narrow))
    assert full.converged
    # The bound holds: the kept answer is no further above the converged minimum than it claims.
    above = f_length(cut_short.vertices, PLANE, limit) - f_length(full.vertices, PLANE, limit)
    assert -1e-9 * plane_length <= above <= cut_short.excess


@pytest.mark.parametrize("smoothing", [1e-1, 1e-3])
def test_the_gradient_and_hessian_blocks_are_the_smoothed_f_lengths_derivatives(smoothing):
    # Central differences of the value (the gradient) and of the gradient (the Hessian, assembled from the
    # segments' blocks), on one-peak under unequal climb and descent limits.
    s = rmdijkstra.scenario("one-peak")
    limit = as_slope_limit(None, 12, 8).checked_in(s.bounds)
    vertices = zigzag(s.start, s.goal, 8, 0.4)
    widths = smoothing * np.hypot(*np.diff(vertices, axis=0).T)
    at = newton_polish.segment_terms(vertices, s.surface, limit, widths)
    assert at.value == newton_polish.smoothed_f_length(vertices, s.surface, limit, widths)
    n, h = vertices.size, 1e-6
    hessian = np.zeros((n, n))
    for e, block in enumerate(at.blocks):
        hessian[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += block
    gradient, differenced = np.zeros(n), np.zeros((n, n))
    for j in range(n):
        step = np.zeros(n)
        step[j] = h
        up, down = (vertices.ravel() + step).reshape(-1, 2), (vertices.ravel() - step).reshape(-1, 2)
        value = newton_polish.smoothed_f_length
        gradient[j] = (value(up, s.surface, limit, widths) - value(down, s.surface, limit, widths)) / (2 * h)
        differenced[:, j] = (
            newton_polish.segment_terms(up, s.surface, limit, widths).gradient.ravel()
            - newton_polish.segment_terms(down, s.surface, limit, widths).gradient.ravel()
        ) / (2 * h)
    assert np.abs(gradient - at.gradient.ravel()).max() <= 1e-7 * np.abs(at.gradient).max()
    assert np.abs(differenced - hessian).max() <= 1e-5 * np.abs(hessian).max()


#: One-peak at 10 degrees, resolution 13 (a 25-point lattice, spacing 0.5): the first polish level's F-length
#: by the L-BFGS-B polish this solver replaced (main at f963367, /work/prompts28/trace_polish.py's last call of
#: level 0: 2000 iterations at smoothing 1e-4 stopped by their limit, then 289 at 0).
OLD_FIRST_LEVEL = 15.2754908422241


def test_on_one_peak_at_ten_degrees_the_first_level_polishes_lower_than_the_old_l_bfgs_b():
    s = rmdijkstra.scenario("one-peak")
    limit = as_slope_limit(10).checked_in(s.bounds)
    cost = switchbacks.SwitchbackCost(s.surface, limit, None)
    lattice, _ = switchbacks._lattice_path(cost, np.array(s.start, float), np.array(s.goal, float), s.bounds, 25)
    levels = switchbacks.polish_levels(lattice, s.surface, limit, s.bounds, 0.5, 1)
    assert levels.converged.all() and not levels.held
    assert levels.lengths[0] <= OLD_FIRST_LEVEL  # 15.2753140 measured: 1.8e-4 lower
    vertices, lengths, held = levels  # (it unpacks as it always has)
    assert lengths[0] == f_length(vertices, s.surface, limit) and not held


def test_a_polish_that_did_not_converge_is_said_so_in_the_results_reason():
    import dataclasses

    import numpy as np

    from rmdijkstra.geodesic.switchbacks import SwitchbackPath
    from rmdijkstra.methods.geodesic import _switchback_reason

    found = SwitchbackPath(
        vertices=np.zeros((2, 2)),
        length=1.0,
        finsler_length=1.0,
        error_estimate=np.inf,
        switchbacks=0,
        resolution=49,
        lattice_length=1.0,
        drivable=True,
        converged=False,
    )
    reason = _switchback_reason(found, False, 1e-10)
    assert "did not converge" in reason and "no error is estimated" in reason
    converged_above_rtol = dataclasses.replace(found, converged=True, error_estimate=1e-3)
    assert _switchback_reason(converged_above_rtol, False, 1e-10).startswith("the switchback path's F-lengths")


# A bilinear plane raster rising at 0.5 along x, with a block of no-data in its middle (x, y in 4.5 to 5.5).
_X = np.linspace(0.0, 10.0, 41)
_HEIGHTS = 0.5 * np.meshgrid(_X, _X)[0]
_HEIGHTS[18:23, 18:23] = np.nan
HOLED = rmdijkstra.RasterSurface(_HEIGHTS, x=_X, y=_X, interpolation="linear")
HOLED_BOX = (0.0, 10.0, 0.0, 10.0)


def test_a_trial_polyline_into_no_data_has_an_infinite_f_length_and_one_beside_it_finite_terms():
    """The polish's line search meets no-data as an infinite objective, not a SurfaceError (a switchback geodesic
    on a raster with no-data ended in a traceback), and a path beside it a third-derivative step away is
    modelled without the curvature there."""
    limit = as_slope_limit(20).checked_in(HOLED_BOX)
    across = np.array([[1.0, 5.0], [5.0, 5.0], [9.0, 5.0]])  # through the block
    assert newton_polish.smoothed_f_length(across, HOLED, limit, 0.0) == math.inf
    edge = 4.25 - 0.5 * newton_polish.THIRD_DERIVATIVE_STEP  # blocked cells (a no-data corner) begin at 4.25
    beside = np.array([[1.0, edge], [5.0, edge], [9.0, edge]])
    terms = newton_polish.segment_terms(beside, HOLED, limit, 0.1)
    assert np.isfinite(terms.value) and np.isfinite(terms.gradient).all() and np.isfinite(terms.blocks).all()
    assert terms.value == pytest.approx(f_length(beside, HOLED, limit), rel=0.05)  # smoothed over 0.1


@pytest.mark.slow  # the whole switchback geodesic round the block (3 s)
def test_the_switchback_geodesic_goes_round_no_data_at_the_closed_forms_length_and_is_certified():
    """Up the holed plane, steeper than the limit: any path at the limit within its zig-zag cone costs
    dz / sin(20 degrees), the block's way round too; the climb's bound certifies it."""
    result = rmdijkstra.plan(HOLED, (1.0, 5.0), (9.0, 5.0), method="geodesic", max_slope=20)
    closed_form = 0.5 * 8.0 / math.sin(math.radians(20.0))
    assert result.length == pytest.approx(closed_form, rel=1e-9)
    assert result.lower_bound <= result.length <= result.lower_bound * (1 + 1e-9)
    dense = np.vstack(
        [a + np.linspace(0, 1, 50)[:, None] * (b - a) for a, b in zip(result.vertices[:-1], result.vertices[1:])]
    )
    assert np.isfinite(HOLED.height(dense[:, 0], dense[:, 1])).all()  # every segment keeps out of the no-data
