"""Exceptions raised by rmdijkstra.

Every error that a user's input can cause is an :class:`RMDijkstraError`, so
that a caller can catch this package's errors alone; a bad value is also a
:class:`ValueError` and a value of the wrong type also a :class:`TypeError`,
so that the standard ``except`` clauses catch them too. Every warning is an
:class:`RMDijkstraWarning`.
"""

from __future__ import annotations

import os
import signal
import sys
from types import FrameType

__all__ = [
    "RMDijkstraError",
    "InvalidValueError",
    "InvalidTypeError",
    "RMDijkstraWarning",
    "ExpressionError",
    "GraphTooLargeError",
    "NoPathError",
    "SurfaceError",
    "MissingExtraError",
    "RasterError",
    "Interrupted",
    "Terminated",
    "warning_level",
]

_PACKAGE = os.path.dirname(os.path.abspath(__file__))


class RMDijkstraError(Exception):
    """Base class of every error raised by rmdijkstra."""


class InvalidValueError(RMDijkstraError, ValueError):
    """A parameter has a value the function cannot use (the message names both)."""


class InvalidTypeError(RMDijkstraError, TypeError):
    """A parameter is of a type the function cannot use (the message names both)."""


class RMDijkstraWarning(RuntimeWarning):
    """Base class of every warning rmdijkstra issues (a result was returned, but read the message)."""


class ExpressionError(RMDijkstraError, ValueError):
    """A surface expression is malformed or uses something not allowed."""


class SurfaceError(RMDijkstraError, ValueError):
    """A surface's ``height`` or ``gradient`` returned the wrong shape or non-finite values.

    ``point`` is the plane point ``(x, y)`` of the first non-finite value, where there was one (else None).
    """

    def __init__(self, message: str, point: tuple[float, float] | None = None) -> None:
        super().__init__(message)
        self.point = point

    def __reduce__(self):  # back from a worker process with its point (and any index a batch gave it)
        return _rebuilt, (type(self), self.args), self.__dict__


class MissingExtraError(RMDijkstraError, ImportError):
    """An optional feature needs a package that is not installed (the message names the extra to install)."""


class RasterError(RMDijkstraError, ValueError):
    """A raster file is missing, unreadable, or not a raster this can use (the message names the file)."""


class GraphTooLargeError(RMDijkstraError, MemoryError):
    """Building the requested graph would exceed the memory budget."""


class NoPathError(RMDijkstraError):
    """The graph leaves the start and the goal disconnected.

    Attributes
    ----------
    start, goal : tuple of float
        The plane points that could not be joined.
    hint : str
        What to raise to join them.
    """

    def __init__(self, start, goal, hint: str = ""):
        self.start = tuple(float(v) for v in start)
        self.goal = tuple(float(v) for v in goal)
        self.hint = hint
        message = f"no path from start {self.start} to goal {self.goal}"
        if hint:
            message += f": {hint}"
        super().__init__(message)

    def __reduce__(self):  # back from a worker process: its message as it is now, and its attributes
        # The attributes as the state, set once the error exists: a batch's .results holds the error itself.
        return _rebuilt, (type(self), self.args), self.__dict__


class Interrupted(KeyboardInterrupt):
    """A batch stopped by Ctrl-C, with what had finished: a :class:`KeyboardInterrupt`, so ordinary handling works.

    Attributes
    ----------
    results : list
        One entry per item, in the items' order: a finished item's result (or, for one that failed, its
        exception), None for an item that had not finished.
    done : list of int
        The indices of the finished items, ascending (a pool finishes them out of order).
    index : int or None
        The first item that had not finished (where a serial run stopped), None if every one had.
    signum : int
        The signal that stopped it: SIGINT (Ctrl-C), or SIGTERM under the command line.
    """

    signum = int(signal.SIGINT)
    #: How the stop is said in a message.
    verb = "interrupted"

    def __init__(self, message: str = "", results: list | None = None, done=(), index: int | None = None) -> None:
        super().__init__(message or self.verb)
        self.results = [] if results is None else results
        self.done = list(done)
        self.index = index

    def __reduce__(self):
        return _rebuilt, (type(self), self.args), self.__dict__


class Terminated(Interrupted):
    """SIGTERM arrived while the command line ran (it turns the signal into this, so the same cleanup runs)."""

    signum = int(getattr(signal, "SIGTERM", 15))
    verb = "terminated"


def _rebuilt(cls, args):
    """An error unpickled without calling its ``__init__`` (whose parameters are not its ``args``)."""
    error = BaseException.__new__(cls)
    error.args = args
    return error


def warning_level() -> int:
    """The ``stacklevel`` that makes a warning point at the user's line: the first frame outside rmdijkstra.

    Call it as ``warnings.warn(message, RMDijkstraWarning, stacklevel=warning_level())``.
    """
    frame: FrameType | None = sys._getframe(1)  # the function that is about to warn
    level = 1
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(_PACKAGE + os.sep):
        frame = frame.f_back
        level += 1
    return level
