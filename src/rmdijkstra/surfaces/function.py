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
from ..errors import InvalidTypeError, InvalidValueError, SurfaceError
from .protocol import coordinates

__all__ = ["FunctionSurface", "RELATIVE_STEP", "central_difference", "one_sided_difference"]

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
# How many steps the central stencil reaches either side: nearer a crease than this it would straddle it.
_STENCIL_REACH = 3
# The one-sided 7-point sixth-order weights of f(x + j s), j = 0 ... 6, over s (s = h or -h): beside a crease,
# where the central stencil would average the slopes of its two sides (over 6 h: on 0.5 |x - 5| the length
# measured with them was 5.7e-6 short of the geodesic's).
_ONE_SIDED = (-49.0 / 20.0, 6.0, -15.0 / 2.0, 20.0 / 3.0, -15.0 / 4.0, 6.0 / 5.0, -1.0 / 6.0)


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


def one_sided_difference(height: Callable, x: np.ndarray, y: np.ndarray, step: np.ndarray, axis: int) -> np.ndarray:
    """The sixth-order one-sided difference of ``height`` along one axis, towards the sign of ``step``.

    Parameters
    ----------
    height : callable
        ``height(x, y)`` on float arrays of one shape S, returning floats of shape S.
    x, y : (...) float
        Plane coordinates, one shape S.
    step : (...) float
        The signed step s per point: the stencil is x, x + s, ..., x + 6 s.
    axis : {0, 1}
        0: d/dx, 1: d/dy.

    Returns
    -------
    derivative : (...) float
        Shape S; its truncation error is h^6 f^(7) / 7.
    """
    base = x if axis == 0 else y
    step = (base + step) - base
    total = np.zeros(np.shape(base))
    for multiple, weight in enumerate(_ONE_SIDED):
        offset = multiple * step
        total += weight * (height(x + offset, y) if axis == 0 else height(x, y + offset))
    return total / step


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
    creases : (xs, ys), optional
        The lines x = xs[i] and y = ys[j] across which the height has a kink
        (its gradient jumps: ``abs(x - 5)`` has one at x = 5), each a sequence of
        finite floats. The geodesic then holds its elements' ends on them, as
        on a bilinear raster's cell lines, and its lengths are integrated piece
        by piece between them (:attr:`creases`, :attr:`breaklines`): across an
        undeclared kink the refinement cannot converge. Central differences near
        a crease step away from it (one-sided), so lines should lie more than
        six steps apart.

    Raises
    ------
    InvalidTypeError
        If ``height`` or ``gradient`` is not callable.
    InvalidValueError
        If ``scale`` is not a finite number > 0, or ``creases`` is not two sequences of finite numbers.

    Examples
    --------
    >>> bowl = FunctionSurface(lambda x, y: 0.1 * (x**2 + y**2))
    >>> gx, gy = bowl.gradient(np.array([1.0]), np.array([2.0]))
    >>> round(float(gx[0]), 9), round(float(gy[0]), 9)
    (0.2, 0.4)
    >>> bowl.scaled(1e-3).scale
    0.001
    """

    def __init__(
        self,
        height: Callable,
        gradient: Callable | None = None,
        *,
        scale: float | None = None,
        creases: tuple[ArrayLike, ArrayLike] | None = None,
    ) -> None:
        if not callable(height):
            raise InvalidTypeError(f"height must be callable, got {type(height).__name__} {_short(height)}")
        if gradient is not None and not callable(gradient):
            raise InvalidTypeError(
                f"gradient must be callable or None, got {type(gradient).__name__} {_short(gradient)}"
            )
        self._height = height
        self._gradient = gradient
        self._scale = None if scale is None else as_positive_float(scale, "scale")
        self._creases = None if creases is None else _crease_lines(creases)

    @property
    def scale(self) -> float | None:
        """Float or None : The length scale the difference step is a fraction of (None: each coordinate's size)."""
        return self._scale

    @property
    def creases(self) -> tuple[np.ndarray, np.ndarray] | None:
        """((nx,) float, (ny,) float) or None : The declared lines x = xs[i], y = ys[j] where the gradient jumps."""
        return self._creases

    @property
    def breaklines(self) -> tuple[np.ndarray, np.ndarray] | None:
        """((nx,) float, (ny,) float) or None : Where lengths are cut for their quadrature: the creases."""
        return self._creases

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
        return FunctionSurface(self._height, self._gradient, scale=scale, creases=self._creases)

    def __repr__(self) -> str:
        name = getattr(self._height, "__name__", type(self._height).__name__)
        kind = "given" if self._gradient is not None else "central differences"
        scale = "" if self._scale is None else f", scale {self._scale:g}"
        lines = (
            "" if self._creases is None else f", creases at x = {list(self._creases[0])}, y = {list(self._creases[1])}"
        )
        return f"FunctionSurface({name}, gradient: {kind}{scale}{lines})"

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
        derivative = central_difference(self._heights, x, y, step, axis)
        lines = None if self._creases is None else self._creases[axis]
        if lines is None or not len(lines):
            return derivative
        base = x if axis == 0 else y
        # The nearest crease to each point; a stencil reaching across it steps away from it instead.
        index = np.searchsorted(lines, base)
        below, above = lines[np.maximum(index - 1, 0)], lines[np.minimum(index, len(lines) - 1)]
        nearest = np.where(np.abs(base - below) <= np.abs(above - base), below, above)
        steps = np.broadcast_to(step, base.shape)
        near = np.abs(base - nearest) < _STENCIL_REACH * steps
        if near.any():
            side = np.where(base[near] >= nearest[near], 1.0, -1.0)  # on the line itself: the side above it
            derivative = np.array(derivative, dtype=float)
            derivative[near] = one_sided_difference(self._heights, x[near], y[near], side * steps[near], axis)
        return derivative


def _crease_lines(creases) -> tuple[np.ndarray, np.ndarray]:
    """``creases`` as two sorted float arrays, (xs, ys); an InvalidValueError where they are not finite numbers."""
    try:
        xs, ys = creases
        lines = tuple(np.sort(np.asarray(v, dtype=float).reshape(-1)) for v in (xs, ys))
    except (TypeError, ValueError):
        raise InvalidValueError(
            f"creases must be two sequences of numbers (xs, ys), got {type(creases).__name__} {_short(creases)}"
        ) from None
    if not all(np.isfinite(v).all() for v in lines):
        raise InvalidValueError(f"creases must be finite numbers, got {_short(creases)}")
    return lines[0], lines[1]
