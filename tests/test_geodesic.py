"""method="geodesic": the smooth surface geodesic, against lengths established independently."""

import warnings

import numpy as np
import pytest

import rmdijkstra
from reference_geodesics import boundary_tangent_length, collocation_length, seeds_from, shooting_length
from rmdijkstra import FunctionSurface, GaussianPeaks, plan, polyline_length, scenario
from rmdijkstra.geodesic.curves import SpectralCurve, chebyshev_points, element_points
from rmdijkstra.geodesic.refine import comparison_degree, first_curve, refine
from support import TiltedPlane, tilted_length

# True geodesic lengths of the paper's scenarios, from (0, 0) to (10, 10).
# Established by tests/reference_geodesics.py with two methods that share no
# code with rmdijkstra's refinement: shooting the geodesic ODE (DOP853,
# rtol = atol = 1e-13, end point matched to 1e-10) and collocation
# (scipy.integrate.solve_bvp, tol 1e-9); they agree to 1e-12 relative:
#   one-peak     shooting 15.1479716562735  collocation 15.1479716562731
#   three-peaks  shooting 15.3431706200089  collocation 15.3431706200078
#   four-peaks   shooting 15.3381636146172  collocation 15.3381636146164
TRUE_LENGTHS = {"one-peak": 15.1479716562735, "three-peaks": 15.3431706200089, "four-peaks": 15.3381636146172}


@pytest.mark.parametrize("name", rmdijkstra.SCENARIOS)
def test_paper_scenarios_within_1e11_of_the_true_geodesic(name):
    """Far below the default rtol of 1e-10: degree-12 elements land within 1.5e-12 (estimates of 3e-11)."""
    result = scenario(name).plan("geodesic")
    true = TRUE_LENGTHS[name]
    assert abs(result.length - true) <= 1e-11 * true
    # The error estimate (relative) is honest: the actual relative error is not above it (beyond the
    # references' own 1e-12).
    assert abs(result.length - true) / true <= result.error_estimate + 1e-12
    assert result.diagnostics["converged"]


def test_reference_length_is_reproduced_by_shooting_here():
    """The one-peak reference, recomputed in the test run rather than trusted."""
    s = scenario("one-peak")
    theta, length, guess = seeds_from(s.plan("geodesic"))
    assert shooting_length(s.surface, s.start, s.goal, theta, length) == pytest.approx(
        TRUE_LENGTHS["one-peak"], rel=1e-12
    )
    assert collocation_length(s.surface, s.start, s.goal, guess) == pytest.approx(TRUE_LENGTHS["one-peak"], rel=1e-11)


@pytest.mark.parametrize("a, b", [(0.4, -0.3), (-1.2, 0.5)])
def test_tilted_plane_geodesic_is_the_straight_segment(a, b):
    start, goal = (-0.5, 2.0), (9.0, 7.5)
    result = plan(TiltedPlane(a, b), start, goal, method="geodesic", bounds=(-1, 11, -1, 11))
    assert result.length == pytest.approx(tilted_length(a, b, start, goal), rel=1e-12)
    d = np.subtract(goal, start)
    rel = result.vertices - start
    off_line = (rel[:, 0] * d[1] - rel[:, 1] * d[0]) / np.hypot(*d)
    assert np.max(np.abs(off_line)) < 1e-9


def test_parabolic_cylinder_closed_form():
    """z = x^2 / 2 is developable: unrolled, x becomes arc length S(x) and geodesics are straight."""

    def unrolled(x):
        return 0.5 * (x * np.sqrt(1 + x * x) + np.arcsinh(x))

    surface = FunctionSurface(lambda x, y: 0.5 * x * x, lambda x, y: (x, 0 * y))
    start, goal = (-1.5, 0.0), (2.0, 3.0)
    expected = np.hypot(unrolled(2.0) - unrolled(-1.5), 3.0)
    result = plan(surface, start, goal, method="geodesic", bounds=(-2, 3, -1, 4))
    assert result.length == pytest.approx(expected, rel=1e-10)


def test_refining_never_lengthens_a_path():
    for name in rmdijkstra.SCENARIOS:
        s = scenario(name)
        geodesic = s.plan("geodesic")
        corridor = polyline_length(s.surface, geodesic.nodes[geodesic.path_nodes])
        assert geodesic.length <= corridor
        for seed in range(3):
            assert geodesic.length <= s.plan(rng=seed, samples=300).length


def test_there_and_back_is_the_same_length():
    s = scenario("four-peaks")
    there = s.plan("geodesic")
    back = plan(s.surface, s.goal, s.start, method="geodesic", bounds=s.bounds)
    assert back.length == pytest.approx(there.length, rel=1e-10)


