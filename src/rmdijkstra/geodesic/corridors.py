"""``method="geodesic"``: the global corridor from a lattice graph, then refinement to the smooth geodesic.

1. **Global stage.** A lattice graph over the bounds (``resolution`` points
   per side, by default set by the terrain's own scale of variation,
   :mod:`rmdijkstra.geodesic.scale`; a 16-direction stencil) with Riemannian
   weights, searched by Dijkstra from the start and from the goal. What it
   must get right is the corridor (which side of each peak the path passes).
2. **Corridors.** Every node whose best path through it costs at most
   ``1 + corridor_tolerance`` times the optimum lies in a near-optimal
   corridor. Besides the best path, the planner takes the best path through
   the cheapest such node that lies away from every corridor found so far,
   and repeats: near-ties between corridors are all refined, because a wrong
   corridor is a wrong answer however well it is refined. Past the first four,
   corridors are found and refined while their lattice cost is below the best
   length times ``1 + 2.5 x`` the lattice's excess over it (:func:`could_be_shorter`:
   on real terrain the lattice's 0.4 % error exceeds the corridors' differences),
   up to eight distinct curves and 32 corridors tried (a path that slides
   onto a corridor already refined without rising above its own lattice cost is
   that corridor: :meth:`~rmdijkstra.geodesic.finder.CorridorFinder.next_distinct`);
   those left are listed in ``unrefined`` and the result is not converged (an
   estimate, not a bound: :func:`could_be_shorter`).
3. **Refinement.** Each corridor's polyline is measured, then shortened to
   the smooth geodesic by spectral elements (:mod:`rmdijkstra.geodesic.refine`),
   first to 1e-5; those within 0.5 % of the best are refined to ``rtol``.
   The result is the shortest curve measured, the polylines included, so it
   is never longer than any candidate the method saw.
4. **Neighbours.** On a raster, local geodesics can lie a cell apart, closer than
   corridors are told apart: the best curve shifted sideways is screened and
   refined where shorter (:mod:`rmdijkstra.geodesic.neighbours`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np

from .._held_warnings import warn as held_warn
from ..errors import RMDijkstraWarning
from .candidates import (
    IMPASSABLE_REASON,
    Candidate,
    corridor_start,
    fully_refined,
    impassable_boundary,
    screened,
    shortest_candidate,
    with_screen_remeasured,
)
from .defaults import DEFAULT_GEODESIC_RESOLUTION, DEFAULT_RTOL
from .finder import LISTED_UNREFINED, CorridorFinder
from .impassable import FAILURES as IMPASSABLE_FAILURES
from .neighbours import probe_neighbours
from .refine import Refined, check_rise, rough

if TYPE_CHECKING:
    pass

__all__ = [
    "GeodesicSearch",
    "find_geodesic",
    "GLOBAL_QUADRATURE",
    "MAX_RESOLUTION",
    "refined_resolution",
    "warn_unconverged",
]

#: Gauss-Legendre order of the global stage's weights: it only has to rank corridors.
GLOBAL_QUADRATURE = 8

#: Relative cost above the optimum within which other corridors are refined
#: too: the lattice's own excess over the geodesic is 0.7 %, 1.8 % and 1.9 % on
#: the paper's scenarios at resolution 25, and an alternative corridor can only
#: win if its lattice cost is within about the sum of two such excesses.
DEFAULT_CORRIDOR_TOLERANCE = 0.05

_MAX_CORRIDORS = 4
# Corridors past the first four are found and refined while the lattice's error cannot exclude them, up to this
# many distinct ones in all (lattice paths whose curves refine onto one geodesic count once: round a hundred
# polygons six of eight did) ...
_MAX_REFINED_CORRIDORS = 8
# ... and this many corridors tried; the rest are listed (at most LISTED_UNREFINED of them) and the result is not
# converged.
_MAX_TRIED_CORRIDORS = 32
# Points at which a refined curve is sampled to mark its corridor (joined by segments, cut to half spacings).
_COVER_POINTS = 257
# The lattice's excess over the geodesic, times this, must be below the corridor tolerance.
_EXCESS_FACTOR = 2.5
# A finer lattice is tried only while the lattice's error falls at least by this factor per halving.
_LATTICE_GAIN = 0.75
#: Finest lattice of the global stage.
MAX_RESOLUTION = 257
# A screened curve's rise may disagree with its gradient's integral by this fraction of its length: its
# wide elements can hold a crease that defeats even composite quadrature, and a wrong gradient is gross.
_SCREEN_RISE_AGREEMENT = 1e-3
# Every corridor screened within this fraction of the best, and not onto a curve already refined, is refined fully.
_SCREEN_MARGIN = 5e-3
# Curves that agree to within this many lattice spacings are one corridor.
_SAME_CURVE = 0.5
# Points at which two screened curves are compared.
_PROBE_POINTS = 65


@dataclass(frozen=True, eq=False)
class GeodesicSearch:
    """What :func:`find_geodesic` found.

    Attributes
    ----------
    length : float
        The returned path's independently measured surface length: the
        shortest of every curve the method measured (each corridor's lattice
        polyline and its refinements).
    curve : SpectralCurve or None
        The returned smooth curve; None when a corridor's polyline was the shortest (refinement failed).
    polyline : (m, 2) float or None
        That polyline, when ``curve`` is None.
    error_estimate : float
        Relative: the estimated ``(length - geodesic) / geodesic`` in the chosen corridor (inf for a polyline).
    converged : bool
        Whether the refinement reached ``rtol`` in the chosen corridor.
    reason : str
        Why not, when not converged.
    refined : Refined or None
        The chosen corridor's refinement.
    nodes : (N, 2) float
        The lattice's nodes: the grid, then the start and the goal.
    corridor : (m,) int
        Node ids of the lattice path the result was refined from.
    corridor_cost : float
        That path's graph cost.
    corridor_length : float
        That path's measured surface length.
    candidates : list of dict
        Per corridor tried: ``graph_cost``, ``polyline_length``, ``length`` (its shortest measured
        curve: to 1e-12 where it was refined fully, to 1e-7 per element where only screened),
        ``refined`` ("fully", "screened" or "no"), ``converged`` and ``lower_bound_estimate`` (its lattice cost
        over ``1 + 2.5 x`` the lattice's excess seen: :func:`could_be_shorter`; an estimate, not a bound).
    neighbours : dict or None
        On a raster, the probing of the best curve's neighbouring local geodesics (:func:`~.neighbours.probe`:
        ``rounds``, ``probes``, ``shorter``, ``settled``); ``converged`` is False where it did not settle. None
        where nothing was probed: a surface without cells, or a curve round no-data or obstacles.
    unrefined : list of dict
        Corridors whose ``lower_bound_estimate`` is below ``length`` that were not refined (past
        :data:`_MAX_REFINED_CORRIDORS` distinct or :data:`_MAX_TRIED_CORRIDORS` tried), cheapest first, at
        most :data:`~rmdijkstra.geodesic.finder.LISTED_UNREFINED`: ``via`` (its costliest lattice node's
        point), ``graph_cost``, ``lower_bound_estimate`` and ``why`` (the estimate that keeps it,
        :func:`could_be_shorter`); ``converged`` is False where there is one.
    edges : int
        Edges of the lattice graph.
    resolution : int
        The lattice's points per side (raised where the first was too coarse).
    tolerance : float
        The corridor tolerance used.
    certified_by : int or None
        Where the chosen corridor's own refinement did not converge, the index in ``candidates`` of a corridor
        whose refinement did, onto the same curve, no shorter and within its estimate of ``length``
        (:func:`_certifier`): its estimate is ``error_estimate``. None otherwise.
    """

    length: float
    curve: object
    polyline: np.ndarray | None
    error_estimate: float
    converged: bool
    reason: str
    refined: Refined | None
    nodes: np.ndarray
    corridor: np.ndarray
    corridor_cost: float
    corridor_length: float
    candidates: list
    unrefined: list
    edges: int
    resolution: int
    tolerance: float
    neighbours: dict | None = None
    certified_by: int | None = None


def refined_resolution(resolution: int) -> int:
    """The next finer lattice of the global stage: the spacing halved."""
    return 2 * resolution - 1


def _corridors(finder: CorridorFinder, tolerance: float) -> list[tuple[float, np.ndarray]]:
    """Lattice paths through up to :data:`_MAX_CORRIDORS` distinct near-optimal corridors (their nodes costing at
    most ``1 + tolerance`` times the best), best first, with their costs."""
    if not np.isfinite(finder.best):
        return []
    while len(finder.found) < _MAX_CORRIDORS and finder.next(finder.best * (1.0 + tolerance)) is not None:
        pass
    return list(finder.found)


def _search_once(
    surface,
    start,
    goal,
    bounds,
    roadmap,
    tolerance,
    rtol,
    feature_resolution=None,
    pieces=None,
    boundary=None,
    known=None,
):
    """One global stage on the lattice ``roadmap``, then screening and refinement of its corridors.

    ``known`` (a dict, added to) holds the query's corridors screened and refined before, by their lattice
    path's points: a stage that only widened the tolerance finds its old corridors there, unchanged.
    """
    known = {} if known is None else known
    connections = roadmap.connect(np.vstack([start, goal]))
    graph = roadmap.with_points(2, connections)
    n = len(roadmap.nodes)
    nodes = np.vstack([roadmap.nodes, start, goal])
    resolution = round(np.sqrt(n))
    extent = max(bounds[1] - bounds[0], bounds[3] - bounds[2])
    spacing = extent / (resolution - 1)
    # Corridors are distinct when they lie apart by a few spacings of the lattice that resolves the
    # terrain's features, not of a finer one: there, paths a little apart are one corridor, and would
    # take every slot (on 20 random hills at resolution 65 all four screened onto one curve, 0.3 % longer
    # than a corridor the first lattice had found).
    apart = spacing if feature_resolution is None else max(spacing, extent / (feature_resolution - 1))
    finder = CorridorFinder(nodes, graph, n, n + 1, apart, roadmap.cost.directed)
    corridors = _corridors(finder, tolerance)
    if not corridors:
        return None
    # Every corridor's polyline is measured (it is a candidate), and, shortest first, screened coarsely
    # unless its polyline is too long to hold the shortest geodesic: beyond the corridor tolerance above
    # the shortest screened curve, or 2.5 times the lattice error the screened corridors measure. (Their
    # own excess does not bound another corridor's: on random hills one was 4 times the best's.)
    measured = [corridor_start(surface, nodes[path]) for _, path in corridors]
    order = np.argsort([length for length, _ in measured], kind="stable")
    slots: list[Candidate | None] = [None] * len(corridors)
    shortest, excess = np.inf, 0.0
    for i in order:
        (cost, path), (length, curve) = corridors[i], measured[i]
        before = known.get(nodes[path].tobytes())
        if before is not None and (before.screened is not None or before.failure):
            # The same polyline, screened (or found not to screen) before: the same again. (One left unscreened,
            # too long then, is screened now if a wider tolerance admits it.)
            slots[i] = before
            if before.screened is not None:
                shortest = min(shortest, before.screened.length)
                excess = max(excess, length / before.screened.length - 1.0)
            continue
        quick, failure = None, ""
        if length <= shortest * (1.0 + max(tolerance, _EXCESS_FACTOR * excess)):
            quick, failure = screened(surface, curve, length, bounds, nodes[path], pieces, boundary)
            if quick is not None:
                # A gradient at odds with its height makes every length wrong: caught here, before the
                # full refinements (which on such a surface may run for minutes), not only at the end.
                check_rise(surface, quick.curve, agreement=_SCREEN_RISE_AGREEMENT)
                shortest, excess = min(shortest, quick.length), max(excess, length / quick.length - 1.0)
        slots[i] = Candidate(path, float(cost), nodes[path], length, quick, failure=failure)
    candidates = cast("list[Candidate]", slots)  # order visits every corridor once: no slot is left None
    # The near-best ones that did not converge onto a curve already refined are refined fully, and the best.
    _refine_near_and_best(surface, candidates, spacing, bounds, rtol, pieces, boundary)
    known.update((c.polyline.tobytes(), c) for c in candidates)

    def more() -> tuple[list[dict], dict | None]:
        # Corridors past the first four that the lattice's error cannot exclude, refined too (up to a cap), then a
        # raster's neighbouring local geodesics round the best: run on the stage that holds the best corridor once
        # the stages are done, not on every stage. Returns (the corridors left, the probing's account or None).
        left = _more_corridors(
            finder, candidates, tolerance, surface, nodes, bounds, spacing, rtol, pieces, boundary, known
        )
        probed = probe_neighbours(surface, candidates, bounds, rtol, pieces, boundary)
        known.update((c.polyline.tobytes(), c) for c in candidates)
        return left, probed

    return candidates, nodes, int(graph.nnz // 2), resolution, more


def lattice_excess(candidates) -> float:
    """The relative excess of the best corridor's lattice cost over its shortest curve measured: how far the
    lattice overestimates where it matters (0 where that corridor was neither screened nor refined)."""
    best = shortest_candidate(candidates)
    return max(best.cost / best.length - 1.0, 0.0) if best.screened is not None or best.refined is not None else 0.0


def could_be_shorter(candidates) -> float:
    """The lattice cost below which a corridor *could be shorter* than the best measured, an estimate, not a bound.

    Let ``L`` be the shortest length measured (the best corridor's curve) and ``e`` the best corridor's own
    lattice excess, its lattice cost over ``L`` less 1 (:func:`lattice_excess`). A corridor of lattice cost ``c``
    could be shorter when ``c / (1 + 2.5 e) < L``: were the lattice to overestimate that corridor's geodesic by
    up to 2.5 times what it overestimates the best one by (the factor the global stage's tolerance keeps over
    the lattice's error, ``_EXCESS_FACTOR``), its geodesic could be as short as ``c / (1 + 2.5 e)``
    (``lower_bound_estimate`` in the corridors' diagnostics). It is calibrated on the best corridor alone, not
    proven: a corridor over steeper or more curved terrain can be overestimated by more, and one whose lattice
    cost is above this can still hold a shorter geodesic. Returns ``L (1 + 2.5 e)``.
    """
    return min(c.length for c in candidates) * (1.0 + _EXCESS_FACTOR * lattice_excess(candidates))


def _more_corridors(finder, candidates, tolerance, surface, nodes, bounds, spacing, rtol, pieces, boundary, known):
    """Corridors past the first :data:`_MAX_CORRIDORS` whose lattice cost is below :func:`could_be_shorter`,
    screened and refined as the first were, appended to ``candidates`` (in place), up to
    :data:`_MAX_REFINED_CORRIDORS` distinct ones (:func:`_distinct`) and :data:`_MAX_TRIED_CORRIDORS` in all;
    returns those left (:meth:`CorridorFinder.left`), [] where none is."""
    cap = finder.best * (1.0 + tolerance)  # the first corridors' tolerance: below it every node was looked at
    if len(finder.found) < _MAX_CORRIDORS:  # the first search found every corridor within the tolerance
        return []
    best = shortest_candidate(candidates)
    if best.cost < best.length:
        # The lattice costs the best corridor less than its curve measures: its weights misjudge the terrain (on
        # 100 sin 10x, slopes of 1000, by 0.2 %), its costs rank nothing, and every node would be a corridor to
        # refine (285 s instead of 3.7): the first corridors stand, as before.
        return []
    if not finder.any_open(min(could_be_shorter(candidates), cap)):
        return []  # every node that could be shorter lies near a corridor's lattice path already: nothing to look at
    covered = 0  # candidates whose curves mark their corridors
    shapes: list[np.ndarray] = []  # their lattice paths and curves, which a corridor's path may slide onto
    while True:
        # A node near a curve refined (or screened) is in that curve's corridor, as one near its lattice path is:
        # lattice paths that converge onto one geodesic are one corridor (on 3 sin 3x there were a dozen).
        for candidate in candidates[covered:]:
            shapes.append(candidate.polyline)
            for found in (candidate.screened, candidate.refined):
                if found is not None:
                    shape = found.curve(np.linspace(0.0, 1.0, _COVER_POINTS))
                    finder.cover(shape)
                    shapes.append(shape)
        covered = len(candidates)
        threshold = min(could_be_shorter(candidates), cap)
        if len(candidates) >= _MAX_TRIED_CORRIDORS or _distinct(candidates, spacing) >= _MAX_REFINED_CORRIDORS:
            return finder.left(threshold, shapes)
        corridor = finder.next_distinct(threshold, shapes)
        if corridor is None:
            return []
        cost, path = corridor
        before = known.get(nodes[path].tobytes())
        if before is not None and (before.screened is not None or before.failure):
            candidates.append(before)
            continue
        length, curve = corridor_start(surface, nodes[path])
        quick, failure = screened(surface, curve, length, bounds, nodes[path], pieces, boundary)
        if quick is not None:
            check_rise(surface, quick.curve, agreement=_SCREEN_RISE_AGREEMENT)
        candidates.append(Candidate(path, float(cost), nodes[path], length, quick, failure=failure))
        _refine_near_and_best(surface, candidates, spacing, bounds, rtol, pieces, boundary)


def _distinct(candidates: list[Candidate], spacing: float) -> int:
    """How many distinct curves the candidates' shortest are: curves within half a lattice ``spacing`` of one
    another everywhere (at :data:`_PROBE_POINTS` points) are one; a candidate left with its polyline is its own."""
    probe = np.linspace(0.0, 1.0, _PROBE_POINTS)
    kept: list[np.ndarray] = []
    count = 0
    for candidate in candidates:
        curve = candidate.shortest_curve
        if curve is None:
            count += 1
            continue
        shape = curve(probe)
        if not any(np.max(np.abs(shape - other)) < _SAME_CURVE * spacing for other in kept):
            kept.append(shape)
            count += 1
    return count


def _refine_near_and_best(surface, candidates: list[Candidate], spacing: float, bounds, rtol, pieces, boundary):
    """The near-best candidates refined fully (:func:`_refine_near_best`), then whichever measured shortest (or
    its error is unknown), in place; again where that one is no kink's and near-best ones were skipped for one."""
    while True:
        skipped = _refine_near_best(surface, candidates, spacing, bounds, rtol, pieces, boundary)
        while True:
            best = shortest_candidate(candidates)
            if best.refined is not None or best.screened is None or best.failure:
                break
            candidates[candidates.index(best)] = fully_refined(surface, best, bounds, rtol, pieces, boundary)
        # Skipped while a kink's refinement was the best: another the best now, they could be shorter than it.
        if not skipped or np.isfinite(_rough_length([best])):
            return


def _refine_near_best(surface, candidates: list[Candidate], spacing: float, bounds, rtol, pieces, boundary) -> bool:
    """The screened candidates near the best that did not converge onto a curve already refined, refined fully
    in place; ``spacing`` is the searched lattice's. While the best is a refinement a kink stopped
    (:func:`~.refine.rough`), those no shorter are skipped: returns whether any was."""
    shortest = min(c.length for c in candidates)
    probe = np.linspace(0.0, 1.0, _PROBE_POINTS)
    kept: list[np.ndarray] = []
    skipped = False
    for i, candidate in enumerate(candidates):
        if candidate.screened is None or candidate.length > shortest * (1.0 + _SCREEN_MARGIN):
            continue
        if candidate.refined is None and candidate.length >= _rough_length([shortest_candidate(candidates)]):
            # The best stopped at the terrain's kinks: corridors through the same terrain would stop alike (on
            # 0.5 |x - 5| eight ran 5 to 20 s each), and the result is not converged whichever is kept.
            skipped = True
            continue
        shape = candidate.screened.curve(probe)
        if any(np.max(np.abs(shape - other)) < _SAME_CURVE * spacing for other in kept):
            continue
        if candidate.refined is None:
            candidates[i] = fully_refined(surface, candidate, bounds, rtol, pieces, boundary)
        # Both the screened curve and the geodesic it refined to mark the corridor: screened curves of one
        # corridor scatter about its geodesic (on 10 sin(3x) 0.26 searched-lattice spacings from it, 0.51
        # from each other).
        kept.append(shape)
        refined = candidates[i].refined
        if refined is not None:
            kept.append(refined.curve(probe))
    return skipped


def _rough_length(candidates: list[Candidate]) -> float:
    """The shortest length of the candidates' full refinements that the surface's kinks stopped (inf if none)."""
    return min((c.refined.length for c in candidates if c.refined is not None and rough(c.refined)), default=np.inf)


def find_geodesic(
    surface,
    start: np.ndarray,
    goal: np.ndarray,
    bounds,
    lattice,
    *,
    resolution: int = DEFAULT_GEODESIC_RESOLUTION,
    corridor_tolerance: float = DEFAULT_CORRIDOR_TOLERANCE,
    rtol: float = DEFAULT_RTOL,
    feature_resolution: int | None = None,
    obstacles=None,
) -> GeodesicSearch | None:
    """The shortest smooth geodesic from ``start`` to ``goal`` inside ``bounds``.

    The corridor tolerance must exceed the lattice's own error, which is
    measured after the fact: the shortest corridor polyline's measured length
    over the best refined length. While that excess is more than
    ``corridor_tolerance / 2.5``, or the refinement did not converge, the
    lattice is refined (resolution 2r - 1, up to :data:`MAX_RESOLUTION`) as
    long as that makes the excess fall; after that the tolerance is raised
    to 2.5 times the excess, so that no corridor within the graph stage's
    error of the best goes unrefined.

    Parameters
    ----------
    surface : Surface
    start, goal : (2,) float
    bounds : (xmin, xmax, ymin, ymax)
    lattice : callable
        ``lattice(resolution)`` returns the lattice :class:`~rmdijkstra.roadmap.Roadmap`
        at that many points per side, weighed at :data:`GLOBAL_QUADRATURE`
        (a planner builds each once and keeps it for later queries). Where a finer resolution
        returns the same roadmap, the lattice is as fine as it gets.
    resolution : int
        Lattice points per side of the first global stage.
    corridor_tolerance : float
        Corridors whose lattice cost is within this fraction of the best are refined too.
    rtol : float
        Relative accuracy the refinement aims for (its error estimate).
    feature_resolution : int, optional
        Points per side of the lattice that resolves the terrain's features
        (:func:`~rmdijkstra.geodesic.scale.terrain_resolution`): corridors must lie a few of its
        spacings apart to be distinct, however fine the lattice searched. By default the searched one's.
    obstacles : Obstacles, optional
        Polygon obstacles (:class:`~rmdijkstra.limits.Obstacles` of kind "polygons"): the curve goes round
        them (:mod:`rmdijkstra.geodesic.polygons`). ``lattice`` must keep out of them already.

    Returns
    -------
    GeodesicSearch, or None if the lattice leaves start and goal disconnected
    """
    searched = _search_stages(
        surface, start, goal, bounds, lattice, resolution, corridor_tolerance, rtol, feature_resolution, obstacles
    )
    if searched is None:
        return None
    stages, tolerance = searched
    best = _best_of(stages)
    # The stage holding the best corridor refines the further corridors that could be shorter, and probes a
    # raster's neighbouring local geodesics (in place).
    left, probed = next(stage for stage in stages if best in stage[0])[4]()
    best = _best_of(stages)
    # A screened curve's length was measured to rank corridors: the one returned is measured to 1e-12.
    while best.screened is not None and not best.screen_remeasured and best.shortest_curve is best.screened.curve:
        holding = next(candidates for candidates, *_ in stages if best in candidates)
        holding[holding.index(best)] = with_screen_remeasured(surface, best)
        best = _best_of(stages)
    certifier = None if _converged(best, rtol) else _certifier(stages, best, rtol, bounds)
    return _found(
        surface, stages, best, certifier is not None or _converged(best, rtol), rtol, tolerance, left, probed, certifier
    )


def _best_of(stages) -> Candidate:
    """The corridor with the shortest measured curve over every stage's (a coarser lattice's may be it)."""
    return min((shortest_candidate(stage[0]) for stage in stages), key=lambda c: c.length)


def _converged(best: Candidate, rtol: float) -> bool:
    """Whether the corridor's full refinement converged to ``rtol``."""
    return best.refined is not None and best.refined.converged and best.refined.error_estimate <= rtol


def _certifier(stages, best: Candidate, rtol: float, bounds) -> Candidate | None:
    """A converged corridor of ``best``'s stage whose estimate bounds ``best``'s error too, or None.

    ``best`` is the shortest curve measured, but its own refinement did not converge. Another corridor's did,
    to ``rtol``, onto a curve within half a lattice spacing of ``best``'s everywhere, so both lie near one local
    geodesic of length ``G``: ``G <= best.length <= its length <= G (1 + estimate)``, and the estimate bounds
    ``best``'s excess over ``G``. (On a bilinear peak sampled 121 x 121, with numpy's default BLAS threads, a
    corridor whose corners did not settle measured 1.2e-15 below a converged one on the same curve, and the
    result had said it did not converge.) The one with the smallest estimate.
    """
    candidates, *_, resolution, _more = next(stage for stage in stages if best in stage[0])
    curve = best.shortest_curve
    if curve is None:
        return None
    probe = np.linspace(0.0, 1.0, _PROBE_POINTS)
    spacing = max(bounds[1] - bounds[0], bounds[3] - bounds[2]) / (resolution - 1)
    shape = curve(probe)
    same = [
        c
        for c in candidates
        if c is not best
        and _converged(c, rtol)
        and c.length == c.refined.length
        and best.length >= c.length * (1.0 - c.refined.error_estimate)
        and np.max(np.abs(c.refined.curve(probe) - shape)) < _SAME_CURVE * spacing
    ]
    return min(same, key=lambda c: c.refined.error_estimate, default=None)


def _search_stages(surface, start, goal, bounds, lattice, resolution, tolerance, rtol, feature_resolution, obstacles):
    """Global stages, on finer lattices or with wider tolerances, until the lattice's error is within the
    tolerance and the best corridor converged (:func:`find_geodesic`): (every stage's result, the tolerance
    used), or None where a lattice leaves start and goal disconnected."""
    previous_excess, retried = np.inf, False
    # Around a raster's no-data: the free pieces refined, for every corridor and lattice of this query.
    pieces: dict = {}
    # Every corridor screened, by its lattice polyline: a stage with a wider tolerance keeps them.
    known: dict[bytes, Candidate] = {}
    stages = []  # every lattice's result: a corridor found on a coarser one may still be the shortest
    roadmap = lattice(resolution)
    boundary = impassable_boundary(surface, bounds, obstacles)
    while True:
        searched = _search_once(
            surface, start, goal, bounds, roadmap, tolerance, rtol, feature_resolution, pieces, boundary, known
        )
        if searched is None:
            return None
        stages.append(searched)
        candidates, _nodes, _edges, resolution, _more = searched
        best = _best_of(stages)
        # The lattice's own error: its best polyline against the best curve.
        excess = min(c.polyline_length for c in candidates) / best.length - 1.0
        converged = _converged(best, rtol)
        if excess * _EXCESS_FACTOR <= tolerance and converged:
            break
        # A finer lattice helps while its error falls with the spacing; once the stencil's few
        # directions dominate it (it hardly falls), only a wider tolerance does.
        improving = excess <= _LATTICE_GAIN * previous_excess
        previous_excess = excess
        # An unconverged refinement gets one finer lattice (a better start), not every one, and none where the
        # terrain's kinks stopped it (a better start crosses them too).
        kinked = best.refined is not None and rough(best.refined)
        wanted = excess * _EXCESS_FACTOR > tolerance or not (retried or kinked)
        finer = (
            lattice(min(refined_resolution(resolution), MAX_RESOLUTION))
            if resolution < MAX_RESOLUTION and improving and wanted
            else roadmap
        )
        if finer is not roadmap:  # (a planner on a raster's cells has that one lattice only)
            retried |= not converged
            roadmap = finer
        elif tolerance < excess * _EXCESS_FACTOR:
            tolerance = excess * _EXCESS_FACTOR
        else:
            break
    return stages, tolerance


def _found(
    surface,
    stages,
    best: Candidate,
    converged: bool,
    rtol: float,
    tolerance: float,
    left: list[dict],
    probed: dict | None = None,
    certifier: Candidate | None = None,
) -> GeodesicSearch:
    """The result of :func:`find_geodesic` for its ``best`` corridor, reported from the lattice it came from;
    ``left``: the corridors that could be shorter left unrefined (:func:`_more_corridors`); ``probed``: the
    neighbours' probing (:func:`~.neighbours.probe_neighbours`); ``certifier``: the converged corridor whose
    estimate bounds ``best``'s (:func:`_certifier`), where its own did not converge. Warns where it did not
    converge."""
    # Report the lattice the best corridor came from.
    candidates, nodes, edges, resolution, _more = next(stage for stage in stages if best in stage[0])
    refined = best.refined
    curve = best.shortest_curve
    check_rise(surface, best.polyline if curve is None else curve)  # a gradient at odds with its height on the path
    # The full refinement's estimate bounds its curve's error in this corridor; the corridor's other
    # curves measured no longer are no further from its geodesic.
    if certifier is not None:
        assert certifier.refined is not None  # a certifier converged (_certifier)
        reason, estimate = "", certifier.refined.error_estimate
    elif converged or refined is not None:
        assert refined is not None  # converged means fully refined (_converged)
        reason, estimate = refined.reason, refined.error_estimate
    else:
        reason, estimate = best.failure or "the corridor was never refined", np.inf
    # A corridor whose search round no-data failed may hold a shorter geodesic than the best, if its lattice
    # path is within what the lattice's own error (2.5 times its excess) allows (on a bicubic plane round two
    # blocks one did, 1.4 % shorter, while the best was claimed converged): then the corridor is not known
    # to be the right one.
    failed = (IMPASSABLE_REASON, *IMPASSABLE_FAILURES)
    excess = min(c.polyline_length for c in candidates) / best.length - 1.0
    within = best.length * (1.0 + _EXCESS_FACTOR * max(excess, 0.0))
    unrefined = [c for c in candidates if c.failure in failed and c.polyline_length <= within]
    if converged and unrefined:
        converged = False
        reason = (
            f"a corridor whose lattice path is {unrefined[0].polyline_length / best.length - 1.0:.2%} longer "
            f"than the result could not be refined ({unrefined[0].failure}), and may hold a shorter geodesic"
        )
    if left:  # corridors the lattice's error cannot exclude, past the cap: not refined
        unrefined_text = (
            f"{len(left)}{'+' if len(left) == LISTED_UNREFINED else ''} more corridor(s) whose lattice cost is within "
            f"the lattice's error of the result were not refined ({len(candidates)} were tried), and may hold a "
            f"shorter geodesic: the cheapest passes ({left[0]['via'][0]:.6g}, {left[0]['via'][1]:.6g}) at lattice "
            f"cost {left[0]['graph_cost']:.6g} (diagnostics['unrefined_corridors'])"
        )
        reason = unrefined_text if converged else f"{reason}; {unrefined_text}"
        converged = False
    if probed is not None and probed["rounds"] and not probed["settled"]:
        neighbours_text = (
            f"neighbouring local geodesics a cell or so to the side kept measuring shorter ({probed['shorter']} in "
            f"{probed['rounds']} rounds of probing), and a shorter one may lie further on (diagnostics['neighbours'])"
        )
        reason = neighbours_text if converged else f"{reason}; {neighbours_text}"
        converged = False
    factor = 1.0 + _EXCESS_FACTOR * lattice_excess(candidates)
    described = [_described(c, factor) for c in candidates]
    found = GeodesicSearch(
        length=best.length,
        curve=curve,
        polyline=best.polyline if curve is None else None,
        error_estimate=estimate,
        converged=converged,
        reason="" if converged else reason,
        refined=refined,
        nodes=nodes,
        corridor=best.path,
        corridor_cost=best.cost,
        corridor_length=best.polyline_length,
        candidates=described,
        unrefined=[_unrefined(c, factor, best.length) for c in left],
        neighbours=probed,
        edges=edges,
        resolution=resolution,
        tolerance=tolerance,
        certified_by=None if certifier is None else candidates.index(certifier),
    )
    if not converged:
        warn_unconverged("geodesic refinement", rtol, found.reason, found.error_estimate)
    return found


def warn_unconverged(what: str, rtol: float, reason: str, error_estimate: float) -> None:
    """Say that ``what`` (a geodesic's refinement) did not reach ``rtol``, why, and its estimate if it has one."""
    estimate = f"error estimate {error_estimate:.2e}" if np.isfinite(error_estimate) else "no error estimate"
    # Said through _held_warnings: the planner holds a free geodesic's back, per query, until it is the answer.
    held_warn(
        f"{what} did not reach rtol={rtol:g}: {reason}; {estimate}; the length is that of the returned path, measured",
        RMDijkstraWarning,
    )


def _unrefined(corridor: dict, factor: float, length: float) -> dict:
    """An unrefined corridor's entry in ``unrefined`` (:class:`GeodesicSearch`) from :meth:`CorridorFinder.left`'s
    (``via``, ``graph_cost``): with its ``lower_bound_estimate`` (:func:`could_be_shorter`) and ``why``."""
    cost = corridor["graph_cost"]
    estimate = cost / factor
    why = (
        f"its lattice cost {cost:.10g} over 1 + {factor - 1.0:.3g} (2.5 times the best corridor's lattice excess, "
        f"an estimate of the lattice's error, not a bound) is {estimate:.10g}, below the result's {length:.10g}"
    )
    return {**corridor, "lower_bound_estimate": estimate, "why": why}


def _described(candidate: Candidate, factor: float) -> dict:
    """A corridor's entry in ``candidates`` (:class:`GeodesicSearch`); ``factor`` is ``1 + 2.5 x`` the lattice's
    excess seen."""
    refined = candidate.refined
    return {
        "graph_cost": candidate.cost,
        "polyline_length": candidate.polyline_length,
        "length": candidate.length,
        "refined": "fully" if refined is not None else ("screened" if candidate.screened is not None else "no"),
        "converged": bool(refined is not None and refined.converged),
        "error_estimate": refined.error_estimate if refined is not None else np.inf,
        "lower_bound_estimate": candidate.cost / factor,
        "started_from": "a neighbour of the best curve" if candidate.neighbour else "its lattice path",
    }
