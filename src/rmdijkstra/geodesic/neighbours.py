"""Neighbouring local geodesics on a raster: the best curve shifted a cell or so to either side, screened.

A raster's spline bends at the scale of its cells, so local geodesics between the same ends can lie a cell
apart, closer than the global stage's corridors (a few lattice spacings) can tell apart: on a real DEM
(jacksboro, 74 x 92 m cells) a route's refined geodesic, converged to 8e-13 in its corridor, was 4.1 m
(3.5e-4) longer than another local geodesic 1.4 cells to one side, the one MMP's exact polyhedral path lay
in. The best curve shifted sideways by :data:`NEIGHBOUR_OFFSETS` cells (tapered to nothing at the fixed ends)
starts a screening from each neighbouring valley of the length; one that screens shorter is refined fully and
becomes the best, and its own neighbours are probed, up to :data:`NEIGHBOUR_ROUNDS` rounds.

This looks, it does not prove: a shorter local geodesic further off, or one the shifted starts do not fall
towards, is not excluded. Nor is it done where the curve goes round no-data or obstacles: a shift may cross
them, and the shifts clear of them, screened round a block of no-data at UTM coordinates, cost 12 s each.
"""

from __future__ import annotations

import numpy as np

from ..errors import SurfaceError
from .candidates import Candidate, corridor_start, fully_refined, screened, shortest_candidate

__all__ = ["NEIGHBOUR_OFFSETS", "NEIGHBOUR_ROUNDS", "cell_size", "probe", "probe_neighbours", "shifted_polylines"]

#: Sideways shifts of the best curve, in the raster's (larger) cell sides, each tried to either side.
NEIGHBOUR_OFFSETS = (0.5, 1.5)
#: Rounds of probing at most: each round probes round the best curve of the last, while one found a shorter one.
NEIGHBOUR_ROUNDS = 3
# Points along the curve at which it is shifted (the shifted polyline's vertices).
_SHIFT_POINTS = 65
# A neighbour refined shorter than the best by less than this fraction is the same local geodesic (the refined
# lengths agree to about 1e-12): it ends the probing as one no shorter would.
_SAME_LENGTH = 1e-9
# The shift grows from nothing at each end to its full size over this fraction of the curve.
_TAPER = 0.25


def cell_size(surface) -> float | None:
    """The larger side of a raster surface's cells, or None for a surface without cells (no probing there)."""
    spacing = getattr(surface, "spacing", None)
    return None if spacing is None else float(np.max(spacing))


def shifted_polylines(curve, cell: float, bounds) -> list[np.ndarray]:
    """The curve shifted sideways by each of :data:`NEIGHBOUR_OFFSETS` cells to either side, ends kept.

    Parameters
    ----------
    curve : SpectralCurve
        The best curve.
    cell : float
        The cell size the offsets are in.
    bounds : (xmin, xmax, ymin, ymax)
        The shifted points are clipped into them.

    Returns
    -------
    list of (k, 2) float
        One polyline per shift: left (+) then right (-) for each offset, in order.
    """
    t = np.linspace(0.0, 1.0, _SHIFT_POINTS)
    points = curve(t)
    tangent = curve.derivative(t)
    speed = np.hypot(tangent[:, 0], tangent[:, 1])
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]]) / np.where(speed > 0, speed, 1.0)[:, None]
    arc = np.r_[0.0, np.cumsum(np.hypot(*np.diff(points, axis=0).T))]
    along = arc / arc[-1] if arc[-1] > 0 else t
    taper = np.minimum(1.0, np.minimum(along, 1.0 - along) / _TAPER)
    low, high = np.array([bounds[0], bounds[2]], float), np.array([bounds[1], bounds[3]], float)
    shifted = []
    for offset in NEIGHBOUR_OFFSETS:
        for side in (1.0, -1.0):
            moved = np.clip(points + (side * offset * cell * taper)[:, None] * normal, low, high)
            moved[0], moved[-1] = curve.nodes[0], curve.nodes[-1]  # the ends exactly
            shifted.append(moved)
    return shifted


def probe(candidates: list, cell: float, bounds, screened, refined_fully) -> dict:
    """Probe round the best of ``candidates`` (corridors, in place) for shorter neighbouring local geodesics.

    Parameters
    ----------
    candidates : list
        The corridors (with ``length``, ``shortest_curve`` and ``refined``); every probe screened shorter than
        the best, refined fully, is appended.
    cell : float
        The raster's cell size (:func:`cell_size`).
    bounds : (xmin, xmax, ymin, ymax)
    screened : callable
        ``screened(polyline)``: a new candidate screened from the (k, 2) polyline, or None where it did not screen.
    refined_fully : callable
        ``refined_fully(candidate)``: the candidate refined fully.

    Returns
    -------
    dict
        ``rounds`` (probed), ``probes`` (screened in all), ``shorter`` (neighbours refined shorter than the best
        found before them), ``settled`` (the last round found none shorter; False where rounds ran out first, or
        where the best is no fully refined curve: then nothing was probed and ``rounds`` is 0).
    """
    probes = shorter = 0
    for round_ in range(1, NEIGHBOUR_ROUNDS + 1):
        best = min(candidates, key=lambda c: c.length)
        curve = best.shortest_curve  # probed round this one all round, whatever its probes find
        if curve is None or best.refined is None:
            return {"rounds": round_ - 1, "probes": probes, "shorter": shorter, "settled": round_ > 1}
        found = False
        for polyline in shifted_polylines(curve, cell, bounds):
            candidate = screened(polyline)
            probes += 1
            # Only a screened curve shorter than the best is refined: a screening's curve is a measured path, so
            # a shorter one proves a shorter local geodesic; the best's own valley screens no shorter than it.
            if candidate is None or not candidate.length < best.length:
                continue
            candidate = refined_fully(candidate)
            candidates.append(candidate)
            if candidate.length < best.length * (1.0 - _SAME_LENGTH):
                # The rest of the round's probes must beat it (two shifts into one valley: one refined).
                found, shorter, best = True, shorter + 1, candidate
        if not found:
            return {"rounds": round_, "probes": probes, "shorter": shorter, "settled": True}
    return {"rounds": NEIGHBOUR_ROUNDS, "probes": probes, "shorter": shorter, "settled": False}


def probe_neighbours(surface, candidates, bounds, rtol, pieces, boundary) -> dict | None:
    """On a raster, the best of the corridors ``candidates`` (:class:`~.candidates.Candidate`) probed for
    neighbouring local geodesics (:func:`probe`; those found appended in place): the probing's account, or None
    on a surface without cells and where the curve goes round no-data or obstacles (``boundary``: a shifted
    curve may cross them, not probed there yet). ``pieces`` are the query's free pieces (unused without a
    boundary)."""
    cell = cell_size(surface)
    if cell is None or boundary is not None:
        return None
    best = shortest_candidate(candidates)

    def screened_shift(polyline):
        try:
            length, curve = corridor_start(surface, polyline)
        except SurfaceError:  # a singular point on the shifted polyline: no probe there
            return None
        quick, _ = screened(surface, curve, length, bounds, polyline, pieces, boundary)
        if quick is None:
            return None
        return Candidate(best.path, best.cost, polyline, length, quick, neighbour=True)

    return probe(candidates, cell, bounds, screened_shift, lambda c: fully_refined(surface, c, bounds, rtol))
