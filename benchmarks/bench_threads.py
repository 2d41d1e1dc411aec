"""Routes with numpy's default BLAS threads against one thread, in one process, quiet and beside busy processes.

Issue 25: with OpenBLAS's default threads the geodesic from Python ran 5 to
40 times slower than under ``threadpool_limits(1)``, and hundreds of times
slower while other processes wanted the cores; the command line pins one
thread, the library must not (it never changes process-wide state). This
prints one table. For each case, in this one process:

* its time with numpy's default threads and inside ``threadpool_limits(1)``,
  the two alternating (which goes first alternates too, so that load from
  elsewhere falls on both alike), the median of ``--repeats`` each, after a
  warm-up run; and their ratio;
* the same with one busy process per core beside it (a spinning loop each,
  started by this script and ended at the end of the phase);
* the same ratio in CPU time (this process's, all its threads'), which
  load from other processes disturbs less than the wall time;
* whether both give the same length, float for float;
* how much OpenBLAS's worker threads did during the default-thread runs:
  their wake-ups (context switches) and the CPU time they used, over the
  default runs' wall time. A threaded BLAS call is one that wakes a worker,
  so no wake-ups means that no call was threaded and the share of time in
  threaded BLAS calls is 0 exactly; a share above 0 is the workers' own CPU
  time, which over-counts the calls by the time a worker spins before it
  sleeps again (OpenBLAS's thread timeout).
* with ``--spy`` (py-spy installed, and allowed to trace its child): py-spy
  samples a child process running each case with the default threads,
  natively, and the share of its main thread's samples inside OpenBLAS's
  thread dispatch (``exec_blas`` and its waits) is a second, direct measure
  (an upper bound: a dispatch OpenBLAS runs inline, on one thread, counts too);
* with ``--baseline-src DIR``: the one-thread median of a checkout's
  ``src`` (the release before, 8f0cdab, say), in a child process.

Cases: the issue's ``3 sin(3x)`` geodesic from (1, 1) to (9, 9) on [0, 10]²,
the README's three-peaks geodesic, a wave and a tanh cliff, a user's own
surface class (height and gradient methods), matplotlib's 344 x 403
``jacksboro_fault_dem.npz`` (lon/lat, read as a RasterSurface with EPSG:4326)
from the raster's south-west tenth to its north-east tenth, and two graph
methods for contrast (RM-Dijkstra on three-peaks, 700 samples; the k-NN
graph with 10^4 samples on one-peak). The target: every geodesic within
1.2 times its one-thread time, quiet and busy.

Run from the repository root::

    python benchmarks/bench_threads.py                   # the table, about 5 minutes on 2 cores
    python benchmarks/bench_threads.py --quick           # 3 repeats a case, the DEM once, no k-NN
    python benchmarks/bench_threads.py --spy --baseline-src /tmp/old/src
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path

import numpy as np
import scipy.linalg  # noqa: F401  (loads scipy's own OpenBLAS now, so that its worker threads are known below)
from threadpoolctl import threadpool_info, threadpool_limits

import rmdijkstra

#: The threads this process has now, its main thread's aside: OpenBLAS starts its workers when it loads.
_MAIN = threading.get_native_id()
_WORKERS = (
    [tid for tid in os.listdir("/proc/self/task") if int(tid) != _MAIN] if Path("/proc/self/task").is_dir() else []
)

BOUNDS = (0, 10, 0, 10)
TARGET = 1.2  # default threads within this many times one thread
SETTLE_INTERVAL = 0.3  # seconds between two reads of the workers' counters that must agree
SETTLE_CAP = 60.0  # seconds at most waiting for the workers to sleep
SPY_RATE = 200  # py-spy samples a second
#: Frames of OpenBLAS's thread dispatch: a main-thread sample below one is time in a threaded call.
THREADED_FRAMES = ("exec_blas", "blas_thread_server")


class Ripples:
    """A user's own surface: a plain class with vectorised height and gradient, as the README shows."""

    def height(self, x, y):
        return 2.0 * np.sin(x) * np.cos(0.7 * y)

    def gradient(self, x, y):
        return 2.0 * np.cos(x) * np.cos(0.7 * y), -1.4 * np.sin(x) * np.sin(0.7 * y)


def jacksboro():
    """matplotlib's jacksboro_fault_dem.npz as a RasterSurface (lon/lat), and a start and goal in opposite corners."""
    import matplotlib.cbook as cbook

    data = np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False))
    z = data["elevation"].astype(float)
    rows, columns = z.shape
    # Its 'ymin' is the north edge (the rows run south): cell centres half a cell in from the edges.
    x = float(data["xmin"]) + float(data["dx"]) * (np.arange(columns) + 0.5)
    y = float(data["ymin"]) - float(data["dy"]) * (np.arange(rows) + 0.5)
    dem = rmdijkstra.RasterSurface(z, x=x, y=y, crs="EPSG:4326")
    lon0, lon1, lat0, lat1 = dem.footprint
    start = (lon0 + 0.1 * (lon1 - lon0), lat0 + 0.1 * (lat1 - lat0))
    goal = (lon0 + 0.9 * (lon1 - lon0), lat0 + 0.9 * (lat1 - lat0))
    return dem, start, goal


