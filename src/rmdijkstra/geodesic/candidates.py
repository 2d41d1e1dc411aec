"""One corridor of the geodesic's global stage: its lattice path, measured polyline, and screened and full
refinements (:class:`Candidate`), and the screening and refinement of its curve (round no-data or obstacles
where there are some).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SurfaceError
from ..metric import polyline_length
from .boundary import RasterBoundary
from .impassable import around_impassable, enters_blocked
from .polygons import polygon_boundary
from .refine import Refined, first_curve, measured, refine, screen

if TYPE_CHECKING:
    from ..numerics.curves import SpectralCurve

__all__ = [
    "IMPASSABLE_REASON",
    "Candidate",
    "corridor_start",
    "enters_impassable",
    "fully_refined",
    "impassable_boundary",
    "refined_with",
    "screened",
    "shortest_candidate",
    "with_screen_remeasured",
]

# Corridors are screened with elements resolved for this relative accuracy (their lengths' error is about
# its square, ample to rank them within the screening margin), with a loose Newton stop.
_SCREEN_RTOL = 1e-5
_SCREEN_XTOL = 1e-5
# Screened curves' lengths are measured to this (each element's rule doubled until it changes by less;
# on 100 sin(10x) the total was then within 2.8e-9): ample to rank corridors within the 5e-3 screening
# margin, where at 1e-12 four screens spent 0.7 s doubling rules across its crests. A screened curve
# returned is measured again, to 1e-12.
_SCREEN_LENGTH_RTOL = 1e-7
# ... on elements of this degree (a full refinement raises them to ELEMENT_DEGREE): at 1e-5 lower degrees
# on more elements cost less per Newton step (one-peak 25.9 ms against 27.8 at 12 and 30.6 at 16).
_SCREEN_DEGREE = 10
# A screened curve longer than its polyline, by at most this fraction (a near miss, not a rout), is
# screened again with elements resolved this finely ...
_RETRY_MARGIN = 0.01
_RETRY_RTOL = 1e-9
# ... and at most this many elements: a corridor that needs more keeps its polyline, quickly.
_RETRY_MAX_ELEMENTS = 128

# Why a corridor keeps its polyline where its refinement runs into no-data.
IMPASSABLE_REASON = (
    "the refined curve runs into impassable terrain (the raster's no-data): the corridor's lattice path is returned"
)


def corridor_start(surface, vertices):
    """The corridor polyline's measured length, and a first spectral curve along it at its surface arc length."""
    length, per_segment = polyline_length(surface, vertices, per_segment=True, warn=False)
    return length, first_curve(vertices, np.r_[0.0, np.cumsum(per_segment)], degree=_SCREEN_DEGREE)


@dataclass(frozen=True, eq=False)
class Candidate:
    """One corridor: its lattice path, cost and measured polyline, and its screened and full refinements."""

    path: np.ndarray
    cost: float
    polyline: np.ndarray
    polyline_length: float
    screened: Refined | None
    refined: Refined | None = None
    failure: str = ""
    # Whether the screened curve's length was measured again to 1e-12 (it is measured only to rank at first).
    screen_remeasured: bool = False
    # Whether it started from the best curve shifted sideways (a raster's neighbouring local geodesic,
    # :mod:`~.neighbours`), not from a lattice path: its path and cost are then the shifted corridor's.
    neighbour: bool = False

    @property
    def curves(self) -> list:
        """(length, curve) of every curve measured for this corridor; the polyline's curve is None."""
        found: list[tuple[float, SpectralCurve | None]] = [(self.polyline_length, None)]
        found += [(r.length, r.curve) for r in (self.screened, self.refined) if r is not None]
        return found

    @property
    def length(self) -> float:
        """The shortest curve measured for this corridor."""
        return min(length for length, _ in self.curves)

    @property
    def shortest_curve(self):
        """The SpectralCurve of :attr:`length`, or None where the polyline is the shortest."""
        return min(self.curves, key=lambda item: item[0])[1]


def refined_with(
    how, surface, curve, bounds, corridor, contacts=None, pieces=None, boundary=None, **options
) -> tuple[Refined | None, str]:
    """``how`` (:func:`refine` or :func:`screen`) of the corridor's ``curve``, or None and the reason where the
    surface is not finite on the way.

    Where there is a ``boundary`` (a raster's no-data, or polygon obstacles) the curve skirts it
    (:func:`around_impassable`), from the ``contacts`` a screening found where given; ``corridor`` (m, 2)
    is the corridor's lattice path, and ``pieces`` the query's free pieces refined so far (a dict), shared
    by its corridors and lattices.
    """
    try:
        if boundary is not None:  # its result keeps out of what the boundary bounds
            found, failure = around_impassable(
                boundary, how, curve, corridor, bounds, contacts=contacts, pieces=pieces, **options
            )
            return found, failure
        found = how(surface, curve, bounds=bounds, **options)
    except SurfaceError as error:  # a singular point on the way: this corridor keeps its polyline
        return None, _failure(surface, error)
    if enters_impassable(surface, found.curve):
        return None, IMPASSABLE_REASON
    return found, ""


