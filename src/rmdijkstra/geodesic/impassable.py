"""The geodesic around impassable terrain: a raster's no-data, skirted along the edge of passable terrain.

Passable terrain is closed: the interpolation cells none of whose four
centres is no-data, with their edges. Its boundary runs along the lines
through the cell centres, so the shortest path in it is made of free
geodesics joined at *contacts* with that boundary:

- **corners**: the boundary's reflex corners (a centre with one blocked cell
  of the four around it, or two diagonal ones), where the path bends round
  a blocked cell;
- **edges**: stretches of a straight run of the boundary that the terrain
  pulls the path across; the path meets and leaves such a stretch
  tangentially, or at the run's own corner.

The free pieces are refined on the raster without its no-data
(:attr:`~rmdijkstra.surfaces.raster.RasterSurface.without_no_data`: the same
heights on passable terrain) with their ends held; an edge's piece is the
straight line along it, exact. The contacts are an active set, changed one
at a time:

1. A piece that enters blocked cells gets a corner: among the reflex
   corners of the blocked regions it enters that lie between the path and
   the corridor's lattice path (which is passable, and so fixes on which
   side of each blocked region the path goes), the one farthest from the
   piece. Where there is none (or the corner was released before), the
   piece crosses a straight run of the boundary, and the stretch of that run
   between its first and last crossings becomes an edge (absorbing a corner
   at its end; beside a stretch of the same run, lengthening that stretch
   instead). Where no run is crossed either, and the piece leaves or
   meets an edge, that edge's ends slide first as in step 2: a new edge's
   ends are where the piece it replaced crossed it, at an angle, and the
   free piece from there may turn straight back into the obstacle.
2. Once every piece is passable, a corner the path does not bend round is
   released: one of its blocked cells must lie inside the path's turn there
   (a condition on directions, the same in any coordinates). An edge's end
   where the path arrives or leaves at an angle away from the edge slides
   along it to where the path meets it tangentially: a root of the
   tangent's component across the edge, by Brent's method.

The searches of one query (its corridors, on each lattice) share their free
pieces, by their ends, and the searches that settled: a search that meets
a set of contacts another met before (the same path) takes that one's
answer. A corridor's own free curve, from the start to the goal, is its own.

A set of contacts met twice, more than :data:`_MAX_CHANGES` changes, or more
than :data:`_MAX_LONGER` passable paths in a row longer than the shortest, stops
the search unconverged, with the shortest passable path it measured; so does
a settled path longer than one measured before (by more than rounding, or
for a screening, whose pieces have no estimate, by more than its ``rtol``). The
path is the free pieces and the edges joined, measured on the raster's
heights. Its error estimate is the length-weighted sum of the pieces' own,
plus what the tolerance on each tangent point can cost; with no estimate
where a piece has none, or where the contacts did not settle.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from itertools import pairwise

import numpy as np
from scipy.optimize import brentq
from scipy.spatial import cKDTree

from ..metric import polyline_length
from ..surfaces.protocol import Surface, evaluate_gradient
from .boundary import Edge, RasterBoundary, wedge_holds
from .curves import SpectralCurve, chebyshev_points, element_points
from .polygons import PolygonBoundary
from .refine import Refined, first_curve, measured

__all__ = ["Contacts", "FAILURES", "around_impassable", "enters_blocked"]

# A refined piece is checked against blocked cells on the polyline through this many times its degree of
# points per element, each of its segments exactly (every cell it crosses).
_CHECK_DENSITY = 4
# A free piece starts from at most this many inner points of its shape.
_SHAPE_POINTS = 15
# ... and from one where it lies within this fraction of its length of its chord (its start is then that chord).
_STRAIGHT_SHAPE = 1e-3
# The contacts change at most this many times in one search.
_MAX_CHANGES = 200
# The search stops, unconverged, after this many passable paths in a row longer than its shortest (a chain of
# edges on a 250^2 raster among 100 polygons slid on for 40 s through paths up to 0.3 % longer).
_MAX_LONGER = 6
# An edge's end is tangential when the path's unit tangent there has at most this component across the edge.
_TANGENT_TOLERANCE = 1e-9
# The tangent points are found to this fraction of the path's extent (what that may cost is in the estimate).
_TANGENT_XTOL = 1e-10
# What a tangent point's tolerance may cost is claimed this many times over (for the edge's own slope).
_ESTIMATE_SAFETY = 4.0
# The metric at a piece's end is taken this fraction of the path's extent into the piece (on a bilinear
# raster the gradient jumps at the corner, and the piece's own cell is the one that counts).
_NUDGE = 1e-9
# Where a query's settled searches are kept, in its cache of pieces.
_SETTLED = "settled searches"
# A settled path is the search's result unless a path it measured before was shorter by more than this.
_SAME_LENGTH = 1e-12
# A candidate corner closer than this fraction of the extent to a waypoint is that waypoint.
_SAME_POINT = 1e-12

_CONTACTS_UNSETTLED = (
    "the path's contacts with impassable terrain (a raster's no-data, or obstacles) did not settle: "
    "it was held at corners and edges that it then left, and came back to"
)
_NO_CONTACT = (
    "the refined curve runs into impassable terrain (a raster's no-data, or obstacles) where no corner or "
    "edge of the blocked cells or obstacles between it and the corridor's lattice path could hold it"
)
#: Why a search round no-data failed: a corridor that failed so may still hold a shorter path.
FAILURES = (_CONTACTS_UNSETTLED, _NO_CONTACT)


@dataclass(frozen=True, eq=False)
class _Fixed:
    """The path's start or goal."""

    point: tuple


