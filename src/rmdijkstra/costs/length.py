"""The path-length costs: a segment's surface length (the paper's RM weights) and its 3-D chord (the baseline)."""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._held_warnings import warn as held_warn
from .._validation import typed_setting
from ..errors import SurfaceError
from ..metric import ADAPTIVE, quadrature_lengths
from ..surfaces.protocol import Surface, evaluate_height
from .base import WEIGH_CHUNK, SegmentCost

if TYPE_CHECKING:
    from ..limits.obstacles import Obstacles
    from ..limits.slope import SlopeLimit

__all__ = ["SurfaceLengthCost", "ChordCost", "COST_AGREEMENT"]

#: Relative difference between a path's graph cost and its measured length above which a planner
#: warns (surface-length weights only; a sum of 3-D chords is no length estimate). The default
#: order 16 stays within 5e-9 on the paper's scenarios.
COST_AGREEMENT = 1e-6


@dataclass(frozen=True, eq=False)
class SurfaceLengthCost(SegmentCost):
    """Riemannian weights: the surface length of a segment by Gauss-Legendre quadrature (the paper's Algorithms 1-2).

    Attributes
    ----------
    surface : Surface
    quadrature : int or "adaptive"
        Gauss-Legendre order, or ``"adaptive"`` (each edge to a tolerance by
        :func:`~rmdijkstra.metric.adaptive_lengths`), validated by the caller.
    obstacles : Obstacles, optional
    slope_limit : SlopeLimit, optional
    """

    surface: Surface
    quadrature: int | str
    obstacles: Obstacles | None = None
    slope_limit: SlopeLimit | None = None
    name = "surface length"

    def check_path(self, graph_cost: float, length: float, method: str) -> None:
        """Warn where the path's graph cost and its measured length differ by more than :data:`COST_AGREEMENT`.

        A fixed Gauss-Legendre order sees the surface only at its nodes: an edge
        that steps over a thin feature (a wall between two nodes) weighs far
        less than its length, and the search picks exactly such edges. The
        method is the paper's, so it is kept, and this says so and names the remedy.
        """
        if not length > 0 or abs(graph_cost - length) <= COST_AGREEMENT * length:
            return
        if self.quadrature == ADAPTIVE:
            why = (
                "even with adaptive quadrature: an edge's estimate did not converge (the surface is not smooth "
                "along it) or stepped over a feature thinner than its panels' nodes"
            )
        else:
            remedy = typed_setting("quadrature", ADAPTIVE)
            why = (
                f"Gauss-Legendre order {self.quadrature} misjudges some of its edges (it sees the surface only at "
                f"its nodes, and steps over a feature between them, such as a thin wall), so the path may be far "
                f"from the shortest; use {remedy} to weigh each edge to a tolerance"
            )
        held_warn(
            f"{method}: the path's graph cost, {graph_cost:.10g}, and its measured length, {length:.10g}, "
            f"differ by {abs(graph_cost - length) / length:.2g} relative, {why}"
        )

    def _weigh(self, a: np.ndarray, b: np.ndarray, finite: bool) -> np.ndarray:
        weights = np.empty(len(a))
        for lo in range(0, len(a), WEIGH_CHUNK):
            hi = lo + WEIGH_CHUNK
            weights[lo:hi] = quadrature_lengths(self.surface, a[lo:hi], b[lo:hi], self.quadrature, finite)
        return weights


@dataclass(frozen=True, eq=False)
class ChordCost(SegmentCost):
    """The paper's baseline weights: the 3-D Euclidean distance between the lifted end points.

    Attributes
    ----------
    surface : Surface
    obstacles : Obstacles, optional
    slope_limit : SlopeLimit, optional
    """

    surface: Surface
    obstacles: Obstacles | None = None
    slope_limit: SlopeLimit | None = None
    name = "3-D chord"

    def _weigh(self, a: np.ndarray, b: np.ndarray, finite: bool) -> np.ndarray:
        za = evaluate_height(self.surface, a[:, 0], a[:, 1], finite=finite)
        zb = evaluate_height(self.surface, b[:, 0], b[:, 1], finite=finite)
        d = b - a
        # Heights beyond 1e154 apart overflow the square: the SurfaceError below says so, numpy's warning would first.
        with np.errstate(over="ignore"), np.errstate(invalid="ignore") if not finite else contextlib.nullcontext():
            chords = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2 + (zb - za) ** 2)
        if math.isfinite(chords.sum()):  # the hot path: one sum
            return chords
        singular = ~(np.isfinite(za) & np.isfinite(zb))  # none unless finite is false: the heights were checked
        chords[singular] = np.inf
        overflowed = ~np.isfinite(chords) & ~singular
        if overflowed.any():  # heights beyond 1e154 apart overflow
            bad = int(np.flatnonzero(overflowed)[0])
            raise SurfaceError(
                f"the surface is too steep to measure: the chord from ({a[bad, 0]:g}, {a[bad, 1]:g}) "
                f"to ({b[bad, 0]:g}, {b[bad, 1]:g}) overflows"
            )
        return chords
