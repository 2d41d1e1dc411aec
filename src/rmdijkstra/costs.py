"""How a straight plane segment is weighed: one cost object, passed to the roadmap, the search and the refinement.

A cost weighs a batch of segments ``a[e] -> b[e]`` in one vectorised call
and gives a lower bound of every weight, which keeps A* and the pruning of
the complete graph exact. Obstacles, slope limits and other costs (energy,
time) plug in here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import SurfaceError
from .metric import quadrature_lengths
from .surfaces.protocol import Surface, evaluate_height

__all__ = ["SegmentCost", "SurfaceLengthCost", "ChordCost", "ROUNDING_SLACK", "plane_distance"]

#: Relative slack by which lower bounds are shrunk. Plane distances and Gauss
#: sums are exact only to a few ulps; weighing an edge more, or trusting a
#: heuristic a little less, is always safe.
ROUNDING_SLACK = 1e-12

# Pairs weighed per call of the quadrature, so their end points fit in memory.
_WEIGH_CHUNK = 1 << 20


def plane_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean plane distances ``|b[e] - a[e]|``: (E,) for (E, 2) float arrays (or broadcastable)."""
    d = b - a  # on the search's hot path: the callers pass float arrays
    return np.hypot(d[..., 0], d[..., 1])


class SegmentCost:
    """The interface every cost implements.

    Attributes
    ----------
    name : str
        A short label for summaries (``"surface length"``, ``"3-D chord"``).
    surface : Surface
        The surface the segments lie on.
    """

    name = "cost"
    surface: Surface

    def weigh(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Weights of the segments ``a[e] -> b[e]``.

        Parameters
        ----------
        a, b : (E, 2) float

        Returns
        -------
        weights : (E,) float
        """
        raise NotImplementedError

    def lower_bound(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """A lower bound of ``weigh(a, b)``, cheap to evaluate: the plane distance, shrunk by rounding.

        Every cost here is at least the plane length of its segment (h >= I,
        and no chord is shorter than its projection). Broadcasts like
        :func:`plane_distance`.
        """
        distance = plane_distance(a, b)
        distance *= 1.0 - ROUNDING_SLACK  # in place: this runs once per node the lazy search expands
        return distance


@dataclass(frozen=True, eq=False)
class SurfaceLengthCost(SegmentCost):
    """Riemannian weights: the surface length of a segment by Gauss-Legendre quadrature (the paper's Algorithms 1-2).

    Attributes
    ----------
    surface : Surface
    quadrature : int
        Gauss-Legendre order, validated by the caller.
    """

    surface: Surface
    quadrature: int
    name = "surface length"

    def weigh(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        weights = np.empty(len(a))
        for lo in range(0, len(a), _WEIGH_CHUNK):
            hi = lo + _WEIGH_CHUNK
            weights[lo:hi] = quadrature_lengths(self.surface, a[lo:hi], b[lo:hi], self.quadrature)
        return weights


@dataclass(frozen=True, eq=False)
class ChordCost(SegmentCost):
    """The paper's baseline weights: the 3-D Euclidean distance between the lifted end points.

    Attributes
    ----------
    surface : Surface
    """

    surface: Surface
    name = "3-D chord"

    def weigh(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        za = evaluate_height(self.surface, a[:, 0], a[:, 1])
        zb = evaluate_height(self.surface, b[:, 0], b[:, 1])
        d = b - a
        chords = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2 + (zb - za) ** 2)
        if not math.isfinite(chords.sum()):  # heights beyond 1e154 apart overflow (numpy warns)
            bad = int(np.flatnonzero(~np.isfinite(chords))[0])
            raise SurfaceError(f"the surface is too steep to measure: the chord from ({a[bad, 0]:g}, {a[bad, 1]:g}) "
                               f"to ({b[bad, 0]:g}, {b[bad, 1]:g}) overflows")
        return chords
