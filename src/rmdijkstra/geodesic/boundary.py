"""The boundary of a raster's passable terrain: its reflex corners, its straight runs, when a path bends round.

Passable terrain is the interpolation cells none of whose four centres is
no-data, edges included (:class:`~rmdijkstra.surfaces.raster.RasterSurface`):
its boundary runs along the lines through the centres. The geodesic round
no-data (:mod:`rmdijkstra.geodesic.impassable`) touches it at the corners
found here, and along the stretches of its straight runs.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..piecewise import crossings

__all__ = [
    "Corners",
    "Edge",
    "QUADRANTS",
    "INTO_CELL",
    "RasterBoundary",
    "reflex_corners",
    "crossed_run",
    "kink_holds",
    "wedge_holds",
    "quadrant_wedges",
    "regions_at",
    "passage_resolution",
    "resolving_lattice",
    "has_pinches",
]

# The blocked cells' quadrants round a centre, as (column offset, row offset) of the cell and the signs
# (sx, sy) of the directions into it: south-west, south-east, north-west, north-east.
QUADRANTS = ((-1, -1), (1, -1), (-1, 1), (1, 1))
# A corner is tested for lying between the path and the corridor this fraction of a cell inside its blocked cell.
INTO_CELL = 1e-6
# A blocked cell is inside the path's turn at a corner when its sides are, to this (the sine of the angle
# by which they may lie outside); a path straight through a corner to this neither needs nor minds it.
# A refined piece's end tangent is good to about this along an edge (2e-9 seen on a bicubic plane, where
# 1e-9 released a corner the path needs, and it cycled); a corner kept where a turn this small points
# the other way costs about its square, relative.
KINK_TOLERANCE = 1e-6


@dataclass(frozen=True, eq=False)
class Corners:
    """The reflex corners of a raster's passable terrain: where the path can bend round blocked cells.

    Attributes
    ----------
    points : (n, 2) float
    quadrants : (n, 4) bool
        Which of the cells round each corner are blocked, in the order of :data:`QUADRANTS`.
    regions : (n, 4) int
        The blocked region (a 4-connected label of blocked cells) of each of those cells, 0 where passable.
    labels : (ny - 1, nx - 1) int
        Every interpolation cell's blocked region, 0 where passable.
    """

    points: np.ndarray
    quadrants: np.ndarray
    regions: np.ndarray
    labels: np.ndarray


def reflex_corners(surface, bounds=None) -> Corners:
    """The centres of a raster's plane grid with one blocked cell of the four round them, or two diagonal ones.

    Only the grid's inner centres (a centre on its edge has two cells), inside ``bounds`` where given.
    Found once per surface and bounds (every corridor of every query asks), and kept while the surface lives.
    """
    known = _FOUND.setdefault(surface, {})
    key = None if bounds is None else tuple(float(v) for v in bounds)
    if key not in known:
        known[key] = _reflex_corners(surface, bounds)
    return known[key]


#: A lattice resolves a passage between two blocked regions when its spacing is at most this fraction of
#: the passage's width (the geodesic's feature-scale lattice is often coarser than a raster's cells).
PASSAGE_SPACING = 0.5


def narrowest_passage(blocked: np.ndarray) -> float:
    """The narrowest passable gap between two distinct 4-connected regions of ``blocked`` cells (ny, nx), in
    cells across (1 for a passage one cell wide, or a pinch); inf where there are fewer than two regions.

    Each passable cell takes its nearest blocked cell's region (a Euclidean feature transform), and each
    blocked cell its own, at distance 0; where two cells side by side took different regions, the gap
    there is the sum of their distances to them.
    """
    # Here, not at the top: only a raster with no-data asks, and scipy.ndimage takes a tenth of a second to import.
    from scipy.ndimage import distance_transform_edt, label

    regions, count = label(blocked)
    if count < 2:
        return np.inf
    distance, nearest = distance_transform_edt(~blocked, return_indices=True)
    owner = regions[tuple(nearest)]  # a blocked cell is its own nearest
    narrowest = np.inf
    for before, after in (
        ((slice(None, -1), slice(None)), (slice(1, None), slice(None))),
        ((slice(None), slice(None, -1)), (slice(None), slice(1, None))),
    ):
        meet = owner[before] != owner[after]  # (two blocked cells side by side are one region)
        if meet.any():
            narrowest = min(narrowest, float((distance[before] + distance[after])[meet].min()))
    return narrowest


def passage_resolution(surface, bounds, maximum: int) -> int:
    """Lattice points per side over ``bounds`` whose spacing is :data:`PASSAGE_SPACING` of the raster's
    narrowest passage between blocked regions (:func:`narrowest_passage`) at most, up to ``maximum``; 0 where
    there is no such passage.

    Passages between a region and the raster's side are not counted: where a region meets the side the gap
    between them narrows to nothing, at no passage a path needs.
    """
    return resolving_lattice(bounds, narrowest_passage(surface.blocked_cells) * float(np.min(surface.spacing)), maximum)


def resolving_lattice(bounds, width: float, maximum: int) -> int:
    """Lattice points per side over ``bounds`` whose spacing is :data:`PASSAGE_SPACING` of a passage ``width``
    wide (in the plane's units) at most, up to ``maximum``; 0 where there is no passage (``width`` inf)."""
    if not np.isfinite(width):
        return 0
    xmin, xmax, ymin, ymax = bounds
    return int(min(np.ceil(max(xmax - xmin, ymax - ymin) / (PASSAGE_SPACING * width)) + 1, maximum))


def has_pinches(surface, bounds=None) -> bool:
    """Whether passable terrain inside ``bounds`` narrows to a point anywhere: two blocked cells touching at
    a corner. A path through it must pass that very point, which only a lattice on the cell centres has."""
    corners = reflex_corners(surface, bounds)
    return bool((corners.quadrants.sum(axis=1) == 2).any())


# Each surface's corners, by bounds: a raster's whole grid is scanned once, not once per corridor.
_FOUND: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _reflex_corners(surface, bounds) -> Corners:
    from scipy.ndimage import label  # (a raster with no-data, as in narrowest_passage)

    blocked = surface.blocked_cells
    regions = label(blocked)[0]
    x, y = surface.x, surface.y
    # Centre (i, j) for inner rows i and columns j: its cells are (i - 1 or i, j - 1 or j).
    i: np.ndarray  # (inner rows, inner columns), then flat
    j: np.ndarray
    i, j = np.meshgrid(np.arange(1, len(y) - 1), np.arange(1, len(x) - 1), indexing="ij")
    i, j = i.ravel(), j.ravel()
    cells = [(i + (dy - 1) // 2, j + (dx - 1) // 2) for dx, dy in QUADRANTS]
    quadrants = np.column_stack([blocked[r, c] for r, c in cells])
    count = quadrants.sum(axis=1)
    diagonal = (quadrants[:, 0] & quadrants[:, 3]) | (quadrants[:, 1] & quadrants[:, 2])
    reflex = (count == 1) | ((count == 2) & diagonal)
    points = np.column_stack([x[j], y[i]])
    if bounds is not None:
        xmin, xmax, ymin, ymax = bounds
        reflex &= (points[:, 0] >= xmin) & (points[:, 0] <= xmax) & (points[:, 1] >= ymin) & (points[:, 1] <= ymax)
    labels = np.column_stack([regions[r, c] for r, c in cells])
    found = (points[reflex], quadrants[reflex], labels[reflex], regions)
    for array in found:  # shared by every search on the surface
        array.flags.writeable = False
    return Corners(*found)


@dataclass(eq=False)
class Edge:
    """A stretch of a straight run of the boundary along which the path runs.

    ``axis`` is the coordinate constant along it (0: x = ``value``), ``side`` +1 where the blocked cells
    lie at the greater value of that coordinate; ``ends`` the run's ends along the other coordinate in the
    path's direction, and ``enter`` and ``leave`` where the path meets and leaves it, between them.
    """

    axis: int
    value: float
    side: int
    ends: tuple
    enter: float
    leave: float
    #: What the tolerance on its tangent points may cost, a length.
    cost: float = 0.0

    def point(self, s: float) -> tuple:
        """The point at ``s`` along the edge (its other coordinate)."""
        return (self.value, float(s)) if self.axis == 0 else (float(s), self.value)

    def position(self, point) -> float:
        """Where along the edge's line ``point`` (2,) lies: its other coordinate."""
        return float(point[1 - self.axis])

    def across(self, tangent: np.ndarray) -> float:
        """The component of a unit tangent across the edge, positive towards its blocked side."""
        return float(self.side * tangent[self.axis])


def regions_at(surface, regions: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The blocked regions' labels at points strictly inside blocked cells."""
    x, y = surface.x, surface.y
    j = np.clip(np.searchsorted(x, points[:, 0]) - 1, 0, len(x) - 2)
    i = np.clip(np.searchsorted(y, points[:, 1]) - 1, 0, len(y) - 2)
    return np.unique(regions[i, j])


def crossed_run(surface, dense: np.ndarray, owners: np.ndarray) -> Edge | None:
    """The straight run of the boundary that a piece (points ``dense``) crosses into blocked cells and back.

    The piece's crossings of the boundary (lines through the centres with a blocked cell on one side only
    there), its ends included where they lie on one, are taken in order. The first and the last crossing
    of one straight run, with the piece's points in blocked cells (on its segments ``owners``) between
    them, mark the stretch of that run that becomes the edge. None where no run has two such.
    """
    x, y = surface.x, surface.y
    a, b = dense[:-1], dense[1:]
    found = []
    for line_axis, lines in ((0, x), (1, y)):  # (named apart from the arrays ``axis`` and ``order`` below)
        segment, t, value = crossings(lines, a[:, line_axis], b[:, line_axis])
        along = a[segment, 1 - line_axis] + t * (b[segment, 1 - line_axis] - a[segment, 1 - line_axis])
        found.append((segment + t, np.full(len(t), line_axis), np.searchsorted(lines, value), along))
        # An end on a line (a contact) is a crossing too, at the start of its first segment or the end of its last.
        for end_order, end in ((0.0, dense[0]), (len(dense) - 1.0, dense[-1])):
            at = np.flatnonzero(np.abs(lines - end[line_axis]) <= INTO_CELL * surface.spacing[line_axis])
            found.append(
                (np.full(len(at), end_order), np.full(len(at), line_axis), at, np.full(len(at), end[1 - line_axis]))
            )
    order, axis, k, along = (np.concatenate(parts) for parts in zip(*found))
    # Only crossings of the boundary count: the cells on either side of the line there differ (at a centre,
    # on either unit edge), and the line is an inner one.
    inner = (k > 0) & (k < np.where(axis == 0, len(x), len(y)) - 1)
    order, axis, k, along = order[inner], axis[inner], k[inner], along[inner]
    crossed = np.zeros(len(k), bool)
    near = INTO_CELL * np.where(axis == 0, surface.spacing[1], surface.spacing[0])
    side: Literal["left", "right"]  # (declared: mypy would widen the pairs' literals to str)
    for shift, side in ((-near, "left"), (near, "right")):  # a crossing at a corner is on both unit edges
        m = (
            np.where(
                axis == 0, np.searchsorted(y, along + shift, side=side), np.searchsorted(x, along + shift, side=side)
            )
            - 1
        )
        m = np.clip(m, 0, np.where(axis == 0, len(y), len(x)) - 2)
        rows_before, columns_before = np.where(axis == 0, m, k - 1), np.where(axis == 0, k - 1, m)
        rows_after, columns_after = np.where(axis == 0, m, k), np.where(axis == 0, k, m)
        blocked = surface.blocked_cells
        crossed |= blocked[rows_before, columns_before] != blocked[rows_after, columns_after]
    order, axis, k, along = order[crossed], axis[crossed], k[crossed], along[crossed]
    sort = np.argsort(order, kind="stable")
    order, axis, k, along = order[sort], axis[sort], k[sort], along[sort]
    # On each straight run of the boundary, its first and last crossings, with the piece in blocked cells
    # between them: the piece may dip in and out along the run several times, and the edge holds all of it.
    blocked_owners = np.sort(owners)
    runs: dict[tuple, list[int]] = {}  # the crossings (indices) on each run, by the run
    for i in range(len(order)):  # a few crossings of the boundary: the runs they lie on (at a corner, either)
        step = 2 * INTO_CELL * surface.spacing[1 - int(axis[i])]
        for s in (along[i] - step, along[i] + step):
            edge = _run(surface, int(axis[i]), int(k[i]), float(s), float(s))
            if edge is not None:
                runs.setdefault((edge.axis, edge.value, edge.side, tuple(sorted(edge.ends))), []).append(i)
    for on in sorted(runs.values()):
        first, last = on[0], on[-1]
        if first == last:
            continue
        low = np.searchsorted(blocked_owners, np.floor(order[first]), side="left")
        high = np.searchsorted(blocked_owners, np.floor(order[last]), side="right")
        if high > low:
            edge = _run(surface, int(axis[first]), int(k[first]), float(along[first]), float(along[last]))
            if edge is not None:
                return edge
    return None


def _run(surface, axis: int, k: int, enter: float, leave: float) -> Edge | None:
    """The maximal straight run of the boundary along line ``k`` of ``axis`` holding the stretch from
    ``enter`` to ``leave`` along it, with the blocked cells on one side; None where there is none."""
    blocked, x, y = surface.blocked_cells, surface.x, surface.y
    lines, other = (x, y) if axis == 0 else (y, x)
    before, after = (blocked[:, k - 1], blocked[:, k]) if axis == 0 else (blocked[k - 1, :], blocked[k, :])
    lo, hi = min(enter, leave), max(enter, leave)
    # The unit edges the stretch covers (an end on a centre, to rounding, covers none beyond it).
    near = INTO_CELL * surface.spacing[1 - axis]
    first = int(np.clip(np.searchsorted(other, lo + near, side="right") - 1, 0, len(other) - 2))
    last = int(np.clip(np.searchsorted(other, hi - near, side="left") - 1, first, len(other) - 2))
    for side, blocked_side, open_side in ((1, after, before), (-1, before, after)):
        run = blocked_side & ~open_side
        if not run[first : last + 1].all():
            continue
        breaks = np.flatnonzero(~run)
        start = int(breaks[breaks < first].max()) + 1 if (breaks < first).any() else 0
        stop = int(breaks[breaks > last].min()) if (breaks > last).any() else len(run)
        ends = (float(other[start]), float(other[stop]))
        enter, leave = (float(np.clip(s, *ends)) for s in (enter, leave))
        if leave < enter:
            ends = ends[::-1]
        return Edge(axis, float(lines[k]), side, ends, enter, leave)
    return None


def kink_holds(arriving: np.ndarray, leaving: np.ndarray, signs) -> bool:
    """Whether the path bends round a raster's corner: one of its blocked cells, given by their quadrants of
    directions ``(sx, sy)``, lies inside the turn (:func:`wedge_holds`)."""
    return wedge_holds(arriving, leaving, quadrant_wedges(signs))


def quadrant_wedges(signs) -> tuple:
    """The wedges of blocked cells given by their quadrants of directions ``(sx, sy)``: each the wedge
    between ``(sx, 0)`` and ``(0, sy)``."""
    return tuple(((float(sx), 0.0), (0.0, float(sy))) for sx, sy in signs)


def wedge_holds(arriving: np.ndarray, leaving: np.ndarray, wedges) -> bool:
    """Whether the path bends round a corner: one of the corner's blocked wedges lies inside the turn.

    The turn's inside is the angle (under 180 degrees) between the directions back along the path and on
    along it; a wedge (its two sides' directions, each (2,), the blocked side between them under 180
    degrees) lies in it when both its sides do. A condition on directions only, so the same in any
    coordinates (and in the surface's metric).
    """
    if not np.any(arriving) or not np.any(leaving):  # a piece of no length: no turn to judge it by
        return True
    back, on = -arriving / np.hypot(*arriving), leaving / np.hypot(*leaving)
    turn = back[0] * on[1] - back[1] * on[0]
    if abs(turn) <= KINK_TOLERANCE and back @ on < 0:  # straight on: it neither needs nor minds the corner
        return True
    sense = np.sign(turn)
    for wedge in wedges:
        sides = np.array(wedge, float)
        sides /= np.hypot(sides[:, 0], sides[:, 1])[:, None]
        after_back = sense * (back[0] * sides[:, 1] - back[1] * sides[:, 0])
        before_on = sense * (sides[:, 0] * on[1] - sides[:, 1] * on[0])
        if (after_back >= -KINK_TOLERANCE).all() and (before_on >= -KINK_TOLERANCE).all():
            return True
    return False


class RasterBoundary:
    """The geodesic's view of a raster's impassable terrain (:mod:`rmdijkstra.geodesic.impassable`).

    Attributes
    ----------
    free : RasterSurface
        The raster without its no-data, on which the free pieces are refined.
    corner_points : (n, 2) float
        Where the path can bend round blocked cells.
    """

    def __init__(self, surface, bounds=None) -> None:
        self.surface, self.free = surface, surface.without_no_data
        self.corners = reflex_corners(surface, bounds)
        self.corner_points = self.corners.points

    def blocked_points(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A point inside each blocked cell the segments ``a[e] -> b[e]`` ((E, 2) each) cross, (P, 2), and its
        segment (P,)."""
        return self.surface.blocked_points(a, b)

    def entered_corners(self, inside: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The corners of the blocked regions holding ``inside`` (P, 2): their indices (k,), and a point just
        inside a blocked cell of each of them (k, 2), which a passable path never holds."""
        corners = self.corners
        regions = regions_at(self.surface, corners.labels, inside)
        regions = regions[regions > 0]
        candidates = np.flatnonzero(np.isin(corners.regions, regions).any(axis=1))
        entered = np.isin(corners.regions[candidates], regions)
        quadrant = np.array(QUADRANTS)[np.argmax(entered, axis=1)]
        return candidates, corners.points[candidates] + INTO_CELL * self.surface.spacing * quadrant

    def wedges(self, corner: int) -> tuple:
        """The blocked wedges at corner ``corner``: one per blocked cell round it."""
        return quadrant_wedges(QUADRANTS[q] for q in np.flatnonzero(self.corners.quadrants[corner]))

    def crossed_edge(self, dense: np.ndarray, owners: np.ndarray) -> Edge | None:
        """The stretch of a straight run of the boundary that a piece (points ``dense``, blocked on its
        segments ``owners``) crosses into blocked cells and back (:func:`crossed_run`)."""
        return crossed_run(self.surface, dense, owners)
