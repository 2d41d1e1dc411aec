"""A Planner built once and queried many times, against one plan() call per query; and plan() against the last release.

One run, one table. Both ways run BLAS on one thread (this process's own
setting, as the command line's). Rows:

1. 100 queries between random points on a 10^4-sample k-NN Planner, against
   100 ``plan()`` calls with the same options and seed (so the same roadmap):
   target at least 20x faster per query, with the same lengths.
2. The same on a 129 x 129 lattice (rm-dijkstra): target at least 5x.
3. ``method="geodesic"`` reusing its lattices: target at least 5x.
4. A distance field over a 10^5-sample k-NN roadmap: target within 2 s and
   1 GiB (the field's own time and its peak traced memory; building the
   roadmap is shown beside it).
5. ``plan()`` on the paper's scenarios (rm-dijkstra at the paper's n, and
   geodesic) and on the core benchmark's surface (bench_rm_dijkstra.py,
   n = 500, 2000, 5000), against the same calls of the code at ``--baseline``
   (a git ref, default the commit before the Planner), run side by side in a
   subprocess from a temporary git worktree: target no slower.

    python benchmarks/bench_planner.py [--queries 100] [--baseline 8b88801] [--repeat 3]

Exits 1 if any row's lengths differ between the two ways (they must be equal floats).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np

import rmdijkstra

HERE = Path(__file__).resolve().parent
BOUNDS = (-1.0, 11.0, -1.0, 11.0)


def random_pairs(count: int, seed: int = 0) -> np.ndarray:
    """(count, 2, 2) start and goal points uniform in the paper's workspace."""
    return np.random.default_rng(seed).uniform(BOUNDS[0], BOUNDS[1], (count, 2, 2))


def queries_against_plan(surface, pairs, plan_calls: int, **options):
    """Seconds per query on one Planner (build time shown apart), per plan() call, and the worst length difference."""
    began = time.perf_counter()
    planner = rmdijkstra.Planner(surface, bounds=BOUNDS, **options)
    built = time.perf_counter() - began
    began = time.perf_counter()
    queried = [planner.query(s, g) for s, g in pairs]
    per_query = (time.perf_counter() - began) / len(pairs)
    began = time.perf_counter()
    planned = [rmdijkstra.plan(surface, s, g, bounds=BOUNDS, **options) for s, g in pairs[:plan_calls]]
    per_plan = (time.perf_counter() - began) / plan_calls
    worst = max(abs(q.length - p.length) for q, p in zip(queried, planned))
    return built, per_query, per_plan, worst


def distance_field_row(samples: int):
    began = time.perf_counter()
    planner = rmdijkstra.Planner(
        rmdijkstra.scenario("one-peak").surface, bounds=BOUNDS, graph="knn", samples=samples, rng=0
    )
    built = time.perf_counter() - began
    tracemalloc.start()
    began = time.perf_counter()
    field = planner.distances((0.0, 0.0))
    seconds = time.perf_counter() - began
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    # The field agrees with a query at a goal: the same float.
    check = abs(field((10.0, 10.0)) - planner.query((0.0, 0.0), (10.0, 10.0)).graph_cost)
    return built, seconds, peak, check


# The plan() calls timed against the baseline, written so that both versions' APIs run them.
PLAN_CASES = """
import json, sys, time, warnings
import numpy as np
import rmdijkstra
sys.path.insert(0, {bench!r})
from bench_rm_dijkstra import RippledHills

warnings.simplefilter("ignore")
repeat = {repeat}
cases = []
for name in rmdijkstra.SCENARIOS:
    s = rmdijkstra.scenario(name)
    cases.append((f"{{name}}, rm-dijkstra, n = {{s.samples}}", lambda s=s: s.plan(rng=0)))
    cases.append((f"{{name}}, geodesic", lambda s=s: s.plan("geodesic")))
for n in (500, 2000, 5000):
    points = np.random.default_rng(0).uniform(-1, 11, (n, 2))
    cases.append((f"rippled hills, rm-dijkstra, n = {{n}}",
                  lambda p=points: rmdijkstra.plan(RippledHills(), (0, 0), (10, 10), points=p)))
out = {{}}
for label, call in cases:
    call()  # warm-up
    best, length = float("inf"), None
    for _ in range(repeat):
        began = time.perf_counter()
        result = call()
        best = min(best, time.perf_counter() - began)
        length = result.length
    out[label] = (best, length)
print(json.dumps(out))
"""


