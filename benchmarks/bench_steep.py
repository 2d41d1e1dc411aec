"""The geodesic on steep developable sines, beyond the closed-form table: a sweep against rm-dijkstra.

``z = A sin(k (x cos a + y sin a))`` from (1, 1) to (9, 9) on [0, 10]^2, for
amplitudes A, frequencies k and directions a on a grid. Unrolled, every such
surface is a plane, so the exact geodesic length is known
(``tests/exact_geodesics.py``). One row per surface: the geodesic's relative
error, its error estimate, whether it converged, whether the estimate bounds
the error (to the reference's 1e-13), and its time (one run, stopped after
--timeout seconds); rm-dijkstra on the complete graph with 2000 samples
(seed 0), its error and time, in the same run. The issue's target is the
geodesic faster than rm-dijkstra on every row; the last line counts the rows
where it is.

Run from the repository root::

    python benchmarks/bench_steep.py                      # the whole grid (about a quarter of an hour)
    python benchmarks/bench_steep.py --amplitudes 10,20 --frequencies 3 --timeout 60
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import time
import warnings
from pathlib import Path

for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")  # BLAS on one thread, before numpy loads it

import rmdijkstra  # noqa: E402

TESTS = Path(__file__).resolve().parents[1] / "tests"
if str(TESTS) not in sys.path:
    sys.path.insert(0, str(TESTS))

from exact_geodesics import RidgeSurface, ridge_case  # noqa: E402

BOX = (0.0, 10.0, 0.0, 10.0)
START, GOAL = (1.0, 1.0), (9.0, 9.0)
RM_SAMPLES, SEED = 2000, 0
REFERENCE_RTOL = 1e-13  # the closed form's own accuracy


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout


def _numbers(text: str) -> list[float]:
    return [float(v) for v in text.split(",")]


def run_row(amplitude: float, frequency: float, angle: float, timeout: float) -> dict:
    """One surface's row: the geodesic (stopped after ``timeout`` s) and rm-dijkstra with 2000 samples."""
    name = f"A={amplitude:g} k={frequency:g} at {angle:g} rad"
    case = ridge_case(
        name, RidgeSurface("sin", amplitude, frequency, (math.cos(angle), math.sin(angle))), BOX, START, GOAL
    )
    row = {"case": name}
    signal.alarm(max(1, math.ceil(timeout)))
    began = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", rmdijkstra.RMDijkstraWarning)
            result = rmdijkstra.plan(case.surface, case.start, case.goal, bounds=case.bounds, method="geodesic")
        error = (result.length - case.exact) / case.exact
        row.update(
            error=error,
            estimate=result.error_estimate,
            converged=bool(result.diagnostics["converged"]),
            bounded=abs(error) <= result.error_estimate + REFERENCE_RTOL,
            time=result.timings["total"],
        )
    except _Timeout:
        row.update(time=None, waited=time.perf_counter() - began)
    finally:
        signal.alarm(0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rmdijkstra.RMDijkstraWarning)
        rm = rmdijkstra.plan(case.surface, case.start, case.goal, bounds=case.bounds, samples=RM_SAMPLES, rng=SEED)
    row.update(rm_error=(rm.length - case.exact) / case.exact, rm_time=rm.timings["total"])
    return row


def format_row(row: dict) -> str:
    if row["time"] is None:
        geodesic = f"{'stopped after':>32s} {row['waited']:7.1f}"
    else:
        geodesic = (
            f"{row['error']:+9.1e} {row['estimate']:7.0e} {'yes' if row['converged'] else 'NO':>4s} "
            f"{'yes' if row['bounded'] else 'NO':>5s} {row['time']:7.2f}"
        )
    return f"{row['case']:24s} {geodesic}   {row['rm_error']:+9.1e} {row['rm_time']:7.2f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--amplitudes", type=_numbers, default=[5.0, 10.0, 20.0], help="A values (5,10,20)")
    parser.add_argument("--frequencies", type=_numbers, default=[2.0, 3.0, 5.0], help="k values (2,3,5)")
    parser.add_argument("--angles", type=_numbers, default=[0.0, 0.3, 0.9], help="directions a in rad (0,0.3,0.9)")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds before a geodesic is stopped (120)")
    args = parser.parse_args()
    signal.signal(signal.SIGALRM, _alarm)
    print(
        f"rmdijkstra {rmdijkstra.__version__}; geodesic rtol default; rm-dijkstra complete n={RM_SAMPLES}, "
        f"seed {SEED}; relative errors against the unrolled closed form; times in s"
    )
    print(
        f"{'case':24s} {'geodesic':>9s} {'est.':>7s} {'conv':>4s} {'bound':>5s} {'time':>7s}   "
        f"{'rm2000':>9s} {'time':>7s}"
    )
    faster = total = 0
    for amplitude in args.amplitudes:
        for frequency in args.frequencies:
            for angle in args.angles:
                row = run_row(amplitude, frequency, angle, args.timeout)
                print(format_row(row), flush=True)
                total += 1
                faster += row["time"] is not None and row["time"] < row["rm_time"]
    print(f"geodesic faster than rm-dijkstra with {RM_SAMPLES} samples on {faster} of {total} rows")


if __name__ == "__main__":
    main()
