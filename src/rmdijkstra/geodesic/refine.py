"""Refine a path to the smooth surface geodesic: spectral elements, split where needed, shortened by Newton.

The curve is a :class:`~rmdijkstra.geodesic.curves.SpectralCurve` (degree p
on each of K elements). Each round minimises the energy
(:func:`~rmdijkstra.geodesic.energy.minimise_energy`) a few Newton steps at
a time, looking after each few at every element's highest Chebyshev
coefficients (of x, y and the height along it): elements that are not
resolved are cut in half. Once every element is resolved and Newton has
settled, the degree is raised by half (to an even degree,
:func:`comparison_degree`) on all of them and the energy minimised again;
the two curves' independently measured lengths are both upper bounds of the
geodesic's (each is the length of a real curve on the surface), and twice
their difference is the error estimate of the shorter. When
it is above ``rtol`` the resolution threshold is tightened and the rounds go
on. Where the geodesic has a kink in a derivative (at the bounds, across a
cliff) the elements shrink geometrically towards it, so the convergence
stays geometric in the number of unknowns on piecewise analytic terrain.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import cast

import numpy as np

from ..errors import SurfaceError
from ..metric import PANEL_QUADRATURE, curve_integral, gauss_legendre, piece_integrals
from ..piecewise import creases
from ..surfaces.check import needs_gradient_check
from ..surfaces.protocol import Surface, evaluate_gradient, evaluate_height
from .creases import SHORTEST_ELEMENT, follow_creases
from .curves import SpectralCurve
from .defaults import DEFAULT_RTOL
from .energy import minimise_energy

__all__ = ["Refined", "refine", "rough", "screen", "measured", "first_curve", "ELEMENT_DEGREE", "MAX_ELEMENTS"]

#: Polynomial degree on each element (raised by half for the error estimate). Lower degrees on more
#: elements cost less per Newton step where the path bends sharply: on 100 sin(10x) 1.53 s at 12 against
#: 1.83 s at 16 and 2.9 s at 18, on 10 sin(3x) 0.63 s against 0.82 s; at 10 and below the paper's
#: scenarios took more than 30 ms (one-peak 32 ms).
ELEMENT_DEGREE = 12
#: The elements' degree on a surface with creases, where each element lies in one cell (a bilinear
#: patch): elements as many as the cells crossed, each smooth, need less. On one-peak at 241 x 241 cells
#: (807 elements) degree 12 spent 24 s of 53 in banded Cholesky factorisations.
CELL_DEGREE = 6
#: Elements at most: beyond this the surface is too rough along the path to resolve.
MAX_ELEMENTS = 4096
#: Elements at most while screening: a corridor that needs more is left to its polyline, cheaply.
SCREEN_MAX_ELEMENTS = 512
# A first curve has one element per this many segments of the path it starts from.
_SEGMENTS_PER_ELEMENT = 2
# An element is resolved when its two highest coefficients are below this times sqrt(rtol),
# relative to the curve's length: the length's error is about the square of the curve's.
_TAIL_FACTOR = 0.1
# When the error estimate is above rtol, the resolution threshold is divided by this.
_TAIL_TIGHTENING = 100.0
# Past the rounding cap (``finest`` in _refine_once) the threshold is tightened only while that demonstrably
# pays: each round's trusted estimate at most 1/this of the last trusted one. At UTM coordinates jacksboro's
# fell 6.5e-9, 2.5e-10 (26x, at the cap), 3.6e-13; across a crease (0.5 |x - 5|, no gradient given) no round
# at the cap was trusted, and the one past it ran 4354 Newton steps to 1356 elements (190 s) for nothing. Not 10:
# a jacksboro neighbour's estimate fell 1.4e-9 -> 5.0e-10 at the cap and then converged.
_TIGHTENING_PAYS = 2.0
# Breaks are moved to their elements' shares of the length at most this many times per round: corners
# that need more are coarse elements' (on 100 sin(10x) they slid 40 times, 0.85 s, without settling, and
# vanished once the elements were split) or a crease's, which no count settles.
_MAX_REBREAKS = 5
# Sliding the breaks goes on only while each slide is at most this fraction of the one before: on
# 100 sin(10x) at the first threshold they slid 1.3e-3, 3.2e-5, then 2.2e-5 four times, unsettled; on
# 10 sin(3x) they settled at ratios up to 0.55.
_REBREAK_PROGRESS = 0.75
# A path turning by more than this many radians at a break has a corner there (a crease of the surface).
_CORNER_ANGLE = 1e-2
# Moved breaks keep at least this fraction of an element's width.
_MIN_SHARE = 1e-3
# Per-element lengths for the breaks are measured on this many times the degree of points per element.
_CURVE_POINTS_PER_DEGREE = 2
# Newton steps per round before the elements are checked.
_ROUND_STEPS = 8
#: A curve straying outside the bounds by at most this fraction of the workspace is inside (rounding).
BOUNDS_ROUNDING = 1e-9
# Whether a curve leaves the bounds is checked at this many times its degree of points per element.
_BOUNDS_CHECK_DENSITY = 4
# Why a refinement stopped where its corners did not settle.
_CORNERS_UNSETTLED = "the path's corners did not settle (it crosses a crease of the surface, where its direction jumps)"
# Corners that do not settle are given finer elements this many times before they count as a crease:
# on 100 sin(10x) they were coarse elements' corners at steep crests, gone once the elements were split.
_CORNER_RETRIES = 1
# Where a surface has creases, the cells a path crosses may change as Newton moves it (the breaks held on
# their lines are then added or freed, :mod:`.creases`) at most this many times per resolution.
_MAX_RECROSSINGS = 100
# After this many, corners are joined rather than flipped (creases.follow_creases).
_FLIPPING_RECROSSINGS = 50
_QUADRATURE_UNSETTLED = "the length's quadrature did not converge: the surface is not smooth along the path"
# ... and where its gradient is central differences of the height, which average a kink's two slopes over their
# stencil: the length is then measured on that blurred surface (on 0.5 |x - 5| 3.4e-6 below the geodesic's).
_DIFFERENCED_KINK = (
    f"{_QUADRATURE_UNSETTLED}; its gradient is central differences of the height, which blur a kink, so the length "
    "measured may be below the path's own (declare the kink: FunctionSurface(..., creases=(xs, ys)))"
)
_CROSSINGS_UNSETTLED = "the cells the path crosses did not settle (it runs along a crease of the surface)"
# A refinement's breaks held at cells' corners are released and the curve refined again at most this often
# (each time it is kept only where shorter).
_CORNER_RELEASES = 12
_CORNERS_HELD = (
    "breaks held at cells' corners kept shortening the path when released: another may still hold it "
    "(a bilinear raster's corners, swept past while the refinement moved the path)"
)
# Rounds in a row whose length's quadrature fails (the surface is not smooth along the path) before the
# refinement gives up: after one, Newton may still move the path off a crease it need not cross.
_ROUGH_ROUNDS = 2
# Rounds (a Newton solve, then splits or an error estimate) at most.
_MAX_ROUNDS = 60
# A point's placement (eps |x|), relative to the path's extent, times this bounds its rounding's effect.
_COORDINATE_ULPS = 4
# Lengths are measured to this relative accuracy (or the rounding floor, where that is coarser).
_LENGTH_RTOL = 1e-12
# Lengths equal to this many units of the last bit say nothing more.
_ROUNDING_ULPS = 8
# The error estimate compares the elements' degree with about this many times it ...
_COMPARISON_RATIO = 1.5
# ... and claims this many times the two lengths' difference. The difference alone bounds the finer
# curve's error only where the error falls at least twofold between the degrees; on the amplitude-100
# sine (slopes of 1000) it fell 1.8-fold (7.2e-12 to 3.9e-12), and twice the difference holds to 1.5-fold.
_ESTIMATE_SAFETY = 2.0


def comparison_degree(p: int) -> int:
    """The degree the error estimate compares degree ``p`` with: the smallest even one at least 1.5 p.

    Even, because Clenshaw-Curtis on n + 1 points is exact to degree n + 1 for
    even n but only to n for odd n: at odd degrees the curve is less accurate
    (on one-peak 8.3e-13 from the geodesic at degree 33, 1.9e-13 at 30), and
    a comparison at degree 33 claimed 5.0e-13 for p = 22, below that error.
    """
    return 2 * int(np.ceil(_COMPARISON_RATIO * p / 2))


@dataclass(frozen=True, eq=False)
class Refined:
    """A refined geodesic: the curve, its measured length, the error estimate, and how it was found.

    Attributes
    ----------
    curve : SpectralCurve
    length : float
        The curve's surface length, measured independently of the refinement.
    error_estimate : float
        Relative: the estimated ``(length - geodesic) / geodesic``.
    elements, degree : int
        Of the returned curve.
    lengths : tuple of float
        The measured lengths of the compared curves, coarse then fine, per round (the coarse
        one alone in a round whose Newton solve did not settle).
    steps : int
        Newton steps in all.
    converged : bool
        Whether ``error_estimate <= rtol`` with every element resolved.
    reason : str
        Why not, when not converged (empty otherwise).
    contacts : Contacts or None
        Where the path skirts impassable terrain, its contacts with it
        (:mod:`rmdijkstra.geodesic.impassable`); None where it does not.
    """

    curve: SpectralCurve
    length: float
    error_estimate: float
    elements: int
    degree: int
    lengths: tuple
    steps: int
    converged: bool
    reason: str = ""
    contacts: object = None


def _rounding_floor(curve: SpectralCurve) -> float:
    """The relative error that rounding alone leaves: a few ulps, and more far from the origin.

    A point at |x| can only be placed to eps |x|; on a workspace of extent w
    that is eps |x| / w of the path's scale (1e-10 for a 10 m route at UTM
    northings), and the surface's slope there moves with it.
    """
    return max(_ROUNDING_ULPS * np.finfo(float).eps, _COORDINATE_ULPS * _placement(curve))


def _placement(curve: SpectralCurve) -> float:
    """How finely the curve's points can be placed, relative to its extent: eps |x| / w."""
    extent = float(np.ptp(curve.nodes, axis=0).max())
    return np.finfo(float).eps * float(np.abs(curve.nodes).max()) / extent if extent > 0 else 0.0


