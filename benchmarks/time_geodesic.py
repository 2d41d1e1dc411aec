"""Time method="geodesic" against rm-dijkstra at the paper's sample count, side by side.

The speed targets of the geodesic method in a few seconds: best of ``--repeat``
runs of each, after a warm-up, per paper scenario (times are
``PlanResult.timings["total"]``). ``benchmarks/bench_geodesic.py`` is the full
comparison with accuracy and peers.

    python benchmarks/time_geodesic.py [--repeat 5]
"""

from __future__ import annotations

import argparse

import rmdijkstra


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    print(
        f"{'scenario':<12} {'geodesic [ms]':>14} {'rm-dijkstra, paper n [ms]':>26} {'geodesic faster':>16} "
        f"{'under 30 ms':>12}"
    )
    for name in rmdijkstra.SCENARIOS:
        s = rmdijkstra.scenario(name)
        s.plan("geodesic"), s.plan(rng=0)  # warm-up: imports and caches
        geodesic = min(s.plan("geodesic").timings["total"] for _ in range(args.repeat))
        rm = min(s.plan(rng=0).timings["total"] for _ in range(args.repeat))
        print(f"{name:<12} {geodesic * 1e3:>14.1f} {rm * 1e3:>26.1f} {geodesic < rm!s:>16} {geodesic < 0.03!s:>12}")


if __name__ == "__main__":
    main()
