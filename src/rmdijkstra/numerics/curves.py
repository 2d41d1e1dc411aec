"""Plane curves c(t), t in [0, 1], that a geodesic result returns: spectral elements and polylines.

A :class:`SpectralCurve` is piecewise polynomial: the parameter interval is
cut at ``breaks`` into K elements, and on each the curve is the degree-p
polynomial through its values at the element's p + 1 Chebyshev-Lobatto
points. Neighbouring elements share their end node, so the curve is
continuous. On analytic terrain one element converges geometrically in p;
where the geodesic has kinks in its derivatives (where it meets the bounds,
crosses a cliff, or turns sharply on a crest) elements are split there, and
the convergence stays geometric in the number of unknowns.

The curves know no surface: their rules are :mod:`rmdijkstra.numerics.quadrature`'s.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import InvalidValueError
from .quadrature import (
    chebyshev_coefficients,
    chebyshev_points,
    chebyshev_series,
    chebyshev_values,
    clenshaw_curtis,
    spectral_matrices,
)

__all__ = ["SpectralCurve", "PolylineCurve", "curve_parameter", "element_points"]

# sin(theta) below this: the point is an end of an element.
_AT_END = 1e-12


def curve_parameter(t) -> np.ndarray:
    """``t`` as a float array of curve parameters in [0, 1], or an error naming the value outside."""
    try:
        t = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise InvalidValueError(f"t must be a number or an array of numbers in [0, 1], got {t!r:.60}") from None
    bad = ~((t >= 0.0) & (t <= 1.0))  # NaN fails both
    if bad.any():
        raise InvalidValueError(f"t must lie in [0, 1] (0 is the start, 1 the goal), got {float(t[bad].flat[0])!r}")
    return t


@dataclass(frozen=True, eq=False)
class SpectralCurve:
    """A continuous, piecewise polynomial plane curve c(t), t in [0, 1].

    Attributes
    ----------
    breaks : (K + 1,) float
        Element boundaries in t, from 0 to 1, increasing.
    nodes : (K p + 1, 2) float
        The curve at each element's p + 1 Chebyshev-Lobatto points, element
        after element; an element's last node is the next one's first.
    degree : int
        p, the polynomial degree on every element.
    pins : (K + 1, 2) float, optional
        Where a break is held on a line of a piecewise smooth surface
        (:mod:`rmdijkstra.geodesic.creases`): the x (column 0) or y (column 1)
        its node keeps, NaN where it is free. The nodes are set exactly on them.
    """

    breaks: np.ndarray
    nodes: np.ndarray
    degree: int
    pins: np.ndarray | None = None

    def __post_init__(self):
        if self.pins is None:
            return
        # Placed exactly: rounding (a polynomial evaluated at its break, coordinates shifted and back) moves a
        # node by ulps, and an ulp across a line puts an element's end on the far side of a crease.
        nodes = self.nodes.copy()
        rows, axes = np.nonzero(np.isfinite(self.pins))
        nodes[rows * self.degree, axes] = self.pins[rows, axes]
        object.__setattr__(self, "nodes", nodes)

    @property
    def pinned(self) -> np.ndarray:
        """(K + 1, 2) bool: the coordinates held at each break (none without ``pins``)."""
        return np.zeros((len(self.breaks), 2), bool) if self.pins is None else np.isfinite(self.pins)

    def moved(self, nodes: np.ndarray, breaks: np.ndarray | None = None) -> SpectralCurve:
        """The same elements, degree and pins with new ``nodes`` (and ``breaks``, where given)."""
        return SpectralCurve(self.breaks if breaks is None else breaks, nodes, self.degree, self.pins)

    @classmethod
    def single(cls, nodes: np.ndarray) -> SpectralCurve:
        """One element through ``nodes``, (p + 1, 2) values at :func:`chebyshev_points` (p)."""
        nodes = np.asarray(nodes, dtype=float)
        return cls(np.array([0.0, 1.0]), nodes, len(nodes) - 1)

    @classmethod
    def through(cls, vertices: np.ndarray, arc: np.ndarray, breaks: np.ndarray, p: int) -> SpectralCurve:
        """A first curve along a polyline, ``t`` proportional to the given cumulative ``arc`` (m,) at the vertices."""
        t = element_points(breaks, p)
        s = t * arc[-1]
        return cls(
            np.asarray(breaks, float),
            np.column_stack([np.interp(s, arc, vertices[:, 0]), np.interp(s, arc, vertices[:, 1])]),
            p,
        )

    @property
    def elements(self) -> int:
        """The number of elements, K."""
        return len(self.breaks) - 1

    @property
    def widths(self) -> np.ndarray:
        """(K,) element widths in t."""
        return np.diff(self.breaks)

    @property
    def chords(self) -> np.ndarray:
        """(K,) the plane distance between each element's two end nodes."""
        ends = self.nodes[self.degree * np.arange(self.elements + 1)]
        return np.hypot(*np.diff(ends, axis=0).T)

    @cached_property
    def element_index(self) -> np.ndarray:
        """(K, p + 1) int: the rows of ``nodes`` that each element interpolates."""
        return self.degree * np.arange(self.elements)[:, None] + np.arange(self.degree + 1)[None, :]

    @cached_property
    def coefficients(self) -> np.ndarray:
        """(K, p + 1, 2) Chebyshev coefficients of each element in x = 1 - 2s, s its local parameter.

        Taken of the nodes relative to the first, whose position goes into the constant terms only:
        far from the origin (UTM metres) the other coefficients, and so the velocities, keep every digit.
        """
        origin = self.nodes[0]
        coefficients = chebyshev_coefficients(self.nodes[self.element_index] - origin)
        coefficients[:, 0] += origin
        return coefficients

    @cached_property
    def _velocity_coefficients(self) -> np.ndarray:
        """(K, p, 2) Chebyshev coefficients of dc/dx per element (dc/dt = -2 / width * dc/dx).

        ``d_k = 2 sum_{j > k, j - k odd} j a_j`` (``d_0`` halved): suffix sums of
        ``j a_j`` over each parity of j.
        """
        a = self.coefficients
        p = self.degree
        weighted = np.arange(p + 1)[None, :, None] * a
        suffix = np.zeros((a.shape[0], p + 3, 2))
        for parity in (0, 1):
            suffix[:, parity : p + 1 : 2] = np.cumsum(weighted[:, parity::2][:, ::-1], axis=1)[:, ::-1]
        d = 2.0 * suffix[:, 1 : p + 1]
        d[:, 0] *= 0.5
        return d

    def evaluate_elements(self, element: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points and velocities ``dc/ds`` (M, 2) of elements ``element`` (M,) at their local ``s`` (M,) in [0, 1].

        Element by element (:func:`~rmdijkstra.numerics.quadrature.chebyshev_series` on the elements' own
        coefficients, all at once), not through the global t: at a break the velocity is the element's own,
        and no t rounds across a break. The velocity is per unit of s, not of t (``dc/dt = dc/ds / width``).
        """
        points, derivatives = chebyshev_series(self.coefficients, element, 1.0 - 2.0 * s)
        return points, -2.0 * derivatives  # d/ds = -2 d/dx

    def _locate(self, t: np.ndarray):
        """Element of each t and its local x = 1 - 2s in [-1, 1]."""
        element = np.clip(np.searchsorted(self.breaks, t, side="right") - 1, 0, self.elements - 1)
        s = (t - self.breaks[element]) / self.widths[element]
        return element, np.clip(1.0 - 2.0 * s, -1.0, 1.0)

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Points ``c(t)`` and velocities ``c'(t)``, each (..., 2) for t of shape (...).

        Uses ``T_k(cos theta) = cos(k theta)`` and ``T_k' = k sin(k theta) / sin(theta)``.
        At a break the velocity is the right-hand element's.
        """
        t = curve_parameter(t)
        flat = t.reshape(-1)
        element, x = self._locate(flat)
        theta = np.arccos(x)[:, None]
        k = np.arange(self.degree + 1)[None, :]
        coefficients = self.coefficients[element]
        position = np.einsum("mk,mkc->mc", np.cos(k * theta), coefficients)
        sin = np.sin(theta)
        at_end = sin[:, 0] < _AT_END  # an element's end, where T_k' must come from its limit
        with np.errstate(divide="ignore", invalid="ignore"):
            basis = k * np.sin(k * theta) / sin
        if at_end.any():  # T_k'(1) = k^2 and T_k'(-1) = (-1)^(k+1) k^2
            basis[at_end] = np.where(theta[at_end] < 1.0, 1.0, (-1.0) ** (k + 1)) * k * k
        slope = np.einsum("mk,mkc->mc", basis, coefficients) * (-2.0 / self.widths[element])[:, None]
        shape = (*t.shape, 2)
        return position.reshape(shape), slope.reshape(shape)

    def __call__(self, t) -> np.ndarray:
        """Points ``c(t)``: (..., 2) for t of shape (...), t in [0, 1]."""
        t = curve_parameter(t)
        element, x = self._locate(t.reshape(-1))
        basis = np.cos(np.arange(self.degree + 1)[None, :] * np.arccos(x)[:, None])
        return np.einsum("mk,mkc->mc", basis, self.coefficients[element]).reshape((*t.shape, 2))

    def derivative(self, t) -> np.ndarray:
        """Velocities ``c'(t)``: (..., 2) for t of shape (...)."""
        return self.evaluate(t)[1]

    def quadrature(self, N: int, elements: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Clenshaw-Curtis rule with N + 1 points on every element (or on ``elements`` only), by DCT.

        Parameters
        ----------
        N : int
        elements : (m,) int, optional
            The elements to cover, in that order; all K by default.

        Returns
        -------
        points, velocities : (m (N + 1), 2) float
        weights : (m (N + 1),) float
            ``sum(weights * f(points))`` approximates the integral of ``f(c(t)) dt`` over
            those elements (``int_0^1`` for all of them).
        """
        chosen = slice(None) if elements is None else elements
        widths = self.widths[chosen]
        points = chebyshev_values(self.coefficients[chosen], N)
        velocities = chebyshev_values(self._velocity_coefficients[chosen], N) * (-2.0 / widths)[:, None, None]
        weights = clenshaw_curtis(N)[None, :] * widths[:, None]
        return points.reshape(-1, 2), velocities.reshape(-1, 2), weights.reshape(-1)

    def resampled(self, p: int) -> SpectralCurve:
        """The same curve at degree ``p`` on the same elements: exact when p >= degree, else its interpolant.

        Interpolation, not truncation, so that the ends and the breaks stay where they are.
        """
        if p < self.degree:
            return SpectralCurve(self.breaks, self(element_points(self.breaks, p)), p, self.pins)
        values = chebyshev_values(self.coefficients, p)  # (K, p + 1, 2), x from 1 to -1: t increasing
        nodes = np.vstack([values[:, :-1].reshape(-1, 2), values[-1, -1:]])
        return SpectralCurve(self.breaks, nodes, p, self.pins)

    def split(self, which: np.ndarray) -> SpectralCurve:
        """The same curve with every element where ``which`` (K,) bool is true cut in half (exact)."""
        middles = 0.5 * (self.breaks[:-1] + self.breaks[1:])[which]
        return self.cut(middles)

    def cut(self, at: np.ndarray, pins: np.ndarray | None = None) -> SpectralCurve:
        """The same curve with breaks added at ``at`` (m,) inside its elements, free or held at ``pins`` (m, 2)."""
        at = np.asarray(at, dtype=float)
        breaks = np.r_[self.breaks, at]
        order = np.argsort(breaks, kind="stable")
        new_pins = None
        if self.pins is not None or pins is not None:
            old = self.pins if self.pins is not None else np.full((len(self.breaks), 2), np.nan)
            added = pins if pins is not None else np.full((len(at), 2), np.nan)
            new_pins = np.vstack([old, added])[order]
        breaks = breaks[order]
        return SpectralCurve(breaks, self(element_points(breaks, self.degree)), self.degree, new_pins)

    def without(self, which: np.ndarray) -> SpectralCurve:
        """The curve with the interior breaks ``which`` (m,) int removed, their elements joined (interpolated)."""
        breaks = np.delete(self.breaks, which)
        pins = None if self.pins is None else np.delete(self.pins, which, axis=0)
        return SpectralCurve(breaks, self(element_points(breaks, self.degree)), self.degree, pins)

    def corner_angles(self) -> np.ndarray:
        """(K - 1,) the angle in radians between the curve's directions either side of each interior break."""
        _, D, _ = spectral_matrices(self.degree)
        values = self.nodes[self.element_index]  # (K, p + 1, 2)
        leaving = D[-1] @ values  # d/ds at each element's end (s its local parameter): (K, 2)
        entering = D[0] @ values
        a, b = leaving[:-1], entering[1:]
        cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        return np.abs(np.arctan2(cross, (a * b).sum(axis=1)))

    def element_tails(self, values: np.ndarray | None = None) -> np.ndarray:
        """(K,) size of each element's two highest Chebyshev coefficients: how well it is resolved.

        Parameters
        ----------
        values : (K p + 1, c) float, optional
            Other quantities at the nodes (the heights), measured alongside x and y.
        """
        coefficients = self.coefficients
        if values is not None:
            coefficients = np.concatenate([coefficients, chebyshev_coefficients(values[self.element_index])], axis=2)
        return np.abs(coefficients[:, -2:]).sum(axis=1).max(axis=1)


def element_points(breaks: np.ndarray, p: int) -> np.ndarray:
    """(K p + 1,) parameters of the nodes of elements cut at ``breaks``, each element's ends shared."""
    t = chebyshev_points(p)
    widths = np.diff(breaks)
    inner = (breaks[:-1, None] + widths[:, None] * t[None, :-1]).reshape(-1)
    return np.r_[inner, breaks[-1]]


@dataclass(frozen=True, eq=False)
class PolylineCurve:
    """A plane polyline as a curve c(t), t in [0, 1], at constant plane speed.

    The curve of a ``geodesic`` result that fell back on a measured polyline,
    or where start equals goal (one vertex: a constant curve).

    Attributes
    ----------
    vertices : (m, 2) float
    """

    vertices: np.ndarray

    def __call__(self, t) -> np.ndarray:
        """Points ``c(t)``: (..., 2) for t of shape (...), t in [0, 1]."""
        t = curve_parameter(t)
        arc = np.r_[0.0, np.cumsum(np.hypot(*np.diff(self.vertices, axis=0).T))]
        if arc[-1] == 0.0:
            return np.broadcast_to(self.vertices[0], (*t.shape, 2)).copy()
        s = t * arc[-1]
        return np.stack([np.interp(s, arc, self.vertices[:, 0]), np.interp(s, arc, self.vertices[:, 1])], axis=-1)
