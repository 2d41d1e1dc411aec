"""Planning on elevation rasters: rmdijkstra's geodesic and lattice against exact MMP and edge flips on the mesh.

One table. The rasters:

* matplotlib's ``topobathy.npz`` (2 arc-minutes, 48-50 N, 126-122 W; the
  seabed counted as terrain), planned in its local transverse Mercator plane
  (a 127 x 95 grid of about 2.4 km cells), across Vancouver Island;
* the same with the sea (below 0 m) as no-data ("topobathy-land"): the
  geodesic goes round the coast, and the peers' mesh holds the land's cells only;
* synthetic rasters of 500^2, 1000^2 and 2000^2 cells over the same 5 km
  square: 30 random hills and pits (seed 0) and a fine roughness of 2 m,
  wavelengths 97 m and 61 m.

On each, from one start to one goal (cell centres): ``method="geodesic"`` (on
the bicubic interpolant), ``rm-dijkstra`` on the lattice of the raster's own
cell centres (every k-th on each axis, the smallest k that keeps it within
257^2 nodes: the planner's default on a raster), and the peers on the raster triangulated
as a mesh (vertices at the cell centres, two triangles per cell):
pygeodesic's exact MMP (``PyGeodesicAlgorithmExact``, stopped after
``--timeout`` seconds) and potpourri3d's ``EdgeFlipGeodesicSolver``. Each
runs in a fresh spawned process, after an untimed warm-up on a small raster
(imports and first calls, for every method alike), and reports its time
(construction and query: what a user pays; the best of three, each on a
fresh copy of the raster, but for the peers on the synthetic rows, which run
once) and its peak resident memory above the process's size
after the warm-up. "apart" is the largest distance of the path from MMP's
(from potpourri3d's where MMP did not finish), relative to the raster's
extent: two paths in one corridor lie a few cells apart at most.

Two more tables sample the paper's one-peak surface as rasters of 61^2,
121^2 and 241^2 cells, bicubic and bilinear, and print the geodesic's error
against the analytic geodesic, its rate of convergence (4 for the bicubic
interpolant, 2 for the bilinear) and its own error estimate (of the
geodesic on the interpolant).

Run from the repository root::

    pip install -e ".[bench,geo]"
    python benchmarks/bench_dem.py               # both tables; MMP on the 2000^2 mesh is stopped at --timeout
    python benchmarks/bench_dem.py --quick       # without the 2000^2 raster
    python benchmarks/bench_dem.py --rasters topobathy,topobathy-land,500
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import warnings
from pathlib import Path

# numpy's default BLAS threads, as users run it: the geodesic hands no call to BLAS's threads (issue 25,
# benchmarks/bench_threads.py). Set OMP_NUM_THREADS=1 in the environment to compare on one thread.
import numpy as np

import rmdijkstra

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_geodesic import _memory_mib, run_in_subprocess

EXTENT = 5000.0  # metres, the synthetic rasters' side
SIZES = (500, 1000, 2000)
HILLS = 30
ROUGHNESS = (2.0, 97.0, 61.0)  # amplitude and the two wavelengths, metres
TOPOBATHY = ("topobathy", "topobathy-land")
TOPOBATHY_ENDS = ((234.8, 49.45), (235.9, 48.65))  # lon, lat
SYNTHETIC_ENDS = ((0.05, 0.05), (0.95, 0.9))  # fractions of the extent
CONVERGENCE_SIDES = (61, 121, 241)
SEED = 0
# The best of three, as timeit reports: rmdijkstra's runs everywhere, the peers' on topobathy (on the synthetic
# rows they take minutes). One run of the 2000^2 geodesic took 8.7 s, then 11.0 s, on this 2-core machine.
REPEATS = 3
TARGET_SECONDS, TARGET_MIB = 10.0, 2048.0


def synthetic(n: int):
    """The n x n synthetic raster: (x, y) cell centres and heights."""
    x = np.linspace(0.0, EXTENT, n)
    X, Y = np.meshgrid(x, x)
    rng = np.random.default_rng(SEED)
    z = np.zeros_like(X)
    for _ in range(HILLS):  # thirty whole-array terms: not a loop over cells
        cx, cy = rng.uniform(0, EXTENT, 2)
        sigma, height = rng.uniform(200, 800), rng.uniform(-80, 150)
        z += height * np.exp(-((X - cx) ** 2 + (Y - cy) ** 2) / (2 * sigma**2))
    amplitude, wx, wy = ROUGHNESS
    z += amplitude * np.sin(2 * np.pi * X / wx) * np.sin(2 * np.pi * Y / wy)
    return x, x, z


def raster(name: str):
    """The RasterSurface of a row, and its start and goal (plane points at cell centres)."""
    if name in TOPOBATHY:
        import matplotlib.cbook as cbook

        land = {"mask": lambda z: z < 0} if name == "topobathy-land" else {}
        dem = rmdijkstra.read_dem(cbook._get_data_path("sample_data", "topobathy.npz"), **land)
        ends = [np.array([float(v) for v in dem.to_plane(*p)]) for p in TOPOBATHY_ENDS]
    else:
        x, y, z = synthetic(int(name))
        dem = rmdijkstra.RasterSurface(z, x=x, y=y)
        ends = [np.array([EXTENT * fx, EXTENT * fy]) for fx, fy in SYNTHETIC_ENDS]
    # Snapped to cell centres, so that they are mesh vertices too.
    ends = [np.array([dem.x[np.argmin(np.abs(dem.x - p[0]))], dem.y[np.argmin(np.abs(dem.y - p[1]))]]) for p in ends]
    return dem, ends


def mesh(dem):
    """Vertices (x, y, z) at the cell centres with data, two triangles per cell of them, and each centre's vertex.

    A geographic raster's plane grid holds no-data beyond its outline: those centres and their
    triangles are left out (potpourri3d crashed on NaN heights), and ``lookup`` (ny * nx,) gives every
    centre's vertex (-1 for none).
    """
    X, Y = np.meshgrid(dem.x, dem.y)
    V = np.column_stack([X.ravel(), Y.ravel(), dem.elevation.ravel()])
    ny, nx = X.shape
    index = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = index[:-1, :-1].ravel(), index[:-1, 1:].ravel(), index[1:, 1:].ravel(), index[1:, :-1].ravel()
    F = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    F = F[np.isfinite(V[:, 2])[F].all(axis=1)]
    used = np.unique(F)
    lookup = np.full(len(V), -1)
    lookup[used] = np.arange(len(used))
    return V[used], lookup[F].astype(np.int32), lookup


def given(dem, point):
    """A plane point as plan() takes it: in the raster's own CRS (lon, lat for topobathy)."""
    return tuple(float(v) for v in dem.from_plane(*point))


