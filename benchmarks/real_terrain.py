"""Real terrain against exact MMP: is the geodesic in the exact polyhedral geodesic's corridor, or shorter?

Issue 27, part 1's test set. Every real DEM this machine has, each written as a
GeoTIFF in a projected CRS (a temporary folder) and read back with
``rmdijkstra.read_dem`` as a user would:

* ``jacksboro``: matplotlib's ``jacksboro_fault_dem.npz`` (344 x 403 cells of 3
  arc-seconds, fault scarps), the issue's DEM: its heights as they are, on
  cells of 74.3 x 92.7 m (the degrees scaled as matplotlib's own hillshading
  example does, 111200 m a degree of latitude, times the cosine of the north
  edge's latitude for longitude) in UTM zone 16N, north-west corner at the
  projected north-west corner;
* ``topobathy``: matplotlib's ``topobathy.npz`` (2 arc-minutes, land and sea as
  terrain), projected as ``bench_dem.py`` does: read as a geographic raster,
  whose plane grid (127 x 95 cells of about 2.4 km in the library's local
  transverse Mercator, the raster's bicubic spline at each plane centre, no-data
  beyond its outline) is written in that plane's CRS;
* ``luxembourg``: R terra's ``ex/elev.tif`` (SRTM heights of Luxembourg, 30
  arc-seconds, no-data outside the country), projected the same way, where that
  file is found: ``--elev-tif PATH``, or terra's own place when the Debian
  package ``r-cran-terra`` is installed (``apt-get download r-cran-terra &&
  dpkg-deb -x r-cran-terra_*.deb DIR`` unpacks it without installing R).

scipy.datasets (ascent, face, an ECG) holds no elevation data, and no other
installed package ships any.

On each, ``--routes`` random routes (seeded): start and goal at cell centres on
passable terrain (corners of an interpolation cell with data at all four
centres, in the largest connected piece of the mesh), at least a third of the
raster's larger side apart in the plane. For each route:

* rmdijkstra's ``method="geodesic"`` with default options through
  ``rmdijkstra.plan`` on the DEM read from the file, numpy's default BLAS
  threads (this script spawns no worker, so ``bench_geodesic``'s one-thread
  environment never reaches a BLAS);
* pygeodesic's exact MMP on the raster triangulated at its cell centres, as
  ``bench_dem.mesh`` does: one diagonal, every cell split along its
  (i, j)-(i+1, j+1) diagonal, the cells with no-data at any of their four
  centres left out (the geodesic's passable terrain is exactly those cells);
* MMP's path re-measured on the geodesic's own surface, the bicubic spline
  (``rmdijkstra.surface_length``).

A route is **same corridor** when the two plane paths lie at most
``--corridor-cells`` (2) cells apart (``bench_dem.apart``: both densified to
2000 points by arclength, the largest distance from a point of either to the
other, in units of the larger cell side); otherwise **shorter** when the
geodesic is no longer than MMP's path re-measured on the spline; otherwise
**FAIL**: another corridor, and longer. The gap is the geodesic's length less
MMP's re-measured one, relative to the latter (negative: the geodesic is
shorter). The threshold: on the synthetic and topobathy rows of
``bench_dem.py`` the geodesic and MMP in one corridor lie 0.2 to 0.3 cells
apart, while the issue's fifth corridor lay 350 m (about 4 cells) from the
returned route: 2 cells sits between the two. On jacksboro it does not
separate them cleanly (at seed 27, routes whose geodesic is shorter than MMP's
path lay up to 2.0 cells from it, routes whose geodesic is longer from 1.4
cells on), so the table also counts **longer**: routes of any class whose
geodesic MMP's own path beats on the spline, a proof, free of any threshold,
that the geodesic is not the shortest path on its surface; each gets a row
beneath the table. ``--table FILE --corridor-cells N`` classifies a saved run
again.

Prints one table (per DEM: routes, same corridor, shorter, FAIL, worst gap,
longer) and a row per FAIL or longer route; on jacksboro it also runs issue
27's corner-to-corner route (10 % to 90 % of the extent on each axis), reported
apart. ``--out`` writes every route (ends, lengths, estimates, the corridors the
geodesic refined, times, both paths) as JSON, after each DEM. Routes run one
after another in this process (``--jobs N`` runs them in N spawned workers:
on a machine already running more processes than cores it was slower).

Run from the repository root::

    python benchmarks/real_terrain.py --quick --out real_terrain.json   # 5 routes per DEM
    python benchmarks/real_terrain.py --out real_terrain.json           # 50 routes per DEM
    python benchmarks/real_terrain.py --mmp-from real_terrain.json      # again, MMP's answers reused
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np  # first: numpy's BLAS starts with its default threads, whatever bench_geodesic sets below

import rmdijkstra
from rmdijkstra.results.formats import json_ready

sys.path.insert(0, str(Path(__file__).resolve().parent))
_environment = dict(os.environ)
from bench_dem import apart, given, mesh, vertex  # noqa: E402

# bench_geodesic (imported by bench_dem) sets the BLAS thread variables to 1 for its workers: undo that, so
# that nothing started from here runs BLAS on one thread either.
for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    if _variable not in _environment:
        os.environ.pop(_variable, None)

SEED = 27
ROUTES, QUICK_ROUTES = 50, 5
CORRIDOR_CELLS = 2.0
MIN_APART = 1.0 / 3.0  # of the raster's larger side
TERRA_ELEV = Path("/usr/lib/R/site-library/terra/ex/elev.tif")
#: matplotlib's hillshading example: metres per degree of latitude.
METRES_PER_DEGREE = 111200.0


# ---------------------------------------------------------------- the DEMs, as GeoTIFFs in a projected CRS


def _write(path: Path, elevation: np.ndarray, x: np.ndarray, y: np.ndarray, crs) -> Path:
    """Write heights on cell centres ``x`` (ascending), ``y`` (either way) as a float64 GeoTIFF, north up."""
    import rasterio
    from rasterio.transform import from_origin

    elevation = np.asarray(elevation, float)
    if y[0] < y[-1]:  # rows south to north: flip, so that the first row is the northern one
        elevation, y = elevation[::-1], y[::-1]
    dx, dy = float(x[1] - x[0]), float(y[0] - y[1])
    transform = from_origin(float(x[0]) - dx / 2, float(y[0]) + dy / 2, dx, dy)
    profile = dict(driver="GTiff", height=elevation.shape[0], width=elevation.shape[1], count=1, dtype="float64")
    with rasterio.open(path, "w", crs=crs, transform=transform, nodata=np.nan, **profile) as out:
        out.write(elevation, 1)
    return path


def jacksboro(folder: Path) -> Path:
    import matplotlib.cbook as cbook
    import pyproj

    data = np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False))
    z = data["elevation"].astype(float)
    rows, columns = z.shape
    north, west = float(data["ymin"]), float(data["xmin"])  # its 'ymin' is the north edge: the rows run south
    dy = METRES_PER_DEGREE * float(data["dy"])
    dx = METRES_PER_DEGREE * float(data["dx"]) * np.cos(np.radians(north))
    east0, north0 = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32616", always_xy=True).transform(west, north)
    x = east0 + dx * (np.arange(columns) + 0.5)
    y = north0 - dy * (np.arange(rows) + 0.5)
    return _write(folder / "jacksboro.tif", z, x, y, "EPSG:32616")


def _projected(folder: Path, name: str, source) -> Path:
    """A geographic raster's plane grid (the library's local transverse Mercator) as a projected GeoTIFF."""
    dem = rmdijkstra.read_dem(source)
    return _write(folder / f"{name}.tif", dem.elevation, dem.x, dem.y, dem.frame.plane_crs)


def topobathy(folder: Path) -> Path:
    import matplotlib.cbook as cbook

    return _projected(folder, "topobathy", cbook.get_sample_data("topobathy.npz", asfileobj=False))


def luxembourg(folder: Path, elev_tif: Path | None) -> Path | None:
    found = next((p for p in (elev_tif, TERRA_ELEV) if p is not None and Path(p).is_file()), None)
    return None if found is None else _projected(folder, "luxembourg", found)


# ---------------------------------------------------------------- the mesh and the routes


def cell_mesh(dem):
    """``bench_dem.mesh`` without the triangles of cells that have no-data at any of their four centres.

    Returns vertices (V, 3), faces (F, 3) and each plane centre's vertex (-1 for none), the faces renumbered
    onto the vertices they use.
    """
    V, F, lookup = mesh(dem)
    nx = len(dem.x)
    blocked = np.asarray(dem.blocked_cells)  # (ny - 1, nx - 1): cells touching no-data
    if blocked.any():
        inverse = np.full(len(V), -1)
        inverse[lookup[lookup >= 0]] = np.flatnonzero(lookup >= 0)  # mesh vertex -> plane centre
        centre = inverse[F]  # (F, 3) plane centres, row * nx + column
        row, column = (centre // nx).min(axis=1), (centre % nx).min(axis=1)
        F = F[~blocked[row, column]]
        used = np.unique(F)
        renumber = np.full(len(V), -1)
        renumber[used] = np.arange(len(used))
        V, F = V[used], renumber[F].astype(np.int32)
        lookup = np.where(lookup >= 0, renumber[np.maximum(lookup, 0)], -1)
    return V, F, lookup


def largest_piece(V, F) -> np.ndarray:
    """(V,) bool: the vertices of the mesh's largest connected piece."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    i = np.concatenate([F[:, 0], F[:, 1], F[:, 2]])
    j = np.concatenate([F[:, 1], F[:, 2], F[:, 0]])
    _, label = connected_components(coo_matrix((np.ones(len(i)), (i, j)), shape=(len(V), len(V))), directed=False)
    return label == np.bincount(label).argmax()