def _measured(surface, curve, rtol: float = _LENGTH_RTOL) -> tuple[float, bool]:
    """The curve's surface length, to ``rtol`` or what the coordinates' rounding allows, and whether it got there."""
    length, _, converged = curve_integral(surface, curve, rtol=max(rtol, _rounding_floor(curve)))
    return length, converged


def measured(surface: Surface, curve: SpectralCurve) -> float:
    """The curve's surface length to 1e-12 relative (or to what the coordinates' rounding allows)."""
    return _measured(surface, curve)[0]


def _lifted_length(surface, curve) -> tuple[float, np.ndarray]:
    """A cheap scale for the curve, the length of the lifted polygon through its nodes, and the heights there."""
    Z = evaluate_height(surface, curve.nodes[:, 0], curve.nodes[:, 1])
    return float(np.sqrt((np.diff(curve.nodes, axis=0) ** 2).sum(axis=1) + np.diff(Z) ** 2).sum()), Z


def first_curve(vertices: np.ndarray, arc: np.ndarray | None = None, *, degree: int = ELEMENT_DEGREE) -> SpectralCurve:
    """A first spectral curve along a path: one element per few segments, ``t`` in proportion to ``arc``.

    Parameters
    ----------
    vertices : (m, 2) float
    arc : (m,) float, optional
        Cumulative length at each vertex (the surface length, so that the
        curve starts near constant speed); the plane length by default.
    """
    vertices = np.asarray(vertices, dtype=float)
    if arc is None:
        arc = np.r_[0.0, np.cumsum(np.hypot(*np.diff(vertices, axis=0).T))]
    elements = max(1, int(np.ceil((len(vertices) - 1) / _SEGMENTS_PER_ELEMENT)))
    return SpectralCurve.through(vertices, arc, np.linspace(0.0, 1.0, elements + 1), degree)


