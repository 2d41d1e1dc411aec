"""A geographic raster's cuts: where a plane path crosses its meridians and parallels (curves in the plane).

:class:`~rmdijkstra.surfaces.raster._ComposedGrid` cuts a polyline or a curve's elements there, and at its
plane grid's lines, so that every piece is analytic. ``grid`` below is that composed grid: its
``breaklines()``, its ``inverse`` projection and its ``source`` (the raster's own lon/lat grid).
"""

from __future__ import annotations

from typing import cast

import numpy as np

from ..numerics.piecewise import BRACKET_POINTS_PER_DEGREE, SAME_CUT, crossings, cut_segments, element_crossings
from ..numerics.quadrature import chebyshev_points

__all__ = ["curve_meridian_cuts", "split_on_meridians"]

# Newton steps that place a segment's crossing of a meridian or parallel of the raster (from its crossing of
# the straight line between its ends' lon/lat: off by the projection's curvature over a cell, ~1e-7 of it).
_CROSSING_NEWTON_STEPS = 3


def _sorted(lines) -> tuple[np.ndarray, np.ndarray]:
    return cast("tuple[np.ndarray, np.ndarray]", tuple(np.sort(np.asarray(v, dtype=float)) for v in lines))


def split_on_meridians(grid, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The polyline cut where it crosses the plane grid's lines and the raster's own breaklines, meridians
    and parallels (curves in the plane): every piece is then analytic, the bilinear interpolant's kinks
    and the spline's knots at its ends.

    Returns ``(points (M, 2), owner (M - 1,))`` as :func:`rmdijkstra.numerics.piecewise.split_polyline` does.
    """
    a, b = vertices[:-1], vertices[1:]
    owner, t = cut_segments(a, b, _sorted(grid.breaklines()))
    lon_a, lat_a = grid.inverse(a[:, 0], a[:, 1])
    lon_b, lat_b = grid.inverse(b[:, 0], b[:, 1])
    lon_lines, lat_lines = _sorted(grid.source.breaklines())
    owners, ts = [owner], [t]
    for lines, start, end, which in ((lon_lines, lon_a, lon_b, 0), (lat_lines, lat_a, lat_b, 1)):
        run, fraction, value = crossings(lines, start, end)
        for _ in range(_CROSSING_NEWTON_STEPS):  # the line is nearly straight across a segment: Newton
            point = a[run] + fraction[:, None] * (b[run] - a[run])
            maps = grid.inverse.evaluate(point[:, 0], point[:, 1], 1)
            along = maps[1, 0][which] * (b[run, 0] - a[run, 0]) + maps[0, 1][which] * (b[run, 1] - a[run, 1])
            with np.errstate(divide="ignore", invalid="ignore"):
                step = np.where(along != 0.0, (maps[0, 0][which] - value) / along, 0.0)
            fraction = np.clip(fraction - step, 0.0, 1.0)
        owners.append(run)
        ts.append(fraction)
    owner, t = np.concatenate(owners), np.concatenate(ts)
    order = np.lexsort((t, owner))
    owner, t = owner[order], t[order]
    # Two cuts at one place (a segment through a node): one, not a piece of length zero.
    distinct = np.r_[True, (owner[1:] != owner[:-1]) | (t[1:] - t[:-1] > SAME_CUT)]
    owner, t = owner[distinct], t[distinct]
    points = a[owner] + t[:, None] * (b[owner] - a[owner])
    return np.vstack([points, vertices[-1:]]), owner


def curve_meridian_cuts(grid, curve) -> tuple[np.ndarray, np.ndarray]:
    """Where a SpectralCurve's elements cross the plane grid's lines and the raster's meridians and parallels:
    element (C,) and local parameter (C,). Bracketed between the element's points (as
    :func:`rmdijkstra.numerics.piecewise.element_crossings` does), placed by Newton's method on lon or lat along it."""
    element, position = element_crossings(curve, _sorted(grid.breaklines()))[:2]
    elements, positions = [element], [position]
    K, N = curve.elements, BRACKET_POINTS_PER_DEGREE * curve.degree
    points = curve.quadrature(N)[0].reshape(-1, 2)  # (K (N + 1), 2), t increasing within each element
    lon, lat = (v.reshape(K, N + 1) for v in grid.inverse(points[:, 0], points[:, 1]))
    nodes = chebyshev_points(N)
    for which, values, lines in (
        (0, lon, _sorted(grid.source.breaklines())[0]),
        (1, lat, _sorted(grid.source.breaklines())[1]),
    ):
        run, fraction, value = crossings(lines, values[:, :-1].ravel(), values[:, 1:].ravel())
        element, j = run // N, run % N
        left, right = nodes[j], nodes[j + 1]
        s = left + fraction * (right - left)
        for _ in range(_CROSSING_NEWTON_STEPS):
            t = np.clip(curve.breaks[element] + s * curve.widths[element], 0.0, 1.0)
            where, velocity = curve.evaluate(t)
            maps = grid.inverse.evaluate(where[:, 0], where[:, 1], 1)
            slope = (maps[1, 0][which] * velocity[:, 0] + maps[0, 1][which] * velocity[:, 1]) * curve.widths[element]
            with np.errstate(divide="ignore", invalid="ignore"):
                step = np.where(slope != 0.0, (maps[0, 0][which] - value) / slope, 0.0)
            s = np.clip(s - step, left, right)
        elements.append(element)
        positions.append(s)
    return np.concatenate(elements), np.concatenate(positions)
