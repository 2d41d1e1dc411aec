"""Length accuracy and time of rmdijkstra's planners against exact polyhedral geodesics.

For each of the paper's scenarios (one-peak, three-peaks, four-peaks; start
(0, 0), goal (10, 10) on [-1, 11]^2) it prints one table: method, settings,
length, relative error against the true geodesic length (shooting the geodesic
ODE and collocation, agreeing to 1e-12), and time in seconds. The rows:

* ``rm-dijkstra`` on the complete graph (exact pruned search), n = 500, 2000,
  5000 random samples (seed 0) and the paper's n (500 / 700); best of 3 runs,
  of 1 for n = 5000;
* ``rm-dijkstra`` on the k-NN graph (PRM* k), n = 500, 2000, 5000, 10^4, 10^5
  (seed 0); best of 3 runs, the 10^5 run once in a fresh subprocess that
  also measures its peak resident memory (``VmHWM``);
* ``geodesic`` (the smooth geodesic, rtol 1e-10); best of 5 after a warm-up;
* potpourri3d's ``EdgeFlipGeodesicSolver`` (exact polyhedral geodesic by edge
  flips) and pygeodesic's ``PyGeodesicAlgorithmExact`` (exact MMP) on the
  triangulated height grid with 241 and 481 points per side (spacing 0.05 and
  0.025, so start and goal are grid vertices; every cell is split along its
  (i, j)-(i+1, j+1) diagonal). The time is solver construction plus the path
  query, what a user pays; building the mesh is reported separately.
  pygeodesic runs in a subprocess and is stopped after --timeout seconds
  (default 60); its 481 mesh runs only if the 241 one finished in time.

Then one verdict line per scenario: did ``geodesic`` reach 1e-8 relative
error faster than every peer (potpourri3d, pygeodesic) row reached 1e-5; was
it faster than rm-dijkstra at the paper's sample count; and the 10^5 k-NN
run's time and peak memory. Every rm-dijkstra time is ``timings["total"]``
after one small warm-up run of the same graph kind (imports, caches).

A second table covers the cases of ``tests/exact_geodesics.py`` whose true
length is known in closed form (developable sines, a tanh cliff, a parabola,
a ramp, planes, surfaces of revolution, scaled and UTM-shifted copies), the
near tie and the random hills (no closed form: their reference is the
shortest geodesic shooting found, an upper bound, marked ``<=``). One row per
case: the exact length; ``geodesic``'s length, relative error, error
estimate, whether it converged and its time (best of 3, of 1 for the
expensive amplitude-100 sine); rm-dijkstra on the complete graph with 2000
samples (seed 0) and on the k-NN graph with 10^4 (seed 0), relative error and
time (1 run each); potpourri3d's edge-flip and pygeodesic's MMP on the
241 x 241 height grid (start and goal are grid vertices), relative error and
time. Then verdicts for the targets: relative error <= 1e-10 on the analytic
rows (<= 1e-8 on the amplitude-100 sine), ``geodesic`` faster than
rm-dijkstra with 2000 samples on every row, and ``geodesic`` within 30 ms on
each of the paper's scenarios.

BLAS runs on one thread (threadpoolctl where installed, and the thread
variables set before numpy is imported): the geodesic's dense solves are
small, and on few cores BLAS's own threads only contend.

Run from the repository root::

    pip install -e ".[bench]"
    python benchmarks/bench_geodesic.py                # both tables; a quarter of an hour (pygeodesic dominates)
    python benchmarks/bench_geodesic.py --quick        # skips n >= 10^4, the 481 meshes, pygeodesic on the cases
    python benchmarks/bench_geodesic.py --exact-only   # only the closed-form cases (and the 30 ms verdict)
    python benchmarks/bench_geodesic.py --exact-only --quick --cases "sin|plane"   # a regex on case names
"""

from __future__ import annotations

import argparse
import contextlib
import multiprocessing as mp
import os
import platform
import re
import resource
import sys
import time
from pathlib import Path