def overshoot(curve: SpectralCurve, bounds) -> np.ndarray:
    """(K,) how far each element strays outside ``bounds`` between its nodes (0 where it stays in).

    Measured at :data:`_BOUNDS_CHECK_DENSITY` times the degree of points per element.
    """
    if bounds is None:
        return np.zeros(curve.elements)
    points = curve.quadrature(_BOUNDS_CHECK_DENSITY * curve.degree)[0].reshape(curve.elements, -1, 2)
    xmin, xmax, ymin, ymax = bounds
    beyond = np.maximum.reduce(
        [
            xmin - points[..., 0],
            points[..., 0] - xmax,
            ymin - points[..., 1],
            points[..., 1] - ymax,
            np.zeros(points.shape[:2]),
        ]
    )
    return beyond.max(axis=1)


def _inside(curve, bounds) -> bool:
    return bool(overshoot(curve, bounds).max() <= _bounds_slack(bounds))


def _bounds_slack(bounds) -> float:
    return 0.0 if bounds is None else BOUNDS_ROUNDING * max(bounds[1] - bounds[0], bounds[3] - bounds[2])


def _unresolved(surface, curve: SpectralCurve, bounds, threshold: float) -> np.ndarray:
    """(K,) bool: the elements whose tails are above ``threshold``, or that stray outside the bounds."""
    scale, heights = _lifted_length(surface, curve)
    return (curve.element_tails(heights[:, None]) / scale > threshold) | (
        overshoot(curve, bounds) > _bounds_slack(bounds)
    )


