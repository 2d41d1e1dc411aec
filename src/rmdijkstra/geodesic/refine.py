"""Refine a path to the smooth surface geodesic: a spectral curve, shortened by Newton's method.

A curve from ``a`` to ``b`` is represented by its plane positions at the
Chebyshev-Lobatto points ``t_j = (1 - cos(pi j / P)) / 2`` of [0, 1]; between
them it is the degree-P interpolating polynomial (:class:`ChebyshevCurve`).
Geodesics of smooth terrain are analytic curves, so this representation
converges exponentially in P.

The refinement minimises the energy of the lifted curve
``E = int |d/dt (x, y, z(x, y))|^2 dt``, whose minimisers are the
constant-speed geodesics (the length itself is parametrisation-invariant, so
its Hessian is singular). With the Chebyshev differentiation matrix ``D`` and
Clenshaw-Curtis weights ``w``, ``A = D^T diag(w) D`` and ``Z = z(X, Y)`` at
the nodes, ``E = X^T A X + Y^T A Y + Z^T A Z``; its gradient and Hessian need
only the surface's gradient and second derivatives at the P + 1 nodes, and
Newton's method on the 2(P - 1) interior coordinates converges quadratically.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from numpy.polynomial import chebyshev
from scipy.fft import dct
from scipy.linalg import cho_factor, cho_solve

from ..errors import InvalidValueError
from ..methods import DEFAULT_RTOL
from ..metric import PANEL_QUADRATURE, clenshaw_curtis, curve_integral, gauss_legendre
from ..surfaces.protocol import Surface, evaluate_gradient, evaluate_hessian, evaluate_height

__all__ = ["ChebyshevCurve", "PolylineCurve", "curve_parameter", "Refined", "chebyshev_points", "minimise_energy", "refine", "shortest_polyline"]


def _values_at_points(coefficients: np.ndarray, N: int) -> np.ndarray:
    """A Chebyshev series at the N + 1 Chebyshev-Lobatto points (in x, from 1 to -1), by one DCT."""
    padded = np.zeros((N + 1,) + coefficients.shape[1:])
    padded[: len(coefficients)] = coefficients
    padded[1:-1] *= 0.5  # DCT-I doubles the interior terms
    return dct(padded, type=1, axis=0)


@lru_cache(maxsize=32)
def _spectral(P: int):
    """Nodes on [0, 1], the differentiation matrix d/dt, and the energy matrix A, for degree P."""
    theta = np.pi * np.arange(P + 1) / P
    x = np.cos(theta)  # from 1 down to -1, so t = (1 - x) / 2 runs from 0 up to 1
    c = np.r_[2.0, np.ones(P - 1), 2.0] * (-1.0) ** np.arange(P + 1)
    dx = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (dx + np.eye(P + 1))
    D -= np.diag(D.sum(axis=1))
    D *= -2.0  # d/dt = -2 d/dx
    w = clenshaw_curtis(P)
    t = 0.5 * (1.0 - x)
    A = D.T @ (w[:, None] * D)
    for array in (t, D, A):
        array.setflags(write=False)
    return t, D, A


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
class PolylineCurve:
    """A plane polyline as a curve c(t), t in [0, 1], at constant plane speed.

    The curve of a ``geodesic`` result where the bounds forced a boxed
    polyline, or where start equals goal (one vertex: a constant curve).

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
            return np.broadcast_to(self.vertices[0], t.shape + (2,)).copy()
        s = t * arc[-1]
        return np.stack([np.interp(s, arc, self.vertices[:, 0]), np.interp(s, arc, self.vertices[:, 1])], axis=-1)


def chebyshev_points(P: int) -> np.ndarray:
    """The P + 1 Chebyshev-Lobatto points of [0, 1], increasing."""
    return _spectral(P)[0]