@dataclass(frozen=True, eq=False)
class _Corner:
    """A corner holding the path; ``wedges`` are its blocked wedges (each its two sides' directions)."""

    point: tuple
    wedges: tuple


@dataclass(frozen=True, eq=False)
class _End:
    """Where the path meets (``leaving=False``) or leaves an edge."""

    edge: Edge
    leaving: bool

    @property
    def point(self) -> tuple:
        return self.edge.point(self.edge.leave if self.leaving else self.edge.enter)


@dataclass(eq=False)
class Contacts:
    """A path's contacts with impassable terrain, in order, and a polyline along each gap between them.

    ``entries`` runs from the start to the goal; an edge appears as its two ends. ``shapes`` (one per
    gap) start the refinement of each free piece. A screened path's contacts start its full refinement.
    """

    entries: list
    shapes: list

    def copy(self) -> Contacts:
        """A copy whose edges (its ends') and shapes can change without this one; its other entries shared."""
        edges = {id(e.edge): replace(e.edge) for e in self.entries if isinstance(e, _End)}
        entries = [_End(edges[id(e.edge)], e.leaving) if isinstance(e, _End) else e for e in self.entries]
        return Contacts(entries, [s.copy() for s in self.shapes])

    @property
    def tangent_cost(self) -> float:
        """What the tolerance on the edges' tangent points may cost in all, a length."""
        return float(sum(e.edge.cost for e in self.entries if isinstance(e, _End) and not e.leaving))

    def described(self) -> list:
        """The contacts in order, as dicts: ``{"corner": (x, y)}`` or ``{"edge": ((x, y), (x, y))}`` (where
        the path meets and leaves it), in the plane's coordinates."""
        described = []
        for entry in self.entries[1:-1]:
            if isinstance(entry, _Corner):
                described.append({"corner": entry.point})
            elif not entry.leaving:
                edge = entry.edge
                described.append({"edge": (edge.point(edge.enter), edge.point(edge.leave))})
        return described

    def is_edge(self, gap: int) -> bool:
        """Whether gap ``gap`` runs along an edge (between its two ends)."""
        a, b = self.entries[gap], self.entries[gap + 1]
        return isinstance(a, _End) and isinstance(b, _End) and a.edge is b.edge and b.leaving

    @property
    def key(self) -> tuple:
        """What identifies this set of contacts: its corners' points, and where the path meets and leaves
        each edge (which fixes the edge's line and run)."""
        return tuple((kind, where) for contact in self.described() for kind, where in contact.items())


