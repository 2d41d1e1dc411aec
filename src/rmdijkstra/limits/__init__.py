"""What a robot may not do: enter obstacles, or climb and descend too steeply."""

from typing import TYPE_CHECKING

from .._lazy import lazy_package

if TYPE_CHECKING:  # imported when first used (rmdijkstra._lazy); these imports are for readers and type checkers
    from .obstacles import RULE_STEP, Obstacles, as_obstacles
    from .slope import SLOPE_STEP, SLOPE_TOLERANCE, SlopeLimit, as_slope_limit, switchback_cost

__all__ = [
    "Obstacles",
    "as_obstacles",
    "RULE_STEP",
    "SlopeLimit",
    "as_slope_limit",
    "SLOPE_STEP",
    "SLOPE_TOLERANCE",
    "switchback_cost",
]

lazy_package(
    __name__,
    {
        ".obstacles": ("RULE_STEP", "Obstacles", "as_obstacles"),
        ".slope": ("SLOPE_STEP", "SLOPE_TOLERANCE", "SlopeLimit", "as_slope_limit", "switchback_cost"),
    },
)