@dataclass(frozen=True, eq=False)
class ChebyshevCurve:
    """A smooth plane curve c(t), t in [0, 1], given by its values at Chebyshev-Lobatto points.

    Attributes
    ----------
    nodes : (P + 1, 2) float
        ``c(t_j)`` at :func:`chebyshev_points`.
    """

    nodes: np.ndarray

    @property
    def degree(self) -> int:
        return len(self.nodes) - 1

    @cached_property
    def coefficients(self) -> np.ndarray:
        """(P + 1, 2) Chebyshev coefficients in x = 1 - 2t, by a type-I DCT of the nodal values."""
        P = self.degree
        coef = dct(self.nodes, type=1, axis=0) / P
        coef[0] /= 2
        coef[-1] /= 2
        return coef

    @cached_property
    def _velocity_coefficients(self) -> np.ndarray:
        """Chebyshev coefficients of dc/dx (d/dt = -2 d/dx).

        ``d_k = 2 sum_{j > k, j - k odd} j a_j`` (``d_0`` halved): suffix sums of
        ``j a_j`` over each parity of j, instead of numpy's loop over the degree.
        """
        a = self.coefficients
        P = len(a) - 1
        weighted = np.arange(P + 1)[:, None] * a
        suffix = np.zeros((P + 3, a.shape[1]))
        # suffix[j] = weighted[j] + weighted[j + 2] + ... : reverse cumulative sums per parity.
        for parity in (0, 1):
            suffix[parity : P + 1 : 2] = np.cumsum(weighted[parity::2][::-1], axis=0)[::-1]
        d = 2.0 * suffix[1 : P + 1]
        d[0] *= 0.5
        return d

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Points ``c(t)`` and velocities ``c'(t)``, each (..., 2) for t of shape (...).

        Uses ``T_k(cos theta) = cos(k theta)`` and ``T_k' = k sin(k theta) / sin(theta)``:
        one matrix product for all points, not a recurrence over the degree.
        """
        t = curve_parameter(t)
        theta = np.arccos(np.clip(1.0 - 2.0 * t.reshape(-1), -1.0, 1.0))[:, None]
        k = np.arange(self.degree + 1)[None, :]
        position = np.cos(k * theta) @ self.coefficients
        sin = np.sin(theta)
        at_end = sin[:, 0] < _AT_END  # t = 0 or 1, where T_k' must come from its limit
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = (k * np.sin(k * theta) / sin) @ self.coefficients
        if at_end.any():  # T_k'(1) = k^2 and T_k'(-1) = (-1)^(k+1) k^2
            ends = np.where(theta[at_end] < 1.0, 1.0, (-1.0) ** (k + 1)) * k * k
            slope[at_end] = ends @ self.coefficients
        shape = t.shape + (2,)
        return position.reshape(shape), (-2.0 * slope).reshape(shape)  # dx/dt = -2

    def __call__(self, t) -> np.ndarray:
        """Points ``c(t)``: (..., 2) for t of shape (...), t in [0, 1]."""
        t = curve_parameter(t)
        theta = np.arccos(np.clip(1.0 - 2.0 * t.reshape(-1), -1.0, 1.0))[:, None]
        points = np.cos(np.arange(self.degree + 1)[None, :] * theta) @ self.coefficients
        return points.reshape(t.shape + (2,))

    def derivative(self, t) -> np.ndarray:
        """Velocities ``c'(t)``: (..., 2) for t of shape (...)."""
        return self.evaluate(t)[1]

    def resampled(self, P: int) -> "ChebyshevCurve":
        """The same curve given at the nodes of degree ``P`` (exact when P >= degree)."""
        coef = self.coefficients[: P + 1]
        return ChebyshevCurve(_values_at_points(coef, P))

    def at_chebyshev_points(self, N: int) -> tuple[np.ndarray, np.ndarray]:
        """Points and velocities at the N + 1 Chebyshev-Lobatto points of [0, 1], by DCT (N >= degree)."""
        return _values_at_points(self.coefficients, N), -2.0 * _values_at_points(self._velocity_coefficients, N)


