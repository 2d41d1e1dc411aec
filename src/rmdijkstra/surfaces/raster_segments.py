"""Which segments cross a raster's blocked cells: exact, by the cells between their crossings of the grid lines.

:meth:`RasterSurface.blocked_segments <rmdijkstra.surfaces.raster.RasterSurface.blocked_segments>` and
``blocked_points`` ask these of the raster's grid (its ``x``, ``y``, ``near_blocked`` and ``blocked``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..numerics.piecewise import cut_segments

if TYPE_CHECKING:
    from .raster import _Grid

__all__ = ["blocked_segments"]


def blocked_segments(grid: _Grid, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(E,) bool: which segments ``a[e] -> b[e]`` pass through a blocked interpolation cell or leave the raster.

    Exact: a segment visits the cells between its successive crossings of the
    grid lines, so it is tested at the middle of each piece between them
    (one point per cell it crosses), and at its ends.
    """
    blocked = np.zeros(len(a), bool)
    near = np.flatnonzero(grid.near_blocked(a, b))  # the others cannot be: no blocked cell in their reach
    a, b = a[near], b[near]
    owner, points = _cell_pieces(grid, a, b)
    found = np.zeros(len(a), bool)
    np.logical_or.at(found, owner, grid.blocked(points[:, 0], points[:, 1]))
    blocked[near] = found | grid.blocked(a[:, 0], a[:, 1]) | grid.blocked(b[:, 0], b[:, 1])
    return blocked


def _cell_pieces(grid: _Grid, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The middle of each piece of the segments ``a[e] -> b[e]`` between their crossings of the grid lines:
    its segment (P,) and the point (P, 2), one per cell each segment crosses, in order along it."""
    segments = len(a)
    segment, t = cut_segments(a, b, (grid.x, grid.y))
    # Each segment's end closes its last piece: appended after its cuts, the order stays (segment, t).
    segment = np.concatenate([segment, np.arange(segments)])
    t = np.concatenate([t, np.ones(segments)])
    order = np.argsort(segment, kind="stable")
    segment, t = segment[order], t[order]
    same = segment[1:] == segment[:-1]
    middle = 0.5 * (t[1:] + t[:-1])[same]
    owner = segment[1:][same]
    return owner, a[owner] + middle[:, None] * (b[owner] - a[owner])
