"""What planning returns, and what reads it: the result types, the profile, the writers and the figures.

Modules, each importing only those listed before it (none imports :mod:`.result`, which imports them all):

* :mod:`.formats`: JSON-ready values, -180..180 longitudes, whole-file writes;
* :mod:`._types`: the bases the others check a result against;
* :mod:`.profile`: path statistics and the elevation profile (and its CSV);
* :mod:`.export`: GeoJSON and GPX;
* :mod:`._figure_args`, :mod:`.plotting`: the figures (matplotlib, imported when drawing);
* :mod:`.result`: :class:`PlanResult` and :class:`DistanceField`, whose methods call the modules above.

``rmdijkstra.results`` was one module; every name it had is here still.
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_package

if TYPE_CHECKING:  # imported when first used (rmdijkstra._lazy); these imports are for readers and type checkers
    from .._pickling import _CLOUDPICKLING, cloudpickled  # noqa: F401
    from .._pickling import picklable as _picklable  # noqa: F401
    from ._types import DropsUnpicklableSurface as _DropsUnpicklableSurface  # noqa: F401
    from .formats import json_ready
    from .result import DistanceField, PlanResult

__all__ = ["PlanResult", "DistanceField", "json_ready"]

lazy_package(
    __name__,
    {
        # The old module's private names too (the planner and batch imported them), until their imports are updated.
        ".._pickling": ("_CLOUDPICKLING", "cloudpickled", "picklable as _picklable"),
        "._types": ("DropsUnpicklableSurface as _DropsUnpicklableSurface",),
        ".formats": ("json_ready",),
        ".result": ("DistanceField", "PlanResult"),
    },
)
