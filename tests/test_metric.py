"""Gauss-Legendre quadrature, the metric, segment and polyline lengths."""

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rmdijkstra
from rmdijkstra import FunctionSurface, gauss_legendre, lift, metric_tensor, polyline_length, segment_lengths
from support import DuckPeak, TiltedPlane, tilted_length

coordinate = st.floats(-1.0, 11.0)
slope = st.floats(-5.0, 5.0)


@pytest.mark.parametrize("order", range(1, 13))
def test_gauss_legendre_is_exact_for_degree_2n_minus_1(order):
    rng = np.random.default_rng(order)
    coefficients = rng.normal(size=2 * order)  # degree 2n - 1
    a, b = -0.7, 2.3
    nodes, weights = gauss_legendre(order, a, b)
    exact = np.polynomial.Polynomial(coefficients).integ()
    assert weights @ np.polynomial.polynomial.polyval(nodes, coefficients) == pytest.approx(
        exact(b) - exact(a), rel=1e-12, abs=1e-12
    )


@pytest.mark.parametrize("order", range(1, 8))
def test_gauss_legendre_error_for_degree_2n_is_the_textbook_one(order):
    """For x^(2n) on [0, 1] the error is (n!)^4 / ((2n + 1) ((2n)!)^2), not zero."""
    from math import factorial

    nodes, weights = gauss_legendre(order)
    error = 1 / (2 * order + 1) - weights @ nodes ** (2 * order)
    expected = factorial(order) ** 4 / ((2 * order + 1) * factorial(2 * order) ** 2)
    assert error == pytest.approx(expected, rel=1e-6)


def test_gauss_legendre_rejects_bad_order():
    with pytest.raises(ValueError, match="quadrature must be an integer >= 1, got 0"):
        gauss_legendre(0)


def test_metric_tensor_entries():
    h = metric_tensor(np.array([2.0, 0.0]), np.array([3.0, -1.0]))
    assert h.shape == (2, 2, 2)
    np.testing.assert_array_equal(h[0], [[5.0, 6.0], [6.0, 10.0]])
    np.testing.assert_array_equal(h[1], [[1.0, 0.0], [0.0, 2.0]])


@given(gx=slope, gy=slope, v=st.tuples(slope, slope), w=st.tuples(slope, slope))
def test_isometry_of_theorem_1(gx, gy, v, w):
    """h(v, w) equals the R^3 inner product of the lifted tangent vectors."""
    h = metric_tensor(gx, gy)
    v, w = np.array(v), np.array(w)
    v3 = np.array([v[0], v[1], gx * v[0] + gy * v[1]])
    w3 = np.array([w[0], w[1], gx * w[0] + gy * w[1]])
    assert v @ h @ w == pytest.approx(v3 @ w3, rel=1e-12, abs=1e-9)


def test_flat_surface_lengths_are_plane_lengths():
    flat = TiltedPlane(0.0, 0.0)
    a = np.array([[0.0, 0.0], [1.0, 2.0], [-3.0, 4.0]])
    b = np.array([[3.0, 4.0], [1.0, 2.0], [5.0, -2.0]])
    np.testing.assert_allclose(segment_lengths(flat, a, b, quadrature=1), [5.0, 0.0, 10.0], rtol=1e-15)


@given(a=slope, b=slope, p=st.tuples(coordinate, coordinate), q=st.tuples(coordinate, coordinate))
def test_tilted_plane_segment_is_exact(a, b, p, q):
    plane = TiltedPlane(a, b)
    expected = tilted_length(a, b, p, q)
    assert segment_lengths(plane, [p], [q], quadrature=2)[0] == pytest.approx(expected, rel=1e-13, abs=1e-13)
    assert polyline_length(plane, [p, q]) == pytest.approx(expected, rel=1e-13, abs=1e-13)


def test_parabola_length_by_hand():
    """z = x^2 from (0, 0) to (1, 0): int_0^1 sqrt(1 + 4 x^2) dx = sqrt(5)/2 + asinh(2)/4."""
    parabola = FunctionSurface(lambda x, y: x**2, lambda x, y: (2 * x, 0 * y))
    exact = np.sqrt(5) / 2 + np.arcsinh(2) / 4
    assert polyline_length(parabola, [[0, 0], [1, 0]]) == pytest.approx(exact, rel=1e-14)
    assert segment_lengths(parabola, [[0, 0]], [[1, 0]], quadrature=16)[0] == pytest.approx(exact, rel=1e-12)
    # A low order is only approximately right: the integrand is not a polynomial.
    assert abs(segment_lengths(parabola, [[0, 0]], [[1, 0]], quadrature=2)[0] - exact) > 1e-5


