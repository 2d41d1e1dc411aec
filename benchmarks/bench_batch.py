"""Beyond one process: a batch of queries on a pool and on a Dask cluster; and one very large k-NN roadmap.

Two tables, in one run:

1. :func:`batch_table`: 1000 random queries on one 10^4-sample k-NN planner (one-peak),
   answered serially (``query_many``, ``jobs=1``), on a local pool of 2 processes
   (``jobs=2``) and on a Dask ``LocalCluster`` of 2 worker processes with one thread
   each (``client=``), with the wall time of each, its speed-up over the serial run, and
   whether every result equals the serial one float for float (length and vertices).
   The cluster runs twice: with Dask's default worker environment, and without the
   ``MALLOC_TRIM_THRESHOLD_`` it sets (see :data:`_MALLOC_TRIM`). The cluster's start is
   timed apart (once per session in real use).
2. :func:`large_knn_table`: the one-peak scenario, ``plan("rm-dijkstra",
graph="knn", samples=N, rng=0)`` with PRM*'s k, for N = 10^5 and 10^6. Each row
runs in a fresh Python process (``sys.executable -c``), after an untimed
warm-up plan of 200 samples (imports and first calls), and reports the edges,
the plan's own stage times (``result.timings``: samples, graph, connect,
search, and the total, which includes the path's length), the process's
peak resident memory (``VmHWM`` from /proc/self/status, where Linux keeps it
per address space; ``ru_maxrss`` elsewhere), the run's own peak (that, less
the resident memory before the run: the interpreter and libraries take about
100 MiB) and the planner's memory estimate for the run
(:func:`rmdijkstra.budget.roadmap_bytes`, which must not be below the run's
peak). The last line is the growth of the total time from 10^5 to 10^6
samples: the target is at most 12x, with 10^6 samples within 30 s and 4 GiB.
With ``repeat`` > 1 each row runs that many times, each in its own process,
the sizes taking turns, and shows the fastest run's times and the largest
peak: on a shared machine single runs vary by tens of per cent.

BLAS runs on one thread (``OMP_NUM_THREADS=1``, set before numpy loads it in
each row's process); the k-d tree's query uses every core (``workers=-1``).

Run from the repository root::

    python benchmarks/bench_batch.py            # both tables
    python benchmarks/bench_batch.py batch      # one of them: batch, large
    python benchmarks/bench_batch.py large --repeat 3
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCENARIO = "one-peak"
SEED = 0
#: Sample counts of the large k-NN table's rows.
LARGE_SIZES = (10**5, 10**6)
#: The target growth of the total time from the first size to the second.
GROWTH_TARGET = 12.0
# Samples of the untimed warm-up plan in each row's process.
_WARM_UP_SAMPLES = 200
_STAGES = ("samples", "graph", "connect", "search")
_MIB = 2.0**20
_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
#: The batch table: this many queries on a planner of this many k-NN samples, on this many workers.
BATCH_QUERIES = 1000
BATCH_SAMPLES = 10_000
BATCH_WORKERS = 2
# The queries' ends keep this far inside the scenario's bounds.
_INSET = 1.0
# Dask's nanny gives its workers this glibc setting, which also fixes malloc's mmap threshold: every query's
# fresh copy of the roadmap is then mapped and faulted in anew (the batch table runs the cluster with and without).
_MALLOC_TRIM = "MALLOC_TRIM_THRESHOLD_"


def rss_bytes() -> tuple[int, int]:
    """This process's (current, peak) resident memory in bytes: ``VmRSS`` and ``VmHWM`` where Linux has them.

    Elsewhere both are ``ru_maxrss``. (Linux's ``ru_maxrss`` survives exec: a
    child started by a large parent would report the parent's size; ``VmHWM``
    belongs to this address space.)
    """
    try:
        with open("/proc/self/status") as status:
            fields = dict(line.split(":", 1) for line in status if ":" in line)
        return int(fields["VmRSS"].split()[0]) * 1024, int(fields["VmHWM"].split()[0]) * 1024
    except (OSError, KeyError, ValueError):
        scale = 1 if sys.platform == "darwin" else 1024  # bytes on macOS, KiB elsewhere
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale
        return peak, peak


def knn_row(samples: int) -> dict:
    """One large k-NN run in this process (call it in a fresh one): its edges, stage times, peak memory, estimate."""
    import rmdijkstra
    from rmdijkstra.budget import roadmap_bytes

    scenario = rmdijkstra.scenario(SCENARIO)
    scenario.plan("rm-dijkstra", graph="knn", samples=_WARM_UP_SAMPLES, rng=SEED)
    before, _ = rss_bytes()
    result = scenario.plan("rm-dijkstra", graph="knn", samples=samples, rng=SEED)
    _, peak = rss_bytes()
    k = result.options["k"]
    return {
        "samples": samples,
        "k": k,
        "edges": result.diagnostics["edges"],
        "length": result.length,
        "timings": {name: result.timings[name] for name in (*_STAGES, "total")},
        "peak": peak,
        "run_peak": peak - before,
        "estimate": roadmap_bytes("knn", samples, k=k),
    }


def run_row(samples: int) -> dict:
    """:func:`knn_row` in a fresh Python process, BLAS on one thread."""
    env = {**os.environ, **{name: "1" for name in _THREAD_VARIABLES}}
    code = (
        f"import json, sys; sys.path.insert(0, {str(HERE)!r}); import bench_batch; "
        f"print(json.dumps(bench_batch.knn_row({int(samples)})))"
    )
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def best_row(runs: list[dict]) -> dict:
    """The fastest of some runs of one size (by total time), with the largest peaks of them all."""
    best = min(runs, key=lambda run: run["timings"]["total"])
    return {**best, "peak": max(run["peak"] for run in runs), "run_peak": max(run["run_peak"] for run in runs)}


def large_knn_table(sizes=LARGE_SIZES, repeat: int = 1) -> list[dict]:
    """Print the markdown table of large k-NN runs (one fresh process per run) and return its rows.

    With ``repeat`` > 1 the sizes take turns (10^5, 10^6, 10^5, ...), so that
    a busy spell of the machine slows runs of every size alike.
    """
    runs = [[] for _ in sizes]
    for _ in range(repeat):
        for samples, done in zip(sizes, runs):
            done.append(run_row(samples))
    rows = [best_row(done) for done in runs]
    print(
        f"rm-dijkstra, graph='knn', {SCENARIO!r}, rng={SEED}; seconds (best of {repeat}); peak RSS of the "
        "process, and above its RSS before the run, in MiB\n"
    )
    print(
        "| samples | k | edges | samples s | graph s | connect s | search s | total s | peak RSS | run's peak "
        "| estimate |"
    )
    print("|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|")
    for row in rows:
        times = " | ".join(f"{row['timings'][name]:.2f}" for name in (*_STAGES, "total"))
        print(
            f"| {row['samples']:,} | {row['k']} | {row['edges']:,} | {times} | {row['peak'] / _MIB:,.0f} | "
            f"{row['run_peak'] / _MIB:,.0f} | {row['estimate'] / _MIB:,.0f} |"
        )
    if len(rows) >= 2:
        first, last = rows[0], rows[-1]
        growth = last["timings"]["total"] / first["timings"]["total"]
        edges = last["edges"] / first["edges"]
        verdict = "within" if growth <= GROWTH_TARGET else "over"
        print(
            f"\ngrowth {first['samples']:,} -> {last['samples']:,} samples: {growth:.1f}x the total time "
            f"({edges:.1f}x the edges), {verdict} the target of {GROWTH_TARGET:g}x"
        )
    return rows


def batch_table(queries: int = BATCH_QUERIES, samples: int = BATCH_SAMPLES, workers: int = BATCH_WORKERS) -> list[dict]:
    """Print the batch table (serial, a local pool, a Dask LocalCluster) and return its rows."""
    import pickle

    import numpy as np
    from dask.distributed import Client, LocalCluster

    import rmdijkstra

    scenario = rmdijkstra.scenario(SCENARIO)
    began = time.perf_counter()
    planner = scenario.planner(graph="knn", samples=samples, rng=SEED)
    built = time.perf_counter() - began
    xmin, xmax, ymin, ymax = scenario.bounds
    ends = np.random.default_rng(SEED).uniform(0.0, 1.0, (queries, 2, 2))
    pairs = np.stack(
        [
            xmin + _INSET + ends[..., 0] * (xmax - xmin - 2 * _INSET),
            ymin + _INSET + ends[..., 1] * (ymax - ymin - 2 * _INSET),
        ],
        axis=-1,
    )
    size = len(pickle.dumps(planner, protocol=pickle.HIGHEST_PROTOCOL))
    print(
        f"{queries} queries on one {samples:,}-sample k-NN planner ({SCENARIO}, rng={SEED}; built in {built:.2f} s, "
        f"{size / _MIB:.1f} MiB pickled), BLAS on one thread\n"
    )
    print("| how | workers | wall time | queries / s | vs serial | equal to serial | the planner sent |")
    print("|---|--:|--:|--:|--:|:-:|---|")
    rows = []

    def row(how, count, seconds, results, sent):
        equal = all(a.length == b.length and np.array_equal(a.vertices, b.vertices) for a, b in zip(serial, results))
        rows.append({"how": how, "workers": count, "seconds": seconds, "equal": equal})
        print(
            f"| {how} | {count} | {seconds:.2f} s | {queries / seconds:,.0f} | {serial_seconds / seconds:.2f}x | "
            f"{'yes' if equal else 'NO'} | {sent} |"
        )

    began = time.perf_counter()
    serial = planner.query_many(pairs, progress=False)
    serial_seconds = time.perf_counter() - began
    row("serial (`query_many`, jobs=1)", 1, serial_seconds, serial, "-")
    began = time.perf_counter()
    pooled = planner.query_many(pairs, jobs=workers, progress=False)
    row(f"local pool (jobs={workers})", workers, time.perf_counter() - began, pooled, "once per worker, at its start")
    import dask

    environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ"))
    for label, worker_environ in (
        ("Dask's default worker environment", environ),
        ("without MALLOC_TRIM_THRESHOLD_", {name: value for name, value in environ.items() if name != _MALLOC_TRIM}),
    ):
        with dask.config.set({"distributed.nanny.pre-spawn-environ": worker_environ}):
            began = time.perf_counter()
            with (
                LocalCluster(
                    n_workers=workers, threads_per_worker=1, dashboard_address=":0", silence_logs=logging.ERROR
                ) as cluster,
                Client(cluster) as client,
            ):
                started = time.perf_counter() - began
                began = time.perf_counter()
                remote = planner.query_many(pairs, client=client, progress=False)
                row(
                    f"Dask LocalCluster, {workers} worker processes, {label} (its start, {started:.1f} s, apart)",
                    workers,
                    time.perf_counter() - began,
                    remote,
                    "scattered once (broadcast)",
                )
    return rows


TABLES = {"batch": batch_table, "large": large_knn_table}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tables", nargs="*", metavar="TABLE", help=f"which tables ({', '.join(TABLES)}; default all)")
    parser.add_argument("--repeat", type=int, default=1, help="runs per size of the large table (the best shown)")
    args = parser.parse_args()
    unknown = [name for name in args.tables if name not in TABLES]
    if unknown:
        parser.error(f"unknown table {unknown[0]!r}; valid: {', '.join(TABLES)}")
    for name in args.tables or list(TABLES):
        print(f"\n## {name}\n")
        if name == "large":
            large_knn_table(repeat=args.repeat)
        else:
            TABLES[name]()


if __name__ == "__main__":
    main()
