"""The geodesic across a kink of the surface (a crease its height function has, which no raster declares).

z = 0.5 |x - 5| is two planes meeting along x = 5. Unfolded about the crease
they are one plane in which x is stretched by sqrt(1 + 0.5^2): the geodesic
from (1, 2) to (9, 8) is a straight line there, of length
hypot(8 sqrt(1.25), 6) = 10.770329614269007. The refinement cannot converge
across the kink (its elements are polynomials, its quadrature Clenshaw-Curtis):
it must say so, soon, and never claim an estimate the real error exceeds. Declared
(``FunctionSurface(..., creases=([5.0], []))``), the kink is treated as a bilinear raster's cell lines
are: the elements' ends held on it, the lengths integrated piecewise, and it converges.
"""

from __future__ import annotations

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra import FunctionSurface
from rmdijkstra.errors import InvalidValueError
from rmdijkstra.geodesic.refine import first_curve, refine, rough

BOUNDS = (0.0, 10.0, 0.0, 10.0)
START, GOAL = (1.0, 2.0), (9.0, 8.0)
SLOPE = 0.5
#: The unfolded straight line's length.
UNFOLDED = float(np.hypot(8.0 * np.sqrt(1.0 + SLOPE**2), 6.0))
# A finished refinement's Newton steps at most here: main ran 294 (rounds past the rounding cap that
# never paid) and, through plan(), 4354 steps to 1356 elements in one round.
_FEW_STEPS = 100


def _crease(gradient: bool, creases=None) -> FunctionSurface:
    def height(x, y):
        return SLOPE * np.abs(x - 5.0) + 0.0 * y

    def slope(x, y):
        return SLOPE * np.sign(x - 5.0), np.zeros_like(y)

    return FunctionSurface(height, slope if gradient else None, scale=10.0, creases=creases)


def _refined(gradient: bool):
    line = np.linspace(START, GOAL, 9)
    return refine(_crease(gradient), first_curve(line), bounds=BOUNDS)


def test_the_closed_form_is_the_shortest_of_the_paths_straight_on_each_plane():
    from scipy.optimize import minimize_scalar

    def two_segments(y):  # straight on each plane, crossing the crease at (5, y): 3-d chord lengths
        return sum(np.sqrt(4.0**2 + (y - end[1]) ** 2 + (SLOPE * 4.0) ** 2) for end in (START, GOAL))

    best = minimize_scalar(two_segments, bounds=(2.0, 8.0), method="bounded", options={"xatol": 1e-12})
    assert best.x == pytest.approx(5.0, abs=1e-8)
    assert best.fun == pytest.approx(UNFOLDED, rel=1e-15)
    assert UNFOLDED == pytest.approx(10.770329614269007, rel=1e-15)


def test_a_kink_with_its_gradient_stops_soon_unconverged_at_the_closed_form():
    found = _refined(gradient=True)
    assert not found.converged and found.error_estimate == np.inf
    assert rough(found) and "crease" in found.reason
    assert found.steps <= _FEW_STEPS
    # A real curve on the surface, so no shorter than the geodesic (to its quadrature, which the kink slows).
    assert UNFOLDED * (1 - 1e-10) <= found.length <= UNFOLDED * (1 + 1e-9)


def test_a_kink_without_a_gradient_is_not_claimed_converged():
    """Central differences smooth the kink over their stencil (6e-3 here), and the length measured with them is
    5.7e-6 below the geodesic's: main claimed convergence with an estimate of 1.4e-12 after 294 Newton steps."""
    found = _refined(gradient=False)
    real_error = abs(found.length - UNFOLDED) / UNFOLDED
    assert not found.converged
    assert found.error_estimate >= real_error  # the estimate claimed bounds the real error (inf: none claimed)
    assert rough(found) and "not smooth" in found.reason
    # Its length lies below the geodesic's, so the result says the length may be below the path's own.
    assert found.length < UNFOLDED and "central differences" in found.reason and "creases=" in found.reason
    assert found.steps <= _FEW_STEPS
    assert real_error <= 1e-5  # the smoothing's size: the stencil's width times the slope's jump, roughly


def test_a_smooth_surface_still_converges_through_the_same_rounds():
    # The plane without its crease (one side's slope everywhere): the unfolded line itself, converged.
    surface = FunctionSurface(lambda x, y: SLOPE * x + 0.0 * y, lambda x, y: (SLOPE + 0.0 * x, 0.0 * y), scale=10.0)
    found = refine(surface, first_curve(np.linspace(START, GOAL, 9)), bounds=BOUNDS)
    exact = float(np.hypot(8.0 * np.sqrt(1.0 + SLOPE**2), 6.0))
    assert found.converged and not found.reason and not rough(found)
    assert abs(found.length - exact) / exact <= max(found.error_estimate, 1e-14)


