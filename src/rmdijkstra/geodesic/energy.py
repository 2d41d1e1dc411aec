"""Newton's method on the energy of a spectral-element curve, its ends fixed, kept inside the bounds.

The energy of the lifted curve ``E = int |d/dt (x, y, z(x, y))|^2 dt`` is
minimised by the constant-speed geodesics (the length itself is
parametrisation-invariant, so its Hessian is singular). On an element of
width w with nodal values u, ``int (du/dt)^2 dt = u^T A u / w``
(:func:`~rmdijkstra.geodesic.curves.spectral_matrices`); with Z = z(X, Y) at
the nodes the energy is the sum over elements of
``(X^T A X + Y^T A Y + Z^T A Z) / w``. Its gradient and Hessian need the
surface's gradient and second derivatives at the nodes only. Ordered node by
node (x, then y), the Hessian is banded with half-bandwidth 2p + 1, so a
Newton step costs O(K p^3) however many elements K there are.

The bounds enter as box constraints on the node coordinates, handled by
Bertsekas' projected Newton method: a coordinate at a bound that the
gradient pushes outwards is held there, the others take a Newton step, and
the line search projects back into the box. Elements lying along the bounds
are then exactly on them, and the kink where a geodesic meets the bounds is
resolved by splitting elements there (the caller's loop).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.linalg import cho_solve_banded, cholesky_banded

from ..surfaces.protocol import Surface, evaluate_gradient, evaluate_hessian, evaluate_height
from ..metric import clenshaw_curtis
from .curves import SpectralCurve, spectral_matrices

__all__ = ["minimise_energy", "curve_energy"]

# Levenberg-Marquardt damping: mu starts at this fraction of the Hessian's scale and grows this much per try.
_FIRST_DAMPING = 1e-8
_DAMPING_GROWTH = 100.0
_DAMPING_TRIES = 20
# Backtracking line search: halvings at most, and the energy's allowed rounding increase.
_LINE_SEARCH_HALVINGS = 40
_ENERGY_ROUNDING = 1e-14
# Second derivatives by central differences of the gradient step this fraction of the curve's extent.
_HESSIAN_STEP = np.finfo(float).eps ** (1 / 3)


@lru_cache(maxsize=32)
def _band_layout(K: int, p: int):
    """Where each element's local Hessian entries go in the upper banded storage of the global one.

    Variables are ordered node by node, (x, y) each: variable ``2 n + c``.
    Returns the half-bandwidth u, the local upper-triangle (row, col) pairs,
    and for each element and pair the flat index into the (u + 1, 2 N) band.
    """
    n_local = 2 * (p + 1)
    rows, cols = np.triu_indices(n_local)
    u = 2 * p + 1
    n = 2 * (K * p + 1)
    offset = 2 * p * np.arange(K)[:, None]
    global_rows, global_cols = offset + rows[None, :], offset + cols[None, :]
    flat = (u + global_rows - global_cols) * n + global_cols
    return u, rows, cols, flat.reshape(-1), n


def curve_energy(D: np.ndarray, weights: np.ndarray, widths: np.ndarray, Xe, Ye, Ze) -> float:
    """The discrete energy, ``sum_k w_k sum_i W_i ((D X)_i^2 + (D Y)_i^2 + (D Z)_i^2) / w_k^2`` over elements.

    Summed as squares of derivatives (all terms positive), not as ``X^T A X``,
    whose terms are far larger than their sum and would bury a Newton step's
    change in rounding. ``Xe``, ``Ye``, ``Ze`` are (K, p + 1) nodal values.
    """
    dX, dY, dZ = Xe @ D.T, Ye @ D.T, Ze @ D.T
    total = (dX * dX + dY * dY + dZ * dZ) @ weights
    return float((total / widths).sum())


def _cholesky_step(band: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
    try:
        factor = cholesky_banded(band, lower=False, check_finite=False)
    except np.linalg.LinAlgError:
        return None
    return cho_solve_banded((factor, False), rhs, check_finite=False)


def _solve(newton: np.ndarray, gauss_newton: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Newton's step where the Hessian is positive definite, else the Gauss-Newton step.

    Away from the geodesic (a first path across a slope) the energy need not
    be convex. Its Gauss-Newton part ``2 (A + G A G)`` (without the terms in
    the surface's second derivatives) is positive definite, so its step is a
    descent direction of full length, where damping the Hessian until it is
    definite would give a tiny one; near the geodesic the Hessian is definite
    and Newton's step converges quadratically. Should rounding make even the
    Gauss-Newton matrix fail, it is damped by ``mu I``, mu growing a
    hundredfold from 1e-8 of its scale.
    """
    step = _cholesky_step(newton, rhs)
    if step is not None:
        return step
    u = gauss_newton.shape[0] - 1
    scale = float(np.max(np.abs(gauss_newton[u]))) or 1.0
    mu = 0.0
    for _ in range(_DAMPING_TRIES):
        damped = gauss_newton.copy()
        damped[u] += mu
        step = _cholesky_step(damped, rhs)
        if step is not None:
            return step
        mu = _FIRST_DAMPING * scale if mu == 0.0 else _DAMPING_GROWTH * mu
    return rhs / scale  # steepest descent, scaled: the damping never made the matrix definite


