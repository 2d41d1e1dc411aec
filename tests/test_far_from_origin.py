"""The geodesic's refinement at UTM-sized coordinates: as converged as the same terrain at the origin.

Far from the origin a point can only be placed to eps |x|, and the refinement stops splitting where finer
elements would only chase that rounding. The first cap it set on the elements' tails came from a rule
(a length's error is about the square of the tails) that a DEM's bicubic spline does not follow: on
matplotlib's jacksboro DEM at its UTM coordinates a 5.8 km route stopped unconverged at 51 elements
(estimate 1.7e-10 above rtol 1e-10) where the same raster at the origin converged at 91. Tails are now
tightened past that cap while the comparison still measures more than rounding.
"""

from __future__ import annotations

import numpy as np
import pytest

import rmdijkstra

# The jacksboro DEM's first cell centre in UTM zone 16N (where bench_cli.py writes it), and its cells (m).
WEST, SOUTH = 730_976.4344422697, 4_036_601.2504972913
CELL_X, CELL_Y = 74.42995294148568, 92.46546647651121


@pytest.fixture(scope="module")
def jacksboro_cells():
    """(heights (rows, columns), x offsets, y offsets): matplotlib's jacksboro DEM, south row first, as a
    GeoTIFF of it reads (float32 heights)."""
    cbook = pytest.importorskip("matplotlib.cbook")
    data = np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False))
    z = data["elevation"][::-1].astype(np.float32).astype(float)  # its first row is the north edge
    return z, CELL_X * np.arange(z.shape[1]), CELL_Y * np.arange(z.shape[0])


def _route(z, x, y, origin):
    surface = rmdijkstra.RasterSurface(z, x=x + origin[0], y=y + origin[1])
    start = (x[120] + origin[0], y[102] + origin[1])
    goal = (x[180] + origin[0], y[138] + origin[1])
    return rmdijkstra.plan(surface, start, goal, method="geodesic")


def test_a_dem_route_at_utm_coordinates_converges_as_it_does_at_the_origin(jacksboro_cells):
    far = _route(*jacksboro_cells, (WEST, SOUTH))
    near = _route(*jacksboro_cells, (0.0, 0.0))
    assert near.diagnostics["converged"] and near.error_estimate <= 1e-10
    assert far.diagnostics["converged"] and far.error_estimate <= 1e-10
    # One terrain, one geodesic: the two lengths agree within their estimates (and not by chance: a 5 km route).
    assert far.length > 5000.0
    assert abs(far.length - near.length) / near.length <= far.error_estimate + near.error_estimate
