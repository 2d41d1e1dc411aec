"""Rules and curves that know no surface: the bottom layer, importing only ``errors`` and ``_validation``.

- :mod:`.quadrature`: Gauss-Legendre, Clenshaw-Curtis, Chebyshev points, spectral matrices.
- :mod:`.curves`: :class:`SpectralCurve` and :class:`PolylineCurve`, the curves a result returns.
- :mod:`.piecewise`: where straight runs and curves cross a grid's lines, and the pieces they are cut into.
"""

from .curves import PolylineCurve, SpectralCurve
from .quadrature import clenshaw_curtis, gauss_legendre

__all__ = ["SpectralCurve", "PolylineCurve", "gauss_legendre", "clenshaw_curtis"]