def vertex(dem, point, lookup) -> int:
    return int(lookup[int(np.argmin(np.abs(dem.y - point[1]))) * len(dem.x) + int(np.argmin(np.abs(dem.x - point[0])))])


def _run(how: str, dem, start, goal, mesh_parts):
    """One timed call of a method: (length, path (P, 2), note)."""
    if how == "geodesic":
        r = rmdijkstra.plan(dem, given(dem, start), given(dem, goal), method="geodesic")
        note = f"est {r.error_estimate:.0e}" if r.diagnostics.get("converged") else "not converged"
        return r.length, r.vertices, note
    if how == "lattice":  # on the raster's own cells, every k-th: at most 257^2 nodes by default
        r = rmdijkstra.plan(dem, given(dem, start), given(dem, goal), graph="lattice")
        nx, ny = r.diagnostics["lattice_shape"]
        return r.length, r.vertices, f"{nx}x{ny}, every {r.options['cell_step']}"
    V, F, i0, i1 = mesh_parts
    if how == "mmp":
        import pygeodesic.geodesic as geodesic

        distance, path = geodesic.PyGeodesicAlgorithmExact(V, F).geodesicDistance(i0, i1)
        return float(distance), np.asarray(path)[:, :2], ""
    import potpourri3d as pp3d

    path = pp3d.EdgeFlipGeodesicSolver(V, F).find_geodesic_path(i0, i1)
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()), path[:, :2], ""


def _warm_up(how: str) -> None:
    """One untimed run of the method on a small raster with a hole in its data: the imports and first-call
    costs (of rmdijkstra's lazily imported parts as of the peers' modules) stay out of the timings."""
    x = np.linspace(0.0, 100.0, 16)
    X, Y = np.meshgrid(x, x)
    z = 5.0 * np.sin(X / 20.0) * np.cos(Y / 30.0)
    dem = rmdijkstra.RasterSurface(z, x=x, y=x, mask=(np.abs(X - 50) < 10) & (np.abs(Y - 50) < 10))
    start, goal = np.array([x[1], x[2]]), np.array([x[14], x[13]])
    parts = None
    if how in ("mmp", "pp3d"):
        V, F, lookup = mesh(dem)
        parts = (V, F, vertex(dem, start, lookup), vertex(dem, goal, lookup))
    _run(how, dem, start, goal, parts)


