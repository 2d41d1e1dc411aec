"""What a surface is, and the one place that checks a surface's output.

A surface is any object with vectorised ``height(x, y)`` and
``gradient(x, y) -> (dz/dx, dz/dy)``, each returning arrays of the broadcast
shape of ``x`` and ``y``. The planner never asks for a particular class.

This module knows no surface class. :func:`as_surface`, which wraps a string or a callable in one, is
:mod:`rmdijkstra.surfaces.coerce`'s; the module-level ``__getattr__`` at the end still lends it under the
old path ``rmdijkstra.surfaces.protocol.as_surface`` (lazily, since coerce imports the classes that import
this module).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from .._validation import _short, as_positive_float
from ..errors import InvalidValueError, SurfaceError

# as_surface: lent by __getattr__ below, so that `from rmdijkstra.surfaces.protocol import *` still gives it.
__all__ = ["Surface", "as_surface", "evaluate_height", "evaluate_gradient", "evaluate_hessian"]  # noqa: F822 (as_surface: see above)


def real_array(value, name: str) -> np.ndarray:
    """``value`` as a float array; an InvalidValueError naming ``name`` unless it holds real numbers only.

    Strings, complex numbers, ``None`` and ragged lists are refused rather than converted.
    """
    if type(value) is np.ndarray and value.dtype == np.float64:
        return value  # the planner's own arrays: nothing to check, and this is on every surface call
    try:
        array = np.asarray(value)
        if array.dtype.kind not in "biuf":
            # str, bytes, complex, dates, None (which numpy would make nan): not real numbers
            if array.dtype.kind != "O" or any(v is None for v in array.flat):
                raise TypeError
            array = array.astype(float)  # other objects: Fractions, Decimals, ...
        return array.astype(float, copy=False)
    except (TypeError, ValueError):
        raise InvalidValueError(f"{name} must be real numbers, got {_short(value)}") from None


def coordinates(x, y) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """``x`` and ``y`` as float arrays and their broadcast shape; InvalidValueError if they are not numbers
    or their shapes do not broadcast."""
    xa, ya = real_array(x, "x"), real_array(y, "y")
    try:
        shape = np.broadcast(xa, ya).shape
    except ValueError:
        raise InvalidValueError(
            f"x and y must have shapes that broadcast together, got shapes {xa.shape} and {ya.shape}"
        ) from None
    return xa, ya, shape


@runtime_checkable
class Surface(Protocol):
    """A height surface z(x, y) over the plane.

    Both methods take float arrays ``x`` and ``y`` of one shape ``S`` and
    return arrays of shape ``S``; ``gradient`` returns the pair
    ``(dz/dx, dz/dy)``.
    """

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Heights z(x, y), of shape ``S``."""
        ...

    def gradient(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Slopes ``(dz/dx, dz/dy)``, each of shape ``S``."""
        ...


def _checked(values, x, y, what: str, finite: bool = True) -> np.ndarray:
    """``values`` as a float array of the shape of ``x``, all finite (unless not ``finite``), or a SurfaceError."""
    shape = np.shape(x)
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise SurfaceError(f"surface {what} returned {type(values).__name__}, not numbers") from None
    if array.shape != shape:
        raise SurfaceError(f"surface {what} returned an array of shape {array.shape} for inputs of shape {shape}")
    if not finite:
        return array
    ok = np.isfinite(array)
    if not ok.all():
        where = np.unravel_index(np.argmin(ok), shape)
        point = float(np.asarray(x)[where]), float(np.asarray(y)[where])
        raise SurfaceError(
            f"surface {what} returned a non-finite value, {array[where]}, at (x, y) = ({point[0]:g}, {point[1]:g})",
            point,
        )
    return array


def evaluate_height(surface: Surface, x: np.ndarray, y: np.ndarray, *, finite: bool = True) -> np.ndarray:
    """Heights at ``(x, y)``, checked for shape and finiteness.

    Parameters
    ----------
    x, y : (...) float
        Plane coordinates of one shape ``S``.
    finite : bool
        Whether a non-finite height is an error (True) or returned as it is.

    Returns
    -------
    z : (...) float
        Heights, shape ``S``.
    """
    return _checked(surface.height(x, y), x, y, "height(x, y)", finite)


def evaluate_gradient(
    surface: Surface, x: np.ndarray, y: np.ndarray, *, finite: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Gradient ``(dz/dx, dz/dy)`` at ``(x, y)``, checked for shape and finiteness.

    Parameters
    ----------
    x, y : (...) float
        Plane coordinates of one shape ``S``.
    finite : bool
        Whether a non-finite value is an error (True) or returned as it is
        (for the callers that drop singular points themselves).

    Returns
    -------
    gx, gy : (...) float
        Partial derivatives, each of shape ``S``.
    """
    result = surface.gradient(x, y)
    try:
        gx, gy = result
    except (TypeError, ValueError):
        raise SurfaceError(
            f"surface gradient(x, y) must return the pair (dz/dx, dz/dy), got {type(result).__name__}"
        ) from None
    return _checked(gx, x, y, "gradient(x, y)[0]", finite), _checked(gy, x, y, "gradient(x, y)[1]", finite)


# Central differences of the gradient: error ~ h^2 f''' + eps/h, balanced at h ~ eps^(1/3).
_HESSIAN_STEP = np.finfo(float).eps ** (1 / 3)


def evaluate_hessian(surface: Surface, x: np.ndarray, y: np.ndarray, step: float | None = None, *, finite: bool = True):
    """Second derivatives ``(z_xx, z_xy, z_yy)`` at ``(x, y)``.

    Uses ``surface.hessian(x, y)`` where the surface has one; otherwise
    central differences of its gradient (about 1e-10 relative error on
    smooth terrain). Only the refinement of geodesics needs them.

    Parameters
    ----------
    x, y : (...) float
        Plane coordinates of one shape ``S``.
    step : float, optional
        The difference step, absolute, > 0: a fraction of the workspace's
        extent, so that it follows the terrain's scale. Without it the step is
        ``eps**(1/3) * max(1, |x|)`` for each coordinate.
    finite : bool, optional
        With False, non-finite values (a raster's no-data) are returned as they are instead of raising.

    Returns
    -------
    hxx, hxy, hyy : (...) float
        Each of shape ``S``.

    Raises
    ------
    InvalidValueError, InvalidTypeError
        If ``step`` is not a finite number > 0.
    """
    hessian = getattr(surface, "hessian", None)  # optional: the protocol asks for heights and slopes only
    if callable(hessian):
        hxx, hxy, hyy = hessian(x, y)
        return (
            _checked(hxx, x, y, "hessian(x, y)[0]", finite),
            _checked(hxy, x, y, "hessian(x, y)[1]", finite),
            _checked(hyy, x, y, "hessian(x, y)[2]", finite),
        )
    if step is None:
        hx = _HESSIAN_STEP * np.maximum(1.0, np.abs(x))
        hy = _HESSIAN_STEP * np.maximum(1.0, np.abs(y))
        wide_x, wide_y = 2 * hx, 2 * hy
    else:
        hx = hy = as_positive_float(step, "step")
        # The spacing actually represented: far from the origin x + h rounds to a multiple of ulp(x).
        wide_x, wide_y = (x + hx) - (x - hx), (y + hy) - (y - hy)
    gx_p, gy_p = evaluate_gradient(surface, x + hx, y, finite=finite)
    gx_m, gy_m = evaluate_gradient(surface, x - hx, y, finite=finite)
    gx_q, gy_q = evaluate_gradient(surface, x, y + hy, finite=finite)
    gx_r, gy_r = evaluate_gradient(surface, x, y - hy, finite=finite)
    hxx = (gx_p - gx_m) / wide_x
    hyy = (gy_q - gy_r) / wide_y
    hxy = 0.5 * ((gy_p - gy_m) / wide_x + (gx_q - gx_r) / wide_y)
    return hxx, hxy, hyy


def __getattr__(name: str):
    """``as_surface``, moved to :mod:`rmdijkstra.surfaces.coerce`, under its old path (a shim for old users)."""
    if name == "as_surface":
        from .coerce import as_surface

        return as_surface
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
