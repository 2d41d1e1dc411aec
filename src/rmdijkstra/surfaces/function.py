"""A surface from any user callable z(x, y), with its gradient given or by central differences.

The difference step is absolute, a fixed fraction of a length scale: the
extent of the workspace. A :class:`~rmdijkstra.Planner` gives a
FunctionSurface without a scale one scaled to its bounds (a new object:
:meth:`FunctionSurface.scaled`); used on its own, a FunctionSurface without a
scale steps relative to each coordinate's size, as if the workspace were as
large as the coordinates.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from .._validation import _short, as_positive_float
from ..errors import InvalidTypeError, SurfaceError
from .protocol import coordinates

__all__ = ["FunctionSurface", "RELATIVE_STEP", "central_difference"]

#: Step of the central differences as a fraction of the length scale (the workspace's extent S).
#:
#: The stencil is the 7-point sixth-order one, f' = [45 (f(h) - f(-h)) - 9 (f(2h) - f(-2h))
#: + (f(3h) - f(-3h))] / (60 h) - h^6 f^(7) / 140. For a feature of wavenumber k its relative
#: truncation error is (h k)^6 / 140; its rounding error is about 2 eps X / h relative, where
#: X = |x| + 1/k: the user's function sees its coordinate rounded to eps |x| (sin(2 pi x / 100)
#: at x = 5e5 m loses eps |x| in the argument), and its value to eps |z| ~ eps |z'| / k.
#: Features down to 1/100 of the extent (k = 2 pi 100 / S) and h = 1e-4 S give a truncation
#: error of (0.063)^6 / 140 = 4e-10; the rounding error is then 4e-12 |x| / S, below 1e-8 up to
#: |x| = 2500 S (a UTM northing of 5.2e6 m on a workspace 2 km wide). A fourth-order stencil,
#: (h k)^4 / 30, would need h = 2e-5 S for the same truncation error, and so five times the
#: rounding error: 4e-8 at the UTM northing on a 1 km workspace, measured. The sixth order
#: costs 12 height evaluations per gradient instead of 8.
RELATIVE_STEP = 1e-4

# The 7-point stencil's weights for f(x + j h) - f(x - j h), j = 1, 2, 3, over 60 h.
_STENCIL = ((1, 45.0), (2, -9.0), (3, 1.0))
_STENCIL_DENOMINATOR = 60.0


def central_difference(height: Callable, x: np.ndarray, y: np.ndarray, step, axis: int) -> np.ndarray:
    """The sixth-order central difference of ``height`` along one axis.

    Parameters
    ----------
    height : callable
        ``height(x, y)`` on float arrays of one shape S, returning floats of shape S.
    x, y : (...) float
        Plane coordinates, one shape S.
    step : float or (...) float
        The step h, absolute (a scalar, or one per point).
    axis : {0, 1}
        0: d/dx, 1: d/dy.

    Returns
    -------
    derivative : (...) float
        Shape S. The step actually used is the one represented in floating point
        at each point, ``(base + h) - base``, so the quotient is exact in h.
    """
    base = x if axis == 0 else y
    step = (base + step) - base
    total = np.zeros(np.shape(base))
    for multiple, weight in _STENCIL:  # three terms of the stencil, each one vectorised call pair
        offset = multiple * step
        if axis == 0:
            total += weight * (height(x + offset, y) - height(x - offset, y))
        else:
            total += weight * (height(x, y + offset) - height(x, y - offset))
    return total / (_STENCIL_DENOMINATOR * step)


class FunctionSurface:
    """A surface from a callable height ``z(x, y)``.

    Parameters
    ----------
    height : callable
        ``height(x, y)`` taking float arrays of one shape S, returning shape S.
    gradient : callable, optional
        ``gradient(x, y) -> (dz/dx, dz/dy)``. Without it the gradient is a
        sixth-order central difference of ``height`` (12 height calls per gradient).
    scale : float, optional
        The length scale of the workspace (its extent), > 0. The difference step
        is then ``RELATIVE_STEP * scale`` = 1e-4 of it, the same at every point:
        about 1e-9 relative error for features down to 1/100 of the scale,
        within 1e-8 for coordinates up to 2500 scales from the origin (see
        :data:`RELATIVE_STEP`). Without it the step is ``RELATIVE_STEP * max(1, |x|)``
        for each coordinate, right for a workspace of about the coordinates'
        size; a :class:`~rmdijkstra.Planner` uses a copy scaled to its bounds
        (:meth:`scaled`), and the user's object is left as it is.

    Raises
    ------
    InvalidTypeError
        If ``height`` or ``gradient`` is not callable.
    InvalidValueError
        If ``scale`` is not a finite number > 0.

    Examples
    --------
    >>> bowl = FunctionSurface(lambda x, y: 0.1 * (x**2 + y**2))
    >>> gx, gy = bowl.gradient(np.array([1.0]), np.array([2.0]))
    >>> round(float(gx[0]), 9), round(float(gy[0]), 9)
    (0.2, 0.4)
    >>> bowl.scaled(1e-3).scale
    0.001
    """

    def __init__(self, height: Callable, gradient: Callable | None = None, *, scale: float | None = None) -> None:
        if not callable(height):
            raise InvalidTypeError(f"height must be callable, got {type(height).__name__} {_short(height)}")
        if gradient is not None and not callable(gradient):
            raise InvalidTypeError(
                f"gradient must be callable or None, got {type(gradient).__name__} {_short(gradient)}"
            )
        self._height = height
        self._gradient = gradient
        self._scale = None if scale is None else as_positive_float(scale, "scale")

    @property
    def scale(self) -> float | None:
        """Float or None : The length scale the difference step is a fraction of (None: each coordinate's size)."""
        return self._scale

    @property
    def has_gradient(self) -> bool:
        """Bool : Whether the gradient is the user's (True) or central differences of the height (False)."""
        return self._gradient is not None

    def scaled(self, scale: float) -> FunctionSurface:
        """A new FunctionSurface of the same height and gradient whose differences step by ``RELATIVE_STEP * scale``.

        Parameters
        ----------
        scale : float
            The workspace's extent, > 0.

        Returns
        -------
        FunctionSurface
            A new object; this one is not changed.
        """
        return FunctionSurface(self._height, self._gradient, scale=scale)

    def __repr__(self) -> str:
        name = getattr(self._height, "__name__", type(self._height).__name__)
        kind = "given" if self._gradient is not None else "central differences"
        scale = "" if self._scale is None else f", scale {self._scale:g}"
        return f"FunctionSurface({name}, gradient: {kind}{scale})"

    def height(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Heights ``z(x, y)``.

        Parameters
        ----------
        x, y : (...) float
            Plane coordinates, broadcast to one shape S.

        Returns
        -------
        z : (...) float
            Shape S (whatever the user's callable returns, as floats).
        """
        x, y = np.broadcast_arrays(*coordinates(x, y)[:2])
        return self._heights(x, y)

    def _heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The user's heights as floats; a SurfaceError if they are not numbers."""
        values = self._height(x, y)
        try:
            return np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise SurfaceError(
                f"surface height(x, y) returned {type(values).__name__} {_short(values)}, not numbers"
            ) from None

    def gradient(self, x: ArrayLike, y: ArrayLike):
        """``(dz/dx, dz/dy)``: the user's gradient as it returns it, or sixth-order central differences.

        Parameters
        ----------
        x, y : (...) float
            Plane coordinates, broadcast to one shape S.

        Returns
        -------
        gx, gy : (...) float
            Shape S each (the planner checks what a user's gradient returns).
        """
        x, y = np.broadcast_arrays(*coordinates(x, y)[:2])
        if self._gradient is not None:
            return self._gradient(x, y)
        return self._difference(x, y, axis=0), self._difference(x, y, axis=1)

    def _difference(self, x: np.ndarray, y: np.ndarray, axis: int) -> np.ndarray:
        if self._scale is not None:
            step = RELATIVE_STEP * self._scale
        else:
            step = RELATIVE_STEP * np.maximum(1.0, np.abs(x if axis == 0 else y))
        return central_difference(self._heights, x, y, step, axis)
