"""The one place that turns what a user passes as a surface into one: :func:`as_surface`.

Above :mod:`.protocol` (what a surface is) and the classes it wraps a string or a callable in.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import cast

from .._validation import _short
from ..errors import InvalidTypeError
from .expression import ExpressionSurface
from .function import FunctionSurface
from .protocol import Surface

__all__ = ["as_surface"]


def as_surface(surface: Surface | str | Callable) -> Surface:
    """Return ``surface`` as an object with ``height`` and ``gradient``.

    Parameters
    ----------
    surface : Surface, str or callable
        An object with ``height`` and ``gradient`` methods (used as it is), an
        expression string such as ``"6*exp(-((x-5)**2+(y-6)**2)/5)"`` (wrapped
        in :class:`ExpressionSurface`), or a callable ``z(x, y)`` (wrapped in
        :class:`FunctionSurface`, with a central-difference gradient).
    """
    if callable(getattr(surface, "height", None)) and callable(getattr(surface, "gradient", None)):
        return cast(Surface, surface)  # it has both methods: it is one, whatever its class
    if isinstance(surface, str):
        return ExpressionSurface(surface)
    if callable(surface):
        return FunctionSurface(surface)
    if callable(getattr(surface, "height", None)):
        raise InvalidTypeError(
            f"surface {_short(surface)} has a height method but no gradient method; give it one, "
            "or pass FunctionSurface(surface.height) for a central-difference gradient"
        )
    raise InvalidTypeError(
        "surface must have height(x, y) and gradient(x, y) methods, or be an expression "
        f"string or a callable z(x, y); got {type(surface).__name__} {_short(surface)}"
    )
