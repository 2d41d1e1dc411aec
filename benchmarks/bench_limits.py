"""Robot limits: every method with a disc obstacle and with slope limits, and a 1000^2 raster with 100 obstacles.

One run prints four tables:

1. **The paper's scenarios with a disc obstacle** (radius 1, centred on the
   middle of the unconstrained geodesic, so that it blocks it): each method's
   length against the reference, how deep it goes into the disc (0: it keeps
   out; the geodesic touches it at corners, to rounding), its time, and its
   time against the same run without the disc (target: at most 2x). The
   reference is the geodesic round the disc's polygon (256 sides), exact for
   the obstacle given; beside it, as a cross-check, the geodesic on the
   scenario sampled as a bicubic raster with the disc's cells masked (241^2
   cells) and the rm-dijkstra lattice of 257^2 nodes (32 directions). Then the
   closed-form row: round a disc of radius 2 on a plane, the geodesic round
   the inscribed and the circumscribed 128-gon, which bracket it.
2. **The paper's scenarios with slope limits of 10, 20 and 30 degrees**: each
   method's length against the constrained geodesic (switchbacks where the
   limit binds), the steepest climb and descent along its path measured at
   2001 points per edge, and its time. The closed-form row: an inclined plane of
   30 degrees under a 20 degree limit, whose bound is dz / sin(20 deg).
3. **A 1000^2 raster with 100 polygon obstacles** (bench_dem's synthetic 5 km
   terrain, seed 0; discs and squares of 30-120 m): the lattice on the cells with
   and without the obstacles (polygons, tested exactly), with a 10 degree limit too;
   the geodesic round the polygons, and with them as a raster mask; and scikit-image's
   ``MCP_Geometric`` on the same cells with isotropic per-cell costs
   ``sqrt(1 + |grad z|^2)``, infinite on obstacle cells and on cells steeper
   than the limit, its path measured on the same surface.

4. **The disc and a slope limit of 10 and 20 degrees together**: the geodesic
   (switchbacks, its polish touching the disc where it meets it) and the
   rm-dijkstra graphs, each checked against both limits. The closed-form row:
   round a box on a 30 degree plane under a 20 degree limit, where the way
   past the box's corner is gentler than the limit (straight to it, along the
   box's top at the limit, straight down).

Another, run only when named (``boxes``): 10^3, 10^4 and 10^5 small boxes (side 1/10,000 of the
workspace, uniformly placed, none within three sides of the ends) on one-peak, the default complete
graph (500 samples, seed 0): the time to read them, to plan, and the length. Run it against the old
tree too (``PYTHONPATH=old/src``) for the before column; ``BENCH_BOXES=1000,10000`` chooses the counts.

A fifth, run only when named (``sweep``, about five minutes): the geodesic round 100
polygons on bench_dem's terrain at 250^2 to 800^2 cells, 12 layouts each, how often it
settles, against the lattice on the cells.

Run: ``python benchmarks/bench_limits.py [slopes,discs,raster,combined,sweep,boxes]`` (the
first four by default, about seven minutes; needs the ``bench`` extra for scikit-image).
"""

from __future__ import annotations

import itertools
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import rmdijkstra
from rmdijkstra.metric import polyline_length

sys.path.insert(0, str(Path(__file__).parent))
from bench_dem import EXTENT, synthetic

SCENARIOS = ("one-peak", "three-peaks", "four-peaks")
DISC_RADIUS = 1.0
REFERENCE_CELLS = 241
SLOPES = (10, 20, 30)
COMBINED_SLOPES = (10, 20)
SWEEP_SIZES = (250, 350, 500, 800)
SWEEP_SEEDS = tuple(range(1, 13))
METHODS = (
    ("rm-dijkstra", {}),
    ("rm-astar", {}),
    ("dijkstra", {}),
    ("astar", {}),
    ("rm-dijkstra", {"graph": "knn", "samples": 2000}),
    ("rm-dijkstra", {"graph": "lattice", "resolution": 65, "stencil": 32}),
)
SEED = 0
DENSE = 2001
OBSTACLE_COUNT = 100
RASTER_LIMIT = 10.0
RASTER_ENDS = ((0.05, 0.05), (0.95, 0.9))


