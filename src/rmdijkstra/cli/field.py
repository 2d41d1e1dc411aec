"""``rmdijkstra field``: the distance field from one source or several over a roadmap; a plot and/or JSON."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from .._validation import count_word, parameter_names
from ..errors import InvalidValueError
from ..results.formats import length_unit, wrap_longitude
from . import options as shared
from .commands import HELP as COMMAND_HELP
from .interrupts import after_the_results

__all__ = ["add_parser", "run", "VALUE_OPTIONS", "HELP"]

VALUE_OPTIONS = shared.VALUE_OPTIONS
#: The command's line in ``rmdijkstra --help``.
HELP = COMMAND_HELP["field"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``field`` subcommand to ``subparsers``."""
    from ..planner import field_methods  # the strategies say which methods give fields: built only for `field`

    # The methods whose planner gives distance fields (Planner.distances: every graph method, A*'s by one
    # Dijkstra search; the geodesic refines single paths).
    field_method_names = field_methods()
    parser = subparsers.add_parser(
        "field",
        help=HELP,
        description="Distances from the nearest source to every roadmap node (one Dijkstra search), drawn as "
        "contours over the plane with the surface's contours, and/or printed as JSON. The default graph is "
        "k-nearest neighbours.",
        epilog="Examples:\n"
        "  rmdijkstra field --scenario one-peak --source 0,0 --plot field.png\n"
        "  rmdijkstra field --scenario three-peaks --source 0,0 --source 10,0 --samples 5000 --plot two.png\n"
        "  rmdijkstra field --scenario one-peak --source 0,0 --target 10,10 --target 5,5 --json",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    group = shared.add_problem(parser, points="--source")
    group.add_argument(
        "--source",
        metavar="X,Y",
        type=shared.numbers(2, "X,Y"),
        action="append",
        help="a source point (repeat for several: the nearest source wins; default: the scenario's start)",
    )
    group.add_argument(
        "--target",
        metavar="X,Y",
        type=shared.numbers(2, "X,Y"),
        action="append",
        help="a point whose distance is reported (repeatable)",
    )
    shared.add_method(parser, methods=field_method_names, graph_default="knn")
    output = parser.add_argument_group("output")
    output.add_argument("--json", action="store_true", help="print one JSON object: nodes, values, sources, targets")
    output.add_argument(
        "--plot",
        metavar="FILE",
        action=shared.Once,
        help="write the field's contours; the format follows the "
        f"extension ({', '.join(shared.PLOT_FORMATS)}), PNG when there is none",
    )
    parser.set_defaults(methods=field_method_names, rtol=None)
    return parser


def run(args) -> int:
    """Compute the field as the arguments say; plot and/or print it; return the exit status."""
    from ..planner import Planner  # here: the parser and --help need no planner

    shared.check_method_flags(args)
    shared.check_files(shared.dem_inputs(args.dem), [("--plot", args.plot)])  # an output that is the input, first
    if args.plot is not None:
        shared.check_plot_path(args.plot)
    if args.graph is None:
        args.graph = "knn"  # a field needs stored edges; the complete graph's would be N^2
    with parameter_names(shared.FLAGS):
        chosen = shared.problem(args)
        sources = args.source or ([chosen.start] if chosen.start is not None else None)
        if sources is None:
            raise InvalidValueError("give --source X,Y (missing)")
        keywords, seed = shared.planner_keywords(args, chosen)
        planner = Planner(chosen.surface, **keywords)
        sources = np.asarray(sources, dtype=float)
        field = planner.distances(sources[0] if len(sources) == 1 else sources, targets=args.target)
    reached = np.isfinite(field.values)
    if args.json:
        record = {
            "problem": chosen.name,
            "method": field.method,
            "options": field.options,
            "seed": seed,
            "sources": field.source.tolist(),
            "nodes": field.nodes.tolist(),
            "values": [float(v) if np.isfinite(v) else None for v in field.values],
            "reached": int(reached.sum()),
            "timings": {"planner": planner.timings, "field": field.timings},
        }
        if field.targets is not None:
            # Each target as the user typed it (a geographic raster's lon/lat); field.targets holds the plane's.
            record["targets"] = [
                {"point": [float(c) for c in p], "distance": float(v) if np.isfinite(v) else None}
                for p, v in zip(args.target, _target_values(field))
            ]
        lonlat = _lonlat_record(chosen.surface, field)
        if lonlat is not None:
            record["lonlat"] = lonlat
        json.dump(record, sys.stdout)
        sys.stdout.write("\n")
    else:
        seeded = "" if seed is None else f" (seed {seed})"
        unit = length_unit(chosen.surface)  # m on a DEM (its CRS's unit), none on an analytic surface
        farthest = float(field.values[reached].max()) if reached.any() else 0.0
        lines = [
            f"distance field on {chosen.name}: {count_word(len(field.nodes), 'node')}{seeded}, "
            f"{count_word(len(field.source), 'source')}, {field.method} on graph {field.options['graph']}",
            f"  reached         {int(reached.sum()):,} of {len(field.nodes):,} nodes",
            f"  farthest        {shared.length_text(farthest, unit)}",
        ]
        if field.targets is not None:
            for point, value in zip(args.target, _target_values(field)):  # as typed, like --source
                shown = shared.length_text(value, unit) if np.isfinite(value) else "unreachable"
                lines.append(f"  {'to ' + shared.coordinates_text(point):<16} {shown}")
        lines.append(f"  time            {planner.timings['total'] + field.timings['total']:.3f} s")
        if args.plot:
            lines.append(f"  figure          {args.plot}")
        print("\n".join(lines))
    if args.plot:  # after the results are out: a figure that cannot be written loses nothing
        from matplotlib.figure import Figure

        with after_the_results(f"the figure {args.plot!r}"), shared.about_the_figure(args.plot):
            fig = Figure(figsize=(7, 6))
            field.plot(fig.add_subplot())
            shared.save_figure(fig, args.plot)
    return 0


def _geographic_frame(surface):
    frame = getattr(surface, "frame", None)
    return frame if getattr(frame, "geographic", False) else None


def _as_given(surface, points: np.ndarray) -> np.ndarray:
    """Plane points (m, 2) in lon/lat on a geographic raster (longitude -180..180), else as they are."""
    frame = _geographic_frame(surface)
    if frame is None or len(points) == 0:
        return points
    lon, lat = frame.from_plane(points[:, 0], points[:, 1])
    return np.column_stack([wrap_longitude(lon), lat])  # -180..180, as plan --json and every file write them


def _lonlat_record(surface, field) -> dict | None:
    """On a geographic raster, whose field lives in a local projection in metres: the sources, targets and nodes in
    its longitude (-180..180) and latitude, as ``plan --json``'s ``lonlat`` record holds its route's."""
    frame = _geographic_frame(surface)
    if frame is None:
        return None
    record = {
        "crs": frame.crs_name,
        "sources": _as_given(surface, np.atleast_2d(field.source)).tolist(),
        "nodes": _as_given(surface, field.nodes).tolist(),
    }
    if field.targets is not None:
        record["targets"] = _as_given(surface, np.atleast_2d(field.targets)).tolist()
    return record


def _target_values(field) -> np.ndarray:
    """The field's distances at its targets (a field with targets holds them)."""
    values = field.target_values
    assert values is not None  # set with field.targets, which the callers test
    return values
