"""True geodesic lengths by two methods independent of rmdijkstra's refinement.

1. Shooting: the geodesic equation of a height surface in plane coordinates,
   ``c'' = -grad z (c'^T H c') / (1 + |grad z|^2)`` at unit surface speed,
   integrated by DOP853 (rtol = atol = 1e-13) from the start in direction
   theta for arc length S; (theta, S) solved by scipy.optimize.root so that
   the end point is the goal. S is the length.
2. Collocation: the same equation as a boundary-value problem on t in [0, 1]
   by scipy.integrate.solve_bvp (tol 1e-9), and its length by quadrature.

rmdijkstra's result only seeds them (which corridor, roughly where); the
numbers they converge to do not depend on it. ``python tests/reference_geodesics.py``
prints both for the paper's scenarios.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import quad, solve_bvp, solve_ivp
from scipy.optimize import root


def _acceleration(surface, x, y, vx, vy):
    gx, gy = surface.gradient(x, y)
    hxx, hxy, hyy = surface.hessian(x, y)
    q = (hxx * vx * vx + 2 * hxy * vx * vy + hyy * vy * vy) / (1 + gx * gx + gy * gy)
    return -gx * q, -gy * q


def shooting_length(surface, start, goal, theta0, length0):
    """Geodesic length from start to goal by shooting, seeded by a direction and a length."""
    start, goal = np.asarray(start, float), np.asarray(goal, float)

    def rhs(s, state):
        x, y, vx, vy = state
        ax, ay = _acceleration(surface, x, y, vx, vy)
        return [vx, vy, ax, ay]

    def end(params):
        theta, length = params
        d = np.array([np.cos(theta), np.sin(theta)])
        gx, gy = surface.gradient(start[0], start[1])
        v0 = d / np.sqrt(1 + (gx * d[0] + gy * d[1]) ** 2)  # unit speed on the surface
        sol = solve_ivp(rhs, (0, length), [*start, *v0], method="DOP853", rtol=1e-13, atol=1e-13)
        return sol.y[:2, -1] - goal

    solution = root(end, [theta0, length0], method="hybr", options={"xtol": 1e-14})
    assert np.max(np.abs(end(solution.x))) < 1e-10, solution.message
    return float(solution.x[1])


def collocation_length(surface, start, goal, guess_xy):
    """Geodesic length by solve_bvp from a guess curve given at even t steps, (m, 2)."""
    t = np.linspace(0, 1, len(guess_xy))
    velocity = np.gradient(guess_xy, t, axis=0)

    def rhs(t, state):
        x, y, vx, vy = state
        ax, ay = _acceleration(surface, x, y, vx, vy)
        return np.vstack([vx, vy, ax, ay])

    def bc(a, b):
        return np.array([a[0] - start[0], a[1] - start[1], b[0] - goal[0], b[1] - goal[1]])

    sol = solve_bvp(rhs, bc, t, np.vstack([guess_xy.T, velocity.T]), tol=1e-9, max_nodes=200_000)
    assert sol.success, sol.message

    def speed(tt):
        x, y, vx, vy = sol.sol(tt)
        gx, gy = surface.gradient(x, y)
        return np.sqrt(vx * vx + vy * vy + (gx * vx + gy * vy) ** 2)

    value, _ = quad(speed, 0, 1, epsabs=0, epsrel=1e-13, limit=500)
    return float(value)


def seeds_from(result):
    """theta, length and a guess curve from a PlanResult of method 'geodesic'."""
    v = result.vertices
    d = v[1] - v[0]
    return float(np.arctan2(d[1], d[0])), float(result.length), v


if __name__ == "__main__":
    import rmdijkstra

    for name in rmdijkstra.SCENARIOS:
        s = rmdijkstra.scenario(name)
        r = s.plan("geodesic")
        theta, length, guess = seeds_from(r)
        a = shooting_length(s.surface, s.start, s.goal, theta, length)
        b = collocation_length(s.surface, s.start, s.goal, guess)
        print(f"{name}: shooting {a:.13f}  collocation {b:.13f}  rmdijkstra {r.length:.13f}")


def boundary_tangent_length(surface, start, line_y, theta_bracket, *, mirror_x):
    """A geodesic that runs along the boundary y = line_y between two free arcs, for a mirror-symmetric case.

    The free arc from ``start`` is shot (DOP853, rtol = atol = 1e-13) in the
    direction theta until its y-velocity vanishes; theta (bracketed by
    ``theta_bracket``) is solved by brentq so that it touches y = line_y
    there, tangentially. By the mirror symmetry x -> 2 mirror_x - x of the
    surface and the end points, the arc to the goal is the mirror image, and
    between the two contact points the path runs along the line. Length: two
    arcs plus the line's surface length, ``int sqrt(1 + z_x(x, line_y)^2) dx``.
    """
    from scipy.optimize import brentq

    start = np.asarray(start, float)

    def rhs(s, state):
        x, y, vx, vy = state
        ax, ay = _acceleration(surface, x, y, vx, vy)
        return [vx, vy, ax, ay]

    def lowest(s, state):
        return state[3]

    lowest.terminal, lowest.direction = True, 1  # vy from negative to zero: the lowest point

    def contact(theta):
        d = np.array([np.cos(theta), np.sin(theta)])
        gx, gy = surface.gradient(start[0], start[1])
        v0 = d / np.sqrt(1 + (gx * d[0] + gy * d[1]) ** 2)
        sol = solve_ivp(rhs, (0, 100.0), [*start, *v0], method="DOP853", rtol=1e-13, atol=1e-13, events=lowest)
        s_hit, state = sol.t_events[0][0], sol.y_events[0][0]
        return state[1] - line_y, s_hit, state[0]

    theta = brentq(lambda th: contact(th)[0], *theta_bracket, xtol=1e-15, rtol=1e-15)
    _, arc, x_contact = contact(theta)
    along = quad(
        lambda x: np.sqrt(1 + surface.gradient(x, line_y)[0] ** 2),
        x_contact,
        2 * mirror_x - x_contact,
        epsabs=0,
        epsrel=1e-13,
        limit=200,
    )[0]
    return 2 * arc + along, x_contact