def label(method: str, options: dict) -> str:
    graph = options.get("graph")
    if graph == "lattice":
        return f"{method} lattice {options['resolution']}^2/{options['stencil']}"
    return f"{method} {graph} {options['samples']}" if graph else f"{method} (paper)"


def timed(function):
    began = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        value = function()
    return value, time.perf_counter() - began


def steepest(surface, vertices) -> tuple[float, float]:
    """The steepest climb and descent along a polyline, degrees, from the gradient at DENSE points per edge."""
    climb = descent = 0.0
    t = np.linspace(0, 1, DENSE)[:, None]
    for a, b in itertools.pairwise(vertices):  # the path's edges: a reference check, not the method
        d = b - a
        if not np.any(d):
            continue
        p = a + t * d
        gx, gy = surface.gradient(p[:, 0], p[:, 1])
        g = (gx * d[0] + gy * d[1]) / np.hypot(*d)
        climb, descent = max(climb, float(g.max())), max(descent, float(-g.min()))
    return math.degrees(math.atan(climb)), math.degrees(math.atan(descent))


def plan(s, method, options, **limits):
    options = dict(options)
    if "samples" not in options and options.get("graph") != "lattice" and method != "geodesic":
        options.setdefault("rng", SEED)
    elif "samples" in options:
        options["rng"] = SEED
    return timed(
        lambda: rmdijkstra.plan(s.surface, s.start, s.goal, bounds=s.bounds, method=method, **options, **limits)
    )


def depth(obstacle, vertices) -> float:
    """How far the polyline ``vertices`` goes into ``obstacle``'s interior (0 where it keeps out), probed at
    a quarter, half and three quarters of each piece of it inside."""
    import shapely

    lines = shapely.linestrings(np.stack([vertices[:-1], vertices[1:]], axis=1))
    inside = lines[shapely.relate_pattern(lines, obstacle, "T********")]
    pieces = shapely.get_parts(shapely.intersection(inside, obstacle))
    pieces = pieces[shapely.length(pieces) > 0]
    if not len(pieces):
        return 0.0
    probes = shapely.line_interpolate_point(
        np.repeat(pieces, 3), np.tile([0.25, 0.5, 0.75], len(pieces)), normalized=True
    )
    return float(shapely.distance(probes, obstacle.boundary).max())


def disc_closed_form_row() -> None:
    """Round a disc of radius 2 on a plane: the geodesic round the inscribed and circumscribed polygons."""
    from shapely.geometry import Point

    start, goal, centre, radius, quad_segs = (0.0, 0.0), (10.0, 0.0), (5.0, 0.3), 2.0, 32
    flat = rmdijkstra.FunctionSurface(lambda x, y: 0 * x, lambda x, y: (0 * x, 0 * y))
    c = np.array(centre)
    ds, dg = np.hypot(*(np.array(start) - c)), np.hypot(*(np.array(goal) - c))
    angle = np.arccos(np.dot(np.array(start) - c, np.array(goal) - c) / (ds * dg))
    exact = (
        np.sqrt(ds**2 - radius**2)
        + np.sqrt(dg**2 - radius**2)
        + radius * (angle - np.arccos(radius / ds) - np.arccos(radius / dg))
    )
    found = []
    for grown in (1.0, 1.0 / np.cos(np.pi / (4 * quad_segs))):
        disc = Point(centre).buffer(radius * grown, quad_segs=quad_segs)
        result, took = timed(
            lambda: rmdijkstra.plan(flat, start, goal, bounds=(-1, 11, -5, 5), method="geodesic", obstacles=disc)
        )
        found.append((result, took, depth(disc, result.vertices)))
    (inner, inner_took, inner_depth), (outer, outer_took, outer_depth) = found
    print(
        f"| plane, disc r = 2: closed form {exact:.9f} | geodesic round the inscribed / circumscribed "
        f"{4 * quad_segs}-gon | {inner.length:.9f} / {outer.length:.9f} | {inner.length / exact - 1:+.2e} / "
        f"{outer.length / exact - 1:+.2e} | {max(inner_depth, outer_depth):.1e} | "
        f"{inner_took:.2f} / {outer_took:.2f} s | |"
    )


