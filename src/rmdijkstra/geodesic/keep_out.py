"""Keeping a polished polyline out of polygon obstacles (the switchback geodesic's polish).

The polish (:mod:`rmdijkstra.geodesic.switchbacks`) moves a polyline's
vertices to the least F-length, unconstrained: near an obstacle it cuts
through. Where the path passes within a spacing of a polygon, or the
unconstrained polish cut into one, the obstacles become active where the
path touches them, from the cut polyline (which keeps out):

1. a penalty ``mu * depth^2`` on every vertex, and points along every
   segment, inside an obstacle (``depth`` its distance to the boundary),
   ``mu`` raised by :data:`PENALTY_STEP` from :data:`FIRST_PENALTY` to
   :data:`LAST_PENALTY` (relative to the spacing), each polish starting
   from the last: the vertices settle on the boundary, to about ``1 / mu``
   of the spacing;
2. a vertex still inside is moved to the boundary and :data:`OUTSIDE_BY` of
   the workspace beyond it;
3. a segment that still cuts into an obstacle (its two ends outside, the
   corners of the boundary between them cut off) is replaced by the taut
   chain round those corners: the convex hull of its ends and the corners,
   on their side. Round a convex polygon that is the exact shortest way.

Whatever still enters an obstacle after that is the caller's to hold back.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize
from scipy.spatial import ConvexHull, QhullError

__all__ = [
    "passes_within",
    "penetration",
    "penalised",
    "pushed_out",
    "round_corners",
    "FIRST_PENALTY",
    "LAST_PENALTY",
    "PENALTY_STEP",
    "PENALTY_ITERATIONS",
    "SEGMENT_POINTS",
    "OUTSIDE_BY",
]

#: The penalty's weights, times the F-length's per unit of depth squared, over the spacing: from this ...
FIRST_PENALTY = 1e2
#: ... to this (a vertex then lies within about 1e-9 of the spacing of the boundary) ...
LAST_PENALTY = 1e8
#: ... raised this much at a time.
PENALTY_STEP = 1e3
#: L-BFGS-B's iterations at each weight (more took twice the time, and came no nearer: round a box on a plane
#: 1.3e-4 over the closed form after 2000 each, 1.2e-5 after 300).
PENALTY_ITERATIONS = 300
#: The penalty is taken at this many points along each segment, its start included (its end is the next one's).
SEGMENT_POINTS = 8
#: A vertex moved out of an obstacle lies this fraction of the workspace outside it.
OUTSIDE_BY = 1e-9


def passes_within(geometry, vertices: np.ndarray, distance: float) -> bool:
    """Whether the polyline ``vertices`` (m, 2) passes within ``distance`` of the obstacles' ``geometry``."""
    import shapely

    return bool(shapely.dwithin(shapely.linestrings(vertices), geometry, distance))


