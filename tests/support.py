"""Surfaces with known properties, shared by the tests."""

import numpy as np


class TiltedPlane:
    """z = a x + b y: every straight segment is a geodesic, of known length."""

    def __init__(self, a, b):
        self.a, self.b = a, b

    def height(self, x, y):
        return self.a * np.asarray(x, float) + self.b * np.asarray(y, float)

    def gradient(self, x, y):
        shape = np.broadcast(x, y).shape
        return np.full(shape, float(self.a)), np.full(shape, float(self.b))


class DuckPeak:
    """The paper's one-peak surface as a plain class, not one of the package's."""

    def height(self, x, y):
        return 6.0 * np.exp(-((x - 5.0) ** 2 + (y - 6.0) ** 2) / 5.0)

    def gradient(self, x, y):
        z = self.height(x, y)
        return -0.4 * (x - 5.0) * z, -0.4 * (y - 6.0) * z


def tilted_length(a, b, p, q):
    """Exact surface length of the segment p -> q on z = a x + b y."""
    d = np.subtract(q, p, dtype=float)
    return float(np.sqrt(d @ d + (a * d[0] + b * d[1]) ** 2))


def depth_inside(obstacles, vertices) -> float:
    """How far the polyline ``vertices`` (m, 2) goes into the obstacles' interior (anything ``obstacles=`` takes),
    probed at a quarter, half and three quarters of each piece of it inside: 0 where it keeps out."""
    import shapely

    from rmdijkstra.limits import as_obstacles

    union = as_obstacles(obstacles).geometry
    lines = shapely.linestrings(np.stack([vertices[:-1], vertices[1:]], axis=1))
    pieces = shapely.get_parts(shapely.intersection(lines, union))
    pieces = pieces[shapely.length(pieces) > 0]
    if not len(pieces):
        return 0.0
    probes = shapely.line_interpolate_point(
        np.repeat(pieces, 3), np.tile([0.25, 0.5, 0.75], len(pieces)), normalized=True
    )
    return float(shapely.distance(probes, union.boundary).max())