@pytest.mark.slow
def test_a_plan_across_a_kink_refines_one_corridor_fully_and_says_it_did_not_converge():
    """End to end: every corridor crosses the crease, so after the first stops at it the others are only screened
    (main refined eight fully, 5 to 20 s each without a gradient), and no finer lattice is tried for it."""
    with pytest.warns(RuntimeWarning, match="crosses a crease of the surface"):
        result = rmdijkstra.plan(_crease(gradient=True), START, GOAL, bounds=BOUNDS, method="geodesic")
    assert not result.diagnostics["converged"] and result.error_estimate == np.inf
    assert [c["refined"] for c in result.diagnostics["corridors"]].count("fully") == 1
    assert UNFOLDED * (1 - 1e-10) <= result.length <= UNFOLDED * (1 + 1e-6)


# A start whose breaks miss the crease (a break on it, unheld, would sit where the user's sign(0) = 0 gradient
# is neither side's): seven vertices from (1, 2) to (9, 8) at uneven steps.
_UNEVEN = np.linspace(0.0, 1.0, 7) ** 1.1


@pytest.mark.parametrize("gradient", [True, False], ids=["gradient", "differences"])
def test_a_declared_crease_converges_to_the_closed_form_within_its_estimate(gradient):
    surface = _crease(gradient, creases=([5.0], []))
    line = np.asarray(START) + _UNEVEN[:, None] * (np.asarray(GOAL) - np.asarray(START))
    found = refine(surface, first_curve(line), bounds=BOUNDS)
    assert found.converged and not found.reason and found.error_estimate <= 1e-10
    assert abs(found.length - UNFOLDED) / UNFOLDED <= found.error_estimate
    # An element ends where the curve crosses the crease, at the unfolded line's (5, 5).
    ends = found.curve.nodes[found.curve.degree * np.arange(found.elements + 1)]
    assert np.min(np.hypot(*(ends - 5.0).T)) <= 1e-9


def test_central_differences_step_away_from_a_declared_crease():
    surface = FunctionSurface(lambda x, y: 0.5 * np.abs(x - 5.0) + y**2, scale=10.0, creases=([5.0], []))
    x = np.array([5.0 - 2e-3, 5.0 - 1e-9, 5.0, 5.0 + 1e-9, 5.0 + 2e-3, 4.0])
    gx, gy = surface.gradient(x, np.full_like(x, 0.5))
    # Within three steps (1e-3 each) of the crease the central stencil would blend the slopes: one side each.
    np.testing.assert_allclose(gx, [-0.5, -0.5, 0.5, 0.5, 0.5, -0.5], atol=1e-9)
    np.testing.assert_allclose(gy, 1.0, atol=1e-9)
    undeclared = FunctionSurface(lambda x, y: 0.5 * np.abs(x - 5.0) + y**2, scale=10.0)
    assert abs(undeclared.gradient(np.array([5.0 + 2e-3]), np.array([0.5]))[0][0] - 0.5) > 1e-3


def test_declared_creases_are_kept_by_scaled_copies_and_checked():
    surface = FunctionSurface(lambda x, y: np.abs(x - y * 0), creases=([5.0, 1.0], ()))
    copy = surface.scaled(10.0)
    for lines in (surface.creases, copy.creases, copy.breaklines):
        np.testing.assert_array_equal(lines[0], [1.0, 5.0])
        assert lines[1].size == 0
    assert FunctionSurface(lambda x, y: x).creases is None and FunctionSurface(lambda x, y: x).breaklines is None
    for bad in ([5.0], ([np.nan], []), "x = 5"):
        with pytest.raises(InvalidValueError, match="creases"):
            FunctionSurface(lambda x, y: x, creases=bad)


@pytest.mark.slow
def test_a_plan_across_a_declared_crease_converges():
    result = rmdijkstra.plan(
        FunctionSurface(lambda x, y: SLOPE * np.abs(x - 5.0) + 0.0 * y, creases=([5.0], [])),
        START,
        GOAL,
        bounds=BOUNDS,
        method="geodesic",
    )
    assert result.diagnostics["converged"] and result.error_estimate <= 1e-10
    assert abs(result.length - UNFOLDED) / UNFOLDED <= result.error_estimate