# BLAS on one thread, before numpy loads it (and in the spawned workers, which inherit the environment),
# when this script runs; not when another benchmark imports it for its cases (bench_dem.py measures with
# numpy's default threads, and its workers would inherit the setting).
if __name__ == "__main__":
    for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_variable, "1")

import numpy as np

import rmdijkstra

# The closed-form cases live with the tests; the spawned workers re-run this, so they find them too.
TESTS = Path(__file__).resolve().parents[1] / "tests"
if str(TESTS) not in sys.path:
    sys.path.insert(0, str(TESTS))

#: The true geodesic lengths (geodesic ODE shooting and collocation agree to 1e-12).
TRUE_LENGTH = {
    "one-peak": 15.1479716562735,
    "three-peaks": 15.3431706200089,
    "four-peaks": 15.3381636146172,
}

COMPLETE_SIZES = (500, 2000, 5000)
KNN_SIZES = (500, 2000, 5000, 10**4, 10**5)
LARGE = 10**4  # --quick skips n >= LARGE
MESH_SIDES = (241, 481)
SEED = 0
GEODESIC_TOL, PEER_TOL = 1e-8, 1e-5

# The closed-form table.
EXACT_RM_SAMPLES = 2000  # rm-dijkstra, complete graph
EXACT_KNN_SAMPLES = 10**4  # rm-dijkstra, k-NN graph (skipped by --quick, being >= LARGE)
EXACT_MESH_SIDE = 241  # grid points per side of the peers' height mesh
EXACT_GEODESIC_REPEATS = 3  # best of, after the case's first run (1 for expensive cases)
SCENARIO_GEODESIC_BUDGET = 0.030  # seconds: the target for geodesic on each of the paper's scenarios


# ---------------------------------------------------------------- helpers


def rel_error(scenario_name: str, length: float) -> float:
    """Signed relative error (length - true) / true."""
    true = TRUE_LENGTH[scenario_name]
    return (length - true) / true


def _param(result, key: str):
    """An option as used (``result.options``) or a measured figure (``result.diagnostics``), or "?"."""
    for source in (result.options, result.diagnostics):
        if key in source:
            return source[key]
    return "?"


def best_of(repeats: int, run):
    """Run ``run()`` ``repeats`` times; the result with the least time. ``run`` returns (time, payload)."""
    best = None
    for _ in range(repeats):
        t, payload = run()
        if best is None or t < best[0]:
            best = (t, payload)
    return best


def grid_mesh(surface, bounds, m: int):
    """Vertices (x, y, z(x, y)) of an m x m grid over bounds and its faces, two triangles per cell."""
    xmin, xmax, ymin, ymax = bounds
    xs, ys = np.linspace(xmin, xmax, m), np.linspace(ymin, ymax, m)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    x, y = X.ravel(), Y.ravel()
    V = np.column_stack([x, y, surface.height(x, y)]).astype(np.float64)
    idx = np.arange(m * m).reshape(m, m)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    # Counter-clockwise in the plane, split along the (i, j)-(i+1, j+1) diagonal.
    F = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])]).astype(np.int32)
    return V, F


def vertex_index(V, point, tol: float = 1e-9) -> int:
    """The mesh vertex nearest to ``point`` (which must be a grid vertex, to within ``tol``)."""
    dist = np.hypot(V[:, 0] - point[0], V[:, 1] - point[1])
    i = int(np.argmin(dist))
    if dist[i] > tol:
        raise ValueError(f"{tuple(point)} is not a grid vertex (nearest is {dist[i]:.3g} away)")
    return i


def build_mesh(name: str, m: int):
    """The scenario's m x m mesh, the start and goal vertex ids, and the seconds it took to build."""
    s = rmdijkstra.scenario(name)
    began = time.perf_counter()
    V, F = grid_mesh(s.surface, s.bounds, m)
    i0, i1 = vertex_index(V, s.start), vertex_index(V, s.goal)
    return V, F, i0, i1, time.perf_counter() - began


# ---------------------------------------------------------------- subprocess workers (spawned)