def test_near_tie_corridors_are_all_refined():
    """A peak centred on the diagonal: the paths around either side tie; both are refined."""
    surface = GaussianPeaks([6.0], [(5.0, 5.0)], sigmas=np.sqrt(2.5))
    result = plan(surface, (0, 0), (10, 10), method="geodesic", bounds=(-1, 11, -1, 11))
    lengths = sorted(c["length"] for c in result.diagnostics["corridors"])
    assert len(lengths) >= 2
    assert lengths[1] == pytest.approx(lengths[0], rel=1e-9)  # the mirror image
    mirrored = np.column_stack([result.vertices[:, 1], result.vertices[:, 0]])
    assert polyline_length(surface, mirrored) == pytest.approx(polyline_length(surface, result.vertices), rel=1e-9)


def test_the_path_stays_inside_the_bounds_and_still_converges():
    # Unconstrained, the geodesic would dip below y = 0 to pass under the peak.
    surface = GaussianPeaks([8.0], [(5.0, 2.5)], sigmas=2.0)
    bounds = (0.0, 10.0, 0.0, 10.0)
    inside = plan(surface, (0, 0.5), (10, 0.5), method="geodesic", bounds=bounds)
    free = plan(surface, (0, 0.5), (10, 0.5), method="geodesic", bounds=(0, 10, -5, 10))
    assert free.vertices[:, 1].min() < -0.1  # the free geodesic does leave
    assert inside.vertices[:, 1].min() >= -1e-12  # the nodes are projected into the box
    assert (np.abs(inside.vertices[:, 1]) <= 1e-9).sum() > 10  # and a stretch runs along y = 0
    assert inside.length >= free.length
    assert inside.diagnostics["converged"] and inside.error_estimate <= 1e-10
    # Independently: shoot the free arc until it touches y = 0 tangentially; by symmetry about x = 5 the
    # rest is its mirror image and the stretch of y = 0 between (12.40160759463995, contact at x = 4.0978).
    d = inside.vertices[1] - inside.vertices[0]
    theta = np.arctan2(d[1], d[0])
    true, contact = boundary_tangent_length(surface, (0, 0.5), 0.0, (theta - 0.05, theta + 0.05), mirror_x=5.0)
    assert true == pytest.approx(12.40160759463995, rel=1e-12)
    assert abs(inside.length - true) <= 1e-10 * true
    assert abs(inside.length - true) <= (inside.error_estimate + 1e-13) * true
    on_line = inside.vertices[np.abs(inside.vertices[:, 1]) <= 1e-9, 0]  # on the bound: within the contact stretch
    assert contact - 1e-3 <= on_line.min() < contact + 0.1 and 10 - contact - 0.1 < on_line.max() <= 10 - contact + 1e-3


def test_result_fields():
    r = scenario("one-peak").plan("geodesic")
    assert r.method == "geodesic" and r.vertices.shape == (257, 2) and r.curve.shape == (513, 3)
    np.testing.assert_array_equal(r.vertices[[0, -1]], [[0, 0], [10, 10]])
    np.testing.assert_allclose(r.curve[:, 2], r.surface.height(r.curve[:, 0], r.curve[:, 1]), rtol=0, atol=0)
    assert r.length == rmdijkstra.surface_length(r.surface, r.smooth_curve)[0]
    assert r.graph_cost > r.length  # the lattice corridor is longer than the geodesic
    assert r.to_dict()["error_estimate"] == r.error_estimate


def test_unreachable_tolerance_warns_and_says_so():
    with pytest.warns(RuntimeWarning, match="did not reach rtol=1e-17"):
        result = scenario("one-peak").plan("geodesic", rtol=1e-17)
    assert not result.diagnostics["converged"]


def test_chebyshev_curve_is_exact_for_polynomials():
    t = chebyshev_points(12)
    curve = SpectralCurve.single(np.column_stack([t**3 - t, 2 * t**5]))
    s = np.linspace(0, 1, 11)
    np.testing.assert_allclose(curve(s), np.column_stack([s**3 - s, 2 * s**5]), atol=1e-14)
    np.testing.assert_allclose(curve.derivative(s), np.column_stack([3 * s**2 - 1, 10 * s**4]), atol=1e-12)
    assert curve.resampled(20)(s) == pytest.approx(curve(s), abs=1e-14)


