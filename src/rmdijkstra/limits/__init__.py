"""What a robot may not do: enter obstacles (and, to come, climb too steeply)."""

from .obstacles import RULE_STEP, Obstacles, as_obstacles

__all__ = ["Obstacles", "as_obstacles", "RULE_STEP"]
