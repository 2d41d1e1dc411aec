"""The command line's overhead: what ``rmdijkstra`` costs beyond planning, an old tree against this one.

Issue 27: on a DEM the command line took 24 s, 4.7 s of it imports. Its target: the overhead (imports,
reading the raster, writing the outputs) under 1 s plus the read. This prints one table; each case runs
for both trees, in alternation (which goes first alternates too), the median of ``--repeats``:

* ``rmdijkstra --help``: the whole command (a fresh interpreter), wall and CPU time, and the imports'
  own total from ``python -X importtime`` (the sum of the top-level imports' cumulative times);
* ``rmdijkstra plan`` on a small analytic surface (``--surface``), with ``--json``;
* ``rmdijkstra plan --dem`` on matplotlib's ``jacksboro_fault_dem.npz`` written as a GeoTIFF in UTM
  zone 16N (344 x 403 cells of about 74 x 93 m, the issue's DEM), corner to corner, with ``--json`` and
  ``--geojson``: the paper's method by default; ``--geodesic`` adds the geodesic (minutes);
* the floor: ``python -c "import ..."`` of the third-party packages a DEM plan imports (numpy, scipy's
  fft, csgraph, spatial and interpolate, rasterio, pyproj), which no change here can take away.

For each ``plan`` case, a child process of the same tree times the stages in process, warm, as the
command line runs them: reading the problem (``cli.options.problem``: the raster read and checked), the
planning (``Planner(...).query``, inside ``threadpool_limits(1)`` as the command line pins BLAS), and the
outputs (``to_dict`` and JSON as ``--json`` prints, ``to_geojson`` as ``--geojson`` writes). The overhead
is the command's wall time less the planning's: what a user waits for that is not the route. The target
column says whether it is under 1 s plus the read.

The commands run with bytecode caching on (a ``PYTHONPYCACHEPREFIX`` of their own, warmed by a first,
untimed run), as an installed package runs: with ``PYTHONDONTWRITEBYTECODE=1`` and a source checkout
every module is compiled again on every run. ``--busy`` runs the table a second time beside one busy
process per core (:func:`bench_threads.busy_processes`).

Run from the repository root::

    git archive f115b59 | tar -x -C /tmp/old          # the tree before (any checkout's src will do)
    python benchmarks/bench_cli.py --old-src /tmp/old/src
    python benchmarks/bench_cli.py --old-src /tmp/old/src --busy
    python benchmarks/bench_cli.py --old-src /tmp/old/src --geodesic --cases geodesic --repeats 1
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
NEW_SRC = HERE.parent / "src"
TARGET_SECONDS = 1.0  # the issue's: overhead under 1 s plus the read
#: The analytic case: a wave over [0, 10]^2, the paper's method with a fixed seed.
ANALYTIC = ["--surface", "2*sin(x)*cos(0.7*y)", "--bounds", "0,10,0,10", "--start", "1,1", "--goal", "9,9"]
#: Where the DEM's route starts and ends, as fractions of its footprint (south-west to north-east).
DEM_ENDS = (0.1, 0.9)
DEM_CRS = "EPSG:32616"  # UTM zone 16N: the DEM's longitudes, -84.4 to -84.1, are in it
SEED = "1"
#: The third-party imports a DEM route needs whatever the library does: the floor of its overhead.
FLOOR = ["-c", "import numpy, scipy.fft, scipy.sparse.csgraph, scipy.spatial, scipy.interpolate, rasterio, pyproj"]
_IMPORT_LINE = re.compile(r"import time:\s+\d+ \|\s+(\d+) \| (\S.*)$")  # a top-level import: one space


def write_dem(folder: Path) -> tuple[Path, list[str]]:
    """matplotlib's jacksboro DEM as a projected GeoTIFF in ``folder``, and the start and goal flags."""
    import matplotlib.cbook as cbook
    import numpy as np
    import rasterio
    from pyproj import Transformer
    from rasterio.transform import from_origin

    data = np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False))
    z = data["elevation"].astype("float32")
    rows, columns = z.shape
    lon0, lat1, step = float(data["xmin"]), float(data["ymin"]), float(data["dx"])  # ymin is its north edge
    to_utm = Transformer.from_crs("EPSG:4326", DEM_CRS, always_xy=True)
    west, north = to_utm.transform(lon0, lat1)
    east, _ = to_utm.transform(lon0 + columns * step, lat1)
    _, south = to_utm.transform(lon0, lat1 - rows * step)
    dx, dy = (east - west) / columns, (north - south) / rows  # about 74 and 93 m, as the issue's
    path = folder / "jacksboro.tif"
    profile = {"driver": "GTiff", "height": rows, "width": columns, "count": 1, "dtype": "float32"}
    with rasterio.open(path, "w", crs=DEM_CRS, transform=from_origin(west, north, dx, dy), **profile) as out:
        out.write(z, 1)
    (a, b), width, height = DEM_ENDS, east - west, north - south
    start = f"{west + a * width:.1f},{south + a * height:.1f}"
    goal = f"{west + b * width:.1f},{south + b * height:.1f}"
    return path, ["--start", start, "--goal", goal]