@pytest.mark.parametrize("breaks", [[0.0, 0.3, 1.0], [0.0, 0.1, 0.15, 0.6, 1.0]])
def test_spectral_elements_are_exact_for_polynomials_and_survive_splitting(breaks):
    """A quintic on any elements of degree >= 5 is the quintic itself, and splitting keeps it so."""
    breaks = np.array(breaks)
    t = element_points(breaks, 8)
    curve = SpectralCurve(breaks, np.column_stack([t**5 - t, 3 * t**2]), 8)
    s = np.linspace(0, 1, 23)
    exact = np.column_stack([s**5 - s, 3 * s**2])
    np.testing.assert_allclose(curve(s), exact, atol=1e-13)
    np.testing.assert_allclose(curve.derivative(s), np.column_stack([5 * s**4 - 1, 6 * s]), atol=1e-11)
    split = curve.split(np.array([True] + [False] * (len(breaks) - 2)))
    assert split.elements == curve.elements + 1
    np.testing.assert_allclose(split(s), exact, atol=1e-13)
    np.testing.assert_allclose(curve.resampled(5)(s), exact, atol=1e-13)  # interpolation, exact for a quintic
    # The Clenshaw-Curtis rule on the elements integrates the speed^2 of a polynomial curve exactly.
    _points, velocity, weights = curve.quadrature(16)
    # int_0^1 (5 u^4 - 1)^2 + (6 u)^2 du = 25/9 - 2 + 1 + 12
    assert weights @ (velocity**2).sum(axis=1) == pytest.approx(25 / 9 + 11, rel=1e-13)


def test_refine_on_a_flat_surface_straightens_a_zigzag():
    flat = TiltedPlane(0, 0)
    zigzag = np.array([[0, 0], [2, 3], [4, -1], [6, 2], [10, 0]], float)
    out = refine(flat, first_curve(zigzag))
    assert out.length == pytest.approx(10.0, rel=1e-13)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"samples": 100}, "a lattice graph places its nodes on a grid"),
        (
            {"graph": "knn"},
            "graph 'knn' does not make sense for method 'geodesic': it finds its corridors on a lattice graph",
        ),
        ({"quadrature": 8}, "quadrature=8 does not apply to method 'geodesic'"),
        ({"rtol": 0}, "rtol must be a finite number > 0, got 0"),
        ({"bounds": None}, "bounds is required for a lattice graph"),
    ],
)
def test_bad_geodesic_options(kwargs, match):
    arguments = {"bounds": (-1, 11, -1, 11), **kwargs}
    with pytest.raises(ValueError, match=match):
        plan(scenario("one-peak").surface, (0, 0), (10, 10), method="geodesic", **arguments)


def test_rtol_only_for_geodesic():
    with pytest.raises(ValueError, match=r"rtol=0\.001 does not apply to method 'rm-dijkstra'; only to geodesic"):
        scenario("one-peak").plan(rtol=1e-3)


class EggCrate:
    """z = 3 sin(1.3 x) cos(1.1 y), with its analytic gradient and Hessian (for shooting)."""

    def height(self, x, y):
        return 3 * np.sin(1.3 * x) * np.cos(1.1 * y)

    def gradient(self, x, y):
        return 3.9 * np.cos(1.3 * x) * np.cos(1.1 * y), -3.3 * np.sin(1.3 * x) * np.sin(1.1 * y)

    def hessian(self, x, y):
        return (
            -5.07 * np.sin(1.3 * x) * np.cos(1.1 * y),
            -4.29 * np.cos(1.3 * x) * np.sin(1.1 * y),
            -3.63 * np.sin(1.3 * x) * np.cos(1.1 * y),
        )


# The shorter egg-crate geodesic from (0, 0.5) to (10, 9), by collocation of the geodesic equation
# (tests/reference_geodesics.py: solve_bvp, tol 1e-9, which shares no code with rmdijkstra's refinement), started
# from the path rmdijkstra found: 16.54780979344484 (rmdijkstra 16.5478097934448). Computed once rather than in
# every run (four fifths of the test's time); pinned, it also catches a path that settles on the other corridor, which
# collocation started from that path would have confirmed.
EGG_CRATE_LENGTH = 16.54780979344484


@pytest.mark.slow
def test_a_coarse_lattice_is_refined_until_its_error_is_small_enough():
    """An egg-crate where the first 25 x 25 lattice is 16 % too long and picks the wrong corridor.

    The default 25-point lattice's corridor leads to a geodesic of about
    16.5972; a finer lattice finds the shorter one, of EGG_CRATE_LENGTH.
    """
    import warnings

    surface = EggCrate()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the length quadrature may need many points here
        result = plan(surface, (0, 0.5), (10, 9), bounds=(-1, 11, -1, 11), method="geodesic")
    assert result.length == pytest.approx(EGG_CRATE_LENGTH, rel=1e-9)
    assert result.diagnostics["resolution"] > 25
    lattice_best = min(c["polyline_length"] for c in result.diagnostics["corridors"])
    assert lattice_best / result.length - 1 <= result.diagnostics["corridor_tolerance"] / 2.5
    # The result describes the lattice actually searched, not the first one.
    assert len(result.points) == result.diagnostics["resolution"] ** 2
    np.testing.assert_array_equal(result.nodes[:-2], result.points)
    assert result.path_nodes.max() < len(result.nodes)


