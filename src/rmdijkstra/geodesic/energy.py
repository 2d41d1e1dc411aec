"""Newton's method on the energy of a spectral-element curve, its ends fixed, kept inside the bounds.

The energy of the lifted curve ``E = int |d/dt (x, y, z(x, y))|^2 dt`` is
minimised by the constant-speed geodesics (the length itself is
parametrisation-invariant, so its Hessian is singular). On an element of
width w with nodal values u, ``int (du/dt)^2 dt = u^T A u / w``
(:func:`~rmdijkstra.geodesic.curves.spectral_matrices`). The heights are
taken at the q + 1 Lobatto points of degree q = 1.5 p, where the curve is
its interpolant ``P X``: with Z = z(P X, P Y) the energy is the sum over
elements of ``(X^T A X + Y^T A Y + Z^T A' Z) / w`` (A' of degree q).
Heights at the nodes alone would let a step hop a steep crest between two
nodes: the nodal energy falls while the curve's real energy soars (on
``10 sin(3x)`` twentyfold in three steps). Its gradient and Hessian need the
surface's gradient and second derivatives at those points only (no third
derivatives: Z depends on the positions, not the velocities). Ordered node
by node (x, then y), the Hessian is banded with half-bandwidth 2p + 1, so a
Newton step costs O(K p^3) however many elements K there are (stored lower
banded: see :func:`_cholesky_step` for why not upper).

The bounds enter as box constraints on the node coordinates, handled by
Bertsekas' projected Newton method: a coordinate at a bound that the
gradient pushes outwards is held there, the others take a Newton step, and
the line search projects back into the box. Elements lying along the bounds
are then exactly on them, and the kink where a geodesic meets the bounds is
resolved by splitting elements there (the caller's loop).

Breaks held on a bilinear raster's lines (:mod:`rmdijkstra.geodesic.creases`)
hold one coordinate each, as the ends hold both. There the energy at fixed
widths is least where each element's speed is its share of the length only
if the widths are those shares, so the widths become unknowns: each step
takes the best ones for its nodes, ``w_k = sqrt(e_k) / sum sqrt(e_j)`` (e_k
an element's energy at unit width), where the energy is
``(sum sqrt(e_k))^2``, the squared length. Split elements between two held
breaks (a run) keep their shares of the run's width, which is the unknown.
Eliminating the widths (a Schur complement, their sum fixed) changes the
Hessian by a rank-one term per run, kept in the band for a run of one
element, and one for the whole curve: those outside the band are solved by
Woodbury's identity on the same factorisation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import cho_solve_banded, cholesky_banded

from ..metric import clenshaw_curtis
from ..surfaces.protocol import Surface, evaluate_gradient, evaluate_height, evaluate_hessian
from .curves import SpectralCurve, interpolation_matrix, spectral_matrices
from .products import matmul_for

__all__ = ["minimise_energy", "EnergyMinimiser", "curve_energy"]

# An indefinite Hessian is first shifted by mu I, mu each of these fractions of its scale in turn. Near
# the geodesic it is indefinite only slightly (the discrete energy across steep crests), and the shifted
# Newton step keeps its curvature where the Gauss-Newton step crept: on 10 sin(3x) nodes slid 1e-4 along
# the path per step for hundreds of steps (0.9 s instead of 1.4 s). Beyond the last the shifted step would
# be short, and Gauss-Newton's, lengthened by the line search, is taken instead.
_HESSIAN_SHIFTS = 10.0 ** np.arange(-10, -3)
# Levenberg-Marquardt damping of the Gauss-Newton matrix: mu starts at this fraction of its scale and
# grows this much per try.
_FIRST_DAMPING = 1e-8
_DAMPING_GROWTH = 100.0
_DAMPING_TRIES = 20
# Backtracking line search: halvings at most, doublings at most of a Gauss-Newton step that lowered the
# energy at full length, and the energy's allowed rounding increase.
_LINE_SEARCH_HALVINGS = 40
_LINE_SEARCH_DOUBLINGS = 20
_ENERGY_ROUNDING = 1e-14
# With breaks held on creases, a line search that shortens Newton's step below this fraction stops the
# solve: the step took elements across a crease.
_CREASE_STEP = 1.0 / 8
# Heights enter the energy at the Lobatto points of this many times the elements' degree: 2 cost a
# fifth more per step and converged 10 sin(3x) four times slower than 1.5 (more Gauss-Newton steps).
_HEIGHT_POINTS_PER_DEGREE = 1.5
# Second derivatives by central differences of the gradient step this fraction of the curve's extent.
_HESSIAN_STEP = np.finfo(float).eps ** (1 / 3)


@lru_cache(maxsize=32)
def _band_layout(K: int, p: int):
    """Where each element's local Hessian entries go in the lower banded storage of the global one.

    Variables are ordered node by node, (x, y) each: variable ``2 n + c``.
    Returns the half-bandwidth u, the local lower-triangle (row, col) pairs,
    and for each element and pair the flat index into the (u + 1, 2 N) band
    (entry ``(r, c)`` holds ``H[c + r, c]``, the diagonal in row 0).
    """
    n_local = 2 * (p + 1)
    rows, cols = np.tril_indices(n_local)
    u = 2 * p + 1
    n = 2 * (K * p + 1)
    offset = 2 * p * np.arange(K)[:, None]
    global_rows, global_cols = offset + rows[None, :], offset + cols[None, :]
    flat = (global_rows - global_cols) * n + global_cols
    return u, rows, cols, flat.reshape(-1), n


@lru_cache(maxsize=32)
def _end_layout(K: int, p: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The held layout of a curve of K elements of degree p with only its ends held, read-only (a curve's
    minimiser is built per solve, a few dozen a query, and these depend on K and p alone).

    Returns the band entries that lie in the matrix (u + 1, n) bool, each entry's row (u + 1, n) int (entry
    ``(r, c)`` holds ``H[c + r, c]``), the held coordinates (n,) bool (the ends) and the band entries in
    their rows or columns (u + 1, n) bool.
    """
    u, n = 2 * p + 1, 2 * (K * p + 1)
    ends = np.zeros(n, bool)
    ends[[0, 1, n - 2, n - 1]] = True
    # Band entry (r, c) holds H[c + r, c]: its row, to zero the rows and columns of held coordinates.
    band_rows = np.arange(n)[None, :] + np.arange(u + 1)[:, None]
    valid = (band_rows >= 0) & (band_rows < n)
    band_rows = np.clip(band_rows, 0, n - 1)
    touched = valid & (ends[band_rows] | ends[None, :])
    for array in (valid, band_rows, ends, touched):
        array.setflags(write=False)
    return valid, band_rows, ends, touched


