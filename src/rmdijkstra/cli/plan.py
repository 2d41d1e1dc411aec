"""``rmdijkstra plan``: plan a path to one goal or several on one planner; print a summary or JSON, optionally plot."""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from typing import Any

from .._validation import parameter_names
from ..errors import Interrupted, InvalidValueError, NoPathError, RMDijkstraError
from ..results.formats import GEOJSON_CRS, json_ready, length_unit, wrap_longitude
from . import options as shared
from .commands import HELP as COMMAND_HELP
from .interrupts import after_the_results

__all__ = ["add_parser", "run", "VALUE_OPTIONS", "HELP"]

VALUE_OPTIONS = shared.VALUE_OPTIONS
#: The command's line in ``rmdijkstra --help``.
HELP = COMMAND_HELP["plan"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``plan`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "plan",
        help=HELP,
        description="Plan a shortest path on a surface: one of the paper's scenarios, a surface z(x, y) given as "
        "an expression, or an elevation raster (--dem FILE). Several goals (--goal repeated, or --goals FILE) "
        "are answered from the one "
        "start on one planner: the roadmap is built once.",
        epilog="Examples:\n"
        "  rmdijkstra plan --scenario one-peak --plot one-peak.png\n"
        "  rmdijkstra plan --scenario four-peaks --method astar --seed 3 --json\n"
        "  rmdijkstra plan --scenario one-peak --graph knn --goal 10,10 --goal 2,9 --goal 9,1\n"
        "  rmdijkstra plan --surface '6*exp(-((x-5)**2+(y-6)**2)/5)' --bounds -1,11,-1,11 "
        "--start -0.5,0 --goal 10,10\n"
        "  rmdijkstra plan --dem dem.tif --start 500100,5200100 --goal 509000,5207000 --geojson route.geojson "
        "--profile route.csv --plot route.png\n"
        "  rmdijkstra plan --scenario one-peak --method geodesic --max-slope 10\n"
        "Negative values may follow their option as typed (--start -0.5,2).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _add_route(shared.add_problem(parser, points="--start and --goal"))
    shared.add_method(parser)
    _add_output(parser)
    return parser


def _add_route(group) -> None:
    """The route's own options, in the problem's group: its end points, its obstacles and its slope limits."""
    group.add_argument("--start", metavar="X,Y", type=shared.numbers(2, "X,Y"), action=shared.Once, help="start point")
    group.add_argument(
        "--goal",
        metavar="X,Y",
        type=shared.numbers(2, "X,Y"),
        action="append",
        help="goal point; repeat it for several goals, all answered on one planner",
    )
    group.add_argument(
        "--goals",
        metavar="FILE.csv",
        action="append",
        help="goal points from a CSV file of x,y rows (a first row without numbers is a header); "
        "may be repeated, and combined with --goal",
    )
    group.add_argument(
        "--obstacles",
        metavar="FILE.geojson",
        action=shared.Once,
        help="polygons the path may not enter, from a GeoJSON file (a geometry, a Feature or a "
        "FeatureCollection), in the coordinates of --start and --goal (a --dem's CRS); every method, "
        "--method geodesic exactly round them (not on a --dem with no-data)",
    )
    group.add_argument(
        "--max-slope",
        metavar="DEG",
        type=float,
        action=shared.Once,
        help="the steepest slope the robot may drive, up or down, in degrees (0 < DEG < 90): along "
        "the path's own direction, so steep terrain is crossed slantwise or in switchbacks",
    )
    group.add_argument(
        "--max-uphill",
        metavar="DEG",
        type=float,
        action=shared.Once,
        help="the steepest climb, in degrees (over --max-slope for climbs)",
    )
    group.add_argument(
        "--max-downhill",
        metavar="DEG",
        type=float,
        action=shared.Once,
        help="the steepest descent, in degrees (over --max-slope for descents)",
    )


def _add_output(parser: argparse.ArgumentParser) -> None:
    """The output group: a JSON object instead of the summary, and the files a run writes (figure, routes)."""
    output = parser.add_argument_group("output")
    output.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    output.add_argument(
        "--certify",
        action="store_true",
        help="also bound from below the length of every path between the ends (result.certificate): the "
        "best of geodesic discs about them (analytic surfaces, a second or a few), the straight line in space "
        "between them, and under a slope limit the rise at the steepest slope allowed; a 'lower bound' line "
        "saying what the bound stands on and leaves out (obstacles, no-data), or a 'certificate' object in --json",
    )
    output.add_argument(
        "--plot",
        metavar="FILE",
        action=shared.Once,
        help="write the paper's figure for this run (several goals: all routes in the plane; --dem: "
        "the map on a hillshade with the path, and its elevation profile); the format follows the "
        f"extension ({', '.join(shared.PLOT_FORMATS)}), PNG when there is none",
    )
    output.add_argument(
        "--geojson",
        metavar="FILE",
        action=shared.Once,
        help="write the route as a GeoJSON LineString with heights, its statistics as properties "
        "(one goal): in WGS84 longitude and latitude (RFC 7946) on a --dem with a CRS, cut into a "
        "MultiLineString where it crosses the antimeridian; in plane coordinates without one",
    )
    output.add_argument(
        "--geojson-crs",
        choices=GEOJSON_CRS,
        action=shared.Once,
        help="--geojson's coordinates: lonlat (WGS84, the default on a --dem with a CRS) or native "
        "(the raster's own CRS, named in the legacy 'crs' member that RFC 7946 removed)",
    )
    output.add_argument(
        "--gpx",
        metavar="FILE",
        action=shared.Once,
        help="write the route as a GPX track (a --dem with a CRS; one goal)",
    )
    output.add_argument(
        "--profile",
        metavar="FILE.csv",
        action=shared.Once,
        help="write the elevation profile as CSV: distance, x, y, z, slope, with longitude "
        "(-180..180) and latitude after y on a geographic --dem (one goal)",
    )


# Each route file: its flag, an example name, and how a result writes it (with the arguments).
_ROUTE_FILES = (
    ("geojson", "--geojson", "route.geojson", lambda result, path, args: result.to_geojson(path, crs=args.geojson_crs)),
    ("gpx", "--gpx", "route.gpx", lambda result, path, args: result.to_gpx(path)),
    ("profile", "--profile", "route.csv", lambda result, path, args: result.profile().to_csv(path)),
)


def _check_files(args) -> None:
    """Before anything is read: no output file is an input or another output, and each can be written."""
    if args.geojson_crs is not None and args.geojson is None:
        raise InvalidValueError(f"--geojson-crs {args.geojson_crs} applies only to --geojson FILE")
    inputs = [
        *shared.dem_inputs(args.dem),
        ("--obstacles", args.obstacles),
        *(("--goals", path) for path in args.goals or []),
    ]
    outputs = [("--plot", args.plot), *((flag, getattr(args, name)) for name, flag, _, _ in _ROUTE_FILES)]
    shared.check_files(inputs, outputs)


def _check_route_files(args, goals: int, surface) -> None:
    """There is one route to write, and the surface has what each route file needs, before any work."""
    for name, flag, _, _ in _ROUTE_FILES:
        if getattr(args, name) is not None and goals > 1:
            raise InvalidValueError(f"{flag} writes one route; give one goal, not {goals}")
    frame = getattr(surface, "frame", None)
    if args.gpx is not None and (frame is None or frame.crs is None):
        raise InvalidValueError(
            "--gpx needs longitudes and latitudes: a --dem with a CRS (a GeoTIFF's, or crs in "
            "the .npz); use --geojson or --profile for plane coordinates"
        )
    if args.geojson_crs == "lonlat" and (frame is None or frame.crs is None):
        raise InvalidValueError(
            "--geojson-crs lonlat needs longitudes and latitudes: a --dem with a CRS; this "
            "surface has none, so --geojson writes its plane coordinates (leave --geojson-crs out)"
        )


def _write_route_files(args, result) -> None:
    """Each route file asked for, after the results are printed: every one is tried, the first failure said."""
    failure = None
    for name, flag, _, write in _ROUTE_FILES:
        path = getattr(args, name)
        if path is None:
            continue
        try:
            write(result, path, args)  # a file that cannot be written is an InvalidValueError (rmdijkstra.export)
        except RMDijkstraError as error:
            failure = failure or type(error)(f"{flag} {path!r}: the results are printed, but the file failed: {error}")
    if failure is not None:
        raise failure


def _goals(args, chosen: shared.Problem):
    """The goals and, for each, how to name it in a message: the flag, the file and line, or the scenario's."""
    goals = [(goal, "--goal") for goal in (args.goal or [])]
    for path in args.goals or []:
        points, places = shared.read_points(path, "--goals")
        goals.extend(zip(map(tuple, points), places))
    if not goals and chosen.goal is not None:
        goals = [(chosen.goal, "the scenario's goal (give --goal)")]
    return goals


def run(args) -> int:
    """Plan as the arguments say; print the result(s); return the exit status."""
    # The library's planning modules, imported here: the parser and --help need none of them.
    from ..planner import Planner
    from ..workspace import end_point, plane_bounds, plane_obstacles

    shared.check_method_flags(args)
    _check_files(args)  # first: an output that would destroy an input is the gravest mistake to point out
    if args.plot is not None:
        shared.check_plot_path(args.plot)
    with parameter_names(shared.FLAGS):
        chosen = shared.problem(args)
        start_name = "--start" if args.start is not None else "the scenario's start (give --start)"
        start = args.start if args.start is not None else chosen.start
        named_goals = _goals(args, chosen)
        missing = [flag for flag, value in (("--start", start), ("--goal", named_goals or None)) if value is None]
        if missing:
            raise InvalidValueError(f"give {' and '.join(missing)} (missing)")
        # Every point is checked, by the name the user knows it by, before anything is built (a raster's in
        # its CRS, lon/lat for a geographic one, and off its no-data).
        bounds = plane_bounds(chosen.surface, chosen.bounds)
        obstacles = (
            None if args.obstacles is None else plane_obstacles(chosen.surface, bounds, _read_geojson(args.obstacles))
        )
        for point, name in [(start, start_name), *named_goals]:
            end_point(chosen.surface, bounds, obstacles, point, name)
        goals = [goal for goal, _ in named_goals]
        _check_route_files(args, len(goals), chosen.surface)
        keywords, seed = shared.planner_keywords(args, chosen)
        if obstacles is not None:
            keywords["obstacles"] = obstacles
        for option in ("max_slope", "max_uphill", "max_downhill"):
            if getattr(args, option) is not None:
                keywords[option] = getattr(args, option)
        planner = Planner(chosen.surface, **keywords)
        try:
            results, reasons = _answers(planner, start, goals, progress=not args.no_progress)
        except Interrupted as stop:  # several goals, some answered: print those, then stop as interrupted
            if stop.done:
                _print_finished(args, chosen.name, planner, start, goals, seed, stop)
            raise
    if len(results) == 1 and results[0] is not None:
        # The planner was built for this one query: its time belongs to it.
        timings = {"samples": planner.timings["samples"], "graph": planner.timings["graph"], **results[0].timings}
        timings["total"] = planner.timings["total"] + results[0].timings["total"]
        results[0] = replace(results[0], timings=timings)
    found = [r for r in results if r is not None]
    certificates, stopped = _certificates(found) if args.certify else (None, None)
    _print(args, chosen.name, planner, start, goals, results, seed, reasons, certificates=certificates)
    with after_the_results("the files asked for"):
        if len(found) == 1:
            _write_route_files(args, found[0])
        if args.plot and found:  # after the results are out: a figure that cannot be written loses nothing
            with shared.about_the_figure(args.plot):
                _plot(results, args.plot)
    if stopped is not None:  # Ctrl-C while certifying: the routes and files are out, the bounds said missing
        assert certificates is not None  # asked for, and stopped while they were found
        outputs = [("plot", "--plot"), *((name, flag) for name, flag, _, _ in _ROUTE_FILES)]
        written = [flag for name, flag in outputs if getattr(args, name) is not None]
        files = f" and {', '.join(written)} written" if written else ""
        stopped.kept = (  # type: ignore[attr-defined]  # said on the command line's last line
            f"the routes are printed above{files}, {len(certificates)} of {len(found)} with its --certify bound"
        )
        raise stopped
    if len(found) < len(results):
        first = next(index for index, result in enumerate(results) if result is None)
        seeded = "" if seed is None else f" (seed {seed})"
        print(f"rmdijkstra plan: {NoPathError(start, goals[first], reasons[first])}{seeded}", file=sys.stderr)
        return 1
    return 0


def _read_geojson(path: str) -> dict:
    """The GeoJSON mapping in ``path``, or an InvalidValueError naming --obstacles and the file."""
    try:
        with open(path, encoding="utf-8") as file:
            return json.load(file)
    except OSError as error:
        raise InvalidValueError(f"--obstacles {path!r}: cannot read it ({error.strerror or error})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InvalidValueError(f"--obstacles {path!r}: not a GeoJSON file ({error})") from None


def _answers(planner, start, goals, progress: bool) -> tuple[list, dict[int, str]]:
    """Each goal's route from ``start`` (None where there is none), and why there is none, by the goal's index:
    the error's own reason (a switchback that cannot be laid says so), not only the planner's hint."""
    if len(goals) == 1:  # one query: its search shows as a stage of the run, not as a batch of one
        try:
            return [planner.query(start, goals[0])], {}
        except NoPathError as error:
            return [None], {0: error.hint}
    answers = planner.query_many([(start, goal) for goal in goals], errors="return", progress=progress)
    failed = [answer for answer in answers if isinstance(answer, BaseException) and not isinstance(answer, NoPathError)]
    if failed:  # (not a missing path: the run's own error, as one query would raise it)
        raise failed[0]
    return _answered(answers)


def _answered(answers: list) -> tuple[list, dict[int, str]]:
    """Each goal's route (None where there is none) and why there is none, from query_many's answers."""
    reasons = {index: answer.hint for index, answer in enumerate(answers) if isinstance(answer, NoPathError)}
    return [None if index in reasons else answer for index, answer in enumerate(answers)], reasons


def _print_finished(args, name, planner, start, goals, seed, stop: Interrupted) -> None:
    """What an interrupted batch of goals had answered, printed as a whole run's would be, the goals not yet
    planned said as such; ``stop.kept`` says so for the command line's last line."""
    finished = set(stop.done)
    answers = [answer if index in finished else None for index, answer in enumerate(stop.results)]
    failed = [answer for answer in answers if isinstance(answer, BaseException) and not isinstance(answer, NoPathError)]
    if failed:  # a run's own error, as a whole run would raise it: nothing is printed, but it is said
        stop.kept = f"before that, {failed[0]}"  # type: ignore[attr-defined]  # said on the last line
        return
    results, reasons = _answered(answers)
    unplanned = frozenset(range(len(goals))) - finished
    _print(args, name, planner, start, goals, results, seed, reasons, unplanned)
    figure = f"; --plot {args.plot!r} was not written" if args.plot else ""
    stop.kept = (  # type: ignore[attr-defined]  # said on the command line's last line
        f"{len(finished)} of {len(goals)} goals were planned before it, and are printed above; "
        f"{len(unplanned)} not planned{figure}"
    )


def _certificates(found: list) -> tuple[dict[int, tuple[object, float]], KeyboardInterrupt | None]:
    """Each route's certificate (--certify) and the seconds it took, by ``id`` of its result, found before
    anything is printed so that the JSON holds them; and the Ctrl-C (or SIGTERM) that stopped them, if one did:
    the routes are kept, printed with the bounds found so far, and run() raises it after the files."""
    certificates: dict[int, tuple[object, float]] = {}
    try:
        for result in found:
            began = time.perf_counter()
            certificate = result.certificate
            certificates[id(result)] = (certificate, time.perf_counter() - began)
    except KeyboardInterrupt as stop:
        return certificates, stop
    return certificates, None


def _print(args, name, planner, start, goals, results, seed, reasons, unplanned=frozenset(), certificates=None) -> None:
    """The results, as one JSON object or as summaries: every route found, and every goal not reached (or,
    ``unplanned``, not planned: the run was interrupted). With ``certificates`` (--certify: by ``id`` of a
    result, its certificate and seconds), each route's under ``"certificate"`` (null, and ``"interrupted":
    true``, where a Ctrl-C stopped them first), or its ``lower bound`` line."""
    found = [r for r in results if r is not None]
    uncertified = certificates is not None and any(id(r) not in certificates for r in found)
    if args.json:
        where = _coordinates(planner.surface)
        if len(results) == 1:
            record = (
                {"problem": name, **where, **_route(planner, start, goals[0], results[0], certificates)}
                if found
                else {
                    "problem": name,
                    **where,
                    **_route(planner, start, goals[0], None),
                    "no_path": True,
                    "reason": reasons[0],
                    "seed": seed,
                }
            )
            if uncertified:
                record["interrupted"] = True
        else:
            record = {
                "problem": name,
                "seed": seed,
                **where,
                "planner": {**planner.options.as_dict(), "timings": planner.timings},
                "routes": [
                    _route(planner, start, g, r, certificates)
                    if r is not None
                    else {**_route(planner, start, g, None), "not_planned": "interrupted"}
                    if index in unplanned
                    else {**_route(planner, start, g, None), "no_path": True, "reason": reasons[index]}
                    for index, (r, g) in enumerate(zip(results, goals))
                ],
            }
            if unplanned or uncertified:
                record["interrupted"] = True
        json.dump(json_ready(record), sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
        return
    for index, (result, goal) in enumerate(zip(results, goals)):
        if index in unplanned:
            print(f"goal {tuple(map(float, goal))} not planned: interrupted")
        elif result is None:
            if len(results) > 1:
                print(f"no path to goal {tuple(map(float, goal))}: {reasons[index]}")
        else:
            certified = None if certificates is None else certificates.get(id(result), (None, 0.0))
            print(_summary(result, name, args.plot if len(results) == 1 else None, certified))
    if len(results) > 1:
        print(
            f"{len(found)} of {len(results)} goals reached on one planner (built in "
            f"{planner.timings['total']:.3f} s)"
            + (
                f"; {len(unplanned)} not planned (interrupted)"
                if unplanned
                else f"; figure {args.plot}"
                if args.plot and found
                else ""
            )
        )


def _coordinates(surface) -> dict:
    """What the JSON's plane coordinates are in: ``crs``, the CRS of start, goal, vertices and bounds (a projected
    raster's own, a geographic raster's local projection; None without a CRS), and ``length_unit`` (None: unitless)."""
    frame = getattr(surface, "frame", None)
    plane_crs = getattr(frame, "plane_crs", None)
    crs = (
        plane_crs.name
        if getattr(frame, "geographic", False) and plane_crs is not None
        else getattr(frame, "crs_name", None)
    )
    return {"crs": crs, "length_unit": length_unit(surface)}


def _route(planner, start, goal, result, certificates=None) -> dict:
    """One route's JSON: a result's to_dict, or (``result`` None) its start and goal, in one coordinate system
    per key: the plane's under ``start``/``goal``; on a geographic raster, longitude (-180..180) and latitude
    under ``lonlat`` (as ``to_dict`` writes them) and the start and goal as typed under ``given``. A result's
    certificate, where ``certificates`` holds it (--certify), is under ``certificate``."""
    frame = getattr(planner.surface, "frame", None)
    geographic = getattr(frame, "geographic", False)
    typed = {"start": [float(c) for c in start], "goal": [float(c) for c in goal]}
    if result is not None:
        record = result.to_dict()
        if certificates is not None:  # --certify: null where a Ctrl-C stopped the certificates first
            certificate, seconds = certificates.get(id(result), (None, None))
            record["certificate"] = None if certificate is None else {**certificate.to_dict(), "time_s": seconds}
    elif geographic:
        assert frame is not None  # a geographic surface has its frame
        plane = {key: [float(c) for c in frame.to_plane(*value)] for key, value in typed.items()}
        lonlat = {key: [float(wrap_longitude(lon)), lat] for key, (lon, lat) in typed.items()}
        record = {**plane, "lonlat": {"crs": frame.crs_name, **lonlat}}
    else:
        record = dict(typed)
    if geographic:
        record["given"] = typed
    return record


def _plot(results, path: str) -> None:
    from matplotlib.figure import Figure

    found = [r for r in results if r is not None]
    if not found:
        return
    if len(results) == 1:
        raster = hasattr(found[0].surface, "elevation")  # a map and a profile, one above the other
        fig, _ = found[0].plot(fig=Figure(figsize=(8, 9), layout="constrained") if raster else Figure(figsize=(12, 5)))
    else:
        from ..plotting import plot_routes

        fig = Figure(figsize=(7, 6))
        plot_routes(found, fig.add_subplot())
    shared.save_figure(fig, path)


def _summary(result, name: str, plot_path: str | None, certified: tuple[Any, float] | None = None) -> str:
    """A result's summary: what it planned on, its lengths, its method's own lines (its strategy's
    ``describe``), the slope limit, the certificate (--certify), the time."""
    from ..planner import describe

    options, diagnostics = result.options, result.diagnostics
    unit = length_unit(result.surface)  # m on a DEM (its CRS's unit), none on an analytic surface
    nodes, method_lines = describe(result, unit)
    lines = [f"{result.method} on {name}: {nodes}", _goal_line(result)]
    lines.append(f"  surface length  {shared.length_text(result.length, unit)}")
    lines.append(f"  graph cost      {shared.length_text(result.graph_cost, unit)}")
    lines.append(f"  plane length    {shared.length_text(result.plane_length, unit)}")
    lines.append(f"  vertices        {len(result.vertices)}")
    lines.extend(method_lines)
    if "steepest_climb" in diagnostics:
        uphill, downhill = options.get("max_uphill"), options.get("max_downhill")
        limits = ", ".join(
            f"{way} {limit:g}" for way, limit in (("up", uphill), ("down", downhill)) if limit is not None
        )
        binding = f" ({diagnostics['slope_limit']})" if "slope_limit" in diagnostics else ""
        lines.append(
            f"  slope limit     {limits} deg{binding}; steepest climb {diagnostics['steepest_climb']:.4f} deg, "
            f"descent {diagnostics['steepest_descent']:.4f} deg"
        )
    if certified is not None:  # --certify: (certificate, seconds), the certificate None where it was interrupted
        certificate, seconds = certified
        lines.append(_certificate_line(certificate, seconds, result.length, unit))
    lines.append(f"  time            {result.timings['total']:.3f} s")
    if plot_path:
        lines.append(f"  figure          {plot_path}")
    return "\n".join(lines)


def _certificate_line(certificate, seconds: float, length: float, unit: str | None) -> str:
    """The summary's ``lower bound`` line: the bound, how far below the route's length it is (what the route
    can be too long by, at most), what it stands on and leaves out, and its time."""
    if certificate is None:
        return "  lower bound     not found: interrupted"
    bound = certificate.lower_bound
    if bound is None:
        return f"  lower bound     none: {certificate.reason}"
    gap = (length - bound) / length if length > 0 else 0.0  # >= 0: the bound is held at the measured length
    left_out = f", leaving out {certificate.leaves_out}" if certificate.leaves_out else ""
    return (
        f"  lower bound     {shared.length_text(bound, unit)}: no path is shorter; this one is at most "
        f"{gap:.2e} relative too long (by {certificate.by}{left_out}; {seconds:.3f} s)"
    )


def _goal_line(result) -> str:
    """The summary's goal, as the user gave it: longitude and latitude on a geographic raster."""
    frame = getattr(result.surface, "frame", None)
    if frame is not None and frame.geographic:
        lon, lat = (float(v) for v in frame.from_plane(*result.goal))
        return f"  goal            ({lon:.6f}, {lat:.6f}) (longitude, latitude; planned in {frame.plane_crs.name})"
    crs = getattr(frame, "crs_name", None)
    return f"  goal            {shared.coordinates_text(result.goal)}" + (f" ({crs})" if crs else "")
