"""A damped Newton polish of a polyline's F-length (the switchback geodesic's), its ends fixed, in a box.

The F-length of a polyline (:mod:`rmdijkstra.geodesic.switchbacks`) is a sum over its segments
``a -> b`` of Gauss-Legendre quadratures of ``F(x, d)``, ``d = b - a``, ``x = a + t d``, with

    F = max(s, q),   s = sqrt(|d|^2 + r^2)  (the surface speed),   q = max(r / sin(up), -r / sin(down)),

``r = grad z(x) . d`` the rise. F has a kink where a segment turns steeper than the limit (and q one where
the rise changes sign, where s is the larger by far). Both are rounded off over a width ``w`` per segment
(``smoothing`` times its plane length at the polish's start, held through it):
``|r| ~ sqrt(r^2 + (w sin)^2)`` in q (``sin`` the smaller limit's), then
``max(s, q) ~ (s + q + sqrt((s - q)^2 + w^2)) / 2``. Each is at least what it rounds and at most ``w / 2``
and ``w`` more, so ``F <= F_w <= F + 3 w / 2`` pointwise and, at the smoothed minimiser ``x_w`` (to
``eps``) with ``x*`` the unsmoothed one near it,

    F(x_w) <= F_w(x_w) <= F_w(x*) + eps <= F(x*) + eps + 3 smoothing L / 2

(``L`` the start's plane length; the weights sum to one per segment): :func:`smoothing_bound`.

Each segment couples its two vertices only: with the inner vertices ordered (x, then y) the Hessian is
banded, half-bandwidth 3, and a Newton step costs O(m). Per point, in ``(d, r)``, it is the rounded max's
rank-one part ``w^2 / (2 G^3) (grad q - grad s)(grad q - grad s)^T`` (``G = sqrt((s - q)^2 + w^2)``),
``f_s`` times the speed's (a norm's), ``f_q`` times q's second derivative in r; then, through ``(a, b)``,
``f_r`` times the rise's own second derivatives: ``H`` (the surface's Hessian) and ``T[d]``, its derivative
along ``d`` (third derivatives of z), by central differences of ``H`` a small fraction of the segment along
it (the points stay on the segment, so in the box). The gradient and Hessian are exact but for ``T``'s
differences (tests/test_polish.py checks both by differences).

The solver (:func:`minimise`) is Levenberg-Marquardt: ``(H + lambda I) p = -g`` by a banded Cholesky
(lower storage: :func:`~rmdijkstra.geodesic.energy._cholesky_step`), lambda by Nielsen's rule, a step the
model predicted well tried doubled while F falls (a nearly flat valley: vertices that slide), a refused one
halved before lambda is raised (a kink crossed part-way). The box enters as in Bertsekas' projected Newton
method: a coordinate on a bound that the gradient pushes outwards is held, the step is projected into it.

The rounding is narrowed stage by stage (:data:`SMOOTHINGS`), each stage starting from the last one's answer
moved along the tangent of the answers' path (a predictor: :func:`_predicted_start`); without it a stage
narrowed tenfold crawled through hundreds of steps, its points left outside the band they sat in.

Stopping rule (a stage): Newton's step (the Hessian shifted just enough to be definite), projected into the
box, predicts a decrease below :data:`CONVERGED` of F; or F is flat to rounding (the gradient, moved a
segment's length, changes it by less than :data:`ROUNDING` of F); or no damping lowers F and the model's
decrease along the gradient is below that rounding. A polish stopped by its iteration limit, or by a step
no damping makes lower F while the gradient still promises more, is **not converged**, and says so.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..costs.switchback import F_QUADRATURE, _sines
from ..metric import gauss_legendre
from ..surfaces.protocol import evaluate_gradient, evaluate_hessian
from .energy import _cholesky_step

__all__ = [
    "Minimised",
    "SegmentTerms",
    "smoothed_f_length",
    "smoothing_bound",
    "segment_terms",
    "minimise",
    "polish",
    "CONVERGED",
    "STAGE_CONVERGED",
    "SMOOTHINGS",
    "WARM_SMOOTHINGS",
]

#: The polish is converged when Newton's step's predicted decrease is below this fraction of F: four orders
#: below the differences of the polish levels the error is estimated from (1e-4 of F on one-peak at 10
#: degrees). Nearer F's rounding (1e-10) the last stages crawled, the kink's bands gaining and losing points
#: a few at a time: 1000 steps at one-peak's first level at resolution 25, not converged, 3 s instead of 0.3.
CONVERGED = 1e-8
#: A polish no damped step lowers is converged where the model's decrease along the gradient is below this
#: fraction of F (its rounding, summed over hundreds of segments, is about 1e-15 of it).
ROUNDING = 1e-13
#: The smoothing stages before the last are solved to this (each only starts the next).
STAGE_CONVERGED = 1e-8
#: The kink's widths, relative to each segment's plane length, in turn, from a lattice path (wider ones led
#: to higher minima: 15.27651 at one-peak's first level from 1e-1, 15.27531 from 1e-2); the last leaves the
#: F-length within 1.5e-7 of the plane length above the true minimum's (:func:`smoothing_bound`).
SMOOTHINGS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7)
#: From a polished path cut finer (near its answer): from narrower widths (1e-2 moved one-peak's third level
#: off, above its second), narrowed more gently (tenfold crawled: hundreds of steps a stage).
WARM_SMOOTHINGS = (3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 1e-7)
#: Newton iterations at most in each stage.
STAGE_ITERATIONS = 100
#: ... and in the last, whose answer is the polish's.
LAST_ITERATIONS = 1000
#: The steps' damping starts at this fraction of the Hessian's scale (its free diagonal's median: the kinks'
#: bands make a few entries stiffer by their narrowness), is never below the smallest, and grows while steps are
#: refused (Nielsen's rule), up to the largest (then the polish gives up: not converged).
FIRST_DAMPING, SMALLEST_DAMPING, LARGEST_DAMPING = 1e-6, 1e-14, 1e8
# Newton's step for the stopping rule: the Hessian shifted by the first of these fractions of its largest
# diagonal entry that makes it definite (it is singular where vertices slide along a straight stretch).
_NEWTON_SHIFTS = 10.0 ** np.arange(-14.0, -3.0, 2.0)
# A step whose actual decrease is below this share of the predicted one is refused; one above the second share
# is tried doubled, up to _EXTENSIONS times, while F keeps falling.
_POOR_STEP, _GOOD_STEP = 0.1, 0.9
_EXTENSIONS = 20
# The tangent of the stages' answers: the gradient's derivative in the widths' scale by a forward difference of
# this step, and the Hessian shifted by this fraction of its scale (it may be singular: vertices that slide).
_TANGENT_STEP, _TANGENT_DAMPING = 1e-4, 1e-8
# A refused step is halved this many times before the damping is raised.
_BACKTRACKS = 3
#: T[d] (the surface's Hessian's derivative along a segment) by central differences this fraction of the
#: segment along it: truncation about 1e-8 of T, rounding about 1e-12 of H over the step (analytic H).
THIRD_DERIVATIVE_STEP = 1e-4
# The lower-banded positions of a segment's 4 x 4 block (its two vertices' x, y): (offset, column) pairs.
_LOWER = [(p, q) for q in range(4) for p in range(q, 4)]


@dataclass(frozen=True)
class SegmentTerms:
    """The smoothed F-length of a polyline, its gradient and its segments' Hessian blocks.

    Attributes
    ----------
    value : float
    gradient : (m, 2) float
        With respect to every vertex.
    blocks : (m - 1, 4, 4) float
        Each segment's Hessian in its vertices' coordinates ``(a_x, a_y, b_x, b_y)``.
    """

    value: float
    gradient: np.ndarray
    blocks: np.ndarray


@dataclass(frozen=True)
class Minimised:
    """What :func:`minimise` or :func:`polish` found.

    Attributes
    ----------
    vertices : (m, 2) float
        The polyline, its ends as given.
    converged : bool
        Whether the last stage met its stopping rule (:data:`CONVERGED`), or, where it did not, a wider one
        did (:func:`polish` then keeps that stage's answer, or the last one where its F is lower, with that
        stage's proven bound as ``excess``).
    iterations : int
        Newton steps taken, every stage.
    evaluations : int
        Objective evaluations (with or without derivatives), every stage.
    remaining : float
        How much lower the objective may be near by, estimated where it stopped: Newton's predicted decrease
        (the gradient's, where no step lowered it; 0 where it is flat to rounding; inf where not converged).
    excess : float
        (:func:`polish`) The rounding's own excess over F at the answer, ``F_w - F``: how far the rounding
        moves the minimum's F-length, estimated (:func:`smoothing_bound` bounds it).
    """

    vertices: np.ndarray
    converged: bool
    iterations: int
    evaluations: int
    remaining: float = np.inf
    excess: float = 0.0


def smoothing_bound(vertices: np.ndarray, smoothings=SMOOTHINGS) -> float:
    """How far above the unsmoothed minimum's F-length a polish of ``vertices`` (m, 2), its start, with the
    last of ``smoothings`` can leave it: ``3 smoothing L / 2`` (module docstring), L the plane length."""
    return 1.5 * smoothings[-1] * float(np.hypot(*np.diff(vertices, axis=0).T).sum())


def _points(vertices):
    """The segments' quadrature points (E, Q, 2), their directions (E, 1, 2), nodes (Q,) and weights (Q,)."""
    t, w = gauss_legendre(F_QUADRATURE)
    a, d = vertices[:-1], np.diff(vertices, axis=0)
    return a[:, None, :] + t[None, :, None] * d[:, None, :], d[:, None, :], t, w


def _rounded(rise, d, limit, widths):
    """Per point ((E, Q) each): the speed s, the rounded max f of s and the switchbacks' cost q, and the
    derivatives f_q (= 1 - f_s), f_ss (= f_qq = -f_sq), q_r and q_rr (module docstring)."""
    up, down = _sines(limit)
    speed = np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2 + rise**2)
    width = np.broadcast_to(np.asarray(widths, float).reshape(-1, 1) if np.ndim(widths) else widths, rise.shape)
    # q = max(r / up, -r / down) with |r| rounded to sqrt(r^2 + (w sin)^2): smooth where the rise changes sign
    # (there q is about w, and s, at least |d|, is the larger by far: the rounding barely shows).
    steep, gentle = 0.5 * (1 / up - 1 / down), 0.5 * (1 / up + 1 / down)
    flat = width * min(up, down)
    level = np.hypot(rise, flat)
    switchback = steep * rise + gentle * level
    gap = np.hypot(speed - switchback, width)
    with np.errstate(invalid="ignore", divide="ignore"):
        on_switchback = np.where(gap > 0, 0.5 * (1 - (speed - switchback) / gap), (switchback > speed).astype(float))
        bend = np.where(gap > 0, 0.5 * width**2 / gap**3, 0.0)
        q_r = steep + gentle * np.where(level > 0, rise / level, np.sign(rise))
        q_rr = np.where(level > 0, gentle * flat**2 / level**3, 0.0)
    return speed, 0.5 * (speed + switchback + gap), on_switchback, bend, q_r, q_rr


def smoothed_f_length(vertices: np.ndarray, surface, limit, widths) -> float:
    """The polyline's (m, 2) F-length with its kink rounded off over ``widths`` (a float, or (m - 1,), one a
    segment; 0: F itself); ``inf`` where it enters impassable terrain (a raster's no-data, where the gradient is
    not finite): a trial step there is no decrease, and the line search shortens it."""
    x, d, _, w = _points(vertices)
    gx, gy = evaluate_gradient(surface, x[..., 0], x[..., 1], finite=False)
    if not (np.isfinite(gx).all() and np.isfinite(gy).all()):
        return np.inf
    rise = gx * d[..., 0] + gy * d[..., 1]
    return float((_rounded(rise, d, limit, widths)[1] @ w).sum())


def segment_terms(vertices: np.ndarray, surface, limit, widths) -> SegmentTerms:
    """The smoothed F-length of the polyline ``vertices`` (m, 2), its gradient and Hessian blocks (module docstring).

    Parameters
    ----------
    vertices : (m, 2) float
    surface : Surface
    limit : SlopeLimit
    widths : float or (m - 1,) float
        The kink's width (a length) on each segment; 0 is F itself (its Hessian then has no part from the kink).

    Returns
    -------
    SegmentTerms
    """
    x, d, t, weights = _points(vertices)
    step = THIRD_DERIVATIVE_STEP * d
    around = np.stack([x, x + step, x - step])
    gx, gy = evaluate_gradient(surface, x[..., 0], x[..., 1])
    # Not checked: a point a step off the path may lie in a raster's no-data. The model there has no curvature
    # (H and its derivative T are 0 where not finite); the values and slopes it is built on are the path's own.
    hxx, hxy, hyy = (np.asarray(h) for h in evaluate_hessian(surface, around[..., 0], around[..., 1], finite=False))
    hessian = np.stack([np.stack([hxx, hxy], -1), np.stack([hxy, hyy], -1)], -1)  # (3, E, Q, 2, 2)
    H, T = hessian[0], (hessian[1] - hessian[2]) / (2 * THIRD_DERIVATIVE_STEP)  # T[d]: along d already
    H, T = np.where(np.isfinite(H), H, 0.0), np.where(np.isfinite(T), T, 0.0)
    g = np.stack([gx, gy], -1)  # (E, Q, 2)
    dd = np.broadcast_to(d, g.shape)
    rise = np.einsum("eqi,eqi->eq", g, dd)
    s, f, on_switchback, bend, c, c_r = _rounded(rise, d, limit, widths)
    on_speed = 1 - on_switchback
    # Gradient in (d, r): f_s ds + f_q dq.
    f_d = (on_speed / s)[..., None] * dd
    f_r = on_speed * rise / s + on_switchback * c
    Hd = np.einsum("eqij,eqj->eqi", H, dd)
    r_a, r_b = (1 - t)[None, :, None] * Hd - g, t[None, :, None] * Hd + g
    gradient = np.zeros_like(vertices)
    gradient[:-1] += np.einsum("q,eqi->ei", weights, -f_d + f_r[..., None] * r_a)
    gradient[1:] += np.einsum("q,eqi->ei", weights, f_d + f_r[..., None] * r_b)
    # Hessian in (d_x, d_y, r): f_ss (grad q - grad s)(...)^T, f_s times the speed's (a norm's), f_q q_rr.
    z = np.concatenate([dd, rise[..., None]], -1) / s[..., None]  # (E, Q, 3): grad s
    apart = -z
    apart[..., 2] += c
    K = bend[..., None, None] * apart[..., :, None] * apart[..., None, :]
    K += (on_speed / s)[..., None, None] * (np.eye(3) - z[..., :, None] * z[..., None, :])
    K[..., 2, 2] += on_switchback * c_r
    # (d, r) as functions of (a, b): P = [[-I, I], [v^T]] (3 x 4) with v = (r_a, r_b), so with K = [[A, k], [k^T, c]]
    # P^T K P = [[A, -A], [-A, A]] + u v^T + v (u + c v)^T, u = (-k, k): written out, a three-operand einsum
    # over every point was half the polish's time. Then the rise's own second derivatives.
    v = np.concatenate([r_a, r_b], -1)  # (E, Q, 4)
    k = K[..., :2, 2]
    u = np.concatenate([-k, k], -1)
    local = u[..., :, None] * v[..., None, :] + v[..., :, None] * (u + K[..., 2, 2, None] * v)[..., None, :]
    A = K[..., :2, :2]
    local[..., :2, :2] += A
    local[..., :2, 2:] -= A
    local[..., 2:, :2] -= A
    local[..., 2:, 2:] += A
    tt = t[None, :, None, None]
    rise_ab = tt * (1 - tt) * T + (1 - 2 * tt) * H
    fr = f_r[..., None, None]
    local[..., :2, :2] += fr * ((1 - tt) ** 2 * T - 2 * (1 - tt) * H)
    local[..., :2, 2:] += fr * rise_ab
    local[..., 2:, :2] += fr * np.swapaxes(rise_ab, -1, -2)
    local[..., 2:, 2:] += fr * (tt**2 * T + 2 * tt * H)
    return SegmentTerms(float((f @ weights).sum()), gradient, np.einsum("q,eqij->eij", weights, local))


def _banded(blocks: np.ndarray, held: np.ndarray) -> np.ndarray:
    """The inner vertices' Hessian, lower banded (4, 2n), from the segments' ``blocks`` (m - 1, 4, 4); the
    held coordinates' (2n,) rows and columns those of the identity."""
    m = len(blocks) + 1
    band = np.zeros((4, 2 * m))
    columns = 2 * np.arange(m - 1)
    for p, q in _LOWER:  # (the ten lower entries of the 4 x 4 block, each for every segment at once)
        band[p - q, columns + q] += blocks[:, p, q]
    band = band[:, 2:-2].copy()
    n = band.shape[1]
    for offset in range(4):  # clear the held rows and columns
        rows = np.arange(n - offset) + offset
        band[offset, : n - offset][held[rows] | held[: n - offset]] = 0.0
    band[0, held] = 1.0
    return band


def _quadratic(blocks: np.ndarray, step: np.ndarray) -> float:
    """``step^T H step`` for the inner vertices' ``step`` (n, 2) and the segments' Hessian ``blocks``."""
    full = np.vstack([np.zeros((1, 2)), step, np.zeros((1, 2))])
    local = np.hstack([full[:-1], full[1:]])  # (m - 1, 4)
    return float(np.einsum("ei,ei->", local, np.einsum("eij,ej->ei", blocks, local)))


def minimise(
    terms: Callable[[np.ndarray], SegmentTerms],
    value: Callable[[np.ndarray], float],
    vertices: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    tolerance: float = CONVERGED,
    iterations: int = STAGE_ITERATIONS,
) -> Minimised:
    """The polyline ``vertices`` (m, 2) with its inner vertices moved to the least ``value``, in the box.

    Parameters
    ----------
    terms : callable
        ``terms(vertices)``: the objective, its gradient and its segments' Hessian blocks (:class:`SegmentTerms`).
    value : callable
        ``value(vertices)``: the objective alone (float), for the trial steps.
    vertices : (m, 2) float
        The start; its ends stay.
    lower, upper : (2,) float
        The box, ``(xmin, ymin)`` and ``(xmax, ymax)``.
    tolerance : float
        Converged where a step's predicted decrease is below this fraction of the objective.
    iterations : int
        Newton steps at most.

    Returns
    -------
    Minimised
    """
    vertices = np.array(vertices, float)
    if len(vertices) <= 2:
        return Minimised(vertices, True, 0, 0, 0.0)
    low = np.broadcast_to(lower, vertices[1:-1].shape).ravel()
    high = np.broadcast_to(upper, vertices[1:-1].shape).ravel()
    at, damping, growth = terms(vertices), FIRST_DAMPING, 2.0
    evaluations = 1
    for iteration in range(iterations):
        x, g = vertices[1:-1].ravel(), at.gradient[1:-1].ravel()
        held = ((x <= low) & (g > 0)) | ((x >= high) & (g < 0))
        band = _banded(at.blocks, held)
        free = band[0, ~held]
        rhs = np.where(held, 0.0, -g)
        flat = _first_order(vertices, rhs) <= ROUNDING * abs(at.value)
        remaining = 0.0 if flat else _newton_decrease(band, held, rhs, at, g, x, low, high)
        if remaining <= tolerance * abs(at.value):
            return Minimised(vertices, True, iteration, evaluations, remaining)
        scale = float(np.median(np.abs(free))) if free.size else 1.0
        while True:
            step = _damped_step(band, held, rhs, damping * (scale or 1.0))
            if step is None:  # not definite: more damping
                damping, growth = damping * growth, 2 * growth
                if damping > LARGEST_DAMPING:
                    return Minimised(vertices, False, iteration, evaluations)
                continue
            found, tries, ratio = _searched(value, vertices, at, g, step, low, high)
            evaluations += tries
            if found is not None:
                # Nielsen's update: less damping the better the model predicted the decrease.
                damping = max(damping * max(1 / 3, 1 - (2 * ratio - 1) ** 3), SMALLEST_DAMPING)
                growth = 2.0
                vertices = found
                at = terms(vertices)
                evaluations += 1
                break
            damping, growth = damping * growth, 2 * growth
            if damping > LARGEST_DAMPING:  # no damping lowers it: stationary to rounding, or not converged
                left = min(_cauchy_decrease(at, rhs), _first_order(vertices, rhs))
                stationary = left <= ROUNDING * abs(at.value)
                return Minimised(vertices, stationary, iteration, evaluations, left if stationary else np.inf)
    return Minimised(vertices, False, iterations, evaluations)


def _first_order(vertices: np.ndarray, rhs: np.ndarray) -> float:
    """What moving every free coordinate by the polyline's longest segment changes F by, to first order:
    ``|g|_1`` times it. Below F's rounding, F is flat to rounding here (a path steeper than the limit
    everywhere on a plane costs ``dz / sin`` wherever it runs; its Hessian is rounding too)."""
    return float(np.abs(rhs).sum()) * float(np.hypot(*np.diff(vertices, axis=0).T).max())


def _cauchy_decrease(at: SegmentTerms, rhs: np.ndarray) -> float:
    """The quadratic model's least value along the projected gradient ``-rhs`` (2n,): ``|g|^4 / (2 g^T H g)``,
    inf where the model is not convex along it. Below F's rounding, the gradient is zero to rounding at the
    Hessian's scale (however Newton's step, on a Hessian as ill-conditioned as a narrow kink makes it, misjudges
    the valleys)."""
    curvature = _quadratic(at.blocks, rhs.reshape(-1, 2))
    if curvature <= 0:
        return np.inf
    return float(rhs @ rhs) ** 2 / (2 * curvature)


def _newton_decrease(band, held, rhs, at, g, x, low, high) -> float:
    """The quadratic model's decrease at Newton's step, projected into the box (the Hessian shifted by the
    least of :data:`_NEWTON_SHIFTS` of its largest diagonal entry that makes it definite): the stopping rule's
    measure, whatever the damping of the steps taken; inf where no shift makes it definite, or the model
    rises along it (not at a minimum)."""
    largest = float(np.max(np.abs(band[0]))) or 1.0
    for shift in _NEWTON_SHIFTS:
        step = _damped_step(band, held, rhs, shift * largest)
        if step is not None:
            taken = (np.clip(x + step, low, high) - x).reshape(-1, 2)
            decrease = _predicted(at, g, taken)
            return decrease if decrease >= 0 else np.inf
    return np.inf


def _damped_step(band: np.ndarray, held: np.ndarray, rhs: np.ndarray, shift: float) -> np.ndarray | None:
    """The solve of ``(H + shift I) p = rhs`` on the free coordinates (the held ones' rows are unit), or None."""
    shifted = band.copy()
    shifted[0, ~held] += shift
    return _cholesky_step(shifted, rhs)


def _predicted(at: SegmentTerms, g: np.ndarray, taken: np.ndarray) -> float:
    """The quadratic model's decrease for the inner vertices' step ``taken`` (n, 2) (``g`` their gradient, 2n)."""
    return -(float(g @ taken.ravel()) + 0.5 * _quadratic(at.blocks, taken))


def _searched(value, vertices, at, g, step, low, high):
    """A step along ``step`` (2n,) from ``vertices`` that lowers ``value`` by at least :data:`_POOR_STEP` of
    the model's decrease: the full step (doubled while the model holds and F keeps falling, up to
    :data:`_EXTENSIONS` times), else halved up to :data:`_BACKTRACKS` times (a kink crossed part-way).

    Returns
    -------
    (the polyline, or None where no length lowered F enough; the evaluations made; the ratio of the decrease
    to the model's at the step taken)
    """
    x = vertices[1:-1].ravel()

    def tried(length):
        moved = np.clip(x + length * step, low, high).reshape(-1, 2)
        trial = np.vstack([vertices[:1], moved, vertices[-1:]])
        predicted = _predicted(at, g, moved - vertices[1:-1])
        decrease = at.value - value(trial)
        return trial, decrease, predicted

    trial, decrease, predicted = tried(1.0)
    tries = 1
    if predicted > 0 and decrease >= _POOR_STEP * predicted:
        ratio = decrease / predicted
        if ratio >= _GOOD_STEP:  # the model holds: the step may be far too short (a nearly flat valley)
            for doubling in range(1, _EXTENSIONS + 1):
                longer, more, _ = tried(2.0**doubling)
                tries += 1
                if not more > decrease:
                    break
                trial, decrease = longer, more
        return trial, tries, ratio
    for halving in range(1, _BACKTRACKS + 1):
        trial, decrease, predicted = tried(0.5**halving)
        tries += 1
        if predicted > 0 and decrease >= _POOR_STEP * predicted:
            return trial, tries, decrease / predicted
    return None, tries, 0.0


def polish(
    vertices: np.ndarray,
    surface,
    limit,
    bounds,
    smoothings=SMOOTHINGS,
    iterations: int = STAGE_ITERATIONS,
    penalty: Callable[[np.ndarray], SegmentTerms] | None = None,
    last_iterations: int = LAST_ITERATIONS,
) -> Minimised:
    """The polyline ``vertices`` (m, 2) with its inner vertices moved to the least smoothed F-length, in
    ``bounds`` (xmin, xmax, ymin, ymax), the kink rounded off by ``smoothings`` in turn, each stage from the
    last; converged if the last stage is (to :data:`CONVERGED`; the others to :data:`STAGE_CONVERGED`).

    ``penalty(vertices)``, where given, is added to the objective (its value, gradient and blocks).
    """
    lower, upper = np.array([bounds[0], bounds[2]], float), np.array([bounds[1], bounds[3]], float)
    base = np.hypot(*np.diff(vertices, axis=0).T)  # the kink's widths are these lengths' fractions
    steps = evaluations = 0
    before, found = None, Minimised(vertices, True, 0, 0, 0.0)
    fallback = None  # the narrowest stage that converged: (its answer, its bound above F's minimum)
    start = vertices
    for index, smoothing in enumerate(smoothings):
        terms, value = _stage(surface, limit, smoothing * base, penalty)
        if before is not None:  # from the last stage's answer, moved along the path of answers
            stage = functools.partial(_stage, surface, limit, penalty=penalty)
            vertices, tries = _predicted_start(
                stage, before, value, vertices, lower, upper, smoothing / smoothings[index - 1]
            )
            evaluations += tries
        last = index == len(smoothings) - 1
        found = minimise(
            terms,
            value,
            vertices,
            lower,
            upper,
            CONVERGED if last else STAGE_CONVERGED,
            last_iterations if last else iterations,
        )
        vertices, steps, evaluations = found.vertices, steps + found.iterations, evaluations + found.evaluations
        before = smoothing * base
        if found.converged and penalty is None:
            fallback = (vertices, smoothing_bound(start, (smoothing,)) + found.remaining)
    if not found.converged and fallback is not None:
        # The last stage crawled on the kink (three-peaks at 10 degrees: 1000 steps) but a wider one converged:
        # its answer x is within its rounding's bound of F's minimum (F <= F_w <= F + 3 w L / 2, so
        # F(x) <= min F_w + remaining <= min F + 3 w L / 2 + remaining), and so is any point of no higher F.
        kept, bound = fallback
        unsmoothed = functools.partial(smoothed_f_length, surface=surface, limit=limit, widths=0.0)
        if unsmoothed(kept) < unsmoothed(vertices):
            vertices = kept
        return Minimised(vertices, True, steps, evaluations, 0.0, bound)
    excess = value(vertices) - smoothed_f_length(vertices, surface, limit, 0.0) if penalty is None else 0.0
    return Minimised(vertices, found.converged, steps, evaluations, found.remaining, max(excess, 0.0))


def _stage(surface, limit, widths, penalty=None):
    """The objective of one smoothing stage, kink widths ``widths`` (m - 1,): (terms, value) callables."""

    def terms(trial):
        own = segment_terms(trial, surface, limit, widths)
        if penalty is None:
            return own
        extra = penalty(trial)
        return SegmentTerms(own.value + extra.value, own.gradient + extra.gradient, own.blocks + extra.blocks)

    def value(trial):
        own = smoothed_f_length(trial, surface, limit, widths)
        return own if penalty is None else own + penalty(trial).value

    return terms, value


def _predicted_start(stage, widths, value, vertices, lower, upper, ratio):
    """The start of a stage whose kink widths are ``ratio`` times the last stage's ``widths`` (m - 1,) (its
    objective ``value``), from the last stage's answer ``vertices``: moved along the tangent of the answers'
    path, where that lowers ``value``; else as they are. ``stage(widths)`` gives a stage's (terms, value).
    Returns (the start, the evaluations made).

    Narrowed tenfold, a kink's band no longer holds the points that sat in it, and Newton's steps from
    there, seeing no curvature where those points will cross, overshoot; the tangent (the Hessian times it
    is minus the gradient's derivative in the widths' scale) keeps each point's share of the two costs.
    """
    at = stage(widths)[0](vertices)
    nudged = stage(widths * (1 + _TANGENT_STEP))[0](vertices)
    x, g = vertices[1:-1].ravel(), at.gradient[1:-1].ravel()
    low = np.broadcast_to(lower, vertices[1:-1].shape).ravel()
    high = np.broadcast_to(upper, vertices[1:-1].shape).ravel()
    held = ((x <= low) & (g > 0)) | ((x >= high) & (g < 0))
    band = _banded(at.blocks, held)
    scale = float(np.max(np.abs(band[0]))) or 1.0
    rhs = np.where(held, 0.0, -(nudged.gradient[1:-1].ravel() - g) / _TANGENT_STEP)
    tangent = _damped_step(band, held, rhs, _TANGENT_DAMPING * scale)
    if tangent is None:
        return vertices, 2
    start = vertices.copy()
    start[1:-1] = np.clip(x + (ratio - 1) * tangent, low, high).reshape(-1, 2)
    return (start if value(start) < value(vertices) else vertices), 4
