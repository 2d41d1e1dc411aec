"""Geodesic test cases whose true length is known without rmdijkstra's code.

Every case is a :class:`GeodesicCase`: a surface with analytic ``height``,
``gradient`` and ``hessian`` (the classes below, written for these tests and
sharing no code with the package), bounds, start, goal and the true length.
The lengths come from closed forms evaluated by ``scipy.integrate.quad``
(``epsabs=0``, ``epsrel`` = :data:`QUAD_RTOL` = 2e-14, just above the floor
of QUADPACK's error estimate, every interval split where the integrand
changes character), so each is good to about 1e-14 relative (and agrees with
a second method to 4.4e-16, below):

* **Developable surfaces** ``z = A f(k (u - u_c))``, ``u = a x + b y`` with
  ``(a, b)`` a unit vector (:class:`RidgeSurface`). Unrolling along ``u`` with
  the profile's arclength ``s(u) = ∫ sqrt(1 + (dz/du)^2) du`` and keeping
  ``v = -b x + a y`` is an isometry of the whole surface onto the plane, so the
  geodesic is the straight segment in ``(s, v)`` and
  ``L = hypot(s1 - s0, v1 - v0)`` -- provided that segment, mapped back, stays
  inside the bounds (then no path inside them can be shorter). It lies in the
  ``(u, v)`` rectangle of its end points, since ``u(s)`` is monotone; every
  case checks the mapped-back segment at :data:`CHECK_POINTS` points, at least
  :data:`MARGIN` (relative to the bounds' size) inside.
* **Planes** ``z = p x + q y + r``: the 3-D straight segment.
* **Surfaces of revolution** ``z = F(r^2)`` (:class:`RevolutionSurface`), by
  Clairaut's relation ``r^2 dphi/ds = c``: with ``r = sqrt(c^2 + w^2)`` (``w``
  is the signed distance along the plane line at distance ``c`` from the
  centre, and removes the inverse square root at the closest approach ``r = c``)
  ``dphi/dw = c sqrt(1 + f'(r)^2) / r^2`` and ``ds/dw = sqrt(1 + f'(r)^2)``,
  both smooth. ``c`` is found by ``brentq`` (after a scan for sign changes) so
  that the swept angle is the start-to-goal angle, for the geodesics that
  turn at ``r = c`` and for the ones whose ``r`` is monotone, going round
  either side of the centre; the shortest of all of them is the true length
  (:func:`clairaut_geodesics`), and every case keeps the other side's for
  comparison.
* **Scaled and shifted copies** (:func:`scaled`): x, y, z times ``F`` scales
  every length by ``F``; a shift of x, y (or z) changes none.

Two kinds of case have no closed form:

* the **near tie** of two bumps of slightly different heights
  (``kind="near-tie"``): the length of each corridor's geodesic by shooting
  the geodesic equation and by collocation (``tests/reference_geodesics.py``),
  stored as numbers;
* **random hills and pits** (``kind="cross-method"``, ``exact=None``): checked
  against rm-dijkstra with many samples, and against ``upper_bound``, the
  shortest geodesic that shooting and collocation found seeded from several
  rm-dijkstra paths (a geodesic, not provably the shortest one: the true
  length can only be lower).

Verification (``python tests/exact_geodesics.py``; ``--parts closed,near-tie``
takes under a minute, the random hills' collocations a quarter of an hour). Every
closed-form length was recomputed by a second method and checked against
geodesics shot independently; the last run's figures (relative differences):

* the profile arclengths without quad: the sines by the incomplete elliptic
  integral ``s = sqrt(1 + c^2) E(k u | c^2 / (1 + c^2)) / k``, ``c = A k``
  (``scipy.special.ellipeinc``), the parabola by its primitive
  ``(w sqrt(1 + b^2 w^2) + asinh(b w) / b) / 2``, tanh and softplus by
  composite 32-point Gauss-Legendre on 4096 panels per piece: at most 4.4e-16
  (the amplitude-100 sine), 2.2e-16 or less on the others;
* shooting the geodesic ODE in the plane (``reference_geodesics.shooting_length``:
  DOP853 at rtol = atol = 1e-13, end point matched to 1e-10), started in the
  closed form's initial direction: within 1.6e-13 on every developable, plane
  and revolution case (3.5e-14 on ``3 sin 3x``, 1.4e-13 on the bump,
  4.7e-15 on the bowl, 2.2e-16 on the planes); on the amplitude-100 sine
  (slopes of 1000, ``--expensive``: 50 s, 7698 steps an integration)
  -2.1e-10, what shooting itself can do there (its end point is matched to
  1e-10 after 5056 units of arclength);
* collocation (``solve_bvp``, tol 1e-9) from the closed-form curve: within
  2.7e-14 where it converges (the oblique sine, tanh, parabola, ramp, planes,
  bump, bowl); on the sines of amplitude 3 to 10 it runs out of mesh nodes;
* the closed-form curve itself as a 4000-segment polyline (its length by
  16-point Gauss-Legendre per segment, on the case's own surface, so the
  scaled and shifted copies check :class:`ScaledSurface` too): longer than
  the closed form by 2e-16 (planes) to 4.5e-7 (sines; the polyline's h^2
  error), never shorter;
* rm-dijkstra's 2000-sample paths (seed 0) are never shorter than a true
  length (as no path can be): from -1.4e-16 (a plane, rounding) to +1.0e-2;
* Clairaut: the bump's other side is 29.6 % longer (10.908037117, and a
  second geodesic there of 11.021624871 passes near the summit); on the bowl
  no geodesic goes round the far side (the geodesics from the start to the
  goal's radius sweep at most 3.138 rad about the centre, the far side needs
  4.657);
* the near tie: shooting (seeded by collocation from a guess round each end)
  10.833788190248987 north and 10.844737424271726 south, collocation
  10.833788190249384 and 10.844737424272232 (3.7e-14 and 4.7e-14); the
  corridors differ by 1.0106e-3, the north (round the lower bump) wins;
* random hills, seed 1: shooting from four rm-dijkstra paths (three
  2000-sample seeds, one 10^4 k-NN) found two geodesics, 14.452058359273042
  (collocation 14.452058359271335, 1.2e-13) and 14.484555548976; seed 2:
  14.334627821710658 (again 14.334627821710622 in a second run; collocation
  14.334627821710672) and 14.407737383120104. The shorter of each pair is
  ``upper_bound``; rm-dijkstra's 2000-sample path (seed 0) is 0.99 % and
  0.86 % longer.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.special import expit

__all__ = [
    "QUAD_RTOL",
    "RidgeSurface",
    "PlaneSurface",
    "RevolutionSurface",
    "HillsSurface",
    "ScaledSurface",
    "GeodesicCase",
    "scaled",
    "ridge_case",
    "plane_case",
    "revolution_case",
    "clairaut_geodesics",
    "CASES",
    "CASES_BY_NAME",
]

#: Relative tolerance of every quad call. QUADPACK refuses anything below 50 machine epsilons
#: (1.11e-14), and its error estimate never falls below about that times the integral of |f| on a
#: subinterval, so it reports round-off up to about 1.4e-14: 2e-14 is the least that passes cleanly
#: everywhere here. (Its true errors are far smaller: see the verification in the module docstring.)
QUAD_RTOL = 2e-14
#: QUADPACK's round-off report (ier = 2) is accepted where its error estimate is below this relative to
#: the value: its estimate is floored near 50 eps times the integral of |f| even on one subinterval
#: (seen up to 2.1e-14), while the true error is far smaller (the verification below).
ROUNDOFF_ACCEPT = 5e-14
_ROUNDOFF = "The occurrence of roundoff error"  # how scipy words ier = 2 (the infodict has no ier)
#: Subintervals quad may use on one piece (the pieces are short, so this is never reached).
QUAD_LIMIT = 1000
#: Points at which a closed-form geodesic is mapped back to the plane to check it is inside the bounds.
CHECK_POINTS = 4001
#: How far inside the bounds a closed-form geodesic must stay, as a fraction of the bounds' larger side.
MARGIN = 0.01
#: Relative tolerance of the geodesic's length on analytic cases (the issue's target) ...
ANALYTIC_RTOL = 1e-10
#: ... and on the amplitude-100 sine, whose slopes reach 1000.
STEEP_RTOL = 1e-8

_TWO_PI = 2.0 * math.pi
#: Fewest and most cells of the table that inverts s(u) to draw a closed-form geodesic.
_TABLE_CELLS = (4000, 200_000)


def _arrays(x, y):
    """``x`` and ``y`` as float arrays broadcast to one shape (what the surface protocol returns)."""
    return np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))


def _quad(func, a: float, b: float, points=()) -> float:
    """∫_a^b func, split at ``points`` strictly inside (a, b), each piece by quad at :data:`QUAD_RTOL`.

    Raises RuntimeError where QUADPACK reports anything (the subinterval
    limit, round-off with an error estimate above :data:`ROUNDOFF_ACCEPT`):
    a reference must not be silently inaccurate.
    """
    if b < a:
        return -_quad(func, b, a, points)
    inner = sorted(p for p in points if a < p < b)
    edges = [a, *inner, b]
    total = 0.0
    for lo, hi in itertools.pairwise(edges):
        out = quad(func, lo, hi, epsabs=0.0, epsrel=QUAD_RTOL, limit=QUAD_LIMIT, full_output=1)
        if len(out) > 3 and not (out[3].startswith(_ROUNDOFF) and out[1] <= ROUNDOFF_ACCEPT * abs(out[0])):
            raise RuntimeError(f"quad on [{lo!r}, {hi!r}]: {out[3]}")  # out[3]: QUADPACK's message
        total += out[0]
    return total


# ------------------------------------------------------------------ surfaces


#: The profiles a ridge may have: f(t) and where quad's pieces are split.
PROFILES = ("sin", "tanh", "square", "softplus")


def _sech(t):
    """sech t without overflow: 2 e^-|t| / (1 + e^-2|t|)."""
    e = np.exp(-np.abs(t))
    return 2.0 * e / (1.0 + e * e)


@dataclass(frozen=True)
class RidgeSurface:
    """A developable surface ``z = amplitude * f(frequency * (u - center))``, ``u = a x + b y``.

    Parameters
    ----------
    profile : {"sin", "tanh", "square", "softplus"}
        ``f``: a sine, a tanh cliff, a parabola ``t^2`` or a smooth ramp ``log(1 + e^t)``.
    amplitude, frequency : float
        ``A`` and ``k``.
    direction : (2,) float
        ``(a, b)``, normalised here; the ridges run across it.
    center : float
        ``u_c``, where ``t = 0``.
    """

    profile: str
    amplitude: float
    frequency: float
    direction: tuple[float, float] = (1.0, 0.0)
    center: float = 0.0

    def __post_init__(self):
        if self.profile not in PROFILES:
            raise ValueError(f"profile must be one of {PROFILES}, got {self.profile!r}")
        a, b = map(float, self.direction)
        norm = math.hypot(a, b)
        object.__setattr__(self, "direction", (a / norm, b / norm))

    # The profile and its derivatives in t.
    def _f(self, t):
        if self.profile == "sin":
            return np.sin(t)
        if self.profile == "tanh":
            return np.tanh(t)
        if self.profile == "square":
            return t * t
        return np.logaddexp(0.0, t)

    def _df(self, t):
        if self.profile == "sin":
            return np.cos(t)
        if self.profile == "tanh":
            return _sech(t) ** 2
        if self.profile == "square":
            return 2.0 * t
        return expit(t)

    def _d2f(self, t):
        if self.profile == "sin":
            return -np.sin(t)
        if self.profile == "tanh":
            return -2.0 * np.tanh(t) * _sech(t) ** 2
        if self.profile == "square":
            return np.full_like(t, 2.0)
        return expit(t) * expit(-t)

    def unrolled_uv(self, x, y):
        """``(u, v)``: across the ridges and along them."""
        a, b = self.direction
        x, y = _arrays(x, y)
        return a * x + b * y, -b * x + a * y

    def plane_xy(self, u, v):
        """The inverse of :meth:`unrolled_uv`."""
        a, b = self.direction
        return a * u - b * v, b * u + a * v

    def _t(self, u):
        return self.frequency * (u - self.center)

    def slope(self, u):
        """dz/du."""
        return self.amplitude * self.frequency * self._df(self._t(np.asarray(u, dtype=float)))

    def height(self, x, y):
        u, _ = self.unrolled_uv(x, y)
        return self.amplitude * self._f(self._t(u))

    def gradient(self, x, y):
        a, b = self.direction
        g = self.slope(self.unrolled_uv(x, y)[0])
        return a * g, b * g

    def hessian(self, x, y):
        a, b = self.direction
        h = self.amplitude * self.frequency**2 * self._d2f(self._t(self.unrolled_uv(x, y)[0]))
        return a * a * h, a * b * h, b * b * h

    def breakpoints(self, u0: float, u1: float) -> list[float]:
        """Where quad's pieces are split in [u0, u1]: the sine's zeros of slope and of curvature
        (every quarter period, so the near-kinks of a steep sine's ``|cos|`` sit at piece ends),
        and ``t = 0`` (the cliff, the parabola's vertex, the ramp's bend) for the others."""
        lo, hi = sorted((u0, u1))
        if self.profile != "sin":
            return [self.center] if lo < self.center < hi else []
        quarter = 0.5 * math.pi / self.frequency
        first, last = math.floor((lo - self.center) / quarter), math.ceil((hi - self.center) / quarter)
        return [self.center + j * quarter for j in range(first, last + 1) if lo < self.center + j * quarter < hi]

    def arclength(self, u0: float, u1: float) -> float:
        """s(u1) - s(u0) = ∫ sqrt(1 + (dz/du)^2) du by :func:`_quad`."""
        return _quad(lambda u: math.hypot(1.0, float(self.slope(u))), u0, u1, self.breakpoints(u0, u1))


@dataclass(frozen=True)
class PlaneSurface:
    """``z = p x + q y + r``."""

    p: float
    q: float
    r: float = 0.0

    def height(self, x, y):
        x, y = _arrays(x, y)
        return self.p * x + self.q * y + self.r

    def gradient(self, x, y):
        x, _ = _arrays(x, y)
        return np.full_like(x, self.p), np.full_like(x, self.q)

    def hessian(self, x, y):
        x, _ = _arrays(x, y)
        return np.zeros_like(x), np.zeros_like(x), np.zeros_like(x)


@dataclass(frozen=True)
class RevolutionSurface:
    """``z = F(rho)``, ``rho = r^2`` the squared distance from ``center``: smooth at the centre.

    Parameters
    ----------
    profile : {"gaussian", "bowl"}
        ``F(rho) = A exp(-rho / w^2)`` (a bump, or a pit for A < 0) or ``A rho / w^2`` (a paraboloid).
    amplitude, width : float
        ``A`` and ``w``.
    center : (2,) float
    """

    profile: str
    amplitude: float
    width: float
    center: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        if self.profile not in ("gaussian", "bowl"):
            raise ValueError(f"profile must be 'gaussian' or 'bowl', got {self.profile!r}")

    def _F(self, rho):
        """F(rho), F'(rho), F''(rho)."""
        scale = 1.0 / self.width**2
        if self.profile == "gaussian":
            e = self.amplitude * np.exp(-rho * scale)
            return e, -scale * e, scale * scale * e
        return self.amplitude * scale * rho, np.full_like(rho, self.amplitude * scale), np.zeros_like(rho)

    def radial_slope(self, r):
        """f'(r) = 2 r F'(r^2) for the profile z = f(r)."""
        r = np.asarray(r, dtype=float)
        return 2.0 * r * self._F(r * r)[1]

    def _offsets(self, x, y):
        x, y = _arrays(x, y)
        return x - self.center[0], y - self.center[1]

    def height(self, x, y):
        dx, dy = self._offsets(x, y)
        return self._F(dx * dx + dy * dy)[0]

    def gradient(self, x, y):
        dx, dy = self._offsets(x, y)
        d1 = self._F(dx * dx + dy * dy)[1]
        return 2.0 * d1 * dx, 2.0 * d1 * dy

    def hessian(self, x, y):
        dx, dy = self._offsets(x, y)
        _, d1, d2 = self._F(dx * dx + dy * dy)
        return 2.0 * d1 + 4.0 * d2 * dx * dx, 4.0 * d2 * dx * dy, 2.0 * d1 + 4.0 * d2 * dy * dy


@dataclass(frozen=True)
class HillsSurface:
    """A sum of Gaussian hills and pits ``sum_i A_i exp(-|p - c_i|^2 / (2 s_i^2))``.

    Written here (not rmdijkstra's GaussianPeaks) so the cases share no code
    with the package; tuples, so that the case is frozen and hashable.
    """

    amplitudes: tuple[float, ...]
    centers: tuple[tuple[float, float], ...]
    sigmas: tuple[float, ...]

    @classmethod
    def random(cls, seed: int, count: int, bounds, amplitude=(0.5, 2.5), sigma=(0.5, 1.5)) -> HillsSurface:
        """``count`` hills and pits (signs at random) with centres uniform in ``bounds``."""
        rng = np.random.default_rng(seed)
        xmin, xmax, ymin, ymax = bounds
        amplitudes = rng.uniform(*amplitude, count) * rng.choice([-1.0, 1.0], count)
        centers = np.column_stack([rng.uniform(xmin, xmax, count), rng.uniform(ymin, ymax, count)])
        sigmas = rng.uniform(*sigma, count)
        return cls(tuple(amplitudes.tolist()), tuple(map(tuple, centers.tolist())), tuple(sigmas.tolist()))

    def _terms(self, x, y):
        """Per-hill offsets, values and 1/s^2, each of shape (hills,) + the input shape."""
        x, y = _arrays(x, y)
        expand = (slice(None),) + (None,) * x.ndim
        c = np.asarray(self.centers, dtype=float)
        inv = (1.0 / np.asarray(self.sigmas, dtype=float) ** 2)[expand]
        dx, dy = x[None] - c[:, 0][expand], y[None] - c[:, 1][expand]
        values = np.asarray(self.amplitudes, dtype=float)[expand] * np.exp(-0.5 * (dx * dx + dy * dy) * inv)
        return dx, dy, values, inv

    def height(self, x, y):
        return self._terms(x, y)[2].sum(axis=0)

    def gradient(self, x, y):
        dx, dy, e, inv = self._terms(x, y)
        return -(e * inv * dx).sum(axis=0), -(e * inv * dy).sum(axis=0)

    def hessian(self, x, y):
        dx, dy, e, inv = self._terms(x, y)
        return (
            (e * inv * (inv * dx * dx - 1.0)).sum(axis=0),
            (e * inv * inv * dx * dy).sum(axis=0),
            (e * inv * (inv * dy * dy - 1.0)).sum(axis=0),
        )


@dataclass(frozen=True)
class ScaledSurface:
    """``z'(x', y') = F z((x' - X0) / F, (y' - Y0) / F) + Z0``: the base surface scaled by ``F`` and shifted."""

    base: object
    factor: float = 1.0
    shift: tuple[float, float] = (0.0, 0.0)
    z_shift: float = 0.0

    def _base_xy(self, x, y):
        x, y = _arrays(x, y)
        return (x - self.shift[0]) / self.factor, (y - self.shift[1]) / self.factor

    def height(self, x, y):
        return self.factor * self.base.height(*self._base_xy(x, y)) + self.z_shift

    def gradient(self, x, y):
        return self.base.gradient(*self._base_xy(x, y))  # the slopes do not change

    def hessian(self, x, y):
        return tuple(h / self.factor for h in self.base.hessian(*self._base_xy(x, y)))


# ------------------------------------------------------------------ cases


@dataclass(frozen=True)
class GeodesicCase:
    """One start-goal problem with a known true length.

    Attributes
    ----------
    name : str
    surface : object
        Vectorised ``height``, ``gradient`` and ``hessian``.
    bounds : (xmin, xmax, ymin, ymax)
    start, goal : (2,) float
    exact : float or None
        The true geodesic length; None for ``kind="cross-method"``.
    kind : str
        "developable", "plane", "revolution", "near-tie", "cross-method"; a scaled copy keeps its base's.
    rtol : float
        The relative error the geodesic must reach.
    expensive : bool
        Slow for every method (the amplitude-100 sine); the tests run few such cases.
    other_side : float or None
        The geodesic length in the other corridor, where there are two (revolution, near tie).
    upper_bound : float or None
        Cross-method cases: the shortest geodesic shooting found (the true length is at most this).
    note : str
        How ``exact`` was obtained.
    rm_slack : float or None
        How much longer rm-dijkstra's 2000-sample path may be, where the tests' default is too tight.
    """

    name: str
    surface: object = field(repr=False)
    bounds: tuple[float, float, float, float]
    start: tuple[float, float]
    goal: tuple[float, float]
    exact: float | None
    kind: str
    rtol: float = ANALYTIC_RTOL
    expensive: bool = False
    other_side: float | None = None
    upper_bound: float | None = None
    note: str = ""
    rm_slack: float | None = None


def _check_inside(name: str, xy: np.ndarray, bounds) -> None:
    """Raise unless every point of ``xy`` (n, 2) is :data:`MARGIN` inside ``bounds``."""
    xmin, xmax, ymin, ymax = bounds
    margin = MARGIN * max(xmax - xmin, ymax - ymin)
    gap = np.min(np.column_stack([xy[:, 0] - xmin, xmax - xy[:, 0], xy[:, 1] - ymin, ymax - xy[:, 1]]))
    if gap < margin:
        raise ValueError(f"{name}: the closed-form geodesic comes within {gap:.3g} of the bounds (margin {margin:.3g})")


def ridge_geodesic(surface: RidgeSurface, start, goal, n: int = CHECK_POINTS):
    """The closed-form geodesic: its length and ``n`` points of it in the plane, (n, 2).

    The straight segment in ``(s, v)``, mapped back by inverting ``s(u)`` on a
    fine table (cumulative 8-point Gauss-Legendre on cells much finer than the
    profile's features, linear in between): points accurate far within the
    bounds' margin, which is all the bounds check and the seeds of the
    verification need. The length is :meth:`RidgeSurface.arclength`'s, not the table's.
    """
    (u0, u1), (v0, v1) = (w.tolist() for w in surface.unrolled_uv(*np.transpose(np.asarray([start, goal], float))))
    s1 = surface.arclength(u0, u1)
    length = math.hypot(s1, v1 - v0)
    # s(u) on a table: cells of at most 1/20 of the profile's finest scale (1/(A k^2) for a steep sine).
    scale = 1.0 / (surface.frequency * max(1.0, abs(surface.amplitude) * surface.frequency))
    cells = int(min(_TABLE_CELLS[1], max(_TABLE_CELLS[0], 20 * abs(u1 - u0) / scale)))
    edges = np.linspace(u0, u1, cells + 1)
    nodes, weights = np.polynomial.legendre.leggauss(8)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * (edges[1:] - edges[:-1])
    uq = mid[:, None] + half[:, None] * nodes
    ds = np.abs(half) * (np.hypot(1.0, surface.slope(uq)) @ weights)  # increasing even where u1 < u0
    table = np.concatenate([[0.0], np.cumsum(ds)])
    tau = np.linspace(0.0, 1.0, n)
    u = np.interp(tau * table[-1], table, edges)
    x, y = surface.plane_xy(u, v0 + tau * (v1 - v0))
    return length, np.column_stack([x, y])


def ridge_case(name, surface: RidgeSurface, bounds, start, goal, **kw) -> GeodesicCase:
    """A developable case; its length by unrolling, after checking the geodesic stays inside the bounds."""
    length, xy = ridge_geodesic(surface, start, goal)
    _check_inside(name, xy, bounds)
    note = "unrolled: hypot(s1 - s0, v1 - v0), s(u) by quad at 2e-14"
    return GeodesicCase(
        name,
        surface,
        tuple(map(float, bounds)),
        tuple(map(float, start)),
        tuple(map(float, goal)),
        length,
        "developable",
        note=note,
        **kw,
    )


def plane_case(name, surface: PlaneSurface, bounds, start, goal, **kw) -> GeodesicCase:
    """A plane: the 3-D length of the straight segment (inside the bounds since they are convex)."""
    dx, dy = goal[0] - start[0], goal[1] - start[1]
    length = math.sqrt(dx * dx + dy * dy + (surface.p * dx + surface.q * dy) ** 2)
    return GeodesicCase(
        name,
        surface,
        tuple(map(float, bounds)),
        tuple(map(float, start)),
        tuple(map(float, goal)),
        length,
        "plane",
        note="3-D straight segment",
        **kw,
    )


# --- Clairaut


#: Values of c scanned for sign changes of the swept angle before brentq (per branch and side).
CLAIRAUT_SCAN = 96
#: Multiples of c at which the swept angle's integral is split (see _clairaut_sweep).
_LORENTZ_SPLITS = (1.0, 4.0, 16.0, 64.0)


@dataclass(frozen=True)
class ClairautGeodesic:
    """One geodesic of a surface of revolution between two points: its constant, branch, side and length."""

    c: float
    branch: str  # "turn" (passes r = c) or "monotone"
    side: int  # +1: counter-clockwise about the centre, -1: clockwise
    length: float
    w: tuple[float, float]  # the range of w = ±sqrt(r^2 - c^2) it spans


def _clairaut_speed(surface: RevolutionSurface, c: float, w: float) -> float:
    """ds/dw = sqrt(1 + f'(r)^2) at r = sqrt(c^2 + w^2)."""
    return math.hypot(1.0, float(surface.radial_slope(math.sqrt(c * c + w * w))))


def _clairaut_sweep(surface: RevolutionSurface, c: float, wa: float, wb: float) -> float:
    """The angle swept for w in [wa, wb]: ∫ c sqrt(1 + f'^2) / (c^2 + w^2) dw.

    Split at w = 0 and at ``±c`` times :data:`_LORENTZ_SPLITS`: for small ``c`` the integrand is
    nearly a Lorentzian of width ``c``, which quad resolves to 1e-14 only from its centre out.
    """
    points = [0.0, *(sign * c * m for m in _LORENTZ_SPLITS for sign in (-1.0, 1.0))]
    return _quad(lambda w: c * _clairaut_speed(surface, c, w) / (c * c + w * w), wa, wb, points)


def _clairaut_range(c: float, r0: float, r1: float, branch: str) -> tuple[float, float]:
    """The w range of a branch: from -W0 (heading in) to +W1 when it turns, from W0 to W1 (signs alike)
    when r is monotone; for r decreasing that is the mirror image, the same integrals."""
    w0, w1 = math.sqrt(max(r0 * r0 - c * c, 0.0)), math.sqrt(max(r1 * r1 - c * c, 0.0))
    return (-w0, w1) if branch == "turn" else (min(w0, w1), max(w0, w1))


def clairaut_geodesics(surface: RevolutionSurface, start, goal) -> list[ClairautGeodesic]:
    """Every geodesic from start to goal that sweeps less than one turn about the centre, shortest first.

    For each side (the angle from start to goal counter-clockwise, or its
    complement clockwise, which by reflection is the same problem) and each
    branch, the swept angle as a function of ``c`` in ``(0, min(r0, r1))`` is
    scanned at :data:`CLAIRAUT_SCAN` points and every sign change solved by
    ``brentq`` (xtol 1e-15). A geodesic of ``z = f(r)`` has at most one
    minimum of ``r`` (at ``r = c``) and no maximum, so the two branches are
    all of them.
    """
    cx, cy = surface.center
    r0, r1 = math.hypot(start[0] - cx, start[1] - cy), math.hypot(goal[0] - cx, goal[1] - cy)
    phi0, phi1 = math.atan2(start[1] - cy, start[0] - cx), math.atan2(goal[1] - cy, goal[0] - cx)
    ccw = (phi1 - phi0) % _TWO_PI
    cmax = min(r0, r1)
    grid = cmax * np.linspace(0.0, 1.0, CLAIRAUT_SCAN + 1)[1:]
    found = []
    for side, target in ((1, ccw), (-1, _TWO_PI - ccw)):
        for branch in ("turn", "monotone"):

            def mismatch(c, branch=branch, target=target):
                return _clairaut_sweep(surface, c, *_clairaut_range(c, r0, r1, branch)) - target

            values = [mismatch(c) for c in grid]
            for (ca, fa), (cb, fb) in zip(zip(grid[:-1], values[:-1]), zip(grid[1:], values[1:])):
                if fa == 0.0 or fa * fb < 0.0:
                    c = brentq(mismatch, ca, cb, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
                    wa, wb = _clairaut_range(c, r0, r1, branch)
                    length = _quad(lambda w, c=c: _clairaut_speed(surface, c, w), wa, wb, [0.0])
                    found.append(ClairautGeodesic(float(c), branch, side, length, (wa, wb)))
    return sorted(found, key=lambda g: g.length)


def clairaut_curve(surface: RevolutionSurface, start, geodesic: ClairautGeodesic, n: int = CHECK_POINTS):
    """``n`` plane points of a Clairaut geodesic, start first (cumulative Gauss-Legendre in w; ~1e-10)."""
    cx, cy = surface.center
    phi0 = math.atan2(start[1] - cy, start[0] - cx)
    c, (wa, wb) = geodesic.c, geodesic.w
    r0 = math.hypot(start[0] - cx, start[1] - cy)
    # A monotone geodesic that heads in runs its w range backwards.
    reverse = geodesic.branch == "monotone" and abs(math.sqrt(max(r0 * r0 - c * c, 0.0)) - wb) < 1e-12 * max(1.0, r0)
    edges = np.linspace(wb, wa, n) if reverse else np.linspace(wa, wb, n)
    nodes, weights = np.polynomial.legendre.leggauss(8)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * (edges[1:] - edges[:-1])
    wq = mid[:, None] + half[:, None] * nodes
    rq = np.sqrt(c * c + wq * wq)
    dphi = half * ((c * np.hypot(1.0, surface.radial_slope(rq)) / (rq * rq)) @ weights)
    phi = phi0 + geodesic.side * np.concatenate([[0.0], np.cumsum(np.abs(dphi))])
    r = np.sqrt(c * c + edges * edges)
    return np.column_stack([cx + r * np.cos(phi), cy + r * np.sin(phi)])


def revolution_case(name, surface: RevolutionSurface, bounds, start, goal, *, min_gap=0.0, **kw) -> GeodesicCase:
    """A surface of revolution: the shortest Clairaut geodesic, checked inside the bounds, ending at the goal.

    ``min_gap``: the other side's geodesic must be at least this much longer (relative), so the case is
    not a tie by accident.
    """
    geodesics = clairaut_geodesics(surface, start, goal)
    best = geodesics[0]
    xy = clairaut_curve(surface, start, best)
    if np.hypot(*(xy[-1] - goal)) > 1e-8 * max(1.0, best.length):
        raise ValueError(f"{name}: the Clairaut curve ends at {xy[-1]}, not at the goal {goal}")
    _check_inside(name, xy, bounds)
    others = [g.length for g in geodesics if g.side != best.side]
    other = min(others) if others else None
    if other is not None and other < best.length * (1 + min_gap):
        raise ValueError(f"{name}: the other side is only {other / best.length - 1:.2e} longer")
    note = f"Clairaut: c = {best.c:.15g} ({best.branch}, {'ccw' if best.side > 0 else 'cw'}), quad at 2e-14"
    return GeodesicCase(
        name,
        surface,
        tuple(map(float, bounds)),
        tuple(map(float, start)),
        tuple(map(float, goal)),
        best.length,
        "revolution",
        other_side=other,
        note=note,
        **kw,
    )


def scaled(
    case: GeodesicCase, factor: float = 1.0, shift=(0.0, 0.0), z_shift: float = 0.0, name: str | None = None
) -> GeodesicCase:
    """``case`` with x, y, z multiplied by ``factor`` and then x, y shifted by ``shift`` (z by ``z_shift``).

    Lengths scale by ``factor``; the shifts change none. Raises ValueError
    if the new start or goal, mapped back, is not the old one to 1e-15
    relative to the workspace (choose start, goal and shift so they are
    exactly representable, e.g. integers and a UTM-sized integer shift).
    """
    xmin, xmax, ymin, ymax = case.bounds
    X0, Y0 = map(float, shift)
    bounds = (factor * xmin + X0, factor * xmax + X0, factor * ymin + Y0, factor * ymax + Y0)
    start = (factor * case.start[0] + X0, factor * case.start[1] + Y0)
    goal = (factor * case.goal[0] + X0, factor * case.goal[1] + Y0)
    width = max(xmax - xmin, ymax - ymin)
    for new, old in ((start, case.start), (goal, case.goal)):
        back = ((new[0] - X0) / factor, (new[1] - Y0) / factor)
        if max(abs(back[0] - old[0]), abs(back[1] - old[1])) > 1e-15 * width:
            raise ValueError(f"{new} does not map back to {old} exactly: pick a representable shift")
    surface = ScaledSurface(case.surface, float(factor), (X0, Y0), float(z_shift))

    def times(value):
        return None if value is None else factor * value

    note = f"{case.note}; x, y, z times {factor:g}, shifted by ({X0:g}, {Y0:g}, {z_shift:g})"
    return replace(
        case,
        name=name or f"{case.name} x{factor:g}",
        surface=surface,
        bounds=bounds,
        start=start,
        goal=goal,
        exact=times(case.exact),
        other_side=times(case.other_side),
        upper_bound=times(case.upper_bound),
        note=note,
    )


# ------------------------------------------------------------------ the cases

_BOX = (0.0, 10.0, 0.0, 10.0)
_ISSUE = ridge_case("sin 3*sin(3x)", RidgeSurface("sin", 3.0, 3.0), _BOX, (1, 1), (9, 9))
_BUMP = revolution_case(
    "bump 3*exp(-r^2/4)", RevolutionSurface("gaussian", 3.0, 2.0, (5.0, 5.0)), _BOX, (1, 3), (9, 4), min_gap=0.01
)

#: The two-bump near tie: bumps at (5, 6) and (5, 4), heights 6 and 6.065, across the line y = 5
#: from (1, 5) to (9, 5): together a ridge, passed round its northern or its southern end.
NEAR_TIE_SURFACE = HillsSurface((6.0, 6.065), ((5.0, 6.0), (5.0, 4.0)), (1.2, 1.2))
#: Each corridor's geodesic length by shooting, seeded by collocation (``verify_near_tie``).
NEAR_TIE_LENGTHS = {"north": 10.833788190248987, "south": 10.844737424271726}

#: Random hills and pits: (seed, count), amplitudes (either sign) and widths drawn uniformly.
RANDOM_HILLS = ((1, 30), (2, 40))
RANDOM_AMPLITUDE = (0.5, 2.0)
RANDOM_START, RANDOM_GOAL = (0.5, 0.5), (9.5, 9.5)
#: The shortest geodesic that collocation + shooting found from rm-dijkstra paths (``verify_random``).
RANDOM_UPPER = {1: 14.452058359273042, 2: 14.334627821710658}

CASES: list[GeodesicCase] = [
    _ISSUE,
    ridge_case("sin A=1 k=1 along (0.6, 0.8)", RidgeSurface("sin", 1.0, 1.0, (0.6, 0.8)), _BOX, (1, 2), (8, 9)),
    ridge_case("sin A=5 k=1", RidgeSurface("sin", 5.0, 1.0), _BOX, (1, 2), (9, 7)),
    ridge_case(
        "sin A=10 k=1 along (0.8, -0.6)", RidgeSurface("sin", 10.0, 1.0, (0.8, -0.6), 0.5), _BOX, (2, 6), (8, 3)
    ),
    # Slopes of 30 and 9 crossed obliquely: heights at the nodes alone let Newton hop the crests
    # (the screened curve came out longer than its lattice polyline, and the method returned that).
    ridge_case("sin A=10 k=3", RidgeSurface("sin", 10.0, 3.0), _BOX, (1, 1), (9, 9)),
    ridge_case(
        "sin A=3 k=3 along 0.7 rad",
        RidgeSurface("sin", 3.0, 3.0, (math.cos(0.7), math.sin(0.7))),
        _BOX,
        (1, 1),
        (9, 9),
        rm_slack=0.08,
    ),  # rm-dijkstra's 2000 samples: 6.4 % longer (seed 0)
    ridge_case(
        "sin A=100 k=10", RidgeSurface("sin", 100.0, 10.0), _BOX, (1, 1), (9, 9), rtol=STEEP_RTOL, expensive=True
    ),
    ridge_case("tanh cliff 5*tanh(4(x-y)/sqrt2)", RidgeSurface("tanh", 5.0, 4.0, (1.0, -1.0)), _BOX, (2, 6), (7, 3)),
    ridge_case(
        "parabola 0.1*(u-u_c)^2 along (1, 2)",
        RidgeSurface("square", 0.1, 1.0, (1.0, 2.0), 3.0 * math.sqrt(5)),
        _BOX,
        (1, 2),
        (9, 8),
    ),
    ridge_case(
        "softplus ramp 2*log(1+e^(2(y-5)))", RidgeSurface("softplus", 2.0, 2.0, (0.0, 1.0), 5.0), _BOX, (2, 1), (8, 9)
    ),
    plane_case("plane gentle", PlaneSurface(0.3, -0.2, 1.0), _BOX, (1, 2), (9, 7)),
    plane_case("plane oblique", PlaneSurface(-1.5, 2.5, -4.0), _BOX, (8, 1), (2, 9)),
    plane_case("plane steep slope 10", PlaneSurface(6.0, 8.0), _BOX, (1, 1), (9, 8)),
    _BUMP,
    revolution_case(
        "bowl 0.08 r^2", RevolutionSurface("bowl", 2.0, 5.0, (5.0, 5.0)), _BOX, (2, 1), (8, 3), min_gap=0.01
    ),
    scaled(_ISSUE, 1000.0, name="sin 3*sin(3x) in metres (x1000)"),
    scaled(_ISSUE, 1e-3, name="sin 3*sin(3x) in kilometres (x1e-3)"),
    scaled(_BUMP, 1e-4, name="bump, workspace 1e-3 wide (x1e-4)"),
    scaled(_BUMP, 100.0, (500_000.0, 5_200_000.0), 1200.0, name="bump at UTM (x100, +(5e5, 5.2e6, 1200))"),
    scaled(_ISSUE, 100.0, (500_000.0, 5_200_000.0), 1200.0, name="sin at UTM (x100, +(5e5, 5.2e6, 1200))"),
]  # the near tie and the random hills are appended below


def _near_tie_case() -> GeodesicCase:
    """Two bumps across the line from start to goal, the southern 1.08 % higher: the northern corridor
    is 1.0e-3 shorter (shooting and collocation, see NEAR_TIE_LENGTHS)."""
    return GeodesicCase(
        "near tie: bumps 6.0 / 6.065",
        NEAR_TIE_SURFACE,
        _BOX,
        (1.0, 5.0),
        (9.0, 5.0),
        NEAR_TIE_LENGTHS["north"],
        "near-tie",
        other_side=NEAR_TIE_LENGTHS["south"],
        note="shooting (DOP853 1e-13) in each corridor, collocation agreeing; the northern wins",
    )


def _random_case(seed: int, count: int) -> GeodesicCase:
    """``count`` random hills and pits (seeded), corner to corner: no closed form, checked across methods."""
    return GeodesicCase(
        f"random {count} hills and pits, seed {seed}",
        HillsSurface.random(seed, count, _BOX, amplitude=RANDOM_AMPLITUDE),
        _BOX,
        RANDOM_START,
        RANDOM_GOAL,
        None,
        "cross-method",
        upper_bound=RANDOM_UPPER[seed],
        note="cross-method: rm-dijkstra with many samples; upper_bound by collocation + shooting",
    )


CASES += [_near_tie_case(), *(_random_case(seed, count) for seed, count in RANDOM_HILLS)]
#: Every case by its name.
CASES_BY_NAME = {case.name: case for case in CASES}
assert len(CASES_BY_NAME) == len(CASES), "case names must be unique"


# ------------------------------------------------------------------ verification
# Nothing above depends on what follows: these functions recompute each reference another way.

#: Composite Gauss-Legendre used as the second quadrature of a profile's arclength: order, panels per piece.
ALT_QUADRATURE = (32, 4096)
#: Points of the closed-form curve measured as a polyline, and the Gauss-Legendre order per segment.
POLYLINE_POINTS, POLYLINE_ORDER = 4001, 16
#: solve_bvp tolerances tried in turn for the collocation that only seeds shooting (the numbers are shooting's).
SEED_BVP_TOLS = (1e-6, 1e-9, 1e-4)


def alternative_arclength(surface: RidgeSurface, u0: float, u1: float) -> float:
    """s(u1) - s(u0) without quad: the incomplete elliptic integral (sine), the closed form (parabola),
    composite Gauss-Legendre (:data:`ALT_QUADRATURE`, split as quad is) otherwise."""
    from scipy.special import ellipeinc

    A, k = abs(surface.amplitude), surface.frequency
    if surface.profile == "sin":
        # sqrt(1 + c^2 cos^2 t) = sqrt(1 + c^2) sqrt(1 - m sin^2 t), m = c^2 / (1 + c^2).
        c = A * k
        m = c * c / (1 + c * c)
        prim = [math.sqrt(1 + c * c) * float(ellipeinc(k * (u - surface.center), m)) / k for u in (u0, u1)]
        return prim[1] - prim[0]
    if surface.profile == "square":
        b = 2 * A * k * k  # dz/du = b (u - u_c)

        def prim(u):
            w = u - surface.center
            return 0.5 * (w * math.sqrt(1 + b * b * w * w) + math.asinh(b * w) / b)

        return prim(u1) - prim(u0)
    order, panels = ALT_QUADRATURE
    nodes, weights = np.polynomial.legendre.leggauss(order)
    edges = [u0, *sorted(p for p in surface.breakpoints(u0, u1) if u0 < p < u1), u1]
    total = 0.0
    for lo, hi in itertools.pairwise(edges):
        cuts = np.linspace(lo, hi, panels + 1)
        mid, half = 0.5 * (cuts[1:] + cuts[:-1]), 0.5 * (cuts[1:] - cuts[:-1])
        total += float(half @ (np.hypot(1.0, surface.slope(mid[:, None] + half[:, None] * nodes)) @ weights))
    return total


def exact_curve(surface, start, goal, n: int = POLYLINE_POINTS):
    """``n`` plane points of the closed-form geodesic from start to goal, or None where there is none."""
    if isinstance(surface, RidgeSurface):
        return ridge_geodesic(surface, start, goal, n)[1]
    if isinstance(surface, PlaneSurface):
        return np.asarray(start, float) + np.outer(np.linspace(0, 1, n), np.subtract(goal, start, dtype=float))
    if isinstance(surface, RevolutionSurface):
        return clairaut_curve(surface, start, clairaut_geodesics(surface, start, goal)[0], n)
    if isinstance(surface, ScaledSurface):
        back = [
            ((p[0] - surface.shift[0]) / surface.factor, (p[1] - surface.shift[1]) / surface.factor)
            for p in (start, goal)
        ]
        base = exact_curve(surface.base, *back, n)
        return None if base is None else surface.factor * base + np.asarray(surface.shift)
    return None


def fine_polyline_length(surface, xy: np.ndarray) -> float:
    """Surface length of the polyline ``xy`` (n, 2), Gauss-Legendre of order :data:`POLYLINE_ORDER` per segment."""
    nodes, weights = np.polynomial.legendre.leggauss(POLYLINE_ORDER)
    d = np.diff(xy, axis=0)
    t = 0.5 * (nodes + 1.0)
    # Points relative to the segment's start first: at UTM coordinates, start + t d keeps its digits.
    px = xy[:-1, 0, None] + t * d[:, 0, None]
    py = xy[:-1, 1, None] + t * d[:, 1, None]
    gx, gy = surface.gradient(px, py)
    speed = np.sqrt(d[:, 0, None] ** 2 + d[:, 1, None] ** 2 + (gx * d[:, 0, None] + gy * d[:, 1, None]) ** 2)
    return float((speed @ (0.5 * weights)).sum())


def _resampled(xy: np.ndarray, n: int = 200) -> np.ndarray:
    """A polyline resampled at ``n`` points evenly spaced in plane arclength."""
    d = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    t = np.linspace(0.0, d[-1], n)
    return np.column_stack([np.interp(t, d, xy[:, 0]), np.interp(t, d, xy[:, 1])])


def _smooth_guess(xy: np.ndarray, n: int = 200, modes: int = 10) -> np.ndarray:
    """A polyline resampled at even plane arclength and smoothed: the chord plus ``modes`` sine modes
    by least squares (solve_bvp converges from one where it may not from the polyline's corners, and
    the other way round: :func:`verify_random` tries both)."""
    d = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    t = np.linspace(0.0, 1.0, 4000)
    dense = np.column_stack([np.interp(t * d[-1], d, xy[:, 0]), np.interp(t * d[-1], d, xy[:, 1])])

    def basis(tt):
        return np.sin(np.pi * np.outer(tt, np.arange(1, modes + 1)))

    chord = np.subtract(dense[-1], dense[0])
    coef, *_ = np.linalg.lstsq(basis(t), dense - dense[0] - np.outer(t, chord), rcond=None)
    tt = np.linspace(0.0, 1.0, n)
    return dense[0] + np.outer(tt, chord) + basis(tt) @ coef


def local_geodesic(surface, start, goal, guess_xy: np.ndarray, collocate: bool = True):
    """The geodesic near a guess curve: (shooting length, collocation length, None or why it failed, its curve).

    solve_bvp at :data:`SEED_BVP_TOLS` from the guess seeds the initial direction and length of
    ``reference_geodesics.shooting_length``; ``collocate`` also runs its collocation at tol 1e-9.
    """
    from scipy.integrate import solve_bvp

    from reference_geodesics import _acceleration, collocation_length, shooting_length

    start, goal = np.asarray(start, float), np.asarray(goal, float)
    t = np.linspace(0.0, 1.0, len(guess_xy))

    def rhs(_, state):
        x, y, vx, vy = state
        return np.vstack([vx, vy, *_acceleration(surface, x, y, vx, vy)])

    def bc(a, b):
        return np.array([a[0] - start[0], a[1] - start[1], b[0] - goal[0], b[1] - goal[1]])

    guess = np.vstack([guess_xy.T, np.gradient(guess_xy, t, axis=0).T])
    for tol in SEED_BVP_TOLS:  # solve_bvp's mesh refinement may run out of nodes at one tolerance, not another
        sol = solve_bvp(rhs, bc, t, guess, tol=tol, max_nodes=200_000)
        if sol.success:
            break
    else:
        raise RuntimeError(f"solve_bvp: {sol.message}")
    tt = np.linspace(0.0, 1.0, 2001)
    x, y, vx, vy = sol.sol(tt)
    gx, gy = surface.gradient(x, y)
    speed = np.sqrt(vx * vx + vy * vy + (gx * vx + gy * vy) ** 2)
    seed_length = float(np.trapezoid(speed, tt))
    theta = math.atan2(vy[0], vx[0])
    shot = shooting_length(surface, start, goal, theta, seed_length)
    colloc = None
    if collocate:
        try:
            colloc = collocation_length(surface, start, goal, np.column_stack([x, y])[::10])
        except AssertionError as exc:  # solve_bvp at tol 1e-9 ran out of mesh nodes: shooting's number stands
            colloc = f"failed: {str(exc).splitlines()[0]}"
    return shot, colloc, np.column_stack([x, y])


def verify_closed_form(case: GeodesicCase, shoot: bool = True) -> dict:
    """Relative differences of ``case.exact`` from independent computations (those that apply).

    ``arclength``: the profile's arclength by :func:`alternative_arclength`, against quad's;
    ``polyline``: the closed-form curve as a fine polyline, its excess length (>= 0, ~1e-8);
    ``shooting`` and ``collocation``: the geodesic ODE seeded by the closed-form curve (unscaled cases).
    """
    out = {}
    surface = case.surface
    if isinstance(surface, RidgeSurface):
        (u0, u1), _ = surface.unrolled_uv(*np.transpose(np.asarray([case.start, case.goal], float)))
        quad_s = surface.arclength(float(u0), float(u1))
        out["arclength"] = alternative_arclength(surface, float(u0), float(u1)) / quad_s - 1
    xy = exact_curve(surface, case.start, case.goal)
    if xy is not None:
        out["polyline"] = fine_polyline_length(surface, xy) / case.exact - 1
    if shoot and xy is not None and not isinstance(surface, ScaledSurface):
        from reference_geodesics import collocation_length, shooting_length

        d = xy[1] - xy[0]
        shot = shooting_length(surface, case.start, case.goal, math.atan2(d[1], d[0]), case.exact)
        out["shooting"] = shot / case.exact - 1
        try:
            out["collocation"] = collocation_length(surface, case.start, case.goal, xy[::20]) / case.exact - 1
        except AssertionError:  # solve_bvp ran out of mesh nodes (it does on the steeper sines)
            out["collocation"] = float("nan")
    return out


def rm_dijkstra_excess(case: GeodesicCase, samples: int = 2000, rng: int = 0) -> float:
    """rm-dijkstra's path length over the true length, minus 1: never negative for a true reference."""
    import rmdijkstra

    r = rmdijkstra.plan(case.surface, case.start, case.goal, bounds=case.bounds, samples=samples, rng=rng)
    reference = case.exact if case.exact is not None else case.upper_bound
    return r.length / reference - 1


def verify_near_tie():
    """Each corridor's geodesic from a guess round either end of the ridge.

    Returns {side: (shooting length, collocation length, the furthest y it reaches)}.
    """
    start, goal = np.array([1.0, 5.0]), np.array([9.0, 5.0])
    t = np.linspace(0.0, 1.0, 200)
    out = {}
    for side, sign in (("north", 1.0), ("south", -1.0)):
        guess = np.column_stack([1.0 + 8.0 * t, 5.0 + sign * 3.5 * np.sin(np.pi * t)])
        shot, colloc, xy = local_geodesic(NEAR_TIE_SURFACE, start, goal, guess)
        out[side] = (shot, colloc, float(xy[:, 1].max() if sign > 0 else xy[:, 1].min()))
    return out


def verify_random(seed: int, count: int, rngs=(0, 1, 2)):
    """Geodesics seeded by rm-dijkstra paths (2000 samples, each seed in ``rngs``; k-NN 10^4, seed 0):
    a list of (seed label, rm-dijkstra length, shooting length, collocation length)."""
    import rmdijkstra

    surface = HillsSurface.random(seed, count, _BOX, amplitude=RANDOM_AMPLITUDE)
    runs = [(f"complete 2000 rng {r}", dict(samples=2000, rng=r)) for r in rngs]
    runs.append(("k-NN 10^4 rng 0", dict(samples=10**4, graph="knn", rng=0)))
    rows = []
    for label, options in runs:
        r = rmdijkstra.plan(surface, RANDOM_START, RANDOM_GOAL, bounds=_BOX, **options)
        for guess_name, guess in (("resampled", _resampled(r.vertices)), ("smoothed", _smooth_guess(r.vertices))):
            try:
                shot, colloc, _ = local_geodesic(surface, RANDOM_START, RANDOM_GOAL, guess)
            except (RuntimeError, AssertionError) as exc:
                shot, colloc = float("nan"), f"failed: {str(exc).splitlines()[0]}"
            rows.append((f"{label}, {guess_name}", r.length, shot, colloc))
    return rows


def main(argv=None) -> None:
    """Print every case's reference and its verification figures."""
    import argparse

    parser = argparse.ArgumentParser(description="Recompute and cross-check the exact geodesic references.")
    parser.add_argument("--no-shoot", action="store_true", help="skip shooting and collocation of closed forms")
    parser.add_argument(
        "--expensive",
        action="store_true",
        help="also shoot and collocate the expensive cases (the amplitude-100 sine: minutes)",
    )
    parser.add_argument(
        "--parts",
        default="closed,near-tie,random",
        help="comma-separated: closed (the closed forms), near-tie, random (default: all)",
    )
    args = parser.parse_args(argv)
    parts = set(args.parts.split(","))
    if "closed" in parts:
        verify_all_closed_forms(shoot=not args.no_shoot, expensive=args.expensive)
    if "near-tie" in parts:
        print("\nnear tie (shooting, collocation, furthest y):")
        for side, (shot, colloc, y) in verify_near_tie().items():
            print(f"  {side}: shooting {shot!r}  collocation {colloc!r}  y {y:.3f}", flush=True)
    if "random" in parts:
        for seed, count in RANDOM_HILLS:
            print(f"\nrandom hills seed {seed} ({count}): seed path, rm-dijkstra, shooting, collocation")
            for row in verify_random(seed, count):
                print("  ", *row, flush=True)


def verify_all_closed_forms(shoot: bool = True, expensive: bool = False) -> None:
    """One line per closed-form case: the relative differences of :func:`verify_closed_form`, rm-dijkstra's excess."""
    import time
    import warnings

    warnings.simplefilter("ignore")  # rm-dijkstra's warnings about misjudged edges: its excess says enough
    print(
        f"{'case':<46} {'exact':>22} {'arclength':>10} {'polyline':>10} {'shooting':>10} {'colloc.':>10}"
        f" {'rm 2000':>9} {'time':>6}"
    )
    for case in CASES:
        began = time.perf_counter()
        if case.exact is None or case.kind == "near-tie":
            continue
        figures = verify_closed_form(case, shoot=shoot and (expensive or not case.expensive))
        figures["rm 2000"] = rm_dijkstra_excess(case)
        cells = [
            f"{figures[k]:+10.1e}" if k in figures else f"{'-':>10}"
            for k in ("arclength", "polyline", "shooting", "collocation")
        ]
        print(
            f"{case.name:<46} {case.exact:22.15g} {' '.join(cells)} {figures['rm 2000']:+9.2e}"
            f" {time.perf_counter() - began:6.1f}",
            flush=True,
        )


if __name__ == "__main__":
    main()