def element_energies(
    D: np.ndarray, weights: np.ndarray, Xe, Ye, fine_D: np.ndarray, fine_weights: np.ndarray, Zf
) -> np.ndarray:
    """(K,) each element's energy at unit width: ``W (D X)^2 + W (D Y)^2 + W' (D' Z)^2``.

    Summed as squares of derivatives (all terms positive), not as ``X^T A X``,
    whose terms are far larger than their sum and would bury a Newton step's
    change in rounding. ``Xe``, ``Ye`` are (K, p + 1) nodal values; ``Zf`` (K, q + 1) the heights at
    the finer points, with their own differentiation matrix and weights. An
    element of width w has energy ``e / w``.
    """
    product = matmul_for(*Zf.shape)  # the heights' points outnumber the nodes
    dX, dY, dZ = product(Xe, D.T), product(Ye, D.T), product(Zf, fine_D.T)
    return product(dX * dX + dY * dY, weights) + product(dZ * dZ, fine_weights)


def curve_energy(energies: np.ndarray, widths: np.ndarray | None) -> float:
    """The curve's energy from its elements' (:func:`element_energies`): at ``widths`` (K,), or at the best ones.

    The best widths, ``w_k = sqrt(e_k) / sum_j sqrt(e_j)``, give ``(sum_k sqrt(e_k))^2``
    (Cauchy-Schwarz): the squared length where each element has constant speed.
    """
    if widths is None:
        return float(np.sqrt(energies).sum() ** 2)
    return float((energies / widths).sum())