def _resolved(surface, curve, bounds, threshold, *, xtol, max_steps, max_elements, settle_corners=True, lines=None):
    """Newton rounds, splitting the unresolved elements, until every element's tail is below ``threshold``.

    An element that strays outside the bounds between its nodes by more than
    :data:`BOUNDS_ROUNDING` of the workspace is unresolved too: it holds the
    kink where the geodesic meets the bounds. With ``settle_corners``, a
    solved curve that turns at its breaks has them slid to their shares of
    the length (see below) and is resolved again.

    On a surface with creases (``lines``) every crossing of them is a break held
    on its line, kept so as Newton moves the curve (:func:`~.creases.follow_creases`).

    Returns
    -------
    curve : SpectralCurve
    steps : int
    solved : bool
        Whether Newton's method converged on the resolved curve.
    failure : str
        Empty, or why the curve could not be resolved within ``max_elements``.
    """
    steps, rebreaks, since_change, last_move, recrossings = 0, 0, 0, np.inf, 0
    if lines is not None:
        curve = follow_creases(curve, lines)
    while True:
        # Newton steps a few at a time, the elements checked after each few (solving moves the curve, and
        # may take it out of the bounds between nodes): unresolved ones are split at once, not after a
        # long solve on elements that cannot hold the curve (on 10 sin(3x) such solves ran 50 steps each).
        # Up to max_steps steps are spent on one set of elements and breaks (``since_change``), then it is unsolved.
        curve, taken, solved = minimise_energy(
            surface, curve, bounds, xtol=xtol, max_steps=min(_ROUND_STEPS, max_steps - since_change)
        )
        steps += taken
        since_change += taken
        if lines is not None:
            # Flips at corners follow the chord's side (a guess where the metric bends the geodesic): where the
            # cells crossed keep changing, corners are joined instead (on one-peak at 121 x 121 one flipped
            # back and forth until the limit).
            followed = follow_creases(curve, lines, flip=recrossings < _FLIPPING_RECROSSINGS)
            if followed is not curve:  # it crosses other cells now: solved again on elements that follow them
                recrossings += 1
                if recrossings > _MAX_RECROSSINGS:
                    return curve, steps, False, _CROSSINGS_UNSETTLED
                curve, since_change, last_move = followed, 0, np.inf
                continue
        unresolved = _unresolved(surface, curve, bounds, threshold)
        if unresolved.any():
            if curve.elements + int(unresolved.sum()) > max_elements:
                return (
                    curve,
                    steps,
                    False,
                    (f"the path needs more than {max_elements} elements: the surface is not smooth along it"),
                )
            # Slides on the new elements are not comparable with those on the old.
            curve, since_change, last_move = curve.split(unresolved), 0, np.inf
            continue
        if not solved and since_change < max_steps:
            continue
        # Energy at fixed breaks is minimised at constant speed within each element; the length is
        # minimised once every element's share of t is its share of the length. On smooth terrain that
        # holds already; where the path has a corner (a crease of the surface) the corner sits at a
        # break, and moving the breaks to their lengths lets it slide to where the length is least.
        # A moved curve is resolved and checked again, like any other.
        # Held on creases, the widths are Newton's unknowns too (energy.minimise_energy): no slide is left to do.
        if (
            not (solved and settle_corners)
            or curve.elements == 1
            or curve.pinned.any()
            or curve.corner_angles().max() <= _CORNER_ANGLE
        ):
            return curve, steps, solved, ""
        breaks = _breaks_by_length(surface, curve)
        move = float(np.max(np.abs(breaks - curve.breaks)))
        if not np.all(np.diff(breaks) > 0) or move <= threshold:
            return curve, steps, solved, ""  # settled (or a degenerate element: the breaks stay)
        if rebreaks == _MAX_REBREAKS or move > _REBREAK_PROGRESS * last_move:
            return curve, steps, False, _CORNERS_UNSETTLED
        rebreaks, last_move = rebreaks + 1, move
        curve, since_change = curve.moved(curve.nodes, breaks), 0


def _breaks_by_length(surface, curve: SpectralCurve) -> np.ndarray:
    """(K + 1,) breaks at each element's share of the curve's surface length."""
    per_element, _ = piece_integrals(
        surface, *curve.quadrature(_CURVE_POINTS_PER_DEGREE * curve.degree), curve.elements
    )
    # An element never shrinks below a fraction of its width: a degenerate one keeps a share of t.
    per_element = np.maximum(per_element / per_element.sum(), _MIN_SHARE * curve.widths)
    breaks = np.r_[0.0, np.cumsum(per_element)] / per_element.sum()
    breaks[-1] = 1.0
    return breaks