def test_a_geodesic_along_the_boundary_is_exact():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "would leave the bounds" warning
        result = plan(TiltedPlane(0.3, 0.1), (-1, -1), (11, -1), method="geodesic", bounds=(-1, 11, -1, 11))
    assert result.length == pytest.approx(tilted_length(0.3, 0.1, (-1, -1), (11, -1)), rel=1e-12)
    assert result.diagnostics["refined_as"] == "spectral elements" and result.diagnostics["converged"]


def test_start_equal_to_goal_is_exact_for_the_geodesic():
    result = plan(scenario("one-peak").surface, (3, 3), (3, 3), method="geodesic", bounds=(-1, 11, -1, 11))
    assert result.length == 0 and result.error_estimate == 0.0 and result.diagnostics["converged"]


@pytest.mark.slow
def test_a_crease_is_crossed_near_its_closed_form_and_not_claimed_converged():
    """A cone z = 5 - r on flat ground: its rim is a crease, where the path's direction jumps.

    Unrolled, the cone (slope 1) is a sector of angle 2 pi / sqrt 2, so the
    shortest flat-cone-flat path is the minimum over the two rim crossings
    (angles phi1, phi2) of two plane segments and a chord of the sector:
    16.311452571392568, checked from several starts.
    """
    from scipy.optimize import minimize

    centre, radius = np.array([5.13, 4.91]), 5.0

    def flat_cone_flat(angles):
        p1, p2 = (centre + radius * np.array([np.cos(a), np.sin(a)]) for a in angles)
        turn = (angles[1] - angles[0] + np.pi) % (2 * np.pi) - np.pi
        slant = np.sqrt(2) * radius
        return (
            np.hypot(*p1)
            + np.sqrt(2 * slant**2 * (1 - np.cos(turn / np.sqrt(2))))
            + np.hypot(*(np.array([10.0, 10.0]) - p2))
        )

    true = min(
        minimize(
            flat_cone_flat, guess, method="Nelder-Mead", options={"xatol": 1e-12, "fatol": 1e-15, "maxiter": 20000}
        ).fun
        for guess in [(-2.4, 0.8), (-2.2, 0.6), (3.9, 0.8)]
    )
    assert true == pytest.approx(16.311452571392568, rel=1e-12)
    with pytest.warns(RuntimeWarning, match="crosses a crease of the surface") as caught:
        result = plan(
            "maximum(0, 5 - hypot(x - 5.13, y - 4.91))", (0, 0), (10, 10), method="geodesic", bounds=(-1, 11, -1, 11)
        )
    assert len([w for w in caught if issubclass(w.category, RuntimeWarning)]) == 1
    assert not result.diagnostics["converged"]
    # At a crease the degree comparison bounds nothing (on 3 |sin 2x| it was half the real error): none is claimed.
    assert result.error_estimate == float("inf")
    assert true <= result.length <= true * (1 + 1e-5)  # a real curve, so never below the truth


def test_every_geodesic_result_has_its_curve_and_refuses_t_outside_0_1():
    s = scenario("one-peak")
    smooth = s.plan("geodesic")
    np.testing.assert_allclose(smooth.smooth_curve(np.array([0.0, 1.0])), [s.start, s.goal], atol=1e-12)
    still = plan(s.surface, (3, 3), (3, 3), method="geodesic", bounds=s.bounds)
    np.testing.assert_array_equal(still.smooth_curve(0.5), [3, 3])
    for result in (smooth, still):
        for bad in (1.5, -0.1, np.nan, [0.2, 2.0]):
            with pytest.raises(rmdijkstra.InvalidValueError, match="t must lie in \\[0, 1\\]"):
                result.smooth_curve(bad)
    boxed = plan(s.surface, (4.0, 4.0), (6.0, 9.0), method="geodesic", bounds=(4, 6, 4, 9))
    np.testing.assert_allclose(boxed.smooth_curve(np.array([0.0, 1.0])), [(4, 4), (6, 9)], atol=1e-12)
    inside = boxed.smooth_curve(np.linspace(0, 1, 2001))
    slack = 1e-9 * 5
    assert (inside[:, 0] >= 4 - slack).all() and (inside[:, 0] <= 6 + slack).all()
    assert (inside[:, 1] >= 4 - slack).all() and (inside[:, 1] <= 9 + slack).all()


def test_a_corridor_found_on_a_coarser_lattice_is_kept():
    """A wall at x = 5 with an open gap (y = 6.06) and a low saddle (y = 5): the first lattice (86 a side)
    refines the gap's corridor; the finer one tried after must not make the method forget it."""
    wall = "exp(-((x-5)/0.3)**2)*(10 - 10*exp(-((y-6.062)/0.25)**2) - (10-0.5)*exp(-((y-5)/0.25)**2))"
    result = plan(wall, (0.5, 5.0), (9.5, 5.0), bounds=(0, 10, 0, 10), method="geodesic")
    first = plan(wall, (0.5, 5.0), (9.5, 5.0), bounds=(0, 10, 0, 10), method="geodesic", resolution=86)
    assert result.diagnostics["converged"] and first.diagnostics["converged"]
    assert result.length <= first.length * (1 + 1e-10)
    assert result.length == pytest.approx(9.25791874860486, rel=1e-9)