def _cholesky_step(band: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
    """The solve with the lower banded ``band`` (diagonal in row 0), or None where it is not positive definite.

    Lower, not upper: LAPACK's band Cholesky (dpbtrf) updates each column's
    trailing block by a rank-one product (dsyr) of a column of the band, which
    the upper storage strides through and the lower one holds contiguously;
    OpenBLAS hands the strided update to all its threads from a band of 17 on,
    a hand-off per column that made the geodesic 5 to 40 times slower with
    numpy's default threads and hundreds of times beside a busy process
    (issue 25), and keeps the contiguous one on the calling thread (watched up
    to half-bandwidth 57, degree 28, in tests/test_threads.py; from 73 on its
    blocked updates thread again). The same factor, as fast on one thread.
    """
    try:
        factor = cholesky_banded(band, lower=True, check_finite=False)
    except np.linalg.LinAlgError:
        return None
    return cho_solve_banded((factor, True), rhs, check_finite=False)


def _solve(
    newton: np.ndarray, gauss_newton: Callable[[], np.ndarray], rhs: np.ndarray, first_shift: int = 0
) -> tuple[np.ndarray, bool, int]:
    """Newton's step where the Hessian is positive definite, else the Gauss-Newton step.

    Away from the geodesic (a first path across a slope) the energy need not
    be convex. Its Gauss-Newton part ``2 (A + G A G)`` (without the terms in
    the surface's second derivatives) is positive definite, so its step is a
    descent direction of full length, where damping the Hessian until it is
    definite would give a tiny one; near the geodesic the Hessian is definite
    and Newton's step converges quadratically. Between the two, where the
    Hessian is indefinite only slightly, it is shifted by ``mu I`` (mu from
    1e-10 to 1e-4 of its scale), and that step counts as Newton's. Should
    rounding make even the Gauss-Newton matrix fail, it is damped by
    ``mu I``, mu growing a hundredfold from 1e-8 of its scale.

    Parameters
    ----------
    newton : (u + 1, n) float
        The Hessian, lower banded (the diagonal in row 0).
    gauss_newton : callable
        Returns the Gauss-Newton matrix, lower banded (assembled only when Newton's step fails).
    rhs : (n,) float
    first_shift : int
        The index in the shifts to start from (after the unshifted Hessian): a caller
        stepping along one curve starts near the shift that last worked.

    Returns
    -------
    step : (n,) float
    newton : bool
        Whether it is Newton's step (the Hessian was definite, or shifted slightly).
    shift : int
        The index of the shift that made it definite: -1 unshifted, ``len(_HESSIAN_SHIFTS)`` none.
    """
    step = _cholesky_step(newton, rhs)
    if step is not None:
        return step, True, -1
    scale = float(np.max(np.abs(newton[0]))) or 1.0
    for index in range(first_shift, len(_HESSIAN_SHIFTS)):
        shifted = newton.copy()
        shifted[0] += _HESSIAN_SHIFTS[index] * scale
        step = _cholesky_step(shifted, rhs)
        if step is not None:
            return step, True, index
    none = len(_HESSIAN_SHIFTS)
    matrix = gauss_newton()
    scale = float(np.max(np.abs(matrix[0]))) or 1.0
    mu = 0.0
    for _ in range(_DAMPING_TRIES):
        damped = matrix.copy()
        damped[0] += mu
        step = _cholesky_step(damped, rhs)
        if step is not None:
            return step, False, none
        mu = _FIRST_DAMPING * scale if mu == 0.0 else _DAMPING_GROWTH * mu
    return rhs / scale, False, none  # steepest descent, scaled: the damping never made the matrix definite


def _projected_move(X, Y, delta, lower, upper) -> float:
    """How far the full step ``delta`` (interleaved) moves any coordinate once projected into the bounds.

    Converged means a small full step, not a step the line search shortened; and a
    coordinate held at a bound moves nowhere, whatever the sign of its step.
    """
    full_x, full_y = X + delta[0::2], Y + delta[1::2]
    if lower is not None:
        full_x, full_y = np.clip(full_x, lower[0], upper[0]), np.clip(full_y, lower[1], upper[1])
    return max(float(np.max(np.abs(full_x - X))), float(np.max(np.abs(full_y - Y))))


def minimise_energy(
    surface: Surface, curve: SpectralCurve, bounds=None, *, max_steps: int = 50, xtol: float = 1e-8
) -> tuple[SpectralCurve, int, bool]:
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
        no node by more than this relative to the curve's extent. Newton converges quadratically, so the
        nodes are then within about ``xtol**2`` of the optimum and the length, stationary there,
        within about ``xtol**4``.

    Returns
    -------
    curve : SpectralCurve
    steps : int
        Newton steps taken.
    converged : bool
    """
    return EnergyMinimiser(surface, curve, bounds).minimise(max_steps, xtol)


@dataclass(eq=False)
class _Step:
    """One Newton step's linearisation at the nodes: the energy, its gradient and the local Hessians.

    Attributes
    ----------
    energy : float
    gradient : (n,) float
        Interleaved (x, y) node by node.
    local_gradient : (K, 2p + 2) float
        Each element's share of it, interleaved as the local Hessians.
    local : (K, 2p + 2, 2p + 2) float
        The local Hessians (Gauss-Newton part plus the surface's curvature; less the widths' rank-one terms).
    local_gn : (K, 2p + 2, 2p + 2) float
        Their Gauss-Newton part.
    held : (n,) bool
        Coordinates held: the ends, pinned breaks, and those at a bound the descent pushes out of.
    touched : (u + 1, n) bool
        Band entries in a held coordinate's row or column.
    """

    energy: float
    gradient: np.ndarray
    local_gradient: np.ndarray
    local: np.ndarray
    local_gn: np.ndarray
    held: np.ndarray
    touched: np.ndarray


class EnergyMinimiser:
    """The state :func:`minimise_energy` works on: one curve's matrices, layout, bounds and widths.

    Built once per curve (its elements and degree fixed); :meth:`minimise` runs the projected Newton
    steps. The nodes are held relative to the curve's first node (``origin``): far from the origin (UTM
    metres) their differences keep every digit.

    Parameters
    ----------
    surface : Surface
    curve : SpectralCurve
    bounds : (xmin, xmax, ymin, ymax), optional
    """

    def __init__(self, surface: Surface, curve: SpectralCurve, bounds=None) -> None:
        self.surface, self.curve, self.bounds = surface, curve, bounds
        K, p = self.K, self.p = curve.elements, curve.degree
        _, self.D, self.A = spectral_matrices(p)
        self.W = clenshaw_curtis(p)
        # The heights are sampled on finer points than the nodes, so that no step can hop a crest between two.
        q = self.q = round(_HEIGHT_POINTS_PER_DEGREE * p)
        _, self.fine_D, self.fine_A = spectral_matrices(q)
        self.fine_W = clenshaw_curtis(q)
        self.P = interpolation_matrix(p, q)
        # Every (K, <= q + 1) @ (<= q + 1, <= q + 1) product, in calls BLAS keeps on one thread (products.py).
        self.product = matmul_for(K, q + 1)
        self.widths = curve.widths
        # With breaks held on creases, the widths in t are unknowns too (see the module's docstring): each step
        # takes the best ones for its nodes, so the minimum is the shortest curve, not the least energy at
        # these widths (sliding the breaks to their lengths afterwards converged 0.85-fold a slide).
        self.free_widths = bool(curve.pinned.any())
        self._runs(curve)
        self.u, self.rows, self.cols, self.flat, self.n = _band_layout(K, p)
        self.origin = curve.nodes[0].copy()
        self.N = len(curve.nodes)
        self.scale = max(float(np.ptp(curve.nodes, axis=0).max()), np.finfo(float).tiny)
        self.step_h = _HESSIAN_STEP * self.scale
        self._box(bounds)
        self._held_layout(curve)
        self.index = curve.element_index
        self.plane = self.plane_blocks(self.widths)

    def _runs(self, curve: SpectralCurve) -> None:
        """The runs between held breaks, each element's share of its run's width, and which runs are long."""
        # Between two held breaks (a run), the breaks that hold nothing (splits) keep their shares of the run's
        # width: each element's width free, sliding such a break along the curve changes nothing, and Newton's
        # steps there never shrank (on rough bilinear terrain the length had settled to 1e-15 while 724 solves
        # did not). Runs of one element, the most, keep their rank-one terms in the band; longer ones are
        # solved with Woodbury's identity.
        # (K,) the run each element lies in
        run = self.run = np.concatenate([[0], np.cumsum(np.any(curve.pinned, axis=1)[1:-1])]).astype(np.intp)
        self.shares = self.widths / np.bincount(run, self.widths)[run]
        self.long_runs = np.flatnonzero(np.bincount(run) > 1)
        self.alone = np.bincount(run)[run] == 1  # (K,) elements that are a run by themselves

    def _box(self, bounds) -> None:
        """The bounds relative to the origin, per coordinate (interleaved), or None."""
        self.lower = self.upper = None
        if bounds is not None:
            origin = self.origin
            self.lower = np.tile([bounds[0] - origin[0], bounds[2] - origin[1]], self.N)
            self.upper = np.tile([bounds[1] - origin[0], bounds[3] - origin[1]], self.N)

    def _held_layout(self, curve: SpectralCurve) -> None:
        """The coordinates always held (the ends, breaks pinned on creases) and their band entries."""
        K, p = self.K, self.p
        self.valid, self.band_rows, self.ends, self.ends_touched = _end_layout(K, p)
        if self.free_widths:
            # Breaks held on a crease's line (curve.pins) keep that coordinate, as the ends keep both: every
            # element then lies inside one smooth piece of the surface.
            ends = self.ends.copy()
            ends[(2 * p * np.arange(K + 1)[:, None] + np.arange(2)[None, :])[curve.pinned]] = True
            self.ends = ends
            self.ends_touched = self.valid & (ends[self.band_rows] | ends[None, :])

    def plane_blocks(self, widths):
        """The plane part 2 A / w of the x-x and y-y blocks, interleaved as the local Hessians are.

        Returns an array of shape (K, 2p + 2, 2p + 2).
        """
        K, p = self.K, self.p
        plane = np.zeros((K, 2 * (p + 1), 2 * (p + 1)))
        plane[:, 0::2, 0::2] = plane[:, 1::2, 1::2] = 2.0 * self.A[None, :, :] / widths[:, None, None]
        return plane

    def run_energies(self, energies):
        """(runs,) each run's energy at unit width, its elements at their shares."""
        return np.bincount(self.run, energies / self.shares)

    def total(self, energies):
        """The curve's energy from its elements': at the best widths where they are free, else at these."""
        if self.free_widths:
            return curve_energy(self.run_energies(energies), None)
        return curve_energy(energies, self.widths)

    def best_widths(self, energies):
        """(K,) the widths of least energy for these elements' energies, each run's split at its shares."""
        roots = np.sqrt(self.run_energies(energies))
        return self.shares * (roots / roots.sum())[self.run]

    def energies(self, Xe, Ye, Zf):
        """(K,) :func:`element_energies` of the nodal values Xe, Ye and heights Zf."""
        return element_energies(self.D, self.W, Xe, Ye, self.fine_D, self.fine_W, Zf)

    def finished(self, X, Y):
        """The curve at the nodes X, Y (relative), at the best widths where they are free."""
        nodes = np.column_stack([X, Y]) + self.origin
        if not self.free_widths:
            return self.curve.moved(nodes)
        Xe, Ye = X[self.index], Y[self.index]
        widths = self.best_widths(self.energies(Xe, Ye, self.heights(Xe, Ye)))
        breaks = np.r_[0.0, np.cumsum(widths)]
        breaks[-1] = 1.0
        return self.curve.moved(nodes, breaks)

    def fine_points(self, Xe, Ye):
        """(K, q + 1) x and y of the finer points of the elements with nodal values Xe, Ye (relative), where
        the surface is evaluated: in the bounds. The nodes are kept in them, but the polynomial between
        two nodes on a bound bulges past it (a curve along a raster's side left the raster by 8e-5 of it,
        where there are no heights); such an element is split until it stays in (refine's overshoot)."""
        bounds, origin = self.bounds, self.origin
        xf, yf = self.product(Xe, self.P.T) + origin[0], self.product(Ye, self.P.T) + origin[1]
        if bounds is not None:
            xf, yf = np.clip(xf, bounds[0], bounds[1]), np.clip(yf, bounds[2], bounds[3])
        return xf, yf

    def heights(self, Xe, Ye):
        """(K, q + 1) heights at the finer points of the elements with nodal values Xe, Ye (relative).

        Not checked for finiteness: a trial step onto impassable terrain (a raster's no-data, NaN) has
        infinite energy, and the line search shortens it.
        """
        return evaluate_height(self.surface, *self.fine_points(Xe, Ye), finite=False)

    def linearised(self, X, Y) -> _Step:
        """The energy at the nodes X, Y (relative), its gradient and local Hessians, and what is held.

        Where the widths are free, they (and the plane blocks) are first set to the best ones for these nodes.
        """
        K, p, q, n, N, P, product = self.K, self.p, self.q, self.n, self.N, self.P, self.product
        D, W, fine_D, fine_W, index = self.D, self.W, self.fine_D, self.fine_W, self.index
        Xe, Ye = X[index], Y[index]
        xf, yf = self.fine_points(Xe, Ye)
        Zf = evaluate_height(self.surface, xf, yf)
        energies = self.energies(Xe, Ye, Zf)
        energy = self.total(energies)
        if self.free_widths:
            self.widths = self.best_widths(energies)
            self.plane = self.plane_blocks(self.widths)
        widths = self.widths
        gx, gy = evaluate_gradient(self.surface, xf, yf)
        hxx, hxy, hyy = evaluate_hessian(self.surface, xf, yf, step=self.step_h)
        # A u / w = D^T (W * D u) / w: derivatives first, so that offsets in u cancel exactly.
        AX, AY = (product(W * product(v, D.T), D) / widths[:, None] for v in (Xe, Ye))
        AZ = product(fine_W * product(Zf, fine_D.T), fine_D) / widths[:, None]  # (K, q + 1)
        local_gradient = np.empty((K, 2 * (p + 1)))  # interleaved as the local Hessians
        local_gradient[:, 0::2] = 2 * (AX + product(gx * AZ, P))
        local_gradient[:, 1::2] = 2 * (AY + product(gy * AZ, P))
        gradient = np.empty(n)
        gradient[0::2] = np.bincount(index.ravel(), local_gradient[:, 0::2].ravel(), minlength=N)
        gradient[1::2] = np.bincount(index.ravel(), local_gradient[:, 1::2].ravel(), minlength=N)
        # Local Hessians, node values (x, y) interleaved: Gauss-Newton 2 A / w + 2 J^T A' J / w with
        # J = [diag(dz/dx) P, diag(dz/dy) P] (the heights' Jacobian), plus the surface's curvature
        # 2 P^T diag(z_cd A' Z / w) P for each pair (c, d). Batched matrix products, one per kind.
        J: np.ndarray = np.empty((K, q + 1, p + 1, 2))  # column 2 a + c: dz/dc times node a's interpolation weight
        np.multiply(gx[:, :, None], P, out=J[..., 0])
        np.multiply(gy[:, :, None], P, out=J[..., 1])
        J = J.reshape(K, q + 1, 2 * (p + 1))
        local_gn = (np.swapaxes(J, 1, 2) * (2.0 / widths)[:, None, None]) @ (self.fine_A @ J)
        local_gn += self.plane
        weights = np.stack([hxx, hyy, hxy]) * (2.0 * AZ)  # (3, K, q + 1)
        xx, yy, xy = (P.T * weights[:, :, None, :]) @ P  # each (K, p + 1, p + 1)
        local = local_gn.copy()
        local[:, 0::2, 0::2] += xx
        local[:, 1::2, 1::2] += yy
        local[:, 0::2, 1::2] += xy
        local[:, 1::2, 0::2] += xy
        if self.free_widths:
            # The best widths move with the nodes. Eliminated (a Schur complement, their sum fixed), they take
            # g_r g_r^T / (2 E w_r) off for each run r (g_r its gradient, w_r its width, E the energy), and
            # add G G^T / 2E, G the whole gradient (below). A run of one element keeps its term in the band.
            alone = self.alone
            local[alone] -= (
                local_gradient[alone, :, None]
                * local_gradient[alone, None, :]
                / (2.0 * energy * widths[alone])[:, None, None]
            )
        held = self.ends.copy()
        lower, upper = self.lower, self.upper
        if lower is not None:
            position = np.empty(n)
            position[0::2], position[1::2] = X, Y
            # Held: at a bound, with the descent direction -gradient pointing out of the box.
            held |= ((position <= lower) & (gradient > 0)) | ((position >= upper) & (gradient < 0))
        touched = (
            self.ends_touched
            if lower is None or held.sum() == self.ends.sum()
            else self.valid & (held[self.band_rows] | held[None, :])
        )
        return _Step(energy, gradient, local_gradient, local, local_gn, held, touched)

    def banded(self, blocks, touched, held):
        """The global matrix of the local ``blocks``, lower banded, held coordinates' rows and columns unit."""
        u, n, flat = self.u, self.n, self.flat
        band = np.bincount(flat, blocks[:, self.rows, self.cols].ravel(), minlength=(u + 1) * n).reshape(u + 1, n)
        band[touched] = 0.0
        band[0, held] = 1.0
        return band

    def direction(self, step: _Step, first_shift: int):
        """The step's direction: Newton's (or Gauss-Newton's), the widths eliminated where they are free.

        Returns
        -------
        delta : (n,) float
        newton_step : bool
        shift : int
            As :func:`_solve` returns them.
        gauss_newton : callable
            The Gauss-Newton matrix, banded, assembled on first call.
        rhs : (n,) float
        """
        held, n, N, index = step.held, self.n, self.N, self.index
        rhs = np.where(held, 0.0, -step.gradient)
        # The Gauss-Newton matrix is assembled only where it is used: Newton's step failed, or is small.
        gauss_newton = lru_cache(maxsize=1)(lambda: self.banded(step.local_gn, step.touched, held))
        if not self.free_widths:
            delta, newton_step, shift = _solve(
                self.banded(step.local, step.touched, held), gauss_newton, rhs, first_shift
            )
            return delta, newton_step, shift, gauss_newton, rhs
        # The rank-one terms outside the band, + G G^T / 2E and - g_r g_r^T / (2 E w_r) for the longer
        # runs, by Woodbury's identity: one factorisation, a solve for each.
        energy, widths, local_gradient = step.energy, self.widths, step.local_gradient
        terms = [rhs / np.sqrt(2.0 * energy)]
        for r in self.long_runs:  # few: runs are split elements between two crossings
            members = np.flatnonzero(self.run == r)
            vector = np.zeros(n)
            for c in (0, 1):
                vector[c::2] = np.bincount(index[members].ravel(), local_gradient[members, c::2].ravel(), minlength=N)
            terms.append(np.where(held, 0.0, vector) / np.sqrt(2.0 * energy * widths[members].sum()))
        V = np.column_stack(terms)
        signs = np.r_[1.0, -np.ones(len(self.long_runs))]
        solved_all, newton_step, shift = _solve(
            self.banded(step.local, step.touched, held), gauss_newton, np.column_stack([rhs, V]), first_shift
        )
        y, Z = solved_all[:, 0], solved_all[:, 1:]
        if not newton_step:  # the Gauss-Newton matrix, definite: only its definite rank-one term
            V, Z, signs = V[:, :1], Z[:, :1], signs[:1]
        delta = y - Z @ np.linalg.solve(np.diag(signs) + V.T @ Z, V.T @ y)
        return delta, newton_step, shift, gauss_newton, rhs

    def along(self, X, Y, delta, alpha):
        """The nodes a step ``alpha`` along delta, projected into the bounds, and their energy."""
        lower, upper, index = self.lower, self.upper, self.index
        Xn, Yn = X + alpha * delta[0::2], Y + alpha * delta[1::2]
        if lower is not None:
            assert upper is not None  # the bounds set both or neither
            Xn, Yn = np.clip(Xn, lower[0], upper[0]), np.clip(Yn, lower[1], upper[1])
        Xne, Yne = Xn[index], Yn[index]
        trial = self.total(self.energies(Xne, Yne, self.heights(Xne, Yne)))
        return Xn, Yn, trial if np.isfinite(trial) else np.inf

    def minimise(self, max_steps: int = 50, xtol: float = 1e-8) -> tuple[SpectralCurve, int, bool]:
        """Projected Newton steps from the curve's nodes: what :func:`minimise_energy` returns."""
        X, Y = self.curve.nodes[:, 0] - self.origin[0], self.curve.nodes[:, 1] - self.origin[1]
        first_shift = 0
        for step in range(1, max_steps + 1):
            linear = self.linearised(X, Y)
            delta, newton_step, shift, gauss_newton, rhs = self.direction(linear, first_shift)
            # The next step starts one shift below this one's: the Hessian changes little from step to step, and
            # trying every shift where none works cost 8 failed factorisations a step (a third of the time).
            first_shift = min(max(shift - 1, 0), len(_HESSIAN_SHIFTS) - 1)
            delta, moved = self._checked(X, Y, delta, linear.held, gauss_newton, rhs, xtol)
            outcome = self._line_search(X, Y, delta, linear.energy, newton_step, moved, xtol)
            if outcome[2] is not None:
                Xn, Yn, converged = outcome
                return self.finished(Xn, Yn), step, converged
            X, Y = outcome[0], outcome[1]
            if moved <= xtol:
                return self.finished(X, Y), step, True
        return self.finished(X, Y), max_steps, False

    def _checked(self, X, Y, delta, held, gauss_newton, rhs, xtol):
        """The step with held coordinates zeroed, and how far it moves (relative); a small Newton step is
        checked against the Gauss-Newton one."""
        lower, upper, scale = self.lower, self.upper, self.scale
        delta[held] = 0.0
        moved = _projected_move(X, Y, delta, lower, upper) / scale
        if moved <= xtol:
            # A small Newton step proves nothing where the second derivatives are huge (central
            # differences across a crease): the Gauss-Newton step, free of them, must be small too.
            check, _, _ = _solve(gauss_newton(), gauss_newton, rhs)
            check[held] = 0.0
            checked = _projected_move(X, Y, check, lower, upper) / scale
            if checked > xtol:
                delta, moved = check, checked
        return delta, moved

    def _line_search(self, X, Y, delta, energy, newton_step, moved, xtol):
        """The nodes after a backtracking line search along ``delta`` (lengthened where Gauss-Newton's step
        was short): ``(X, Y, None)`` to go on, or ``(X, Y, False)`` where the solve stops unsettled."""
        alpha = 1.0
        for _ in range(_LINE_SEARCH_HALVINGS):  # backtracking line search on the energy, projected
            Xn, Yn, reached = self.along(X, Y, delta, alpha)
            if reached <= energy * (1 + _ENERGY_ROUNDING):
                break
            alpha *= 0.5
        if not np.isfinite(reached):  # every trial left passable terrain: the curve stays, unsettled
            return X, Y, False
        if self.free_widths and alpha < _CREASE_STEP:
            # A short step across creases: the curve has entered other cells, where its elements are no longer
            # one polynomial piece each. Its caller cuts them there (creases.follow_creases) and solves again.
            return Xn, Yn, False
        if alpha == 1.0 and not newton_step and moved > xtol:  # a step small enough to stop on stays so
            # The Gauss-Newton step ignores the negative curvature that made Newton's fail: it is often
            # far too short. Longer steps are tried while they lower the energy further.
            for _ in range(_LINE_SEARCH_DOUBLINGS):
                alpha *= 2.0
                Xt, Yt, trial = self.along(X, Y, delta, alpha)
                if trial >= reached:
                    break
                Xn, Yn, reached = Xt, Yt, trial
        return Xn, Yn, None