# Each case is a function of its own, so that py-spy's samples name it.
def case_sin():
    return rmdijkstra.plan("3*sin(3*x)", (1, 1), (9, 9), bounds=BOUNDS, method="geodesic")


def case_three_peaks():
    return rmdijkstra.scenario("three-peaks").plan("geodesic")


def case_wave():
    return rmdijkstra.plan("2*sin(x)*cos(y)", (1, 1), (9, 9), bounds=BOUNDS, method="geodesic")


def case_cliff():
    return rmdijkstra.plan("3*tanh(4*(x-5))", (1, 2), (9, 8), bounds=BOUNDS, method="geodesic")


def case_user_class():
    return rmdijkstra.plan(Ripples(), (1, 1), (9, 9), bounds=BOUNDS, method="geodesic")


_DEM = []


def case_jacksboro():
    if not _DEM:  # read once: the route is what is timed (the first, warm-up run reads it)
        _DEM.append(jacksboro())
    dem, start, goal = _DEM[0]
    return rmdijkstra.plan(dem, start, goal, method="geodesic")


def case_rm_dijkstra():
    return rmdijkstra.scenario("three-peaks").plan(rng=0)


def case_knn():
    return rmdijkstra.scenario("one-peak").plan(graph="knn", samples=10**4, rng=0)


CASES = {
    "geodesic 3 sin(3x) (the issue's)": case_sin,
    "geodesic three-peaks (README)": case_three_peaks,
    "geodesic wave 2 sin(x) cos(y)": case_wave,
    "geodesic tanh cliff 3 tanh(4(x - 5))": case_cliff,
    "geodesic, a user's surface class": case_user_class,
    "geodesic jacksboro DEM 344 x 403, corner to corner": case_jacksboro,
    "rm-dijkstra three-peaks, 700 samples": case_rm_dijkstra,
    "k-NN graph one-peak, 10^4 samples": case_knn,
}
GRAPH_CASES = {"rm-dijkstra three-peaks, 700 samples", "k-NN graph one-peak, 10^4 samples"}
SLOW_CASES = {"geodesic jacksboro DEM 344 x 403, corner to corner"}  # 3 runs a side (--quick: 1)
SLOW_REPEATS = 3


# ---------------------------------------------------------------- OpenBLAS's workers


def _counters() -> dict[str, tuple[int, int]]:
    """Each worker thread's CPU nanoseconds (schedstat) and context switches, voluntary and not."""
    out = {}
    for tid in _WORKERS:
        try:
            with open(f"/proc/self/task/{tid}/schedstat") as f:
                run = int(f.read().split()[0])
            with open(f"/proc/self/task/{tid}/status") as f:
                switches = sum(int(line.split()[1]) for line in f if "ctxt_switches" in line)
        except (FileNotFoundError, ProcessLookupError):
            continue
        out[tid] = (run, switches)
    return out


def _settled() -> dict[str, tuple[int, int]]:
    """The workers' counters once two reads SETTLE_INTERVAL apart agree (they sleep), or the last read."""
    previous = _counters()
    end = time.monotonic() + SETTLE_CAP
    while time.monotonic() < end:
        time.sleep(SETTLE_INTERVAL)
        current = _counters()
        if current == previous:
            break
        previous = current
    return previous


def _worker_use(before, after) -> tuple[int, float]:
    """Wake-ups and CPU seconds of the workers between two settled reads."""
    switches = sum(after[t][1] - before[t][1] for t in before if t in after)
    seconds = sum(after[t][0] - before[t][0] for t in before if t in after) * 1e-9
    return switches, seconds


# ---------------------------------------------------------------- timing


def _timed(fn):
    """Wall and CPU seconds (this process's, every thread's) of one run, and its length."""
    start, cpu = time.perf_counter(), time.process_time()
    result = fn()
    return time.perf_counter() - start, time.process_time() - cpu, result.length


