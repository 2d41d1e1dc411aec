"""Exceptions raised by rmdijkstra.

Every error that a user's input can cause is a subclass of :class:`ValueError`
(bad values) so that ``except ValueError`` catches them, and of
:class:`RMDijkstraError` so that a caller can catch this package's errors alone.
"""

from __future__ import annotations

__all__ = [
    "RMDijkstraError",
    "ExpressionError",
    "GraphTooLargeError",
    "NoPathError",
    "SurfaceError",
]


class RMDijkstraError(Exception):
    """Base class of every error raised by rmdijkstra."""


class ExpressionError(RMDijkstraError, ValueError):
    """A surface expression is malformed or uses something not allowed."""


class SurfaceError(RMDijkstraError, ValueError):
    """A surface's ``height`` or ``gradient`` returned the wrong shape or non-finite values."""


class GraphTooLargeError(RMDijkstraError, MemoryError):
    """Building the requested graph would exceed the memory budget."""


class NoPathError(RMDijkstraError):
    """The graph leaves the start and the goal disconnected.

    Attributes
    ----------
    start, goal : tuple of float
        The plane points that could not be joined.
    """

    def __init__(self, start, goal, hint: str = ""):
        self.start = tuple(float(v) for v in start)
        self.goal = tuple(float(v) for v in goal)
        message = f"no path from start {self.start} to goal {self.goal}"
        if hint:
            message += f": {hint}"
        super().__init__(message)