def _smooth_start(surface, start: SpectralCurve, bounds) -> SpectralCurve:
    """Where the surface has creases, the start screened on its smooth twin first (``start`` otherwise).

    From a lattice's path, Newton's steps cross creases all the way, and the
    line search shortens them to nothing (on a bilinear one-peak at 61 x 61
    the length fell 1e-11 a step); from the bicubic geodesic of the same
    raster the cells crossed are nearly the right ones, and on one-peak it
    converged in 25 steps. A curve already held on the creases is started from as it is.
    """
    twin = getattr(surface, "smooth_twin", None)  # only a surface with creases has one
    if twin is None or start.pins is not None:
        return start
    found = screen(twin, start, bounds=bounds)
    return start if found.reason else found.curve


def screen(
    surface: Surface,
    start: SpectralCurve,
    *,
    bounds=None,
    rtol: float = 1e-5,
    xtol: float = 1e-5,
    max_elements: int = SCREEN_MAX_ELEMENTS,
    length_rtol: float = _LENGTH_RTOL,
) -> Refined:
    """A quick shortening, resolved for about ``rtol`` but with no error estimate: enough to rank corridors.

    ``length_rtol`` is the accuracy its length is measured to (each element's
    Clenshaw-Curtis rule doubled until it changes by less): a curve only
    ranked needs less than one returned (:func:`measured`).

    Returns
    -------
    Refined
        Not converged (``error_estimate`` is inf); its curve is a good start for :func:`refine`.
        ``reason`` is empty, or says why the curve could not be resolved.
    """
    # Corners are left where they are: a screened curve only ranks its corridor (coarse elements turn
    # sharply at a steep crest, and sliding their breaks there need not settle), and refine() settles them.
    start = _smooth_start(surface, start, bounds)
    curve, steps, _, failure = _resolved(
        surface,
        start,
        bounds,
        _TAIL_FACTOR * np.sqrt(rtol),
        xtol=xtol,
        max_steps=_ROUND_STEPS,
        max_elements=max_elements,
        settle_corners=False,
        lines=creases(surface),
    )
    length, _ = _measured(surface, curve, length_rtol)
    return Refined(curve, length, np.inf, curve.elements, curve.degree, (length,), steps, False, failure)


def refine(
    surface: Surface,
    start: SpectralCurve,
    *,
    bounds=None,
    rtol: float = DEFAULT_RTOL,
    xtol: float = 1e-8,
    max_steps: int = 50,
    max_elements: int = MAX_ELEMENTS,
    degree: int | None = None,
) -> Refined:
    """Shorten a curve to the geodesic in its corridor, to ``rtol`` relative where the surface allows.

    Parameters
    ----------
    surface : Surface
    start : SpectralCurve
        The first curve (:func:`first_curve`), or one refined before.
    bounds : (xmin, xmax, ymin, ymax), optional
        The box the curve stays in.
    rtol : float
        Stop when the estimated relative error of the length is below this.
    xtol : float
        Newton's stopping step, relative to the curve's extent.
    max_steps : int
        Newton steps per solve at most.
    max_elements : int
        Elements at most.
    degree : int, optional
        The elements' degree (``start`` is resampled to it); the error
        estimate compares it with :func:`comparison_degree`. By default
        :data:`ELEMENT_DEGREE`, and :data:`CELL_DEGREE` on a surface with creases.

    Returns
    -------
    Refined
    """
    if degree is None:
        degree = ELEMENT_DEGREE if creases(surface) is None else CELL_DEGREE
    options = dict(bounds=bounds, rtol=rtol, xtol=xtol, max_steps=max_steps, max_elements=max_elements, degree=degree)
    found = _refine_once(surface, start, **options)
    # On creases, a break held at a cell's corner may be one the curve swept past (two crossings met there,
    # and were joined): released, the curve is refined again, and kept where that is shorter. On an
    # accordion raster a corner held the curve 0.09 off its geodesic, 2.4e-7 too long with an estimate of 3e-15.
    for _ in range(_CORNER_RELEASES):
        corners: np.ndarray | list[int] = np.flatnonzero(found.curve.pinned.all(axis=1)) if found.converged else []
        if not len(corners):
            return _with_corner_bound(found)
        again = _refine_once(surface, found.curve.without(cast(np.ndarray, corners)), **options)  # (not the [])
        steps = found.steps + again.steps
        if not (again.converged and again.length < found.length * (1.0 - found.error_estimate)):
            return _with_corner_bound(replace(found, steps=steps))
        found = replace(again, steps=steps, lengths=found.lengths + again.lengths)
    if found.converged and found.curve.pinned.all(axis=1).any():
        # Still shorter at the last release: another corner may hold it, and no estimate is claimed.
        return replace(found, converged=False, error_estimate=np.inf, reason=_CORNERS_HELD)
    return _with_corner_bound(found)