def _pygeodesic_worker(conn, name: str, m: int) -> None:
    """Build the scenario's mesh, then time PyGeodesicAlgorithmExact on it (:func:`_pygeodesic_mesh_worker`)."""
    try:
        V, F, i0, i1, _ = build_mesh(name, m)
    except Exception as exc:  # noqa: BLE001 - report, do not hang the parent
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        conn.close()
        return
    _pygeodesic_mesh_worker(conn, V, F, i0, i1)


def _pygeodesic_mesh_worker(conn, V, F, i0: int, i1: int) -> None:
    """PyGeodesicAlgorithmExact construction + query on a given mesh (the closed-form cases' meshes)."""
    try:
        import pygeodesic.geodesic as geodesic

        conn.send(("ready", None))
        began = time.perf_counter()
        algo = geodesic.PyGeodesicAlgorithmExact(V, F)
        distance, path = algo.geodesicDistance(i0, i1)
        elapsed = time.perf_counter() - began
        conn.send(("done", (float(distance), elapsed, len(path))))
    except Exception as exc:  # noqa: BLE001 - report, do not hang the parent
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


def _memory_mib() -> tuple[float, float]:
    """(current, peak) resident memory of this process in MiB.

    From ``VmRSS``/``VmHWM`` in /proc/self/status where there is one: that
    high-water mark belongs to this process's own address space. (Linux's
    ``ru_maxrss`` survives exec, so a spawned child would report the parent's
    size at fork time.) Elsewhere both are ``ru_maxrss``.
    """
    try:
        with open("/proc/self/status") as f:
            fields = dict(line.split(":", 1) for line in f if ":" in line)
        return int(fields["VmRSS"].split()[0]) / 1024.0, int(fields["VmHWM"].split()[0]) / 1024.0
    except (OSError, KeyError, ValueError):
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / (1024.0 if sys.platform != "darwin" else 2**20)
        return peak, peak


def _knn_memory_worker(conn, name: str, n: int) -> None:
    """One k-NN rm-dijkstra run of n samples in a fresh process: length, time, params, RSS."""
    try:
        s = rmdijkstra.scenario(name)
        s.plan("rm-dijkstra", rng=SEED, samples=200, graph="knn")  # warm-up (imports)
        baseline, _ = _memory_mib()
        r = s.plan("rm-dijkstra", rng=SEED, samples=n, graph="knn")
        _, peak = _memory_mib()
        conn.send(("done", (r.length, r.timings["total"], _param(r, "k"), _param(r, "edges"), peak, baseline)))
    except Exception as exc:  # noqa: BLE001 - report, do not hang the parent
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


def run_in_subprocess(target, args, timeout: float | None, setup_timeout: float = 300.0):
    """Run ``target(conn, *args)`` in a spawned process.

    The worker may send ("ready", None) after its set-up; ``timeout`` counts
    from then (from the start if it never does). Returns ("done", payload),
    ("error", message) or ("timeout", None).
    """
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=target, args=(child, *args), daemon=True)
    proc.start()
    child.close()
    try:
        if not parent.poll(setup_timeout):
            return ("timeout", None)
        try:
            message = parent.recv()
        except EOFError:
            return ("error", "worker died during set-up")
        if message[0] == "ready":
            if not parent.poll(timeout):
                return ("timeout", None)
            try:
                message = parent.recv()
            except EOFError:
                proc.join(5)
                return ("error", f"worker died (exit code {proc.exitcode})")
        return message
    finally:
        if proc.is_alive():
            proc.terminate()  # only the process started here, by its handle
        proc.join(10)
        if proc.is_alive():
            proc.kill()
            proc.join()
        parent.close()


# ---------------------------------------------------------------- one scenario


