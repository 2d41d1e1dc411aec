"""Sample points in the plane and the graph's node array (start, samples, goal)."""

from __future__ import annotations

import numbers
import warnings

import numpy as np

__all__ = ["SAMPLERS", "as_rng", "draw_samples", "uniform_samples", "with_endpoints", "START", "goal_index"]

#: Ways to draw sample points: independent uniform (the paper's), or scrambled
#: low-discrepancy sequences from scipy.stats.qmc, which cover the region more
#: evenly for the same count.
SAMPLERS = ("uniform", "halton", "sobol")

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


def draw_samples(bounds, n: int, rng: np.random.Generator, sampler: str = "uniform") -> np.ndarray:
    """``n`` points in ``bounds`` from one of :data:`SAMPLERS`.

    Parameters
    ----------
    bounds : (xmin, xmax, ymin, ymax)
    n : int
    rng : numpy.random.Generator
        Seeds the scrambling of the low-discrepancy sequences too.
    sampler : {"uniform", "halton", "sobol"}

    Returns
    -------
    points : (n, 2) float
    """
    if sampler == "uniform" or n == 0:
        return uniform_samples(bounds, n, rng)
    from scipy.stats import qmc

    engine = qmc.Halton(d=2, scramble=True, seed=rng) if sampler == "halton" else qmc.Sobol(d=2, scramble=True, seed=rng)
    with warnings.catch_warnings():
        # Sobol's balance needs n a power of 2; any n is still a valid, even cover.
        warnings.filterwarnings("ignore", message="The balance properties", category=UserWarning)
        unit = engine.random(n)
    xmin, xmax, ymin, ymax = bounds
    return qmc.scale(unit, (xmin, ymin), (xmax, ymax))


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