def plan_times(src: Path, repeat: int) -> dict:
    """Best-of-``repeat`` seconds and the length of each plan() case, with the package at ``src``."""
    code = PLAN_CASES.format(bench=str(HERE), repeat=repeat)
    env = {**os.environ, "PYTHONPATH": str(src), "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def baseline_times(ref: str, repeat: int) -> dict:
    """:func:`plan_times` for the code at git ref ``ref``, from a temporary worktree."""
    root = Path(
        subprocess.run(
            ["git", "rev-parse", "--show-toplevel"], cwd=HERE, capture_output=True, text=True, check=True
        ).stdout.strip()
    )
    with tempfile.TemporaryDirectory() as folder:
        tree = Path(folder) / "baseline"
        subprocess.run(
            ["git", "worktree", "add", "--detach", str(tree), ref], cwd=root, check=True, capture_output=True
        )
        try:
            return plan_times(tree / "src", repeat)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=root, capture_output=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=100, help="queries per row (default 100)")
    parser.add_argument(
        "--plan-calls", type=int, default=None, help="plan() calls per row (default: as many as queries)"
    )
    parser.add_argument("--baseline", default="8b88801", help="git ref of the code plan() is compared with")
    parser.add_argument("--repeat", type=int, default=3, help="best of this many plan() calls per case")
    parser.add_argument("--field-samples", type=int, default=100_000)
    args = parser.parse_args()
    warnings.simplefilter("ignore")  # the geodesic's warnings on random pairs near the bounds
    calls = args.plan_calls or args.queries
    pairs = random_pairs(args.queries)
    one_peak = rmdijkstra.scenario("one-peak").surface
    failed = False
    rows = []  # (what, before, now, ratio, target, check)

    for label, target, options in [
        ("k-NN, 10^4 samples", 20, {"graph": "knn", "samples": 10_000, "rng": 0}),
        ("lattice 129 x 129", 5, {"graph": "lattice", "resolution": 129}),
        ("geodesic (its lattices reused)", 5, {"method": "geodesic"}),
    ]:
        built, per_query, per_plan, worst = queries_against_plan(one_peak, pairs, calls, **options)
        failed |= worst != 0.0
        speedup = per_plan / per_query
        rows.append(
            (
                f"{args.queries} queries, {label} (planner built in {built:.3f} s)",
                f"{per_plan * 1e3:.2f} ms per plan()",
                f"{per_query * 1e3:.2f} ms per query",
                f"{speedup:.1f}x faster",
                f">= {target}x: {'met' if speedup >= target else 'NOT met'}",
                f"lengths differ by {worst:.0e}",
            )
        )

    built, seconds, peak, check = distance_field_row(args.field_samples)
    failed |= check != 0.0
    met = seconds <= 2 and peak <= 2**30
    rows.append(
        (
            f"distance field, {args.field_samples:,}-sample k-NN roadmap (built in {built:.2f} s)",
            "",
            f"{seconds:.3f} s, {peak / 2**20:.0f} MiB",
            "",
            f"<= 2 s and 1 GiB: {'met' if met else 'NOT met'}",
            f"field - query at a goal: {check:.0e}",
        )
    )

    now = plan_times(HERE.parent / "src", args.repeat)
    before = baseline_times(args.baseline, args.repeat)
    for label, (seconds_now, length_now) in now.items():
        seconds_before, length_before = before[label]
        ratio = seconds_now / seconds_before
        same = "same length" if length_now == length_before else f"length {length_now - length_before:+.1e}"
        rows.append(
            (
                f"plan(): {label}",
                f"{seconds_before * 1e3:.1f} ms at {args.baseline}",
                f"{seconds_now * 1e3:.1f} ms now",
                f"{ratio:.2f} of before",
                "no slower",
                same,
            )
        )

    print(
        f"Planner against plan(), {args.queries} random start/goal pairs in {BOUNDS}; plan() against "
        f"{args.baseline}, best of {args.repeat}; BLAS on one thread, in one run\n"
    )
    print("| case | baseline | now | ratio | target | check |")
    print("|---|---:|---:|---:|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    return 1 if failed else 0


if __name__ == "__main__":
    from threadpoolctl import threadpool_limits

    # Both ways on one BLAS thread, as the command line runs: the geodesic's small dense solves only
    # contend with BLAS's own threads on a 2-core machine.
    with threadpool_limits(limits=1, user_api="blas"):
        sys.exit(main())
