"""Obstacles: polygons and rules, their exact segment tests, and the errors for bad ones."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon, box, mapping

import rmdijkstra
from rmdijkstra.errors import InvalidTypeError, InvalidValueError
from rmdijkstra.limits import as_obstacles

BOUNDS = (0.0, 10.0, 0.0, 10.0)


def box_blocks(a, b, x0, x1, y0, y1) -> bool:
    """Whether the segment a -> b meets the open box (x0, x1) x (y0, y1): Liang-Barsky clipping, by hand."""
    (ax, ay), (bx, by) = a, b
    t0, t1 = 0.0, 1.0
    for p, q in ((-(bx - ax), ax - x0), (bx - ax, x1 - ax), (-(by - ay), ay - y0), (by - ay, y1 - ay)):
        if p == 0:
            if q <= 0:
                return False  # parallel to this side and on or outside it
            continue
        t = q / p
        if p < 0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
    return t1 - t0 > 1e-12


def test_segments_against_a_box_and_a_disc_by_hand():
    obstacles = as_obstacles([Point(5, 5).buffer(1.0), box(1, 1, 2, 3)], BOUNDS)
    assert obstacles.count == 2 and obstacles.kind == "polygons"
    a = np.array([[0, 5], [0, 6], [0, 0], [1, 0], [1.5, 0], [2, 0], [5, 5], [0, 3]], float)
    b = np.array([[10, 5], [10, 6], [10, 0], [1, 5], [1.5, 5], [2, 5], [5, 5], [3, 3]], float)
    # Through the disc; along its top tangent; clear; along the box's sides; through it; a point in the
    # disc; along the box's top edge.
    np.testing.assert_array_equal(obstacles.blocks(a, b), [True, False, False, False, True, False, True, False])
    np.testing.assert_array_equal(obstacles.contains(np.array([5.0, 1.0, 1.5, 0.0]), np.array([5.0, 1.0, 2.0, 0.0])),
                                  [True, False, True, False])  # the box's corner is free


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1, 11), min_size=4, max_size=4), st.floats(1, 4), st.floats(5, 9), st.floats(1, 4),
       st.floats(5, 9))
def test_a_box_blocks_exactly_the_segments_that_meet_its_interior(ends, x0, x1, y0, y1):
    a, b = np.array([ends[:2]]), np.array([ends[2:]])
    obstacles = as_obstacles(box(x0, y0, x1, y1), BOUNDS)
    assert obstacles.blocks(a, b)[0] == box_blocks(a[0], b[0], x0, x1, y0, y1)
    assert obstacles.blocks(b, a)[0] == obstacles.blocks(a, b)[0]  # either way along it


def test_geojson_features_and_geo_interface_are_read():
    square = box(3, 3, 4, 4)
    collection = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": mapping(square)},
        {"type": "Feature", "properties": {}, "geometry": mapping(Point(8, 8).buffer(0.5))}]}

    class Interfaced:
        __geo_interface__ = mapping(square)

    assert as_obstacles(collection, BOUNDS).count == 2
    assert as_obstacles(Interfaced(), BOUNDS).count == 1
    overlapping = as_obstacles([box(0, 0, 2, 2), box(1, 1, 3, 3)], BOUNDS)
    assert overlapping.count == 1  # one obstacle, their union


def test_a_rule_checks_segments_at_points_along_them():
    disc = as_obstacles(lambda x, y: (x - 5) ** 2 + (y - 5) ** 2 < 1, BOUNDS)
    a, b = np.array([[0, 5], [0, 6.001], [5, 5]], float), np.array([[10, 5], [10, 6.001], [5, 5]], float)
    np.testing.assert_array_equal(disc.blocks(a, b), [True, False, True])
    assert disc.count is None and "rule" in repr(disc)


def test_an_invalid_polygon_is_repaired_with_a_warning():
    bow_tie = Polygon([(0, 0), (2, 2), (2, 0), (0, 2)])
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="make_valid"):
        repaired = as_obstacles(bow_tie, BOUNDS)
    np.testing.assert_array_equal(repaired.contains(np.array([1.7, 0.3, 1.0]), np.array([1.0, 1.0, 0.3])),
                                  [True, True, False])  # both triangles of the bow tie, not between them


@pytest.mark.parametrize("value, error, match", [
    ([], InvalidValueError, "empty sequence"),
    (Point(1, 1), InvalidValueError, "no area: buffer"),
    (LineString([(0, 0), (1, 1)]), InvalidValueError, "no area"),
    (42, InvalidTypeError, "shapely polygons, GeoJSON-like"),
    ({"type": "Polygon", "coordinates": "nonsense"}, InvalidValueError, "not a GeoJSON geometry"),
    (lambda x, y: x, InvalidValueError, r"bool array of the points' shape"),
    (lambda x, y: np.zeros(3, bool), InvalidValueError, "shape"),
    (lambda x: x > 0, InvalidValueError, r"obstacles\(x, y\) raised TypeError"),
])
def test_bad_obstacles_name_the_parameter(value, error, match):
    with pytest.raises(error, match=match):
        as_obstacles(value, BOUNDS)


def test_obstacles_outside_the_bounds_warn():
    with pytest.warns(rmdijkstra.RMDijkstraWarning, match="entirely outside the bounds"):
        as_obstacles(box(20, 20, 21, 21), BOUNDS)
