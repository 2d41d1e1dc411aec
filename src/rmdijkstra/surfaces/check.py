"""Checks of a surface against itself, made once when a planner is built.

- :func:`check_gradient`: a user's gradient against central differences of
  its own height, at a few deterministic points inside the bounds.
- :func:`singular_nodes`: which nodes of a lattice are isolated singular
  points of the surface (a non-finite height or gradient), to be dropped.
"""

from __future__ import annotations

import numpy as np

from ..errors import SurfaceError
from .expression import ExpressionSurface
from .function import _STENCIL, _STENCIL_DENOMINATOR, RELATIVE_STEP, FunctionSurface
from .gaussian import GaussianPeaks
from .protocol import Surface, evaluate_gradient, evaluate_height
from .raster import RasterSurface

__all__ = [
    "CHECK_POINTS",
    "SMOOTH_AGREEMENT",
    "GRADIENT_TOLERANCE",
    "check_points",
    "needs_gradient_check",
    "check_gradient",
    "singular_nodes",
]

#: Points at which a user's gradient is compared with its height.
CHECK_POINTS = 8

# The R2 low-discrepancy sequence (Roberts 2018): frac(1/2 + i (1/g, 1/g^2)) with g the plastic
# number, the real root of g^3 = g + 1. Deterministic, unscrambled and irrational, so that no
# point lands on the round-number lines (x = 5 on [0, 10], y = x) where users put kinks.
_PLASTIC = 1.32471795724474602596
_R2_OFFSET = 0.5

# The points keep this fraction of the extent from each side of the bounds, where surfaces may
# end in a singularity (sqrt(x) on x >= 0) that is no fault of the gradient.
_EDGE_MARGIN = 0.05

#: Difference estimates of the slope that differ by more than this (relative to 1 + |slope|) mean
#: the surface is not smooth at the point (a kink, a cliff, features finer than the step): it is
#: skipped. The estimates are sixth-order: central with steps h and 2 h, and one-sided forward and
#: backward with step h (the central pair alone cannot see a kink on the point itself, where both
#: give the mean of the two slopes). On a smooth surface with features down to 1/100 of the extent
#: they agree to about 1e-8 (truncation (h k)^6 / 7 of the one-sided ones at h k = 0.063) plus their
#: rounding (about 28 eps |x| / h: 3e-8 at a UTM northing on a 1 km workspace).
SMOOTH_AGREEMENT = 1e-6

#: A user's gradient that differs from the central estimate by more than this (relative to
#: 1 + |slope|) at a smooth point is wrong: a hundred times what the estimates' spread allows there,
#: and far below any error that matters (zero, a flipped sign, a wrong factor, swapped parts).
GRADIENT_TOLERANCE = 1e-4

# Every estimate reads the height at p + j h along the axis, j = -6..6: one row of 13 values.
_REACH = 6
_ROW = np.arange(-_REACH, _REACH + 1)
# Weights of the row (index j + 6) for each estimate, all over h: sixth-order central with step h
# (45, -9, 1 over 60), central with step 2 h (the same over 120), forward one-sided
# (-49/20, 6, -15/2, 20/3, -15/4, 6/5, -1/6) and backward one-sided (its mirror, negated).
_CENTRAL = np.array([weight for _, weight in _STENCIL]) / _STENCIL_DENOMINATOR  # FunctionSurface's own stencil
_ONE_SIDED = np.array([-49 / 20, 6.0, -15 / 2, 20 / 3, -15 / 4, 6 / 5, -1 / 6])
_ESTIMATES = np.zeros((4, len(_ROW)))
_ESTIMATES[0, _REACH + np.array([1, 2, 3])] = _CENTRAL
_ESTIMATES[0, _REACH - np.array([1, 2, 3])] = -_CENTRAL
_ESTIMATES[1, _REACH + np.array([2, 4, 6])] = _CENTRAL / 2
_ESTIMATES[1, _REACH - np.array([2, 4, 6])] = -_CENTRAL / 2
_ESTIMATES[2, _REACH:] = _ONE_SIDED
_ESTIMATES[3, _REACH::-1] = -_ONE_SIDED


def check_points(bounds, count: int = CHECK_POINTS) -> np.ndarray:
    """``count`` deterministic, evenly spread points inside ``bounds``, away from its sides.

    Parameters
    ----------
    bounds : (xmin, xmax, ymin, ymax)
    count : int

    Returns
    -------
    points : (count, 2) float
        The R2 sequence, mapped into the bounds less a margin of 5 % of each side.
    """
    xmin, xmax, ymin, ymax = bounds
    alpha = np.array([1.0 / _PLASTIC, 1.0 / _PLASTIC**2])
    unit = (_R2_OFFSET + np.arange(1, count + 1)[:, None] * alpha) % 1.0
    unit = _EDGE_MARGIN + (1.0 - 2.0 * _EDGE_MARGIN) * unit
    low, span = np.array([xmin, ymin]), np.array([xmax - xmin, ymax - ymin])
    return low + unit * span


