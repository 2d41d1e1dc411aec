"""The paper's simulation scenarios (Section IV), by name."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import choice
from ..methods import draws_samples
from ..planner import Planner, plan
from ..surfaces.gaussian import GaussianPeaks

__all__ = ["Scenario", "SCENARIOS", "scenario"]


@dataclass(frozen=True, eq=False)
class Scenario:
    """A planning problem from the paper.

    Attributes
    ----------
    name : str
    surface : GaussianPeaks
    expression : str
        The same surface as an expression (for the CLI's ``--surface``).
    bounds : (xmin, xmax, ymin, ymax)
        The workspace, [-1, 11] x [-1, 11] in every scenario.
    start, goal : (2,) float
        (0, 0) and (10, 10).
    samples : int
        The paper's random sample count.
    paper_lengths : dict
        The lengths the paper reports for ``rm-dijkstra``, ``dijkstra`` and ``astar``.
    """

    name: str
    surface: GaussianPeaks = field(repr=False)
    expression: str
    bounds: tuple[float, float, float, float]
    start: np.ndarray
    goal: np.ndarray
    samples: int
    paper_lengths: dict[str, float]

    def _keywords(self, method: str, kwargs: dict) -> dict:
        kwargs = dict(kwargs)
        kwargs.setdefault("bounds", self.bounds)
        # The paper's sample count, unless the nodes come from elsewhere (points, a lattice).
        if "points" not in kwargs and draws_samples(method, kwargs.get("graph")):
            kwargs.setdefault("samples", self.samples)
        return kwargs

    def plan(self, method: str = "rm-dijkstra", *, start=None, goal=None, **kwargs: Any):
        """Run :func:`rmdijkstra.plan` on this scenario: its bounds, start, goal and samples unless given."""
        start = self.start if start is None else start
        goal = self.goal if goal is None else goal
        return plan(self.surface, start, goal, method=method, **self._keywords(method, kwargs))

    def planner(self, method: str = "rm-dijkstra", **kwargs: Any):
        """A :class:`rmdijkstra.Planner` on this scenario's surface, bounds and sample count."""
        return Planner(self.surface, method=method, **self._keywords(method, kwargs))


def _peaks(terms):
    """GaussianPeaks and its expression from (A, x0, y0, 2 sigma^2) terms as the paper writes them."""
    amplitudes = [a for a, _, _, _ in terms]
    centers = [(x0, y0) for _, x0, y0, _ in terms]
    sigmas = [np.sqrt(s / 2.0) for _, _, _, s in terms]
    expression = " + ".join(f"{a:g}*exp(-((x-{x0:g})**2+(y-{y0:g})**2)/{s:g})" for a, x0, y0, s in terms)
    return GaussianPeaks(amplitudes, centers, sigmas), expression


_WORKSPACE = (-1.0, 11.0, -1.0, 11.0)

# name: (terms (A, x0, y0, 2 sigma^2), samples, paper lengths RM-Dijkstra / Dijkstra / A*)
_PAPER = {
    "one-peak": ([(6, 5, 6, 5)], 500, (15.177493, 15.870241, 15.766383)),
    "three-peaks": ([(8, 3, 2, 2), (9, 7, 3, 2), (8, 6, 8, 2)], 700, (15.431429, 16.145669, 16.087650)),
    "four-peaks": (
        [(5, 3, 2, 2), (5, 7, 3, 2), (5, 3, 7, 2), (5, 7, 7, 2)],
        700,
        (15.439869, 16.941380, 17.027652),
    ),
}

#: Names of the paper's scenarios.
SCENARIOS = tuple(_PAPER)


def scenario(name: str) -> Scenario:
    """The paper's scenario ``name``: one of :data:`SCENARIOS`.

    Examples
    --------
    >>> s = scenario("one-peak")
    >>> s.bounds, s.samples
    ((-1.0, 11.0, -1.0, 11.0), 500)
    """
    choice(name, "scenario", SCENARIOS)
    terms, samples, lengths = _PAPER[name]
    surface, expression = _peaks(terms)
    return Scenario(
        name=name,
        surface=surface,
        expression=expression,
        bounds=_WORKSPACE,
        start=np.array([0.0, 0.0]),
        goal=np.array([10.0, 10.0]),
        samples=samples,
        paper_lengths=dict(zip(("rm-dijkstra", "dijkstra", "astar"), lengths)),
    )
