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

Run from the repository root::

    pip install -e ".[bench]"
    python benchmarks/bench_geodesic.py            # a few minutes (pygeodesic dominates)
    python benchmarks/bench_geodesic.py --quick    # skips n >= 10^4 and the 481 meshes
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import platform
import resource
import sys
import time

import numpy as np

import rmdijkstra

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


# ---------------------------------------------------------------- helpers


def rel_error(scenario_name: str, length: float) -> float:
    """Signed relative error (length - true) / true."""
    true = TRUE_LENGTH[scenario_name]
    return (length - true) / true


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


def vertex_index(V, point) -> int:
    """The mesh vertex nearest to ``point`` (which must be a grid vertex)."""
    dist = np.hypot(V[:, 0] - point[0], V[:, 1] - point[1])
    i = int(np.argmin(dist))
    if dist[i] > 1e-9:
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
    """Build the mesh, report ready, then time PyGeodesicAlgorithmExact construction + query."""
    try:
        import pygeodesic.geodesic as geodesic

        V, F, i0, i1, _ = build_mesh(name, m)
        conn.send(("ready", None))
        began = time.perf_counter()
        algo = geodesic.PyGeodesicAlgorithmExact(V, F)
        distance, path = algo.geodesicDistance(i0, i1)
        elapsed = time.perf_counter() - began
        conn.send(("done", (float(distance), elapsed, int(len(path)))))
    except Exception as exc:  # report, do not hang the parent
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
        conn.send(("done", (r.length, r.timings["total"], r.params["k"], r.params["edges"], peak, baseline)))
    except Exception as exc:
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
        row = table.add("rm-dijkstra", f"complete n={n}{paper}, {r.params['edges']} weighed, best of {repeats}",
                        r.length, t, kind="rm")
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
        table.add("rm-dijkstra", f"k-NN n={n} k={r.params['k']}, {r.params['edges']} edges, best of 3",
                  r.length, t, kind="rm")

    # geodesic
    s.plan("geodesic")  # warm-up

    def run_geodesic():
        r = s.plan("geodesic")
        return r.timings["total"], r

    t, r = best_of(5, run_geodesic)
    info["geodesic"] = table.add(
        "geodesic", f"degree {r.params['degree']}, rtol {r.params['rtol']:g}, est. err {r.error_estimate:.1e}, best of 5",
        r.length, t, kind="geodesic")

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
        table.add("potpourri3d", f"edge-flip, {m}^2 grid h={h:g}, mesh {mesh_time:.3f} s, best of {repeats}",
                  length, t, kind="peer")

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
    if geo_ok and not any(abs(r["error"]) <= PEER_TOL for rows in peers.values() for r in rows
                          if r["error"] is not None):
        answer = "YES (no peer row reached 1e-5 at all)"
    why = "" if geo_ok else f" (geodesic |err| {abs(geo['error']):.1e} > 1e-8)"
    lines = [f"{table.name}: geodesic |err| {abs(geo['error']):.1e} in {geo['time']:.4f} s; faster to 1e-8 than "
             f"every peer to 1e-5: {answer}{why} [{'; '.join(parts)}]"]
    paper = info["paper"]
    faster = "YES" if geo["time"] < paper["time"] else "NO"
    lines.append(f"{table.name}: geodesic ({geo['time']:.4f} s) faster than rm-dijkstra at the paper's "
                 f"n={rmdijkstra.scenario(table.name).samples} ({paper['time']:.4f} s, |err| "
                 f"{abs(paper['error']):.1e}): {faster}")
    big = info.get("knn_big")
    if big is None:
        lines.append(f"{table.name}: rm-dijkstra k-NN n=10^5: skipped (--quick)")
    elif big[0] != "done":
        lines.append(f"{table.name}: rm-dijkstra k-NN n=10^5: {big[0]} ({big[1]})")
    else:
        b = big[1]
        lines.append(f"{table.name}: rm-dijkstra k-NN n=10^5: {b['time']:.2f} s, peak RSS {b['peak']:.0f} MiB "
                     f"({b['peak'] - b['baseline']:.0f} MiB above the {b['baseline']:.0f} MiB after import + warm-up)")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip n >= 10^4 and the 481 x 481 meshes")
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds before pygeodesic is stopped (60)")
    parser.add_argument("--scenarios", default=",".join(rmdijkstra.SCENARIOS),
                        help="comma-separated scenario names (default: all)")
    args = parser.parse_args()
    names = [x.strip() for x in args.scenarios.split(",") if x.strip()]
    for name in names:
        if name not in TRUE_LENGTH:
            parser.error(f"unknown scenario {name!r}; choose from {', '.join(TRUE_LENGTH)}")

    from importlib.metadata import PackageNotFoundError, version

    def ver(pkg):
        try:
            return version(pkg)
        except PackageNotFoundError:
            return "?"

    print(f"rmdijkstra {rmdijkstra.__version__}, numpy {np.__version__}, potpourri3d {ver('potpourri3d')}, "
          f"pygeodesic {ver('pygeodesic')}; Python {platform.python_version()} on {platform.machine()}, "
          f"{os.cpu_count()} CPUs{'; --quick' if args.quick else ''}")
    print("relative error = (length - true) / true; a polyhedral length can fall below the smooth one")
    print(f"load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    began = time.perf_counter()
    verdicts = []
    for name in names:
        table, info = bench_scenario(name, args.quick, args.timeout)
        table.print()
        sys.stdout.flush()
        verdicts += verdict(table, info)
    print("\nVerdict")
    for line in verdicts:
        print(line)
    print(f"\ntotal benchmark time {time.perf_counter() - began:.0f} s; load average at end: "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