class Table:
    def __init__(self, name: str):
        self.name = name
        self.rows = []  # dicts: method, settings, length, error, time, note

    def add(self, method, settings, length=None, time_s=None, note=None, **extra):
        error = rel_error(self.name, length) if length is not None else None
        row = dict(method=method, settings=settings, length=length, error=error, time=time_s, note=note, **extra)
        self.rows.append(row)
        return row

    def print(self):
        true = TRUE_LENGTH[self.name]
        s = rmdijkstra.scenario(self.name)
        print(f"\n=== {self.name}  (true length {true:.13f}; paper's n = {s.samples}) ===")
        header = f"{'method':<14} {'settings':<58} {'length':>17} {'rel. error':>11} {'time [s]':>18}"
        print(header)
        print("-" * len(header))
        for r in self.rows:
            length = f"{r['length']:.13f}" if r["length"] is not None else "-"
            error = f"{r['error']:+.2e}" if r["error"] is not None else "-"
            t = r["note"] if r["note"] is not None else f"{r['time']:.4f}"
            print(f"{r['method']:<14} {r['settings']:<58} {length:>17} {error:>11} {t:>18}")


def bench_scenario(name: str, quick: bool, timeout: float) -> tuple[Table, dict]:
    import potpourri3d as pp3d

    s = rmdijkstra.scenario(name)
    table = Table(name)
    info = {}

    # rm-dijkstra, complete graph (pruned exact search)
    s.plan("rm-dijkstra", rng=SEED, samples=100)  # warm-up
    sizes = sorted(set(COMPLETE_SIZES) | {s.samples})
    for n in sizes:
        repeats = 1 if n >= 5000 else 3

        def run(n=n):
            r = s.plan("rm-dijkstra", rng=SEED, samples=n)
            return r.timings["total"], r

        t, r = best_of(repeats, run)
        paper = ", paper's n" if n == s.samples else ""
        row = table.add(
            "rm-dijkstra",
            f"complete n={n}{paper}, {_param(r, 'edges')} weighed, best of {repeats}",
            r.length,
            t,
            kind="rm",
        )
        if n == s.samples:
            info["paper"] = row

    # rm-dijkstra, k-NN graph
    s.plan("rm-dijkstra", rng=SEED, samples=100, graph="knn")  # warm-up
    for n in KNN_SIZES:
        if quick and n >= LARGE:
            continue
        if n >= 10**5:
            status, payload = run_in_subprocess(_knn_memory_worker, (name, n), timeout=None)
            if status != "done":
                table.add("rm-dijkstra", f"k-NN n={n}", note=f"{status}: {payload}", kind="rm")
                info["knn_big"] = (status, payload)
                continue
            length, t, k, edges, peak_mib, base_mib = payload
            table.add("rm-dijkstra", f"k-NN n={n} k={k}, {edges} edges, 1 run (subproc.)", length, t, kind="rm")
            info["knn_big"] = ("done", dict(n=n, time=t, peak=peak_mib, baseline=base_mib))
            continue

        def run(n=n):
            r = s.plan("rm-dijkstra", rng=SEED, samples=n, graph="knn")
            return r.timings["total"], r

        t, r = best_of(3, run)
        table.add(
            "rm-dijkstra",
            f"k-NN n={n} k={_param(r, 'k')}, {_param(r, 'edges')} edges, best of 3",
            r.length,
            t,
            kind="rm",
        )

    # geodesic
    s.plan("geodesic")  # warm-up

    def run_geodesic():
        r = s.plan("geodesic")
        return r.timings["total"], r

    t, r = best_of(5, run_geodesic)
    info["geodesic"] = table.add(
        "geodesic",
        f"degree {_param(r, 'degree')}, rtol {_param(r, 'rtol'):g}, est. err {r.error_estimate:.1e}, best of 5",
        r.length,
        t,
        kind="geodesic",
    )

    # potpourri3d and pygeodesic on the grid meshes
    pyg_ok = True
    for m in MESH_SIDES:
        if quick and m > MESH_SIDES[0]:
            continue
        V, F, i0, i1, mesh_time = build_mesh(name, m)
        h = (s.bounds[1] - s.bounds[0]) / (m - 1)

        def run_pp3d():
            began = time.perf_counter()
            solver = pp3d.EdgeFlipGeodesicSolver(V, F)
            path = solver.find_geodesic_path(i0, i1)
            elapsed = time.perf_counter() - began
            return elapsed, float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())

        t, length = run_pp3d()
        repeats = 1
        if t < 1.0:  # cheap enough to repeat
            t2, _ = best_of(2, run_pp3d)
            t, repeats = min(t, t2), 3
        table.add(
            "potpourri3d",
            f"edge-flip, {m}^2 grid h={h:g}, mesh {mesh_time:.3f} s, best of {repeats}",
            length,
            t,
            kind="peer",
        )

        label = f"exact MMP, {m}^2 grid h={h:g}, mesh {mesh_time:.3f} s, 1 run"
        if not pyg_ok:
            table.add("pygeodesic", label, note="not run (smaller > limit)", kind="peer")
            continue
        status, payload = run_in_subprocess(_pygeodesic_worker, (name, m), timeout=timeout)
        if status == "done":
            distance, elapsed, _ = payload
            table.add("pygeodesic", label, distance, elapsed, kind="peer")
        elif status == "timeout":
            pyg_ok = False
            table.add("pygeodesic", label, note=f"> {timeout:g} s (stopped)", kind="peer")
        else:
            pyg_ok = False
            table.add("pygeodesic", label, note="failed", kind="peer")
            print(f"[{name}] pygeodesic {m}^2 failed: {payload}", file=sys.stderr)
    return table, info