def _projected_move(X, Y, delta, lower, upper) -> float:
    """How far the full step ``delta`` (interleaved) moves any coordinate once projected into the bounds.

    Converged means a small full step, not a step the line search shortened; and a
    coordinate held at a bound moves nowhere, whatever the sign of its step.
    """
    full_x, full_y = X + delta[0::2], Y + delta[1::2]
    if lower is not None:
        full_x, full_y = np.clip(full_x, lower[0], upper[0]), np.clip(full_y, lower[1], upper[1])
    return max(float(np.max(np.abs(full_x - X))), float(np.max(np.abs(full_y - Y))))


def minimise_energy(surface: Surface, curve: SpectralCurve, bounds=None, *, max_steps: int = 50,
                    xtol: float = 1e-8) -> tuple[SpectralCurve, int, bool]:
    """Projected Newton's method on the discrete energy, end points fixed.

    Parameters
    ----------
    surface : Surface
    curve : SpectralCurve
        The first curve; its elements and degree are kept.
    bounds : (xmin, xmax, ymin, ymax), optional
        The box the nodes stay in.
    max_steps : int
        Newton steps at most.
    xtol : float
        Converged when a full Newton step, projected into the bounds, moves
        no node by more than this relative to the curve's extent. Newton converges quadratically, so the nodes are then within
        about ``xtol**2`` of the optimum and the length, stationary there,
        within about ``xtol**4``.

    Returns
    -------
    curve : SpectralCurve
    steps : int
        Newton steps taken.
    converged : bool
    """
    K, p = curve.elements, curve.degree
    _, D, A = spectral_matrices(p)
    W = clenshaw_curtis(p)
    widths = curve.widths
    u, rows, cols, flat, n = _band_layout(K, p)
    # Coordinates relative to the start: far from the origin (UTM metres) their differences keep every digit.
    origin = curve.nodes[0].copy()
    X, Y = curve.nodes[:, 0] - origin[0], curve.nodes[:, 1] - origin[1]
    N = len(X)
    scale = max(float(np.ptp(curve.nodes, axis=0).max()), np.finfo(float).tiny)
    step_h = _HESSIAN_STEP * scale
    lower = upper = None
    if bounds is not None:
        lower = np.tile([bounds[0] - origin[0], bounds[2] - origin[1]], N)
        upper = np.tile([bounds[1] - origin[0], bounds[3] - origin[1]], N)
    ends = np.zeros(n, bool)
    ends[[0, 1, n - 2, n - 1]] = True
    # Band entry (r, c) holds H[c - u + r, c]: its row, to zero the rows and columns of held coordinates.
    band_rows = np.arange(n)[None, :] - u + np.arange(u + 1)[:, None]
    valid = (band_rows >= 0) & (band_rows < n)
    band_rows = np.clip(band_rows, 0, n - 1)
    ends_touched = valid & (ends[band_rows] | ends[None, :])
    index = curve.element_index
    node_a, coord_a, node_b, coord_b = rows // 2, rows % 2, cols // 2, cols % 2
    A_pairs, same_coordinate = A[node_a, node_b], (coord_a == coord_b).astype(float)
    for step in range(1, max_steps + 1):
        x, y = X + origin[0], Y + origin[1]
        Z = evaluate_height(surface, x, y)
        gx, gy = evaluate_gradient(surface, x, y)
        hxx, hxy, hyy = evaluate_hessian(surface, x, y, step=step_h)
        Xe, Ye, Ze = X[index], Y[index], Z[index]
        # A u / w = D^T (W * D u) / w: derivatives first, so that offsets in u cancel exactly.
        AX, AY, AZ = ((W * (u @ D.T)) @ D / widths[:, None] for u in (Xe, Ye, Ze))
        gxe, gye = gx[index], gy[index]
        gradient = np.empty(n)
        gradient[0::2] = np.bincount(index.ravel(), (2 * (AX + gxe * AZ)).ravel(), minlength=N)
        gradient[1::2] = np.bincount(index.ravel(), (2 * (AY + gye * AZ)).ravel(), minlength=N)
        # Local Gauss-Newton entries on each element's upper triangle, interleaved (x, y) per node:
        # 2 A_ab / w (delta_cd + g_c(a) g_d(b)) for coordinates c, d of nodes a, b.
        slopes = np.stack([gxe, gye], axis=-1)  # (K, p + 1, 2)
        local = (2.0 * A_pairs / widths[:, None]) * (same_coordinate + slopes[:, node_a, coord_a]
                                                     * slopes[:, node_b, coord_b])
        gauss_newton = np.bincount(flat, local.ravel(), minlength=(u + 1) * n).reshape(u + 1, n)
        # The surface's curvature terms, node by node: 2 z'' (A Z) on each node's own 2 x 2 block.
        AZ_nodes = np.bincount(index.ravel(), AZ.ravel(), minlength=N)
        newton = gauss_newton.copy()
        newton[u, 0::2] += 2 * hxx * AZ_nodes
        newton[u, 1::2] += 2 * hyy * AZ_nodes
        newton[u - 1, 1::2] += 2 * hxy * AZ_nodes  # the (2n, 2n + 1) entries: first superdiagonal
        held = ends.copy()
        if lower is not None:
            position = np.empty(n)
            position[0::2], position[1::2] = X, Y
            # Held: at a bound, with the descent direction -gradient pointing out of the box.
            held |= ((position <= lower) & (gradient > 0)) | ((position >= upper) & (gradient < 0))
        touched = ends_touched if lower is None or held.sum() == 4 else valid & (held[band_rows] | held[None, :])
        for band in (newton, gauss_newton):
            band[touched] = 0.0
            band[u, held] = 1.0
        rhs = np.where(held, 0.0, -gradient)
        delta = _solve(newton, gauss_newton, rhs)
        delta[held] = 0.0
        moved = _projected_move(X, Y, delta, lower, upper) / scale
        if moved <= xtol:
            # A small Newton step proves nothing where the second derivatives are huge (central
            # differences across a crease): the Gauss-Newton step, free of them, must be small too.
            check = _solve(gauss_newton, gauss_newton, rhs)
            check[held] = 0.0
            checked = _projected_move(X, Y, check, lower, upper) / scale
            if checked > xtol:
                delta, moved = check, checked
        energy = curve_energy(D, W, widths, Xe, Ye, Ze)
        alpha = 1.0
        for _ in range(_LINE_SEARCH_HALVINGS):  # backtracking line search on the energy, projected
            Xn, Yn = X + alpha * delta[0::2], Y + alpha * delta[1::2]
            if lower is not None:
                Xn = np.clip(Xn, lower[0], upper[0])
                Yn = np.clip(Yn, lower[1], upper[1])
            Zn = evaluate_height(surface, Xn + origin[0], Yn + origin[1])
            if curve_energy(D, W, widths, Xn[index], Yn[index], Zn[index]) <= energy * (1 + _ENERGY_ROUNDING):
                break
            alpha *= 0.5
        X, Y = Xn, Yn
        if moved <= xtol:
            return SpectralCurve(curve.breaks, np.column_stack([X, Y]) + origin, p), step, True
    return SpectralCurve(curve.breaks, np.column_stack([X, Y]) + origin, p), max_steps, False