def test_a_geodesic_grazing_the_bounds_stays_inside_between_its_nodes():
    """The free geodesic dips 1.25e-4 below y = 0: the curve, sampled densely, must not."""
    result = plan("3*exp(-((x-5)**2+(y-1.5)**2)/4.5)", (1, 0.5), (9, 0.5), bounds=(0, 10, 0, 10), method="geodesic")
    dense = result.smooth_curve(np.linspace(0, 1, 100_001))
    assert dense[:, 1].min() >= -1e-9 * 10
    assert result.diagnostics["converged"]
    again = plan(
        "3*exp(-((x-5)**2+(y-1.5)**2)/4.5)", (1, 0.5), (9, 0.5), bounds=(0, 10, 0, 10), method="geodesic", resolution=49
    )
    assert result.length == pytest.approx(again.length, rel=1e-10)


def test_a_corridor_whose_lattice_polyline_is_much_longer_can_still_win():
    """25 random hills: the shortest geodesic's corridor has a lattice polyline 2.7 % longer than the best's."""
    rng = np.random.default_rng(11)
    n = 25
    heights = rng.uniform(0.5, 3.0, n) * rng.choice([-1, 1], n)
    centres = np.column_stack([rng.uniform(0, 10, n), rng.uniform(0, 10, n)])
    sigmas = rng.uniform(0.4, 2.0, n)
    hills = GaussianPeaks(heights, centres, sigmas)
    result = plan(hills, (0, 0), (10, 0), method="geodesic", bounds=(0, 10, 0, 10))
    finer = plan(hills, (0, 0), (10, 0), method="geodesic", bounds=(0, 10, 0, 10), resolution=65)
    assert result.length == pytest.approx(finer.length, rel=1e-10)
    assert result.length == pytest.approx(12.199271295208352, rel=1e-9)


def test_a_gradient_wrong_only_where_the_path_goes_is_caught():
    """Wrong near (4.5, 4.5) only, so the few-point check at planning misses it; the path's own rise does not."""

    def height(x, y):
        return np.sin(x) * np.cos(y) + 0.1 * x * y

    def gradient(x, y):
        bump = 0.5 * np.exp(-((x - 4.5) ** 2 + (y - 4.5) ** 2) / 0.3)
        return np.cos(x) * np.cos(y) + 0.1 * y + bump, -np.sin(x) * np.sin(y) + 0.1 * x

    with pytest.raises(rmdijkstra.SurfaceError, match=r"disagrees with its height.* along the path near"):
        plan(FunctionSurface(height, gradient), (1, 1), (9, 9), bounds=(0, 10, 0, 10), method="geodesic")


def test_a_wrong_gradient_is_caught_on_the_screened_curve_before_any_full_refinement(monkeypatch):
    """A full refinement on an inconsistent surface can run for minutes: the screened curves are checked first."""
    import importlib

    candidates = importlib.import_module("rmdijkstra.geodesic.candidates")

    def no_full_refinement(*args, **kwargs):
        raise AssertionError("refined fully before the gradient was checked")

    monkeypatch.setattr(candidates, "refine", no_full_refinement)

    def gradient(x, y):  # the height's gradient plus a bump of 0.5 at (4.5, 4.5), on the diagonal
        bump = 0.5 * np.exp(-((x - 4.5) ** 2 + (y - 4.5) ** 2) / 0.3)
        return np.cos(x) * np.cos(y) + 0.1 * y + bump, -np.sin(x) * np.sin(y) + 0.1 * x

    surface = FunctionSurface(lambda x, y: np.sin(x) * np.cos(y) + 0.1 * x * y, gradient)
    with pytest.raises(rmdijkstra.SurfaceError, match=r"along the path near \(x, y\) = \(4\.[0-9]+, 4\."):
        plan(surface, (1, 1), (9, 9), bounds=(0, 10, 0, 10), method="geodesic")


def test_at_utm_coordinates_a_10_m_route_does_not_claim_more_than_rounding_allows():
    """A tanh cliff 10 m wide at x ~ 5e5: coordinates hold only ~1e-10 m, which the estimate must own."""
    import math

    from scipy.integrate import quad

    x0, y0 = 500000.0, 5200000.0
    cliff = f"5*tanh(4*((x-{x0})-(y-{y0}))/sqrt(2))"
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="below what rounding allows .* far from the origin"):
        result = plan(cliff, (x0 + 2, y0 + 6), (x0 + 7, y0 + 3), bounds=(x0, x0 + 10, y0, y0 + 10), method="geodesic")
    a, b = 1 / math.sqrt(2), -1 / math.sqrt(2)
    u0, u1 = a * 2 + b * 6, a * 7 + b * 3
    along = quad(
        lambda u: math.sqrt(1 + (20 / math.cosh(4 * u) ** 2) ** 2), u0, u1, epsabs=0, epsrel=1e-13, points=[0.0]
    )[0]
    true = math.hypot(along, (-b * 7 + a * 3) - (-b * 2 + a * 6))
    assert abs(result.length - true) / true <= result.error_estimate
    assert abs(result.length - true) / true <= 1e-9


