"""Path statistics against the route they describe (issue 27): old and new, side by side in one run.

For each surface, through the public API with numpy's default BLAS threads: the geodesic's time
(``rmdijkstra.plan(..., method="geodesic")``, the best of ``--repeats``), then the statistics of that
result measured anew, old and new, in this one process and alternating (the median of ``--repeats``
each, the old once on the rasters, where it takes many times the route):

* new: ``rmdijkstra.profile.measure_statistics(result)``, what ``result.statistics`` runs once;
* old: the same with ``reference=True``, the algorithm of before issue 27 (pieces not cut at the
  knot lines, bisection, golden-section search) on today's evaluator; with ``--baseline-src DIR`` (a
  checkout's ``src``, main before this work) also that code's own ``path_statistics`` in a child
  process, on the pickled result: the figure the issue measured.

and the ratio of the new statistics to the geodesic (target: under 10 %), the old over the new, and the
largest relative difference of the five figures between old and new. Also ``result.to_dict()`` then
``result.to_geojson()`` on a fresh result: the statistics once for both.

Surfaces: matplotlib's 344 x 403 ``jacksboro_fault_dem.npz`` (lon/lat, EPSG:4326, as
benchmarks/bench_threads.py reads it) corner to corner; bench_dem.py's synthetic 2000^2 raster; the
issue's ``3 sin(3x)`` and the paper's three-peaks (analytic). ``--busy`` repeats every row beside one
busy process per core (bench_threads.py's).

Run from the repository root::

    python benchmarks/bench_statistics.py                      # quiet
    python benchmarks/bench_statistics.py --busy               # quiet, then busy
    python benchmarks/bench_statistics.py --quick --busy       # without the 2000^2 raster
    python benchmarks/bench_statistics.py --baseline-src /tmp/stats-old/src
"""

from __future__ import annotations

import argparse
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import rmdijkstra
from rmdijkstra.profile import PathStatistics
from rmdijkstra.results.profile import measure_statistics

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_dem import given, raster
from bench_threads import busy_processes, jacksboro

TARGET = 0.10  # the new statistics over the geodesic's time
BOUNDS = (0.0, 10.0, 0.0, 10.0)
FIGURES = ("plane_length", "elevation_gain", "elevation_loss", "max_slope", "mean_slope")
RASTERS = {"jacksboro DEM 344 x 403", "synthetic 2000^2"}


def case_jacksboro():
    dem, start, goal = jacksboro()
    return lambda: rmdijkstra.plan(dem, start, goal, method="geodesic")


def case_2000():
    dem, (start, goal) = raster("2000")
    return lambda: rmdijkstra.plan(dem, given(dem, start), given(dem, goal), method="geodesic")


def case_sine():
    return lambda: rmdijkstra.plan("3*sin(3*x)", (1, 1), (9, 9), bounds=BOUNDS, method="geodesic")


def case_three_peaks():
    scenario = rmdijkstra.scenario("three-peaks")
    return lambda: scenario.plan("geodesic")


CASES = {
    "jacksboro DEM 344 x 403": case_jacksboro,
    "synthetic 2000^2": case_2000,
    "3 sin(3x) geodesic": case_sine,
    "three-peaks geodesic": case_three_peaks,
}

_CHILD = """
import pickle, sys, time
from rmdijkstra.results.profile import path_statistics
result = pickle.load(open(sys.argv[1], "rb"))
start = time.perf_counter()
path_statistics(result)
print(time.perf_counter() - start)
"""


def timed(fn) -> tuple[float, object]:
    start = time.perf_counter()
    value = fn()
    return time.perf_counter() - start, value


def baseline_seconds(src: str, result) -> float:
    """The old checkout's own path_statistics on the pickled result, in a child process (its time only)."""
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "result.pkl")
        with open(path, "wb") as file:
            pickle.dump(result, file)
        env = dict(os.environ, PYTHONPATH=src)
        out = subprocess.run([sys.executable, "-c", _CHILD, path], env=env, capture_output=True, text=True, check=True)
        return float(out.stdout.split()[-1])


def largest_difference(a: PathStatistics, b: PathStatistics) -> float:
    return max(abs(getattr(a, f) - getattr(b, f)) / max(abs(getattr(b, f)), 1e-300) for f in FIGURES)


def measure(name: str, repeats: int, baseline: str | None) -> dict:
    plan = CASES[name]()
    plan()  # warm-up: imports, caches, first calls
    routes = [timed(plan) for _ in range(repeats)]
    geodesic = min(seconds for seconds, _ in routes)
    result = routes[-1][1]
    old_repeats = 1 if name in RASTERS else repeats
    new_times, old_times = [], []
    for i in range(max(repeats, old_repeats)):  # alternating, so that load from elsewhere falls on both alike
        if i < old_repeats:
            seconds, old = timed(lambda: measure_statistics(result, reference=True))
            old_times.append(seconds)
        seconds, new = timed(lambda: measure_statistics(result))
        new_times.append(seconds)
    fresh = plan()
    once, _ = timed(lambda: (fresh.to_dict(), fresh.to_geojson()))
    row = {
        "geodesic": geodesic,
        "new": statistics.median(new_times),
        "old": statistics.median(old_times),
        "once": once,
        "difference": largest_difference(new, old),
    }
    if baseline:
        row["baseline"] = baseline_seconds(baseline, result)
    return row


def print_table(rows: dict, baseline: bool) -> None:
    head = ["surface", "phase", "geodesic s", "stats old s", "stats new s", "new / geodesic", "old / new"]
    head += ["to_dict+geojson s", "max rel diff"] + (["main's code s"] if baseline else [])
    table = [head]
    for (name, phase), row in rows.items():
        line = [name, phase, f"{row['geodesic']:.3f}", f"{row['old']:.3f}", f"{row['new']:.3f}"]
        line += [f"{row['new'] / row['geodesic']:.1%}", f"{row['old'] / row['new']:.1f}x", f"{row['once']:.3f}"]
        line += [f"{row['difference']:.1e}"] + ([f"{row['baseline']:.3f}"] if baseline else [])
        table.append(line)
    widths = [max(len(r[i]) for r in table) for i in range(len(head))]
    for i, line in enumerate(table):
        print("  ".join(cell.ljust(w) for cell, w in zip(line, widths)))
        if i == 0:
            print("  ".join("-" * w for w in widths))
    worst = max(row["new"] / row["geodesic"] for (name, _), row in rows.items() if name in RASTERS)
    verdict = "met" if worst < TARGET else "NOT met"
    print(f"\nTarget (statistics under {TARGET:.0%} of the geodesic on the rasters): {verdict}, worst {worst:.1%}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--busy", action="store_true", help="also beside one busy process per core")
    parser.add_argument("--quick", action="store_true", help="without the 2000^2 raster")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--baseline-src", help="a checkout's src: its own path_statistics too, in a child")
    args = parser.parse_args()
    names = [name for name in CASES if not (args.quick and name == "synthetic 2000^2")]
    print(f"numpy {np.__version__}, {os.cpu_count()} cores, rmdijkstra {rmdijkstra.__version__}\n")
    rows = {}
    for phase in ("quiet", "busy") if args.busy else ("quiet",):
        processes = busy_processes(os.cpu_count() or 1) if phase == "busy" else []
        try:
            for name in names:
                rows[name, phase] = measure(name, args.repeats, args.baseline_src)
                print(f"  {phase}: {name} done", file=sys.stderr, flush=True)
        finally:
            for process in processes:
                process.terminate()
    print_table(rows, bool(args.baseline_src))


if __name__ == "__main__":
    main()
