"""Refine a path to the smooth surface geodesic: spectral elements, split where needed, shortened by Newton.

The curve is a :class:`~rmdijkstra.geodesic.curves.SpectralCurve` (degree p
on each of K elements). Each round minimises the energy
(:func:`~rmdijkstra.geodesic.energy.minimise_energy`), then looks at every
element's highest Chebyshev coefficients (of x, y and the height along it):
elements that are not resolved are cut in half. Once every element is
resolved, the degree is raised by half on all of them and the energy
minimised again; the two curves' independently measured lengths are both
upper bounds of the geodesic's (each is the length of a real curve on the
surface), and their difference is the error estimate of the shorter. When
it is above ``rtol`` the resolution threshold is tightened and the rounds go
on. Where the geodesic has a kink in a derivative (at the bounds, across a
cliff) the elements shrink geometrically towards it, so the convergence
stays geometric in the number of unknowns on piecewise analytic terrain.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..methods import DEFAULT_RTOL
from ..metric import curve_integral
from ..surfaces.protocol import Surface, evaluate_height
from .curves import SpectralCurve
from .energy import minimise_energy

__all__ = ["Refined", "refine", "ELEMENT_DEGREE", "MAX_ELEMENTS"]

#: Polynomial degree on each element (raised by half for the error estimate).
ELEMENT_DEGREE = 16
#: Elements at most: beyond this the surface is too rough along the path to resolve.
MAX_ELEMENTS = 4096
# A first curve has one element per this many segments of the path it starts from.
_SEGMENTS_PER_ELEMENT = 2
# An element is resolved when its two highest coefficients are below this times sqrt(rtol),
# relative to the curve's length: the length's error is about the square of the curve's.
_TAIL_FACTOR = 0.1
# When the error estimate is above rtol, the resolution threshold is divided by this.
_TAIL_TIGHTENING = 100.0
# Newton steps per round before the elements are checked.
_ROUND_STEPS = 8
# Rounds (a Newton solve, then splits or an error estimate) at most.
_MAX_ROUNDS = 60
# Lengths equal to this many units of the last bit say nothing more.
_ROUNDING_ULPS = 8


@dataclass(frozen=True, eq=False)
class Refined:
    """A refined geodesic: the curve, its measured length, the error estimate, and how it was found.

    Attributes
    ----------
    curve : SpectralCurve
    length : float
        The curve's surface length, measured independently of the refinement.
    error_estimate : float
        Relative: the estimated ``(length - geodesic) / geodesic``.
    elements, degree : int
        Of the returned curve.
    lengths : tuple of float
        The measured lengths of the compared curves, coarse then fine, per error estimate.
    steps : int
        Newton steps in all.
    converged : bool
        Whether ``error_estimate <= rtol`` with every element resolved.
    reason : str
        Why not, when not converged (empty otherwise).
    """

    curve: SpectralCurve
    length: float
    error_estimate: float
    elements: int
    degree: int
    lengths: tuple
    steps: int
    converged: bool
    reason: str = ""


def _measured(surface, curve) -> tuple[float, bool]:
    length, _, converged = curve_integral(surface, curve)
    return length, converged


def _lifted_length(surface, curve) -> float:
    """A cheap scale for the curve: the length of the lifted polygon through its nodes."""
    Z = evaluate_height(surface, curve.nodes[:, 0], curve.nodes[:, 1])
    return float(np.sqrt((np.diff(curve.nodes, axis=0) ** 2).sum(axis=1) + np.diff(Z) ** 2).sum()), Z


def first_curve(vertices: np.ndarray, arc: np.ndarray | None = None, *, degree: int = ELEMENT_DEGREE) -> SpectralCurve:
    """A first spectral curve along a path: one element per few segments, ``t`` in proportion to ``arc``.

    Parameters
    ----------
    vertices : (m, 2) float
    arc : (m,) float, optional
        Cumulative length at each vertex (the surface length, so that the
        curve starts near constant speed); the plane length by default.
    """
    vertices = np.asarray(vertices, dtype=float)
    if arc is None:
        arc = np.r_[0.0, np.cumsum(np.hypot(*np.diff(vertices, axis=0).T))]
    elements = max(1, int(np.ceil((len(vertices) - 1) / _SEGMENTS_PER_ELEMENT)))
    return SpectralCurve.through(vertices, arc, np.linspace(0.0, 1.0, elements + 1), degree)


def refine(
    surface: Surface,
    start: SpectralCurve,
    *,
    bounds=None,
    rtol: float = DEFAULT_RTOL,
    xtol: float = 1e-8,
    max_steps: int = 50,
    max_elements: int = MAX_ELEMENTS,
    degree: int = ELEMENT_DEGREE,
) -> Refined:
    """Shorten a curve to the geodesic in its corridor, to ``rtol`` relative where the surface allows.

    Parameters
    ----------
    surface : Surface
    start : SpectralCurve
        The first curve (:func:`first_curve`), or one refined before.
    bounds : (xmin, xmax, ymin, ymax), optional
        The box the curve stays in.
    rtol : float
        Stop when the estimated relative error of the length is below this.
    xtol : float
        Newton's stopping step, relative to the curve's extent.
    max_steps : int
        Newton steps per solve at most.
    max_elements : int
        Elements at most.
    degree : int
        The elements' degree (``start`` is resampled to it); the error
        estimate compares it with half as much again.

    Returns
    -------
    Refined
    """
    curve = start if start.degree == degree else start.resampled(degree)
    steps, threshold, p = 0, _TAIL_FACTOR * np.sqrt(rtol), degree
    lengths: list[float] = []
    best, best_length, estimate, reason = None, np.inf, np.inf, "the refinement ran out of rounds"
    for _ in range(_MAX_ROUNDS):
        # A few Newton steps show where elements are missing; a curve is solved fully only once resolved.
        curve, taken, solved = minimise_energy(surface, curve, bounds, xtol=xtol, max_steps=min(_ROUND_STEPS, max_steps))
        steps += taken
        scale, heights = _lifted_length(surface, curve)
        tails = curve.element_tails(heights[:, None]) / scale
        unresolved = tails > threshold
        if unresolved.any():
            if curve.elements + int(unresolved.sum()) > max_elements:
                reason = f"the path needs more than {max_elements} elements: the surface is not smooth along it"
                break
            curve = curve.split(unresolved)
            continue
        if not solved:
            curve, taken, solved = minimise_energy(surface, curve, bounds, xtol=xtol, max_steps=max_steps)
            steps += taken
        fine, taken, fine_solved = minimise_energy(surface, curve.resampled(p + p // 2), bounds, xtol=xtol,
                                                   max_steps=max_steps)
        steps += taken
        (coarse_length, coarse_ok), (fine_length, fine_ok) = _measured(surface, curve), _measured(surface, fine)
        lengths += [coarse_length, fine_length]
        shorter, length = (fine, fine_length) if fine_length <= coarse_length else (curve, coarse_length)
        rounding = _ROUNDING_ULPS * np.finfo(float).eps
        estimate = max(abs(coarse_length - fine_length) / length, rounding)
        if length < best_length:
            best, best_length, best_estimate = shorter, length, estimate
        if not (coarse_ok and fine_ok):
            reason = "the length's quadrature did not converge: the surface is not smooth along the path"
        elif estimate <= rtol and solved and fine_solved:
            # The best is no longer than this round's shorter curve, so its error is no larger.
            return Refined(best, best_length, estimate, best.elements, best.degree, tuple(lengths), steps, True)
        else:
            reason = "Newton's method did not settle" if not (solved and fine_solved) else ""
        threshold /= _TAIL_TIGHTENING
    if best is None:  # never resolved: measure what there is
        best_length, _ = _measured(surface, curve)
        best, best_estimate = curve, np.inf
        lengths.append(best_length)
    return Refined(best, best_length, best_estimate, best.elements, best.degree, tuple(lengths), steps, False,
                   reason or f"the error estimate stayed above rtol={rtol:g}")