def _energy(A, X, Y, Z) -> float:
    return float(X @ A @ X + Y @ A @ Y + Z @ A @ Z)


# sin(theta) below this: the point is an end of the curve.
_AT_END = 1e-12
# L-BFGS-B for the boxed polyline: it converges only as the square of the segment length, so these
# only have to stop it well below that error.
_BOXED_OPTIONS = {"maxiter": 2000, "ftol": 1e-13, "gtol": 1e-9}

# Levenberg-Marquardt damping: mu starts at this fraction of the Hessian's scale and grows this much per try.
_FIRST_DAMPING = 1e-6
_DAMPING_GROWTH = 100.0
_DAMPING_TRIES = 20
# Backtracking line search: halvings at most, and the energy's allowed rounding increase.
_LINE_SEARCH_HALVINGS = 40
_ENERGY_ROUNDING = 1e-15


def _descent_step(hessian: np.ndarray, gradient: np.ndarray) -> np.ndarray:
    """Newton's step where the Hessian is positive definite, else a Levenberg-Marquardt step.

    Away from the geodesic (a first path crossing a slope) the energy need not
    be convex; adding ``mu I``, mu growing a hundredfold from 1e-6 of the Hessian's
    scale, until a Cholesky factorisation succeeds gives a descent direction
    that turns into Newton's step as the curve converges.
    """
    scale = float(np.max(np.abs(np.diag(hessian)))) or 1.0
    mu = 0.0
    for _ in range(_DAMPING_TRIES):
        try:
            factor = cho_factor(hessian + mu * np.eye(len(hessian)), check_finite=False)
            return cho_solve(factor, -gradient, check_finite=False)
        except np.linalg.LinAlgError:
            mu = _FIRST_DAMPING * scale if mu == 0.0 else _DAMPING_GROWTH * mu
    return -gradient / scale  # steepest descent, scaled: the damping never made the Hessian definite


def minimise_energy(surface: Surface, curve: ChebyshevCurve, *, max_steps: int = 50, xtol: float = 1e-7):
    """Newton's method on the discrete energy, end points fixed.

    Unconstrained: a geodesic that leaves the bounds is the caller's to
    handle (:func:`shortest_polyline`).

    Returns
    -------
    curve : ChebyshevCurve
    steps : int
        Newton steps taken.
    converged : bool
        Whether the last step moved no node by more than ``xtol`` relative to
        the curve's extent. Newton converges quadratically, so the nodes are
        then within about ``xtol**2`` of the optimum, and the length, being
        stationary there, within about ``xtol**4``: far below any tolerance.
    """
    P = curve.degree
    _, _, A = _spectral(P)
    X, Y = curve.nodes[:, 0].copy(), curve.nodes[:, 1].copy()
    scale = max(float(np.ptp(curve.nodes)), 1.0)
    free = np.ones(2 * (P + 1), bool)
    free[[0, P, P + 1, 2 * P + 1]] = False  # the end points stay put
    for step in range(1, max_steps + 1):
        Z = evaluate_height(surface, X, Y)
        gx, gy = evaluate_gradient(surface, X, Y)
        hxx, hxy, hyy = evaluate_hessian(surface, X, Y)
        AZ = A @ Z
        gradient = np.r_[2 * (A @ X + gx * AZ), 2 * (A @ Y + gy * AZ)]
        Hxx = 2 * (A + gx[:, None] * A * gx[None, :]) + np.diag(2 * hxx * AZ)
        Hxy = 2 * gx[:, None] * A * gy[None, :] + np.diag(2 * hxy * AZ)
        Hyy = 2 * (A + gy[:, None] * A * gy[None, :]) + np.diag(2 * hyy * AZ)
        hessian = np.block([[Hxx, Hxy], [Hxy.T, Hyy]])
        delta = np.zeros(2 * (P + 1))
        delta[free] = _descent_step(hessian[np.ix_(free, free)], gradient[free])
        energy = _energy(A, X, Y, Z)
        alpha = 1.0
        for _ in range(_LINE_SEARCH_HALVINGS):  # backtracking line search on the energy
            Xn, Yn = X + alpha * delta[: P + 1], Y + alpha * delta[P + 1 :]
            if _energy(A, Xn, Yn, evaluate_height(surface, Xn, Yn)) <= energy * (1 + _ENERGY_ROUNDING):
                break
            alpha *= 0.5
        # Converged when the full Newton step is small, not a step the line search shortened.
        moved = np.max(np.abs(delta)) / scale
        X, Y = Xn, Yn
        if moved <= xtol:
            return ChebyshevCurve(np.column_stack([X, Y])), step, True
    return ChebyshevCurve(np.column_stack([X, Y])), max_steps, False


