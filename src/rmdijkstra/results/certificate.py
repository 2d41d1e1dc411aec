"""A lower bound on the length of every path from start to goal: two geodesic discs that do not meet.

Geodesics shot from the start in every plane direction (a fan of rays, parametrised by their 3-D arc length
t) sweep the disc ``d <= T`` about it (every point that near is reached by a shortest ray), and the edge of
that disc, where ``d = T``, lies on the front ``t = T``: on the outer envelope of the front, the boundary of
the unbounded region the front leaves (where rays round either side of a hill have met, the front folds
inside the disc, and its folds are not on the envelope). So a path from the start is at least T long where
it crosses the envelope. The same about the goal. Where the two envelopes, of radii ``T_s`` and ``T_g``, do
not meet, and neither holds the other's centre, every path from start to goal crosses the first before it
last crosses the second, so it is at least ``T_s + T_g`` long. The radii are grown together towards half
the result's length each, as far as the envelopes keep apart.

Measured, not proven: how far the front strays from the polygon through its rays' ends (each edge's
sagitta, measured by the ray through its middle) and the rays' integration error (against a run at a looser
tolerance). Their sum is the gap the two envelopes must keep, edge by edge; the edges that hold them apart
are bisected (rays through their quarters) for a few rounds, so that the gap left is small.

The surface must be smooth where the rays go (a gradient and Hessian everywhere within the result's length
of either end, as analytic surfaces have): a raster, whose heights stop at its edges and whose bilinear
spline creases, gets no discs here (:func:`certify_result` gives it the bounds that hold everywhere, and says
so). Obstacles and slope limits are left out of the discs: the bound is the free surface's, which holds for the
paths they allow too, loosely.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.spatial.distance import cdist

from .._validation import as_point, as_positive_float
from ..errors import SurfaceError
from ..surfaces.protocol import evaluate_gradient, evaluate_height, evaluate_hessian

__all__ = ["Certificate", "certify", "certify_result"]

#: Rays shot round each end at first (each edge's middle ray as many again), evenly spaced in plane direction.
FIRST_RAYS = 128
#: Rounds of cutting the front edges that hold the discs apart (at most this many per fan and round) ...
REFINING_ROUNDS, REFINED_EDGES = 3, 8
#: ... into pieces whose sagittas (a quarter of the edge's for each halving) reach this fraction of the length,
#: at most this many pieces an edge and round.
MARGIN_RTOL, MOST_PIECES = 1e-7, 64
#: No more rays than this about either end (the cost of a certificate is its rays' integration): where the
#: edges to cut would take more, fewer are cut, and the bound is what the rays shot give.
MOST_RAYS = 1600
#: ... nor more rays times integration steps kept in all (each ray's dense output holds 7 coefficients of its 4
#: states a step: 2e6 is about 450 MB): steep short waves take thousands of steps a ray.
MOST_RAY_STEPS = 2_000_000
#: ... nor evaluate the surface at more points than this about either end, each weighed by its cost
#: (:func:`_point_cost`; four-peaks' certificate takes about 5e6 a fan; a differenced gradient, or steep short
#: waves, would take minutes: no bound then, and why).
MOST_POINT_EVALUATIONS = 20_000_000
#: What a bound stands on (``Certificate.by``): the discs, or a bound that holds on any surface under any rule.
BY_DISCS = "geodesic discs"
BY_CHORD = "the straight line in space between the ends"
BY_CLIMB = "the rise at the steepest slope allowed"
#: The bounds that hold everywhere are shaved by this fraction: on a plane under a slope limit the climb's bound
#: is the switchback path's own length, and a bound an ulp above the measured length would claim too much.
FLOOR_ROUNDING = 8 * np.finfo(float).eps
#: Where a bound that holds everywhere is within this fraction of the route's length, no discs are grown: they
#: are tight to about 1e-8 (1.6e-8 to 2.7e-8 on the paper's scenarios), so they could not certify it better.
FLOOR_ENOUGH = 1e-9
#: The rays' integration (DOP853) tolerances: the one used, and the looser one that estimates its error.
ODE_RTOL, ODE_LOOSE_RTOL = 1e-12, 1e-10


@dataclass(frozen=True)
class Certificate:
    """A lower bound on the length of every path from start to goal (:func:`certify`).

    Attributes
    ----------
    lower_bound : float or None
        The bound: ``T_s + T_g`` where the discs give it (``by`` is :data:`BY_DISCS`), else the best of the
        bounds that hold everywhere (:func:`certify_result`); None where there is none (``reason`` says why).
        The fields from ``radii`` to ``reason`` describe the discs whichever bound won (zeros where none were
        grown: a raster).
    radii : (float, float)
        The discs' radii about the start and the goal.
    rays : (int, int)
        Rays shot about each (the edges' middle rays included).
    gap : float
        Where the fronts come closest, their plane distance ...
    margin : float
        ... and what it had to exceed there: the two edges' sagittas and integration errors.
    reason : str
        What stopped the discs short of the result's length ("" where nothing did), why there are none or no
        bound, and whether the bound was held at the measured length.
    leaves_out : str
        What the bound does not see ("" where nothing): obstacles, a raster's no-data, a slope limit (which the
        climb's bound does see). The bound holds all the same, since a rule only takes paths away, but it is loose by
        as much as the rules lengthen the shortest path (:func:`certify_result`).
    by : str
        What the bound stands on: :data:`BY_DISCS`, :data:`BY_CHORD` or :data:`BY_CLIMB` (the largest of
        those :func:`certify_result` found); "" where there is none.
    """

    lower_bound: float | None
    radii: tuple[float, float]
    rays: tuple[int, int]
    gap: float
    margin: float
    reason: str
    leaves_out: str = ""
    by: str = ""

    def to_dict(self) -> dict:
        """The attributes, JSON-ready (lists for the pairs)."""
        record = asdict(self)
        record["radii"], record["rays"] = list(self.radii), list(self.rays)
        return record


class _TooCostly(Exception):
    """The rays' integration passed :data:`MOST_POINT_EVALUATIONS`."""


#: What a point's gradient and Hessian cost, in gradient calls, where the surface has no Hessian (central
#: differences of the gradient) and where its gradient is itself differenced (12 height calls each).
HESSIAN_BY_DIFFERENCES, GRADIENT_BY_DIFFERENCES = 5, 12


def _point_cost(surface) -> int:
    """The surface's cost per point of the rays' integration, in analytic gradient-and-Hessian evaluations."""
    cost = 1 if callable(getattr(surface, "hessian", None)) else HESSIAN_BY_DIFFERENCES
    differenced = getattr(surface, "has_gradient", True) is False  # a FunctionSurface's central differences
    return cost * (GRADIENT_BY_DIFFERENCES if differenced else 1)


def _rates(surface, n: int, spent: list[int]):
    """The geodesic equation on the graph z = f(x, y) at unit 3-D speed, for n rays (state x, y, vx, vy):
    x'' = -grad f (v^T H v) / (1 + |grad f|^2). ``spent[0]`` counts the points evaluated, and the integration
    stops (:class:`_TooCostly`) past :data:`MOST_POINT_EVALUATIONS`."""
    cost = n * _point_cost(surface)

    def rates(_t, state):
        spent[0] += cost
        if spent[0] > MOST_POINT_EVALUATIONS:
            raise _TooCostly
        x, y, vx, vy = state.reshape(4, n)
        gx, gy = evaluate_gradient(surface, x, y, finite=False)
        hxx, hxy, hyy = evaluate_hessian(surface, x, y)
        bend = (hxx * vx * vx + 2.0 * hxy * vx * vy + hyy * vy * vy) / (1.0 + gx * gx + gy * gy)
        return np.concatenate([vx, vy, -bend * gx, -bend * gy])

    return rates


class _Fan:
    """Geodesics from ``centre`` in plane directions, integrated to arc length ``radius``.

    ``angles`` (2N,) sorted in [0, 2 pi): the even ones are the front's vertices, each odd one the ray through
    the middle of the edge from the vertex before it to the next (the last edge closes the front). Cutting an
    edge into pieces (:meth:`subdivide`) adds an even number of rays inside it: its middle ray becomes a vertex,
    and the parity of every later ray holds.
    """

    def __init__(self, surface, centre, radius: float) -> None:
        self.surface, self.centre, self.radius = surface, np.asarray(centre, float), float(radius)
        self.angles = np.empty(0)
        self.ray_steps = 0  # rays times the steps of their dense outputs, kept
        self.spent = [0]  # points at which the surface was evaluated
        self.too_costly = False
        self._batches: list[tuple[np.ndarray, Any, Any]] = []  # (angles, tight solution, loose solution)
        vertices = 2 * np.pi * np.arange(FIRST_RAYS) / FIRST_RAYS
        self.ok = self._shoot(np.sort(np.r_[vertices, vertices + np.pi / FIRST_RAYS]))

    def _solve(self, angles: np.ndarray, rtol: float):
        """The rays' dense solution, or None where the integration failed or a ray met a singular point (its
        gradient or Hessian not finite)."""
        try:
            return self._integrated(angles, rtol)
        except SurfaceError:
            return None
        except _TooCostly:
            self.too_costly = True
            return None

    def _integrated(self, angles: np.ndarray, rtol: float):
        n = len(angles)
        u = np.column_stack([np.cos(angles), np.sin(angles)])
        cx, cy = np.full(n, self.centre[0]), np.full(n, self.centre[1])
        gx, gy = evaluate_gradient(self.surface, cx, cy)
        speed = np.sqrt(1.0 + (gx * u[:, 0] + gy * u[:, 1]) ** 2)  # a plane speed of 1 / speed: unit in 3-D
        state = np.concatenate([cx, cy, u[:, 0] / speed, u[:, 1] / speed])
        scale = max(1.0, float(np.max(np.abs(self.centre))))
        with np.errstate(all="ignore"):
            solved = solve_ivp(
                _rates(self.surface, n, self.spent),
                (0.0, self.radius),
                state,
                method="DOP853",
                rtol=rtol,
                atol=rtol * scale,
                dense_output=True,
            )
        return solved.sol if solved.success else None

    def _shoot(self, angles: np.ndarray) -> bool:
        tight, loose = self._solve(angles, ODE_RTOL), self._solve(angles, ODE_LOOSE_RTOL)
        if tight is None or loose is None:
            return False
        self._batches.append((angles, tight, loose))
        self.ray_steps += len(angles) * (len(tight.ts) + len(loose.ts))
        self.angles = np.sort(np.r_[self.angles, angles])
        return True

    def subdivide(self, edges: np.ndarray, pieces: np.ndarray) -> bool:
        """Cut each of the front's ``edges`` (indices of their first vertices) into ``pieces`` (powers of 2, each
        >= 2) of equal angle, each with its middle ray: the edge's middle ray becomes a vertex."""
        n = len(self.angles) // 2
        added = []
        for edge, count in zip(edges.tolist(), pieces.tolist()):  # a loop over the few edges cut, not over rays
            low = self.angles[2 * edge]
            high = self.angles[2 * edge + 2] if edge + 1 < n else 2 * np.pi
            vertices = np.arange(1, count)
            vertices = vertices[vertices != count // 2]  # (the edge's middle ray, shot already)
            added += [low + (high - low) * vertices / count, low + (high - low) * (np.arange(count) + 0.5) / count]
        return self._shoot(np.sort(np.concatenate(added))) if added else True

    def states(self, t, loose: bool = False) -> np.ndarray:
        """(4, 2N, ...) x, y, vx, vy of every ray at arc lengths ``t`` (a float, or an array)."""
        t = np.asarray(t, float)
        out = np.empty((4, len(self.angles), *t.shape))
        for batch, tight_solution, loose_solution in self._batches:
            where = np.searchsorted(self.angles, batch)
            values = (loose_solution if loose else tight_solution)(t)
            out[:, where] = values.reshape(4, len(batch), *t.shape)
        return out

    def front(self, t: float):
        """At arc length ``t``: the front's vertices (N, 2); each edge's margin (N,), its sagitta (the middle ray
        against the edge's middle) and the integration error at its ends and middle; the outer envelope (a
        shapely Polygon, its holes filled), None where a ray's position is not finite; and which edges touch it."""
        import shapely

        x, y = self.states(t)[:2]
        loose_x, loose_y = self.states(t, loose=True)[:2]
        points = np.column_stack([x, y])
        error = np.hypot(x - loose_x, y - loose_y)
        vertices, middles = points[0::2], points[1::2]
        ends = np.roll(vertices, -1, axis=0)
        sagitta = np.linalg.norm(middles - 0.5 * (vertices + ends), axis=1)
        margin = sagitta + np.maximum.reduce([error[0::2], np.roll(error[0::2], -1), error[1::2]])
        if not np.all(np.isfinite(points)):
            return vertices, margin, sagitta, None, np.zeros(len(vertices), bool)
        ring = shapely.LinearRing(vertices)
        if ring.is_simple:
            envelope = shapely.Polygon(ring)
            touching = np.ones(len(vertices), bool)
        else:  # folded: the union of the faces it bounds, holes filled, is what it leaves outside
            faces = shapely.get_parts(shapely.polygonize(shapely.get_parts(shapely.node(ring))))
            outline = shapely.unary_union(faces)
            outline = (
                max(shapely.get_parts(outline), key=lambda part: part.area)
                if outline.geom_type != "Polygon"
                else outline
            )
            envelope = shapely.Polygon(outline.exterior)
            edges = shapely.linestrings(np.stack([vertices, ends], axis=1))
            scale = max(1.0, float(np.max(np.abs(vertices))))
            touching = shapely.dwithin(edges, envelope.exterior, 1e-9 * scale)
        return vertices, margin, sagitta, envelope, touching


@dataclass
class _Apart:
    """The discs of radii (t_s, t_g) tried: whether they keep apart (else ``why`` not), where they come
    closest, and the edges that hold them apart (those whose slack is within a margin of the smallest)."""

    apart: bool
    why: str
    gap: float = 0.0
    margin: float = np.inf
    edges: tuple[np.ndarray, np.ndarray] = (np.empty(0, int), np.empty(0, int))
    sagittas: tuple[np.ndarray, np.ndarray] = (np.empty(0), np.empty(0))  # every edge's, per front

    @property
    def slack(self) -> float:
        """How far the fronts keep apart beyond their margins where they come closest (< 0: they met)."""
        return self.gap - self.margin


#: Why two discs are not apart.
UNDEFINED = "a ray left the surface (its gradient or Hessian is not finite there)"
MET = "the discs' fronts met, within their sagittas and integration errors"
NESTED = "one disc holds the other's centre"


def _closest_edges(a, ia, margin_a, b, ib, margin_b):
    """Between the edges ``ia`` of the front ``a`` and ``ib`` of ``b`` (vertices (N, 2), edge k from vertex k to
    the next): (slack (len(ia), len(ib)), the plane distance less both edges' margins, inf where it cannot be
    the smallest; the distances, inf alike). Only the pairs that could hold the smallest are measured."""
    import shapely

    a0, a1, b0, b1 = a[ia], np.roll(a, -1, axis=0)[ia], b[ib], np.roll(b, -1, axis=0)[ib]
    ma, mb = margin_a[ia], margin_b[ib]
    vertex = cdist(a0, b0)  # at least each pair of edges' distance (their first vertices are on them) ...
    ceiling = vertex - ma[:, None] - mb[None, :]
    floor = ceiling - np.linalg.norm(a1 - a0, axis=1)[:, None] - np.linalg.norm(b1 - b0, axis=1)[None, :]
    i, j = np.nonzero(floor <= ceiling.min())  # ... and at most that less both lengths: the rest are further
    slack = np.full(vertex.shape, np.inf)
    distance = np.full(vertex.shape, np.inf)
    distance[i, j] = shapely.distance(
        shapely.linestrings(np.stack([a0[i], a1[i]], axis=1)), shapely.linestrings(np.stack([b0[j], b1[j]], axis=1))
    )
    slack[i, j] = distance[i, j] - ma[i] - mb[j]
    return slack, distance


def _apart(fan_s: _Fan, fan_g: _Fan, t_s: float, t_g: float) -> _Apart:
    import shapely

    a, margin_a, sagitta_a, envelope_a, on_a = fan_s.front(t_s)
    b, margin_b, sagitta_b, envelope_b, on_b = fan_g.front(t_g)
    if envelope_a is None or envelope_b is None:
        return _Apart(False, UNDEFINED)
    # Only the edges on the envelopes bound the discs (a fold's edges lie inside its own disc).
    ia, ib = np.flatnonzero(on_a), np.flatnonzero(on_b)
    if not (len(ia) and len(ib)):  # (an envelope that no edge touches: its geometry went wrong)
        return _Apart(False, UNDEFINED)
    slack, distance = _closest_edges(a, ia, margin_a, b, ib, margin_b)
    i, j = np.unravel_index(int(np.argmin(slack)), slack.shape)
    near = slack[i, j] + max(margin_a.max(), margin_b.max())
    by_a, by_b = slack.min(axis=1), slack.min(axis=0)

    def closest(on, by):  # the edges (original ids) whose slack is within ``near`` of the smallest, fewest first
        order = np.argsort(by)
        return np.sort(on[order[by[order] <= near][:REFINED_EDGES]])

    edges = (closest(ia, by_a), closest(ib, by_b))
    gap, margin = float(distance[i, j]), float(margin_a[ia[i]] + margin_b[ib[j]])
    if slack[i, j] <= 0:
        return _Apart(False, MET, gap, margin, edges, (sagitta_a, sagitta_b))
    # Two closed curves that do not meet are nested or apart: apart when neither holds the other's centre.
    if envelope_a.contains(shapely.Point(fan_g.centre)) or envelope_b.contains(shapely.Point(fan_s.centre)):
        return _Apart(False, NESTED, gap, margin, edges, (sagitta_a, sagitta_b))
    return _Apart(True, "", gap, margin, edges, (sagitta_a, sagitta_b))


def _pieces(sagittas: np.ndarray, target: float) -> np.ndarray:
    """Pieces (powers of 2, 2 to :data:`MOST_PIECES`) to cut edges of these sagittas into, so that theirs,
    a quarter as large for each halving, come to ``target``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        halvings = np.ceil(0.5 * np.log2(np.maximum(sagittas / target, 1.0)))
    return (2 ** np.clip(np.nan_to_num(halvings, nan=1.0, posinf=8.0), 1, np.log2(MOST_PIECES))).astype(int)


def _largest(
    test, low: float, high: float, tolerance: float, at_low: _Apart | None = None
) -> tuple[float, str, _Apart]:
    """The largest t in [low, high] (to ``tolerance``) with test(t) apart, test(low) being so (``at_low``, where
    known already); why a larger one was not ("" where high was); and test(t). Illinois's false position on the
    fronts' slack where both ends measured one (the slack is nearly linear in t), halving where the larger end
    was not apart for another reason."""
    tried = test(high)
    if tried.apart:
        return high, "", tried
    at_low = test(low) if at_low is None else at_low
    why, slack_low = tried.why, at_low.slack
    slack_high = tried.slack if tried.why == MET else None
    kept = 0  # which end the last step kept (Illinois halves the slack of an end kept twice)
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        if slack_high is not None and slack_low > slack_high:
            falsi = high - slack_high * (high - low) / (slack_high - slack_low)
            middle = min(max(falsi, low + 1e-3 * (high - low)), high - 1e-3 * (high - low))
        tried = test(middle)
        if tried.apart:
            low, slack_low, at_low = middle, tried.slack, tried
            if kept == 1 and slack_high is not None:
                slack_high *= 0.5
            kept = 1
        else:
            high, why = middle, tried.why
            slack_high = tried.slack if tried.why == MET else None
            if kept == -1:
                slack_low *= 0.5
            kept = -1
    return low, why, at_low


#: The radii are found to this fraction of the result's length.
RADIUS_RTOL = 1e-12


def _radii(fan_s: _Fan, fan_g: _Fan, length: float, low: float = 0.0) -> tuple[float, float, _Apart, str]:
    """The discs' radii, grown together towards half the length each (from ``low`` where they are apart
    there) as far as they keep apart; their closest approach; what stopped them ("" where nothing did)."""
    half = 0.5 * length
    low = min(low, half)
    at_low = _apart(fan_s, fan_g, low, low) if low > 0 else None
    if at_low is not None and not at_low.apart:  # (the finer rays found the old radii too close)
        low, at_low = 0.0, None
    t, why, closest = _largest(lambda r: _apart(fan_s, fan_g, r, r), low, half, RADIUS_RTOL * length, at_low)
    return t, t, closest, why


def certify(surface, start, goal, length: float) -> Certificate:
    """A lower bound on the length of every path from ``start`` to ``goal`` on ``surface`` (module docstring).

    Parameters
    ----------
    surface : Surface
        Smooth where the rays go: a gradient and a Hessian within ``length`` of either end.
    start, goal : (2,) float
    length : float
        A path's length (the result's): the discs grow to it, no further.

    Returns
    -------
    Certificate

    Raises
    ------
    InvalidValueError, InvalidTypeError
        For an end that is not a finite point (x, y), or a length that is not a finite number >= 0.
    """
    start, goal = as_point(start, "start"), as_point(goal, "goal")
    if isinstance(length, numbers.Real) and not isinstance(length, bool) and length == 0:
        return Certificate(0.0, (0.0, 0.0), (0, 0), 0.0, 0.0, "", by=BY_CHORD)  # one point: no path is shorter
    length = as_positive_float(length, "length")
    # The discs grow to half the length each: the rays need go no further (a hair more, for the rounding).
    reach = 0.5 * length * (1.0 + 1e-9)
    fan_s, fan_g = _Fan(surface, start, reach), _Fan(surface, goal, reach)
    if not (fan_s.ok and fan_g.ok):
        why = (
            f"the rays' integration would evaluate the surface at over {MOST_POINT_EVALUATIONS:.0e} points, each "
            "weighed by its cost (a Hessian or a gradient by differences, or steep short waves)"
            if fan_s.too_costly or fan_g.too_costly
            else "the rays' integration failed, or a ray met a singular point"
        )
        return Certificate(None, (0.0, 0.0), (0, 0), 0.0, 0.0, why, by="")
    t_s, t_g, closest, reason = _radii(fan_s, fan_g, length)
    for _ in range(REFINING_ROUNDS):  # cutting the edges that come closest finer narrows their margins
        if reason != MET:
            break
        target = MARGIN_RTOL * length
        if max(len(fan_s.angles), len(fan_g.angles)) >= MOST_RAYS:
            reason = f"{reason} (at the most rays shot, {MOST_RAYS} about each end)"
            break
        if fan_s.ray_steps + fan_g.ray_steps >= MOST_RAY_STEPS:
            reason = f"{reason} (at the most integration the rays may keep, {MOST_RAY_STEPS:.0e} ray-steps)"
            break
        cut = [
            fan.subdivide(edges, _pieces(sagittas[edges], target))
            for fan, edges, sagittas in zip((fan_s, fan_g), closest.edges, closest.sagittas)
        ]
        if not all(cut):
            if fan_s.too_costly or fan_g.too_costly:
                reason = f"{reason} (no finer: the rays' integration reached {MOST_POINT_EVALUATIONS:.0e} points)"
            break
        t_s, t_g, closest, reason = _radii(fan_s, fan_g, length, low=min(t_s, t_g))
    bound = t_s + t_g if t_s + t_g > 0 else None
    return Certificate(
        bound,
        (t_s, t_g),
        (len(fan_s.angles), len(fan_g.angles)),
        closest.gap,
        closest.margin,
        reason if bound is not None else f"no disc could be grown: {reason}",
        by=BY_DISCS if bound is not None else "",
    )


def _floors(result, surface) -> list[tuple[float, str]]:
    """Bounds that hold on any surface under any rule, each with what it stands on: the straight line in space
    between the ends (a path on the surface is a curve in space), and, under a slope limit, the rise over the
    sine of the steepest climb (or descent) allowed, since a unit of path rises at most that much (the limit
    as the planner holds it, :attr:`~rmdijkstra.limits.slope.SlopeLimit.held_tangents`)."""
    (x0, y0), (x1, y1) = result.start, result.goal
    z0, z1 = evaluate_height(surface, np.array([x0, x1]), np.array([y0, y1]))
    rise = float(z1 - z0)
    floors = [(math.hypot(x1 - x0, y1 - y0, rise), BY_CHORD)]
    if result.slope_limit is not None:
        up, down = result.slope_limit.held_tangents  # inf where that way is not limited
        steepest = up if rise > 0 else down
        if math.isfinite(steepest):
            floors.append((abs(rise) / math.sin(math.atan(steepest)), BY_CLIMB))
    return [(float(bound) * (1.0 - FLOOR_ROUNDING), by) for bound, by in floors]


def certify_result(result) -> Certificate:
    """A lower bound for a planned result, between its ends: the best of :func:`certify`'s discs (grown to its
    length) and the bounds that hold everywhere (``by`` says which), never above the result's measured length.

    Those are the straight line in space between the ends and, under a slope limit, the rise over the sine of
    the steepest climb allowed (on a plane steeper than the limit, the switchbacks' own length). With
    obstacles or a slope limit the discs are the free surface's: every path the rules allow is a path of the
    free surface, so none is shorter than its bound either, and ``leaves_out`` names what the bound does not
    see (the discs are then loose by what the rules add to the shortest path: a detour round an obstacle in
    the way). A raster gets no discs yet, only the bounds that hold everywhere; a result without its surface,
    no bound. A bound that reaches the measured length (the route is then the shortest, to within the
    measurement of its length) is held at it, and the ``reason`` says so.
    """
    surface = result.surface
    nothing = (0.0, 0.0), (0, 0), 0.0, 0.0
    if surface is None:
        return Certificate(None, *nothing, "the result has no surface (unpickled without it)")
    if np.array_equal(result.start, result.goal):
        return Certificate(0.0, *nothing, "", by=BY_CHORD)  # one point: no path is shorter than none
    floor, floor_by = max(_floors(result, surface))
    if getattr(surface, "spacing", None) is not None:
        # (Tried: on a bicubic 41 x 41 peak the rays took 5 to 88 s, the spline's cells slowing every step, and
        # the raster's edge held the discs 15 to 84 % short: rays that leave it have no heights.)
        why = f"a raster gets no geodesic discs yet (the rays would leave its heights): the bound is {floor_by}"
        found = Certificate(floor, *nothing, why, by=floor_by)
    elif floor >= result.length * (1.0 - FLOOR_ENOUGH):
        # The bound that holds everywhere certifies the route already (a straight line in space, switchbacks at the
        # limit): the discs, tight to about 1e-8, could not do better, and their rays cost a second or more.
        why = f"{floor_by} is within {FLOOR_ENOUGH:g} of the length: no discs grown"
        found = Certificate(floor, *nothing, why, by=floor_by)
    else:
        found = certify(surface, result.start, result.goal, result.length)
        if found.lower_bound is None or found.lower_bound < floor:
            found = replace(found, lower_bound=floor, by=floor_by)
    if found.lower_bound is not None and found.lower_bound > result.length:
        found = replace(
            found,
            lower_bound=float(result.length),
            reason=f"{found.reason}; the bound reached the route's measured length, and is held there (the route "
            "is the shortest, to within the measurement of its length)",
        )
    return replace(found, leaves_out=_left_out(result, surface, found.by))


def _left_out(result, surface, by: str) -> str:
    """What a bound ``by`` one of the ways does not see: the obstacles, a raster's no-data and the slope limit,
    which the climb's bound alone sees."""
    no_data = getattr(surface, "no_data", None)
    rules = [
        ("obstacles", result.obstacles is not None),
        ("no-data", no_data is not None and bool(np.any(no_data))),
        ("a slope limit", result.slope_limit is not None and by != BY_CLIMB),
    ]
    return " and ".join(name for name, applies in rules if applies)
