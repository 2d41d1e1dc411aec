"""Slope limits: how steeply a robot may climb and descend.

The slope along a path in plane direction ``u`` (a unit vector) is the
directional derivative ``g = grad z . u``; climbing, ``g > 0``. A limit of
``theta`` degrees allows ``-tan(downhill) <= g <= tan(uphill)`` everywhere on
the path.

A straight segment is checked at points no further apart than its step
(:data:`SLOPE_STEP` of the workspace's longer side, and on a raster half a
cell), and between each two by the cubic that matches the slope and its rate
of change ``u^T H u`` at both (Hermite): its largest value on the piece is
found in closed form. A steep stretch between two points is therefore found
unless it is narrower than the step and invisible to both points' second
derivatives. The limit is met to :data:`SLOPE_TOLERANCE` relative, so that a
path at exactly the limit (a switchback) is not refused for rounding.

Where the straight climb is too steep, the shortest feasible path zig-zags at
the limit: climbing ``dz`` takes at least ``dz / sin(uphill)`` of surface
length, and switchbacks reach that bound (:func:`switchback_cost`).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, replace

import numpy as np

from .._validation import _short, shown
from ..errors import InvalidTypeError, InvalidValueError
from ..surfaces.protocol import evaluate_gradient, evaluate_hessian
from ._along import chunks, pieces_per_segment, points_along

__all__ = ["SlopeLimit", "as_slope_limit", "steepest_degrees", "SLOPE_STEP", "SLOPE_TOLERANCE", "switchback_cost"]

#: A segment's slope is checked at points this fraction of the workspace's longer side apart at most.
SLOPE_STEP = 1.0 / 512
#: On a raster, also at most this fraction of a cell apart.
CELL_FRACTION = 0.5
#: Relative slack on the limit's tangent: a slope at the limit to within rounding is allowed.
SLOPE_TOLERANCE = 1e-9
# Every segment is checked at this many pieces at least (its ends and its middle, at the least).
_LEAST_PIECES = 2


@dataclass(frozen=True)
class SlopeLimit:
    """The steepest climb and descent allowed, in degrees (0 < limit < 90).

    Attributes
    ----------
    uphill, downhill : float or None
        Degrees; None where that way is not limited.
    step : float
        Plane distance between the points at which a segment is checked (NaN until :meth:`checked_in`).
    """

    uphill: float | None
    downhill: float | None
    step: float

    @property
    def symmetric(self) -> bool:
        """True where climbing and descending are limited alike (the graphs stay undirected)."""
        return self.uphill == self.downhill

    @property
    def tan_uphill(self) -> float:
        """The steepest gradient allowed uphill, ``tan(uphill)``; ``inf`` where climbing is not limited."""
        return math.inf if self.uphill is None else math.tan(math.radians(self.uphill))

    @property
    def tan_downhill(self) -> float:
        """The steepest gradient allowed downhill, ``tan(downhill)``; ``inf`` where descending is not limited."""
        return math.inf if self.downhill is None else math.tan(math.radians(self.downhill))

    @property
    def held_tangents(self) -> tuple[float, float]:
        """``(tan(uphill), tan(downhill))`` as the limit is held: :data:`SLOPE_TOLERANCE` above it (the rounding
        of a path driven at the limit passes); ``inf`` where a direction is not limited."""
        return self.tan_uphill * (1 + SLOPE_TOLERANCE), self.tan_downhill * (1 + SLOPE_TOLERANCE)

    @property
    def sines(self) -> tuple[float, float]:
        """``(sin(uphill), sin(downhill))``: surface length per unit of rise at the limit; 1 where a direction
        is not limited. The switchback cost divides a rise by them."""
        up, down = (
            1.0 if degrees is None else math.sin(math.radians(degrees)) for degrees in (self.uphill, self.downhill)
        )
        return up, down

    def __str__(self) -> str:
        if self.symmetric:
            return f"slopes up to {self.uphill:g} deg"
        said = [
            f"{way} up to {limit:g} deg"
            for way, limit in (("climbs", self.uphill), ("descents", self.downhill))
            if limit is not None
        ]
        return ", ".join(said)

    def steepest(self, surface, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The steepest climb and descent along each segment ``a[e] -> b[e]``, as tangents.

        Parameters
        ----------
        surface : Surface
        a, b : (E, 2) float

        Returns
        -------
        climb, descent : (E,) float
            ``max(g)`` and ``max(-g)`` over the segment, ``g`` the directional
            slope from ``a`` to ``b``; at least 0 (a segment of no length has none).
        """
        a, b = np.asarray(a, float), np.asarray(b, float)
        climb, descent = np.zeros(len(a)), np.zeros(len(a))
        d = b - a
        length = np.hypot(d[:, 0], d[:, 1])
        moving = np.flatnonzero(length > 0)
        if not len(moving):
            return climb, descent
        a, b, d, length = a[moving], b[moving], d[moving], length[moving]
        pieces = pieces_per_segment(a, b, self.step, _LEAST_PIECES)
        for part in chunks(pieces):
            up, down = _steepest_on(surface, a[part], b[part], d[part] / length[part, None], length[part], pieces[part])
            climb[moving[part]], descent[moving[part]] = up, down
        return climb, descent

    def allowed(self, surface, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(E,) bool each: which segments may be driven from ``a`` to ``b``, and which from ``b`` to ``a``."""
        climb, descent = self.steepest(surface, a, b)
        up, down = self.held_tangents
        return (climb <= up) & (descent <= down), (descent <= up) & (climb <= down)

    def checked_in(self, bounds, spacing=None) -> SlopeLimit:
        """The limit, checked at points :data:`SLOPE_STEP` of the longer side of ``bounds`` (xmin, xmax, ymin,
        ymax) apart, and at most :data:`CELL_FRACTION` of the smallest of a raster's ``spacing`` (2,)."""
        if bounds is None:
            raise InvalidValueError(
                f"{shown('bounds')} are needed with a slope limit: it is checked at points a "
                "fraction of the workspace apart"
            )
        step = SLOPE_STEP * float(max(bounds[1] - bounds[0], bounds[3] - bounds[2]))
        if spacing is not None:
            step = min(step, CELL_FRACTION * float(np.min(spacing)))
        return replace(self, step=step)

    def too_steep(self, surface, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(same shape) bool: where the straight climb (or descent) up the gradient is beyond the limit, so that
        a robot must cross it slantwise or zig-zag."""
        gx, gy = evaluate_gradient(surface, np.asarray(x, float), np.asarray(y, float))
        return np.hypot(gx, gy) > min(self.held_tangents)


def steepest_degrees(limit: SlopeLimit, surface, vertices: np.ndarray) -> dict[str, float]:
    """The steepest climb and descent along a plane polyline (m, 2), in degrees, checked as its edges were:
    ``{"steepest_climb": ..., "steepest_descent": ...}``."""
    vertices = np.asarray(vertices, float)
    if len(vertices) < 2:
        return {"steepest_climb": 0.0, "steepest_descent": 0.0}
    climb, descent = limit.steepest(surface, vertices[:-1], vertices[1:])
    return {
        "steepest_climb": math.degrees(math.atan(float(climb.max()))),
        "steepest_descent": math.degrees(math.atan(float(descent.max()))),
    }


def _steepest_on(surface, a, b, u, length, pieces):
    """:meth:`SlopeLimit.steepest` for one chunk of segments of positive length."""
    owner, _, points = points_along(a, b, pieces)
    gx, gy = evaluate_gradient(surface, points[:, 0], points[:, 1])
    hxx, hxy, hyy = evaluate_hessian(surface, points[:, 0], points[:, 1])
    ux, uy = u[owner, 0], u[owner, 1]
    slope = gx * ux + gy * uy  # g at each point
    bend = hxx * ux * ux + 2 * hxy * ux * uy + hyy * uy * uy  # dg/ds, s the plane arc length
    # Each piece: from point p to p + 1 of the same segment.
    start = np.flatnonzero(np.r_[owner[1:] == owner[:-1], False])
    h = (length / pieces)[owner[start]]
    high, low = _hermite_extremes(slope[start], slope[start + 1], h * bend[start], h * bend[start + 1])
    climb = np.zeros(len(a))
    descent = np.zeros(len(a))
    np.maximum.at(climb, owner[start], high)
    np.maximum.at(descent, owner[start], -low)
    return climb, descent


def _hermite_extremes(g0, g1, m0, m1):
    """The largest and smallest value on [0, 1] of the cubics with values g0, g1 and slopes m0, m1 at 0 and 1."""
    c1 = m0
    c2 = 3 * (g1 - g0) - 2 * m0 - m1
    c3 = 2 * (g0 - g1) + m0 + m1
    high, low = np.maximum(g0, g1), np.minimum(g0, g1)
    # Critical points: 3 c3 t^2 + 2 c2 t + c1 = 0.
    qa, qb, qc = 3 * c3, 2 * c2, c1
    disc = qb * qb - 4 * qa * qc
    real = disc >= 0
    root = np.sqrt(np.where(real, disc, 0.0))
    # The stable pair of roots: q = -(b + sign(b) sqrt(disc)) / 2, t = q / a and c / q.
    q = -0.5 * (qb + np.copysign(root, qb))
    with np.errstate(divide="ignore", invalid="ignore"):
        candidates = (np.where(qa != 0, q / qa, np.nan), np.where(q != 0, qc / q, np.nan))
    for t in candidates:
        inside = real & np.isfinite(t) & (t > 0) & (t < 1)
        value = np.where(inside, g0 + t * (c1 + t * (c2 + t * c3)), g0)
        high, low = np.maximum(high, value), np.minimum(low, value)
    return high, low


def switchback_cost(surface_length: np.ndarray, rise: np.ndarray, limit: SlopeLimit) -> np.ndarray:
    """The least surface length of a path that gains ``rise`` (negative: loses) at most at the limit's slope.

    ``max(surface_length, rise / sin(uphill))`` climbing and ``max(surface_length, -rise / sin(downhill))``
    descending: a straight piece within the limit costs its length, a steeper one the switchbacks that
    replace it. (E,) float each.
    """
    up, down = limit.sines
    return np.maximum(surface_length, np.where(rise >= 0, rise / up, -rise / down))


def _degrees(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidTypeError(f"{shown(name)} must be a number of degrees, got {_short(value)}")
    value = float(value)
    if not (0.0 < value < 90.0):
        raise InvalidValueError(f"{shown(name)} must be between 0 and 90 degrees (exclusive), got {value:g}")
    return value


def as_slope_limit(max_slope=None, max_uphill=None, max_downhill=None) -> SlopeLimit | None:
    """The user's slope limits, checked: None where none is given.

    ``max_slope`` limits climbs and descents alike; ``max_uphill`` and
    ``max_downhill`` set either on its own (overriding ``max_slope`` for it).
    Its step is not yet known (:meth:`SlopeLimit.checked_in` sets it).
    """
    if max_slope is None and max_uphill is None and max_downhill is None:
        return None
    both = None if max_slope is None else _degrees(max_slope, "max_slope")
    uphill = both if max_uphill is None else _degrees(max_uphill, "max_uphill")
    downhill = both if max_downhill is None else _degrees(max_downhill, "max_downhill")
    return SlopeLimit(uphill, downhill, math.nan)