def polyline_to_curve(vertices: np.ndarray, P: int) -> ChebyshevCurve:
    """A first curve through a plane polyline, sampled at the degree-P nodes by plane arc length."""
    arc = np.r_[0.0, np.cumsum(np.hypot(*np.diff(vertices, axis=0).T))]
    s = chebyshev_points(P) * arc[-1]
    return ChebyshevCurve(np.column_stack([np.interp(s, arc, vertices[:, 0]), np.interp(s, arc, vertices[:, 1])]))


@dataclass(frozen=True, eq=False)
class Refined:
    """A refined geodesic: the curve, its length, the error estimate, and how it was found.

    ``curve`` is the smooth curve; where the bounds forced a boxed polyline
    instead, ``curve`` is None, ``polyline`` holds its (m, 2) vertices and
    ``degrees`` its vertex counts.
    """

    curve: ChebyshevCurve | None
    length: float
    error_estimate: float
    degrees: tuple[int, ...]
    lengths: tuple[float, ...]
    steps: int
    converged: bool
    polyline: np.ndarray | None = None
    length_converged: bool = True


def _error_estimate(lengths) -> float:
    """Estimated error of the last length of a spectrally converging sequence.

    The change ``d_n`` between the last two degrees bounds the error of the
    coarser one. The degrees grow geometrically and the errors fall at least
    geometrically in the degree, so the finest length's error is about
    ``d_n^2 / d_(n-1)`` (the next change, extrapolated); with only two
    degrees, ``d_n`` itself.
    """
    changes = np.abs(np.diff(lengths))
    if len(changes) < 2 or changes[-2] == 0:
        return float(changes[-1])
    return float(min(changes[-1], changes[-1] ** 2 / changes[-2]))


def refine(
    surface: Surface,
    vertices: np.ndarray,
    *,
    rtol: float = DEFAULT_RTOL,
    start_degree: int = 32,
    max_degree: int = 384,
    xtol: float = 1e-7,
    max_steps: int = 50,
) -> Refined:
    """Shorten a plane path to the smooth geodesic in its corridor.

    The degree grows by half at a time from ``start_degree`` until the
    estimated error of the length (:func:`_error_estimate`, from the lengths
    at successive degrees) is below ``rtol`` relative, or ``max_degree`` is
    reached.

    Parameters
    ----------
    surface : Surface
    vertices : (m, 2) float or ChebyshevCurve
        A path from start to goal (e.g. from a graph search), or a curve to
        go on from (its degree replaces ``start_degree``).
    rtol : float
        Stop when the estimated relative error of the length is below this.
    start_degree, max_degree : int
        The first and the highest degree tried.
    xtol : float
        Newton's stopping step, relative to the curve's extent (see :func:`minimise_energy`).
    max_steps : int
        Newton steps per degree at most.

    Returns
    -------
    Refined
    """
    if isinstance(vertices, ChebyshevCurve):
        P, curve = vertices.degree, vertices
    else:
        P = start_degree
        curve = polyline_to_curve(np.asarray(vertices, dtype=float), P)
    degrees, lengths, steps, converged, estimate = [], [], 0, True, np.inf
    while True:
        curve, taken, ok = minimise_energy(surface, curve, xtol=xtol, max_steps=max_steps)
        steps += taken
        degrees.append(P)
        length, _, length_converged = curve_integral(surface, curve)
        lengths.append(length)
        if len(lengths) >= 2:
            # Rounding bounds any estimate from below: lengths equal to the last bit say no more.
            estimate = max(_error_estimate(lengths), 4 * np.finfo(float).eps * lengths[-1])
            if ok and estimate <= rtol * lengths[-1]:
                break
        if P >= max_degree:
            converged = False
            break
        P = min(max_degree, int(round(1.5 * P)))
        curve = curve.resampled(P)
    converged = converged and ok
    return Refined(curve, lengths[-1], estimate, tuple(degrees), tuple(lengths), steps, converged and length_converged,
                   length_converged=length_converged)