def _with_corner_bound(found: Refined) -> Refined:
    """The refinement with its estimate raised by what holding breaks at cells' corners may cost.

    A break is held at a corner once the curve's crossings of its two lines
    are within ``d`` (:data:`~.creases.SHORTEST_ELEMENT` of its extent) of
    each other. Held there instead of at most d beside it, between the
    breaks a and b away on either side that hold something (a crease's line,
    a corner; or the curve's ends), the curve is longer by at most about
    ``d^2 / 2 (1 / a + 1 / b)``
    (twice that is claimed, as for the comparison): on one-peak at 241 x 241
    cells one corner, 0.05-cell elements on either side, costs about 3e-12.
    """
    curve = found.curve
    corners = np.flatnonzero(curve.pinned.all(axis=1))
    if not found.converged or not len(corners):
        return found
    # a and b reach the breaks that hold something (or the ends): a split between holds nothing, and an
    # element of 1e-6 beside a corner, cut off by one, claimed 6e-8 where the curve was exact to 1e-15.
    holding = np.flatnonzero(cast(np.ndarray, curve.pinned.any(axis=1))[1:-1]) + 1  # (an array: axis given)
    stops = np.r_[0, holding, curve.elements]
    along = np.r_[0.0, np.cumsum(curve.chords)]
    place = np.searchsorted(stops, corners)
    a, b = along[corners] - along[stops[place - 1]], along[stops[place + 1]] - along[corners]
    d = SHORTEST_ELEMENT * float(np.ptp(curve.nodes, axis=0).max())
    cost = float((0.5 * d * d * (1.0 / a + 1.0 / b)).sum())
    return replace(found, error_estimate=found.error_estimate + _ESTIMATE_SAFETY * cost / found.length)


def _prepared(surface, start: SpectralCurve, bounds, degree: int, max_elements: int) -> SpectralCurve:
    """The refinement's first curve: ``start`` screened on the surface's smooth twin (where it has one),
    halved where it was resolved at a lower degree, at ``degree``."""
    # A screened curve's elements were resolved at a lower degree for a coarse tolerance: halved, the
    # first comparison starts nearer the geodesic (on the paper's scenarios 2e-13 instead of 9e-12).
    start = _smooth_start(surface, start, bounds)
    halve = start.degree < degree and 2 * start.elements <= max_elements
    curve = start.split(np.ones(start.elements, bool)) if halve else start
    return curve if curve.degree == degree else curve.resampled(degree)


