"""The terrain's own scale of variation, which sets the first lattice of ``method="geodesic"``.

A lattice can only choose between corridors that its spacing resolves. The
scale here is a wavenumber: how fast the slope turns, per unit of surface
length. On ``A sin(k x)`` with ``A k >> 1`` it is ``k``; on a Gaussian hill
of width sigma, about ``1 / sigma``; on a plane, zero. It is measured on a
grid of probes as the ratio of high quantiles of ``|Hess z|^2`` and of
``1 + |grad z|^2`` (quantiles, so that one steep feature in a wide workspace
still counts, and ratios of quantiles rather than quantiles of ratios, so
that a crest's curvature, where the slope is momentarily zero, does not
swamp the rest).
"""

from __future__ import annotations

import numpy as np

from ..errors import SurfaceError
from ..surfaces.protocol import Surface, evaluate_gradient, evaluate_hessian

__all__ = ["terrain_wavenumber", "terrain_resolution"]

#: Probes per side of the grid the scale is measured on.
SCALE_PROBES = 65
# The quantile of each quantity over the probes.
_QUANTILE = 0.99
# Lattice points per radian of the terrain's variation: about six per wavelength of a sine, which is what the
# paper's scenarios need (their steepest peaks give 25 points a side, the resolution found by hand).
_POINTS_PER_RADIAN = 1.0
# The central differences of a gradient without a hessian step this fraction of the workspace.
_HESSIAN_RELATIVE_STEP = 1e-5


def terrain_wavenumber(surface: Surface, bounds) -> float:
    """The terrain's wavenumber (radians per unit length) over ``bounds``: see the module's docstring.

    Probes where the surface is not finite (a singular point) are left out.
    """
    xmin, xmax, ymin, ymax = bounds
    # Cell centres of a probe grid: away from the bounds, where a singular edge (sqrt(x)) would sit.
    fraction = (np.arange(SCALE_PROBES) + 0.5) / SCALE_PROBES
    x, y = np.meshgrid(xmin + fraction * (xmax - xmin), ymin + fraction * (ymax - ymin))
    x, y = x.ravel(), y.ravel()
    passable = getattr(surface, "passable", None)
    if passable is not None:  # a raster's no-data: measured on the terrain there is
        inside = np.asarray(passable(x, y), dtype=bool)
        x, y = x[inside], y[inside]
        if not len(x):
            return 0.0
    extent = max(xmax - xmin, ymax - ymin)
    try:
        gx, gy = evaluate_gradient(surface, x, y)
        hxx, hxy, hyy = evaluate_hessian(surface, x, y, step=_HESSIAN_RELATIVE_STEP * extent)
    except SurfaceError:
        return 0.0  # not finite at some probe: the caller's lattice minimum stands, and the lattice says the rest
    with np.errstate(over="ignore", invalid="ignore"):  # squares of slopes beyond 1e154 overflow: inf, said above
        slope = 1.0 + gx * gx + gy * gy
        bending = hxx * hxx + 2.0 * hxy * hxy + hyy * hyy
        return float(np.sqrt(np.quantile(bending, _QUANTILE) / np.quantile(slope, _QUANTILE)))


def terrain_resolution(surface: Surface, bounds, minimum: int, maximum: int) -> int:
    """Lattice points per side that resolve the terrain over ``bounds``, within [minimum, maximum]."""
    xmin, xmax, ymin, ymax = bounds
    extent = max(xmax - xmin, ymax - ymin)
    wanted = extent * terrain_wavenumber(surface, bounds) * _POINTS_PER_RADIAN
    if not np.isfinite(wanted):  # slopes so steep their squares overflow: the finest lattice, and it says the rest
        return maximum
    points = int(np.ceil(min(wanted, maximum))) + 1
    return int(np.clip(points, minimum, maximum))
