"""The switchback (Finsler) cost: what a segment costs under a slope limit, zig-zagged where it is too steep.

Under a limit of ``theta`` degrees, moving along a plane direction ``d`` at a point costs

    F(x, d) = max( sqrt(|d|^2 + (grad z . d)^2),  max(grad z . d, 0) / sin(uphill),
                   max(-grad z . d, 0) / sin(downhill) ),

the surface length where the segment is gentle, the length of the switchbacks that replace it where it is
steep (:mod:`rmdijkstra.geodesic.switchbacks` finds the path). F is direction-dependent where the uphill
and downhill limits differ: :class:`SwitchbackCost` is then :attr:`~.base.SegmentCost.directed`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..metric import gauss_legendre
from ..surfaces.protocol import evaluate_gradient
from .base import SegmentCost, _blocked

if TYPE_CHECKING:
    from ..limits.obstacles import Obstacles
    from ..limits.slope import SlopeLimit
    from ..surfaces.protocol import Surface

__all__ = ["SwitchbackCost", "finsler_lengths", "F_QUADRATURE"]

#: Gauss-Legendre nodes per segment of the F-length (F has kinks where a segment turns steep: a few suffice).
F_QUADRATURE = 8


def _sines(limit: SlopeLimit) -> tuple[float, float]:
    """The sines of the limit's uphill and downhill angles; 1 where a direction is not limited."""
    return limit.sines


def finsler_lengths(
    surface, a: np.ndarray, b: np.ndarray, limit, order: int = F_QUADRATURE, finite: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """F-lengths of the segments ``a[e] -> b[e]`` and back, by ``order``-point Gauss-Legendre: (E,) each."""
    up, down = _sines(limit)
    t, w = gauss_legendre(order)
    d = b - a
    x = a[:, None, :] + t[None, :, None] * d[:, None, :]
    gx, gy = evaluate_gradient(surface, x[..., 0], x[..., 1], finite=finite)
    rise = gx * d[:, None, 0] + gy * d[:, None, 1]
    surface_speed = np.sqrt(d[:, None, 0] ** 2 + d[:, None, 1] ** 2 + rise**2)
    forward = np.maximum(surface_speed, np.maximum(np.maximum(rise, 0) / up, np.maximum(-rise, 0) / down))
    backward = np.maximum(surface_speed, np.maximum(np.maximum(-rise, 0) / up, np.maximum(rise, 0) / down))
    return forward @ w, backward @ w


@dataclass(frozen=True, eq=False)
class SwitchbackCost(SegmentCost):
    """Edge weights under a slope limit: each segment's F-length (:func:`finsler_lengths`), switchbacks included.

    No segment is closed by its slope (it is zig-zagged instead); segments into impassable terrain or an
    obstacle weigh ``inf``.
    """

    surface: Surface
    limit: SlopeLimit
    obstacles: Obstacles | None = None
    name = "switchback length"

    @property
    def directed(self) -> bool:
        """True unless the limit climbs and descends alike: F-lengths then differ each way."""
        return not self.limit.symmetric

    def weigh_both(self, a, b, finite: bool = True):
        """F-lengths of the segments ``a[e] -> b[e]`` (E, 2) and back, (E,) each; ``inf`` where blocked."""
        forward, backward = np.full(len(a), np.inf), np.full(len(a), np.inf)
        blocked = _blocked(self, a, b)
        open_ = np.ones(len(a), bool) if blocked is None else ~blocked
        if open_.any():
            with np.errstate(invalid="ignore"):
                there, back = finsler_lengths(self.surface, a[open_], b[open_], self.limit, finite=finite)
            forward[open_], backward[open_] = there, back
        bad = ~np.isfinite(forward) | ~np.isfinite(backward)
        forward[bad] = backward[bad] = np.inf
        return forward, backward

    def weigh(self, a, b):
        """F-lengths of the segments ``a[e] -> b[e]`` one way, (E,)."""
        return self.weigh_both(a, b)[0]

    def weigh_or_inf(self, a, b):
        """:meth:`weigh`, ``inf`` (not an error) where the surface is not finite on a segment."""
        return self.weigh_both(a, b, finite=False)[0]