def _failure(surface, error: SurfaceError) -> str:
    """Why a corridor keeps its polyline: a step onto a raster's no-data, or the surface's own error."""
    passable = getattr(surface, "passable", None)
    if passable is not None and error.point is not None and not passable(*np.array(error.point)[:, None])[0]:
        return IMPASSABLE_REASON  # not a fault of the surface
    return str(error)


def impassable_boundary(surface, bounds, obstacles=None):
    """What the geodesic must keep out of: a raster's no-data (:class:`RasterBoundary`; a mask's cells are
    no-data on the raster already), polygon obstacles (:func:`~.polygons.polygon_boundary`), or None where there is
    neither."""
    raster = getattr(surface, "without_no_data", None) is not None
    if obstacles is not None and obstacles.kind != "mask":
        if obstacles.kind != "polygons" or raster:
            raise ValueError("the geodesic goes round polygon obstacles on terrain without no-data only")
        return polygon_boundary(surface, obstacles, bounds)
    return RasterBoundary(surface, bounds) if raster else None


def enters_impassable(surface, curve) -> bool:
    """Whether a SpectralCurve passes through terrain the surface marks impassable, between its points too
    (by more than rounding: :func:`~rmdijkstra.geodesic.impassable.enters_blocked`)."""
    if getattr(surface, "blocked_points", None) is None:
        return False
    return enters_blocked(surface, curve)


def screened(surface, curve, length: float, bounds, polyline: np.ndarray, pieces, boundary):
    """A corridor's coarse screen from its polyline's ``curve`` (of ``length``): the screened :class:`Refined`,
    or None and why it did not screen (not resolved, or longer than the polyline it started from)."""
    screened_to = functools.partial(
        refined_with,
        screen,
        surface,
        curve,
        bounds,
        polyline,
        pieces=pieces,
        boundary=boundary,
        xtol=_SCREEN_XTOL,
        length_rtol=_SCREEN_LENGTH_RTOL,
    )
    quick, failure = screened_to(rtol=_SCREEN_RTOL)
    if quick is not None and not quick.reason and length < quick.length <= length * (1 + _RETRY_MARGIN):
        # Coarse elements let the discrete energy hide the terrain between nodes: resolve finer.
        quick, failure = screened_to(rtol=_RETRY_RTOL, max_elements=_RETRY_MAX_ELEMENTS)
    if quick is not None and (quick.reason or quick.length > length):
        # Not resolved, or longer than the polyline it started from: this corridor keeps its polyline.
        failure, quick = quick.reason or "the screened curve was longer than its lattice polyline", None
    return quick, failure


def fully_refined(surface, candidate: Candidate, bounds, rtol, pieces=None, boundary=None) -> Candidate:
    """The screened ``candidate`` refined fully to ``rtol`` (:func:`~.refine.refine`), from its screened curve and
    contacts; its ``failure`` says why where the refinement could not be made."""
    screened = candidate.screened
    assert screened is not None  # only a screened corridor is refined fully (its callers skip the others)
    full, failure = refined_with(
        refine, surface, screened.curve, bounds, candidate.polyline, screened.contacts, pieces, boundary, rtol=rtol
    )
    return replace(candidate, refined=full, failure=failure)


def with_screen_remeasured(surface, candidate: Candidate) -> Candidate:
    """The candidate with its screened curve measured to 1e-12; without it where the finer rule meets no-data."""
    assert candidate.screened is not None  # only a screened curve is measured again (its caller's loop test)
    try:
        length = measured(surface, candidate.screened.curve)
    except SurfaceError as error:  # its finer points reach what the coarse rule stepped over: the polyline stays
        return replace(candidate, screened=None, failure=_failure(surface, error), screen_remeasured=True)
    screened = replace(candidate.screened, length=length, lengths=(length,))
    return replace(candidate, screened=screened, screen_remeasured=True)


def shortest_candidate(candidates) -> Candidate:
    """The corridor with the shortest measured curve (its polyline, screened or fully refined curve)."""
    return min(candidates, key=lambda c: c.length)