def _refine_once(surface, start, *, bounds, rtol, xtol, max_steps, max_elements, degree) -> Refined:
    """:func:`refine`, corners held as they come."""
    curve = _prepared(surface, start, bounds, degree, max_elements)
    # Elements are first resolved for rtol, but not below what the coordinates' rounding allows: far from
    # the origin finer elements only chase rounding (to 4096 of them on a 1e-3 wide route at UTM northings).
    start_floor = _rounding_floor(curve)
    finest = _TAIL_FACTOR * np.sqrt(start_floor)
    # Past that they are tightened only while the comparison still measures more than rounding: a length's
    # error is not the square of the tails on every surface (on a DEM's bicubic spline at UTM coordinates,
    # tails of 9e-8 left 1.3e-10 where the rule says 1e-12, and the route stopped unconverged at 51 elements;
    # shifted to the origin it converged at 91), and the comparison is what says so.
    deepest = _TAIL_FACTOR * start_floor
    # Nor can Newton's steps settle below where the points can be placed.
    xtol = max(xtol, _COORDINATE_ULPS * _placement(curve))
    steps, threshold, p = 0, max(_TAIL_FACTOR * np.sqrt(rtol), finest), degree
    lengths: list[float] = []
    best, best_length, best_estimate, reason = None, np.inf, np.inf, "the refinement ran out of rounds"
    # Where the refinement fails (a crease's corners, too many elements, Newton or the quadrature unsettled)
    # its last comparison bounds nothing (on 3 |sin 2x| it was half the real error): no estimate is claimed.
    trusted, corner_retries, last_trusted, rough_rounds = False, 0, np.inf, 0
    lines = creases(surface)
    for _ in range(_MAX_ROUNDS):
        curve, taken, solved, failure = _resolved(
            surface, curve, bounds, threshold, xtol=xtol, max_steps=max_steps, max_elements=max_elements, lines=lines
        )
        steps += taken
        if failure == _CORNERS_UNSETTLED and corner_retries < _CORNER_RETRIES and threshold > finest:
            corner_retries += 1
            threshold = max(threshold / _TAIL_TIGHTENING, finest)
            continue
        if failure:
            reason, trusted = failure, False
            break
        coarse_length, coarse_ok = _measured(surface, curve)
        if solved:
            fine, taken, fine_solved = minimise_energy(
                surface, curve.resampled(comparison_degree(p)), bounds, xtol=xtol, max_steps=max_steps
            )
            steps += taken
            fine_length, fine_ok = _measured(surface, fine)
            lengths += [coarse_length, fine_length]
        else:
            # Newton did not settle on these elements, so no comparison could be trusted: finer ones come
            # next, without one (on 10 sin(3x) a comparison solve there ran 50 steps for nothing).
            fine, fine_solved, fine_length, fine_ok = curve, False, coarse_length, coarse_ok
            lengths.append(coarse_length)
        if not _inside(fine, bounds):  # the finer curve strays out: the coarse one, inside, is the candidate
            fine_solved = False
        shorter, length = (
            (fine, fine_length) if fine_length <= coarse_length and fine_solved else (curve, coarse_length)
        )
        floor = _rounding_floor(curve)
        estimate = max(_ESTIMATE_SAFETY * abs(coarse_length - fine_length) / length, floor)
        trusted = coarse_ok and fine_ok and solved and fine_solved
        if length < best_length:
            best, best_length, best_estimate = shorter, length, estimate if trusted else np.inf
        # On resolved elements only a kink defeats the quadrature: finer ones merely shrink towards it (on
        # 0.5 |x - 5| to 1356 elements in 190 s), so a second such round in a row ends the refinement.
        rough_rounds = 0 if coarse_ok and fine_ok else rough_rounds + 1
        if rough_rounds:
            cornered = curve.elements > 1 and curve.corner_angles().max() > _CORNER_ANGLE
            reason = _CORNERS_UNSETTLED if cornered else _kink_reason(surface)
            if rough_rounds == _ROUGH_ROUNDS:
                break
        elif estimate <= rtol and trusted:
            # The best is no longer than this round's shorter curve, so its error is no larger.
            assert best is not None  # this round's length is finite (its estimate is), so it set best if none
            return Refined(best, best_length, estimate, best.elements, best.degree, tuple(lengths), steps, True)
        elif not trusted:
            reason = "Newton's method did not settle"
        elif estimate == floor or threshold <= deepest:
            # Finer elements cannot help: the coordinates' own rounding is the error (far from the origin),
            # or the elements already resolve the curve to it.
            reason = _rounding_reason(rtol, floor)
            break
        else:
            reason = ""
        if threshold <= finest and not (trusted and _TIGHTENING_PAYS * estimate <= last_trusted):
            reason = reason or _unpaid(rtol, last_trusted, estimate)
            break
        last_trusted = estimate if trusted else last_trusted
        threshold = max(threshold / _TAIL_TIGHTENING, finest if threshold > finest else deepest)
    if best is None:  # never resolved: measure what there is
        best_length, _ = _measured(surface, curve)
        best = curve
        lengths.append(best_length)
    return Refined(
        best,
        best_length,
        best_estimate if trusted else np.inf,
        best.elements,
        best.degree,
        tuple(lengths),
        steps,
        False,
        reason or f"the error estimate stayed above rtol={rtol:g}",
    )


def rough(found: Refined) -> bool:
    """Whether a refinement stopped because the surface is not smooth along its path (a crease, a kink).

    Finer elements did not help there, and a nearby start would cross the same
    terrain: callers need not refine more corridors like it (the result is not converged either way).
    """
    return found.reason in (_CORNERS_UNSETTLED, _QUADRATURE_UNSETTLED, _DIFFERENCED_KINK)


def _kink_reason(surface) -> str:
    """Why a refinement whose quadrature failed stopped: with a word of warning where the gradient is differenced."""
    differenced = getattr(surface, "has_gradient", True) is False and getattr(surface, "creases", None) is None
    return _DIFFERENCED_KINK if differenced else _QUADRATURE_UNSETTLED


def _rounding_reason(rtol: float, floor: float) -> str:
    """Why a refinement stopped with its elements resolved to rounding (``floor``, relative)."""
    if floor <= rtol:
        return f"the error estimate stayed above rtol={rtol:g} with the elements resolved to rounding"
    far = floor > _ROUNDING_ULPS * np.finfo(float).eps  # the coordinates' size, not the lengths' ulps
    return f"rtol={rtol:g} is below what rounding allows (about {floor:.1e} relative" + (
        "; the coordinates are far from the origin for a path this short: shift them towards it)" if far else ")"
    )