def _worker(conn, name: str, how: str, repeats: int) -> None:
    """One method on one raster in a fresh process, after a warm-up, best of ``repeats``:
    ("done", (length, seconds, peak MiB, path, note))."""
    try:
        dem, (start, goal) = raster(name)
        parts = None
        if how in ("mmp", "pp3d"):
            V, F, lookup = mesh(dem)
            parts = (V, F, vertex(dem, start, lookup), vertex(dem, goal, lookup))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _warm_up(how)
            baseline, _ = _memory_mib()
            conn.send(("ready", None))
            times, peak = [], None
            for _ in range(repeats):  # each on a fresh copy of the raster: no cache carries over
                fresh = dem if not times else raster(name)[0]
                began = time.perf_counter()
                length, path, note = _run(how, fresh, start, goal, parts)
                times.append(time.perf_counter() - began)
                if peak is None:  # the first run's: later ones keep two rasters alive at once
                    _, peak = _memory_mib()
        conn.send(("done", (length, min(times), peak - baseline, np.asarray(path, float), note)))
    except Exception as exc:  # noqa: BLE001 - report, do not hang the parent
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


def apart(path, other) -> float:
    """The largest plane distance from a point of ``path`` (densified) to the polyline ``other``, and back."""

    def dense(p, m=2000):
        s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(p, axis=0).T))]
        t = np.linspace(0.0, s[-1], m)
        return np.column_stack([np.interp(t, s, p[:, 0]), np.interp(t, s, p[:, 1])])

    from scipy.spatial import cKDTree

    a, b = dense(path), dense(other)
    return float(max(cKDTree(b).query(a)[0].max(), cKDTree(a).query(b)[0].max()))


def bench_rows(names, timeout: float) -> list[dict]:
    rows = []
    for name in names:
        row = {"name": name}
        for how in ("geodesic", "lattice", "mmp", "pp3d"):
            # The peers take minutes on the synthetic rows: once there.
            repeats = REPEATS if name in TOPOBATHY or how in ("geodesic", "lattice") else 1
            status, payload = run_in_subprocess(
                _worker, (name, how, repeats), timeout=timeout * repeats if how == "mmp" else None
            )
            if status == "done":
                row[how] = dict(zip(("length", "time", "mib", "path", "note"), payload))
            else:
                row[how] = {"note": f"> {timeout:g} s" if status == "timeout" else f"failed: {payload}"[:60]}
            print(
                f"[{name}] {how}: {row[how].get('length', row[how].get('note'))} {row[how].get('time', '')}",
                file=sys.stderr,
                flush=True,
            )
        rows.append(row)
    return rows


def print_rows(rows) -> None:
    header = (
        f"{'raster':>10}  "
        + "  ".join(
            f"{m:>38}" for m in ("geodesic", "lattice rm-dijkstra", "MMP (pygeodesic)", "edge flip (potpourri3d)")
        )
        + "  apart"
    )
    print(header)
    print("-" * len(header))
    for row in rows:
        reference = row["mmp"] if "path" in row["mmp"] else row["pp3d"]
        extent = EXTENT if row["name"] not in TOPOBATHY else None
        cells = []
        for how in ("geodesic", "lattice", "mmp", "pp3d"):
            e = row[how]
            if "length" in e:
                cells.append(f"{e['length']:>12.2f} {e['time']:>7.2f} s {e['mib']:>6.0f} MiB {e['note']:>8}")
            else:
                cells.append(f"{e['note']:>38}")
        far = (
            apart(row["geodesic"]["path"], reference["path"])
            if "path" in row["geodesic"] and "path" in reference
            else float("nan")
        )
        if extent is None and "path" in reference:
            p = reference["path"]
            extent = float(np.ptp(p, axis=0).max())
        print(f"{row['name']:>10}  " + "  ".join(cells) + f"  {far:8.1f} m ({far / extent:.1e})")