def _polyline_length_and_gradient(surface, vertices, nodes, weights):
    """Sum of the Gauss-Legendre lengths of a polyline's lifted segments, and its gradient (m, 2)."""
    a, d = vertices[:-1], np.diff(vertices, axis=0)
    p = a[:, None, :] + nodes[None, :, None] * d[:, None, :]
    gx, gy = evaluate_gradient(surface, p[..., 0], p[..., 1])
    hxx, hxy, hyy = evaluate_hessian(surface, p[..., 0], p[..., 1])
    dx, dy = d[:, 0, None], d[:, 1, None]
    rise = gx * dx + gy * dy
    speed = np.sqrt(dx * dx + dy * dy + rise * rise)
    hdx, hdy = hxx * dx + hxy * dy, hxy * dx + hyy * dy
    t = nodes[None, :]
    # d speed / d b and d speed / d a, per segment and node (p = a + t d, d = b - a).
    grad_b = np.stack([dx + rise * (t * hdx + gx), dy + rise * (t * hdy + gy)], axis=-1) / speed[..., None]
    grad_a = np.stack([-dx + rise * ((1 - t) * hdx - gx), -dy + rise * ((1 - t) * hdy - gy)], axis=-1) / speed[..., None]
    gradient = np.zeros_like(vertices)
    gradient[1:] += np.einsum("sqk,q->sk", grad_b, weights)
    gradient[:-1] += np.einsum("sqk,q->sk", grad_a, weights)
    return float((speed @ weights).sum()), gradient


def shortest_polyline(surface, vertices: np.ndarray, bounds) -> tuple[np.ndarray, bool]:
    """The shortest polyline with the same number of vertices and end points, kept inside ``bounds``.

    For geodesics that press against the bounds, where a single polynomial
    cannot follow the kink between a free arc and the boundary. L-BFGS-B on
    the sum of the lifted segments' 16-point Gauss-Legendre lengths, with the
    vertices boxed in. A polyline converges to the geodesic only as the
    square of its segment length, so this is far less accurate than
    :func:`refine`; the caller estimates the error from two vertex counts.

    Returns
    -------
    vertices : (m, 2) float
    converged : bool
    """
    from scipy.optimize import minimize

    nodes, weights = gauss_legendre(PANEL_QUADRATURE)
    fixed = vertices.copy()
    m = len(vertices)

    def objective(flat):
        fixed[1:-1] = flat.reshape(m - 2, 2)
        value, gradient = _polyline_length_and_gradient(surface, fixed, nodes, weights)
        return value, gradient[1:-1].ravel()

    box = [(bounds[0], bounds[1]), (bounds[2], bounds[3])] * (m - 2)
    start = np.clip(vertices[1:-1], [bounds[0], bounds[2]], [bounds[1], bounds[3]]).ravel()
    solution = minimize(objective, start, jac=True, method="L-BFGS-B", bounds=box,
                        options=_BOXED_OPTIONS)
    fixed[1:-1] = solution.x.reshape(m - 2, 2)
    return fixed.copy(), bool(solution.success)
