"""Geodesics across creases: element ends held where a path crosses a line on which the gradient jumps.

A bilinear raster is smooth inside each cell between the lines through the
cell centres and only continuous across them: a geodesic crossing one
turns there (it refracts). Inside an element such a kink would stop the
element's polynomial from converging, however fine the elements. So every
crossing is made a break whose node is held on its line (the
:class:`~rmdijkstra.geodesic.curves.SpectralCurve`'s ``pins``) and slides
along it only: each element then lies in one cell, where the surface is a
single polynomial, and Newton's method on the energy converges as on smooth
terrain. The elements' widths in t are Newton's unknowns too
(:func:`~rmdijkstra.geodesic.energy.minimise_energy`), so that its minimum
is the shortest curve through the cells, not the least energy at fixed widths.

As Newton moves the curve the cells it crosses may change: it may cross a
line inside an element (it passed a cell's corner, or bulged into the next
cell), or touch a line at a held break without crossing it (both
neighbouring elements on one side). :func:`follow_creases` adds a held
break at each new crossing and frees the touching ones, and the refinement
solves again. Where the curve reaches a cell's corner, the element between
its two crossings there shrinks to nothing: either it crosses the two lines
the other way round (the order is flipped), or it passes through the corner
itself (one break is held there, on both lines; the refinement releases it
once converged, to see whether it was only swept there, and adds what
holding it may cost to its estimate).
"""

from __future__ import annotations

import numpy as np

from ..piecewise import element_crossings
from .curves import SpectralCurve

__all__ = ["follow_creases", "SHORTEST_ELEMENT"]

# A crossing this close to an element's end (in its local parameter) is that end's.
_AT_END = 1e-9
# A curve crosses a line only where it goes further than this either side of it, relative to its extent:
# along a line, rounding wobbles it across by 1e-21 (ten crossings an element).
_CROSSING_MARGIN = 1e-12
#: Elements shorter than this, relative to the curve's extent, are joined to a neighbour: they only stiffen
#: Newton (one 1.5e-9 wide moved 4e-7 a step). Where both ends are held on a cell's corner's two lines,
#: the joined break is held at the corner: a curve held through a point this near the geodesic is longer
#: by about its square (the refinement adds that to its estimate). At 1e-9, one-peak at 241 x 241 took
#: 8.1 s instead of 2.1 s, and an accordion raster 366 s instead of 7.6 s.
SHORTEST_ELEMENT = 1e-7
# A short element's order across a corner is flipped with its ends this far from the corner, relative to
# the curve's extent (beyond the short elements' length, so that it is not joined at once).
_FLIP_OFFSET = 1e-6
# Crossings of the two families closer than this in t are one (the curve passes a cell's corner): one
# held break there, on the first line. Held on both, the break could not leave the corner.
_SAME_CROSSING = 1e-12


