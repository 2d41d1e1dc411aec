"""Points along many straight segments at once, in pieces that fit in memory.

Obstacle rules and slope limits are both checked at points along each
segment, no further apart than a step; this lays those points out, one flat
array for every segment of a chunk, without a Python loop over segments.
"""

from __future__ import annotations

import itertools

import numpy as np

__all__ = ["pieces_per_segment", "chunks", "points_along"]

# Points per chunk, about: 2^20 points of (x, y) and a few values each stay within tens of MiB.
CHUNK_POINTS = 1 << 20


def pieces_per_segment(a: np.ndarray, b: np.ndarray, step: float, least: int = 1) -> np.ndarray:
    """(E,) int: how many equal pieces each segment ``a[e] -> b[e]`` is cut into, none longer than ``step``."""
    length = np.hypot(*(b - a).T)
    return np.maximum(np.ceil(length / step), least).astype(np.intp)


def chunks(pieces: np.ndarray, limit: int | None = None) -> list[slice]:
    """Consecutive runs of segments whose ``pieces + 1`` points add up to about ``limit`` (default
    :data:`CHUNK_POINTS`) each, at least one segment a run."""
    limit = CHUNK_POINTS if limit is None else limit
    count = len(pieces)
    ends = np.cumsum(pieces + 1)
    inner: np.ndarray | list[int]  # the cuts between the ends, none without segments
    inner = np.searchsorted(ends, np.arange(limit, ends[-1] if count else 0, limit)) + 1 if count else []
    cuts = np.unique(np.r_[0, inner, count].clip(0, count))
    return [slice(int(lo), int(hi)) for lo, hi in itertools.pairwise(cuts) if hi > lo]


def points_along(a: np.ndarray, b: np.ndarray, pieces: np.ndarray):
    """The ends of every piece of every segment, flattened.

    Parameters
    ----------
    a, b : (E, 2) float
    pieces : (E,) int
        Pieces per segment (at least 1).

    Returns
    -------
    owner : (P,) int
        The segment of each point, P = sum(pieces + 1); a segment's points are consecutive.
    t : (P,) float
        Where on its segment each point lies, 0 to 1.
    points : (P, 2) float
    """
    counts = pieces + 1
    owner = np.repeat(np.arange(len(a)), counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    t = (np.arange(len(owner)) - first) / np.repeat(pieces, counts)
    points = a[owner] + t[:, None] * (b[owner] - a[owner])
    return owner, t, points