def measure(fn, repeats: int) -> dict:
    """Default threads and one thread, alternating, ``repeats`` each after a warm-up; the workers' share."""
    fn()  # warm-up: imports, caches, a DEM read
    runs = {"default": [], "one": []}
    lengths = set()
    before = _settled()
    for repeat in range(repeats):
        for which in ("one", "default") if repeat % 2 else ("default", "one"):
            if which == "one":
                with threadpool_limits(limits=1, user_api="blas"):
                    wall, cpu, length = _timed(fn)
            else:
                wall, cpu, length = _timed(fn)
            runs[which].append((wall, cpu))
            lengths.add((which, length))
    after = _settled()
    wakeups, worker_seconds = _worker_use(before, after)
    by = {which: {length for w, length in lengths if w == which} for which in runs}
    median = {which: tuple(statistics.median(column) for column in zip(*runs[which])) for which in runs}
    return {
        "default": median["default"][0],
        "one": median["one"][0],
        "cpu ratio": median["default"][1] / median["one"][1],
        "equal": by["default"] == by["one"] and len(by["one"]) == 1,
        "wakeups": wakeups,
        "share": worker_seconds / sum(wall for wall, _ in runs["default"]),
    }


def _spin():  # pragma: no cover - runs in the busy processes
    while True:
        pass


def busy_processes(count: int):
    """Start ``count`` processes that spin; the caller terminates them."""
    context = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    processes = [context.Process(target=_spin, daemon=True) for _ in range(count)]
    for process in processes:
        process.start()
    return processes


def by_phase(busy: bool, measure):
    """``measure()`` quiet, and with ``busy`` again beside one spinning process per core: [(phase, result)]."""
    results = []
    for phase in ("quiet", "busy") if busy else ("quiet",):
        processes = busy_processes(os.cpu_count() or 1) if phase == "busy" else []
        try:
            results.append((phase, measure()))
        finally:
            for process in processes:
                process.terminate()
    return results


def main_tree(folder: str) -> Path:
    """main's HEAD, unpacked by ``git archive`` into ``folder``: its ``src`` (the old side of a benchmark)."""
    root = Path(__file__).resolve().parent.parent
    archive = subprocess.run(["git", "archive", "main"], cwd=root, capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", folder], input=archive, check=True)
    return Path(folder) / "src"


def run_child(code: str, src: Path, timeout: float | None = None) -> subprocess.CompletedProcess:
    """``python -c code`` with the package at ``src`` on its path, numpy's default BLAS threads (every
    ``*_NUM_THREADS`` variable unset) and matplotlib's Agg backend: the finished process, its output as text
    (raises as :func:`subprocess.run` with ``check=True`` does, and on ``timeout``)."""
    env = {key: value for key, value in os.environ.items() if not key.endswith("_NUM_THREADS")}
    env.update(PYTHONPATH=str(src), MPLBACKEND="Agg")
    return subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True, timeout=timeout
    )


def json_lines(output: str) -> dict:
    """A child's printed JSON objects, one per line, merged into one dict."""
    merged: dict = {}
    for line in output.strip().splitlines():
        merged.update(json.loads(line))
    return merged


# ---------------------------------------------------------------- children: py-spy and a baseline checkout


def _child(names: list[str], repeats: int, one_thread: bool) -> None:
    """Run the named cases (a warm-up, then ``repeats`` timed runs) and print their median times as JSON."""
    times = {}
    for name in names:
        fn = CASES[name]
        fn()
        runs = []
        for _ in range(repeats):
            if one_thread:
                with threadpool_limits(limits=1, user_api="blas"):
                    runs.append(_timed(fn)[0])
            else:
                runs.append(_timed(fn)[0])
        times[name] = statistics.median(runs)
    print(json.dumps(times))


def baseline(src: str, names: list[str], repeats: int) -> dict:
    """One-thread medians of the cases with ``src`` (a checkout's src directory) first on the path."""
    env = dict(os.environ, PYTHONPATH=src)
    command = [
        sys.executable,
        __file__,
        "--child",
        "--one-thread",
        "--repeats",
        str(repeats),
        "--child-cases",
        json.dumps(names),
    ]
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        print(f"baseline {src} failed: {done.stderr.strip().splitlines()[-1:]}", file=sys.stderr)
        return {}
    return json.loads(done.stdout.strip().splitlines()[-1])


def spy(names: list[str]) -> dict:
    """Per case, the share of the child's main-thread samples inside OpenBLAS's thread dispatch (py-spy, native)."""
    if shutil.which("py-spy") is None:
        return {}
    with tempfile.TemporaryDirectory() as directory:
        raw = Path(directory) / "samples.txt"
        command = [
            "py-spy",
            "record",
            "--native",
            "--rate",
            str(SPY_RATE),
            "--format",
            "raw",
            "--output",
            str(raw),
            "--",
            sys.executable,
            __file__,
            "--child",
            "--repeats",
            "1",
            "--child-cases",
            json.dumps(names),
        ]
        done = subprocess.run(command, capture_output=True, text=True, check=False)
        if done.returncode != 0 or not raw.exists():
            print(f"py-spy failed: {done.stderr.strip().splitlines()[-1:]}", file=sys.stderr)
            return {}
        function_of = {CASES[name].__name__: name for name in names}
        total, threaded = Counter(), Counter()
        for line in raw.read_text().splitlines():
            stack, _, count = line.rpartition(" ")
            frames = stack.split(";")
            case = next((function_of[f.split(" ")[0]] for f in frames if f.split(" ")[0] in function_of), None)
            if case is None:
                continue
            total[case] += int(count)
            if any(marker in frame for frame in frames for marker in THREADED_FRAMES):
                threaded[case] += int(count)
        return {name: threaded[name] / total[name] for name in names if total[name]}