@given(p=st.tuples(coordinate, coordinate), q=st.tuples(coordinate, coordinate))
def test_surface_length_is_at_least_the_chord_and_symmetric(p, q):
    surface = DuckPeak()
    forward = polyline_length(surface, [p, q])
    backward = polyline_length(surface, [q, p])
    plane = float(np.hypot(q[0] - p[0], q[1] - p[1]))
    rise = float(surface.height(q[0], q[1]) - surface.height(p[0], p[1]))
    assert forward >= np.hypot(plane, rise) * (1 - 1e-12)
    assert forward == pytest.approx(backward, rel=1e-12, abs=1e-12)
    # The quadrature weight of any order is >= the plane length (positive weights, integrand >= |d|).
    assert segment_lengths(surface, [p], [q], quadrature=3)[0] >= plane * (1 - 1e-15)


def test_polyline_length_is_additive():
    surface = DuckPeak()
    whole = polyline_length(surface, [[0, 0], [10, 10]])
    split = polyline_length(surface, [[0, 0], [3.3, 3.3], [10, 10]])
    assert split == pytest.approx(whole, rel=1e-13)
    total, parts = polyline_length(surface, [[0, 0], [3.3, 3.3], [10, 10]], per_segment=True)
    assert parts.shape == (2,) and parts.sum() == pytest.approx(total, rel=1e-15)


def test_segment_lengths_agree_across_chunks(monkeypatch):
    """Chunking must not change any weight, bit for bit."""
    import rmdijkstra.metric as metric

    rng = np.random.default_rng(0)
    a, b = rng.uniform(-1, 11, (5000, 2)), rng.uniform(-1, 11, (5000, 2))
    whole = segment_lengths(DuckPeak(), a, b)
    monkeypatch.setattr(metric, "QUADRATURE_CHUNK_POINTS", 7 * metric.DEFAULT_QUADRATURE)  # 715 chunks of 7 segments
    np.testing.assert_array_equal(segment_lengths(DuckPeak(), a, b), whole)


@pytest.mark.parametrize(
    "call, match",
    [
        (
            lambda s: segment_lengths(s, [[0, 0]], np.ones((3, 2))),
            r"a and b must have the same shape \(E, 2\), got \(1, 2\) and \(3, 2\)",
        ),
        (lambda s: segment_lengths(s, [[0, np.nan]], [[1, 1]]), r"a must be finite"),
        (
            lambda s: polyline_length(s, [0, 0, 10, 10]),
            r"vertices must be an \(n, 2\) array, got an array of shape \(4,\)",
        ),
        (lambda s: polyline_length(s, np.empty((0, 2))), "vertices must hold at least one point"),
        (lambda s: polyline_length(s, [[0, 0], [1, 1]], rtol=-1), "rtol must be a finite number > 0, got -1"),
        (lambda s: lift(s, [[0, 0], [1, 1]], 0), "points_per_segment must be an integer >= 1, got 0"),
    ],
)
def test_helpers_reject_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call(DuckPeak())


def test_helpers_accept_expressions():
    assert polyline_length("0.5*x", [[0, 0], [2, 0]]) == pytest.approx(np.sqrt(5), rel=1e-15)
    assert segment_lengths("0*x", [[0, 0]], [[3, 4]])[0] == pytest.approx(5.0, rel=1e-15)


def test_polyline_length_warns_when_it_cannot_converge():
    # Slopes 1.5 and 0.5 on either side of x = 0.3137: the integrand jumps inside a panel.
    kink = FunctionSurface(
        lambda x, y: x + 0.5 * np.abs(x - 0.3137), lambda x, y: (1 + 0.5 * np.sign(x - 0.3137), 0 * y)
    )
    with pytest.warns(RuntimeWarning, match="did not converge"):
        polyline_length(kink, [[0, 0], [1, 0]], max_panels=8)


def test_lift_lies_on_the_surface():
    surface = DuckPeak()
    vertices = np.array([[0.0, 0.0], [4.0, 1.0], [10.0, 10.0]])
    curve = lift(surface, vertices, points_per_segment=10)
    assert curve.shape == (21, 3)
    np.testing.assert_array_equal(curve[[0, 10, 20], :2], vertices)
    np.testing.assert_allclose(curve[:, 2], surface.height(curve[:, 0], curve[:, 1]), rtol=0, atol=0)


