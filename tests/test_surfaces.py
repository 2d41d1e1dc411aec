"""Surfaces: the Gaussian peaks, user callables, the duck-typed protocol, the scenarios."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rmdijkstra
from rmdijkstra import ExpressionSurface, FunctionSurface, GaussianPeaks, as_surface, scenario
from rmdijkstra.errors import InvalidTypeError, InvalidValueError, SurfaceError
from rmdijkstra.surfaces.protocol import evaluate_gradient, evaluate_height
from support import DuckPeak


def central_difference(surface, x, y, h=1e-6):
    gx = (surface.height(x + h, y) - surface.height(x - h, y)) / (2 * h)
    gy = (surface.height(x, y + h) - surface.height(x, y - h)) / (2 * h)
    return gx, gy


@pytest.mark.parametrize("name", rmdijkstra.SCENARIOS)
def test_gaussian_gradient_agrees_with_finite_differences(name):
    surface = scenario(name).surface
    x, y = np.random.default_rng(1).uniform(-1, 11, (2, 200))
    gx, gy = surface.gradient(x, y)
    fx, fy = central_difference(surface, x, y)
    np.testing.assert_allclose(gx, fx, atol=2e-8)
    np.testing.assert_allclose(gy, fy, atol=2e-8)


def test_gaussian_peaks_formula_and_shapes():
    peaks = GaussianPeaks([6.0, -2.0], [(5.0, 6.0), (1.0, 1.0)], sigmas=[np.sqrt(2.5), 0.5])
    x = np.array([[5.0, 1.0, 3.0]])
    y = np.array([[6.0, 1.0, 2.0]])
    expected = 6 * np.exp(-((x - 5) ** 2 + (y - 6) ** 2) / 5) - 2 * np.exp(-((x - 1) ** 2 + (y - 1) ** 2) / 0.5)
    np.testing.assert_allclose(peaks.height(x, y), expected, rtol=1e-14)
    assert peaks.height(5.0, 6.0).shape == ()
    gx, gy = peaks.gradient(np.zeros((4, 3)), np.ones((4, 3)))
    assert gx.shape == gy.shape == (4, 3)


@pytest.mark.parametrize(
    "amplitudes, centers, sigmas, message",
    [
        ([1.0], [(0, 0)], 0.0, r"^sigmas must be > 0, got \[0\.0\]$"),
        ([1.0, 2.0], [(0, 0), (1, 1)], [1.0, -1.0], r"^sigmas must be > 0, got \[1\.0, -1\.0\]$"),
        (
            [1.0],
            [(0, 0)],
            [(1, 2)],
            r"^sigmas must be one width for every peak or one per amplitude \(1\), got \[\(1, 2\)\] of shape \(1, 2\)$",
        ),
        (
            [1.0, 2.0],
            [(0, 0), (1, 1)],
            [1.0, 2.0, 3.0],
            r"^sigmas must be one width .* \(2\), got \[1\.0, 2\.0, 3\.0\]",
        ),
        ([1.0], [(0, 0)], "wide", r"^sigmas must be real numbers, got 'wide'$"),
        ([1.0], [(0, 0)], None, r"^sigmas must be real numbers, got None$"),
        ([1.0], [(0, 0)], [None], r"^sigmas must be real numbers, got \[None\]$"),
        ([1.0], [(0, 0)], np.inf, r"^sigmas must be finite, got \[inf\]$"),
        (
            [1.0, 2.0],
            [(0, 0)],
            1.0,
            r"^centers must have one \(x0, y0\) per amplitude: got 2 amplitudes and centers of "
            r"shape \(1, 2\): \[\(0, 0\)\]$",
        ),
        (
            [1.0],
            [0, 0, 1],
            1.0,
            r"^centers must have one \(x0, y0\) per amplitude: got 1 amplitude and centers of shape \(3,\)",
        ),
        ([1.0, 2.0], [0, 0, 1, 1], 1.0, r"^centers must have one \(x0, y0\) per amplitude: .* shape \(4,\)"),
        ([1.0], [(0, 0, 0)], 1.0, r"^centers must have one \(x0, y0\) per amplitude: .* shape \(1, 3\)"),
        ([1.0], [[0, 0], [1]], 1.0, r"^centers must be real numbers, got \[\[0, 0\], \[1\]\]$"),
        ([1.0], [(np.nan, 0)], 1.0, r"^centers must be finite, got \[\[nan, 0\.0\]\]$"),
        ([np.nan], [(0, 0)], 1.0, r"^amplitudes must be finite, got \[nan\]$"),
        (["a"], [(0, 0)], 1.0, r"^amplitudes must be real numbers, got \['a'\]$"),
        ([1j], [(0, 0)], 1.0, r"^amplitudes must be real numbers, got \[1j\]$"),
        (
            [[1.0, 2.0]],
            [(0, 0), (1, 1)],
            1.0,
            r"^amplitudes must be a flat list of numbers, one per peak, got \[\[1\.0, 2\.0\]\] of shape \(1, 2\)$",
        ),
        (None, [(0, 0)], 1.0, r"^amplitudes must be real numbers, got None$"),
    ],
)
def test_gaussian_peaks_rejects_bad_parameters(amplitudes, centers, sigmas, message):
    # Always this package's error, naming the parameter and the value; never numpy's own message.
    with pytest.raises(InvalidValueError, match=message):
        GaussianPeaks(amplitudes, centers, sigmas)


def test_gaussian_peaks_takes_one_center_alone_and_copies_its_inputs():
    amplitudes, centers = np.array([6.0]), np.array([5.0, 6.0])
    peak = GaussianPeaks(amplitudes, centers, sigmas=np.sqrt(2.5))
    assert peak.centers.tolist() == [[5.0, 6.0]]
    amplitudes[0], centers[0] = 0.0, 0.0  # the caller's arrays change; the surface does not
    assert float(peak.height(5.0, 6.0)) == pytest.approx(6.0)
    assert float(GaussianPeaks([], [], 1.0).height(1.0, 2.0)) == 0.0  # no peaks: the plane z = 0


@pytest.mark.parametrize(
    "surface",
    [
        GaussianPeaks([1.0], [(0, 0)], 1.0),
        FunctionSurface(lambda x, y: x * y),
        ExpressionSurface("x * y"),
    ],
    ids=["gaussian", "function", "expression"],
)
@pytest.mark.parametrize("method", ["height", "gradient"])
def test_bad_coordinates_raise_invalid_value_error(surface, method):
    evaluate = getattr(surface, method)
    with pytest.raises(
        InvalidValueError,
        match=r"^x and y must have shapes that broadcast together, got shapes "
        r"\(3,\) and \(4,\)$",
    ):
        evaluate(np.zeros(3), np.zeros(4))
    with pytest.raises(InvalidValueError, match=r"^x must be real numbers, got 'a'$"):
        evaluate("a", 1.0)
    with pytest.raises(InvalidValueError, match=r"^y must be real numbers, got \[1j\]$"):
        evaluate(1.0, [1j])


@pytest.mark.parametrize("name", rmdijkstra.SCENARIOS)
def test_scenario_expression_is_the_same_surface(name):
    s = scenario(name)
    expression = ExpressionSurface(s.expression)
    x, y = np.random.default_rng(2).uniform(-1, 11, (2, 500))
    np.testing.assert_allclose(expression.height(x, y), s.surface.height(x, y), rtol=1e-13, atol=1e-300)
    for a, b in zip(expression.gradient(x, y), s.surface.gradient(x, y)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-300)


def test_scenarios_are_the_papers():
    s = scenario("one-peak")
    assert s.bounds == (-1.0, 11.0, -1.0, 11.0)
    np.testing.assert_array_equal(s.start, [0, 0])
    np.testing.assert_array_equal(s.goal, [10, 10])
    assert s.samples == 500
    assert s.surface.height(5.0, 6.0) == pytest.approx(6.0)
    assert s.paper_lengths == {"rm-dijkstra": 15.177493, "dijkstra": 15.870241, "astar": 15.766383}
    assert scenario("three-peaks").samples == scenario("four-peaks").samples == 700
    # three-peaks: 9 exp(-((x-7)^2+(y-3)^2)/2) dominates at (7, 3)
    assert scenario("three-peaks").surface.height(7.0, 3.0) == pytest.approx(9.0, abs=0.01)


def test_unknown_scenario_lists_the_valid_ones():
    with pytest.raises(
        ValueError, match="unknown scenario 'two-peaks'; valid: 'one-peak', 'three-peaks', 'four-peaks'"
    ):
        scenario("two-peaks")


@given(st.floats(-3, 13), st.floats(-3, 13))
def test_function_surface_central_differences_are_accurate(x, y):
    surface = FunctionSurface(lambda x, y: np.sin(x) * np.cos(0.5 * y) + 0.1 * x**3)
    gx, gy = surface.gradient(np.array([x]), np.array([y]))
    assert gx[0] == pytest.approx(np.cos(x) * np.cos(0.5 * y) + 0.3 * x**2, abs=1e-8 * max(1, x**2))
    assert gy[0] == pytest.approx(-0.5 * np.sin(x) * np.sin(0.5 * y), abs=1e-9)


def test_function_surface_uses_the_given_gradient():
    calls = []

    def gradient(x, y):
        calls.append(x.shape)
        return 2 * x, 0 * y

    surface = FunctionSurface(lambda x, y: x**2, gradient)
    gx, _ = surface.gradient(np.array([1.5, 2.0]), np.array([0.0, 0.0]))
    np.testing.assert_array_equal(gx, [3.0, 4.0])
    assert calls == [(2,)]
    with pytest.raises(InvalidTypeError, match=r"^height must be callable, got float 3\.0$"):
        FunctionSurface(3.0)
    with pytest.raises(InvalidTypeError, match=r"^gradient must be callable or None, got str 'exact'$"):
        FunctionSurface(lambda x, y: x, "exact")


def test_function_surface_heights_that_are_not_numbers_are_a_surface_error():
    surface = FunctionSurface(lambda x, y: "flat")
    with pytest.raises(SurfaceError, match=r"^surface height\(x, y\) returned str 'flat', not numbers$"):
        surface.height(1.0, 2.0)
    with pytest.raises(SurfaceError, match="returned str 'flat', not numbers"):
        surface.gradient(1.0, 2.0)  # the central differences call it too


def test_as_surface_accepts_duck_types_strings_and_callables():
    duck = DuckPeak()
    assert as_surface(duck) is duck
    assert isinstance(as_surface("x + y"), ExpressionSurface)
    assert isinstance(as_surface(lambda x, y: x * y), FunctionSurface)
    with pytest.raises(InvalidTypeError, match=r"^surface must have height.* got int 42$"):
        as_surface(42)
    with pytest.raises(InvalidTypeError, match=r"^surface must have height.* got NoneType None$"):
        as_surface(None)


class HeightOnly:
    def height(self, x, y):
        return np.zeros_like(x)


def test_as_surface_names_a_missing_gradient():
    with pytest.raises(InvalidTypeError, match=r"has a height method but no gradient method.*FunctionSurface"):
        as_surface(HeightOnly())


class WrongShape:
    def height(self, x, y):
        return np.zeros(3)

    def gradient(self, x, y):
        return np.zeros_like(x), np.zeros_like(y)


class NanGradient:
    def height(self, x, y):
        return np.zeros_like(x)

    def gradient(self, x, y):
        return np.full_like(x, np.nan), np.zeros_like(y)


class NotAPair:
    def height(self, x, y):
        return np.zeros_like(x)

    def gradient(self, x, y):
        return np.zeros_like(x)


def test_surface_output_is_checked():
    x = y = np.zeros(5)
    with pytest.raises(
        SurfaceError, match=r"height\(x, y\) returned an array of shape \(3,\) for inputs of shape \(5,\)"
    ):
        evaluate_height(WrongShape(), x, y)
    with pytest.raises(SurfaceError, match="non-finite"):
        evaluate_gradient(NanGradient(), x, y)
    with pytest.raises(SurfaceError, match="must return the pair"):
        evaluate_gradient(NotAPair(), np.zeros((5, 2)), np.zeros((5, 2)))


# ---------------------------------------------------------------- finite differences scaled to the workspace

SINE_AMPLITUDE, SINE_PERIOD, SINE_EXTENT = 50.0, 100.0, 1000.0  # metres: ten periods across the workspace
SINE_K = 2 * np.pi / SINE_PERIOD
UTM = (5e5, 5.2e6)  # an easting and a northing
SMALL = 1e-3 / SINE_EXTENT  # the same terrain shrunk to a workspace 1e-3 wide


def sine_terrain(c=1.0):
    """50 sin(2 pi x / 100) cos(2 pi y / 100), scaled by c in x, y and z (c z(x / c, y / c): the same slopes)."""

    def height(x, y):
        return c * SINE_AMPLITUDE * np.sin(SINE_K * x / c) * np.cos(SINE_K * y / c)

    def gradient(x, y):
        u, v = SINE_K * x / c, SINE_K * y / c
        return SINE_AMPLITUDE * SINE_K * np.cos(u) * np.cos(v), -SINE_AMPLITUDE * SINE_K * np.sin(u) * np.sin(v)

    return height, gradient


WORKSPACES = {"unscaled": (0.0, 0.0, 1.0), "utm": (*UTM, 1.0), "1e-3 wide": (0.0, 0.0, SMALL)}


def workspace(name):
    x0, y0, c = WORKSPACES[name]
    return (x0, x0 + SINE_EXTENT * c, y0, y0 + SINE_EXTENT * c), c


@pytest.mark.parametrize("name", WORKSPACES)
def test_scaled_differences_match_the_analytic_gradient(name):
    bounds, c = workspace(name)
    height, gradient = sine_terrain(c)
    surface = FunctionSurface(height).scaled(SINE_EXTENT * c)
    rng = np.random.default_rng(3)
    x, y = rng.uniform(bounds[0], bounds[1], 2000), rng.uniform(bounds[2], bounds[3], 2000)
    steepest = SINE_AMPLITUDE * SINE_K  # the largest slope, the scale of the gradient
    for fd, exact in zip(surface.gradient(x, y), gradient(x, y)):
        assert np.max(np.abs(fd - exact)) / steepest < 1e-8


def test_scaled_is_a_new_surface_and_the_planner_scales_a_copy_to_its_bounds():
    height, _gradient = sine_terrain()
    mine = FunctionSurface(height)
    copy = mine.scaled(250.0)
    assert copy is not mine and copy.scale == 250.0 and mine.scale is None
    bounds, _ = workspace("utm")
    planner = rmdijkstra.Planner(mine, bounds=bounds, samples=10, rng=0)
    assert planner.surface is not mine and planner.surface.scale == SINE_EXTENT and mine.scale is None
    assert rmdijkstra.Planner(height, bounds=bounds, samples=10, rng=0).surface.scale == SINE_EXTENT  # a callable
    given = FunctionSurface(height, scale=7.0)
    assert rmdijkstra.Planner(given, bounds=bounds, samples=10, rng=0).surface is given  # its own scale is kept
    with pytest.raises(InvalidValueError, match=r"^scale must be a finite number > 0, got 0$"):
        FunctionSurface(height, scale=0)
    with pytest.raises(InvalidTypeError, match=r"^scale must be a number > 0, got 'wide'$"):
        mine.scaled("wide")


def test_plans_on_differences_equal_plans_on_the_analytic_gradient_in_every_workspace():
    """The same terrain unscaled, shifted to UTM coordinates and shrunk to 1e-3: one length, to 1e-9."""
    lengths = {}
    for name in WORKSPACES:
        bounds, c = workspace(name)
        height, gradient = sine_terrain(c)
        x0, _, y0, _ = bounds
        span = SINE_EXTENT * c
        start, goal = (x0 + 0.05 * span, y0 + 0.1 * span), (x0 + 0.93 * span, y0 + 0.88 * span)
        fd = rmdijkstra.plan(FunctionSurface(height), start, goal, bounds=bounds, samples=300, rng=0)
        exact = rmdijkstra.plan(FunctionSurface(height, gradient), start, goal, bounds=bounds, samples=300, rng=0)
        assert fd.length == pytest.approx(exact.length, rel=1e-9), name
        lengths[name] = exact.length / c
    assert lengths["utm"] == pytest.approx(lengths["unscaled"], rel=1e-9)
    assert lengths["1e-3 wide"] == pytest.approx(lengths["unscaled"], rel=1e-9)


def test_hessian_differences_take_an_absolute_step():
    from rmdijkstra.surfaces.protocol import evaluate_hessian

    c = SMALL
    height, gradient = sine_terrain(c)
    surface = FunctionSurface(height, gradient)
    x, y = np.random.default_rng(4).uniform(0, SINE_EXTENT * c, (2, 200))
    u, v = SINE_K * x / c, SINE_K * y / c
    curvature = SINE_AMPLITUDE * SINE_K**2 / c
    exact = (-curvature * np.sin(u) * np.cos(v), -curvature * np.cos(u) * np.sin(v), -curvature * np.sin(u) * np.cos(v))
    step = np.finfo(float).eps ** (1 / 3) * SINE_EXTENT * c  # the default's relative step, of the extent
    for got, want in zip(evaluate_hessian(surface, x, y, step=step), exact):
        assert np.max(np.abs(got - want)) / curvature < 1e-6
    # Without a step: eps^(1/3) max(1, |x|), as before.
    h = np.finfo(float).eps ** (1 / 3)
    hxx = evaluate_hessian(surface, x, y)[0]
    np.testing.assert_array_equal(hxx, (gradient(x + h, y)[0] - gradient(x - h, y)[0]) / (2 * h))
    with pytest.raises(InvalidValueError, match=r"^step must be a finite number > 0, got -1\.0$"):
        evaluate_hessian(surface, x, y, step=-1.0)


# ---------------------------------------------------------------- a user's gradient checked against its height

CHECK_BOUNDS = (0.0, 10.0, 0.0, 10.0)


def peak_height(x, y):
    return DuckPeak().height(x, y)


def flipped(x, y):
    gx, gy = DuckPeak().gradient(x, y)
    return -gx, -gy


def swapped(x, y):
    gx, gy = DuckPeak().gradient(x, y)
    return gy, gx


@pytest.mark.parametrize(
    "gradient", [lambda x, y: (0 * x, 0 * y), flipped, swapped], ids=["zero", "flipped", "swapped"]
)
def test_a_gradient_inconsistent_with_the_height_is_a_surface_error_naming_the_point(gradient):
    from rmdijkstra.surfaces.check import check_points

    surface = FunctionSurface(peak_height, gradient)
    with pytest.raises(SurfaceError) as caught:
        rmdijkstra.Planner(surface, bounds=CHECK_BOUNDS, samples=10, rng=0)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(
        "surface gradient(x, y) does not match its height(x, y) at (x, y) = ("
    )
    # The point named is one of the check points, and the two gradients are the given one and the true one there.
    named = tuple(float(v) for v in message.split("at (x, y) = (")[1].split(")")[0].split(", "))
    point = min(check_points(CHECK_BOUNDS), key=lambda p: np.hypot(*(p - named)))
    np.testing.assert_allclose(point, named, rtol=1e-5)
    given = np.ravel(gradient(np.array([point[0]]), np.array([point[1]])))
    exact = np.ravel(DuckPeak().gradient(np.array([point[0]]), np.array([point[1]])))
    assert f"it returned ({given[0]:.6g}, {given[1]:.6g})" in message
    assert f"central differences of the height give ({exact[0]:.6g}, {exact[1]:.6g})" in message
    with pytest.raises(SurfaceError, match="does not match its height"):  # duck-typed too, and through plan()
        rmdijkstra.plan(
            type("Duck", (), {"height": staticmethod(peak_height), "gradient": staticmethod(gradient)})(),
            (1, 1),
            (9, 9),
            bounds=CHECK_BOUNDS,
            samples=10,
            rng=0,
        )


def kink_at(x0):
    """abs(x - x0) with the one-sided slope 1 on the kink itself."""
    return FunctionSurface(lambda x, y: np.abs(x - x0), lambda x, y: (np.where(x >= x0, 1.0, -1.0), 0 * y))


def test_correct_gradients_kinks_and_the_packages_own_surfaces_pass_the_check():
    from rmdijkstra.surfaces.check import check_gradient, check_points, needs_gradient_check
    from support import TiltedPlane

    on_a_point = check_points(CHECK_BOUNDS)[0, 0]
    for surface in (
        FunctionSurface(peak_height, lambda x, y: DuckPeak().gradient(x, y)),
        DuckPeak(),
        TiltedPlane(0.3, -2.0),
        kink_at(5.0),
        kink_at(on_a_point),
        kink_at(on_a_point + 1e-4),
    ):
        check_gradient(surface, CHECK_BOUNDS)  # no error
        rmdijkstra.Planner(surface, bounds=CHECK_BOUNDS, samples=10, rng=0)
    # Its own analytic surfaces and differences of the height are not checked: they agree by construction.
    for own in (GaussianPeaks([6.0], [(5.0, 6.0)], 1.5), ExpressionSurface("abs(x - 5)"), FunctionSurface(peak_height)):
        assert not needs_gradient_check(own)
    assert needs_gradient_check(DuckPeak()) and needs_gradient_check(kink_at(5.0))


def test_the_check_points_are_inside_the_bounds_and_away_from_round_numbers():
    from rmdijkstra.surfaces.check import CHECK_POINTS, check_points

    points = check_points((-1.0, 11.0, 2.0, 3.0))
    assert points.shape == (CHECK_POINTS, 2)
    assert np.all((points[:, 0] > -1.0 + 0.6) & (points[:, 0] < 11.0 - 0.6))  # 5 % of each side from its edges
    assert np.all((points[:, 1] > 2.05) & (points[:, 1] < 2.95))
    np.testing.assert_array_equal(points, check_points((-1.0, 11.0, 2.0, 3.0)))  # deterministic
    assert not np.any(np.isclose(points, np.round(points), atol=1e-3))


@pytest.mark.parametrize("name", WORKSPACES)
def test_the_check_sees_wrong_gradients_in_every_workspace(name):
    """Far from the origin and at small scales the estimates still agree, so no point is skipped there."""
    bounds, c = workspace(name)
    height, gradient = sine_terrain(c)
    rmdijkstra.Planner(FunctionSurface(height, gradient), bounds=bounds, samples=10, rng=0)
    half = lambda x, y: tuple(0.5 * g for g in gradient(x, y))  # noqa: E731
    with pytest.raises(SurfaceError, match="does not match its height"):
        rmdijkstra.Planner(FunctionSurface(height, half), bounds=bounds, samples=10, rng=0)
