"""result.lower_bound, the two-disc certificate: how tight, and what it costs, beside the true length.

On the paper's scenarios (beside the geodesic's length: issue 27 asks for 1e-6 relative) and on the surfaces
whose geodesic length is known in closed form (tests/exact_geodesics.py; the steep sines take minutes and are
left out unless ``--steep``). Through the public API (``plan(...).lower_bound``), with numpy's default BLAS
threads; ``--busy`` runs it beside one busy process per core.

    python benchmarks/bench_certificate.py
    python benchmarks/bench_certificate.py --steep --busy
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import rmdijkstra

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from bench_threads import by_phase
from exact_geodesics import CASES

#: Closed-form cases whose certificate takes tens of seconds or more (slopes of 10 and more on short waves).
STEEP = {
    "sin A=10 k=3",
    "sin 3*sin(3x)",
    "sin 3*sin(3x) in metres (x1000)",
    "sin 3*sin(3x) in kilometres (x1e-3)",
    "sin A=3 k=3 along 0.7 rad",
    "sin at UTM (x100, +(5e5, 5.2e6, 1200))",
}


def row(phase: str, name: str, result, truth: float) -> str:
    began = time.perf_counter()
    found = result.certificate
    seconds = time.perf_counter() - began
    bound = found.lower_bound
    below = f"{1 - bound / truth:.1e}" if bound is not None else "-"
    above = "no" if bound is None or bound <= truth * (1 + 1e-12) else "**YES**"
    shown = "None" if bound is None else f"{bound:.10g}"
    return (
        f"| {phase} | {name} | {truth:.10g} | {shown} | {below} | {above} | {found.rays[0]}+{found.rays[1]} | "
        f"{seconds:.2f} s | {found.reason or '-'} |"
    )


def rows(phase: str, steep: bool) -> list[str]:
    out = []
    for name in ("one-peak", "three-peaks", "four-peaks"):
        result = rmdijkstra.scenario(name).plan("geodesic")
        out.append(row(phase, f"scenario {name} (its geodesic)", result, result.length))
        print(out[-1], flush=True)
    for case in CASES:
        if case.exact is None or case.expensive or (case.name in STEEP and not steep):
            continue
        result = rmdijkstra.plan(case.surface, case.start, case.goal, bounds=case.bounds, method="geodesic")
        out.append(row(phase, case.name, result, case.exact))
        print(out[-1], flush=True)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steep", action="store_true", help="the steep sines too (minutes)")
    parser.add_argument("--busy", action="store_true", help="again beside one busy process per core")
    args = parser.parse_args()
    warnings.simplefilter("ignore", rmdijkstra.RMDijkstraWarning)
    print(
        "| phase | case | true length (or the geodesic's) | lower bound | below it, relative | above it? | rays | "
        "time | what stopped the discs |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    phases = iter(("quiet", "busy"))  # by_phase measures quiet, then (with --busy) beside the busy processes
    by_phase(args.busy, lambda: rows(next(phases), args.steep))


if __name__ == "__main__":
    main()
