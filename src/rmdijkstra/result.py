"""The result of a planning run."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["PlanResult"]


@dataclass(frozen=True, eq=False)
class PlanResult:
    """A planned path on a surface.

    Attributes
    ----------
    method : str
        One of :data:`rmdijkstra.METHODS`.
    vertices : (m, 2) float
        The path as a plane polyline, from start to goal; for ``geodesic``,
        257 samples of the smooth curve (``smooth_curve``).
    length : float
        Surface length of the path, integrated accurately and independently
        of the search: of the polyline by adaptive composite Gauss-Legendre,
        or for ``geodesic`` of the smooth curve itself by adaptive
        Clenshaw-Curtis (the polyline through its samples is a few 1e-5 longer).
    graph_cost : float
        What the graph search minimised: the sum of the path's edge weights
        (quadrature lengths for the rm-* methods, 3-D chords for the
        baselines, the global stage's corridor cost for ``geodesic``).
    curve : (M, 3) float
        The lift of the polyline, ``(x, y, z(x, y))`` sampled densely along
        every segment: the piecewise smooth surface curve it stands for.
    points : (n, 2) float
        The sample points (without start and goal); for lattices and
        ``geodesic``, the lattice's grid points.
    nodes : (n + 2, 2) float
        The graph's nodes: start (row 0), the samples, goal (last row).
    path_nodes : (m,) int
        Ids in ``nodes`` of the path's vertices; for ``geodesic``, of the
        lattice corridor the geodesic was refined from.
    start, goal : (2,) float
        The end points as given.
    bounds : tuple of 4 float or None
        ``(xmin, xmax, ymin, ymax)`` of the workspace.
    params : dict
        The method's parameters as used (quadrature order, k, graph, edge counts...).
    timings : dict
        Seconds spent per stage (``"samples"``, ``"graph"``, ``"search"``,
        ``"length"``) and in all (``"total"``).
    seed : int or None
        The integer seed, when ``rng`` was one.
    error_estimate : float or None
        ``method="geodesic"``: estimated absolute error of ``length`` as the
        length of the true geodesic (from the lengths at successive degrees).
    smooth_curve : ChebyshevCurve or None
        ``method="geodesic"``: the returned smooth plane curve c(t), t in [0, 1];
        ``vertices`` samples it and ``length`` is its surface length.
    surface : Surface
        The surface planned on (for plotting).
    """

    method: str
    vertices: np.ndarray
    length: float
    graph_cost: float
    curve: np.ndarray
    points: np.ndarray
    nodes: np.ndarray
    path_nodes: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    bounds: tuple[float, float, float, float] | None
    params: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    seed: int | None = None
    error_estimate: float | None = None
    smooth_curve: Any = field(default=None, repr=False)
    surface: Any = field(default=None, repr=False)

    @property
    def samples(self) -> int:
        """Number of sample points (without start and goal)."""
        return len(self.points)

    @property
    def plane_length(self) -> float:
        """Euclidean length of the polyline in the plane."""
        return float(np.linalg.norm(np.diff(self.vertices, axis=0), axis=1).sum())

    def __repr__(self) -> str:
        return (
            f"PlanResult(method={self.method!r}, length={self.length:.6f}, "
            f"graph_cost={self.graph_cost:.6f}, vertices={len(self.vertices)}, "
            f"samples={self.samples}, time={self.timings.get('total', float('nan')):.3f} s)"
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict: numbers and lists only (no samples or curve)."""
        return {
            "method": self.method,
            "length": self.length,
            "graph_cost": self.graph_cost,
            "plane_length": self.plane_length,
            "samples": self.samples,
            "seed": self.seed,
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "bounds": list(self.bounds) if self.bounds is not None else None,
            "vertices": self.vertices.tolist(),
            "params": dict(self.params),
            "timings": dict(self.timings),
            "time_s": self.timings.get("total"),
            "error_estimate": self.error_estimate,
        }

    def plot(self, **kwargs):
        """Draw the paper's figure for this run; see :func:`rmdijkstra.plotting.plot_result`."""
        from .plotting import plot_result

        return plot_result(self, **kwargs)
