"""rmdijkstra: shortest paths on surfaces by the Riemannian metric (RM-Dijkstra).

The data flow, one module each::

    surfaces -> metric -> samples -> graph -> search -> result (plotting, cli)

Public API
----------
plan, PlanResult, METHODS
scenario, Scenario, SCENARIOS
GaussianPeaks, FunctionSurface, ExpressionSurface, Surface, as_surface
gauss_legendre, metric_tensor, segment_lengths, polyline_length, lift
RMDijkstraError, NoPathError, GraphTooLargeError, ExpressionError, SurfaceError
"""

from importlib.metadata import PackageNotFoundError, version

from .errors import ExpressionError, GraphTooLargeError, NoPathError, RMDijkstraError, SurfaceError
from .metric import DEFAULT_QUADRATURE, gauss_legendre, lift, metric_tensor, polyline_length, segment_lengths
from .planner import METHODS, plan
from .result import PlanResult
from .scenarios import SCENARIOS, Scenario, scenario
from .surfaces import ExpressionSurface, FunctionSurface, GaussianPeaks, Surface, as_surface

try:
    __version__ = version("rmdijkstra")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

__all__ = [
    "__version__",
    "plan",
    "PlanResult",
    "METHODS",
    "scenario",
    "Scenario",
    "SCENARIOS",
    "Surface",
    "GaussianPeaks",
    "FunctionSurface",
    "ExpressionSurface",
    "as_surface",
    "DEFAULT_QUADRATURE",
    "gauss_legendre",
    "metric_tensor",
    "segment_lengths",
    "polyline_length",
    "lift",
    "RMDijkstraError",
    "NoPathError",
    "GraphTooLargeError",
    "ExpressionError",
    "SurfaceError",
]