def draw_routes(dem, V, F, lookup, count: int, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` (start, goal) plane points at cell centres of the largest piece, a third of the larger side apart."""
    X, Y = np.meshgrid(dem.x, dem.y)
    centres = np.column_stack([X.ravel(), Y.ravel()])
    keep = lookup >= 0
    keep[keep] = largest_piece(V, F)[lookup[keep]]
    candidates = centres[keep]
    least = MIN_APART * max(float(np.ptp(dem.x)), float(np.ptp(dem.y)))
    routes = []
    while len(routes) < count:
        a, b = candidates[rng.integers(len(candidates), size=2)]
        if np.hypot(*(b - a)) >= least:
            routes.append((a, b))
    return routes


# ---------------------------------------------------------------- one route


# MMP's answers read from an earlier run's JSON (--mmp-from), by (start, goal): MMP is the same for every version of
# rmdijkstra, and took 10 to 40 s a route on jacksboro, twice the geodesic's time.
_MMP_KNOWN: dict = {}


def _with_infinities(route: dict) -> dict:
    """A route read from ``--out``'s JSON, its unconverged estimate (written as null: JSON has no inf) inf again."""
    if route.get("error_estimate", 0.0) is None:
        return {**route, "error_estimate": float("inf")}
    return route


def _route_key(start, goal) -> tuple:
    return tuple(np.round(np.r_[start, goal], 3).tolist())


def read_mmp(path: Path) -> None:
    """Keep the MMP answers of the run saved in ``path`` (``--out``) for :func:`run_route` to reuse."""
    for d in json.loads(path.read_text())["dems"]:
        for r in d["routes"]:
            if r.get("class") != "error":
                _MMP_KNOWN[_route_key(r["start"], r["goal"])] = (r["mmp_mesh_length"], r["mmp_path"], r["time_mmp"])


def run_route(dem, solver, V, F, lookup, start, goal, cell: float) -> dict:
    began = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ours = rmdijkstra.plan(dem, given(dem, start), given(dem, goal), method="geodesic")
    ours_time = time.perf_counter() - began
    known = _MMP_KNOWN.get(_route_key(start, goal))
    remeasured = None
    if known is not None:  # its path was saved to 1 mm (--out), which moves its length by far less than the gaps
        mmp_length, mmp_plane, mmp_time = known[0], np.asarray(known[1], float), known[2]
        mmp_plane[[0, -1]] = start, goal  # the ends exactly: MMP's path starts and ends at these cell centres
        began = time.perf_counter()
        try:
            remeasured, remeasured_error = rmdijkstra.surface_length(dem, mmp_plane)
        except rmdijkstra.SurfaceError:  # rounded off passable terrain where it runs along no-data: MMP again
            remeasured = None
    if remeasured is None:
        began = time.perf_counter()
        mmp_length, mmp_path = solver.geodesicDistance(vertex(dem, start, lookup), vertex(dem, goal, lookup))
        mmp_time = time.perf_counter() - began
        mmp_plane = np.asarray(mmp_path, float)[::-1, :2]  # pygeodesic traces it from the goal back
        began = time.perf_counter()
        remeasured, remeasured_error = rmdijkstra.surface_length(dem, mmp_plane)
    remeasure_time = time.perf_counter() - began
    distance = apart(np.asarray(ours.vertices, float), mmp_plane)
    gap = ours.length - remeasured
    diagnostics = ours.diagnostics
    return {
        "class": None,
        "start": [float(v) for v in start],
        "goal": [float(v) for v in goal],
        "plane_distance": float(np.hypot(*(goal - start))),
        "length": float(ours.length),
        "converged": bool(diagnostics.get("converged")),
        "error_estimate": float(ours.error_estimate),
        "corridors": _corridors(diagnostics),
        "warnings": [f"{w.category.__name__}: {w.message}" for w in caught],
        "mmp_mesh_length": float(mmp_length),
        "mmp_remeasured": float(remeasured),
        "mmp_remeasured_error": float(remeasured_error),
        "gap": float(gap),
        "gap_relative": float(gap / remeasured),
        "apart": distance,
        "apart_cells": distance / cell,
        "time_geodesic": ours_time,
        "time_mmp": mmp_time,
        "time_remeasure": remeasure_time,
        "path": np.round(np.asarray(ours.vertices, float), 3).tolist(),
        "mmp_path": np.round(mmp_plane, 3).tolist(),
    }


def _corridors(diagnostics) -> object:
    """What the result says about its corridors (whatever of it is JSON: counts, lengths)."""
    found = {key: diagnostics[key] for key in diagnostics if "corridor" in key}
    try:
        return json.loads(json.dumps(found, default=float))
    except (TypeError, ValueError):
        return {key: repr(value)[:200] for key, value in found.items()}


def _open(path: Path):
    """The DEM read from its file as a user would, its cell size, its mesh and MMP's solver on it."""
    import pygeodesic.geodesic as geodesic

    began = time.perf_counter()
    dem = rmdijkstra.read_dem(path)
    read_time = time.perf_counter() - began
    V, F, lookup = cell_mesh(dem)
    began = time.perf_counter()
    solver = geodesic.PyGeodesicAlgorithmExact(V, F)
    return dem, solver, V, F, lookup, read_time, time.perf_counter() - began


_WORKER: dict = {}


def _worker_open(path: Path, known: dict) -> None:
    _WORKER["state"] = _open(path)
    _MMP_KNOWN.update(known)


def _worker_route(job) -> dict:
    dem, solver, V, F, lookup, _, _ = _WORKER["state"]
    return _route_or_error(dem, solver, V, F, lookup, *job)


def _route_or_error(dem, solver, V, F, lookup, index: int, start, goal) -> dict:
    try:
        row = run_route(dem, solver, V, F, lookup, start, goal, float(np.max(dem.spacing)))
    except Exception as exc:  # noqa: BLE001 - a route that raises is recorded, and the others still run
        row = {
            "start": start.tolist(),
            "goal": goal.tolist(),
            "class": "error",
            "error": f"{type(exc).__name__}: {exc}",
        }
    row["route"] = index
    return row


def issue_route(dem) -> tuple[np.ndarray, np.ndarray]:
    """Issue 27's route on jacksboro, corner region to corner region: the cell centres nearest 10 % and 90 % of the
    extent on each axis (south-west to north-east, as ``bench_threads.py`` takes it)."""
    ends = []
    for fraction in (0.1, 0.9):
        x = dem.x[0] + fraction * (dem.x[-1] - dem.x[0])
        y = min(dem.y) + fraction * (max(dem.y) - min(dem.y))
        ends.append(np.array([dem.x[np.argmin(np.abs(dem.x - x))], dem.y[np.argmin(np.abs(dem.y - y))]]))
    return ends[0], ends[1]


def run_dem(name: str, path: Path, count: int, seed: int, jobs: int, with_issue_route: bool = False) -> dict:
    dem, solver, V, F, lookup, read_time, mmp_setup = _open(path)
    rng = np.random.default_rng([seed, sum(name.encode())])
    routes = draw_routes(dem, V, F, lookup, count, rng)
    print(
        f"[{name}] {len(dem.x)} x {len(dem.y)} cells of {dem.spacing[0]:.1f} x {dem.spacing[1]:.1f} m, "
        f"{int(np.asarray(dem.no_data).sum())} no-data; mesh {len(V)} vertices, {len(F)} faces; "
        f"read {read_time:.2f} s, MMP set-up {mmp_setup:.2f} s",
        file=sys.stderr,
        flush=True,
    )
    jobs_list = [(index, start, goal) for index, (start, goal) in enumerate(routes)]
    if jobs > 1:  # routes side by side in spawned workers, each with the DEM read and MMP set up once
        import multiprocessing as mp

        pool = mp.get_context("spawn").Pool(jobs, initializer=_worker_open, initargs=(path, _MMP_KNOWN))
        rows = pool.imap(_worker_route, jobs_list)
    else:
        pool, rows = None, (_route_or_error(dem, solver, V, F, lookup, *job) for job in jobs_list)
    results = []
    try:
        for row in rows:
            results.append(classify(row))
            _progress(name, row)
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    fixed = None
    if with_issue_route and name == "jacksboro":  # after the random ones, and not counted with them
        fixed = classify(_route_or_error(dem, solver, V, F, lookup, "issue 27", *issue_route(dem)))
        _progress(name, fixed)
    return {
        "name": name,
        "issue_route": fixed,
        "file": str(path),
        "crs": str(dem.crs),
        "shape": [len(dem.y), len(dem.x)],
        "spacing": [float(v) for v in dem.spacing],
        "no_data_cells": int(np.asarray(dem.no_data).sum()),
        "mesh": {"vertices": len(V), "faces": len(F), "diagonal": "(i, j)-(i+1, j+1)"},
        "jobs": jobs,
        "time_read": read_time,
        "time_mmp_setup": mmp_setup,
        "routes": results,
    }


def classify(row: dict) -> dict:
    """The route's class: same corridor (within CORRIDOR_CELLS cells of MMP's path), shorter, or FAIL."""
    if row.get("class") != "error":
        row["same_corridor"] = bool(row["apart_cells"] <= CORRIDOR_CELLS)
        row["shorter"] = bool(row["length"] <= row["mmp_remeasured"])
        row["class"] = "same corridor" if row["same_corridor"] else "shorter" if row["shorter"] else "FAIL"
    return row


def _progress(name: str, row: dict) -> None:
    if row["class"] == "error":
        print(f"[{name}] route {row['route']}: {row['error']}", file=sys.stderr, flush=True)
        return
    print(
        f"[{name}] route {row['route']}: {row['class']:<13} ours {row['length']:.2f} "
        f"(conv {row['converged']}, est {row['error_estimate']:.0e}, {row['time_geodesic']:.1f} s)  "
        f"MMP {row['mmp_mesh_length']:.2f} ({row['time_mmp']:.1f} s) re-measured {row['mmp_remeasured']:.2f}  "
        f"gap {row['gap_relative']:+.1e}  apart {row['apart_cells']:.2f} cells",
        file=sys.stderr,
        flush=True,
    )


# ---------------------------------------------------------------- the table


def print_table(dems: list[dict]) -> None:
    header = (
        f"{'DEM':<11} {'cells':>9} {'routes':>6} {'same corridor':>13} {'shorter':>7} {'FAIL':>4} {'error':>5} "
        f"{'worst gap':>10} {'longer':>6} {'apart same':>10} {'not conv.':>9} {'conv. FAIL':>10} "
        f"{'conv. longer':>12} {'geodesic s':>10} {'MMP s':>7}"
    )
    print(header)
    print("-" * len(header))
    for d in dems:
        rows = [r for r in d["routes"] if r["class"] != "error"]
        count = {c: sum(r["class"] == c for r in d["routes"]) for c in ("same corridor", "shorter", "FAIL", "error")}
        worst = max((r["gap_relative"] for r in rows), default=float("nan"))
        closest = max((r["apart_cells"] for r in rows if r["same_corridor"]), default=float("nan"))
        median = {
            k: float(np.median([r[k] for r in rows])) if rows else float("nan") for k in ("time_geodesic", "time_mmp")
        }
        claims = {  # routes that claim converged while FAIL or longer
            c: sum(r["converged"] and (r["class"] == "FAIL" if c == "FAIL" else r["gap"] > 0) for r in rows)
            for c in ("FAIL", "longer")
        }
        print(
            f"{d['name']:<11} {d['shape'][1]:>4}x{d['shape'][0]:<4} {len(d['routes']):>6} {count['same corridor']:>13} "
            f"{count['shorter']:>7} {count['FAIL']:>4} {count['error']:>5} {worst:>+10.1e} "
            f"{sum(r['gap'] > 0 for r in rows):>6} {closest:>8.2f} c "
            f"{sum(not r['converged'] for r in rows):>9} {claims['FAIL']:>10} {claims['longer']:>12} "
            f"{median['time_geodesic']:>10.2f} "
            f"{median['time_mmp']:>7.2f}"
        )
    print(
        f"\nsame corridor: at most {CORRIDOR_CELLS:g} cells (the larger side) from MMP's path; shorter: another "
        "corridor, no longer than MMP's path re-measured on the spline; FAIL: another corridor and longer. worst gap: "
        "the largest (ours - MMP re-measured) / MMP re-measured. longer: routes of any class where ours is longer than "
        "MMP's path re-measured. apart same: the farthest a same-corridor route "
        "lay from MMP's, in cells. conv. FAIL, conv. longer: FAIL and longer routes whose result claims converged (it "
        "must not). Times: medians per route (MMP's as measured where --mmp-from reused it)."
    )
    # A FAIL, an error, and a route in the same corridor by distance whose length MMP's own path beats on the spline:
    # that path proves ours is not the shortest whatever the threshold says.
    failures = [
        (d, r)
        for d in dems
        for r in d["routes"]
        if r["class"] in ("FAIL", "error") or (r["class"] != "error" and r["gap"] > 0)
    ]
    measured = [r for d in dems for r in d["routes"] if r["class"] != "error"]
    print(
        f"\nMMP's path re-measured on the spline is shorter than the geodesic on {sum(r['gap'] > 0 for r in measured)} "
        f"of {len(measured)} routes (FAIL {sum(r['class'] == 'FAIL' for r in measured)}, the rest within the corridor "
        "threshold)"
    )
    fixed = [(d, d["issue_route"]) for d in dems if d.get("issue_route")]
    for d, r in fixed:
        if r["class"] == "error":
            print(f"\nissue 27's route on {d['name']}: {r['error']}")
            continue
        print(
            f"\nissue 27's route on {d['name']} ({r['start'][0]:.0f}, {r['start'][1]:.0f}) -> ({r['goal'][0]:.0f}, "
            f"{r['goal'][1]:.0f}), not counted above: {r['class']}, ours {r['length']:.2f} (converged "
            f"{r['converged']}, est {r['error_estimate']:.0e}), MMP {r['mmp_mesh_length']:.2f} on the mesh, "
            f"{r['mmp_remeasured']:.2f} on the spline, gap {r['gap']:+.2f} ({r['gap_relative']:+.1e}), apart "
            f"{r['apart_cells']:.1f} cells"
        )
    if not failures:
        print("no failures")
        return
    print(
        f"\n{'DEM':<11} {'route':>5} {'start':>22} {'goal':>22} {'ours':>11} {'conv':>5} {'est':>7} {'MMP mesh':>11} "
        f"{'MMP spline':>11} {'gap m':>8} {'gap':>8} {'apart':>7}  class"
    )
    for d, r in failures:
        ends = [f"({p[0]:.0f}, {p[1]:.0f})" for p in (r["start"], r["goal"])]
        if r["class"] == "error":
            print(f"{d['name']:<11} {r['route']:>5} {ends[0]:>22} {ends[1]:>22} error: {r['error'][:80]}")
            continue
        print(
            f"{d['name']:<11} {r['route']:>5} {ends[0]:>22} {ends[1]:>22} {r['length']:>11.2f} {r['converged']!s:>5} "
            f"{r['error_estimate']:>7.0e} {r['mmp_mesh_length']:>11.2f} {r['mmp_remeasured']:>11.2f} {r['gap']:>8.2f} "
            f"{r['gap_relative']:>+8.1e} {r['apart_cells']:>5.2f} c  {r['class']}"
        )


def main() -> None:
    global CORRIDOR_CELLS
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_ROUTES} routes per DEM")
    parser.add_argument("--routes", type=int, default=None, help=f"routes per DEM ({ROUTES}; --quick {QUICK_ROUTES})")
    parser.add_argument("--out", type=Path, default=None, help="write every route to this JSON file")
    parser.add_argument("--jobs", type=int, default=1, help="routes run side by side in worker processes (1)")
    parser.add_argument("--table", type=Path, default=None, help="print the table of a JSON written by --out, and stop")
    parser.add_argument(
        "--no-issue-route", action="store_true", help="skip issue 27's corner-to-corner route on jacksboro"
    )
    parser.add_argument("--seed", type=int, default=SEED, help=f"seed of the routes ({SEED})")
    parser.add_argument("--dems", default=None, help="comma-separated: jacksboro, topobathy, luxembourg (default all)")
    parser.add_argument("--elev-tif", type=Path, default=None, help=f"terra's elev.tif (default {TERRA_ELEV})")
    parser.add_argument(
        "--corridor-cells", type=float, default=CORRIDOR_CELLS, help=f"same-corridor threshold ({CORRIDOR_CELLS:g})"
    )
    parser.add_argument(
        "--mmp-from", type=Path, default=None, help="reuse MMP's answers from a JSON written by --out (same routes)"
    )
    args = parser.parse_args()
    CORRIDOR_CELLS = args.corridor_cells
    if args.mmp_from is not None:
        read_mmp(args.mmp_from)
    if args.table is not None:  # classified again with this threshold
        dems = json.loads(args.table.read_text())["dems"]
        for d in dems:
            d["routes"] = [classify(_with_infinities(r)) for r in d["routes"]]
        print_table(dems)
        return
    count = args.routes if args.routes is not None else QUICK_ROUTES if args.quick else ROUTES
    wanted = ["jacksboro", "topobathy", "luxembourg"]
    if args.dems is not None:
        wanted = [n.strip() for n in args.dems.split(",") if n.strip()]
        unknown = sorted(set(wanted) - {"jacksboro", "topobathy", "luxembourg"})
        if unknown:
            parser.error(f"unknown DEM {unknown[0]!r}; choose from jacksboro, topobathy, luxembourg")
    from importlib.metadata import version

    from threadpoolctl import threadpool_info

    blas = ", ".join(
        f"{i['internal_api']} {i['num_threads']} threads" for i in threadpool_info() if i["user_api"] == "blas"
    )
    print(
        f"rmdijkstra {rmdijkstra.__version__}, numpy {np.__version__} ({blas}), pygeodesic {version('pygeodesic')}, "
        f"rasterio {version('rasterio')}; Python {platform.python_version()}, {os.cpu_count()} CPUs, "
        f"load {os.getloadavg()[0]:.1f}; {count} routes per DEM, seed {args.seed}"
    )
    dems = []
    with tempfile.TemporaryDirectory(prefix="real_terrain_") as folder:
        folder = Path(folder)
        paths = {}
        for name in wanted:
            path = {"jacksboro": jacksboro, "topobathy": topobathy}[name](folder) if name != "luxembourg" else None
            if name == "luxembourg":
                path = luxembourg(folder, args.elev_tif)
                if path is None:
                    print(f"luxembourg: no elev.tif ({TERRA_ELEV} or --elev-tif): skipped", file=sys.stderr)
                    continue
            paths[name] = path
        began = time.perf_counter()
        for name, path in paths.items():
            dems.append(run_dem(name, path, count, args.seed, args.jobs, not args.no_issue_route))
            if args.out is not None:  # after each DEM, so that a stopped run keeps what it measured
                # JSON has no inf (an unconverged estimate): json_ready writes it as null, read back as inf.
                saved = json_ready({"seed": args.seed, "corridor_cells": CORRIDOR_CELLS, "dems": dems})
                args.out.write_text(json.dumps(saved, allow_nan=False))
    print_table(dems)
    print(f"\n{sum(len(d['routes']) for d in dems)} routes in {time.perf_counter() - began:.0f} s")


if __name__ == "__main__":
    main()
