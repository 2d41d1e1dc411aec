"""Sample points in the plane and the graph's node array (start, samples, goal)."""

from __future__ import annotations

import numbers

import numpy as np

__all__ = ["as_rng", "uniform_samples", "with_endpoints", "START", "goal_index"]

#: Node id of the start in every node array built by :func:`with_endpoints`.
START = 0


def as_rng(rng) -> np.random.Generator:
    """``rng`` as a :class:`numpy.random.Generator` (from a Generator, an int seed, a SeedSequence or None)."""
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or isinstance(rng, np.random.SeedSequence):
        return np.random.default_rng(rng)
    if isinstance(rng, numbers.Integral) and not isinstance(rng, bool):
        if rng < 0:
            raise ValueError(f"rng seed must be >= 0, got {rng}")
        return np.random.default_rng(int(rng))
    raise TypeError(f"rng must be a numpy Generator, an int seed or None, got {type(rng).__name__}")


def uniform_samples(bounds, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points drawn uniformly in ``bounds``, as in the paper.

    Parameters
    ----------
    bounds : (xmin, xmax, ymin, ymax)
        The rectangle to sample.
    n : int
        Number of points.
    rng : numpy.random.Generator
        Source of randomness.

    Returns
    -------
    points : (n, 2) float
    """
    xmin, xmax, ymin, ymax = bounds
    return rng.uniform((xmin, ymin), (xmax, ymax), size=(n, 2))


def goal_index(nodes: np.ndarray) -> int:
    """Node id of the goal in a node array built by :func:`with_endpoints` (the last row)."""
    return len(nodes) - 1


def with_endpoints(start: np.ndarray, points: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The graph's nodes: the start, then the sample points, then the goal.

    Parameters
    ----------
    start, goal : (2,) float
    points : (n, 2) float

    Returns
    -------
    nodes : (n + 2, 2) float
        Row :data:`START` (0) is the start and the last row the goal.
    """
    return np.vstack([start[None, :], points, goal[None, :]])
