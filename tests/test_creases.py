"""The geodesic on bilinear rasters: element ends held on the creases, checked against closed forms."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rmdijkstra
from rmdijkstra import RasterSurface
from rmdijkstra.geodesic.creases import follow_creases
from rmdijkstra.geodesic.curves import SpectralCurve, element_points
from rmdijkstra.piecewise import creases, element_crossings

CELL = 10.0


def accordion(slope: float, columns: int = 13, rows: int = 12, offset: float = 0.0) -> RasterSurface:
    """A sheet folded along every column of cell centres, each face at ``slope``: bilinear is it exactly.

    Every face has the metric (1 + slope^2) dx^2 + dy^2, so the surface unfolds
    onto a plane: the geodesic is the straight line, of length
    sqrt((1 + slope^2) dx^2 + dy^2), crossing a crease at every column.
    """
    x = offset + CELL * np.arange(columns)
    y = offset + CELL * np.arange(rows)
    folds = np.where(np.arange(columns) % 2 == 0, 0.0, slope * CELL)
    return RasterSurface(np.tile(folds, (rows, 1)), x=x, y=y, interpolation="linear")


def unfolded_length(slope, a, b) -> float:
    return float(np.sqrt((1 + slope**2) * (b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2))


@pytest.mark.parametrize(
    "slope, offset",
    [pytest.param(1.0, 0.0, marks=pytest.mark.slow), pytest.param(2.0, 0.0, marks=pytest.mark.slow), (1.0, 5e5)],
)
def test_the_geodesic_on_an_accordion_is_its_unfolded_straight_line(slope, offset):
    dem = accordion(slope, offset=offset)
    a, b = np.array([3.0, 4.0]) + offset, np.array([113.0, 98.0]) + offset
    result = rmdijkstra.plan(dem, a, b, method="geodesic")
    exact = unfolded_length(slope, a, b)
    assert result.diagnostics["converged"], result.diagnostics["reason"]
    # The estimate bounds the error (far from the origin it is the coordinates' rounding: 4e-12 at 5e5 m).
    error = abs(result.length - exact) / exact
    assert error <= 1.5 * result.error_estimate + 8 * np.finfo(float).eps, (error, result.error_estimate)
    assert result.error_estimate < (1e-11 if offset else 1e-13)
    # Straight in the plane: the path's points lie on the segment from a to b.
    d = (b - a) / np.hypot(*(b - a))
    off_line = (result.vertices - a) @ np.array([-d[1], d[0]])
    assert np.abs(off_line).max() < 1e-6 * CELL


@pytest.mark.slow
def test_the_geodesic_agrees_with_the_lattice_on_an_accordion_and_is_shorter():
    dem = accordion(1.5)
    a, b = (5.0, 7.0), (115.0, 101.0)
    geodesic = rmdijkstra.plan(dem, a, b, method="geodesic")
    lattice = rmdijkstra.plan(dem, a, b, graph="lattice")
    assert geodesic.length <= lattice.length
    assert lattice.length == pytest.approx(geodesic.length, rel=2e-2)


def test_bilinear_lengths_lie_between_the_bicubic_and_the_lattice_on_one_peak():
    s = rmdijkstra.scenario("one-peak")
    x = np.linspace(-0.5, 10.5, 61)
    X, Y = np.meshgrid(x, x)
    z = s.surface.height(X, Y)
    linear = rmdijkstra.plan(RasterSurface(z, x=x, y=x, interpolation="linear"), s.start, s.goal, method="geodesic")
    lattice = rmdijkstra.plan(RasterSurface(z, x=x, y=x, interpolation="linear"), s.start, s.goal, graph="lattice")
    # Chords of a peak's cells cut under it, so the bilinear surface's geodesic is longer than the smooth one
    # by the interpolant's error (9e-5 at 61 cells), and no longer than any path the lattice found on it.
    assert linear.length <= lattice.length
    assert linear.length == pytest.approx(s.plan("geodesic").length, rel=2e-4)


def rough_hills(seed: int) -> RasterSurface:
    """A 41 x 41 bilinear raster of 8 hills, 5-40 m high over 400 m, with 0.5 m of noise per cell."""
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 400.0, 41)
    X, Y = np.meshgrid(x, x)
    z = sum(
        rng.uniform(5, 40)
        * np.exp(-((X - rng.uniform(0, 400)) ** 2 + (Y - rng.uniform(0, 400)) ** 2) / (2 * rng.uniform(20, 80) ** 2))
        for _ in range(8)
    )
    return RasterSurface(z + rng.normal(0.0, 0.5, z.shape), x=x, y=x, interpolation="linear")


@pytest.mark.slow
def test_the_geodesic_on_rough_bilinear_terrain_is_the_same_from_other_starts():
    from rmdijkstra.geodesic.refine import first_curve, refine

    dem = rough_hills(1)
    found = rmdijkstra.plan(dem, (15.0, 22.0), (385.0, 371.0), method="geodesic")
    # Before a split element's breaks kept their shares of its run, Newton never settled here (the length
    # had, to 1e-15): 724 solves, 12.6 s, and a curve 2.8e-5 too long.
    assert found.diagnostics["converged"], found.diagnostics["reason"]
    assert found.length < rmdijkstra.plan(dem, (15.0, 22.0), (385.0, 371.0), graph="lattice").length
    t = np.linspace(0.0, 1.0, 200)
    points = found.smooth_curve(t)
    tangent = np.gradient(points, axis=0)
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]]) / np.hypot(*tangent.T)[:, None]
    for shift in (-3.0, 3.0):  # metres sideways, the middle most: a start crossing other cells
        again = refine(dem, first_curve(points + shift * np.sin(np.pi * t)[:, None] * normal), bounds=dem.bounds)
        assert again.converged
        assert again.length == pytest.approx(found.length, rel=max(found.error_estimate, again.error_estimate, 1e-13))


# -- holding breaks on the creases --------------------------------------------------------------------------

LINES = (np.arange(1.0, 10.0), np.arange(1.0, 8.0))


def straight(a, b, elements=2, degree=6) -> SpectralCurve:
    t = element_points(np.linspace(0.0, 1.0, elements + 1), degree)
    return SpectralCurve(np.linspace(0.0, 1.0, elements + 1), np.asarray(a) + t[:, None] * (np.subtract(b, a)), degree)


def test_every_crossing_becomes_a_break_held_exactly_on_its_line():
    curve = follow_creases(straight((0.3, 0.45), (9.6, 7.2)), LINES)
    p = curve.degree
    ends = curve.nodes[p * np.arange(curve.elements + 1)]
    held = curve.pinned
    # 9 vertical and 7 horizontal lines crossed, each at its own break, on the line exactly.
    assert held[:, 0].sum() == 9 and held[:, 1].sum() == 7
    assert np.array_equal(ends[held[:, 0], 0], LINES[0]) and np.array_equal(ends[held[:, 1], 1], LINES[1])
    # No element crosses a line inside: each lies in one cell.
    _element, s, _, _ = element_crossings(curve, LINES, 1e-12)
    assert np.all((s < 1e-9) | (s > 1 - 1e-9))


def test_a_curve_already_held_on_its_crossings_is_returned_as_it_is():
    curve = follow_creases(straight((0.3, 0.45), (9.6, 7.2)), LINES)
    assert follow_creases(curve, LINES) is curve


def test_held_breaks_survive_splits_and_a_higher_degree():
    curve = follow_creases(straight((0.3, 0.45), (9.6, 7.2)), LINES)
    split = curve.split(np.ones(curve.elements, bool))
    raised = curve.resampled(9)
    for changed in (split, raised):
        p = changed.degree
        ends = changed.nodes[p * np.arange(changed.elements + 1)]
        held = changed.pinned
        assert held.sum() == curve.pinned.sum()
        assert np.array_equal(ends[held[:, 0], 0], LINES[0]) and np.array_equal(ends[held[:, 1], 1], LINES[1])


def test_a_break_that_only_touches_its_line_is_freed():
    # Held on x = 5, but both neighbouring elements lie left of it: a touch, not a crossing.
    t = element_points(np.array([0.0, 0.5, 1.0]), 4)
    nodes = np.column_stack([4.2 + 0.8 * np.sin(np.pi * t), 0.5 + 0.5 * t])
    pins = np.array([[np.nan, np.nan], [5.0, np.nan], [np.nan, np.nan]])
    curve = SpectralCurve(np.array([0.0, 0.5, 1.0]), nodes, 4, pins)
    followed = follow_creases(curve, (np.array([5.0]), np.array([])))
    assert not followed.pinned.any()


@settings(max_examples=40, deadline=None)
@given(st.floats(0.05, 9.95), st.floats(0.05, 7.95), st.floats(0.05, 9.95), st.floats(0.05, 7.95), st.floats(-0.4, 0.4))
def test_following_the_creases_keeps_the_curve_and_puts_each_element_in_one_cell(x0, y0, x1, y1, bend):
    t = element_points(np.array([0.0, 0.5, 1.0]), 8)
    a, b = np.array([x0, y0]), np.array([x1, y1])
    normal = np.array([-(b - a)[1], (b - a)[0]])
    nodes = a + t[:, None] * (b - a) + bend * np.sin(np.pi * t)[:, None] * normal
    nodes = np.clip(nodes, [0.01, 0.01], [9.99, 7.99])
    curve = SpectralCurve(np.array([0.0, 0.5, 1.0]), nodes, 8)
    followed = follow_creases(curve, LINES)
    # The same curve: its points are where they were (cut, not moved).
    probe = np.linspace(0.0, 1.0, 33)
    dense = curve(np.linspace(0.0, 1.0, 2001))
    gap = np.min(np.hypot(*(followed(probe)[:, None, :] - dense[None, :, :]).transpose(2, 0, 1)), axis=1)
    assert gap.max() < 1e-2
    _element, s, _, _ = element_crossings(followed, LINES, 1e-12 * 10.0)
    assert np.all((s < 1e-9) | (s > 1 - 1e-9))


def test_only_bilinear_rasters_have_creases():
    x = np.arange(5.0)
    z = np.add.outer(x, x) ** 2
    assert creases(RasterSurface(z, x=x, y=x, interpolation="linear")) is not None
    assert creases(RasterSurface(z, x=x, y=x)) is None
    assert RasterSurface(z, x=x, y=x).smooth_twin is None
    twin = RasterSurface(z, x=x, y=x, interpolation="linear").smooth_twin
    assert twin.interpolation == "cubic" and float(twin.height(1.5, 2.5)) == pytest.approx(16.0, rel=1e-12)


# -- the command line ----------------------------------------------------------------------------------------

from test_cli import run_json  # noqa: E402


@pytest.mark.slow
def test_cli_plans_the_geodesic_on_a_bilinear_dem(run, tmp_path):
    dem = accordion(1.0)
    path = tmp_path / "accordion.npz"
    np.savez(path, elevation=dem.elevation, x=dem.x, y=dem.y)
    found = run_json(
        run,
        [
            "plan",
            "--dem",
            str(path),
            "--interpolation",
            "linear",
            "--method",
            "geodesic",
            "--start",
            "3,4",
            "--goal",
            "113,98",
            "--json",
        ],
    )
    assert found["length"] == pytest.approx(unfolded_length(1.0, (3, 4), (113, 98)), rel=1e-13)
    assert found["diagnostics"]["converged"]
