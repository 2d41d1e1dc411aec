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


def hilly_raster(n: int, extent: float = 5000.0, seed: int = 0):
    """An n x n raster over ``extent`` metres: thirty Gaussian hills and a ripple of 2 m (the benchmarks' terrain,
    benchmarks/bench_dem.py)."""
    import rmdijkstra

    x = np.linspace(0.0, extent, n)
    X, Y = np.meshgrid(x, x)
    rng = np.random.default_rng(seed)
    z = np.zeros_like(X)
    for _ in range(30):
        cx, cy = rng.uniform(0, extent, 2)
        sigma, height = rng.uniform(200, 800), rng.uniform(-80, 150)
        z += height * np.exp(-((X - cx) ** 2 + (Y - cy) ** 2) / (2 * sigma**2))
    z += 2.0 * np.sin(2 * np.pi * X / 97.0) * np.sin(2 * np.pi * Y / 61.0)
    return rmdijkstra.RasterSurface(z, x=x, y=x)


def hilly_ends(dem, extent: float = 5000.0) -> tuple:
    """The start and goal of the hilly-raster cases: the raster's nodes nearest 5 % and (95 %, 90 %) of the way."""

    def nearest(values, value):
        return float(values[np.abs(values - value).argmin()])

    return tuple((nearest(dem.x, fx * extent), nearest(dem.y, fy * extent)) for fx, fy in ((0.05, 0.05), (0.95, 0.9)))


def scattered_obstacles(ends, count: int = 100, extent: float = 5000.0, seed: int = 0) -> list:
    """``count`` discs and squares of 30-120 m, each at least three sizes from the ends."""
    from shapely.geometry import Point, box

    rng = np.random.default_rng(seed)
    shapes = []
    while len(shapes) < count:
        cx, cy = rng.uniform(0, extent, 2)
        size = rng.uniform(30, 120)
        if min(np.hypot(cx - e[0], cy - e[1]) for e in ends) < 3 * size:
            continue
        shapes.append(
            Point(cx, cy).buffer(size) if rng.random() < 0.5 else box(cx - size, cy - size, cx + size, cy + size)
        )
    return shapes
