"""The geodesic the way users run it (issue 27, part 2): reuse on a Planner, round a disc, the paper's scenarios.

One run, one table, the code at main's HEAD (``git archive`` into a temporary
folder, or ``--old-src DIR``) beside this checkout's, each in a child process
with numpy's default BLAS threads, quiet and with ``--busy`` (one spinning
process per core beside it, :func:`bench_threads.busy_processes`). Rows:

1. **reuse**: ``--queries`` random start/goal pairs on one-peak in
   [-1, 11]^2 (bench_planner.py's workspace), answered by one
   ``Planner(method="geodesic")`` (after a first query) against one ``plan()``
   each; target: a query at least 3x faster than a ``plan()``.
2. **round a disc**: each scenario's geodesic with a disc of radius 1 (a
   256-gon) on its free geodesic's middle, as bench_limits.py places it,
   against the free run; target: at most 5x the free run.
3. **the paper's scenarios**: ``rmdijkstra.scenario(name).plan("geodesic")``;
   target: at most 15 ms each.

Times are the median of ``--repeats`` runs after a warm-up (the disc: of
fewer, ``--disc-repeats``); with ``--cpu``, of the child's CPU time, which load from other processes
disturbs less than the wall time. The last column says whether the old and new
lengths are the same floats (and by how much they differ where not).

    python benchmarks/bench_reuse.py [--busy] [--cpu] [--queries 20] [--repeats 7] [--old-src DIR]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from bench_threads import by_phase, main_tree, run_child  # noqa: E402  (busy processes, the old tree, the child)

SCENARIOS = ("one-peak", "three-peaks", "four-peaks")
REUSE_TARGET = 3.0
DISC_TARGET = 5.0
SCENARIO_TARGET = 0.015  # seconds

# Run in a child process with the package of one tree on its path; prints one JSON line.
CHILD = """
import json, statistics, sys, time, warnings
import numpy as np
import rmdijkstra
from shapely.geometry import Point

warnings.simplefilter("ignore")  # the geodesic's warnings on random pairs near the bounds
queries, repeats, disc_repeats, CPU = {queries}, {repeats}, {disc_repeats}, {cpu}
clock = time.process_time if CPU else time.perf_counter


def median_time(call, count):
    # The median time of count calls after a warm-up: wall time, or with --cpu this process's CPU time.
    call()  # warm-up
    times, result = [], None
    for _ in range(count):
        began = clock()
        result = call()
        times.append(clock() - began)
    return statistics.median(times), result


out = {{}}
for name in {scenarios!r}:
    s = rmdijkstra.scenario(name)
    seconds, free = median_time(lambda s=s: s.plan("geodesic"), repeats)
    out["scenario " + name] = (seconds, free.length)
    disc = Point(*free.smooth_curve(np.array([0.5]))[0]).buffer(1.0, quad_segs=64)
    around, result = median_time(
        lambda s=s, disc=disc: rmdijkstra.plan(
            s.surface, s.start, s.goal, bounds=s.bounds, method="geodesic", obstacles=disc
        ),
        disc_repeats,
    )
    out["disc " + name] = (around, result.length, seconds)
one_peak = rmdijkstra.scenario("one-peak").surface
bounds = (-1.0, 11.0, -1.0, 11.0)
pairs = np.random.default_rng(0).uniform(bounds[0], bounds[1], (queries, 2, 2))
planner = rmdijkstra.Planner(one_peak, bounds=bounds, method="geodesic")
planner.query((0.0, 0.0), (10.0, 10.0))  # its first query (the lattices it keeps are built by then)
began = clock()
answered = [planner.query(a, b).length for a, b in pairs]
per_query = (clock() - began) / queries
began = clock()
planned = [rmdijkstra.plan(one_peak, a, b, bounds=bounds, method="geodesic").length for a, b in pairs]
per_plan = (clock() - began) / queries
out["reuse"] = (per_query, per_plan, answered, planned)
print(json.dumps(out))
"""


def run(src: Path, args) -> dict:
    """The child's measurements with the package at ``src``, numpy's default threads (no limit is set)."""
    code = CHILD.format(
        queries=args.queries, repeats=args.repeats, disc_repeats=args.disc_repeats, scenarios=SCENARIOS, cpu=args.cpu
    )
    return json.loads(run_child(code, src).stdout.strip().splitlines()[-1])


def same(old: float, new: float) -> str:
    return "same" if old == new else f"{(new - old) / old:+.1e} rel."


def table(old: dict, new: dict, phase: str) -> list[str]:
    rows = []
    oq, op, oa, oplan = old["reuse"]
    nq, np_, na, nplan = new["reuse"]
    worst = max(abs(a - b) / b for a, b in zip(na + nplan, oa + oplan))
    rows.append(
        f"| {phase} | reuse: plan() / query, one-peak, {len(na)} random pairs | {op / oq:.2f}x "
        f"({op * 1e3:.1f} / {oq * 1e3:.1f} ms) | {np_ / nq:.2f}x ({np_ * 1e3:.1f} / {nq * 1e3:.1f} ms) | "
        f">= {REUSE_TARGET:g}x: {'met' if np_ / nq >= REUSE_TARGET else 'NOT met'} | "
        f"{'same' if worst == 0 else f'{worst:.1e} rel. at most'} |"
    )
    for name in SCENARIOS:
        o_disc, o_length, o_free = old["disc " + name]
        n_disc, n_length, n_free = new["disc " + name]
        ratio = n_disc / n_free
        rows.append(
            f"| {phase} | round a disc, {name}: disc / free | {o_disc / o_free:.1f}x ({o_disc:.3f} s) | "
            f"{ratio:.1f}x ({n_disc:.3f} s) | <= {DISC_TARGET:g}x: {'met' if ratio <= DISC_TARGET else 'NOT met'} | "
            f"{same(o_length, n_length)} |"
        )
    for name in SCENARIOS:
        (o_seconds, o_length), (n_seconds, n_length) = old["scenario " + name], new["scenario " + name]
        rows.append(
            f"| {phase} | scenario {name}: plan('geodesic') | {o_seconds * 1e3:.1f} ms | {n_seconds * 1e3:.1f} ms | "
            f"<= {SCENARIO_TARGET * 1e3:g} ms: {'met' if n_seconds <= SCENARIO_TARGET else 'NOT met'} | "
            f"{same(o_length, n_length)} |"
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--busy", action="store_true", help="also with one busy process per core beside it")
    parser.add_argument("--queries", type=int, default=20, help="random pairs of the reuse row (default 20)")
    parser.add_argument("--repeats", type=int, default=7, help="timed runs per scenario (default 7)")
    parser.add_argument("--disc-repeats", type=int, default=3, help="timed runs round each disc (default 3)")
    parser.add_argument(
        "--cpu", action="store_true", help="the child's CPU time instead of wall time (on an oversubscribed machine)"
    )
    parser.add_argument("--old-src", type=Path, help="the old code's src folder (default: git archive of main)")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        old_src = args.old_src or main_tree(folder)
        for phase, (old, new) in by_phase(args.busy, lambda: (run(old_src, args), run(ROOT / "src", args))):
            rows += table(old, new, phase)
    clock = "CPU time of the child process" if args.cpu else "wall time"
    where = old_src if args.old_src else "main (git archive)"
    print(f"Old: {where}; new: {ROOT / 'src'}; numpy's default threads; {clock}\n")
    print("| phase | case | old | new | target | lengths new vs old |")
    print("|---|---|---:|---:|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
