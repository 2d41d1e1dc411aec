"""A surface from any user callable z(x, y), with its gradient given or by central differences."""

from __future__ import annotations

from typing import Callable

import numpy as np
from numpy.typing import ArrayLike

from .._validation import _short
from ..errors import InvalidTypeError, SurfaceError
from .protocol import coordinates

__all__ = ["FunctionSurface"]

# Fourth-order central difference: truncation error ~ h^4 f^(5), rounding ~ eps/h,
# so the step that balances them is ~ eps^(1/5) (relative to the coordinate's size).
_STEP = np.finfo(float).eps ** 0.2


class FunctionSurface:
    """A surface from a callable height ``z(x, y)``.

    Parameters
    ----------
    height : callable
        ``height(x, y)`` taking float arrays of one shape S, returning shape S.
    gradient : callable, optional
        ``gradient(x, y) -> (dz/dx, dz/dy)``. Without it the gradient is a
        fourth-order central difference with a step of ``eps**(1/5) * max(1, |x|)``
        (about 1e-11 relative error on smooth terrain; 8 height calls per gradient).

    Examples
    --------
    >>> bowl = FunctionSurface(lambda x, y: 0.1 * (x**2 + y**2))
    >>> gx, gy = bowl.gradient(np.array([1.0]), np.array([2.0]))
    >>> round(float(gx[0]), 9), round(float(gy[0]), 9)
    (0.2, 0.4)
    """

    def __init__(self, height: Callable, gradient: Callable | None = None) -> None:
        if not callable(height):
            raise InvalidTypeError(f"height must be callable, got {type(height).__name__} {_short(height)}")
        if gradient is not None and not callable(gradient):
            raise InvalidTypeError(
                f"gradient must be callable or None, got {type(gradient).__name__} {_short(gradient)}"
            )
        self._height = height
        self._gradient = gradient

    def __repr__(self) -> str:
        name = getattr(self._height, "__name__", type(self._height).__name__)
        kind = "given" if self._gradient is not None else "central differences"
        return f"FunctionSurface({name}, gradient: {kind})"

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
        """``(dz/dx, dz/dy)``: the user's gradient as it returns it, or fourth-order central differences.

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
        base = x if axis == 0 else y
        step = _STEP * np.maximum(1.0, np.abs(base))
        # Use the step actually represented in floating point, so the quotient is exact in h.
        step = (base + step) - base

        def f(offset):
            if axis == 0:
                return self._heights(x + offset, y)
            return self._heights(x, y + offset)

        return (8.0 * (f(step) - f(-step)) - (f(2.0 * step) - f(-2.0 * step))) / (12.0 * step)
