"""The switchback polish: the damped Newton solver (this checkout) against L-BFGS-B (main before it), side by side.

One run, one table: each case planned through the public API (``rmdijkstra.plan(..., method="geodesic",
max_slope=...)``) in a child process with the package of one tree on its path and numpy's default BLAS
threads, quiet and with ``--busy`` (one spinning process per core beside it,
:func:`bench_threads.busy_processes`). The old tree is ``--old-src`` (default ``/tmp/polish-old/src``: made
by ``git worktree add --detach /tmp/polish-old f963367``, main before this polish), or main's HEAD unpacked
by ``git archive`` where that folder is missing (then it is the new code once merged: say ``--old-src``).

Per case and tree: the child's CPU seconds for the whole plan (lattice, polish, switchbacks), the polish's
objective evaluations (L-BFGS-B's ``nfev`` summed over its calls, keep_out's included; the Newton solver's
count, value-only trial steps included), each level's F-length, and whether the polish converged (L-BFGS-B:
every call ended by its own test, none by its iteration limit; Newton: every level's stopping rule met).

Cases: one-peak at 10 degrees at resolution 13 (test_slopes' case) and at the default resolution, and the
README's 30 degree plane under 20 (closed form 16.8805925749: its error is shown).

    python benchmarks/bench_polish.py [--busy] [--old-src DIR] [--cases one-peak-13,plane-20]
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

#: The README's plane: its switchback geodesic's length in closed form.
PLANE_CLOSED_FORM = 16.8805925749
CASES = ("one-peak-13", "one-peak-default", "plane-20")

# Run in a child process with the package of one tree on its path; prints one JSON line per case.
CHILD = """
import json, sys, time, warnings
import numpy as np
import rmdijkstra
from rmdijkstra.geodesic import keep_out, switchbacks

warnings.simplefilter("ignore")  # the switchback geodesic says it did not reach rtol: expected here
calls, levels = [], []
new = hasattr(switchbacks, "PolishedLevels")
if not new:  # L-BFGS-B: every call's evaluations and how it ended
    minimize = switchbacks.minimize

    def counted(*args, **kwargs):
        found = minimize(*args, **kwargs)
        calls.append((int(found.nfev), bool(found.success)))
        return found

    switchbacks.minimize = keep_out.minimize = counted
polish_levels = switchbacks.polish_levels


def recorded(*args, **kwargs):
    found = polish_levels(*args, **kwargs)
    levels.append(found)
    return found


switchbacks.polish_levels = recorded
TAN30 = 0.5773502691896257
plans = {{
    "one-peak-13": lambda s=rmdijkstra.scenario("one-peak"): rmdijkstra.plan(
        s.surface, s.start, s.goal, bounds=s.bounds, method="geodesic", max_slope=10, resolution=13, progress=False
    ),
    "one-peak-default": lambda s=rmdijkstra.scenario("one-peak"): rmdijkstra.plan(
        s.surface, s.start, s.goal, bounds=s.bounds, method="geodesic", max_slope=10, progress=False
    ),
    "plane-20": lambda: rmdijkstra.plan(
        f"{{TAN30!r}} * x", (0, 0), (10, 0), bounds=(0, 10, -5, 5), method="geodesic", max_slope=20, progress=False
    ),
}}
for name in {cases!r}:
    calls.clear()
    levels.clear()
    began = time.process_time()
    result = plans[name]()
    seconds = time.process_time() - began
    found = levels[-1]
    if new:
        evaluations, converged = int(found.evaluations), bool(found.converged.all())
    else:
        evaluations, converged = sum(n for n, _ in calls), all(ok for _, ok in calls)
    _, lengths, _ = found
    out = dict(
        seconds=seconds,
        evaluations=evaluations,
        converged=converged,
        levels=[float(x) for x in lengths],
        length=result.length,
        estimate=result.error_estimate,
    )
    print(json.dumps({{name: out}}), flush=True)
"""


def run(src: Path, cases: list[str]) -> dict:
    """The child's measurements with the package at ``src``, numpy's default threads (no limit is set)."""
    code = CHILD.format(cases=cases)
    return json_lines(run_child(code, src).stdout)


def rows(old: dict, new: dict, phase: str) -> list[str]:
    """The table's rows for one phase (quiet or busy)."""
    lines = []
    for name in old:
        o, n = old[name], new[name]
        levels = " / ".join(f"{a:.9f} → {b:.9f}" for a, b in zip(o["levels"], n["levels"]))
        extra = ""
        if name == "plane-20":
            gaps = [f"{run['length'] / PLANE_CLOSED_FORM - 1:+.1e}" for run in (o, n)]
            extra = f" (closed form: {gaps[0]} → {gaps[1]})"
        lines.append(
            f"| {phase} | {name} | {o['seconds']:.2f} → {n['seconds']:.2f} s ({o['seconds'] / n['seconds']:.1f}x) | "
            f"{o['evaluations']} → {n['evaluations']} | {o['converged']} → {n['converged']} | {levels} | "
            f"{o['length']:.10f} → {n['length']:.10f}{extra} | {o['estimate']:.2g} → {n['estimate']:.2g} |"
        )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--busy", action="store_true", help="also measure beside one spinning process per core")
    parser.add_argument("--old-src", default="/tmp/polish-old/src", help="the old tree's src (L-BFGS-B polish)")
    parser.add_argument("--cases", default=",".join(CASES), help="comma-separated: " + ", ".join(CASES))
    args = parser.parse_args()
    cases = args.cases.split(",")
    with tempfile.TemporaryDirectory() as folder:
        old_src = Path(args.old_src) if Path(args.old_src).is_dir() else main_tree(folder)
        table = [
            "| phase | case | CPU s old → new | evaluations old → new | converged old → new | F per level old → new "
            "| length old → new | error estimate old → new |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for phase, (old, new) in by_phase(args.busy, lambda: (run(old_src, cases), run(ROOT / "src", cases))):
            table += rows(old, new, phase)
    print("\n".join(table))


if __name__ == "__main__":
    main()
