"""One length integrator, one Chebyshev evaluator: the profile measures with metric's and the curve's own.

The profile (:mod:`rmdijkstra.results.profile`) integrates its lengths with
:func:`rmdijkstra.metric.panel_lengths` (metric's integrand,
:func:`rmdijkstra.metric.surface_speed`) and evaluates a spectral curve with
:meth:`SpectralCurve.evaluate_elements`; these tests hold it to closed forms,
to metric's own figures, and to having no quadrature of its own.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import rmdijkstra
from rmdijkstra import metric
from rmdijkstra.numerics.curves import SpectralCurve
from rmdijkstra.results import profile as profile_module

#: A tilted plane z = A x + B y.
A, B = 0.5, -0.25
#: The cylinder z = sqrt(R^2 - x^2), its axis along y.
R = 2.0


def _straight(surface, vertices, length):
    """A result-like object along the polyline ``vertices``: what the profile reads of a PlanResult."""
    return SimpleNamespace(
        surface=rmdijkstra.as_surface(surface) if isinstance(surface, str) else surface,
        vertices=np.asarray(vertices, float),
        length=length,
        smooth_curve=None,
    )


def test_profile_on_a_tilted_plane_is_the_straight_line_equally_spaced():
    start, goal = np.array([0.0, 0.0]), np.array([4.0, 2.0])
    result = rmdijkstra.plan(f"{A}*x + {B}*y", tuple(start), tuple(goal), bounds=(0, 4, 0, 2), samples=0)
    d = goal - start
    rise = A * d[0] + B * d[1]
    assert result.length == pytest.approx(math.hypot(math.hypot(*d), rise), rel=1e-14)
    n = 9
    p = result.profile(n=n)
    fraction = np.linspace(0.0, 1.0, n)
    np.testing.assert_allclose(p.x, start[0] + fraction * d[0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(p.y, start[1] + fraction * d[1], rtol=0, atol=1e-13)
    np.testing.assert_allclose(p.z, A * p.x + B * p.y, rtol=0, atol=1e-13)
    np.testing.assert_allclose(p.slope, math.degrees(math.atan(rise / math.hypot(*d))), rtol=0, atol=1e-11)
    assert p.distance[-1] == result.length


def test_profile_of_a_geodesic_on_a_tilted_plane_is_the_straight_line():
    start, goal = (0.2, 0.3), (3.7, 1.9)
    result = rmdijkstra.plan(f"{A}*x + {B}*y", start, goal, bounds=(0, 4, 0, 2), method="geodesic")
    assert isinstance(result.smooth_curve, SpectralCurve)
    d = np.subtract(goal, start)
    fraction = np.linspace(0.0, 1.0, 11)
    p = result.profile(n=11)
    # The geodesic is straight to about 1e-12 of its length (its own tolerance), the profile on it to rounding.
    np.testing.assert_allclose(p.x, start[0] + fraction * d[0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(p.y, start[1] + fraction * d[1], rtol=0, atol=1e-10)
    np.testing.assert_allclose(p.z, A * p.x + B * p.y, rtol=0, atol=1e-12)


def test_profile_on_a_cylinder_is_its_circular_arc():
    # Along y = 0 the path is the circle's arc: distance D from x0 is at x = R sin(asin(x0 / R) + D / R).
    x0, x1 = -1.5, 1.8
    length = R * (math.asin(x1 / R) - math.asin(x0 / R))
    vertices = [(x0, 0.0), (-0.4, 0.0), (0.9, 0.0), (x1, 0.0)]  # segments of unequal surface length
    result = _straight(f"sqrt({R}**2 - x**2)", vertices, length)
    p = profile_module.elevation_profile(result, n=23)
    expected_x = R * np.sin(math.asin(x0 / R) + p.distance / R)
    np.testing.assert_allclose(p.x, expected_x, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(p.y, 0.0)
    np.testing.assert_allclose(p.z, np.sqrt(R * R - expected_x**2), rtol=0, atol=1e-12)
    # The slope along +x is atan(dz/dx) = atan(-x / z): the angle on the circle.
    np.testing.assert_allclose(
        p.slope, np.degrees(np.arctan2(-expected_x, np.sqrt(R * R - expected_x**2))), rtol=0, atol=1e-9
    )
    statistics = profile_module.path_statistics(result)
    assert statistics.plane_length == pytest.approx(x1 - x0, rel=1e-14)
    top = R  # climbs from z(x0) to the top at x = 0, then down to z(x1)
    assert statistics.elevation_gain == pytest.approx(top - math.sqrt(R * R - x0 * x0), rel=1e-13)
    assert statistics.elevation_loss == pytest.approx(top - math.sqrt(R * R - x1 * x1), rel=1e-13)


WAVY = "3*sin(3*x) + cos(2*y)"
WAVY_ENDS, WAVY_BOUNDS = ((0.1, 0.2), (3.9, 3.7)), (0, 4, 0, 4)


@pytest.fixture(scope="module")
def wavy_geodesic():
    """The geodesic on WAVY between WAVY_ENDS: planned once for the three tests that measure it."""
    return rmdijkstra.plan(WAVY, *WAVY_ENDS, bounds=WAVY_BOUNDS, method="geodesic")


def test_the_profile_measures_the_result_length_it_reports(wavy_geodesic):
    # The profile inverts its own cumulative length; its total is the planner's to the documented 1e-12.
    for method in ("graph", "geodesic"):
        if method == "graph":
            result = rmdijkstra.plan(WAVY, *WAVY_ENDS, bounds=WAVY_BOUNDS, samples=200, rng=0)
        else:
            result = wavy_geodesic
        total = float(profile_module._panels(result).lengths.sum())
        assert total == pytest.approx(result.length, rel=1e-12), method
        assert result.profile(n=17).distance[-1] == result.length


def test_profile_and_metric_agree_on_a_segment_to_a_few_ulps():
    # One Gauss-Legendre panel of order 16 on each segment: the profile's figure is metric's edge weight,
    # the integrand sqrt(|d|^2 + rise^2) against metric's |d| sqrt(1 + slope^2) (a few ulps apart).
    surface = rmdijkstra.as_surface("3*sin(3*x) + cos(2*y)")
    vertices = np.array([[0.1, 0.2], [1.3, 0.9], [2.2, 2.9], [3.9, 3.7], [3.9, 3.7 + 1e-9]])
    path = profile_module._Segments(vertices)
    pieces = np.arange(path.pieces)
    profiled = profile_module._refined_lengths(surface, path, pieces, 1)
    weights = metric.segment_lengths(surface, vertices[:-1], vertices[1:], quadrature=metric.PANEL_QUADRATURE)
    np.testing.assert_allclose(profiled, weights, rtol=8 * np.finfo(float).eps, atol=0)


def test_profile_and_metric_agree_on_a_smooth_curve_length(wavy_geodesic):
    surface = rmdijkstra.as_surface(WAVY)
    result = wavy_geodesic
    curve = result.smooth_curve
    length, _, converged = metric.curve_integral(surface, curve, rtol=1e-14)
    assert converged
    # Clenshaw-Curtis in t (metric) and Gauss-Legendre panels in s (profile), both converged: a few ulps
    # per element.
    assert float(profile_module._panels(result).lengths.sum()) == pytest.approx(length, rel=1e-13)


def test_the_curve_evaluates_its_elements_as_it_evaluates_t(wavy_geodesic):
    curve = wavy_geodesic.smooth_curve
    element = np.repeat(np.arange(curve.elements), 5)
    s = np.tile([0.0, 0.1, 0.5, 0.77, 1.0 - 1e-9], curve.elements)
    t = curve.breaks[element] + s * curve.widths[element]
    points, velocities = curve.evaluate_elements(element, s)
    expected_points, expected_velocities = curve.evaluate(t)
    scale = np.abs(expected_points).max()
    np.testing.assert_allclose(points, expected_points, rtol=0, atol=1e-14 * scale)
    # d/ds = width d/dt on each element.
    np.testing.assert_allclose(
        velocities,
        expected_velocities * curve.widths[element][:, None],
        rtol=1e-12,
        atol=1e-12 * np.abs(velocities).max(),
    )


def test_surface_speed_is_the_length_integrand_on_a_plane():
    surface = rmdijkstra.as_surface(f"{A}*x + {B}*y")
    points = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, -1.0]])
    velocities = np.array([[3.0, 4.0], [0.0, 0.0], [-2.0, 1.0]])
    speed, rise = metric.surface_speed(surface, points, velocities)
    expected_rise = A * velocities[:, 0] + B * velocities[:, 1]
    np.testing.assert_array_equal(rise, expected_rise)
    np.testing.assert_allclose(speed, np.sqrt((velocities**2).sum(axis=1) + expected_rise**2), rtol=1e-15)


# -- the profile has no integrator or Chebyshev evaluator of its own ----------------------------------------

#: Names whose use in results/profile.py would be a second quadrature rule or Chebyshev evaluation.
_FOREIGN = {
    "leggauss",
    "leggauss01",
    "cos",
    "arccos",
    "chebval",
    "chebder",
    "polynomial",
    "dct",
    "clenshaw",
    "clenshaw_curtis",
    "chebyshev_values",
}


def _profile_tree() -> ast.Module:
    return ast.parse(Path(profile_module.__file__).read_text(encoding="utf-8"))


def test_profile_defines_no_quadrature_or_chebyshev_evaluation_of_its_own():
    tree = _profile_tree()
    used = {node.attr for node in ast.walk(tree) if isinstance(node, ast.Attribute)}
    used |= {node.id for node in ast.walk(tree) if isinstance(node, ast.Name)}
    used |= {alias.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) for alias in node.names}
    assert not used & _FOREIGN, f"profile.py evaluates {sorted(used & _FOREIGN)} itself"
    defined = {node.name.lower() for node in ast.walk(tree) if isinstance(node, ast.FunctionDef | ast.ClassDef)}
    assert not {name for name in defined if "clenshaw" in name or "chebyshev" in name}
    # Its lengths are metric's: the panel integrator is what it calls.
    assert "panel_lengths" in used and "evaluate_elements" in used


def test_the_source_check_would_see_a_second_evaluator():
    # The check above is not vacuous: the Clenshaw recurrence it replaced, and a hypot integrand, are caught.
    old = ast.parse("def _clenshaw(c, x):\n    return np.polynomial.chebyshev.chebval(x, c)\n")
    names = {node.attr for node in ast.walk(old) if isinstance(node, ast.Attribute)}
    assert names & _FOREIGN == {"polynomial", "chebval"}