def verdict(table: Table, info: dict) -> list[str]:
    geo = info["geodesic"]
    geo_ok = abs(geo["error"]) <= GEODESIC_TOL
    peers = {}
    for r in table.rows:
        if r["kind"] == "peer":
            peers.setdefault(r["method"], []).append(r)
    parts, beaten = [], True
    for peer, rows in peers.items():
        done = [r for r in rows if r["error"] is not None]
        if not done:
            parts.append(f"{peer}: no row finished")
            continue
        best = min(done, key=lambda r: abs(r["error"]))
        reached = [r for r in done if abs(r["error"]) <= PEER_TOL]
        text = f"{peer} best |err| {abs(best['error']):.1e} in {best['time']:.3f} s"
        if reached:
            fastest = min(reached, key=lambda r: r["time"])
            text += f", 1e-5 first in {fastest['time']:.3f} s"
            if not geo["time"] < fastest["time"]:
                beaten = False
        else:
            text += ", never 1e-5"
        parts.append(text)
    answer = "YES" if geo_ok and beaten else "NO"
    if geo_ok and not any(
        abs(r["error"]) <= PEER_TOL for rows in peers.values() for r in rows if r["error"] is not None
    ):
        answer = "YES (no peer row reached 1e-5 at all)"
    why = "" if geo_ok else f" (geodesic |err| {abs(geo['error']):.1e} > 1e-8)"
    lines = [
        f"{table.name}: geodesic |err| {abs(geo['error']):.1e} in {geo['time']:.4f} s; faster to 1e-8 than "
        f"every peer to 1e-5: {answer}{why} [{'; '.join(parts)}]"
    ]
    paper = info["paper"]
    faster = "YES" if geo["time"] < paper["time"] else "NO"
    lines.append(
        f"{table.name}: geodesic ({geo['time']:.4f} s) faster than rm-dijkstra at the paper's "
        f"n={rmdijkstra.scenario(table.name).samples} ({paper['time']:.4f} s, |err| "
        f"{abs(paper['error']):.1e}): {faster}"
    )
    big = info.get("knn_big")
    if big is None:
        lines.append(f"{table.name}: rm-dijkstra k-NN n=10^5: skipped (--quick)")
    elif big[0] != "done":
        lines.append(f"{table.name}: rm-dijkstra k-NN n=10^5: {big[0]} ({big[1]})")
    else:
        b = big[1]
        lines.append(
            f"{table.name}: rm-dijkstra k-NN n=10^5: {b['time']:.2f} s, peak RSS {b['peak']:.0f} MiB "
            f"({b['peak'] - b['baseline']:.0f} MiB above the {b['baseline']:.0f} MiB after import + warm-up)"
        )
    return lines


# ---------------------------------------------------------------- the closed-form cases


