"""The shortest path under a slope limit: switchbacks where the straight climb is too steep.

A robot limited to ``theta`` degrees gains height at most ``sin(theta)`` per
unit of surface length, so a stretch that rises ``dz`` costs at least
``dz / sin(theta)``, and switchbacks at exactly the limit reach that bound.
The least cost of moving along a plane direction ``d`` at a point is then

    F(x, d) = max( sqrt(|d|^2 + (grad z . d)^2),  max(grad z . d, 0) / sin(uphill),
                   max(-grad z . d, 0) / sin(downhill) ),

a convex norm in ``d`` (a Finsler metric), whose shortest paths are the
constrained geodesics' lengths: where the path is gentle, F is its surface
length; where it is steeper than the limit, the cost of the switchbacks that
replace it.

:func:`find_switchback_path` finds one in four steps:

1. the lattice shortest path under F (every edge is drivable, zig-zagged where steep);
2. its polyline, its edges cut to the lattice's spacing, polished by a damped Newton method on the
   F-length, its kink rounded off less and less (:mod:`.newton_polish`: it converges, or says it did not);
   then cut to half that and polished again, :data:`POLISH_LEVELS` times in all;
3. the error estimated from the levels' F-lengths (below);
4. each steep edge replaced by switchbacks: legs in the two directions at the limit's slope,
   checked like every edge (:meth:`~rmdijkstra.limits.SlopeLimit.allowed`), and made shorter
   and gentler until they pass.

Where the limit binds, the path runs at the limit's slope, on F's kink: a straight
segment there is steeper than the limit in places and gentler in others, and the
polished F-lengths converge to first order in the spacing (each halving takes about
half the error off; seen 0.42 and 0.49 on one-peak at 10 degrees). The error of the
last level is the geometric tail of its last two differences, ``d2 r / (1 - r)``,
with the observed ratio ``r = d2 / d1`` taken at least 1/2 (first order: the tail is
then ``d2``), claimed twice over; F-lengths no longer falling (the polish's own rounding) leave the larger
difference as the estimate, twice over too, and a ratio near 1 leaves no estimate (inf), as does a level
whose polish did not converge. How far the last level's F-length may lie above its polish's minimum is
added: the kink's rounding's excess over F where it stopped, and Newton's predicted decrease there (both
estimates; :func:`~.newton_polish.smoothing_bound` bounds the first by 1.5e-7 of the plane length).

The result is measured as a polyline (:func:`~rmdijkstra.metric.polyline_length`); on
an inclined plane it is ``dz / sin(theta)`` to rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validation import shown
from ..costs import SurfaceLengthCost
from ..costs.base import _blocked
from ..costs.switchback import F_QUADRATURE, SwitchbackCost, _sines, finsler_lengths
from ..errors import NoPathError
from ..limits._along import points_along
from ..metric import gauss_legendre, polyline_length
from ..roadmap.graphs import lattice_points
from ..roadmap.roadmap import build_roadmap
from ..search.dijkstra import dijkstra
from ..surfaces.protocol import evaluate_gradient, evaluate_hessian
from .keep_out import passes_within, penalised, pushed_out, round_corners
from .newton_polish import SMOOTHINGS, WARM_SMOOTHINGS, polish

__all__ = [
    "SwitchbackCost",
    "SwitchbackPath",
    "find_switchback_path",
    "finsler_lengths",
    "level_error",
    "polish_levels",
    "PolishedLevels",
]

#: Gauss-Legendre order of the fallback lattice of edges within the limit (the graph methods' default).
LATTICE_QUADRATURE = 16
#: The lattice's stencil: 32 directions, so that a lattice path can follow the limit's cone closely.
SWITCHBACK_STENCIL = 32
#: A switchback's legs are at most this fraction of the lattice spacing long (its zig-zag stays that narrow).
LEG_FRACTION = 0.25
#: A leg is long enough that rounding its ends tilts it by at most this (relative): at UTM-sized coordinates legs
#: a quarter of the last polish's spacing were eased by 1e-6 to pass, and came out 1.4e-6 too long in all.
LEG_ROUNDING = 1e-8
#: Tries to make a steep edge's switchbacks pass the slope check: each halves the legs and eases the slope.
_REALISE_TRIES = 8
# How much gentler than the limit each try aims, relative to its tangent: exactly at it (exact on a plane),
# then 1e-9, 1e-8, ... (a curved surface's legs vary in slope along them).
_EASES = (0.0, *tuple(10.0 ** (-k) for k in range(9, 9 - _REALISE_TRIES + 1, -1)))
#: Switchbacks of more legs than this are not laid (the path is then not drivable as planned, and the lattice path
#: of edges within the limit stands for it): climbing at 5 degrees up a paraboloid as steep as 88 degrees took
#: 1e8 legs of a hundredth of a cell, and lifting them onto the surface asked for 95 GiB.
MAX_LEGS = 200_000
# A stretch's teeth are counted this many times at most, each from the last count's longest leg (the legs' lengths
# follow the gradient at each tooth's middle, which moves with the count). Two, and a third count went unused: the
# teeth and their legs disagreed, and the switchbacks failed to broadcast.
_TEETH_GUESSES = 4
# A switchback's teeth stand on the left of the uphill direction, or else on its right.
_SIDES = (1.0, -1.0)
# A piece no zig-zag passes is halved, and each half laid on its own, this many times at most.
_SPLIT_DEPTH = 6
# A polish cutting into an obstacle has the vertices there moved back halfway this many times at most.
_HOLD_BACK_HALVINGS = 30
# L-BFGS-B's stopping rule on the penalised F-length (relative) (keep_out.penalised sets its iterations).
_PENALISED_FTOL, _PENALISED_ITERATIONS = 1e-15, 2000
#: A polish level's cuts closer than this fraction of its spacing to the one before are one cut.
COINCIDENT = 1e-9
#: The polish levels: the lattice's spacing, then halved each time.
POLISH_LEVELS = 3
#: The first-order convergence of the polish levels: each halving of the spacing leaves at most this much of the
#: error, in the estimate (a faster fall seen is not trusted further).
FIRST_ORDER_RATIO = 0.5
#: Polish levels whose differences fall by less than this ratio are not converging: no estimate.
_STALLED_RATIO = 0.9
#: The tail is claimed this many times over: the levels' ratios were 0.38-0.49 on the paper's scenarios (the
#: first-order tail is then within 10 % of the truth), and two starts polished at one spacing differed by 1e-4
#: (the polish on F's kink stalls a little short of its minimum).
TAIL_SAFETY = 2.0


@dataclass(frozen=True)
class SwitchbackPath:
    """What :func:`find_switchback_path` found.

    Attributes
    ----------
    vertices : (m, 2) float
        The drivable polyline, switchbacks included, start to goal.
    length : float
        Its surface length.
    finsler_length : float
        The polished path's F-length at its finest level: the constrained geodesic's length, estimated.
    error_estimate : float
        Relative: the polish levels' tail (:func:`level_error`), plus how far the drivable polyline is over
        the F-length.
    switchbacks : int
        Legs laid where the straight climb was too steep.
    resolution : int
        The lattice's points per side.
    lattice_length : float
        The lattice path's F-length.
    drivable : bool
        Whether the switchbacks passed the slope check everywhere; where they did not, ``vertices`` is the
        lattice path of edges within the limit instead (drivable, not refined).
    held_back : bool
        Whether the polish met impassable terrain or an obstacle (made active where it touches polygons,
        held back elsewhere): then there is no error estimate (inf), the levels' polish not being known to
        converge there.
    converged : bool
        Whether every polish level's solver met its stopping rule (:mod:`.newton_polish`); where one did not,
        there is no error estimate either (inf).
    """

    vertices: np.ndarray
    length: float
    finsler_length: float
    error_estimate: float
    switchbacks: int
    resolution: int
    lattice_length: float
    drivable: bool
    held_back: bool = False
    converged: bool = True


def _lattice_path(cost, start, goal, bounds, resolution):
    """The ``cost``-shortest lattice path from start to goal: ((m, 2) vertices, its cost), or None if disconnected."""
    nodes = lattice_points(bounds, resolution)
    roadmap = build_roadmap(nodes, "lattice", cost, resolution=resolution, stencil=SWITCHBACK_STENCIL, bounds=bounds)
    n = len(nodes)
    value, path = dijkstra(roadmap.with_ends(start, goal), n, n + 1)  # searched as directed: F may differ each way
    if path is None:
        return None
    everything = np.vstack([nodes, start, goal])
    return everything[path], float(value)


def _f_length_and_gradient(vertices, surface, limit, smoothing: float = 0.0):
    """The polyline's F-length and its gradient with respect to every vertex ((m, 2)).

    With ``smoothing`` > 0 the kink of F, where a segment turns steeper than the limit, is rounded off:
    ``max(p, q)`` becomes ``(p + q + sqrt((p - q)^2 + (smoothing |d|)^2)) / 2``, which L-BFGS descends
    smoothly; 0 is F itself.
    """
    up, down = _sines(limit)
    t, w = gauss_legendre(F_QUADRATURE)
    a, b = vertices[:-1], vertices[1:]
    d = b - a
    x = a[:, None, :] + t[None, :, None] * d[:, None, :]
    gx, gy = evaluate_gradient(surface, x[..., 0], x[..., 1])
    hxx, hxy, hyy = evaluate_hessian(surface, x[..., 0], x[..., 1])
    dx, dy = d[:, None, 0], d[:, None, 1]
    rise = gx * dx + gy * dy
    speed = np.sqrt(dx**2 + dy**2 + rise**2)
    per_rise = np.where(rise >= 0, 1 / up, -1 / down)  # d(switchback cost)/d(rise)
    switchback = rise * per_rise
    width = smoothing * np.hypot(dx, dy)
    gap = np.sqrt((speed - switchback) ** 2 + width**2)
    f = 0.5 * (speed + switchback + gap)
    with np.errstate(invalid="ignore", divide="ignore"):
        on_speed = np.where(gap > 0, 0.5 * (1 + (speed - switchback) / gap), (speed >= switchback).astype(float))
        on_speed = np.where(np.isfinite(on_speed), on_speed, 1.0)
        inverse_speed = np.where(speed > 0, 1 / speed, 0.0)
    on_switchback = 1 - on_speed
    hd_x, hd_y = hxx * dx + hxy * dy, hxy * dx + hyy * dy  # H d: how the rise changes as the node moves
    # df/d(rise); the width's own derivative is left out (it only rounds the kink, and vanishes at 0).
    scale = on_speed * rise * inverse_speed + on_switchback * per_rise
    fd_x = scale * gx + on_speed * dx * inverse_speed
    fd_y = scale * gy + on_speed * dy * inverse_speed
    fx_x, fx_y = scale * hd_x, scale * hd_y
    total = float((f @ w).sum())
    grad_a = np.column_stack([((1 - t) * fx_x - fd_x) @ w, ((1 - t) * fx_y - fd_y) @ w])
    grad_b = np.column_stack([(t * fx_x + fd_x) @ w, (t * fx_y + fd_y) @ w])
    gradient = np.zeros_like(vertices)
    gradient[:-1] += grad_a
    gradient[1:] += grad_b
    return total, gradient


@dataclass(frozen=True)
class _Polish:
    """One level's polish: its polyline (m, 2), whether it met an obstacle (or impassable terrain), whether
    its solver converged, its objective evaluations, and how far above its minimum it may lie (estimated)."""

    vertices: np.ndarray
    held: bool
    converged: bool
    evaluations: int
    above: float = 0.0


def _polished(vertices, surface, limit, bounds, obstacles, spacing, smoothings=SMOOTHINGS) -> _Polish:
    """The polyline, its edges cut to at most ``spacing`` long, with its inner vertices moved to the least
    F-length, in the bounds (:func:`~.newton_polish.polish`, F's kink rounded off by ``smoothings``). Polygon
    obstacles it meets, or passes within a spacing of, are made active where it touches them
    (:mod:`.keep_out`); whatever still enters one is moved back towards the cut polyline.
    """
    pieces = np.maximum(np.ceil(np.hypot(*np.diff(vertices, axis=0).T) / spacing), 1).astype(int)
    _, _, dense = points_along(vertices[:-1], vertices[1:], pieces)
    dense = _distinct(dense, COINCIDENT * spacing)  # each cut once
    if len(dense) <= 2:
        return _Polish(dense, False, True, 0)
    above = 0.0
    xmin, xmax, ymin, ymax = bounds
    polygons = getattr(obstacles, "kind", None) == "polygons"
    probe = SwitchbackCost(surface, limit, obstacles)
    # A cut path within a spacing of a polygon: the unconstrained polish would cut into it and be thrown away
    # (on a 300^2 raster among 100 polygons, 55 of its 88 s), so the penalised one runs at once.
    met = polygons and passes_within(obstacles.geometry, dense, spacing)
    converged, evaluations = True, 0
    if not met:
        found = polish(dense, surface, limit, bounds, smoothings)
        polished, converged, evaluations = found.vertices, found.converged, found.evaluations
        above = found.excess + found.remaining
        blocked = _blocked(probe, polished[:-1], polished[1:])
        met = blocked is not None and bool(blocked.any())  # the polish met an obstacle (or impassable terrain)
    if met and polygons:
        # Polygon obstacles made active where the path touches them (keep_out): a penalty, then the corners.
        geometry, workspace = obstacles.geometry, max(xmax - xmin, ymax - ymin)
        # From the cut polyline, which keeps out and so fixes the side of each obstacle (the unconstrained
        # polish ran through them, and pushed out from there parts went round either side, at 1.5 times the length).
        box = [(xmin, xmax), (ymin, ymax)] * (len(dense) - 2)
        options = {"ftol": _PENALISED_FTOL, "gtol": 0.0, "maxiter": _PENALISED_ITERATIONS}

        def objective(flat):
            trial = np.vstack([dense[:1], flat.reshape(-1, 2), dense[-1:]])
            value, gradient = _f_length_and_gradient(trial, surface, limit)
            return value, gradient[1:-1].ravel()

        # (L-BFGS-B still: the Newton polish with the penalty took 10 times as long round a box on a plane and
        # came no nearer the closed form. Its levels say nothing of the error here: held back, inf.)
        at = penalised(objective, dense[1:-1].ravel(), dense[[0, -1]], box, geometry, spacing, options)
        polished = pushed_out(geometry, np.vstack([dense[:1], at.reshape(-1, 2), dense[-1:]]), workspace)
        blocked = _blocked(probe, polished[:-1], polished[1:])
        assert blocked is not None  # the probe holds the polygon obstacles, so it reports on every segment
        if blocked.any():
            polished = round_corners(polished, blocked, geometry)
            blocked = _blocked(probe, polished[:-1], polished[1:])
    if met:
        polished = _kept_out(dense, polished, blocked, probe)
    if _f_length(polished, surface, limit) <= _f_length(dense, surface, limit):
        return _Polish(polished, met, converged, evaluations, 0.0 if met else above)
    return _Polish(dense, met, converged, evaluations, 0.0 if met else above)


def _distinct(vertices: np.ndarray, apart: float) -> np.ndarray:
    """``vertices`` (m, 2) without those within ``apart`` of the one kept before them (the last one kept, and
    the one before it dropped instead where those two are that close): a polish lets vertices slide together,
    and a segment of length ~0 is a kink of F (a norm at 0) that no Newton step gets past."""
    keep = np.r_[True, np.hypot(*np.diff(vertices, axis=0).T) > apart]
    keep[-1] = True
    kept = np.flatnonzero(keep)
    if len(kept) > 2 and float(np.hypot(*(vertices[kept[-1]] - vertices[kept[-2]]))) <= apart:
        keep[kept[-2]] = False
    return vertices[keep]


def _kept_out(dense, polished, blocked, probe):
    """``polished`` (blocked on its segments ``blocked``, or None) with the vertices of its segments that enter
    impassable terrain or an obstacle moved back towards ``dense`` (which keeps out), halfway each time; ``dense``
    itself where that does not clear it, or where ``polished`` has other vertices than ``dense`` (corners taken in:
    there is nothing to move back along).
    The polish minimises F unconstrained; where it cuts into an obstacle only the vertices there give way."""
    if blocked is None or not blocked.any():
        return polished
    if polished.shape != dense.shape:
        return dense
    share = np.ones(len(dense))
    for _ in range(_HOLD_BACK_HALVINGS):
        ends = np.unique(np.r_[np.flatnonzero(blocked), np.flatnonzero(blocked) + 1])
        share[ends] *= 0.5
        trial = dense + share[:, None] * (polished - dense)
        blocked = _blocked(probe, trial[:-1], trial[1:])
        if blocked is None or not blocked.any():
            return trial
    return dense


def _f_length(vertices, surface, limit) -> float:
    forward, _ = finsler_lengths(surface, vertices[:-1], vertices[1:], limit)
    return float(forward.sum())


def _switchbacks(a, b, surface, limit, ease, leg, side: float = 1.0):
    """Legs from ``a`` to ``b`` ((2,) each), each at most ``leg`` long: (k, 2) vertices after ``a``, ending at
    ``b``, or None where the edge cannot be zig-zagged (it climbs nowhere).

    The edge is cut into teeth; each tooth's two legs run in the two plane directions whose slope, by the
    gradient at the tooth's middle, is the limit's eased by the factor ``1 - ease`` (or the tooth's own
    slope, where that is gentler: a piece steep only in places).
    """
    d = b - a
    plane = float(np.hypot(*d))
    if plane == 0:
        return None
    teeth = max(1, math.ceil(plane / leg))
    for _ in range(_TEETH_GUESSES):  # a first guess of the teeth, then as many as the legs' length asks
        cuts = a + np.linspace(0.0, 1.0, teeth + 1)[:, None] * d
        middle = 0.5 * (cuts[:-1] + cuts[1:])
        gx, gy = evaluate_gradient(surface, middle[:, 0], middle[:, 1])
        steepness = np.hypot(gx, gy)
        step = d / teeth
        rise = gx * step[0] + gy * step[1]
        if np.any(steepness == 0):
            return None
        limit_tangent = np.where(rise >= 0, limit.tan_uphill, limit.tan_downhill)
        target = np.minimum(limit_tangent, np.abs(rise) / (plane / teeth)) * (1 - ease)
        sign = np.where(rise >= 0, 1.0, -1.0)
        along = sign[:, None] * np.column_stack([gx, gy]) / steepness[:, None]  # uphill, or downhill descending
        across = side * np.column_stack([-along[:, 1], along[:, 0]])  # the teeth's side: left of uphill, or right
        c = target / steepness
        s = np.sqrt(1 - c * c)
        total = (along @ step) / c  # each tooth's two legs' summed plane length: alpha + beta
        difference = (across @ step) / s  # alpha - beta
        alpha, beta = 0.5 * (total + difference), 0.5 * (total - difference)
        if np.any(alpha < 0) or np.any(beta < 0) or not np.all(np.isfinite(total)):
            return None
        longest = float(max(alpha.max(), beta.max()))
        if longest <= leg * (1 + 1e-12):
            break
        teeth = math.ceil(teeth * longest / leg)
        if teeth > MAX_LEGS:
            return None
    else:  # (the legs' lengths vary with the gradient at each tooth: they may not settle under ``leg``)
        return None
    left = c[:, None] * along + s[:, None] * across
    right = c[:, None] * along - s[:, None] * across
    steps = np.empty((2 * teeth, 2))
    steps[0::2], steps[1::2] = alpha[:, None] * left, beta[:, None] * right
    vertices = a + np.cumsum(steps, axis=0)
    vertices[1::2] = cuts[1:]  # each tooth ends where it was cut: no drift from rounding
    return vertices


def _passes(chain, surface, limit, bounds, probe) -> bool:
    """Whether the polyline ``chain`` (m, 2) stays in the bounds, off impassable terrain, and within the limit."""
    inside = np.all(
        (chain[:, 0] >= bounds[0])
        & (chain[:, 0] <= bounds[1])
        & (chain[:, 1] >= bounds[2])
        & (chain[:, 1] <= bounds[3])
    )
    if not inside:
        return False
    blocked = _blocked(probe, chain[:-1], chain[1:])
    return (blocked is None or not blocked.any()) and bool(limit.allowed(surface, chain[:-1], chain[1:])[0].all())


def _laid(a, b, surface, limit, leg, bounds, probe, depth: int = 0):
    """Switchbacks from ``a`` to ``b`` that pass the slope check, (k, 2) after ``a``; None where none was found.

    Where no zig-zag of the whole piece passes (it climbs, then descends: over a ridge), each half is laid
    on its own, down to :data:`_SPLIT_DEPTH` halvings.
    """
    for ease in _EASES:
        for side in _SIDES:  # (a path along the bounds or an obstacle has room on one side only)
            trial = _switchbacks(a, b, surface, limit, ease, leg, side)
            if trial is not None and _passes(np.vstack([a, trial]), surface, limit, bounds, probe):
                return trial
        leg *= 0.5
    if depth >= _SPLIT_DEPTH:
        return None
    middle = 0.5 * (a + b)
    halves = []
    for lo, hi in ((a, middle), (middle, b)):
        if limit.allowed(surface, lo[None], hi[None])[0][0]:
            halves.append(hi[None])
            continue
        half = _laid(lo, hi, surface, limit, LEG_FRACTION * float(np.hypot(*(hi - lo))) * 4, bounds, probe, depth + 1)
        if half is None:
            return None
        halves.append(half)
    return np.vstack(halves)


def _drivable(vertices, surface, limit, spacing, bounds, obstacles):
    """The polyline with every edge too steep replaced by switchbacks that pass the slope check:
    ((m, 2) vertices, legs laid, whether every edge passes).

    A failing edge is cut into pieces at most a leg long, and each failing piece zig-zagged on its own
    (the gradient at its middle stands for the gradient along it)."""
    leg = LEG_FRACTION * spacing
    probe = SwitchbackCost(surface, limit, obstacles)
    forward, _ = limit.allowed(surface, vertices[:-1], vertices[1:])
    pieces, legs, drivable = [vertices[:1]], 0, True
    for e in range(len(vertices) - 1):  # the path's edges, a few hundred: each steep one is solved on its own
        a, b = vertices[e], vertices[e + 1]
        if forward[e]:
            pieces.append(b[None])
            continue
        count = max(1, math.ceil(float(np.hypot(*(b - a))) / leg))
        cuts = a + np.linspace(0.0, 1.0, count + 1)[:, None] * (b - a)
        fine, _ = limit.allowed(surface, cuts[:-1], cuts[1:])
        for k in range(count):  # the pieces of one edge, each solved on its own
            if fine[k]:
                pieces.append(cuts[k + 1][None])
                continue
            laid = _laid(cuts[k], cuts[k + 1], surface, limit, leg, bounds, probe)
            if laid is None:
                pieces.append(cuts[k + 1][None])
                drivable = False
            else:
                pieces.append(laid)
                legs += len(laid)
            if legs > MAX_LEGS:  # (the rest is not laid: the path is not drivable as planned)
                return np.vstack([*pieces, vertices[e + 1 :]]), legs, False
    return np.vstack(pieces), legs, drivable


def find_switchback_path(surface, start, goal, bounds, limit, resolution: int, obstacles=None) -> SwitchbackPath | None:
    """The shortest drivable path under ``limit`` (:class:`~rmdijkstra.limits.SlopeLimit`), or None if the
    lattice leaves start and goal apart.

    Parameters
    ----------
    surface : Surface
    start, goal : (2,) float
    bounds : (xmin, xmax, ymin, ymax)
    limit : SlopeLimit
    resolution : int
        Sets the lattice searched: ``2 * resolution - 1`` points per side (the geodesic's first global stage
        has ``resolution``: this one is twice as fine).
    obstacles : Obstacles, optional

    Returns
    -------
    SwitchbackPath or None
    """
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    points_per_side = 2 * resolution - 1
    found = _lattice_path(SwitchbackCost(surface, limit, obstacles), start, goal, bounds, points_per_side)
    if found is None:
        return None
    lattice_vertices, lattice_length = found
    spacing = max(bounds[1] - bounds[0], bounds[3] - bounds[2]) / (points_per_side - 1)
    levels = polish_levels(lattice_vertices, surface, limit, bounds, spacing, POLISH_LEVELS, obstacles)
    polished, lengths, held = levels
    converged = bool(levels.converged.all())
    fine = lengths[-1]
    # Legs as fine as the last polish, but long enough that rounding their ends (at the coordinates' magnitude)
    # tilts them by at most LEG_ROUNDING: a leg's slope is at the limit, and a tilt past it means easing it.
    magnitude = float(np.max(np.abs(np.asarray(bounds, float))))
    finest = max(spacing / 2 ** (POLISH_LEVELS - 1), np.finfo(float).eps * magnitude / (LEG_FRACTION * LEG_ROUNDING))
    vertices, legs, drivable = _drivable(polished, surface, limit, finest, bounds, obstacles)
    if not drivable:  # the lattice of edges within the limit: drivable by construction, a candidate to return
        straight = _lattice_path(
            SurfaceLengthCost(surface, LATTICE_QUADRATURE, obstacles, limit), start, goal, bounds, points_per_side
        )
        if straight is None:  # (the stretches not laid are steeper than the limit: no path to return)
            raise NoPathError(
                start,
                goal,
                f"some steep stretch could not be zig-zagged within {limit} (its "
                f"switchbacks would take over {MAX_LEGS:,} legs, or none passed the slope "
                f"check), and the {points_per_side}-point lattice of edges within it "
                f"leaves them apart; raise {shown('resolution')}, or ease the limit",
            )
        vertices, legs = straight[0], 0
    length = polyline_length(surface, vertices)
    # How far the last level's F-length may lie above its polish's minimum: the rounding's excess there, and
    # Newton's predicted decrease where it stopped (estimates: newton_polish bounds the first by 3 w L / 2).
    rounding = float(levels.above[-1])
    error = np.inf if held or not converged else (level_error(lengths) + rounding + max(length - fine, 0.0)) / fine
    return SwitchbackPath(
        vertices=vertices,
        length=length,
        finsler_length=fine,
        error_estimate=error,
        switchbacks=legs,
        resolution=points_per_side,
        lattice_length=lattice_length,
        drivable=drivable,
        held_back=held,
        converged=converged,
    )


@dataclass(frozen=True)
class PolishedLevels:
    """What :func:`polish_levels` found; it unpacks as ``(vertices, lengths, held)``, as it always has.

    Attributes
    ----------
    vertices : (m, 2) float
        The last level's polyline.
    lengths : (k,) float
        Every level's F-length.
    held : bool
        Whether any level's polish was held back by impassable terrain or an obstacle.
    converged : (k,) bool
        Whether each level's polish met its stopping rule (:func:`~.newton_polish.polish`); a level that did
        not stands for an F-length it has not reached, and the levels' error says nothing then.
    evaluations : int
        The polish's objective evaluations, every level.
    above : (k,) float
        How far above its polish's minimum each level's F-length may lie, estimated: the kink's rounding's
        excess over F at the answer (:attr:`~.newton_polish.Minimised.excess`, bounded by
        :func:`~.newton_polish.smoothing_bound`) and Newton's predicted decrease where it stopped
        (:attr:`~.newton_polish.Minimised.remaining`); 0 where the polish met an obstacle.
    """

    vertices: np.ndarray
    lengths: np.ndarray
    held: bool
    converged: np.ndarray
    evaluations: int = 0
    above: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __iter__(self):
        """``(vertices, lengths, held)``: the three the callers unpack."""
        return iter((self.vertices, self.lengths, self.held))


def polish_levels(
    vertices, surface, limit, bounds, spacing: float, levels: int, obstacles=None, first_level: int = 0
) -> PolishedLevels:
    """A path polished on cuts ``spacing`` long, then half that, ``levels`` times in all: the last polyline
    (m, 2), every level's F-length (levels,), whether any level's polish was held back by impassable
    terrain or an obstacle (the levels then say nothing of the error: the constrained path touches them),
    and whether each converged (:class:`PolishedLevels`).

    With ``first_level`` k > 0, ``vertices`` is taken as already polished through level k - 1 (the polyline
    this returned for ``levels`` k): only levels k to ``levels`` - 1 are run, the same as those of the whole
    run, and their F-lengths (levels - k,) returned; a polish continued to finer cuts, not solved again."""
    lengths, held, converged, evaluations, aboves = [], False, [], 0, []
    for level in range(first_level, levels):  # the same path, polished on finer and finer cuts
        # (a polish of a polished path, cut finer, starts near its answer: the widest rounding moved it off)
        smoothings = SMOOTHINGS if level == 0 else WARM_SMOOTHINGS
        found = _polished(vertices, surface, limit, bounds, obstacles, spacing / 2**level, smoothings)
        vertices = found.vertices
        lengths.append(_f_length(vertices, surface, limit))
        held |= found.held
        converged.append(found.converged)
        evaluations += found.evaluations
        aboves.append(found.above)
    return PolishedLevels(vertices, np.array(lengths), held, np.array(converged, bool), evaluations, np.array(aboves))


def level_error(lengths) -> float:
    """The error of the last of F-lengths polished at spacings halved each time ((k,), k >= 3), a length:
    the geometric tail of its last two differences, at the observed ratio or :data:`FIRST_ORDER_RATIO`,
    whichever is larger, :data:`TAIL_SAFETY` times over; inf where they fall no faster than
    :data:`_STALLED_RATIO` (not converging).

    Differences that no longer fall (the polish's own rounding, a rise, or a level whose polish came out
    longer and kept its start) leave the largest as the estimate, as many times over.
    """
    before, last = lengths[-3] - lengths[-2], lengths[-2] - lengths[-1]
    if before <= 0.0 or last <= 0.0:  # no trend to extrapolate
        return float(TAIL_SAFETY * max(abs(before), abs(last)))
    ratio = max(last / before, FIRST_ORDER_RATIO)
    if ratio >= _STALLED_RATIO:
        return np.inf
    return float(TAIL_SAFETY * last * ratio / (1.0 - ratio))
