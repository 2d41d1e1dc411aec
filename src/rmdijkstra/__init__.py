"""rmdijkstra: shortest paths on surfaces by the Riemannian metric (RM-Dijkstra).

The data flow, one module or package each::

    surfaces -> metric -> costs -> roadmap -> search -> geodesic (refine) -> results (plotting, cli)

A :class:`Planner` builds everything that does not depend on start and goal
once; :func:`plan` is one query of a new planner.

Public API
----------
Planner, plan, plan_many, PlanResult, DistanceField, PathStatistics, Profile, METHODS, METHOD_REGISTRY
scenario, Scenario, SCENARIOS
GaussianPeaks, FunctionSurface, ExpressionSurface, RasterSurface, CoordinateFrame, read_dem, Surface, as_surface
gauss_legendre, metric_tensor, segment_lengths, surface_length, polyline_length, lift
RMDijkstraError, InvalidValueError, InvalidTypeError, NoPathError, GraphTooLargeError, ExpressionError,
SurfaceError, MissingExtraError, RasterError, RMDijkstraWarning, Interrupted, Terminated
"""

from typing import TYPE_CHECKING

from ._lazy import lazy_package
from .errors import (
    ExpressionError,
    GraphTooLargeError,
    Interrupted,
    InvalidTypeError,
    InvalidValueError,
    MissingExtraError,
    NoPathError,
    RasterError,
    RMDijkstraError,
    RMDijkstraWarning,
    SurfaceError,
    Terminated,
)

if TYPE_CHECKING:  # the names below are imported when first used (rmdijkstra._lazy): these are for readers
    from ._version import __version__
    from .methods import METHOD_REGISTRY, METHODS
    from .metric import (
        DEFAULT_QUADRATURE,
        gauss_legendre,
        lift,
        metric_tensor,
        polyline_length,
        segment_lengths,
        surface_length,
    )
    from .planner import Planner, plan, plan_many
    from .profile import PathStatistics, Profile
    from .results import DistanceField, PlanResult
    from .scenarios import SCENARIOS, Scenario, scenario
    from .surfaces import (
        CoordinateFrame,
        ExpressionSurface,
        FunctionSurface,
        GaussianPeaks,
        RasterSurface,
        Surface,
        as_surface,
        read_dem,
    )

__all__ = [
    "__version__",
    "Planner",
    "plan",
    "plan_many",
    "PlanResult",
    "DistanceField",
    "PathStatistics",
    "Profile",
    "METHODS",
    "METHOD_REGISTRY",
    "scenario",
    "Scenario",
    "SCENARIOS",
    "Surface",
    "GaussianPeaks",
    "FunctionSurface",
    "ExpressionSurface",
    "RasterSurface",
    "CoordinateFrame",
    "read_dem",
    "as_surface",
    "DEFAULT_QUADRATURE",
    "gauss_legendre",
    "metric_tensor",
    "segment_lengths",
    "surface_length",
    "polyline_length",
    "lift",
    "RMDijkstraError",
    "InvalidValueError",
    "InvalidTypeError",
    "RMDijkstraWarning",
    "NoPathError",
    "GraphTooLargeError",
    "ExpressionError",
    "SurfaceError",
    "MissingExtraError",
    "RasterError",
    "Interrupted",
    "Terminated",
]

# Where each name but the errors lives (the TYPE_CHECKING block's imports, which tests/test_lazy_imports.py holds
# to this): ``import rmdijkstra`` imports none of them, nor numpy, scipy or matplotlib; the first
# ``rmdijkstra.Planner`` imports the planner.
lazy_package(
    __name__,
    {
        "._version": ("__version__",),
        ".methods": ("METHOD_REGISTRY", "METHODS"),
        ".metric": (
            "DEFAULT_QUADRATURE",
            "gauss_legendre",
            "lift",
            "metric_tensor",
            "polyline_length",
            "segment_lengths",
            "surface_length",
        ),
        ".planner": ("Planner", "plan", "plan_many"),
        ".profile": ("PathStatistics", "Profile"),
        ".results": ("DistanceField", "PlanResult"),
        ".scenarios": ("SCENARIOS", "Scenario", "scenario"),
        ".surfaces": (
            "CoordinateFrame",
            "ExpressionSurface",
            "FunctionSurface",
            "GaussianPeaks",
            "RasterSurface",
            "Surface",
            "as_surface",
            "read_dem",
        ),
    },
)