def cases(folder: Path, geodesic: bool) -> dict[str, list[str] | None]:
    """Each case's command line (after ``rmdijkstra``); None for --help, which has no stages to time."""
    dem, ends = write_dem(folder)
    route = ["--json", "--geojson", str(folder / "route.geojson"), "--no-progress"]
    found: dict[str, list[str] | None] = {
        "--help": None,
        "plan, analytic": ["plan", *ANALYTIC, "--json", "--no-progress", "--seed", SEED],
        "plan --dem, rm-dijkstra": ["plan", "--dem", str(dem), *ends, *route, "--seed", SEED],
        "floor: numpy, scipy, rasterio, pyproj": FLOOR,
    }
    if geodesic:  # (it draws no samples: no seed)
        found["plan --dem, geodesic"] = ["plan", "--dem", str(dem), *ends, "--method", "geodesic", *route]
    return found


def environment(src: Path, cache: Path) -> dict[str, str]:
    """The child's environment: ``src`` first on the path, bytecode cached under ``cache``, no display."""
    env = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}
    return {**env, "PYTHONPATH": str(src), "PYTHONPYCACHEPREFIX": str(cache), "MPLBACKEND": "Agg"}


def run_command(argv: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall and CPU seconds (user + system, the child's) of ``python -m rmdijkstra ARGV`` (``python -c`` for
    ``["-c", CODE]``)."""
    command = [sys.executable, *argv] if argv[0] == "-c" else [sys.executable, "-m", "rmdijkstra", *argv]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, env=env, capture_output=True, check=False)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise RuntimeError(f"rmdijkstra {' '.join(argv)} exited {done.returncode}: {done.stderr.decode()[-500:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def import_seconds(env: dict[str, str]) -> float:
    """The top-level imports' cumulative times of ``rmdijkstra --help``, from ``-X importtime``, in seconds."""
    command = [sys.executable, "-X", "importtime", "-m", "rmdijkstra", "--help"]
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    return sum(int(m.group(1)) for line in done.stderr.splitlines() if (m := _IMPORT_LINE.match(line))) / 1e6


def stages(argv: list[str], env: dict[str, str], repeats: int) -> dict[str, float]:
    """The in-process medians of a case's stages (this script's ``--child``, in the tree ``env`` names)."""
    command = [sys.executable, __file__, "--child", json.dumps(argv), "--repeats", str(repeats)]
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"the stages of {argv} failed: {done.stderr[-800:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _child(argv: list[str], repeats: int) -> None:
    """Time a case's stages warm, in this process, as the command line runs them; print the medians as JSON."""
    start = time.perf_counter()
    from threadpoolctl import threadpool_limits

    import rmdijkstra.cli.options as shared
    from rmdijkstra import Planner
    from rmdijkstra.cli.main import build_parser
    from rmdijkstra.results import json_ready

    imports = time.perf_counter() - start
    args = build_parser().parse_args(argv)
    out = dict(zip(argv[1::2], argv[2::2])).get("--geojson")

    def read():
        return shared.problem(args)

    def plan(chosen):
        keywords, _ = shared.planner_keywords(args, chosen)
        with threadpool_limits(limits=1, user_api="blas"):
            return Planner(chosen.surface, **keywords).query(args.start, args.goal[0])

    def outputs(result):
        json.dumps(json_ready(result.to_dict()), allow_nan=False)
        if out is not None:
            result.to_geojson(out)

    times: dict[str, list[float]] = {"read": [], "plan": [], "outputs": [], "plan cpu": []}
    first_read = 0.0
    for run in range(repeats + 1):  # the first is a warm-up (its read imports the raster reader: "first read")
        moments = [time.perf_counter()]
        chosen = read()  # a fresh surface each time: its spline's cells are built when planning first asks
        moments.append(time.perf_counter())
        cpu = time.process_time()
        result = plan(chosen)
        cpu = time.process_time() - cpu
        moments.append(time.perf_counter())
        outputs(result)
        moments.append(time.perf_counter())
        if not run:
            first_read = moments[1] - moments[0]
            continue
        for name, begin, end in zip(times, moments, moments[1:]):
            times[name].append(end - begin)
        times["plan cpu"].append(cpu)
    medians = {name: statistics.median(values) for name, values in times.items()}
    print(json.dumps({"imports": imports, "first read": first_read, **medians}))


def measure(argv: list[str] | None, trees: dict[str, dict[str, str]], repeats: int) -> dict[str, dict]:
    """Per tree: the command's median wall and CPU time, and its stages (or, for --help, its imports)."""
    command = ["--help"] if argv is None else argv
    runs: dict[str, list[tuple[float, float]]] = {name: [] for name in trees}
    for env in trees.values():
        run_command(command, env)  # untimed: caches the bytecode, warms the file system
    order = list(trees)
    for index in range(repeats):
        for name in order if index % 2 == 0 else order[::-1]:
            runs[name].append(run_command(command, trees[name]))
    found = {}
    for name, env in trees.items():
        wall = statistics.median(w for w, _ in runs[name])
        cpu = statistics.median(c for _, c in runs[name])
        if argv is None:
            extra = {"imports": import_seconds(env)}
        else:
            extra = {} if argv[0] == "-c" else stages(argv, env, repeats)
        found[name] = {"wall": wall, "cpu": cpu, **extra}
    return found


HEADER = ["case", "tree", "wall s", "CPU s", "imports s", "read s", "first read s", "plan s", "outputs s"]
HEADER += ["overhead s", "overhead CPU s", f"overhead <= {TARGET_SECONDS:g} s + read (wall / CPU)"]


def row(case: str, tree: str, m: dict) -> list[str]:
    """One line of the table: a case on one tree."""
    if "plan" not in m:
        imports = f"{m['imports']:.2f}" if "imports" in m else ""
        return [case, tree, f"{m['wall']:.2f}", f"{m['cpu']:.2f}", imports, *[""] * 7]
    overhead, overhead_cpu = m["wall"] - m["plan"], m["cpu"] - m["plan cpu"]
    met = " / ".join("yes" if value <= TARGET_SECONDS + m["read"] else "NO" for value in (overhead, overhead_cpu))
    cells = (m["wall"], m["cpu"], m["imports"], m["read"], m["first read"], m["plan"], m["outputs"])
    return [case, tree, *(f"{value:.2f}" for value in (*cells, overhead, overhead_cpu)), met]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--old-src", required="--child" not in sys.argv, help="the old tree's src directory")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs of each command (default 3)")
    parser.add_argument("--busy", action="store_true", help="then again beside one busy process per core")
    parser.add_argument("--geodesic", action="store_true", help="also the DEM route by the geodesic (minutes)")
    parser.add_argument("--cases", default="", help="only the cases whose name this regular expression finds")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        _child(json.loads(args.child), args.repeats)
        return
    sys.path.insert(0, str(HERE))
    from bench_threads import busy_processes

    with tempfile.TemporaryDirectory(prefix="bench_cli_") as tmp:
        folder = Path(tmp)
        trees = {
            "old": environment(Path(args.old_src).resolve(), folder / "pycache-old"),
            "new": environment(NEW_SRC, folder / "pycache-new"),
        }
        print(f"{os.cpu_count()} cores; median of {args.repeats}; old {args.old_src}, new {NEW_SRC}")
        for phase in ("quiet", "busy") if args.busy else ("quiet",):
            processes = busy_processes(os.cpu_count() or 1) if phase == "busy" else []
            try:
                table = [
                    row(case, tree, found)
                    for case, argv in cases(folder, args.geodesic).items()
                    if re.search(args.cases, case)
                    for tree, found in measure(argv, trees, args.repeats).items()
                ]
            finally:
                for process in processes:
                    process.terminate()
            print(f"\n{phase}:")
            widths = [max(len(line[i]) for line in [HEADER, *table]) for i in range(len(HEADER))]
            for line in [HEADER, *table]:
                print("  ".join(cell.ljust(width) for cell, width in zip(line, widths)).rstrip())
    print(
        "\nwall and CPU: the whole command, a fresh interpreter. imports: --help's -X importtime total; for plan, "
        "the child's import of the command line and the planner. read, plan, outputs: in process, warm (first "
        "read: the child's first, which imports the raster reader). overhead: wall - plan; overhead CPU: the "
        "command's CPU time - the planning's (in process), which other jobs on the machine disturb less."
    )


if __name__ == "__main__":
    main()