def _attempt(run):
    """``run()`` or the exception's one-line description (a failing method must not lose the table)."""
    try:
        return run(), None
    except Exception as exc:  # noqa: BLE001 - the row says what failed
        return None, f"{type(exc).__name__}: {str(exc).splitlines()[0][:60]}"


def _quiet():
    """Warnings (rm-dijkstra's misjudged edges, the geodesic's unreached tolerance) off the table: the row says it."""
    import warnings

    stack = contextlib.ExitStack()
    stack.enter_context(warnings.catch_warnings())
    warnings.simplefilter("ignore")
    return stack


def bench_case(case, quick: bool, timeout: float) -> dict:
    """One closed-form case's row: every method's length, relative error and time (see the module docstring)."""
    import potpourri3d as pp3d

    reference = case.exact if case.exact is not None else case.upper_bound
    row = dict(case=case, reference=reference)

    def rel(length):
        return None if length is None or reference is None else (length - reference) / reference

    def plan(**options):
        return rmdijkstra.plan(case.surface, case.start, case.goal, bounds=case.bounds, **options)

    with _quiet():
        # geodesic: the first run builds its lattices; then best of EXACT_GEODESIC_REPEATS.
        first, error = _attempt(lambda: plan(method="geodesic"))
        if error is None:
            best = first
            for _ in range(1 if case.expensive else EXACT_GEODESIC_REPEATS):
                again = plan(method="geodesic")
                if again.timings["total"] < best.timings["total"]:
                    best = again
            row["geodesic"] = dict(
                length=best.length,
                error=rel(best.length),
                estimate=best.error_estimate,
                converged=bool(best.diagnostics.get("converged")),
                time=best.timings["total"],
            )
        else:
            row["geodesic"] = dict(note=error)

        r, error = _attempt(lambda: plan(samples=EXACT_RM_SAMPLES, rng=SEED))
        row["rm2000"] = dict(error=rel(r.length), time=r.timings["total"]) if r is not None else dict(note=error)

        if quick:
            row["knn"] = dict(note="skipped")
        else:
            r, error = _attempt(lambda: plan(samples=EXACT_KNN_SAMPLES, graph="knn", rng=SEED))
            row["knn"] = dict(error=rel(r.length), time=r.timings["total"]) if r is not None else dict(note=error)

    # The peers on the triangulated height grid; start and goal must be grid vertices.
    began = time.perf_counter()
    V, F = grid_mesh(case.surface, case.bounds, EXACT_MESH_SIDE)
    mesh_time = time.perf_counter() - began
    spacing = (case.bounds[1] - case.bounds[0]) / (EXACT_MESH_SIDE - 1)
    (ends, error) = _attempt(
        lambda: (vertex_index(V, case.start, 1e-6 * spacing), vertex_index(V, case.goal, 1e-6 * spacing))
    )
    row["mesh_time"] = mesh_time
    if error is not None:
        row["pp3d"] = row["pygeodesic"] = dict(note="not grid vertices")
        return row
    i0, i1 = ends

    def run_pp3d():
        began = time.perf_counter()
        path = pp3d.EdgeFlipGeodesicSolver(V, F).find_geodesic_path(i0, i1)
        return time.perf_counter() - began, float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())

    (result, error) = _attempt(lambda: best_of(2, run_pp3d))
    row["pp3d"] = dict(error=rel(result[1]), time=result[0]) if error is None else dict(note=error)

    if quick:
        row["pygeodesic"] = dict(note="skipped")
    else:
        status, payload = run_in_subprocess(_pygeodesic_mesh_worker, (V, F, i0, i1), timeout=timeout)
        if status == "done":
            row["pygeodesic"] = dict(error=rel(payload[0]), time=payload[1])
        else:
            row["pygeodesic"] = dict(note=f"> {timeout:g} s" if status == "timeout" else "failed")
            if status != "timeout":
                print(f"[{case.name}] pygeodesic failed: {payload}", file=sys.stderr)
    return row


