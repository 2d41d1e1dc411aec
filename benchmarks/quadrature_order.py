"""Choose the default Gauss-Legendre order of the RM edge weights by measurement.

For each order q and each of the paper's scenarios (paper sample counts,
complete graph), over several seeds: how far the graph cost (the sum of the
q-point edge weights) is from the path's accurately integrated length, how
much longer that length is than the q = 64 path's, how often the path is the
q = 64 path, and the planning time.

    python benchmarks/quadrature_order.py [--seeds 10] [--orders 4,8,16]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import rmdijkstra

ORDERS = (2, 3, 4, 5, 6, 8, 10, 12, 16, 24, 32, 64)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--orders", default=",".join(map(str, ORDERS)), help="comma-separated orders")
    args = parser.parse_args()
    orders = [int(q) for q in args.orders.split(",")]
    seeds = range(args.seeds)
    print(
        f"{'scenario':<12} {'q':>3} {'max |cost-len|/len':>19} {'max len/len64-1':>16} {'same path':>10} "
        f"{'mean time [s]':>14}"
    )
    for name in rmdijkstra.SCENARIOS:
        s = rmdijkstra.scenario(name)
        reference = {seed: s.plan(rng=seed, quadrature=64) for seed in seeds}
        for q in orders:
            gaps, excess, same, times = [], [], 0, []
            for seed in seeds:
                began = time.perf_counter()
                r = s.plan(rng=seed, quadrature=q)
                times.append(time.perf_counter() - began)
                ref = reference[seed]
                gaps.append(abs(r.graph_cost - r.length) / r.length)
                excess.append(r.length / ref.length - 1.0)
                same += np.array_equal(r.path_nodes, ref.path_nodes)
            print(
                f"{name:<12} {q:>3} {max(gaps):>19.2e} {max(excess):>16.2e} "
                f"{same:>5}/{len(seeds):<4} {np.mean(times):>14.4f}"
            )


if __name__ == "__main__":
    main()