def test_surface_length_returns_a_value_and_an_error_that_bounds_it():
    """Against scipy's quad on the same integrand, for a polyline and for a smooth curve."""
    from scipy.integrate import quad

    from rmdijkstra.geodesic.refine import first_curve

    surface = rmdijkstra.GaussianPeaks([3.0], [(5.0, 5.0)], 2.0)
    vertices = np.array([[0.0, 0.0], [4.0, 7.0], [10.0, 9.0]])

    def integrand(t, a, b):
        p = a + t * (b - a)
        gx, gy = surface.gradient(p[0], p[1])
        d = b - a
        return np.sqrt(d @ d + (gx * d[0] + gy * d[1]) ** 2)

    exact = sum(quad(integrand, 0, 1, args=(a, b), epsabs=0, epsrel=1e-13)[0] for a, b in itertools.pairwise(vertices))
    value, error = rmdijkstra.surface_length(surface, vertices)
    assert abs(value - exact) <= max(error, 1e-14 * exact) and error < 1e-10 * exact
    assert value == rmdijkstra.polyline_length(surface, vertices)
    # A smooth curve: its length by Clenshaw-Curtis, against quad of c(t).
    curve = first_curve(vertices, degree=40)  # one element per segment, each a degree-40 polynomial
    curve_value, curve_error = rmdijkstra.surface_length(surface, curve)

    def along(t):
        (p,), (v,) = curve.evaluate(np.array([t]))
        gx, gy = surface.gradient(p[0], p[1])
        return np.sqrt(v @ v + (gx * v[0] + gy * v[1]) ** 2)

    reference = sum(
        quad(along, a, b, epsabs=0, epsrel=1e-13, limit=400)[0] for a, b in zip(curve.breaks[:-1], curve.breaks[1:])
    )
    assert abs(curve_value - reference) <= max(curve_error, 1e-12 * reference)
    with pytest.raises(rmdijkstra.InvalidValueError, match="rtol must be a finite number > 0, got -1"):
        rmdijkstra.surface_length(surface, vertices, rtol=-1)


def test_a_curve_length_refines_only_the_elements_that_need_it():
    """A narrow ridge under one of 32 elements of a straight curve: that element gets the points, and
    the length matches scipy's adaptive quadrature of the same integral."""
    from scipy.integrate import quad

    from rmdijkstra.geodesic.curves import SpectralCurve, element_points
    from rmdijkstra.metric import curve_integral

    class CountingRidge:
        points = 0

        def height(self, x, y):
            return 0.2 * np.exp(-(((x - 5.03) / 0.02) ** 2)) + 0 * y

        def gradient(self, x, y):
            CountingRidge.points += np.size(x)
            return -0.4 * (x - 5.03) / 0.02**2 * np.exp(-(((x - 5.03) / 0.02) ** 2)), 0 * y

    breaks = np.linspace(0.0, 1.0, 33)
    t = element_points(breaks, 8)
    curve = SpectralCurve(breaks, np.column_stack([10.0 * t, 0.5 * t]), 8)  # x = 10 t, y = t / 2
    surface = CountingRidge()
    length, _, converged = curve_integral(surface, curve, rtol=1e-12)

    def speed(t):
        gx, gy = surface.gradient(np.array([10.0 * t]), np.array([0.5 * t]))
        return np.sqrt(10.0**2 + 0.5**2 + (10.0 * gx[0] + 0.5 * gy[0]) ** 2)

    reference = quad(speed, 0.0, 1.0, points=[0.503], epsabs=0, epsrel=1e-13, limit=500)[0]
    assert converged
    assert length == pytest.approx(reference, rel=1e-12)
    CountingRidge.points = 0
    curve_integral(surface, curve, rtol=1e-12)
    # Doubling every element to the ridge's need would evaluate 32 elements at each level.
    assert CountingRidge.points < 32 * (33 + 65) + 4 * 2**12


@pytest.mark.filterwarnings("ignore:divide by zero:RuntimeWarning", "ignore:invalid value:RuntimeWarning")
def test_a_curve_with_a_degenerate_element_does_not_claim_a_converged_length():
    # A zero-width element makes NaN velocities; NaN must not pass the per-element test as converged.
    from rmdijkstra.geodesic.curves import SpectralCurve, element_points
    from rmdijkstra.metric import curve_integral

    breaks = np.array([0.0, 0.25, 0.5, 0.5, 1.0])
    t = element_points(breaks, 4)
    curve = SpectralCurve(breaks, np.column_stack([10.0 * t, t]), 4)
    _length, _, converged = curve_integral(FunctionSurface(lambda x, y: np.sin(x)), curve)
    assert not converged
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="did not converge"):
        rmdijkstra.surface_length("sin(x)", curve)


def test_surface_length_of_a_curve_refuses_fewer_than_two_points():
    curve = rmdijkstra.scenario("one-peak").plan("geodesic").smooth_curve
    with pytest.raises(rmdijkstra.RMDijkstraError, match=r"max_points must be an integer >= 2, got 1"):
        rmdijkstra.surface_length("sin(x)", curve, max_points=1)
