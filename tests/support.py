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
