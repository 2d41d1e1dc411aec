"""Moved to :mod:`rmdijkstra.numerics.curves` (the curves) and :mod:`rmdijkstra.numerics.quadrature` (their rules)."""

from ..numerics.curves import _AT_END, PolylineCurve, SpectralCurve, curve_parameter, element_points  # noqa: F401
from ..numerics.quadrature import chebyshev_coefficients, chebyshev_points, interpolation_matrix, spectral_matrices  # noqa: F401
from ..numerics.quadrature import chebyshev_values as _dct_values  # noqa: F401

__all__ = ["SpectralCurve", "PolylineCurve", "curve_parameter", "chebyshev_points", "spectral_matrices"]
