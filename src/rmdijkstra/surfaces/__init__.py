"""Surfaces: anything with vectorised ``height(x, y)`` and ``gradient(x, y)``."""

from .expression import ExpressionSurface
from .function import FunctionSurface
from .gaussian import GaussianPeaks
from .protocol import Surface, as_surface

__all__ = ["Surface", "GaussianPeaks", "FunctionSurface", "ExpressionSurface", "as_surface"]