def convergence() -> None:
    s = rmdijkstra.scenario("one-peak")
    exact = s.plan("geodesic").length
    for interpolation, expected in (("cubic", 4), ("linear", 2)):
        print(
            f"\none-peak sampled as a raster ({interpolation}, expected rate {expected}): geodesic against the "
            f"analytic geodesic {exact:.12f}"
        )
        print(
            f"{'cells':>8} {'length':>18} {'rel. error':>11} {'rate':>6} {'estimate':>9} {'converged':>9} {'time':>7}"
        )
        previous = None
        for side in CONVERGENCE_SIDES:
            x = np.linspace(-0.5, 10.5, side)
            X, Y = np.meshgrid(x, x)
            dem = rmdijkstra.RasterSurface(s.surface.height(X, Y), x=x, y=x, interpolation=interpolation)
            began = time.perf_counter()
            r = rmdijkstra.plan(dem, s.start, s.goal, method="geodesic")
            took = time.perf_counter() - began
            error = abs(r.length - exact) / exact
            rate = "" if previous is None else f"{np.log2(previous / error):.2f}"
            print(
                f"{side:>5}^2 {r.length:>18.12f} {error:>11.2e} {rate:>6} {r.error_estimate:>9.1e} "
                f"{r.diagnostics['converged']!s:>9} {took:>6.2f}s"
            )
            previous = error


def verdict(rows) -> None:
    print("\nVerdict")
    same = [
        r["name"]
        for r in rows
        if "path" in r["geodesic"]
        and "path" in r["mmp"]
        and apart(r["geodesic"]["path"], r["mmp"]["path"]) < 0.05 * (EXTENT if r["name"] not in TOPOBATHY else 3e5)
    ]
    compared = [r["name"] for r in rows if "path" in r["mmp"]]
    print(f"same corridor as MMP (apart < 5 % of the extent): {len(same)} of {len(compared)} rows where MMP finished")

    def faster(r):
        return "time" in r["geodesic"] and ("time" not in r["mmp"] or r["geodesic"]["time"] < r["mmp"]["time"])

    # The target's rows are the rasters with data everywhere; round the sea MMP's mesh holds the land only.
    targeted = [r for r in rows if r["name"] != "topobathy-land"]
    won = [r["name"] for r in targeted if faster(r)]
    print(
        f"geodesic faster than MMP: {'YES' if len(won) == len(targeted) else 'NO'} ({len(won)} of {len(targeted)} "
        "rasters with data everywhere; a stopped MMP counts as slower)"
    )
    for r in rows:
        if r["name"] == "topobathy-land" and "time" in r["geodesic"] and "time" in r["mmp"]:
            print(
                f"round the sea (topobathy-land): geodesic {r['geodesic']['time']:.2f} s, MMP on the land's mesh "
                f"{r['mmp']['time']:.2f} s: {'faster' if faster(r) else 'slower'}"
            )
    big = [r for r in rows if r["name"] == "2000"]
    for r in big:
        g = r["geodesic"]
        if "time" in g:
            ok = g["time"] <= TARGET_SECONDS and g["mib"] <= TARGET_MIB
            print(
                f"2000^2 raster within {TARGET_SECONDS:g} s and {TARGET_MIB / 1024:g} GiB: {'YES' if ok else 'NO'} "
                f"({g['time']:.1f} s, {g['mib']:.0f} MiB)"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the 2000^2 raster")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds before MMP is stopped (120)")
    parser.add_argument(
        "--rasters",
        default=None,
        metavar="NAMES",
        help="comma-separated rows to run: topobathy, topobathy-land, 500, 1000, 2000 (default: all)",
    )
    args = parser.parse_args()
    from importlib.metadata import version

    print(
        f"rmdijkstra {rmdijkstra.__version__}, numpy {np.__version__}, potpourri3d {version('potpourri3d')}, "
        f"pygeodesic {version('pygeodesic')}; Python {platform.python_version()} on {platform.machine()}, "
        f"{os.cpu_count()} CPUs"
    )
    names = [*TOPOBATHY, *(str(n) for n in SIZES if not (args.quick and n == max(SIZES)))]
    if args.rasters is not None:
        names = [name.strip() for name in args.rasters.split(",") if name.strip()]
        unknown = [name for name in names if name not in (*TOPOBATHY, *map(str, SIZES))]
        if unknown:
            parser.error(f"unknown raster {unknown[0]!r}; choose from {', '.join((*TOPOBATHY, *map(str, SIZES)))}")
    rows = bench_rows(names, args.timeout)
    print_rows(rows)
    convergence()
    verdict(rows)


if __name__ == "__main__":
    main()