def penetration(geometry, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """How deep ``points`` (N, 2) lie inside the obstacles' ``geometry`` (N,), and the way out of each, to the
    nearest point of the boundary (N, 2); zero outside."""
    import shapely

    depth, out = np.zeros(len(points)), np.zeros_like(points)
    inside = shapely.contains_xy(geometry, points[:, 0], points[:, 1])
    if inside.any():
        lines = shapely.shortest_line(shapely.points(points[inside]), geometry.boundary)
        nearest = shapely.get_coordinates(lines).reshape(-1, 2, 2)[:, 1]
        out[inside] = nearest - points[inside]
        depth[inside] = np.hypot(*out[inside].T)
    return depth, out


def penalised(
    objective, at: np.ndarray, ends: np.ndarray, box: list, geometry, spacing: float, options: dict
) -> np.ndarray:
    """The inner vertices ``at`` (2n,) of a polyline from ``ends[0]`` to ``ends[1]`` ((2, 2)) polished on
    ``objective(flat) -> (value, gradient)`` plus the penalty on its points inside ``geometry`` (its vertices
    and :data:`SEGMENT_POINTS` along each segment: a segment may span an obstacle from one side to the
    other), the weight raised in steps (L-BFGS-B in ``box``, with ``options``, :data:`PENALTY_ITERATIONS`
    at each weight)."""
    import shapely

    t = (np.arange(SEGMENT_POINTS + 1) / SEGMENT_POINTS)[:-1]  # each segment's points from its start on
    shapely.prepare(geometry)  # (in place, a cache: the polish tests thousands of points against it)

    def penalty(flat, mu):
        vertices = np.vstack([ends[:1], flat.reshape(-1, 2), ends[1:]])
        a, d = vertices[:-1], np.diff(vertices, axis=0)
        points = (a[:, None, :] + t[None, :, None] * d[:, None, :]).reshape(-1, 2)
        depth, out = penetration(geometry, points)
        # d(depth^2)/d(point) is -2 out (the nearest boundary point moves along the boundary only), shared
        # by the segment's two vertices as the point is between them.
        pull = (-2.0 * mu * out).reshape(len(a), len(t), 2)
        gradient = np.zeros_like(vertices)
        gradient[:-1] += np.einsum("k,ekc->ec", 1.0 - t, pull)
        gradient[1:] += np.einsum("k,ekc->ec", t, pull)
        return mu * float(depth @ depth) / len(t), gradient[1:-1].ravel() / len(t)

    weight = FIRST_PENALTY
    while weight <= LAST_PENALTY:

        def penalised_objective(flat, mu=weight / spacing):
            value, gradient = objective(flat)
            extra, pushed = penalty(flat, mu)
            return value + extra, gradient + pushed

        at = minimize(
            penalised_objective,
            at,
            jac=True,
            method="L-BFGS-B",
            bounds=box,
            options=dict(options, maxiter=PENALTY_ITERATIONS),
        ).x
        weight *= PENALTY_STEP
    return at


def pushed_out(geometry, vertices: np.ndarray, workspace: float) -> np.ndarray:
    """``vertices`` (m, 2) with those inside ``geometry`` moved to the boundary and :data:`OUTSIDE_BY` of the
    ``workspace`` beyond it."""
    depth, out = penetration(geometry, vertices)
    inside = depth > 0.0
    if not inside.any():
        return vertices
    moved = vertices.copy()
    moved[inside] += out[inside] * (1.0 + OUTSIDE_BY * workspace / depth[inside])[:, None]
    return moved


def round_corners(vertices: np.ndarray, blocked: np.ndarray, geometry) -> np.ndarray:
    """``vertices`` (m, 2) with each segment flagged in ``blocked`` (m - 1,) replaced by the taut chain round
    the obstacles' corners it cuts off: the convex hull of its two ends and those corners, on their side.

    A loop over the few segments that cut into an obstacle, each a small geometric construction.
    """
    import shapely

    pieces = [vertices[:1]]
    parts = shapely.get_parts(geometry)
    tree = shapely.STRtree(parts)
    for e in range(len(vertices) - 1):
        a, b = vertices[e], vertices[e + 1]
        if blocked[e]:
            chain = _taut_chain(a, b, parts[tree.query(shapely.linestrings([a, b]), predicate="intersects")])
            if chain is not None:
                pieces.append(chain)
        pieces.append(b[None])
    return np.vstack(pieces)


def _taut_chain(a: np.ndarray, b: np.ndarray, parts) -> np.ndarray | None:
    """The corners of ``parts`` cut off by the segment ``a -> b``, as the taut chain from a to b round them
    ((k, 2), a and b left out), or None where it cuts none off."""
    corners = (
        np.vstack([np.asarray(ring.coords)[:-1] for part in parts for ring in [part.exterior, *part.interiors]])
        if len(parts)
        else np.empty((0, 2))
    )
    d = b - a
    side = d[0] * (corners[:, 1] - a[1]) - d[1] * (corners[:, 0] - a[0])
    along = ((corners - a) @ d) / float(d @ d)
    between = (along > 0.0) & (along < 1.0)
    # The corners the segment cuts off lie between its ends, on the side of the obstacle's smaller cap.
    left, right = between & (side > 0.0), between & (side < 0.0)
    if not left.any() and not right.any():
        return None
    cut = left if _cap_depth(a, b, corners, left) <= _cap_depth(a, b, corners, right) else right
    points = np.vstack([a, b, corners[cut]])
    try:
        hull = ConvexHull(points)
    except QhullError:  # the corners lie on the segment's line: nothing to go round
        return None
    ring = list(hull.vertices)  # anticlockwise; 0 is a, 1 is b
    if 0 not in ring or 1 not in ring:
        return None
    start = ring.index(0)
    ring = ring[start:] + ring[:start]
    end = ring.index(1)
    # The two ways round the hull from a to b: the one through the corners (not the segment itself).
    forward, backward = ring[1:end], ring[end + 1 :][::-1]
    chain = forward if len(forward) >= len(backward) else backward
    return points[chain] if chain else None


def _cap_depth(a, b, corners, which) -> float:
    """How far the corners on one side of the segment reach from its line (the cap it cuts off there is the
    shallower side's), inf where there are none."""
    if not which.any():
        return np.inf
    d = b - a
    return float(np.abs(d[0] * (corners[which, 1] - a[1]) - d[1] * (corners[which, 0] - a[0])).max())
