"""The geodesic on creased surfaces (a kink of the height, declared nowhere): main's HEAD beside this checkout.

One run, one table. Each case is planned by ``rmdijkstra.plan(..., method="geodesic")`` in a child
process per tree and case (the code at main's HEAD, ``git archive``d by
:func:`bench_threads.main_tree`, or ``--old-src DIR``; and this checkout's ``src``), with numpy's default
BLAS threads, quiet and with ``--busy`` (one spinning process per core beside it,
:func:`bench_threads.by_phase`). A child that runs longer than ``--timeout`` wall seconds is stopped and
its row says so. Columns: the child's CPU seconds for the plan, the length, whether it converged, its
error estimate, and where the case has a closed form, the length's relative error against it.

Cases:

* ``kink+sin``: the issue's ``0.5 |x - 5| + 0.2 sin y`` from (1, 2) to (9, 8) on [0, 10]^2, no gradient;
* ``kink``: ``0.5 |x - 5|`` alone, no gradient: two planes, the geodesic the unfolded straight line,
  ``hypot(8 sqrt(1.25), 6)``;
* ``kink+gradient``: the same with its exact gradient ``(0.5 sign(x - 5), 0)``;
* ``kink+sin declared``, ``kink declared``: the same two with ``creases=([5.0], [])`` (this checkout only:
  main's FunctionSurface has no ``creases``);
* ``cone rim``: ``maximum(0, 5 - hypot(x - 5.13, y - 4.91))`` from (0, 0) to (10, 10) on [-1, 11]^2,
  whose closed form (flat, cone, flat; tests/test_geodesic.py) is 16.311452571392568.

    python benchmarks/bench_kinked.py [--busy] [--timeout 400] [--cases kink cone] [--old-src DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from bench_threads import by_phase, main_tree, run_child  # noqa: E402  (busy processes, the old tree, the child)

UNFOLDED = math.hypot(8.0 * math.sqrt(1.25), 6.0)  # the unfolded straight line
CONE = 16.311452571392568  # flat, cone, flat (tests/test_geodesic.py)
CASES = {
    "kink+sin": (
        "FunctionSurface(lambda x, y: 0.5 * np.abs(x - 5) + 0.2 * np.sin(y))",
        (1, 2),
        (9, 8),
        (0, 10, 0, 10),
        None,
    ),
    "kink": ("FunctionSurface(lambda x, y: 0.5 * np.abs(x - 5) + 0.0 * y)", (1, 2), (9, 8), (0, 10, 0, 10), UNFOLDED),
    "kink+gradient": (
        "FunctionSurface(lambda x, y: 0.5 * np.abs(x - 5) + 0.0 * y, "
        "lambda x, y: (0.5 * np.sign(x - 5), np.zeros_like(y)))",
        (1, 2),
        (9, 8),
        (0, 10, 0, 10),
        UNFOLDED,
    ),
    "kink+sin declared": (
        "FunctionSurface(lambda x, y: 0.5 * np.abs(x - 5) + 0.2 * np.sin(y), creases=([5.0], []))",
        (1, 2),
        (9, 8),
        (0, 10, 0, 10),
        None,
    ),
    "kink declared": (
        "FunctionSurface(lambda x, y: 0.5 * np.abs(x - 5) + 0.0 * y, creases=([5.0], []))",
        (1, 2),
        (9, 8),
        (0, 10, 0, 10),
        UNFOLDED,
    ),
    "cone rim": ('"maximum(0, 5 - hypot(x - 5.13, y - 4.91))"', (0, 0), (10, 10), (-1, 11, -1, 11), CONE),
}

# One case's plan in a child process; prints one JSON line.
CHILD = """
import json, time, warnings
import numpy as np
import rmdijkstra
from rmdijkstra import FunctionSurface

warnings.simplefilter("ignore")  # the unconverged refinements' warnings: the table says so
surface = {surface}
began = time.process_time()
result = rmdijkstra.plan(surface, {start}, {goal}, bounds={bounds}, method="geodesic")
cpu = time.process_time() - began
print(json.dumps([cpu, result.length, bool(result.diagnostics.get("converged")), result.error_estimate]))
"""


def run(src: Path, name: str, timeout: float) -> list | None:
    """[CPU s, length, converged, estimate] of one case with the package at ``src``, None if stopped, or
    [the error's last line] where it failed."""
    surface, start, goal, bounds, _ = CASES[name]
    code = CHILD.format(surface=surface, start=start, goal=goal, bounds=bounds)
    try:
        done = run_child(code, src, timeout)
    except subprocess.TimeoutExpired:
        return None
    except subprocess.CalledProcessError as error:  # the old tree has no FunctionSurface(creases=...)
        return [error.stderr.strip().splitlines()[-1]]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    out[3] = float("inf") if out[3] is None else out[3]
    return out


def cell(result: list | None, closed: float | None, timeout: float) -> str:
    if result is None:
        return f"> {timeout:.0f} s wall (stopped) | | | |"
    if len(result) == 1:
        return f"{result[0][:60]} | | | |"
    cpu, length, converged, estimate = result
    error = f"{(length - closed) / closed:+.1e}" if closed is not None else "-"
    return f"{cpu:.1f} | {length:.15g} | {converged} | {estimate:.1e} | {error}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--busy", action="store_true", help="again beside one spinning process per core")
    parser.add_argument("--timeout", type=float, default=400.0, help="wall seconds a child may run")
    parser.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    parser.add_argument("--old-src", help="the old side's src folder (main's HEAD by default)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        old_src = Path(args.old_src) if args.old_src else main_tree(folder)

        def measure():
            return {
                name: (run(old_src, name, args.timeout), run(ROOT / "src", name, args.timeout)) for name in args.cases
            }

        phases = by_phase(args.busy, measure)
    print(
        "| phase | case | old CPU s | old length | old converged | old estimate | old error vs closed form "
        "| new CPU s | new length | new converged | new estimate | new error vs closed form |"
    )
    print("|" + "---|" * 12)
    for phase, results in phases:
        for name, (old, new) in results.items():
            closed = CASES[name][4]
            print(f"| {phase} | {name} | {cell(old, closed, args.timeout)} | {cell(new, closed, args.timeout)} |")


if __name__ == "__main__":
    main()