def test_a_curve_whose_breaks_moved_is_checked_against_the_bounds_again():
    """One hill near the lower bound: sliding the breaks (at the contact's corners) once took the
    converged curve 1.5e-7 out of the box, unchecked."""
    result = plan("3*exp(-((x-5.3)**2+(y-2)**2)/8)", (1, 1), (9, 1.3), bounds=(0, 10, 0, 10), method="geodesic")
    dense = result.smooth_curve(np.linspace(0, 1, 200_001))
    assert result.diagnostics["converged"]
    assert dense[:, 1].min() >= -1e-9 * 10
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rmdijkstra.RMDijkstraWarning)  # 1e-12 is this curve's rounding floor
        tight = plan(
            "3*exp(-((x-5.3)**2+(y-2)**2)/8)", (1, 1), (9, 1.3), bounds=(0, 10, 0, 10), method="geodesic", rtol=1e-12
        )
    # At rtol 1e-12 the estimate is rounding: 8.2e-13 with the upper banded Cholesky, 1.2e-12 with the lower
    # one (the lengths 3.4e-14 apart), so that 'converged' there is a coin's toss; the estimate stays near it.
    assert tight.error_estimate <= 2e-12
    assert abs(result.length - tight.length) <= (result.error_estimate + tight.error_estimate) * tight.length


def test_a_finer_lattice_of_the_users_choice_keeps_the_best_corridor():
    """20 random hills, corner to corner: at resolution 65 four lattice paths a few spacings apart took every
    corridor slot and all screened onto one geodesic, 0.3 % longer than one the terrain's own lattice finds."""
    from exact_geodesics import HillsSurface

    hills = HillsSurface.random(23, 20, (0, 10, 0, 10), amplitude=(0.5, 3.0), sigma=(0.4, 2.0))
    default = plan(hills, (0, 10), (10, 0), bounds=(0, 10, 0, 10), method="geodesic")
    fine = plan(hills, (0, 10), (10, 0), bounds=(0, 10, 0, 10), method="geodesic", resolution=65)
    assert default.diagnostics["converged"] and fine.diagnostics["converged"]
    assert fine.length == pytest.approx(default.length, rel=1e-10)
    assert default.length < 17.1  # the geodesic of 17.09800, not the one of 17.14915


def test_heights_are_interpolated_exactly_between_the_nodes():
    """The finer points' values of a degree-16 polynomial, from its 17 nodal values, are the polynomial's."""
    from rmdijkstra.geodesic.curves import interpolation_matrix

    coefficients = np.random.default_rng(3).normal(size=17)
    poly = np.polynomial.Polynomial(coefficients)
    P = interpolation_matrix(16, 24)
    np.testing.assert_allclose(P @ poly(chebyshev_points(16)), poly(chebyshev_points(24)), rtol=0, atol=1e-12)
    np.testing.assert_allclose(P.sum(axis=1), 1.0, rtol=0, atol=1e-15)


