"""``rmdijkstra plan``: plan one path, print a summary or JSON, optionally plot it."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from ..metric import DEFAULT_QUADRATURE
from .._validation import choice
from ..planner import DEFAULT_SAMPLES, GRAPHS, MAX_QUADRATURE, METHODS, plan
from ..samples import SAMPLERS
from ..scenarios import SCENARIOS, scenario
from ..surfaces.expression import ExpressionSurface

__all__ = ["add_parser", "run", "VALUE_OPTIONS"]

#: Options whose value may start with '-' (a negative number or expression).
VALUE_OPTIONS = {"--surface", "--bounds", "--start", "--goal", "--samples", "--seed", "--quadrature", "--k",
                 "--radius", "--stencil", "--resolution", "--rtol", "--memory-budget", "--plot"}

#: Figure formats for --plot: those the Agg canvas writes without outside tools (pgf needs LaTeX).
PLOT_FORMATS = ("eps", "jpeg", "jpg", "pdf", "png", "ps", "svg", "svgz", "tif", "tiff", "webp")


def _numbers(count: int, names: str):
    """An argparse type: ``count`` comma-separated numbers."""

    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            values = ()
        if len(values) != count:
            raise argparse.ArgumentTypeError(f"expected {names} ({count} numbers separated by commas), got {text!r}")
        return values

    return parse


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``plan`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "plan",
        help="plan a shortest path on a surface",
        description="Plan a shortest path on a surface, on one of the paper's scenarios or on a "
        "surface z(x, y) given as an expression.",
        epilog="Examples:\n"
        "  rmdijkstra plan --scenario one-peak --plot one-peak.png\n"
        "  rmdijkstra plan --scenario four-peaks --method astar --seed 3 --json\n"
        "  rmdijkstra plan --surface '6*exp(-((x-5)**2+(y-6)**2)/5)' --bounds -1,11,-1,11 "
        "--start -0.5,0 --goal 10,10\n"
        "Negative values may follow their option as typed (--start -0.5,2).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    problem = parser.add_argument_group("the problem (a scenario, or a surface with bounds, start and goal)")
    problem.add_argument(
        "--scenario", metavar="NAME", help=f"one of the paper's scenarios: {', '.join(SCENARIOS)}; "
        "--bounds, --start, --goal and --samples override its values"
    )
    problem.add_argument(
        "--surface", metavar="EXPR", help="height z(x, y) as an expression in x and y, e.g. "
        "'6*exp(-((x-5)**2+(y-6)**2)/5)': numbers, + - * / **, pi, e and numpy functions "
        "(exp, log, sqrt, sin, cos, tanh, hypot, ...)"
    )
    problem.add_argument("--bounds", metavar="XMIN,XMAX,YMIN,YMAX", type=_numbers(4, "XMIN,XMAX,YMIN,YMAX"),
                         help="the workspace rectangle, where samples are drawn")
    problem.add_argument("--start", metavar="X,Y", type=_numbers(2, "X,Y"), help="start point")
    problem.add_argument("--goal", metavar="X,Y", type=_numbers(2, "X,Y"), help="goal point")
    method = parser.add_argument_group("the method")
    method.add_argument("--method", default="rm-dijkstra", metavar="NAME",
                        help=f"{', '.join(METHODS)} (default rm-dijkstra): rm-dijkstra and rm-astar weigh edges by "
                        "their surface length (the paper's RM-Dijkstra; A* with the 3-D chord to the goal as "
                        "heuristic); dijkstra and astar are the paper's baselines, with 3-D chord weights; "
                        "geodesic is the truly shortest path, the smooth surface geodesic to about 1e-10")
    method.add_argument("--graph", metavar="NAME",
                        help=f"which pairs are joined: {', '.join(GRAPHS)} (default: complete for rm-dijkstra, "
                        "lattice for geodesic's global stage, knn otherwise)")
    method.add_argument("--sampler", metavar="NAME",
                        help=f"how samples are drawn: {', '.join(SAMPLERS)} (default uniform, the paper's)")
    method.add_argument("--samples", type=int, metavar="N",
                        help=f"random sample points, start and goal not counted (default: the scenario's, "
                        f"else {DEFAULT_SAMPLES}); 0 gives the straight segment")
    method.add_argument("--seed", type=int, metavar="S",
                        help="random seed (default: a fresh one, printed so the run can be repeated)")
    method.add_argument("--quadrature", type=int, metavar="Q",
                        help=f"Gauss-Legendre nodes per edge for rm-dijkstra, 1 to {MAX_QUADRATURE} "
                        f"(default {DEFAULT_QUADRATURE})")
    method.add_argument("--k", type=int, metavar="K",
                        help="--graph knn: neighbours per node (default: PRM*'s ceil(1.5 e ln N))")
    method.add_argument("--radius", type=float, metavar="R",
                        help="--graph radius: connection radius (default: PRM*'s 1.1 gamma* sqrt(ln N / N))")
    method.add_argument("--stencil", type=int, metavar="S",
                        help="--graph lattice: neighbourhood of 8, 16 or 32 directions (default 16)")
    method.add_argument("--resolution", type=int, metavar="M",
                        help="--graph lattice: grid points per side (default 33; 25 for the first global stage "
                        "of --method geodesic, which refines it where needed); replaces --samples")
    method.add_argument("--rtol", type=float, metavar="TOL",
                        help="--method geodesic: relative accuracy of the length to aim for (default 1e-10)")
    method.add_argument("--no-prune", action="store_true",
                        help="rm-dijkstra: weigh every edge of the complete graph instead of only those that "
                        "can lie on a shortest path (same result, slower)")
    method.add_argument("--memory-budget", type=float, metavar="MIB",
                        help="most memory the run may take, in MiB (default 2048): checked before any sample "
                        "is drawn, against the estimate for the complete graph, the pruned search or the "
                        "baselines' k-nearest graph")
    output = parser.add_argument_group("output")
    output.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    output.add_argument("--plot", metavar="FILE", help="write the paper's figure for this run; the format "
                        f"follows the extension ({', '.join(PLOT_FORMATS)}), PNG when there is none")
    return parser


def _problem(args):
    """Surface, bounds, start, goal, samples and a name from the arguments."""
    if args.scenario is not None:
        if args.surface is not None:
            raise ValueError("give --scenario or --surface, not both")
        chosen = scenario(args.scenario)
        return (
            chosen.surface,
            args.bounds if args.bounds is not None else chosen.bounds,
            args.start if args.start is not None else chosen.start,
            args.goal if args.goal is not None else chosen.goal,
            # The paper's count, unless a lattice's nodes replace the samples.
            args.samples if args.samples is not None or args.graph == "lattice" or args.method == "geodesic"
            else chosen.samples,
            chosen.name,
        )
    missing = [f"--{name}" for name in ("surface", "bounds", "start", "goal") if getattr(args, name) is None]
    if missing:
        raise ValueError(f"give --scenario NAME, or {', '.join(missing)} (missing)")
    return ExpressionSurface(args.surface), args.bounds, args.start, args.goal, args.samples, args.surface


def _check_options(args) -> None:
    """Refuse options the chosen method does not use, and bad values, by their flags."""
    choice(args.method, "--method", METHODS)
    if args.no_prune and (args.method != "rm-dijkstra" or args.graph not in (None, "complete")):
        raise ValueError(f"--no-prune applies only to --method rm-dijkstra on the complete graph, not "
                         f"{args.method} on {args.graph or 'its default graph'}")
    if args.method not in ("rm-dijkstra", "rm-astar") and args.quadrature is not None:
        raise ValueError(f"--quadrature {args.quadrature} applies only to --method rm-dijkstra and rm-astar, "
                         f"not {args.method}")
    if args.seed is not None and args.seed < 0:
        raise ValueError(f"--seed must be an integer >= 0, got {args.seed}")
    if args.memory_budget is not None and not (math.isfinite(args.memory_budget) and args.memory_budget > 0):
        raise ValueError(f"--memory-budget must be a finite number of MiB > 0, got {args.memory_budget:g}")
    if args.plot:
        _check_plot_path(args.plot)


def run(args) -> int:
    """Plan as the arguments say; print the result; return the exit status."""
    _check_options(args)
    surface, bounds, start, goal, samples, name = _problem(args)
    sampled = args.graph != "lattice" and args.method != "geodesic"  # else the nodes lie on a grid
    for flag, value in (("--seed", args.seed), ("--sampler", args.sampler)):
        if value is not None and not sampled:
            raise ValueError(f"{flag} {value} is not used: --graph lattice and --method geodesic draw no samples")
    seed = None
    if sampled:
        seed = args.seed if args.seed is not None else int(np.random.SeedSequence().entropy % 2**32)
    options = {"graph": args.graph, "sampler": args.sampler}
    for option in ("quadrature", "k", "radius", "stencil", "resolution", "rtol"):
        if getattr(args, option) is not None:
            options[option] = getattr(args, option)
    if args.no_prune:
        options["prune"] = False
    if args.memory_budget is not None:
        options["memory_budget"] = args.memory_budget * 2**20
    result = plan(surface, start, goal, method=args.method, samples=samples, rng=seed, bounds=bounds, **options)
    if args.plot:
        _plot(result, args.plot)
    if args.json:
        record = {"problem": name, **result.to_dict()}
        json.dump(record, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(_summary(result, name, args.plot))
    return 0


def _plot_format(path: str) -> str:
    """The file format for ``path``: its extension, or PNG where it has none."""
    suffix = Path(path).suffix.lower().lstrip(".")
    return suffix or "png"


def _check_plot_path(path: str) -> None:
    """Refuse a --plot file that cannot be written, before any work is done."""
    target = Path(path)
    if _plot_format(path) not in PLOT_FORMATS:
        raise ValueError(f"--plot {path!r}: unknown figure format; use one of {', '.join(PLOT_FORMATS)}")
    if target.is_dir():
        raise ValueError(f"--plot {path!r} is a folder; give a file name such as {str(target / 'plan.png')!r}")
    folder = target.parent
    if not folder.is_dir():
        raise ValueError(f"--plot {path!r}: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise ValueError(f"--plot {path!r}: folder {str(folder)!r} is not writable")


def _plot(result, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")  # the CLI writes files; it never needs a screen
    import matplotlib.pyplot as plt

    fig, _ = result.plot()
    try:
        # An explicit format, so that a name without an extension is written as given.
        fig.savefig(path, format=_plot_format(path), dpi=120, bbox_inches="tight")
    finally:
        plt.close(fig)


def _summary(result, name: str, plot_path: str | None) -> str:
    p = result.params
    if p.get("graph") == "lattice":
        lines = [f"{result.method} on {name}: {result.samples:,} lattice nodes"]
    else:
        seed = "" if result.seed is None else f" (seed {result.seed})"
        lines = [f"{result.method} on {name}: {result.samples:,} samples{seed}"]
    lines.append(f"  surface length  {result.length:.10f}")
    lines.append(f"  graph cost      {result.graph_cost:.10f}")
    lines.append(f"  plane length    {result.plane_length:.10f}")
    lines.append(f"  vertices        {len(result.vertices)}")
    graph = p.get("graph")
    weights = f"surface-length weights (Gauss-Legendre order {p['quadrature']})" if "quadrature" in p else "3-D chord weights"
    if graph == "complete" and p.get("prune"):
        lines.append(f"  graph           complete (pruned), {p['edges']:,} of {p['complete_edges']:,} edges weighed, {weights}")
    elif graph == "complete":
        lines.append(f"  graph           complete, {p['edges']:,} edges, {weights}")
    elif graph == "knn":
        lines.append(f"  graph           {p['k']}-nearest neighbours, {p['edges']:,} edges, {weights}")
    elif graph == "radius":
        lines.append(f"  graph           radius {p['radius']:.4g}, {p['edges']:,} edges, {weights}")
    elif graph == "lattice":
        lines.append(f"  graph           {p['resolution']} x {p['resolution']} lattice, {p['stencil']}-neighbour stencil, "
                     f"{p['edges']:,} edges, {weights}")
    if result.method == "geodesic":
        lines.append(f"  refined as      {p['refined_as']}, degree {p['degree']}, error estimate "
                     f"{result.error_estimate:.1e}, {len(p['corridors'])} corridor(s) tried")
    lines.append(f"  time            {result.timings['total']:.3f} s")
    if plot_path:
        lines.append(f"  figure          {plot_path}")
    return "\n".join(lines)