def _cell(entry: dict, key: str, fmt: str, width: int) -> str:
    """One table cell: the value, or the method's note (once, in its error column; "-" beside it)."""
    value = entry.get(key)
    if value is None:
        note = "-" if key == "time" else entry.get("note", "-")
        return f"{note[:width]:>{width}}"
    return f"{value:{fmt}}".rjust(width)


EXACT_COLUMNS = (
    # (header, method key, field, format, width)
    ("exact", None, None, None, 22),
    ("geodesic", "geodesic", "length", ".15g", 22),
    ("rel.err", "geodesic", "error", "+.1e", 9),
    ("est.", "geodesic", "estimate", ".0e", 6),
    ("conv", "geodesic", "converged", "", 5),
    ("time", "geodesic", "time", ".4f", 7),
    ("rm2000 err", "rm2000", "error", "+.1e", 10),
    ("time", "rm2000", "time", ".3f", 7),
    ("knn1e4 err", "knn", "error", "+.1e", 10),
    ("time", "knn", "time", ".3f", 7),
    ("pp3d err", "pp3d", "error", "+.1e", 9),
    ("time", "pp3d", "time", ".3f", 6),
    ("pygeo err", "pygeodesic", "error", "+.1e", 10),
    ("time", "pygeodesic", "time", ".2f", 7),
)
CASE_WIDTH = 44


def print_exact_table(rows) -> None:
    print(
        f"\n=== closed-form cases (tests/exact_geodesics.py): geodesic rtol default; rm-dijkstra complete "
        f"n={EXACT_RM_SAMPLES} and k-NN n={EXACT_KNN_SAMPLES}, seed {SEED}; peers on the "
        f"{EXACT_MESH_SIDE}^2 grid; times in s ==="
    )
    header = f"{'case':<{CASE_WIDTH}} " + " ".join(f"{h:>{w}}" for h, _, _, _, w in EXACT_COLUMNS)
    print(header)
    print("-" * len(header))
    for row in rows:
        cells = []
        for _, method, key, fmt, width in EXACT_COLUMNS:
            if method is None:
                ref = row["reference"]
                text = "-" if ref is None else (f"{ref:.15g}" if row["case"].exact is not None else f"<={ref:.13g}")
                cells.append(f"{text:>{width}}")
            elif key == "converged":
                value = row[method].get(key)
                cells.append(f"{'-' if value is None else ('yes' if value else 'NO'):>{width}}")
            else:
                cells.append(_cell(row[method], key, fmt, width))
        print(f"{row['case'].name[:CASE_WIDTH]:<{CASE_WIDTH}} " + " ".join(cells))


def scenario_geodesic_times(names) -> dict:
    """Best-of-5 geodesic time per scenario after a warm-up, for the 30 ms verdict (--exact-only)."""
    times = {}
    for name in names:
        s = rmdijkstra.scenario(name)
        with _quiet():
            s.plan("geodesic")
            times[name] = min(s.plan("geodesic").timings["total"] for _ in range(5))
    return times