def needs_gradient_check(surface: Surface) -> bool:
    """Whether ``surface``'s gradient is the user's: not rmdijkstra's analytic ones, nor differences of the height."""
    if isinstance(surface, (GaussianPeaks, ExpressionSurface, RasterSurface)):
        return False
    if isinstance(surface, FunctionSurface):
        return surface.has_gradient
    return True


def _differences(surface: Surface, points: np.ndarray, step: float) -> np.ndarray:
    """Four sixth-order difference estimates of the slope at ``points``, from one height call.

    Returns
    -------
    slopes : (n, 2, 4) float
        ``slopes[p, axis, e]``: d/dx (axis 0) or d/dy (axis 1) at point p by estimate e (central
        with step h, central with step 2 h, forward, backward); nan or inf where the height is
        not finite on the stencil.
    """
    n = len(points)
    base = points[:, :, None]  # (n, 2, 1): the coordinate along each axis
    h = (base + step) - base  # the step represented in floating point at each point and axis
    along = base + _ROW * h  # (n, 2, 13)
    x = np.broadcast_to(points[:, 0, None, None], (n, 2, len(_ROW))).copy()
    y = np.broadcast_to(points[:, 1, None, None], (n, 2, len(_ROW))).copy()
    x[:, 0], y[:, 1] = along[:, 0], along[:, 1]
    with np.errstate(all="ignore"):
        z = evaluate_height(surface, x.ravel(), y.ravel(), finite=False).reshape(x.shape)
        return (z @ _ESTIMATES.T) / h


def check_gradient(surface: Surface, bounds, count: int = CHECK_POINTS) -> None:
    """Compare a user's gradient with central differences of its height at ``count`` points inside ``bounds``.

    At each of :func:`check_points`, the height is differenced with two steps,
    ``h = RELATIVE_STEP * extent`` and ``2 h`` (central), and one-sided both
    ways. Where the estimates disagree (beyond :data:`SMOOTH_AGREEMENT`), the
    surface is not smooth there (a kink, a cliff, features finer than h) and the
    point is skipped; so are
    points where the height or the gradient is not finite (those are checked
    where they are used). Elsewhere the gradient must match the estimate to
    :data:`GRADIENT_TOLERANCE`. rmdijkstra's own surfaces (exact gradients) and
    a FunctionSurface without a gradient (whose gradient is these differences)
    are not checked.

    Parameters
    ----------
    surface : Surface
    bounds : (xmin, xmax, ymin, ymax)
        The workspace.
    count : int
        Number of points.

    Raises
    ------
    SurfaceError
        Naming the point, the gradient given and the difference estimate, at the
        point where they differ most; or where height or gradient return the
        wrong shape.
    """
    if not needs_gradient_check(surface):
        return
    points = check_points(bounds, count)
    xmin, xmax, ymin, ymax = bounds
    slopes = _differences(surface, points, RELATIVE_STEP * max(xmax - xmin, ymax - ymin))
    with np.errstate(all="ignore"):
        gx, gy = evaluate_gradient(surface, points[:, 0].copy(), points[:, 1].copy(), finite=False)
        given = np.column_stack([gx, gy])
        fine = slopes[..., 0]
        size = 1.0 + np.max(np.abs(fine), axis=1)
        finite = np.all(np.isfinite(given) & np.isfinite(slopes).all(axis=-1), axis=1)
        spread = np.ptp(slopes, axis=-1).max(axis=1)
        smooth = finite & (spread <= SMOOTH_AGREEMENT * size)
        mismatch = np.where(smooth, np.max(np.abs(given - fine), axis=1) / size, 0.0)
    worst = int(np.argmax(mismatch))
    if mismatch[worst] > GRADIENT_TOLERANCE:
        (x, y), (ux, uy), (dx, dy) = points[worst], given[worst], fine[worst]
        raise SurfaceError(
            f"surface gradient(x, y) does not match its height(x, y) at (x, y) = ({x:.6g}, {y:.6g}): it returned "
            f"({ux:.6g}, {uy:.6g}), central differences of the height give ({dx:.6g}, {dy:.6g}); check the "
            "gradient's sign, its scale and its order (dz/dx, dz/dy), or leave it out to use differences"
        )


# A singular node's neighbourhood is probed this fraction of a lattice spacing away, on the four diagonals.
_PROBE_FRACTION = 1e-3
_DIAGONALS = np.array([(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)])

