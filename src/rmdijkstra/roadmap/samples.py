"""Sample points in the plane: the nodes of a sampled roadmap."""

from __future__ import annotations

import numbers

import numpy as np

from ..errors import InvalidTypeError, InvalidValueError

__all__ = ["SAMPLERS", "as_rng", "draw_samples", "uniform_samples"]

#: Ways to draw sample points: independent uniform (the paper's), or scrambled
#: low-discrepancy sequences from scipy.stats.qmc, which cover the region more
#: evenly for the same count.
SAMPLERS = ("uniform", "halton", "sobol")


def as_rng(rng) -> np.random.Generator:
    """``rng`` as a :class:`numpy.random.Generator` (from a Generator, an int seed, a SeedSequence or None)."""
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or isinstance(rng, np.random.SeedSequence):
        return np.random.default_rng(rng)
    if isinstance(rng, numbers.Integral) and not isinstance(rng, bool):
        if rng < 0:
            raise InvalidValueError(f"rng seed must be >= 0, got {rng}")
        return np.random.default_rng(int(rng))
    raise InvalidTypeError(f"rng must be a numpy Generator, an int seed or None, got {type(rng).__name__}")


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

    if sampler == "halton":
        unit = qmc.Halton(d=2, scramble=True, seed=rng).random(n)
    else:
        # Sobol's balance needs a power of 2: draw the next one and keep the first n
        # points, the same points random(n) gives, without its warning (and
        # without catch_warnings, which would change process-wide state).
        unit = qmc.Sobol(d=2, scramble=True, seed=rng).random_base2(int(np.ceil(np.log2(n))))[:n]
    xmin, xmax, ymin, ymax = bounds
    return qmc.scale(unit, (xmin, ymin), (xmax, ymax))