@dataclass
class _Search:
    """One search's fixed inputs, and the free pieces refined so far (by their ends)."""

    boundary: RasterBoundary | PolygonBoundary
    free: Surface
    how: Callable[..., Refined]
    bounds: object
    options: dict
    corridor: np.ndarray
    degree: int
    extent: float
    # The free pieces refined (_Piece), by how, options, degree and ends: shared by a query's searches.
    pieces: dict = field(default_factory=dict)
    # This search's own pieces, by their ends: its corridor's free curve from the start to the goal (every
    # corridor has one between the same ends; shared, the first corridor's stood for them all).
    own: dict = field(default_factory=dict)
    # The corners released so far: one that would come back is tried as an edge first.
    released: set = field(default_factory=set)
    # Released corners that came back (the path without them entered their cells): held from then on. Their
    # turn said release, but on a turn this small the pieces' tangents are not that good (screened, a
    # 0.5-degree turn the wrong way at a corner the free path clipped by 0.06 of a cell, and it cycled).
    returned: set = field(default_factory=set)

    def piece(self, a: tuple, b: tuple, shape: np.ndarray) -> Refined:
        """The free piece from ``a`` to ``b``, refined from ``shape`` (m, 2) the first time it is asked for."""
        if (a, b) in self.own:
            return self.own[(a, b)].refined
        key = self._key(a, b)
        if key in self.pieces:
            return self.pieces[key].refined
        if np.hypot(b[0] - a[0], b[1] - a[1]) <= _SAME_POINT * self.extent:
            # Two contacts at one point, to rounding (an edge's end at a corner, say): nothing between them,
            # and nothing entered.
            nothing = Refined(
                _straight(np.array(a), np.array(b), self.degree), 0.0, 0.0, 1, self.degree, (0.0,), 0, True
            )
            self.pieces[key] = _Piece(nothing, (nothing.curve.nodes[[0, -1]], np.empty((0, 2)), np.empty(0, np.intp)))
        else:
            # A few of the shape's points: the refinement splits the elements it needs (one per two
            # segments of a dense shape made hundreds, and cost seconds a piece). A shape that is straight to
            # within a fraction of its length needs one: between two neighbouring corners of a disc's 256-gon
            # 15 made 16 elements where one resolves it, 9 ms a piece against 4 (a curved shape keeps its
            # points: from fewer, a piece on rippled terrain refined to another geodesic between its ends).
            if len(shape) <= 2:
                inner = shape[:0]
            elif _nearly_straight(shape):
                inner = shape[len(shape) // 2 : len(shape) // 2 + 1]
            else:
                inner = shape[1:-1][np.unique(np.linspace(0, len(shape) - 3, _SHAPE_POINTS).round().astype(int))]
            vertices = np.vstack([a, inner, b])
            _, per_segment = polyline_length(self.free, vertices, per_segment=True, warn=False)
            start = first_curve(vertices, np.r_[0.0, np.cumsum(per_segment)], degree=self.degree)
            self.pieces[key] = _Piece(self.how(self.free, start, bounds=self.bounds, **self.options))
        return self.pieces[key].refined

    def entries(self, a: tuple, b: tuple) -> tuple:
        """The free piece from ``a`` to ``b`` (refined already): its dense points (m, 2), the points (P, 2)
        where it runs into blocked terrain and their segments (P,); tested once per query."""
        known = self.own.get((a, b)) or self.pieces[self._key(a, b)]
        if known.entries is None:
            dense = _dense(known.refined.curve)
            # Its ends exactly at the contacts (the refined ends are them to rounding): a piece from one corner
            # to the next along an edge then crosses that edge at both, and the edge can hold it.
            dense[0], dense[-1] = a, b
            known.entries = (dense, *self.boundary.blocked_points(*_segments(dense)))
        return known.entries

    def _key(self, a: tuple, b: tuple) -> tuple:
        return (*self.family, a, b)

    @property
    def family(self) -> tuple:
        """What, with their ends, makes two searches' free pieces the same: how they are refined."""
        return (self.how.__name__, tuple(sorted(self.options.items())), self.degree)


@dataclass(eq=False)
class _Piece:
    """A free piece refined, and (once tested) where it runs into blocked terrain: see :meth:`_Search.entries`."""

    refined: Refined
    entries: tuple | None = None


def _nearly_straight(shape: np.ndarray) -> bool:
    """Whether the points ``shape`` (m, 2) lie within :data:`_STRAIGHT_SHAPE` of their length of the chord
    between their ends."""
    chord = shape[-1] - shape[0]
    length = float(np.hypot(*np.diff(shape, axis=0).T).sum())
    span = float(np.hypot(*chord))
    if span == 0.0:
        return False
    offsets = np.abs(chord[0] * (shape[:, 1] - shape[0, 1]) - chord[1] * (shape[:, 0] - shape[0, 0])) / span
    return bool(offsets.max() <= _STRAIGHT_SHAPE * length)


def _dense(curve: SpectralCurve) -> np.ndarray:
    """(m, 2) points along a curve, its ends exact: :data:`_CHECK_DENSITY` times its degree per element."""
    t = element_points(curve.breaks, _CHECK_DENSITY * curve.degree)
    points = curve(t)
    points[0], points[-1] = curve.nodes[0], curve.nodes[-1]
    return points


def _unit(free, point, velocity: np.ndarray, extent: float) -> np.ndarray:
    """``velocity`` (2,) scaled to unit length in the surface's metric at ``point``, measured just ahead of it;
    zero for a piece of no length (two contacts at one point), which has no direction."""
    if not np.any(velocity):
        return np.zeros(2)
    ahead = np.asarray(point, float) + _NUDGE * extent * velocity / np.hypot(*velocity)
    gx, gy = evaluate_gradient(free, ahead[:1], ahead[1:])
    rise = gx[0] * velocity[0] + gy[0] * velocity[1]
    return velocity / np.sqrt(velocity @ velocity + rise * rise)


class _Path:
    """The current contacts' path: each gap's piece, refined or along an edge."""

    def __init__(self, search: _Search, contacts: Contacts):
        self.search, self.contacts = search, contacts
        entries = contacts.entries
        self.points = [tuple(map(float, e.point)) for e in entries]
        self.pieces = [
            None if contacts.is_edge(g) else search.piece(self.points[g], self.points[g + 1], shape)
            for g, shape in enumerate(contacts.shapes)
        ]

    def curve(self, gap: int) -> SpectralCurve:
        piece = self.pieces[gap]
        if piece is not None:
            return piece.curve
        return _straight(np.array(self.points[gap]), np.array(self.points[gap + 1]), self.search.degree)

    def arriving(self, gap: int) -> np.ndarray:
        """The unit tangent at the end of gap ``gap``."""
        curve = self.curve(gap)
        return _unit(self.search.free, self.points[gap + 1], -curve.derivative(1.0), self.search.extent) * -1.0

    def leaving(self, gap: int) -> np.ndarray:
        """The unit tangent at the start of gap ``gap``."""
        curve = self.curve(gap)
        return _unit(self.search.free, self.points[gap], curve.derivative(0.0), self.search.extent)


def _straight(a: np.ndarray, b: np.ndarray, degree: int) -> SpectralCurve:
    """One element of degree ``degree`` along the segment ``a -> b`` (an edge's piece): exact."""
    s = chebyshev_points(degree)[:, None]
    return SpectralCurve.single(a + s * (b - a))


def _joined(curves: list, lengths: np.ndarray) -> SpectralCurve:
    """One SpectralCurve through ``curves`` in turn, each given a share of t in proportion to its length."""
    degree = max(c.degree for c in curves)
    curves = [c if c.degree == degree else c.resampled(degree) for c in curves]
    share = np.r_[0.0, np.cumsum(lengths)] / np.sum(lengths)
    breaks = [share[0:1]]
    nodes = [curves[0].nodes[:1]]
    for k, c in enumerate(curves):
        breaks.append(share[k] + c.breaks[1:] * (share[k + 1] - share[k]))
        nodes.append(c.nodes[1:])
    joined_breaks = np.concatenate(breaks)
    joined_breaks[-1] = 1.0
    return SpectralCurve(joined_breaks, np.vstack(nodes), degree)


def around_impassable(
    boundary,
    how,
    start: SpectralCurve,
    corridor: np.ndarray,
    bounds=None,
    *,
    contacts: Contacts | None = None,
    pieces: dict | None = None,
    **options,
) -> tuple[Refined | None, str]:
    """``how`` (:func:`~.refine.refine` or :func:`~.refine.screen`) of a curve that must stay on passable terrain.

    Parameters
    ----------
    boundary : RasterBoundary or PolygonBoundary
        What the path must keep out of: a raster's blocked cells
        (:class:`~rmdijkstra.geodesic.boundary.RasterBoundary`) or polygon obstacles
        (:class:`~rmdijkstra.geodesic.polygons.PolygonBoundary`).
    how : callable
        Refines each free piece: ``how(surface, curve, bounds=bounds, **options)`` -> Refined.
    start : SpectralCurve
        The first curve, from the corridor's lattice path.
    corridor : (m, 2) float
        The corridor's lattice path: passable, from the start to the goal.
    bounds : (xmin, xmax, ymin, ymax), optional
    contacts : Contacts, optional
        Contacts found before (by the screening): the search starts from them.
    pieces : dict, optional
        The query's cache, added to: the free pieces refined before (by ``how``, options, degree and ends), with
        where each runs into blocked terrain, and (under ``_SETTLED``) the searches that settled, by every set
        of contacts they met.

    Returns
    -------
    refined : Refined or None
        The shortest passable path found; its ``contacts`` are its contacts with impassable terrain
        (None where the free curve stayed on passable terrain). Not converged, with no estimate, where
        the contacts did not settle. None where no passable path was found.
    reason : str
        Why not, when ``refined`` is None.
    """
    free = boundary.free
    own_curve = contacts is None
    if own_curve:
        found = how(free, start, bounds=bounds, **options)
        if not enters_blocked(boundary, found.curve):
            return found, ""
        contacts = Contacts([_Fixed(tuple(start.nodes[0])), _Fixed(tuple(start.nodes[-1]))], [_dense(found.curve)])
    assert contacts is not None  # given, or made just above (and each change below is one, never None)
    extent = float(max(np.ptp(corridor, axis=0).max(), np.ptp(start.nodes, axis=0).max()))
    search = _Search(
        boundary,
        free,
        how,
        bounds,
        options,
        np.asarray(corridor, float),
        start.degree,
        extent,
        {} if pieces is None else pieces,
    )
    if own_curve:  # no contacts yet: the corridor's own free curve is the path
        search.own[(contacts.entries[0].point, contacts.entries[1].point)] = _Piece(found)
    seen, best, reason, longer = set(), None, _CONTACTS_UNSETTLED, 0
    settled = search.pieces.setdefault(_SETTLED, {})  # this query's searches that settled, by each state they met
    visited = []
    for _ in range(_MAX_CHANGES):
        if contacts.key:  # (with no contacts, the path is the corridor's own free curve)
            known = settled.get((search.family, contacts.key))
            if known is not None:  # another corridor's search met these contacts (the same path), and settled
                return known, ""
            visited.append((search.family, contacts.key))
        path = _Path(search, contacts)
        entered = _first_entry(search, path)
        if entered is None:  # a passable path: a candidate, and settled unless a contact does not hold it
            candidate = _result(search, path)
            longer = 0 if best is None or candidate.length < best.length else longer + 1
            if longer == 0:
                best = candidate
            elif longer > _MAX_LONGER:
                break  # drifting away from the shortest it measured (each slide costs refinements): that one
            changed = _settled(search, path)
            if changed is None:
                assert best is not None  # the first candidate is the best (longer == 0 then)
                if candidate.length <= best.length * (1.0 + _allowance(search, candidate)):
                    settled.update((state, candidate) for state in visited)
                    return candidate, ""
                break  # settled, but longer than a path the search measured: that one, unconverged
        else:
            changed = _held(search, path, *entered)
            if changed is None:
                reason = _NO_CONTACT
                break
        contacts = changed
        state = (contacts.key, frozenset(search.returned))  # a corner held from now on makes it a new state
        if state in seen:
            break
        seen.add(state)
    return _unsettled(best, reason)


def _unsettled(best: Refined | None, reason: str) -> tuple[Refined | None, str]:
    """What a search whose contacts did not settle gives: the shortest passable path it measured, not converged
    (as it is, for a screening), or None and ``reason`` where it found none."""
    if best is None:
        return None, reason
    if not np.isfinite(best.error_estimate):
        # A screening: its shortest passable path ranks the corridor and starts the full refinement, which
        # searches the contacts again from it and says whether they settled (a corridor dropped here kept
        # its lattice polyline, 0.4 % longer, on a 300^2 raster among 100 polygons).
        return best, ""
    return replace(best, converged=False, error_estimate=np.inf, reason=reason), ""


def _allowance(search: _Search, settled: Refined) -> float:
    """How much longer, relative, a settled path may measure than the shortest the search measured before, and
    still be its result: rounding, or for a screening (no error estimate: its pieces are resolved to about
    its ``rtol`` only) that ``rtol`` (a slide to the tangent points, 4e-6 longer after screening on a
    1000^2 raster, dropped the corridor)."""
    if np.isfinite(settled.error_estimate):
        return _SAME_LENGTH
    return max(_SAME_LENGTH, float(search.options.get("rtol", 0.0)))


def enters_blocked(boundary, curve: SpectralCurve) -> bool:
    """Whether a curve runs into a raster's blocked cells or an obstacle (by more than rounding: passable
    terrain is closed, to rounding); ``boundary`` as :func:`around_impassable` takes it.

    Tested on the polyline through :data:`_CHECK_DENSITY` times its degree of points per element, each
    of its segments exactly (every cell it crosses, every polygon it meets).
    """
    return bool(len(boundary.blocked_points(*_segments(_dense(curve)))[0]))


def _segments(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return points[:-1], points[1:]


def _first_entry(search: _Search, path: _Path):
    """The first free gap whose piece runs through blocked cells, its dense points and the points in them."""
    for gap, piece in enumerate(path.pieces):
        if piece is None:
            continue
        dense, inside, owners = search.entries(path.points[gap], path.points[gap + 1])
        if len(inside):
            return gap, dense, inside, owners
    return None


def _held(
    search: _Search, path: _Path, gap: int, dense: np.ndarray, inside: np.ndarray, owners: np.ndarray
) -> Contacts | None:
    """The contacts with one more where gap ``gap``'s piece (points ``dense``) enters blocked cells at
    ``inside`` (on its segments ``owners``); None where no corner or edge can hold it."""
    boundary = search.boundary
    candidates, probes = boundary.entered_corners(inside)
    taken = np.array(path.points)
    if len(taken) and len(candidates):
        away = cKDTree(taken).query(boundary.corner_points[candidates])[0] > _SAME_POINT * search.extent
        candidates, probes = candidates[away], probes[away]
    entered = candidates  # the entered obstacles' corners the path does not hold yet
    if len(candidates):
        # The piece, then back along the corridor between its ends: the corners between them are the ones
        # it cut. (The loop of the whole path and the corridor holds corners far from this piece, and one
        # of those inserted here put the contacts out of order.) Each is tested just inside the blocked
        # side of a region entered, which the corridor never enters (it may pass through the corner).
        loop = np.vstack([dense, _corridor_between(search, path.points[gap], path.points[gap + 1])[::-1]])
        from matplotlib.path import Path  # only round no-data: matplotlib takes a few tenths of a second to import

        candidates = candidates[Path(loop).contains_points(probes)]
        if len(candidates):
            farthest = candidates[np.argmax(cKDTree(dense).query(boundary.corner_points[candidates])[0])]
            point = tuple(map(float, boundary.corner_points[farthest]))
            edge = boundary.crossed_edge(dense, owners) if point in search.released else None
            if edge is None:  # (a corner released before, come back, did not hold the path: an edge may)
                if point in search.released:
                    search.returned.add(point)
                    chain = [farthest]
                else:
                    chain = _ring_chain(search, path, gap, entered, farthest)
                corners = [_Corner(tuple(map(float, boundary.corner_points[c])), boundary.wedges(c)) for c in chain]
                return _inserted(search, path.contacts, gap, corners)
            return _edge_inserted(search, path.contacts, gap, edge)
    edge = boundary.crossed_edge(dense, owners)
    if edge is None:
        return _slid_beside(search, path, gap)
    return _edge_inserted(search, path.contacts, gap, edge)


def _ring_chain(search: _Search, path: _Path, gap: int, candidates: np.ndarray, farthest: int) -> list:
    """The corners to hold gap ``gap``'s piece at, in order: the ``farthest`` corner it cut, and on polygons the
    convex chain to it from the gap's ends (:meth:`~.polygons.PolygonBoundary.convex_chain`) among ``candidates``
    (k,), the entered obstacles' corners not held yet, none released before.

    One at a time, the corners a piece wraps round a disc's 256-gon came in one per refinement of two pieces
    (86 of them, 156 pieces, for one corridor of four-peaks); a corner of the chain that the path does not bend
    round is released later (:func:`_settled`). On a raster's no-data the corners still come one at a time.
    """
    boundary = search.boundary
    if not isinstance(boundary, PolygonBoundary):
        return [farthest]
    released = [tuple(map(float, p)) in search.released for p in boundary.corner_points[candidates].tolist()]
    ends = [
        boundary.corner_at(e.point) if isinstance(e, _Corner) else None for e in path.contacts.entries[gap : gap + 2]
    ]
    return boundary.convex_chain(ends[0], farthest, ends[1], candidates[~np.array(released, bool)])


def _edge_inserted(search: _Search, contacts: Contacts, gap: int, edge) -> Contacts:
    """The contacts with ``edge`` in gap ``gap``: its two ends, or, where the gap leaves (or meets) a stretch
    of the same run of the boundary, that stretch lengthened to take it in (two stretches of one run side by
    side, meeting at a point of it, were then slid one by one, through paths 0.3 % longer, and never settled)."""
    entries = contacts.entries
    before, after = entries[gap], entries[gap + 1]
    for end, k in ((before, gap), (after, gap + 1)):
        if not isinstance(end, _End) or end.leaving != (end is before) or not _same_run(end.edge, edge):
            continue
        merged = contacts.copy()
        run = merged.entries[k].edge
        forward = run.ends[1] - run.ends[0]
        if end is before:  # the gap leaves the run: the run's stretch now leaves where the new one does
            leave = run.position(edge.point(edge.leave))
            if (leave - run.leave) * forward <= 0:
                continue
            run.leave = leave
            merged.shapes[gap - 1] = np.array([run.point(run.enter), run.point(leave)])
            merged.shapes[gap] = _along_corridor(search, run.point(leave), entries[gap + 1].point)
        else:  # the gap meets the run: the run's stretch now starts where the new one does
            enter = run.position(edge.point(edge.enter))
            if (run.enter - enter) * forward <= 0:
                continue
            run.enter = enter
            merged.shapes[gap + 1] = np.array([run.point(enter), run.point(run.leave)])
            merged.shapes[gap] = _along_corridor(search, entries[gap].point, run.point(enter))
        return merged
    return _inserted(search, contacts, gap, [_End(edge, False), _End(edge, True)])


def _same_run(a, b) -> bool:
    """Whether two stretches lie on one run of the boundary, taken the same way (the same end points, in order)."""
    return a.point(a.ends[0]) == b.point(b.ends[0]) and a.point(a.ends[1]) == b.point(b.ends[1])


def _slid_beside(search: _Search, path: _Path, gap: int) -> Contacts | None:
    """The contacts with the edge that gap ``gap`` leaves (or meets) slid to where the path leaves (meets) it
    tangentially; None where the gap touches no edge, or its edge's ends are tangential already.

    A new edge's ends are where the piece it replaced crossed it, at an angle: the free piece from there
    may turn straight back into the obstacle, with no corner between it and the corridor to hold it.
    """
    entries = path.contacts.entries
    for k in (gap - 1, gap + 1):  # the edge's entering end, before or after the gap
        if 0 < k < len(entries) - 2 and path.contacts.is_edge(k):
            slid = _slid(search, path, k)
            if slid is not None:
                return slid
    return None


def _inserted(search: _Search, contacts: Contacts, gap: int, new: list) -> Contacts:
    """The contacts with ``new`` entries (a corner, or an edge's two ends) in gap ``gap``, each new free
    gap's shape along the corridor (a piece cut from the old one turns sharply at the contact, and on a
    bilinear raster one such start cost seconds to refine)."""
    contacts = contacts.copy()
    ends = [contacts.entries[gap].point] + [e.point for e in new] + [contacts.entries[gap + 1].point]
    shapes = [_along_corridor(search, a, b) for a, b in pairwise(ends)]
    if isinstance(new[0], _End):  # an edge: its gap is the straight run between its ends
        shapes[1] = np.array(ends[1:3], float)
    contacts.entries[gap + 1 : gap + 1] = new
    contacts.shapes[gap : gap + 1] = shapes
    # A corner where a new edge meets or leaves it is the edge's own end: the edge holds the path there.
    for k in range(len(contacts.entries) - 2, 0, -1):
        entry, before, after = contacts.entries[k], contacts.entries[k - 1], contacts.entries[k + 1]
        if isinstance(entry, _Corner) and (tuple(before.point) == entry.point or tuple(after.point) == entry.point):
            gone = k if tuple(after.point) == entry.point else k - 1  # the gap of length zero
            del contacts.entries[k]
            del contacts.shapes[gone]
    return contacts


def _along_corridor(search: _Search, a, b) -> np.ndarray:
    """(m, 2) from ``a`` to ``b`` along the corridor's lattice path between its vertices nearest them."""
    tree = cKDTree(search.corridor)
    first, last = int(tree.query(a)[1]), int(tree.query(b)[1])
    inner = search.corridor[first + 1 : last] if last > first + 1 else search.corridor[:0]
    return np.vstack([a, inner, b]).astype(float)


def _corridor_between(search: _Search, a, b) -> np.ndarray:
    """(m, 2) from ``a`` to ``b`` by the corridor's lattice path: its nearest points to them, and its vertices
    between. Unlike :func:`_along_corridor` it meets the corridor where it is nearest, between vertices too,
    so that with the piece from ``a`` to ``b`` it bounds the region between them even where both ends lie
    near one of the corridor's segments (two corners of one polygon, on a coarse lattice)."""
    corridor = search.corridor
    start, d = corridor[:-1], np.diff(corridor, axis=0)
    squared = np.maximum(np.einsum("ij,ij->i", d, d), np.finfo(float).tiny)

    def nearest(point):  # (position along the corridor in segments, the point there)
        t = np.clip(np.einsum("ij,ij->i", np.asarray(point, float) - start, d) / squared, 0.0, 1.0)
        foot = start + t[:, None] * d
        k = int(np.argmin(np.hypot(*(foot - np.asarray(point, float)).T)))
        return k + t[k], foot[k]

    (at_a, foot_a), (at_b, foot_b) = nearest(a), nearest(b)
    low, high = sorted((at_a, at_b))
    inner = corridor[int(np.floor(low)) + 1 : int(np.ceil(high))]
    if at_b < at_a:
        inner = inner[::-1]
    return np.vstack([a, foot_a, inner, foot_b, b]).astype(float)


def _settled(search: _Search, path: _Path) -> Contacts | None:
    """The contacts with the first that does not hold the path released or slid; None when all hold."""
    entries = path.contacts.entries
    for k in range(1, len(entries) - 1):
        entry = entries[k]
        if isinstance(entry, _Corner):
            if entry.point not in search.returned and not wedge_holds(
                path.arriving(k - 1), path.leaving(k), entry.wedges
            ):
                search.released.add(entry.point)
                return _released(path.contacts, k)
        elif not entry.leaving:
            slid = _slid(search, path, k)
            if slid is not None:
                return slid
    return None


def _released(contacts: Contacts, k: int) -> Contacts:
    """The contacts without entry ``k`` (a corner), its two gaps' shapes joined."""
    contacts = contacts.copy()
    del contacts.entries[k]
    contacts.shapes[k - 1 : k + 1] = [np.vstack([contacts.shapes[k - 1], contacts.shapes[k][1:]])]
    return contacts


def _slid(search: _Search, path: _Path, k: int) -> Contacts | None:
    """The contacts with edge ``k``'s ends slid to where the path meets and leaves it tangentially; None
    where they are there already (or at the run's corner, which the path bends round)."""
    contacts = path.contacts
    edge = contacts.entries[k].edge
    before, after = path.points[k - 1], path.points[k + 2]
    # Each trial piece starts from the piece it moves (continuation): on wavy terrain the gap's first shape may
    # lead to another geodesic between the same ends, one that comes at the edge from inside.
    shape_in, shape_out = _dense(path.curve(k - 1)), _dense(path.curve(k + 1))

    def arriving(s):  # the component across the edge with which the piece from the waypoint before meets it at s
        piece = search.piece(before, edge.point(s), shape_in)
        return edge.across(-_unit(search.free, edge.point(s), -piece.curve.derivative(1.0), search.extent))

    def leaving(s):  # ... and the reversed piece to the waypoint after, from s
        piece = search.piece(edge.point(s), after, shape_out)
        return edge.across(-_unit(search.free, edge.point(s), piece.curve.derivative(0.0), search.extent))

    enter = _tangent_point(arriving, edge.enter, edge.ends[0], edge.leave, search.extent)
    leave = _tangent_point(leaving, edge.leave, edge.ends[1], edge.enter, search.extent)
    if enter is None or leave is None:
        return _without_edge(contacts, k)
    (enter, enter_cost), (leave, leave_cost) = enter, leave
    if (leave - enter) * (edge.ends[1] - edge.ends[0]) <= 0:  # they crossed: the edge does not hold the path
        return _without_edge(contacts, k)
    if enter == edge.enter and leave == edge.leave:
        return None
    contacts = contacts.copy()
    moved = contacts.entries[k].edge
    moved.enter, moved.leave, moved.cost = enter, leave, enter_cost + leave_cost
    contacts.shapes[k] = np.array([moved.point(enter), moved.point(leave)])
    return contacts


def _tangent_point(across, s: float, corner: float, limit: float, extent: float):
    """Where along an edge the path meets it: ``s`` if it is tangential there, the run's ``corner`` if it
    bends round it there, else the root of ``across`` between them and ``limit``; with what the root's
    tolerance may cost, a length (the length is stationary at the root: d along the edge costs about
    |e| d theta^2 / 2, claimed twice over for the edge's slope). None where there is no root (the edge
    does not hold it)."""
    value = across(s)
    if abs(value) <= _TANGENT_TOLERANCE or (s == corner and value <= 0.0):
        return s, 0.0
    at_corner = across(corner)
    if at_corner <= 0.0:
        return corner, 0.0
    at_limit = across(limit)
    if at_limit > 0.0:
        return None
    xtol = _TANGENT_XTOL * extent
    root = brentq(across, corner, limit, xtol=xtol)
    if abs(root - corner) <= xtol:  # at the corner, to the tolerance: there, not a rounding away from it
        return corner, 0.0
    angle = abs(across(root))
    return root, _ESTIMATE_SAFETY * xtol * angle * angle


def _without_edge(contacts: Contacts, k: int) -> Contacts:
    """The contacts without edge ``k`` (entries k and k + 1), its three gaps' shapes joined."""
    contacts = contacts.copy()
    del contacts.entries[k : k + 2]
    joined = np.vstack([contacts.shapes[k - 1], contacts.shapes[k][1:], contacts.shapes[k + 1][1:]])
    contacts.shapes[k - 1 : k + 2] = [joined]
    return contacts


def _result(search: _Search, path: _Path) -> Refined:
    """The path's pieces joined into one curve, measured on the raster, with their combined estimate."""
    curves = [path.curve(g) for g in range(len(path.pieces))]
    lengths = np.array([p.length if p is not None else measured(search.free, c) for p, c in zip(path.pieces, curves)])
    kept = lengths > 0.0  # a gap between two contacts at one point has no element
    curve = _joined([c for c, keep in zip(curves, kept) if keep], lengths[kept])
    length = measured(search.free, curve)  # the raster's own heights on passable terrain, edges included
    free_pieces = [p for p in path.pieces if p is not None]
    estimates = np.array([p.error_estimate * p.length for p in free_pieces])
    error = float(estimates.sum() + path.contacts.tangent_cost) / length if len(estimates) else 0.0
    converged = all(p.converged for p in free_pieces)
    reason = next((p.reason for p in free_pieces if p.reason), "")
    rtol = search.options.get("rtol")
    if converged and rtol is not None and np.isfinite(error) and error > rtol:
        # Each piece reached rtol, but what a piece's held crease corners may cost is added after (bilinear).
        converged, reason = (
            False,
            (
                f"the error estimate summed over the pieces between the path's contacts with "
                f"impassable terrain, {error:.1e}, is above rtol={rtol:g}"
            ),
        )
    steps = sum(p.steps for p in free_pieces)
    shapes = [_dense(c) for c in curves]
    contacts = Contacts(path.contacts.copy().entries, shapes)
    return Refined(
        curve,
        length,
        error if np.isfinite(error) else np.inf,
        curve.elements,
        curve.degree,
        (length,),
        steps,
        converged,
        reason,
        contacts=contacts,
    )
