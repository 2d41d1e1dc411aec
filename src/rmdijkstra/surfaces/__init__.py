"""Surfaces: anything with vectorised ``height(x, y)`` and ``gradient(x, y)``."""

from .expression import ExpressionSurface
from .function import FunctionSurface
from .gaussian import GaussianPeaks
from .dem import read_dem
from .frame import CoordinateFrame
from .coerce import as_surface
from .protocol import Surface
from .raster import RasterSurface

__all__ = ["Surface", "GaussianPeaks", "FunctionSurface", "ExpressionSurface", "RasterSurface", "CoordinateFrame",
           "read_dem", "as_surface"]
