"""Surfaces: anything with vectorised ``height(x, y)`` and ``gradient(x, y)``."""

from typing import TYPE_CHECKING

from .._lazy import lazy_package

if TYPE_CHECKING:  # imported when first used (rmdijkstra._lazy); these imports are for readers and type checkers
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

lazy_package(
    __name__,
    {
        ".coerce": ("as_surface",),
        ".dem": ("read_dem",),
        ".expression": ("ExpressionSurface",),
        ".frame": ("CoordinateFrame",),
        ".function": ("FunctionSurface",),
        ".gaussian": ("GaussianPeaks",),
        ".protocol": ("Surface",),
        ".raster": ("RasterSurface",),
    },
)