def exact_verdict(rows, scenario_times: dict) -> list[str]:
    lines = []
    failing, passed, counted = [], 0, 0
    for row in rows:
        case, geo = row["case"], row["geodesic"]
        if case.exact is None:
            continue
        counted += 1
        if geo.get("error") is not None and abs(geo["error"]) <= case.rtol:
            passed += 1
        else:
            shown = "error" if geo.get("error") is None else f"{abs(geo['error']):.1e}"
            failing.append(f"{case.name} ({shown} > {case.rtol:g})")
    answer = "YES" if not failing else "NO"
    lines.append(
        f"closed-form cases: geodesic relative error <= 1e-10 on the analytic rows, <= 1e-8 on the "
        f"amplitude-100 sine: {answer} ({passed} of {counted})"
        + (f"; failing: {'; '.join(failing)}" if failing else "")
    )
    slower = []
    for row in rows:
        geo, rm = row["geodesic"], row["rm2000"]
        if geo.get("time") is None or rm.get("time") is None or not geo["time"] < rm["time"]:
            g = "-" if geo.get("time") is None else f"{geo['time']:.3f}"
            r = "-" if rm.get("time") is None else f"{rm['time']:.3f}"
            slower.append(f"{row['case'].name} ({g} s vs {r} s)")
    lines.append(
        f"closed-form cases: geodesic faster than rm-dijkstra with {EXACT_RM_SAMPLES} samples on every row: "
        f"{'YES' if not slower else 'NO'} ({len(rows) - len(slower)} of {len(rows)})"
        + (f"; not: {'; '.join(slower)}" if slower else "")
    )
    within = {name: t <= SCENARIO_GEODESIC_BUDGET for name, t in scenario_times.items()}
    lines.append(
        f"paper's scenarios: geodesic within {SCENARIO_GEODESIC_BUDGET * 1000:.0f} ms each: "
        f"{'YES' if all(within.values()) else 'NO'} ("
        + ", ".join(f"{name} {t * 1000:.1f} ms" for name, t in scenario_times.items())
        + ")"
    )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        help="skip n >= 10^4 and the 481 x 481 meshes (and pygeodesic on the closed-form cases)",
    )
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds before pygeodesic is stopped (60)")
    parser.add_argument(
        "--scenarios", default=",".join(rmdijkstra.SCENARIOS), help="comma-separated scenario names (default: all)"
    )
    parser.add_argument(
        "--exact-only",
        action="store_true",
        help="only the closed-form cases' table (and the scenarios' geodesic times for the verdict)",
    )
    parser.add_argument(
        "--cases",
        default=None,
        metavar="REGEX",
        help="only the closed-form cases whose name matches this regular expression",
    )
    args = parser.parse_args()
    names = [x.strip() for x in args.scenarios.split(",") if x.strip()]
    for name in names:
        if name not in TRUE_LENGTH:
            parser.error(f"unknown scenario {name!r}; choose from {', '.join(TRUE_LENGTH)}")
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # the environment variables set above do it
        limits = contextlib.nullcontext()
    else:
        limits = threadpool_limits(limits=1, user_api="blas")
    with limits:
        run(args, names)


def run(args, names) -> None:
    """Both tables (or only the closed-form one), then every verdict."""
    from importlib.metadata import PackageNotFoundError, version

    def ver(pkg):
        try:
            return version(pkg)
        except PackageNotFoundError:
            return "?"

    print(
        f"rmdijkstra {rmdijkstra.__version__}, numpy {np.__version__}, potpourri3d {ver('potpourri3d')}, "
        f"pygeodesic {ver('pygeodesic')}; Python {platform.python_version()} on {platform.machine()}, "
        f"{os.cpu_count()} CPUs{'; --quick' if args.quick else ''}"
    )
    print("relative error = (length - true) / true; a polyhedral length can fall below the smooth one")
    print(f"load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    began = time.perf_counter()
    verdicts, scenario_times = [], {}
    if not args.exact_only:
        for name in names:
            table, info = bench_scenario(name, args.quick, args.timeout)
            table.print()
            sys.stdout.flush()
            verdicts += verdict(table, info)
            scenario_times[name] = info["geodesic"]["time"]
    else:
        scenario_times = scenario_geodesic_times(names)

    from exact_geodesics import CASES

    cases = [c for c in CASES if args.cases is None or re.search(args.cases, c.name)]
    rows = []
    for case in cases:
        rows.append(bench_case(case, args.quick, args.timeout))
        g = rows[-1]["geodesic"]
        print(
            f"[{len(rows)}/{len(cases)}] {case.name}: geodesic "
            + (f"{g['error']:+.1e} in {g['time']:.3f} s" if g.get("error") is not None else g.get("note", "-")),
            file=sys.stderr,
            flush=True,
        )
    print_exact_table(rows)
    verdicts += exact_verdict(rows, scenario_times)
    print("\nVerdict")
    for line in verdicts:
        print(line)
    print(
        f"\ntotal benchmark time {time.perf_counter() - began:.0f} s; load average at end: "
        f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}"
    )


if __name__ == "__main__":
    main()