# ---------------------------------------------------------------- the table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="3 repeats, the DEM once a side, no k-NN case")
    parser.add_argument("--repeats", type=int, default=None, help="timed runs of each side (default 5, quick 3)")
    parser.add_argument("--spy", action="store_true", help="also py-spy's share of samples in threaded BLAS")
    parser.add_argument("--baseline-src", default=None, help="a checkout's src: its one-thread times too")
    parser.add_argument("--cases", default=None, help="a regular expression on case names")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--one-thread", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--child-cases", default="[]", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        _child(json.loads(args.child_cases), args.repeats, args.one_thread)
        return
    repeats = args.repeats or (3 if args.quick else 5)
    names = list(CASES)
    if args.quick:
        names = [name for name in names if name != "k-NN graph one-peak, 10^4 samples"]
    if args.cases:
        import re

        names = [name for name in names if re.search(args.cases, name)]
    blas = [
        f"{i['prefix']} {i['version']} ({i['num_threads']} threads)"
        for i in threadpool_info()
        if i["user_api"] == "blas"
    ]
    print(
        f"numpy {np.__version__}, BLAS: {'; '.join(blas)}; {os.cpu_count()} cores; "
        f"{len(_WORKERS)} OpenBLAS worker threads watched; median of {repeats}"
    )
    results = {}
    for phase in ("quiet", "busy"):
        processes = busy_processes(os.cpu_count() or 1) if phase == "busy" else []
        try:
            for name in names:
                count = min(1 if args.quick else SLOW_REPEATS, repeats) if name in SLOW_CASES else repeats
                results[phase, name] = measure(CASES[name], count)
                print(f"  {phase}: {name} done", file=sys.stderr, flush=True)
        finally:
            for process in processes:
                process.terminate()
            for process in processes:
                process.join()
    shares = spy(names) if args.spy else {}
    old = baseline(args.baseline_src, names, 1 if args.quick else 3) if args.baseline_src else {}
    header = [
        "case",
        "quiet default s",
        "quiet 1 thread s",
        "ratio",
        "busy default s",
        "busy 1 thread s",
        "ratio",
        "CPU-time ratio",
        "same length",
        "worker wake-ups",
        "worker CPU / default time",
    ]
    if args.spy:
        header.append("py-spy: in threaded BLAS")
    if args.baseline_src:
        header.append("baseline 1 thread s")
    print("| " + " | ".join(header) + " |")
    print("|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|")
    worst = 0.0
    for name in names:
        quiet, busy = results["quiet", name], results["busy", name]
        ratios = (quiet["default"] / quiet["one"], busy["default"] / busy["one"])
        if name not in GRAPH_CASES:
            worst = max(worst, *ratios)
        row = [
            name,
            f"{quiet['default']:.3f}",
            f"{quiet['one']:.3f}",
            f"{ratios[0]:.2f}",
            f"{busy['default']:.3f}",
            f"{busy['one']:.3f}",
            f"{ratios[1]:.2f}",
            f"{quiet['cpu ratio']:.2f} / {busy['cpu ratio']:.2f}",
            "yes" if quiet["equal"] and busy["equal"] else "NO",
            f"{quiet['wakeups']} / {busy['wakeups']}",
            f"{quiet['share']:.1%} / {busy['share']:.1%}",
        ]
        if args.spy:
            row.append(f"{shares[name]:.1%}" if name in shares else "n/a")
        if args.baseline_src:
            row.append(f"{old[name]:.3f}" if name in old else "n/a")
        print("| " + " | ".join(row) + " |")
    verdict = "holds" if worst <= TARGET else "MISSED"
    woken = sum(results[key]["wakeups"] for key in results)
    print(
        f"Target (every geodesic's default-thread time within {TARGET}x of one thread, quiet and busy): "
        f"{verdict}, worst ratio {worst:.2f}; OpenBLAS's workers woke {woken} times in all the default runs "
        "(0: no BLAS call was threaded, and a ratio away from 1 is the machine's noise). "
        "CPU-time ratios, wake-ups and CPU shares: quiet / busy."
    )


if __name__ == "__main__":
    main()