# A grid node's eight neighbours, as (row, column) steps.
_NEIGHBOURS = [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx]


def _values(surface: Surface, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, ...]:
    """Height and gradient at the points, non-finite values kept (shapes checked): three (m,) arrays."""
    with np.errstate(all="ignore"):
        z = evaluate_height(surface, x, y, finite=False)
        gx, gy = evaluate_gradient(surface, x, y, finite=False)
    return z, gx, gy


def _not_finite(values: tuple[np.ndarray, ...], index: int) -> str:
    """What is not finite at point ``index``, as the checks of the surface's output word it."""
    for what, value in zip(("height(x, y)", "gradient(x, y)[0]", "gradient(x, y)[1]"), values):
        if not np.isfinite(value[index]):
            return f"surface {what} returned a non-finite value, {value[index]}"
    raise AssertionError("the point is finite")  # pragma: no cover: called for non-finite points only


def singular_nodes(surface: Surface, nodes: np.ndarray, bounds, resolution: int) -> np.ndarray:
    """Which nodes of a lattice are singular points of the surface that the lattice may drop.

    A node is singular where the height or the gradient is not finite there
    (``hypot(x - 5, y - 5)`` at (5, 5), ``sqrt(x)`` on x = 0). It may be dropped
    where the singularity is a point: the surface is finite a thousandth of a
    spacing away on the four diagonals (those inside the bounds), and, inside
    the bounds, no neighbouring grid node is singular too. On the bounds a
    singular curve may be dropped as well (``sqrt(x)`` on x = 0): no path has
    to cross it. A singular curve or region inside (``1 / (x - 5)``,
    ``sqrt(x - 5)``) is an error: dropping its nodes would let edges jump it.

    Parameters
    ----------
    surface : Surface
    nodes : (resolution**2, 2) float
        The lattice's grid points, row by row
        (:func:`~rmdijkstra.roadmap.graphs.lattice_points`).
    bounds : (xmin, xmax, ymin, ymax)
    resolution : int
        Grid points per side.

    Returns
    -------
    singular : (resolution**2,) bool

    Raises
    ------
    SurfaceError
        Naming the node and the value, where a singular node's neighbourhood is
        singular too; or for outputs of the wrong shape.
    """
    values = _values(surface, nodes[:, 0], nodes[:, 1])
    singular = ~np.logical_and.reduce([np.isfinite(v) for v in values])
    if not singular.any():
        return singular
    xmin, xmax, ymin, ymax = bounds
    grid = singular.reshape(resolution, resolution)
    inner = grid.copy()
    inner[[0, -1], :] = inner[:, [0, -1]] = False  # the singular nodes inside the bounds
    padded = np.pad(inner, 1)
    beside = np.zeros_like(inner)  # inside nodes with a singular inside neighbour
    for dy, dx in _NEIGHBOURS:  # eight shifted copies of the grid, not a loop over nodes
        beside |= padded[1 + dy : 1 + dy + resolution, 1 + dx : 1 + dx + resolution]
    beside &= inner
    if beside.any():
        index = int(np.flatnonzero(beside.ravel())[0])
        row, column = divmod(index, resolution)
        other = next((row + dy) * resolution + column + dx for dy, dx in _NEIGHBOURS if inner[row + dy, column + dx])
        raise SurfaceError(
            f"{_not_finite(values, index)}, at (x, y) = ({nodes[index, 0]:g}, {nodes[index, 1]:g}), and at the "
            f"lattice node next to it, ({nodes[other, 0]:g}, {nodes[other, 1]:g}): the surface is not finite on a "
            "curve or a region inside the bounds, and a lattice drops only isolated singular points (and those on "
            "the bounds)"
        )
    spacing = min(xmax - xmin, ymax - ymin) / max(resolution - 1, 1)
    ids = np.flatnonzero(singular)
    probes = nodes[ids][:, None, :] + _PROBE_FRACTION * spacing * _DIAGONALS  # (s, 4, 2)
    inside = (probes[..., 0] >= xmin) & (probes[..., 0] <= xmax) & (probes[..., 1] >= ymin) & (probes[..., 1] <= ymax)
    near = _values(surface, probes[..., 0][inside], probes[..., 1][inside])
    finite = np.logical_and.reduce([np.isfinite(v) for v in near])
    if not finite.all():
        index = int(ids[np.nonzero(inside)[0][np.argmin(finite)]])
        raise SurfaceError(
            f"{_not_finite(values, index)}, at (x, y) = ({nodes[index, 0]:g}, {nodes[index, 1]:g}), and next to it "
            "too: the surface is not finite on a region there, and a lattice drops only isolated singular points "
            "(and those on the bounds)"
        )
    return singular
