"""RM-Dijkstra, vectorised, against a direct transcription of the paper's Algorithms 1-3.

Both run on the same points, with the same Gauss-Legendre order, on a surface
class defined here (not one of the package's), so the speed-up comes from the
algorithm and not from a fast built-in surface. The naive version is the
pseudocode as printed: a Python double loop over the complete graph, one
Gauss-Legendre sum per edge (the nodes of one edge evaluated in one call, the
Legendre nodes computed once), and an O(n^2) array Dijkstra. It checks that
both give the same graph cost to 1e-9 (exit status 1 if not) and prints the
speed-up and peak memory (tracemalloc, which sees numpy's allocations) side by
side.

    python benchmarks/bench_rm_dijkstra.py [--sizes 500,2000,5000] [--naive-max 500]

Where the naive version is not run (n above --naive-max) its time is
extrapolated from the n = 500 run: per-edge weighing time x edges, plus the
Dijkstra time x (n / 500)^2, and marked "est.".
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

import rmdijkstra

BOUNDS = (-1.0, 11.0, -1.0, 11.0)
START, GOAL = (0.0, 0.0), (10.0, 10.0)


class RippledHills:
    """Three Gaussian hills on a gentle ripple; a duck-typed surface, not the package's."""

    centers = np.array([[3.0, 2.0], [7.0, 3.0], [6.0, 8.0]])
    amplitudes = np.array([8.0, 9.0, 8.0])

    def height(self, x, y):
        z = 0.3 * np.sin(0.8 * x) * np.cos(0.6 * y)
        for (cx, cy), a in zip(self.centers, self.amplitudes):
            z = z + a * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / 2.0)
        return z

    def gradient(self, x, y):
        gx = 0.24 * np.cos(0.8 * x) * np.cos(0.6 * y)
        gy = -0.18 * np.sin(0.8 * x) * np.sin(0.6 * y)
        for (cx, cy), a in zip(self.centers, self.amplitudes):
            e = a * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / 2.0)
            gx = gx - (x - cx) * e
            gy = gy - (y - cy) * e
        return gx, gy


# ---------------------------------------------------------------- naive transcription


def gauss_legendre_integrate(func, a, b, nodes, weights):
    """Algorithm 1 (the Legendre nodes and weights are computed once by the caller)."""
    m_nodes = 0.5 * (b - a) * nodes + 0.5 * (b + a)
    m_weights = 0.5 * (b - a) * weights
    return float(np.sum(m_weights * func(m_nodes)))


def line_estimate_dist(surface, start, end, nodes, weights):
    """Algorithm 2: the surface length of the plane segment start -> end."""
    dx1, dx2 = end[0] - start[0], end[1] - start[1]

    def integrand(t):
        gx, gy = surface.gradient(start[0] + t * dx1, start[1] + t * dx2)
        h11, h12, h22 = 1 + gx**2, gx * gy, 1 + gy**2
        return np.sqrt(h11 * dx1**2 + h22 * dx2**2 + 2 * h12 * dx1 * dx2)

    return gauss_legendre_integrate(integrand, 0.0, 1.0, nodes, weights)


def naive_rm_dijkstra(surface, points, quadrature):
    """Algorithm 3: complete graph by a double loop, then the O(n^2) array Dijkstra."""
    nodes, weights = np.polynomial.legendre.leggauss(quadrature)
    n = len(points)
    began = time.perf_counter()
    graph = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1, n):
            graph[i][j] = line_estimate_dist(surface, points[i], points[j], nodes, weights)
            graph[j][i] = graph[i][j]
    weighed = time.perf_counter()
    start, end = 0, n - 1
    distances = [float("inf")] * n
    distances[start] = 0.0
    visited = [False] * n
    previous = [-1] * n
    for _ in range(n):
        current = min((d, i) for i, d in enumerate(distances) if not visited[i])[1]
        visited[current] = True
        row = graph[current]
        for neighbour in range(n):
            if row[neighbour] != 0 and not visited[neighbour]:
                new_distance = distances[current] + row[neighbour]
                if new_distance < distances[neighbour]:
                    distances[neighbour] = new_distance
                    previous[neighbour] = current
    searched = time.perf_counter()
    return distances[end], weighed - began, searched - weighed


