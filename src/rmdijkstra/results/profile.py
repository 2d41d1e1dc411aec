"""Path statistics and the elevation profile of a :class:`~rmdijkstra.PlanResult`, measured along the path itself.

The path is the one the result stands for: for ``geodesic`` its smooth curve
(a :class:`~rmdijkstra.geodesic.SpectralCurve`, element by element), for the
graph methods (and a geodesic whose refinement fell back on a polyline) each
straight segment of ``result.vertices``. Every piece (segment or element) is
a curve c(s), s in [0, 1], with plane velocity v = c'(s); along it

* ``dz/ds = grad z(c) . v`` (the rise),
* the surface speed is ``sqrt(|v|^2 + (grad z . v)^2)``,
* the directional slope is ``atan(grad z . u)``, u = v / |v| the unit plane tangent.

How it is integrated
--------------------
On a surface with breaklines (a raster: its knot lines, and a geographic raster's meridians and parallels)
the segments and elements are first cut where they cross them (:mod:`rmdijkstra.numerics.piecewise`, as the
surface's own lengths are), so that every piece is analytic. Each piece is cut into panels of Gauss-Legendre order
:data:`~rmdijkstra.metric.PANEL_QUADRATURE`, their lengths by
:func:`rmdijkstra.metric.panel_lengths` (the one integrand of every length,
:func:`rmdijkstra.metric.surface_speed`), the panels doubled on every piece
whose surface length still changes by more than :data:`PANEL_RTOL` relative
(as :func:`~rmdijkstra.surface_length` does), from one panel on a piece so cut, two otherwise; every panel is
sampled once, at the level where its piece settles. Gain and loss integrate
``max(dz/ds, 0)`` and ``max(-dz/ds, 0)``, which have kinks where the rise
changes sign: a Gauss rule across a kink converges only algebraically (about
``h^2``). So the rise's sign changes are found first (between the panel's own
nodes, then by Chandrupatla's method to the last bits, or until a cut there misses at most eps of the
integral), every panel holding one is cut there (the others keep their samples), and
Gauss-Legendre on the pieces between converges geometrically again. The steepest slope is the largest
sampled one, its 16 best local maxima refined by a shrinking grid search. Each step of the roots and of the
maxima is one evaluation of the surface on all of them, so a short route costs a few dozen calls. The
total variation ``V = int |dz/ds| ds`` is what is integrated; with the net rise
``N = z(end) - z(start)`` from the heights themselves, ``gain = (V + N) / 2``
and ``loss = (V - N) / 2``, so that ``gain - loss`` is ``N`` to rounding.

Measured accuracy (the closed forms are checked in ``tests/test_profile.py``; the
other figures were measured once): across ``3 sin x``
(the straight segment and the geodesic, a spectral curve) gain and loss agree
with their closed forms to 2e-16 and 7e-16 relative, the steepest slope with
atan(3) to the last bit; on a lattice path of 82 segments over
``3 sin 3x + cos 2y`` the gain agrees with a Richardson-extrapolated dense
sampling to 8e-12 (the sampling's own limit); a curved geodesic's (one-peak)
agree with a sampling of its curve at 2e6 points to 3e-14. Without the cuts, 16-point Gauss
panels across that one segment of ``3 sin x`` miss ``int |dz/ds|`` by 2e-3
relative with 2 panels and still 1.4e-8 with 1024. The profile's distances
agree with the closed-form arc length (an incomplete elliptic integral) to
7e-16 (segment) and 4e-15 (geodesic) of the length, far inside the 1e-9
asked for. The slope is first order in the path's direction, where a length
is second order: a geodesic on a tilted plane, exact in length to rounding,
shows its 1e-12 rad wobble as a few 1e-10 degrees of slope. These figures were measured with the
bisection and golden-section search of before; the present finders agree with them to
:data:`STATISTICS_RTOL`. On a raster the cuts at the knot lines make the figures more accurate than before:
on a straight route over matplotlib's jacksboro DEM (a third of its diagonal) the old gain, at most 1024
panels a segment, was 8e-10 relative from the new; with 4096 and 16384 panels 2e-11 and 1.7e-13. A sign change
that two neighbouring nodes both miss (the rise touching zero and coming back
between them) is not cut at; its error is twice the tiny area of that excursion.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from os import PathLike
from typing import Any

import numpy as np

from .._validation import _as_int
from ..errors import InvalidValueError
from ..metric import PANEL_QUADRATURE, gauss_legendre, panel_lengths, panel_sums, path_speeds
from ..numerics.curves import SpectralCurve
from ..numerics.piecewise import breaklines, element_crossings, element_pieces, split_polyline
from ..numerics.roots import bisected_roots, bracketed_roots, golden_maxima, grid_maxima
from ..surfaces.protocol import evaluate_gradient, evaluate_height
from ._types import PlanResultBase
from .formats import wrap_longitude, write_whole

__all__ = [
    "PathStatistics",
    "Profile",
    "path_statistics",
    "elevation_profile",
    "profile_csv",
    "DEFAULT_PROFILE_POINTS",
    "CSV_COLUMNS",
]

#: Points of :meth:`PlanResult.profile <rmdijkstra.PlanResult.profile>` by default.
DEFAULT_PROFILE_POINTS = 200

#: A piece's panels are doubled until its surface length changes by at most this, relative.
PANEL_RTOL = 1e-13
#: Panels per piece to start from (a segment or an element of a smooth curve).
INITIAL_PANELS = 2
#: Panels to start from on a piece cut at the surface's breaklines: analytic, and often a fraction of a cell.
INITIAL_CUT_PANELS = 1
#: Most panels per piece: beyond, the surface is not smooth along the piece, and more buys little.
MAX_PANELS = 1024

#: Bisection stops when a sign change is bracketed this tightly in s (a piece is s in [0, 1]): the last bits.
_ROOT_WIDTH = 4 * np.finfo(float).eps
#: ... or when a cut there misses at most this much of ``int |dz/ds|``, relative to the largest ``|dz/ds|``
#: sampled times the bracket's width (a sliver of width w with ``|dz/ds| <= |rise|`` at the cut).
_ROOT_AREA_RTOL = np.finfo(float).eps
#: A bracket of width at most 1 halves below _ROOT_WIDTH within this many steps; a guard, never reached.
_MAX_BISECTIONS = 64

#: The largest sampled slopes that are refined to the true maximum.
_SLOPE_CANDIDATES = 16
#: The reference's golden-section steps: the bracket (two node spacings) shrinks by 0.618 per step, to 4e-14 of it.
_GOLDEN_STEPS = 64
#: Points of each step of the maximum's grid search: the bracket shrinks 32-fold per step ...
_GRID_POINTS = 63
#: ... in this many steps to 1e-9 of its two node spacings: the sampled maximum is then short of the true one
#: by about ``f'' h^2 / 2``, h that width, 5e-19 of ``f''`` times the spacing squared (below rounding).
_GRID_STEPS = 6

#: Every figure of :func:`measure_statistics` agrees with the reference (``reference=True``, as measured before
#: issue 27) to this, relative (the slopes in degrees), on smooth surfaces; on a raster with the reference's
#: panels refined to convergence (its 1024 at most leave up to 1e-9: Gauss across the knot lines converges
#: algebraically). ``tests/test_statistics_speed.py`` checks it on a DEM, a sine and the paper's scenarios.
STATISTICS_RTOL = 1e-11

#: The profile's CSV columns, in order.
CSV_COLUMNS = ("distance", "x", "y", "z", "slope")
#: Every float written with round-trip precision.
_CSV_FORMAT = "%.17g"

#: Newton steps of the profile's inversion of the cumulative length (quadratic: a handful suffice).
_MAX_NEWTON_STEPS = 30
#: The inversion stops when every point's distance is this close, relative to the length.
_PROFILE_RTOL = 1e-14


# ------------------------------------------------------------------------------------------- the path


class _Segments:
    """A polyline's straight segments a + s d, s in [0, 1]: piece i is segment i; ``ends`` (2, 2) its ends."""

    #: Whether the segments were cut at the surface's breaklines (see :func:`_path_of`).
    cut = False

    def __init__(self, vertices: np.ndarray) -> None:
        vertices = np.asarray(vertices, dtype=float)
        self.ends = vertices[[0, -1]]
        if len(vertices) == 1:  # start equals goal: one segment of length 0 keeps the arithmetic uniform
            vertices = np.vstack([vertices, vertices])
        self.a, self.b = vertices[:-1], vertices[1:]
        self.d = np.diff(vertices, axis=0)
        self.pieces = len(self.d)

    def evaluate(self, piece: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points and velocities (M, 2) of pieces ``piece`` (M,) at local ``s`` (M,)."""
        d = self.d[piece]
        # From the nearer end, so that s = 0 and s = 1 are a and b exactly (a + (b - a) need not be b).
        near_a = (s <= 0.5)[:, None]
        return np.where(near_a, self.a[piece] + s[:, None] * d, self.b[piece] - (1.0 - s)[:, None] * d), d


class _Elements:
    """A :class:`SpectralCurve`'s elements, each a polynomial in its own local parameter s in [0, 1].

    Evaluated by the curve's own :meth:`~rmdijkstra.numerics.curves.SpectralCurve.evaluate_elements`, element
    by element. ``ends`` (2, 2) are the start and the goal, which the interpolant meets only to rounding.
    """

    cut = False

    def __init__(self, curve: SpectralCurve, ends: np.ndarray) -> None:
        self.ends = ends
        self.evaluate = curve.evaluate_elements
        self.pieces = curve.elements


class _Cut:
    """A path's pieces cut where they cross the surface's breaklines: piece j is ``[lo_j, hi_j]`` of piece
    ``owner_j`` of ``base``, in its own local s in [0, 1] (velocities per unit of that s)."""

    cut = True

    def __init__(self, base: _Elements, owner: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        self.base, self.owner, self.lo, self.hi = base, owner, lo, hi
        self.ends = base.ends
        self.pieces = len(owner)

    def evaluate(self, piece: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points and velocities (M, 2) of pieces ``piece`` (M,) at local ``s`` (M,)."""
        lo, hi = self.lo[piece], self.hi[piece]
        width = hi - lo
        # From the nearer end, so that s = 0 and s = 1 are the cuts exactly.
        at = np.where(s <= 0.5, lo + s * width, hi - (1.0 - s) * width)
        points, velocities = self.base.evaluate(self.owner[piece], at)
        return points, velocities * width[:, None]


def _path_of(result, cut: bool = False):
    """The result's path as pieces, and its surface; an InvalidValueError without a surface.

    Its ``ends`` are the result's first and last vertices, its start and goal: a smooth curve's interpolant
    meets them only to rounding (the planner states a geodesic's vertices' ends exactly as well). With
    ``cut``, on a surface with breaklines (a raster), the pieces are cut where they cross them (a geographic
    raster's meridians and parallels too), so that every piece is analytic and its Gauss panels converge
    geometrically, not algebraically across a line (the pieces the surface's own lengths are measured on).
    """
    surface = getattr(result, "surface", None)
    if surface is None:
        raise InvalidValueError(
            "this PlanResult has no surface to measure its path on (it was unpickled, and its surface does not "
            "pickle); plan again with a surface that pickles (an expression, GaussianPeaks or a class)"
        )
    curve = getattr(result, "smooth_curve", None)
    vertices = np.asarray(result.vertices, dtype=float)
    lines = breaklines(surface) if cut else None
    if isinstance(curve, SpectralCurve):
        elements = _Elements(curve, vertices[[0, -1]])
        if lines is None:
            return surface, elements
        own = getattr(surface, "curve_cuts", None)  # a geographic raster's lines are curves: it cuts its own
        cut_element, cut_s = own(curve) if own is not None else element_crossings(curve, lines)[:2]
        return surface, _Cut(elements, *element_pieces(curve.elements, cut_element, cut_s))
    if lines is None or len(vertices) < 2:
        return surface, _Segments(vertices)
    own = getattr(surface, "split_polyline", None)
    points = own(vertices)[0] if own is not None else split_polyline(vertices, lines)[0]
    segments = _Segments(points)
    segments.ends, segments.cut = vertices[[0, -1]], True
    return surface, segments


def _rise_and_speed(surface, path, piece: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``dz/ds = grad z . v`` and the plane speed ``|v|`` at local ``s`` on ``piece`` (same shape as ``s``).

    By :func:`rmdijkstra.metric.path_speeds`, in its chunks.
    """
    _, rise, plane = path_speeds(surface, path.evaluate, piece, s)
    return rise, plane


def _surface_speed_at(surface, path, piece: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The length integrand at local ``s`` on ``piece``: metric's, the one every length here is made of."""
    return path_speeds(surface, path.evaluate, piece, s)[0]


def _tangent_slope(rise: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """``|grad z . u|``, the tangent of the slope's size; 0 where the path stands still (|v| = 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(speed > 0.0, np.abs(rise) / speed, 0.0)


# ---------------------------------------------------------------------------------------- the panels


@dataclass(frozen=True, eq=False)
class _Panels:
    """Every piece cut into panels fine enough for :data:`PANEL_RTOL`, in path order.

    ``piece``, ``lo``, ``width`` (P,): the panel's piece and its interval [lo, lo + width] in s.
    ``samples`` (P, q + 2): s at the panel's ends and Gauss nodes, increasing; ``rise``, ``speed`` there.
    ``lengths`` (P,): each panel's surface length.
    """

    surface: Any
    path: _Segments | _Elements | _Cut
    piece: np.ndarray
    lo: np.ndarray
    width: np.ndarray
    samples: np.ndarray
    rise: np.ndarray
    speed: np.ndarray
    lengths: np.ndarray


def _refined_lengths(surface, path, pieces: np.ndarray, panels: int) -> np.ndarray:
    """(len(pieces),) surface lengths of ``pieces``, each by ``panels`` Gauss-Legendre panels (metric's)."""
    width = 1.0 / panels
    lo = np.tile(np.arange(panels) * width, len(pieces))
    lengths = panel_lengths(
        surface, path.evaluate, np.repeat(pieces, panels), lo, np.full(lo.size, width), PANEL_QUADRATURE
    )
    return lengths.reshape(len(pieces), panels).sum(axis=1)


def _sampled_panels(surface, path, pieces: np.ndarray, panels: int) -> dict[str, np.ndarray]:
    """``pieces`` (A,) each cut into ``panels`` equal panels, sampled at their ends and Gauss nodes.

    Returns the arrays of :class:`_Panels` for the A ``panels`` panels (``piece``, ``local``: the panel's
    place in its piece, ``lo``, ``width``, ``samples``, ``rise``, ``speed``, ``lengths``), and ``total`` (A,),
    each piece's length: as :func:`_refined_lengths` measures it, float for float (the same nodes and rule).
    """
    nodes, _ = gauss_legendre(PANEL_QUADRATURE)
    width = 1.0 / panels
    piece, local = np.repeat(pieces, panels), np.tile(np.arange(panels), len(pieces))
    lo = local * width
    samples = lo[:, None] + width * np.r_[0.0, nodes, 1.0][None, :]
    samples[:, -1] = np.where(local == panels - 1, 1.0, samples[:, -1])  # a piece's end is s = 1 exactly
    surface_speed, rise, speed = path_speeds(surface, path.evaluate, piece[:, None], samples)
    widths = np.full(piece.size, width)
    lengths = panel_sums(surface_speed[:, 1:-1], widths, PANEL_QUADRATURE)  # metric's rule on the Gauss nodes
    return {
        "piece": piece,
        "local": local,
        "lo": lo,
        "width": widths,
        "samples": samples,
        "rise": rise,
        "speed": speed,
        "lengths": lengths,
        "total": lengths.reshape(len(pieces), panels).sum(axis=1),
    }


def _panels(result, cut: bool = True) -> _Panels:
    """The result's path cut into panels, each piece refined until its surface length settles.

    ``cut``: the pieces cut at the surface's breaklines first (see :func:`_path_of`), and started from
    :data:`INITIAL_CUT_PANELS` panels (each is analytic). Every piece's panels are sampled once, at the
    level it settles at: the samples of its final panels are those its length was checked on.
    """
    surface, path = _path_of(result, cut)
    pieces = np.arange(path.pieces)
    start = INITIAL_CUT_PANELS if path.cut else INITIAL_PANELS
    lengths = _refined_lengths(surface, path, pieces, start)
    active, panels, final = pieces, start, []
    while active.size and panels < MAX_PANELS:  # a loop over refinement levels, each vectorised
        panels *= 2
        level = _sampled_panels(surface, path, active, panels)
        settled = np.abs(level["total"] - lengths[active]) <= PANEL_RTOL * level["total"]
        lengths[active] = level["total"]
        done = settled if panels < MAX_PANELS else np.ones_like(settled)  # the finest level is final either way
        keep = np.repeat(done, panels)
        final.append({name: values[keep] for name, values in level.items() if name != "total"})
        active = active[~settled]
    every = {name: np.concatenate([level[name] for level in final]) for name in final[0]}
    order = np.lexsort((every["local"], every["piece"]))  # path order: by piece, then panel
    every = {name: values[order] for name, values in every.items()}
    return _Panels(
        surface,
        path,
        every["piece"],
        every["lo"],
        every["width"],
        every["samples"],
        every["rise"],
        every["speed"],
        every["lengths"],
    )


def _sign_changes(panels: _Panels, reference: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Where the rise changes sign: (panel (R,), s (R,)), each bracketed between two samples, then closed to
    :data:`_ROOT_WIDTH` by Chandrupatla's method (by bisection with ``reference``, as before)."""
    negative = panels.rise < 0.0  # a zero counts as non-negative: its bracket closes on it
    row, column = np.nonzero(negative[:, 1:] != negative[:, :-1])
    a, b = panels.samples[row, column], panels.samples[row, column + 1]
    piece = panels.piece[row]

    def rise_at(rows, s):
        return _rise_and_speed(panels.surface, panels.path, piece[rows], s)[0]

    if reference:
        return row, bisected_roots(rise_at, a, b, negative[row, column], _ROOT_WIDTH, _MAX_BISECTIONS)
    fa, fb = panels.rise[row, column], panels.rise[row, column + 1]
    # A cut may miss eps of the largest |rise| times its bracket's first width: over all cuts (their brackets
    # do not overlap) at most eps max|rise| per piece, the rounding of an integral of |rise| over it.
    area = _ROOT_AREA_RTOL * (b - a) * float(np.abs(panels.rise).max(initial=0.0))
    return row, bracketed_roots(rise_at, a, b, fa, fb, _ROOT_WIDTH, area)


def _cut_at(panels: _Panels, panel: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, ...]:
    """The panels that hold points ``s`` (in ``panel``) cut there: (piece, start, end) of every sub-interval of
    those panels (no other), in path order."""
    holding = np.unique(panel)
    cut_panel = np.r_[holding, panel]
    cut_s = np.r_[panels.lo[holding], s]
    order = np.lexsort((cut_s, cut_panel))
    cut_panel, cut_s = cut_panel[order], cut_s[order]
    ends = panels.lo + panels.width
    following = np.r_[cut_s[1:], 0.0]
    last_of_panel = np.r_[cut_panel[1:] != cut_panel[:-1], True]
    stop = np.where(last_of_panel, ends[cut_panel], following)
    return panels.piece[cut_panel], cut_s, stop, holding


# ------------------------------------------------------------------------------------------ statistics


@dataclass(frozen=True)
class PathStatistics:
    """What a path climbs and how steep it is, measured along the path itself.

    Attributes
    ----------
    surface_length : float
        The result's ``length``: the surface length of the path.
    plane_length : float
        Length of the path's projection in the plane (for ``geodesic``, of the smooth curve).
    elevation_gain, elevation_loss : float
        Total ascent ``int max(dz/ds, 0) ds`` and total descent ``int max(-dz/ds, 0) ds``, both >= 0;
        ``elevation_gain - elevation_loss`` is ``z(goal) - z(start)`` to rounding.
    max_slope : float
        Degrees: the steepest directional slope ``atan(|grad z . u|)`` along the path, u the unit plane tangent.
    mean_slope : float
        Degrees: that slope's mean weighted by plane distance (0 for a path of plane length 0).
    """

    surface_length: float
    plane_length: float
    elevation_gain: float
    elevation_loss: float
    max_slope: float
    mean_slope: float

    def to_dict(self) -> dict[str, float]:
        """The six figures as a JSON-ready dict of floats."""
        return {
            "surface_length": self.surface_length,
            "plane_length": self.plane_length,
            "elevation_gain": self.elevation_gain,
            "elevation_loss": self.elevation_loss,
            "max_slope": self.max_slope,
            "mean_slope": self.mean_slope,
        }


def _max_tangent_slope(panels: _Panels, reference: bool = False) -> float:
    """The largest ``|grad z . u|`` along the path: the sampled maximum, its best local maxima refined.

    The local maxima among the samples (in path order) are each refined between their two neighbouring
    samples in the panel, all at once, by a shrinking grid search (:func:`~rmdijkstra.numerics.roots.grid_maxima`;
    golden-section search with ``reference``, as before); so the maximum is the path's, not the nodes'.
    """
    f = _tangent_slope(panels.rise, panels.speed)  # (P, q + 2)
    flat = f.reshape(-1)
    best = float(flat.max())
    if best == 0.0:
        return 0.0
    before, after = np.r_[-np.inf, flat[:-1]], np.r_[flat[1:], -np.inf]
    peaks = np.flatnonzero((flat >= before) & (flat >= after))
    peaks = peaks[np.argsort(flat[peaks])[::-1][:_SLOPE_CANDIDATES]]
    row, column = np.divmod(peaks, f.shape[1])
    a = panels.samples[row, np.maximum(column - 1, 0)]
    b = panels.samples[row, np.minimum(column + 1, f.shape[1] - 1)]
    piece = panels.piece[row]

    def slope_at(s):
        rows = piece.reshape(piece.shape + (1,) * (s.ndim - 1))  # (C,) or (C, 1) against s (C,) or (C, G)
        return _tangent_slope(*_rise_and_speed(panels.surface, panels.path, rows, s))

    if reference:
        refined = golden_maxima(slope_at, a, b, _GOLDEN_STEPS)
    else:
        refined = grid_maxima(slope_at, a, b, _GRID_POINTS, _GRID_STEPS)
    return max(best, float(np.max(refined)))


def path_statistics(result) -> PathStatistics:
    """Length, plane length, elevation gain and loss, and the maximum and mean slope of a result's path.

    A :class:`~rmdijkstra.PlanResult`'s are measured once, when first asked for, and kept
    (:attr:`PlanResult.statistics <rmdijkstra.PlanResult.statistics>`); :func:`measure_statistics` measures anew.

    Parameters
    ----------
    result : PlanResult
        With its ``surface`` (not None).

    Returns
    -------
    PathStatistics

    Raises
    ------
    InvalidValueError
        If ``result.surface`` is None (unpickled from a surface that does not pickle).

    Examples
    --------
    Up a plane of slope 1/2 for 4 units: a rise of 2 at atan(1/2) all the way.

    >>> import rmdijkstra
    >>> r = rmdijkstra.plan("0.5*x", (0, 0), (4, 0), bounds=(0, 4, -1, 1), samples=0)
    >>> s = r.statistics
    >>> round(s.elevation_gain, 12), round(s.elevation_loss, 12), round(s.max_slope, 9), round(s.mean_slope, 9)
    (2.0, 0.0, 26.565051177, 26.565051177)
    """
    if isinstance(result, PlanResultBase):  # measured once per result, and kept (PlanResult.statistics)
        return result.statistics  # type: ignore[attr-defined]  # the base knows no properties
    return measure_statistics(result)


def measure_statistics(result, reference: bool = False) -> PathStatistics:
    """:func:`path_statistics`, measured anew (no result keeps what this returns).

    Parameters
    ----------
    result : PlanResult
    reference : bool
        Measure as before issue 27, for comparison: the pieces not cut at the breaklines, the sign changes
        bisected, the maxima golden-section searched. Equal to within :data:`STATISTICS_RTOL`.

    Returns
    -------
    PathStatistics
    """
    panels = _panels(result, cut=not reference)
    nodes, weights = gauss_legendre(PANEL_QUADRATURE)
    piece, start, stop, holding = _cut_at(panels, *_sign_changes(panels, reference))
    span = stop - start
    s = start[:, None] + span[:, None] * nodes[None, :]
    rise, speed = _rise_and_speed(panels.surface, panels.path, piece[:, None], s)
    # The panels without a sign change: their own Gauss nodes, sampled already (the same s, to the bit).
    smooth = np.ones(len(panels.piece), bool)
    smooth[holding] = False
    rise = np.vstack([rise, panels.rise[smooth, 1:-1]])
    speed = np.vstack([speed, panels.speed[smooth, 1:-1]])
    w = np.r_[span, panels.width[smooth]][:, None] * weights[None, :]
    variation = float((w * np.abs(rise)).sum())  # int |dz/ds| ds, smooth between the cuts
    plane = float((w * speed).sum())
    slope_integral = float((w * speed * np.arctan2(np.abs(rise), speed)).sum())  # int atan(|g . u|) |v| ds
    heights = evaluate_height(panels.surface, panels.path.ends[:, 0], panels.path.ends[:, 1])
    net = float(heights[1] - heights[0])
    # V >= |N| but for rounding (and a gradient that is not the height's own derivative): clip at 0.
    gain, loss = max(0.5 * (variation + net), 0.0), max(0.5 * (variation - net), 0.0)
    return PathStatistics(
        surface_length=float(result.length),
        plane_length=plane,
        elevation_gain=gain,
        elevation_loss=loss,
        max_slope=math.degrees(math.atan(_max_tangent_slope(panels, reference))),
        mean_slope=math.degrees(slope_integral / plane) if plane > 0.0 else 0.0,
    )


# --------------------------------------------------------------------------------------------- profile


@dataclass(frozen=True, eq=False)
class Profile:
    """The elevation profile of a path: n points equally spaced in surface distance, from start to goal.

    Attributes
    ----------
    distance : (n,) float
        Surface distance from the start, from 0 to the result's ``length``.
    x, y : (n,) float
        The points in the plane.
    z : (n,) float
        Their heights.
    slope : (n,) float
        Degrees: the signed directional slope ``atan(grad z . u)`` along the path, positive uphill.
    longitude, latitude : (n,) float or None
        On a geographic raster, the points in its own longitude and latitude (None elsewhere).
    """

    distance: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    slope: np.ndarray
    longitude: np.ndarray | None = None
    latitude: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.distance)

    def to_csv(self, path: str | PathLike | None = None) -> str:
        """The profile as CSV text, header ``distance,x,y,z,slope`` (with ``longitude,latitude`` after y on a
        geographic raster, longitudes -180..180 as in GeoJSON and GPX); also written to ``path`` when given, whole
        or not at all.

        Parameters
        ----------
        path : str or path-like, optional

        Returns
        -------
        str
        """
        return profile_csv(self, path)


def profile_csv(profile, path: str | PathLike | None = None) -> str:
    """A :class:`~rmdijkstra.profile.Profile` as CSV: header ``distance,x,y,z,slope``, one row per point.

    Parameters
    ----------
    profile : Profile
    path : str or path-like, optional
        Where to write the text as well.

    Returns
    -------
    str
        Floats in round-trip precision (``%.17g``). On a geographic raster ``longitude,latitude`` follow
        ``y``: longitudes -180..180 whatever the raster's convention (0..360 included), as in the GeoJSON
        and GPX of the same route.
    """
    columns: tuple[str, ...] = CSV_COLUMNS
    if profile.longitude is not None:  # a geographic raster: its longitude and latitude too, after y
        columns = (*CSV_COLUMNS[:3], "longitude", "latitude", *CSV_COLUMNS[3:])
    values = {column: getattr(profile, column) for column in columns}
    if profile.longitude is not None:
        values["longitude"] = wrap_longitude(profile.longitude)
    table = np.column_stack([values[column] for column in columns])
    buffer = io.StringIO()
    np.savetxt(buffer, table, fmt=_CSV_FORMAT, delimiter=",", header=",".join(columns), comments="")
    text = buffer.getvalue()
    if path is not None:
        write_whole(path, text)
    return text


def _as_points_count(n, name: str = "n") -> int:
    """``n`` as an integer >= 2 (a profile or a resampled path needs both ends)."""
    return _as_int(n, name, minimum=2)


def _locate_distances(panels: _Panels, fractions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Piece and s (m,) of the points at ``fractions`` (m,) in [0, 1] of the surface length.

    The panel holding each distance comes from the cumulative panel lengths; within it Newton's method solves
    ``C_j + int_lo^s speed = D`` (the integral by Gauss-Legendre on [lo, s], the derivative the speed at s).
    """
    cumulative = np.r_[0.0, np.cumsum(panels.lengths)]
    total = cumulative[-1]
    target = fractions * total
    panel = np.minimum(np.searchsorted(cumulative[1:], target, side="left"), len(panels.lengths) - 1)
    lo, width, length = panels.lo[panel], panels.width[panel], panels.lengths[panel]
    piece = panels.piece[panel]
    remaining = target - cumulative[panel]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = lo + width * np.clip(np.where(length > 0.0, remaining / length, 0.0), 0.0, 1.0)
    moving = length > 0.0  # a panel of length 0 (the path stands still): any s is the point
    for _ in range(_MAX_NEWTON_STEPS):  # every point's step at once
        covered = panel_lengths(panels.surface, panels.path.evaluate, piece, lo, s - lo, PANEL_QUADRATURE)
        surface_speed = _surface_speed_at(panels.surface, panels.path, piece, s)
        miss = covered - remaining
        if not np.any(moving & (np.abs(miss) > _PROFILE_RTOL * total)):
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(moving & (surface_speed > 0.0), miss / surface_speed, 0.0)
        s = np.clip(s - step, lo, lo + width)
    # The ends exactly: the start and the goal.
    s[fractions == 0.0], piece[fractions == 0.0] = 0.0, 0
    s[fractions == 1.0], piece[fractions == 1.0] = 1.0, panels.path.pieces - 1
    return piece, s


def elevation_profile(result, n: int = DEFAULT_PROFILE_POINTS) -> Profile:
    """The elevation profile of a result's path at ``n`` points equally spaced in surface distance.

    The cumulative surface length is inverted numerically (panels as for :func:`path_statistics`, then
    Newton's method within a panel) to about 1e-14 of the length on smooth surfaces.

    Parameters
    ----------
    result : PlanResult
        With its ``surface`` (not None).
    n : int
        Number of points, >= 2 (the start and the goal included).

    Returns
    -------
    Profile
        ``distance`` is ``linspace(0, result.length, n)``.

    Raises
    ------
    InvalidValueError
        If ``n`` is not an integer >= 2 (a bool, NaN, 1.5), or ``result.surface`` is None.
    InvalidTypeError
        If ``n`` is not a number at all (a string, None).
    """
    n = _as_points_count(n)
    panels = _panels(result)
    fractions = np.linspace(0.0, 1.0, n)
    piece, s = _locate_distances(panels, fractions)
    points, velocities = panels.path.evaluate(piece, s)
    points[[0, -1]] = panels.path.ends  # the start and the goal exactly
    gx, gy = evaluate_gradient(panels.surface, points[:, 0], points[:, 1])
    rise = gx * velocities[:, 0] + gy * velocities[:, 1]
    slope = np.degrees(np.arctan2(rise, np.hypot(velocities[:, 0], velocities[:, 1])))
    z = evaluate_height(panels.surface, points[:, 0], points[:, 1])
    # Distances in the result's own length (measured the same way to about 1e-12), so the last is it exactly.
    distance = np.linspace(0.0, float(result.length), n)
    longitude = latitude = None
    frame = getattr(result.surface, "frame", None)
    if frame is not None and frame.geographic:  # a geographic raster's points as the user knows them too
        longitude, latitude = frame.from_plane(points[:, 0], points[:, 1])
    return Profile(
        distance=distance,
        x=points[:, 0].copy(),
        y=points[:, 1].copy(),
        z=z,
        slope=slope,
        longitude=longitude,
        latitude=latitude,
    )
