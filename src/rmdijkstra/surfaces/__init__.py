"""Surfaces: anything with vectorised ``height(x, y)`` and ``gradient(x, y)``."""

from .coerce import as_surface
from .dem import read_dem
from .expression import ExpressionSurface
from .frame import CoordinateFrame
from .function import FunctionSurface
from .gaussian import GaussianPeaks
from .protocol import Surface
from .raster import RasterSurface

__all__ = [
    "Surface",
    "GaussianPeaks",
    "FunctionSurface",
    "ExpressionSurface",
    "RasterSurface",
    "CoordinateFrame",
    "read_dem",
    "as_surface",
]
