"""The bases of the result types, below every module of :mod:`rmdijkstra.results`.

:mod:`~rmdijkstra.results.result` defines :class:`~rmdijkstra.PlanResult` and
:class:`~rmdijkstra.DistanceField` on these bases and imports the modules that draw and write them;
those modules check their arguments against the bases, so that they never import the result back.
"""

from __future__ import annotations

from .._pickling import picklable

__all__ = ["DropsUnpicklableSurface", "PlanResultBase", "DistanceFieldBase", "KINDS"]


class DropsUnpicklableSurface:
    """Pickling support: the ``surface`` and ``obstacles`` fields are kept only where they pickle."""

    def __getstate__(self):
        state = dict(self.__dict__)
        for name in ("surface", "obstacles"):  # a user's lambda does not pickle
            if state.get(name) is not None and not picklable(state[name]):
                state[name] = None
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)  # frozen dataclasses allow this; it is how pickle restores them


class PlanResultBase(DropsUnpicklableSurface):
    """The base of :class:`~rmdijkstra.PlanResult` (and of nothing else): what ``isinstance`` checks."""


class DistanceFieldBase(DropsUnpicklableSurface):
    """The base of :class:`~rmdijkstra.DistanceField` (and of nothing else): what ``isinstance`` checks."""


#: Each result type's base, by the type's name (as messages name it).
KINDS = {"PlanResult": PlanResultBase, "DistanceField": DistanceFieldBase}
