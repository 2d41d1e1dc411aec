"""The corridor ranking's bookkeeping round a hundred polygons: main's HEAD against this checkout, side by side.

One run, one table: each case planned through the public API (``rmdijkstra.plan(dem, start, goal,
method="geodesic", obstacles=...)``, test_obstacle_geodesic's hilly raster of n x n among the hundred polygons of
``seed``) in a child process with the package of one tree on its path and numpy's default BLAS threads, quiet and
with ``--busy`` (one spinning process per core beside it, :func:`bench_threads.by_phase`). The old tree is main's
HEAD unpacked by ``git archive`` (:func:`bench_threads.main_tree`), or ``--old-src``.

Per case and tree: the child's CPU seconds for the whole plan and for the ranking's search for distinct corridors
(:meth:`~rmdijkstra.geodesic.finder.CorridorFinder.next_distinct`, with the covers it makes), the length, and
whether every corridor came out the same (its lattice cost and its length, float for float).

    python benchmarks/bench_ranking.py [--busy] [--old-src DIR] [--cases 200-0,300-5]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from bench_threads import by_phase, json_lines, main_tree, run_child  # noqa: E402  (reused, not copied)

CASES = ("200-0", "300-5", "400-0")

# Run in a child process with the package of one tree on its path; prints one JSON line per case.
CHILD = """
import json, sys, time
sys.path.insert(0, {tests!r})
import rmdijkstra
from rmdijkstra.geodesic import finder
from support import hilly_ends, hilly_raster, scattered_obstacles

spent = [0.0]
next_distinct = finder.CorridorFinder.next_distinct


def timed(self, threshold, shapes):
    began = time.process_time()
    try:
        return next_distinct(self, threshold, shapes)
    finally:
        spent[0] += time.process_time() - began


finder.CorridorFinder.next_distinct = timed
for name in {cases!r}:
    n, seed = map(int, name.split("-"))
    dem = hilly_raster(n)
    start, goal = hilly_ends(dem)
    shapes = scattered_obstacles([start, goal], seed=seed)
    spent[0] = 0.0
    began = time.process_time()
    found = rmdijkstra.plan(dem, start, goal, method="geodesic", obstacles=shapes)
    seconds = time.process_time() - began
    corridors = [(c["graph_cost"], c["length"]) for c in found.diagnostics["corridors"]]
    out = dict(seconds=seconds, ranking=spent[0], length=found.length, corridors=corridors)
    print(json.dumps({{name: out}}), flush=True)
"""


def run(src: Path, cases: list[str]) -> dict:
    """The child's measurements with the package at ``src``, numpy's default threads (no limit is set)."""
    code = CHILD.format(cases=cases, tests=str(ROOT / "tests"))
    return json_lines(run_child(code, src).stdout)


def rows(old: dict, new: dict, phase: str) -> list[str]:
    """The table's rows for one phase (quiet or busy)."""
    lines = []
    for name in old:
        o, n = old[name], new[name]
        lines.append(
            f"| {phase} | {name} | {o['seconds']:.2f} → {n['seconds']:.2f} s "
            f"| {o['ranking']:.2f} → {n['ranking']:.2f} s | {o['length']!r} → {n['length']!r} "
            f"| {len(o['corridors'])}, same: {o['corridors'] == n['corridors']} |"
        )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--busy", action="store_true", help="also measure beside one spinning process per core")
    parser.add_argument("--old-src", default="", help="the old tree's src (default: main's HEAD, git-archived)")
    parser.add_argument("--cases", default=",".join(CASES), help="comma-separated n-seed: " + ", ".join(CASES))
    args = parser.parse_args()
    cases = args.cases.split(",")
    with tempfile.TemporaryDirectory() as folder:
        old_src = Path(args.old_src) if args.old_src and Path(args.old_src).is_dir() else main_tree(folder)
        table = [
            "| phase | n-seed | CPU s, plan, old → new | CPU s, next_distinct, old → new | length old → new "
            "| corridors, the same |",
            "|---|---|---|---|---|---|",
        ]
        for phase, (old, new) in by_phase(args.busy, lambda: (run(old_src, cases), run(ROOT / "src", cases))):
            table += rows(old, new, phase)
    print("\n".join(table))


if __name__ == "__main__":
    main()