# ---------------------------------------------------------------- the run


def timed(fn, repeat):
    best, value = np.inf, None
    for _ in range(repeat):
        began = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - began)
    return value, best


def peak_mib(fn):
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="500,2000,5000", help="comma-separated sample counts")
    parser.add_argument("--naive-max", type=int, default=500, help="largest n to run the naive version at")
    parser.add_argument("--quadrature", type=int, default=rmdijkstra.DEFAULT_QUADRATURE)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    sizes = [int(v) for v in args.sizes.split(",")]
    surface, q = RippledHills(), args.quadrature
    rng = np.random.default_rng(args.seed)
    print(f"surface: RippledHills (defined in this script); Gauss-Legendre order {q}; seed {args.seed}\n")
    header = (
        f"{'n':>6} {'edges':>11} {'method':<26} {'weighed':>11} {'time [s]':>10} {'speed-up':>9} "
        f"{'graph cost':>19} {'|rel diff|':>10} {'peak MiB':>9}"
    )
    print(header)
    print("-" * len(header))
    per_edge = dijkstra_500 = None
    mismatches = 0
    for n in sorted(sizes):
        points = rng.uniform((BOUNDS[0], BOUNDS[2]), (BOUNDS[1], BOUNDS[3]), size=(n, 2))
        nodes = np.vstack([START, points, GOAL])
        edges = len(nodes) * (len(nodes) - 1) // 2

        def ours(prune):
            return rmdijkstra.plan(surface, START, GOAL, bounds=BOUNDS, points=points, quadrature=q, prune=prune)

        if n <= args.naive_max:
            (naive_cost, t_weigh, t_search), naive_time = timed(lambda: naive_rm_dijkstra(surface, nodes, q), 1)
            naive_peak = f"{peak_mib(lambda: naive_rm_dijkstra(surface, nodes, q)):.0f}"
            per_edge, dijkstra_500 = t_weigh / edges, (t_search, len(nodes))
            naive_label = f"{naive_time:>10.2f}"
        else:
            naive_cost = None
            if per_edge is None:
                naive_label = f"{'-':>10}"
                naive_time = np.nan
            else:
                naive_time = per_edge * edges + dijkstra_500[0] * (len(nodes) / dijkstra_500[1]) ** 2
                naive_label = f"{naive_time:>6.0f} est."
            naive_peak = "-"
        cost_text = f"{naive_cost:.12f}" if naive_cost is not None else "-"
        print(
            f"{n:>6} {edges:>11,} {'naive Algorithms 1-3':<26} {edges:>11,} {naive_label} {'1.0':>9} "
            f"{cost_text:>19} {'':>10} {naive_peak:>9}"
        )
        reference = naive_cost
        for prune in (False, True):
            result, seconds = timed(lambda: ours(prune), 3 if n <= 2000 else 1)
            peak = peak_mib(lambda: ours(prune))
            if reference is None:
                reference = result.graph_cost
            diff = abs(result.graph_cost - reference) / reference
            status = "" if diff <= 1e-9 else "  MISMATCH"
            mismatches += bool(status)
            label = "rmdijkstra, pruned" if prune else "rmdijkstra, full complete"
            print(
                f"{n:>6} {edges:>11,} {label:<26} {result.diagnostics['edges']:>11,} {seconds:>10.3f} "
                f"{naive_time / seconds:>9.0f} {result.graph_cost:>19.12f} {diff:>10.1e} {peak:>9.0f}{status}"
            )
    print(
        "\nspeed-up: naive time / this row's time. |rel diff|: against the naive graph cost where it"
        "\nran, else against the full complete graph. peak MiB: tracemalloc peak of a second run."
    )
    if mismatches:
        raise SystemExit(f"{mismatches} row(s) differ from the reference graph cost by more than 1e-9")


if __name__ == "__main__":
    main()