def _touching(curve: SpectralCurve) -> np.ndarray:
    """(K + 1, 2) bool: held coordinates whose two neighbouring elements lie on the same side of the line.

    Judged by each element's middle node: at a true crossing the two lie on
    either side; at a touch they lie on one. Elements along the line (a middle on it) keep theirs.
    """
    pinned = curve.pinned
    touching = np.zeros_like(pinned)
    if curve.elements < 2:
        return touching
    p = curve.degree
    middles = curve.nodes[p * np.arange(curve.elements) + p // 2]  # (K, 2)
    assert curve.pins is not None  # asked only of a curve with pins (see _joined)
    inner = np.nan_to_num(curve.pins[1:-1])
    before = np.sign(middles[:-1] - inner)
    after = np.sign(middles[1:] - inner)
    touching[1:-1] = pinned[1:-1] & (before * after > 0)  # on the line itself (along a crease) they stay held
    return touching


def follow_creases(curve: SpectralCurve, lines, *, flip: bool = True) -> SpectralCurve:
    """The curve with a held break at every crossing of ``lines`` and none where it only touches one.

    Parameters
    ----------
    curve : SpectralCurve
    lines : (xs, ys)
        The creases, sorted (:func:`rmdijkstra.piecewise.creases`).
    flip : bool
        Whether a short element at a cell's corner may cross its two lines the
        other way round (see :func:`_flips`); else its breaks are joined at the corner.

    Returns
    -------
    SpectralCurve
        ``curve`` itself where nothing changed, so that the caller can tell.
    """
    extent = float(np.ptp(curve.nodes, axis=0).max())
    joined = _joined(curve, extent, flip)
    element, s, axis, value = element_crossings(joined, lines, _CROSSING_MARGIN * extent)
    pins = joined.pins.copy() if joined.pins is not None else np.full((len(joined.breaks), 2), np.nan)
    # At an element's end the crossing is that break's: held there on that line (at a cell's corner, on both).
    at_end = (s <= _AT_END) | (s >= 1.0 - _AT_END)
    ends = element[at_end] + (s[at_end] > 0.5)
    b, a, v = ends, axis[at_end], value[at_end]
    inner = (b > 0) & (b < joined.elements) & ~np.isfinite(pins[b, a])
    b, a, v = b[inner], a[inner], v[inner]
    _, first = np.unique(np.c_[b, a], axis=0, return_index=True)
    pins[b[first], a[first]] = v[first]
    element, s, axis, value = element[~at_end], s[~at_end], axis[~at_end], value[~at_end]
    if joined is curve and not len(first) and not len(element):
        return curve
    t = joined.breaks[element] + s * joined.widths[element]
    order = np.argsort(t, kind="stable")
    t, axis, value = t[order], axis[order], value[order]
    distinct = np.diff(t, prepend=-np.inf) > _SAME_CROSSING
    t, axis, value = t[distinct], axis[distinct], value[distinct]
    added = np.full((len(t), 2), np.nan)
    added[np.arange(len(t)), axis] = value
    held = SpectralCurve(joined.breaks, joined.nodes, joined.degree, pins)
    return held.cut(t, added) if len(t) else held


def _joined(curve: SpectralCurve, extent: float, flip: bool = True) -> SpectralCurve:
    """The curve without its breaks that hold nothing: released where it only touches a line, and those of
    elements shorter than :data:`SHORTEST_ELEMENT` (``curve`` itself where there are none)."""
    if curve.elements < 2:
        return curve
    pins = np.full((len(curve.breaks), 2), np.nan) if curve.pins is None else curve.pins.copy()
    touching = _touching(curve) if curve.pins is not None else np.zeros(pins.shape, bool)
    pins[touching] = np.nan
    released = np.flatnonzero(touching.any(axis=1) & ~np.isfinite(pins).any(axis=1))
    p = curve.degree
    short = np.flatnonzero(curve.chords < SHORTEST_ELEMENT * extent)
    drop = set(released.tolist())
    nodes, flipped = curve.nodes.copy(), False
    ends = p * np.arange(curve.elements + 1)
    for k in short.tolist():  # few, and each decision depends on the last
        if k in drop or k + 1 in drop:
            continue
        if flip and _flips(pins, nodes[ends], k, SHORTEST_ELEMENT * extent):
            # Swept onto a cell's corner: the curve crosses the corner's two lines the other way round.
            axis = int(np.isfinite(pins[k, 1]))  # the line break k is held on; break k + 1 holds the other
            corner = np.array([0.0, 0.0])
            corner[axis], corner[1 - axis] = pins[k, axis], pins[k + 1, 1 - axis]
            before, after = nodes[ends[k - 1]], nodes[ends[k + 2]]
            offset = _FLIP_OFFSET * extent
            pins[[k, k + 1]] = np.nan
            pins[k, 1 - axis], pins[k + 1, axis] = corner[1 - axis], corner[axis]
            first, second = corner.copy(), corner.copy()
            first[axis] += offset * np.sign(before[axis] - corner[axis])  # still on the near side of that line
            second[1 - axis] += offset * np.sign(after[1 - axis] - corner[1 - axis])  # past the other
            nodes[ends[k]], nodes[ends[k + 1]] = first, second
            nodes[ends[k] + 1 : ends[k + 1]] = first + (second - first) * np.linspace(0, 1, p + 1)[1:-1, None]
            flipped = True
            continue
        # The break to drop: a free one, else the later; its line goes to the kept one (a corner's two lines).
        gone, kept = (k, k + 1) if not np.isfinite(pins[k]).any() else (k + 1, k)
        if gone in (0, curve.elements):
            gone, kept = kept, gone
        if gone in (0, curve.elements):
            continue
        if kept not in (0, curve.elements):
            pins[kept] = np.fmax(pins[kept], pins[gone])  # NaN where neither holds that line
        drop.add(gone)
    if not drop and not touching.any() and not flipped:
        return curve
    held = SpectralCurve(curve.breaks, nodes, p, pins)
    return held.without(np.array(sorted(drop), dtype=int)) if drop else held


def _flips(pins: np.ndarray, ends: np.ndarray, k: int, near: float) -> bool:
    """Whether the short element k, between breaks held on a cell corner's two lines, lies in the wrong cell.

    The curve comes from the cell before both lines (break k - 1's side) and
    goes on into the cell beyond both (break k + 2's). Crossing them in this
    order puts element k in one of the two cells between; the straight chord
    from break k - 1 to break k + 2 passes the corner through one of them.
    Where that is the other cell, the curve was swept onto the corner on its
    way across, and the order is flipped; where it is this cell, the
    geodesic passes through the corner itself, and the breaks are joined there;
    so too where the chord passes within ``near`` of the corner (which way
    round is then rounding's choice: flipped each time, the order never settled).
    """
    if k < 1 or k + 2 >= len(ends):
        return False
    held = np.isfinite(pins)
    if not (held[k].sum() == 1 and held[k + 1].sum() == 1 and held[k].argmax() != held[k + 1].argmax()):
        return False
    axis = int(held[k].argmax())
    corner = np.empty(2)
    corner[axis], corner[1 - axis] = pins[k, axis], pins[k + 1, 1 - axis]
    before, after = ends[k - 1], ends[k + 2]
    # Element k is past the first line (on the after side in that axis), not yet past the second.
    inside = np.empty(2)
    inside[axis] = np.sign(after[axis] - corner[axis])
    inside[1 - axis] = np.sign(before[1 - axis] - corner[1 - axis])
    chord = after - before
    normal = np.array([-chord[1], chord[0]])
    side = normal @ (corner - before)
    if abs(side) <= near * np.hypot(*chord):
        return False
    # Moving from the corner into element k's cell goes away from the chord: it passes the other cell.
    return bool(side * (normal @ inside) > 0)
