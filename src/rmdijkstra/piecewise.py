"""Moved: the grid crossings and cuts to :mod:`rmdijkstra.numerics.piecewise`, the integrator to
:mod:`rmdijkstra.metric`.

A shim for the old path. The piecewise integrator's limits (``_PIECE_ORDER``, ``_MAX_BISECTIONS``,
``_MAX_PIECES``) now live in :mod:`rmdijkstra.metric`; reading or setting them here (as a test's
``monkeypatch.setattr(piecewise, "_MAX_PIECES", 1)`` does) reads or sets metric's.
"""

import sys
import types

from . import metric as _metric
from .metric import curve_integral_piecewise
from .numerics.piecewise import (  # noqa: F401
    _NEWTON_STEPS,
    BRACKET_POINTS_PER_DEGREE,
    SAME_CUT,
    _sorted_lines,
    breaklines,
    creases,
    crossings,
    cut_segments,
    element_crossings,
    element_pieces,
    split_polyline,
)

_BRACKET_POINTS_PER_DEGREE, _SAME_CUT = BRACKET_POINTS_PER_DEGREE, SAME_CUT  # the old private names

__all__ = [
    "breaklines",
    "creases",
    "crossings",
    "cut_segments",
    "split_polyline",
    "element_crossings",
    "curve_integral_piecewise",
]

_INTEGRATOR_LIMITS = frozenset({"_PIECE_ORDER", "_MAX_BISECTIONS", "_MAX_PIECES"})


# metric's value of each limit before it was first set through this module: deleting the name here restores it.
_SET_FROM: dict = {}


class _Shim(types.ModuleType):
    """The module, its integrator limits forwarded to :mod:`rmdijkstra.metric`, where the integrator reads them.

    Setting a limit here sets metric's; deleting it restores metric's value from before (pytest 9.2's
    ``monkeypatch.undo`` deletes what was not in the module's own ``__dict__``: ignoring that left every later
    test in the process with the patched limit).
    """

    def __getattr__(self, name: str):
        if name in _INTEGRATOR_LIMITS:
            return getattr(_metric, name)
        raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")

    def __setattr__(self, name: str, value) -> None:
        if name in _INTEGRATOR_LIMITS:
            _SET_FROM.setdefault(name, getattr(_metric, name))
            setattr(_metric, name, value)
        else:
            super().__setattr__(name, value)

    def __delattr__(self, name: str) -> None:
        if name in _INTEGRATOR_LIMITS:
            if name in _SET_FROM:
                setattr(_metric, name, _SET_FROM.pop(name))
        else:
            super().__delattr__(name)


sys.modules[__name__].__class__ = _Shim