def _unpaid(rtol: float, last: float, estimate: float) -> str:
    """Why a refinement stopped at the rounding cap: tightening further no longer cut its estimate enough."""
    return (
        f"the error estimate stayed above rtol={rtol:g}: finer elements no longer paid (it fell from {last:.1e} "
        f"to {estimate:.1e}, less than {_TIGHTENING_PAYS:g}-fold; the surface may not be smooth along the path)"
    )


#: Along a returned curve, the gradient must integrate to the height's rise within this fraction of its length.
RISE_AGREEMENT = 1e-6
# Elements whose rise disagrees are integrated again on this many Gauss-Legendre panels each.
_RISE_PANELS = 256


def _composite_rise(surface, curve: SpectralCurve, elements: np.ndarray) -> np.ndarray:
    """``int grad z . c' dt`` over the given elements by composite Gauss-Legendre (for kinked integrands)."""
    nodes, rule = gauss_legendre(PANEL_QUADRATURE)
    panel = (np.arange(_RISE_PANELS)[:, None] + nodes[None, :]) / _RISE_PANELS  # (panels, q) in [0, 1]
    lo, width = curve.breaks[elements], curve.widths[elements]
    t = np.clip(lo[:, None] + width[:, None] * panel.reshape(1, -1), 0.0, 1.0)  # (m, panels q)
    points, velocities = curve.evaluate(t)
    gx, gy = evaluate_gradient(surface, points[..., 0], points[..., 1])
    rise = gx * velocities[..., 0] + gy * velocities[..., 1]
    return (rise * np.tile(rule, _RISE_PANELS)).sum(axis=1) * width / _RISE_PANELS


def check_rise(surface: Surface, curve, agreement: float = RISE_AGREEMENT) -> None:
    """Raise SurfaceError where the surface's gradient, integrated along a path, misstates its height's rise.

    On every element of a SpectralCurve (every segment of a (m, 2) polyline),
    ``int grad z(c) . c' dt`` must equal ``z(end) - z(start)`` (the fundamental
    theorem of calculus). The lengths the method reports come from the
    gradient and the lifted curve from the heights, so where they disagree the
    length describes no curve. A check at a few points
    (:func:`~rmdijkstra.surfaces.check.check_gradient`) misses an error
    confined to one place; this one looks exactly where the path goes.
    ``agreement`` is the allowed mismatch per element, relative to the path's length.
    rmdijkstra's own surfaces (exact gradients, :func:`~rmdijkstra.surfaces.check.needs_gradient_check`)
    are not checked: on a raster the rule's error across knot lines is no gradient's fault.
    """
    if not needs_gradient_check(surface):
        return
    if isinstance(curve, SpectralCurve):
        points, velocities, weights = curve.quadrature(_CURVE_POINTS_PER_DEGREE * curve.degree)
        pieces, ends = curve.elements, curve(curve.breaks)
    else:  # a polyline: Gauss-Legendre on each segment
        ends = np.asarray(curve, dtype=float)
        nodes, rule = gauss_legendre(PANEL_QUADRATURE)
        d = np.diff(ends, axis=0)
        points = (ends[:-1, None, :] + nodes[None, :, None] * d[:, None, :]).reshape(-1, 2)
        velocities = np.repeat(d, len(nodes), axis=0)
        weights, pieces = np.tile(rule, len(d)), len(d)
    lengths, integrated = piece_integrals(surface, points, velocities, weights, pieces)
    length = float(lengths.sum())
    heights = evaluate_height(surface, ends[:, 0], ends[:, 1])
    mismatch = np.abs(integrated - np.diff(heights))
    suspect = np.flatnonzero(mismatch > agreement * length)
    if suspect.size and isinstance(curve, SpectralCurve):
        # A crease inside an element defeats its Clenshaw-Curtis rule: integrate those again, piecewise.
        integrated[suspect] = _composite_rise(surface, curve, suspect)
        mismatch = np.abs(integrated - np.diff(heights))
    worst = int(np.argmax(mismatch))
    if mismatch[worst] > agreement * length:
        x, y = 0.5 * (ends[worst] + ends[worst + 1])
        raise SurfaceError(
            f"surface gradient(x, y) disagrees with its height(x, y) along the path near (x, y) = ({x:.6g}, {y:.6g}): "
            f"the gradient integrates to a rise of {integrated[worst]:.6g} there, the height rises by "
            f"{np.diff(heights)[worst]:.6g}; check that gradient returns (dz/dx, dz/dy) of height"
        )