@pytest.mark.parametrize("expression", ["10*sin(3*x)", "3*exp(-((x-2)**2+(y-1)**2))"])
def test_the_energy_hessian_is_the_derivative_of_its_gradient(monkeypatch, expression):
    """Newton's banded Hessian (heights at the finer points) against central differences of its gradient."""
    import importlib

    from rmdijkstra.surfaces.protocol import as_surface

    energy = importlib.import_module("rmdijkstra.geodesic.energy")
    captured = {}

    class Captured(Exception):
        pass

    def capture(newton, gauss_newton, rhs, first_shift=0):
        captured["band"], captured["gradient"] = newton.copy(), -rhs
        raise Captured

    monkeypatch.setattr(energy, "_solve", capture)
    surface = as_surface(expression)
    x = np.linspace(1, 3, 5)
    curve = first_curve(np.column_stack([x, 0.5 * x + 0.3 * np.sin(x)]))

    def band_and_gradient(nodes):
        with pytest.raises(Captured):
            energy.minimise_energy(surface, SpectralCurve(curve.breaks, nodes, curve.degree), None, max_steps=1)
        return captured["band"], captured["gradient"]

    band, _ = band_and_gradient(curve.nodes)
    u, n = band.shape[0] - 1, band.shape[1]
    hessian = np.zeros((n, n))
    for r in range(u + 1):  # lower banded storage: band[i - j, j] = H[i, j]
        j = np.arange(n - r)
        hessian[j + r, j] = band[r, j]
    hessian = np.tril(hessian) + np.tril(hessian, -1).T
    step = 1e-6
    inner = np.arange(4, n - 4)  # the ends are held fixed (their rows are the identity)
    differences = np.empty((n, len(inner)))
    for column, j in enumerate(inner):
        nodes = curve.nodes.copy()
        nodes[j // 2, j % 2] += step
        forward = band_and_gradient(nodes)[1]
        nodes[j // 2, j % 2] -= 2 * step
        differences[:, column] = (forward - band_and_gradient(nodes)[1]) / (2 * step)
    block = hessian[np.ix_(inner, inner)]
    assert np.max(np.abs(block - differences[inner])) <= 1e-8 * np.max(np.abs(block))


def test_a_route_1e_3_wide_at_utm_northings_stops_at_the_rounding_and_says_so():
    """Coordinates near (5e5, 4e6) hold a 1e-3 route to about 3.6e-6 relative: the refinement stops there,
    with an estimate that bounds the real error, instead of splitting to 4096 elements for 11 s."""
    from scipy.integrate import quad

    x0, y0 = 5e5, 4e6
    start, goal = (x0, y0 + 0.0002), (x0 + 0.001, y0 + 0.0008)
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="below what rounding allows .* far from the origin"):
        result = plan(
            f"1e-3*sin(3000*(x-{x0}))", start, goal, bounds=(x0, x0 + 0.001, y0, y0 + 0.001), method="geodesic"
        )
    along = quad(lambda u: np.sqrt(1 + (3 * np.cos(3000 * u)) ** 2), 0.0, 0.001, epsabs=0, epsrel=1e-13, limit=200)[0]
    true = np.hypot(along, 0.0006)
    assert 0 < result.error_estimate < 1e-5
    assert abs(result.length - true) / true <= result.error_estimate


def test_a_planner_pickled_before_the_terrain_lattice_was_kept_still_answers():
    """Unpickling a planner without the newer attribute falls back to the searched lattice's spacing."""
    s = scenario("one-peak")
    planner = rmdijkstra.Planner(s.surface, bounds=s.bounds, method="geodesic")
    state = planner.__getstate__()
    state.pop("_feature_resolution")
    old = rmdijkstra.Planner.__new__(rmdijkstra.Planner)
    old.__setstate__(state)
    assert old.query(s.start, s.goal).length == pytest.approx(planner.query(s.start, s.goal).length, rel=1e-12)


@pytest.mark.parametrize("degree", [14, 18, 22])
def test_the_error_estimate_bounds_the_error_whatever_the_elements_degree(degree):
    # 1.5 p is odd for 14 and 22 (and 27 for 18 rounds down): comparisons at degree 21, 27 and 33, without the
    # factor 2, claimed 7.1e-12, 1.6e-12 and 5.0e-13 on these 8 elements for real errors of 1.2e-11, 2.8e-12 and
    # 8.3e-13 (Clenshaw-Curtis at odd degree is exact one degree less). The start is of the refinement's own
    # degree, so that its elements are not halved first.
    s = scenario("one-peak")
    breaks = np.linspace(0.0, 1.0, 9)
    start = SpectralCurve(breaks, s.plan("geodesic").smooth_curve(element_points(breaks, degree)), degree)
    out = refine(s.surface, start, bounds=s.bounds, degree=degree)
    true = TRUE_LENGTHS["one-peak"]
    assert out.converged and out.elements == 8
    assert out.degree in (degree, comparison_degree(degree))
    assert abs(out.length - true) / true <= out.error_estimate + 1e-13


def test_halving_a_screened_curve_respects_max_elements():
    s = scenario("one-peak")
    start = s.plan("geodesic").smooth_curve.resampled(10)  # 16 elements of a lower degree: halved if room
    assert refine(s.surface, start, bounds=s.bounds, max_elements=20).elements <= 20
    assert refine(s.surface, start, bounds=s.bounds).elements >= 32


def test_a_returned_screened_curve_is_measured_to_1e12_not_to_the_screens_looser_tolerance(monkeypatch):
    """Screens measure their curves loosely, only to rank corridors; where one is returned (every full
    refinement failed), its length is measured again to 1e-12."""
    import importlib

    from rmdijkstra.metric import curve_integral

    candidates = importlib.import_module("rmdijkstra.geodesic.candidates")
    refine_module = importlib.import_module("rmdijkstra.geodesic.refine")
    measured_rtols = []
    real_measured = refine_module._measured

    def recording(surface, curve, rtol=refine_module._LENGTH_RTOL):
        measured_rtols.append(rtol)
        return real_measured(surface, curve, rtol)

    def failing(surface, curve, **options):
        raise rmdijkstra.SurfaceError("not finite at (x, y) = (5, 5)")  # every full refinement fails

    monkeypatch.setattr(refine_module, "_measured", recording)
    monkeypatch.setattr(candidates, "refine", failing)
    monkeypatch.setattr(candidates, "_SCREEN_LENGTH_RTOL", 1e-4)  # loose enough to tell from 1e-12
    surface = rmdijkstra.as_surface("3*sin(3*x)")
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="did not reach rtol"):
        result = plan(surface, (1, 1), (9, 9), bounds=(0, 10, 0, 10), method="geodesic")
    assert 1e-4 in measured_rtols  # the screens did measure loosely
    assert result.smooth_curve is not None and not result.diagnostics["converged"]
    precise = curve_integral(surface, result.smooth_curve, rtol=1e-13)[0]
    assert result.length == pytest.approx(precise, rel=2e-12, abs=0)
    loose = curve_integral(surface, result.smooth_curve, rtol=1e-4)[0]
    assert abs(loose - precise) > 1e-9 * precise  # the test can tell the two apart


