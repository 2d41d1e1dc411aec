"""Large single runs: rm-dijkstra on a k-NN graph of 10^5 and 10^6 samples, stage by stage, time and memory.

One table (:func:`large_knn_table`): the one-peak scenario, ``plan("rm-dijkstra",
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

    python benchmarks/bench_batch.py
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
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
    return {"samples": samples, "k": k, "edges": result.diagnostics["edges"], "length": result.length,
            "timings": {name: result.timings[name] for name in (*_STAGES, "total")},
            "peak": peak, "run_peak": peak - before, "estimate": roadmap_bytes("knn", samples, k=k)}


def run_row(samples: int) -> dict:
    """:func:`knn_row` in a fresh Python process, BLAS on one thread."""
    env = {**os.environ, **{name: "1" for name in _THREAD_VARIABLES}}
    code = f"import json, sys; sys.path.insert(0, {str(HERE)!r}); import bench_batch; " \
           f"print(json.dumps(bench_batch.knn_row({int(samples)})))"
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
    print(f"rm-dijkstra, graph='knn', {SCENARIO!r}, rng={SEED}; seconds (best of {repeat}); peak RSS of the "
          "process, and above its RSS before the run, in MiB\n")
    print("| samples | k | edges | samples s | graph s | connect s | search s | total s | peak RSS | run's peak "
          "| estimate |")
    print("|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|")
    for row in rows:
        times = " | ".join(f"{row['timings'][name]:.2f}" for name in (*_STAGES, "total"))
        print(f"| {row['samples']:,} | {row['k']} | {row['edges']:,} | {times} | {row['peak'] / _MIB:,.0f} | "
              f"{row['run_peak'] / _MIB:,.0f} | {row['estimate'] / _MIB:,.0f} |")
    if len(rows) >= 2:
        first, last = rows[0], rows[-1]
        growth = last["timings"]["total"] / first["timings"]["total"]
        edges = last["edges"] / first["edges"]
        verdict = "within" if growth <= GROWTH_TARGET else "over"
        print(f"\ngrowth {first['samples']:,} -> {last['samples']:,} samples: {growth:.1f}x the total time "
              f"({edges:.1f}x the edges), {verdict} the target of {GROWTH_TARGET:g}x")
    return rows


if __name__ == "__main__":
    large_knn_table()