def disc_reference(s, disc):
    """The geodesic round the disc's cells on the scenario sampled as a bicubic raster."""
    xmin, xmax, ymin, ymax = s.bounds
    x, y = np.linspace(xmin, xmax, REFERENCE_CELLS), np.linspace(ymin, ymax, REFERENCE_CELLS)
    X, Y = np.meshgrid(x, y)
    dem = rmdijkstra.RasterSurface(s.surface.height(X, Y), x=x, y=y)
    import shapely

    mask = shapely.contains_xy(disc.buffer(0.5 * (x[1] - x[0])), X, Y)  # every cell the disc reaches
    return timed(lambda: rmdijkstra.plan(dem, s.start, s.goal, method="geodesic", obstacles=mask))


def with_disc(name: str):
    """The scenario, its free geodesic and that one's time, and the disc on the geodesic's middle (256 sides)."""
    from shapely.geometry import Point

    s = rmdijkstra.scenario(name)
    free, free_seconds = plan(s, "geodesic", {})
    return s, free_seconds, Point(*free.smooth_curve(np.array([0.5]))[0]).buffer(DISC_RADIUS, quad_segs=64)


def disc_table() -> None:
    print("\n## 1. The paper's scenarios with a disc obstacle (radius 1 on the free geodesic's middle)\n")
    print("| scenario | method | length | vs reference | depth inside | time | x without disc |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for name in SCENARIOS:
        s, free_seconds, disc = with_disc(name)
        reference, seconds = plan(s, "geodesic", {}, obstacles=disc)
        state = "converged" if reference.diagnostics["converged"] else "NOT converged"
        print(
            f"| {name} | reference: geodesic round the disc ({state}, estimate {reference.error_estimate:.1e}, "
            f"{len(reference.diagnostics['contacts'])} contacts) | {reference.length:.6f} | | "
            f"{depth(disc, reference.vertices):.1e} | {seconds:.2f} s | {seconds / free_seconds:.1f} |"
        )
        masked, masked_seconds = disc_reference(s, disc)
        print(
            f"| {name} | geodesic round the masked cells ({REFERENCE_CELLS}^2, bicubic) | {masked.length:.6f} | "
            f"{masked.length / reference.length - 1:+.2e} | {depth(disc, masked.vertices):.1e} | "
            f"{masked_seconds:.2f} s | |"
        )
        for method, options in (*METHODS, ("rm-dijkstra", {"graph": "lattice", "resolution": 257, "stencil": 32})):
            _without, plain = plan(s, method, options)
            result, took = plan(s, method, options, obstacles=disc)
            print(
                f"| {name} | {label(method, options)} | {result.length:.6f} | "
                f"{result.length / reference.length - 1:+.2e} | {depth(disc, result.vertices):.1e} | "
                f"{took:.2f} s | {took / plain:.2f} |"
            )
    disc_closed_form_row()


def slope_table() -> None:
    print("\n## 2. Slope limits: each method against the constrained geodesic\n")
    print("| case | limit | method | length | vs geodesic | steepest climb / descent | within | time |")
    print("|---|---:|---|---:|---:|---|:-:|---:|")
    tan30 = math.tan(math.radians(30))
    cases = [(name, rmdijkstra.scenario(name)) for name in SCENARIOS]
    for name, s in cases:
        for limit in SLOPES:
            geodesic, seconds = plan(s, "geodesic", {}, max_slope=limit)
            climb, descent = steepest(s.surface, geodesic.vertices)
            binding = geodesic.diagnostics["slope_limit"]
            print(
                f"| {name} | {limit} | geodesic ({binding}, estimate {geodesic.error_estimate:.1e}) | "
                f"{geodesic.length:.6f} | | {climb:.3f} / {descent:.3f} | "
                f"{'yes' if max(climb, descent) <= limit + 1e-7 else 'NO'} | {seconds:.2f} s |"
            )
            for method, options in METHODS:
                try:
                    result, took = plan(s, method, options, max_slope=limit)
                except rmdijkstra.NoPathError:
                    print(f"| {name} | {limit} | {label(method, options)} | no path | | | | |")
                    continue
                climb, descent = steepest(s.surface, result.vertices)
                print(
                    f"| {name} | {limit} | {label(method, options)} | {result.length:.6f} | "
                    f"{result.length / geodesic.length - 1:+.2e} | {climb:.3f} / {descent:.3f} | "
                    f"{'yes' if max(climb, descent) <= limit + 1e-7 else 'NO'} | {took:.2f} s |"
                )
    expression = f"{tan30!r} * x"
    bound = 10 * tan30 / math.sin(math.radians(20))
    result, took = timed(
        lambda: rmdijkstra.plan(expression, (0, 0), (10, 0), bounds=(0, 10, -5, 5), method="geodesic", max_slope=20)
    )
    climb, _ = steepest(rmdijkstra.surfaces.as_surface(expression), result.vertices[:200])
    print(
        f"| 30 deg plane, closed form dz/sin(20 deg) = {bound:.9f} | 20 | geodesic | {result.length:.9f} | "
        f"{result.length / bound - 1:+.1e} | {climb:.6f} / 0 | {'yes' if climb <= 20 + 1e-7 else 'NO'} | "
        f"{took:.2f} s |"
    )


def random_obstacles(rng):
    """OBSTACLE_COUNT discs and squares of 30-120 m over the synthetic terrain, clear of its ends."""
    from shapely.geometry import Point, box

    ends = [np.array(end) * EXTENT for end in RASTER_ENDS]
    shapes = []
    while len(shapes) < OBSTACLE_COUNT:  # a hundred shapes, drawn one by one
        cx, cy = rng.uniform(0, EXTENT, 2)
        size = rng.uniform(30, 120)
        if min(np.hypot(cx - e[0], cy - e[1]) for e in ends) < 3 * size:
            continue
        shape = Point(cx, cy).buffer(size) if rng.random() < 0.5 else box(cx - size, cy - size, cx + size, cy + size)
        shapes.append(shape)
    return shapes


def raster_table() -> None:
    import shapely
    from skimage.graph import MCP_Geometric

    print(f"\n## 3. A 1000^2 raster ({EXTENT / 1000:g} km) with {OBSTACLE_COUNT} polygon obstacles\n")
    x, y, z = synthetic(1000)
    dem = rmdijkstra.RasterSurface(z, x=x, y=y)
    # The ends on the cell centres nearest the fractions RASTER_ENDS of the extent.
    start, goal = (
        (float(dem.x[np.abs(dem.x - fx * EXTENT).argmin()]), float(dem.y[np.abs(dem.y - fy * EXTENT).argmin()]))
        for fx, fy in RASTER_ENDS
    )
    shapes = random_obstacles(np.random.default_rng(SEED))
    union = shapely.union_all(shapes)
    X, Y = np.meshgrid(dem.x, dem.y)
    spacing = float(dem.x[1] - dem.x[0])
    mask = shapely.contains_xy(union.buffer(0.5 * spacing), X, Y)
    gy, gx = np.gradient(z, spacing)
    steep = np.hypot(gx, gy) > math.tan(math.radians(RASTER_LIMIT))
    rows = []
    free, plain = timed(lambda: rmdijkstra.plan(dem, start, goal, graph="lattice"))
    rows.append(("rm-dijkstra, lattice on the cells", "none", "-", free, plain, None))
    polygons, took = timed(lambda: rmdijkstra.plan(dem, start, goal, graph="lattice", obstacles=shapes))
    rows.append(("rm-dijkstra, lattice on the cells", f"{OBSTACLE_COUNT} polygons", "-", polygons, took, plain))
    limited, took = timed(
        lambda: rmdijkstra.plan(dem, start, goal, graph="lattice", obstacles=shapes, max_slope=RASTER_LIMIT)
    )
    rows.append(("rm-dijkstra, lattice on the cells", f"{OBSTACLE_COUNT} polygons", RASTER_LIMIT, limited, took, None))
    free_geodesic, plain_geodesic = timed(lambda: rmdijkstra.plan(dem, start, goal, method="geodesic"))
    geodesic, took = timed(lambda: rmdijkstra.plan(dem, start, goal, method="geodesic", obstacles=shapes))
    rows.append(("geodesic", f"{OBSTACLE_COUNT} polygons", "-", geodesic, took, plain_geodesic))
    masked, took = timed(lambda: rmdijkstra.plan(dem, start, goal, method="geodesic", obstacles=mask))
    rows.append(("geodesic", "the polygons' cells (mask)", "-", masked, took, plain_geodesic))
    # scikit-image: isotropic per-cell costs, infinite on obstacle and too-steep cells.
    costs = np.sqrt(1 + gx**2 + gy**2)
    costs[mask | steep] = np.inf
    index = lambda p: (int(np.abs(dem.y - p[1]).argmin()), int(np.abs(dem.x - p[0]).argmin()))  # noqa: E731
    began = time.perf_counter()
    mcp = MCP_Geometric(costs, fully_connected=True, sampling=(spacing, spacing))
    mcp.find_costs([index(start)], [index(goal)])
    try:
        cells = np.array(mcp.traceback(index(goal)))
    except ValueError:  # the cells too steep (every way, per cell) wall the goal off
        cells = None
    mcp_seconds = time.perf_counter() - began
    reference = geodesic.length
    state = "converged" if geodesic.diagnostics["converged"] else "NOT converged: " + geodesic.diagnostics["reason"]
    print(
        f"The geodesic round the polygons: {state}, estimate {geodesic.error_estimate:.1e}, "
        f"{len(geodesic.diagnostics['contacts'])} contacts.\n"
    )
    print("| method | obstacles | limit | length | vs geodesic | depth inside | steepest | time | x without |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, kind, limit, result, seconds, without in rows:
        inside = f"{depth(union, result.vertices):.1e} m" if kind != "none" else ""
        climb, descent = steepest(dem, result.vertices)
        print(
            f"| {name} | {kind} | {limit} | {result.length:.1f} m | {result.length / reference - 1:+.2e} | "
            f"{inside} | {max(climb, descent):.2f} deg | {seconds:.2f} s | "
            f"{'' if without is None else f'{seconds / without:.2f}'} |"
        )
    if cells is None:
        print(
            f"| scikit-image MCP_Geometric (per-cell costs) | the polygons' cells | {RASTER_LIMIT} | no path: the "
            f"cells steeper than {RASTER_LIMIT:g} deg wall the goal off | | | | {mcp_seconds:.2f} s | |"
        )
        print(f"\nThe geodesic without obstacles: {free_geodesic.length:.1f} m in {plain_geodesic:.2f} s.")
        return
    mcp_vertices = np.column_stack([dem.x[cells[:, 1]], dem.y[cells[:, 0]]])
    mcp_length = polyline_length(dem, mcp_vertices)
    climb, descent = steepest(dem, mcp_vertices)
    print(
        f"| scikit-image MCP_Geometric (per-cell costs) | the polygons' cells | {RASTER_LIMIT} | {mcp_length:.1f} m | "
        f"{mcp_length / reference - 1:+.2e} | {depth(union, mcp_vertices):.1e} m | {max(climb, descent):.2f} deg | "
        f"{mcp_seconds:.2f} s | |"
    )
    print(f"\nThe geodesic without obstacles: {free_geodesic.length:.1f} m in {plain_geodesic:.2f} s.")


def combined_table() -> None:
    """The disc and a slope limit together: the geodesic (switchbacks, its polish touching the disc) and the
    graph methods, every path checked against both; then the closed-form row round a box on a plane."""
    from shapely.geometry import box

    print("\n## 4. The disc and a slope limit together\n")
    print("| case | limit | method | length | vs geodesic | depth inside | steepest climb / descent | within | time |")
    print("|---|---:|---|---:|---:|---:|---|:-:|---:|")
    for name in SCENARIOS:
        s, _, disc = with_disc(name)
        for limit in COMBINED_SLOPES:
            rows = [("geodesic", {})] + [row for row in METHODS if row[0] == "rm-dijkstra"]
            reference = None
            for method, options in rows:
                try:
                    result, took = plan(s, method, options, obstacles=disc, max_slope=limit)
                except rmdijkstra.NoPathError:
                    print(f"| {name} | {limit} | {label(method, options)} | no path | | | | | |")
                    continue
                climb, descent = steepest(s.surface, result.vertices)
                if reference is None:
                    reference = result
                    binding = result.diagnostics.get("slope_limit")
                    title = f"geodesic ({binding}, estimate {result.error_estimate:.1e})"
                    versus = ""
                else:
                    title, versus = label(method, options), f"{result.length / reference.length - 1:+.2e}"
                print(
                    f"| {name} | {limit} | {title} | {result.length:.6f} | {versus} | "
                    f"{depth(disc, result.vertices):.1e} | {climb:.3f} / {descent:.3f} | "
                    f"{'yes' if max(climb, descent) <= limit + 1e-7 else 'NO'} | {took:.2f} s |"
                )
    tan30 = math.tan(math.radians(30))
    wall = box(3, -5, 7, 4.5)
    closed = 2 * math.sqrt(3**2 + 4.5**2 + (3 * tan30) ** 2) + 4 * tan30 / math.sin(math.radians(20))
    expression = f"{tan30!r} * x"
    for method, options in (("geodesic", {}), ("rm-dijkstra", {"graph": "lattice", "resolution": 97, "stencil": 32})):
        result, took = timed(
            lambda: rmdijkstra.plan(
                expression,
                (0, 0),
                (10, 0),
                bounds=(0, 10, -5, 5),
                method=method,
                obstacles=wall,
                max_slope=20,
                **options,
            )
        )
        climb, _ = steepest(rmdijkstra.surfaces.as_surface(expression), result.vertices)
        name = "geodesic" if method == "geodesic" else label(method, options)
        print(
            f"| 30 deg plane round a box, closed form {closed:.9f} | 20 | {name} | "
            f"{result.length:.9f} | {result.length / closed - 1:+.1e} (vs closed form) | "
            f"{depth(wall, result.vertices):.1e} | {climb:.6f} / 0 | {'yes' if climb <= 20 + 1e-7 else 'NO'} | "
            f"{took:.2f} s |"
        )


def sweep_table() -> None:
    """How often the geodesic round 100 polygons settles: bench_dem's terrain at several sizes, SWEEP_SEEDS
    layouts each (random_obstacles), against the lattice on the cells with the same polygons."""
    print(f"\n## 5. The geodesic round {OBSTACLE_COUNT} polygons on hilly rasters: how often it settles\n")
    print(
        "| cells | layouts | converged | not converged (seed: reason) | geodesic vs lattice (worst) "
        "| time (median / max) |"
    )
    print("|---|---:|---:|---|---:|---:|")
    for n in SWEEP_SIZES:
        x, y, z = synthetic(n)
        dem = rmdijkstra.RasterSurface(z, x=x, y=y)
        start, goal = (
            (float(dem.x[np.abs(dem.x - fx * EXTENT).argmin()]), float(dem.y[np.abs(dem.y - fy * EXTENT).argmin()]))
            for fx, fy in RASTER_ENDS
        )
        converged, failures, ratios, seconds = 0, [], [], []
        for seed in SWEEP_SEEDS:
            shapes = random_obstacles(np.random.default_rng(seed))
            geodesic, took = timed(lambda: rmdijkstra.plan(dem, start, goal, method="geodesic", obstacles=shapes))
            lattice, _ = timed(lambda: rmdijkstra.plan(dem, start, goal, graph="lattice", obstacles=shapes))
            seconds.append(took)
            ratios.append(geodesic.length / lattice.length - 1)
            if geodesic.diagnostics["converged"]:
                converged += 1
            else:
                failures.append(f"{seed}: {geodesic.diagnostics['reason'][:60]}")
        print(
            f"| {n}^2 | {len(SWEEP_SEEDS)} | {converged} | {'; '.join(failures) or '-'} | {max(ratios):+.2e} | "
            f"{np.median(seconds):.1f} / {max(seconds):.1f} s |"
        )


BOX_COUNTS = (1_000, 10_000, 100_000)
BOX_SIDE = 1e-4  # of the workspace's width


def boxes_table() -> None:
    """Many small boxes on the default complete graph: reading them, planning round them (one-peak)."""
    import os

    import shapely

    counts = tuple(int(v) for v in os.environ.get("BENCH_BOXES", ",".join(map(str, BOX_COUNTS))).split(","))
    s = rmdijkstra.scenario("one-peak")
    xmin, xmax, ymin, ymax = s.bounds
    side = BOX_SIDE * (xmax - xmin)
    print(f"\n## Many boxes (side {side:g}) on one-peak, the default complete graph (500 samples, seed {SEED})\n")
    print("| boxes | parts of the union | read (as_obstacles) | plan | length | edges weighed |")
    print("|---:|---:|---:|---:|---:|---:|")
    for count in counts:
        rng = np.random.default_rng(SEED)
        centres = rng.uniform((xmin, ymin), (xmax, ymax), (count, 2))
        boxes = shapely.box(*(centres - side / 2).T, *(centres + side / 2).T)
        ends = shapely.points(np.array([s.start, s.goal]))
        boxes = list(boxes[~shapely.dwithin(boxes[:, None], ends[None, :], 3 * side).any(axis=1)])
        obstacles, read = timed(lambda: rmdijkstra.limits.as_obstacles(boxes, s.bounds))
        result, took = timed(
            lambda: rmdijkstra.plan(s.surface, s.start, s.goal, bounds=s.bounds, rng=SEED, obstacles=boxes)
        )
        print(
            f"| {len(boxes):,} | {obstacles.count:,} | {read:.2f} s | {took:.2f} s | {result.length:.6f} | "
            f"{result.diagnostics.get('edges', '')} |"
        )


TABLES = {
    "slopes": lambda: slope_table(),
    "discs": lambda: disc_table(),
    "raster": lambda: raster_table(),
    "combined": lambda: combined_table(),
    "sweep": lambda: sweep_table(),
    "boxes": lambda: boxes_table(),
}
# Run only when named (sweep: about five minutes): the other four are the issue's.
BY_NAME_ONLY = ("sweep", "boxes")


def main() -> None:
    """The four tables, or those named on the command line (``slopes,discs,raster,combined,sweep,boxes``)."""
    chosen = sys.argv[1].split(",") if len(sys.argv) > 1 else [name for name in TABLES if name not in BY_NAME_ONLY]
    unknown = [name for name in chosen if name not in TABLES]
    if unknown:
        sys.exit(f"bench_limits.py: unknown table {unknown[0]!r}; choose from {', '.join(TABLES)}")
    print(f"rmdijkstra {rmdijkstra.__version__}, numpy {np.__version__}")
    for name in chosen:
        TABLES[name]()


if __name__ == "__main__":
    main()