def test_the_hessian_shift_starts_from_the_one_the_caller_names():
    """Diagonal (1, -5e-8): unshifted it is indefinite, shifted by 1e-7 definite; a caller starting at
    the 1e-5 shift gets that one (the step divides by 1 + 1e-5 and 1e-5 - 5e-8)."""
    import importlib

    energy = importlib.import_module("rmdijkstra.geodesic.energy")
    band = np.array([[1.0, -5e-8]])
    rhs = np.array([1.0, 1.0])

    def no_gauss_newton():
        raise AssertionError("a shift makes it definite")

    step, newton, shift = energy._solve(band, no_gauss_newton, rhs)
    assert newton and energy._HESSIAN_SHIFTS[shift] == pytest.approx(1e-7)
    np.testing.assert_allclose(step, [1 / (1 + 1e-7), 1 / (1e-7 - 5e-8)], rtol=1e-12)
    step, newton, shift = energy._solve(band, no_gauss_newton, rhs, first_shift=5)
    assert newton and energy._HESSIAN_SHIFTS[shift] == pytest.approx(1e-5)
    np.testing.assert_allclose(step, [1 / (1 + 1e-5), 1 / (1e-5 - 5e-8)], rtol=1e-12)
    assert energy._solve(np.array([[1.0, 2.0]]), no_gauss_newton, rhs)[2] == -1  # definite: unshifted


def test_breaks_that_slide_as_far_as_the_last_time_count_as_unsettled(monkeypatch):
    """Sliding the breaks stops as soon as a slide is more than 3/4 of the one before: on 100 sin(10x) they slid
    2.2e-5 again and again, for nothing. A stand-in for the length shares slides them 1e-3 each time."""
    import importlib

    from rmdijkstra.surfaces.protocol import as_surface

    refine_module = importlib.import_module("rmdijkstra.geodesic.refine")
    slides = []

    def sliding(surface, curve):
        breaks = curve.breaks.copy()
        breaks[1:-1] += 1e-3 * (-1) ** len(slides)  # there and back, never settling
        slides.append(breaks)
        return breaks

    monkeypatch.setattr(refine_module, "_breaks_by_length", sliding)
    surface = as_surface("maximum(0, 5 - hypot(x - 5.13, y - 4.91))")  # the cone's rim: corners at the crease
    x = np.linspace(0.0, 10.0, 9)
    start = first_curve(np.column_stack([x, x]))
    _curve, _, solved, failure = refine_module._resolved(
        surface, start, (-1, 11, -1, 11), 1e-6, xtol=1e-8, max_steps=50, max_elements=512
    )
    assert failure == refine_module._CORNERS_UNSETTLED and not solved
    assert len(slides) == 2  # slid once, then the second slide was as long: unsettled (not five slides)


def test_a_screened_curve_whose_finer_measure_meets_a_singular_point_leaves_its_polyline(monkeypatch):
    """The 1e-12 measure of a returned screened curve samples more finely than the screen did; where that
    meets a non-finite value, the corridor keeps its polyline (and says why) instead of raising."""
    import importlib

    candidates = importlib.import_module("rmdijkstra.geodesic.candidates")

    def failing(surface, curve, **options):
        raise rmdijkstra.SurfaceError("not finite at (x, y) = (5, 5)")  # every full refinement fails

    def singular(surface, curve):
        raise rmdijkstra.SurfaceError(
            "surface gradient(x, y) returned a non-finite value, nan, at (x, y) = (5, 5)", (5.0, 5.0)
        )

    monkeypatch.setattr(candidates, "refine", failing)
    monkeypatch.setattr(candidates, "measured", singular)
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="did not reach rtol"):
        result = plan("3*sin(3*x)", (1, 1), (9, 9), bounds=(0, 10, 0, 10), method="geodesic")
    assert result.diagnostics["refined_as"] == "lattice polyline"
    assert result.length == pytest.approx(polyline_length("3*sin(3*x)", result.vertices), rel=1e-12)
