"""What ``plan`` and ``field`` share: the problem (scenario or surface), the method's options, and how they
become a Planner."""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import math
import os
import stat
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np

from .._files import same_file, write_atomically
from .._validation import choice, point_text
from ..errors import InvalidValueError, RMDijkstraError
from ..methods import (
    DEFAULT_GEODESIC_RESOLUTION,
    DEFAULT_RESOLUTION,
    DEFAULT_RTOL,
    DEFAULT_SAMPLES,
    DEFAULT_STENCIL,
    GRAPH_OPTIONS,
    GRAPHS,
    METHOD_REGISTRY,
    METHODS,
    draws_samples,
)
from ..metric import ADAPTIVE, ADAPTIVE_RTOL, DEFAULT_QUADRATURE, MAX_QUADRATURE
from ..roadmap.budget import DEFAULT_MEMORY_BUDGET
from ..roadmap.graphs import STENCILS
from ..roadmap.samples import SAMPLERS
from ..surfaces.expression import ExpressionSurface
from .commands import PROBLEM_VALUE_OPTIONS as VALUE_OPTIONS  # (the entry point reads them without this module)

if TYPE_CHECKING:
    from ..surfaces.protocol import Surface

__all__ = [
    "FLAGS",
    "VALUE_OPTIONS",
    "PLOT_FORMATS",
    "numbers",
    "quadrature_value",
    "add_problem",
    "add_method",
    "Problem",
    "problem",
    "planner_keywords",
    "check_method_flags",
    "check_plot_path",
    "check_output_path",
    "check_files",
    "dem_inputs",
    "save_figure",
    "coordinates_text",
    "length_text",
    "read_points",
    "Once",
]

#: The flag the user typed for each API parameter, so that messages name flags.
FLAGS = {
    "surface": "--surface",
    "bounds": "--bounds",
    "start": "--start",
    "goal": "--goal",
    "samples": "--samples",
    "rng": "--seed",
    "sampler": "--sampler",
    "method": "--method",
    "graph": "--graph",
    "quadrature": "--quadrature",
    "k": "--k",
    "radius": "--radius",
    "stencil": "--stencil",
    "resolution": "--resolution",
    "rtol": "--rtol",
    "cell_step": "--cell-step",
    "prune": "--no-prune",
    "memory_budget": "--memory-budget",
    "source": "--source",
    "targets": "--target",
    "point": "--target",
    "points": "",  # the command line has no flag for a roadmap's own points
    "band": "--band",
    "interpolation": "--interpolation",
    "path": "--dem",
    "obstacles": "--obstacles",
    "max_slope": "--max-slope",
    "max_uphill": "--max-uphill",
    "max_downhill": "--max-downhill",
    "fill_nodata": "--fill-nodata",
}


#: Figure formats for --plot: those the Agg canvas writes without outside tools (pgf needs LaTeX).
PLOT_FORMATS = ("eps", "jpeg", "jpg", "pdf", "png", "ps", "svg", "svgz", "tif", "tiff", "webp")

_MIB = 2**20


def numbers(count: int, names: str):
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


def quadrature_value(text: str) -> int | str:
    """An argparse type for --quadrature: an integer as an int, anything else as typed.

    The planner's validation then names --quadrature and the value for both a
    bad order and a word other than 'adaptive'.
    """
    try:
        return int(text)
    except ValueError:
        return text


def add_problem(parser: argparse.ArgumentParser, *, points: str) -> argparse._ArgumentGroup:
    """The problem: a scenario, or a surface with bounds; ``points`` names the flags of the query points."""
    from ..scenarios import SCENARIOS  # the scenarios import the planner: only a command's own parser needs them

    group = parser.add_argument_group(f"the problem (a scenario, or a surface with bounds; {points})")
    group.add_argument(
        "--scenario",
        metavar="NAME",
        action=Once,
        help=f"one of the paper's scenarios: {', '.join(SCENARIOS)}; the flags below override its values",
    )
    group.add_argument(
        "--surface",
        metavar="EXPR",
        action=Once,
        help="height z(x, y) as an expression in x and y, e.g. "
        "'6*exp(-((x-5)**2+(y-6)**2)/5)': numbers, + - * / **, pi, e and numpy functions "
        "(exp, log, sqrt, sin, cos, tanh, hypot, ...)",
    )
    group.add_argument(
        "--bounds",
        metavar="XMIN,XMAX,YMIN,YMAX",
        type=numbers(4, "XMIN,XMAX,YMIN,YMAX"),
        action=Once,
        help="the workspace rectangle, where samples are drawn (default for --dem: the raster's extent)",
    )
    group.add_argument(
        "--dem",
        metavar="FILE",
        action=Once,
        help="plan on an elevation raster: a GeoTIFF or anything rasterio reads (pip install "
        "'rmdijkstra[geo]'), or a .npz holding elevation with x,y or longitude,latitude; points are "
        "in the raster's CRS (lon,lat for a geographic one)",
    )
    group.add_argument("--band", type=int, metavar="N", action=Once, help="--dem: the band to read (from 1)")
    group.add_argument(
        "--interpolation",
        metavar="NAME",
        action=Once,
        help="--dem: cubic (default, a C2 bicubic spline) or linear (bilinear)",
    )
    group.add_argument(
        "--mask-below",
        type=float,
        metavar="Z",
        action=Once,
        help="--dem: cells below this height are no-data, impassable (the sea: --mask-below 0)",
    )
    group.add_argument(
        "--fill-nodata",
        action="store_true",
        help="--dem: fill holes in the data (no-data regions off the raster's edge) from their nearest "
        "valid cells instead of avoiding them",
    )
    return group


def add_method(parser: argparse.ArgumentParser, *, methods=METHODS, graph_default: str | None = None) -> None:
    """The method and its options; ``graph_default`` replaces the per-method graph defaults (the field's knn)."""
    group = parser.add_argument_group("the method")
    geodesic = any(METHOD_REGISTRY[name].own_lattices for name in methods)  # the geodesic's options are offered
    _add_method_choice(group, methods, graph_default, geodesic)
    _add_graph_options(group, geodesic)
    _add_run_limits(group)


def _add_method_choice(group, methods, graph_default: str | None, geodesic: bool) -> None:
    """The method, its graph and its samples: which method runs on which nodes."""
    listed = ", ".join(methods)
    summaries = "; ".join(f"{name}: {METHOD_REGISTRY[name].summary}" for name in methods)
    group.add_argument(
        "--method",
        default="rm-dijkstra",
        metavar="NAME",
        action=Once,
        help=f"{listed} (default rm-dijkstra). {summaries}"
        + (f" (to about {DEFAULT_RTOL:g} relative)" if geodesic else ""),
    )
    defaults = (
        f"default {graph_default}"
        if graph_default
        else "default: complete for rm-dijkstra, lattice for geodesic's global stage, knn otherwise"
    )
    group.add_argument(
        "--graph", metavar="NAME", action=Once, help=f"which pairs are joined: {', '.join(GRAPHS)} ({defaults})"
    )
    group.add_argument(
        "--sampler",
        metavar="NAME",
        action=Once,
        help=f"how samples are drawn: {', '.join(SAMPLERS)} (default uniform, the paper's)",
    )
    group.add_argument(
        "--samples",
        type=int,
        metavar="N",
        action=Once,
        help=f"random sample points (default: the scenario's, else {DEFAULT_SAMPLES})"
        + ("; 0 gives the straight segment" if not graph_default else ""),
    )
    group.add_argument(
        "--seed",
        type=int,
        metavar="S",
        action=Once,
        help="random seed (default: a fresh one, printed so the run can be repeated)",
    )
    group.add_argument(
        "--quadrature",
        type=quadrature_value,
        metavar="Q",
        action=Once,
        help=f"Gauss-Legendre nodes per edge for rm-dijkstra and rm-astar, 1 to {MAX_QUADRATURE} "
        f"(default {DEFAULT_QUADRATURE}, the paper's fixed order), or '{ADAPTIVE}': each edge "
        f"weighed to a relative tolerance of {ADAPTIVE_RTOL:g}, so that no edge steps over a thin "
        "wall (several times slower)",
    )


def _add_graph_options(group, geodesic: bool) -> None:
    """The graph's own options (knn's k, radius's radius, the lattice's stencil, resolution and cell step), and the
    geodesic's tolerance where it is offered."""
    group.add_argument(
        "--k",
        type=int,
        metavar="K",
        action=Once,
        help="--graph knn: neighbours per node (default: PRM*'s ceil(1.5 e ln N))",
    )
    group.add_argument(
        "--radius",
        type=float,
        metavar="R",
        action=Once,
        help="--graph radius: connection radius (default: PRM*'s 1.1 gamma* sqrt(ln N / N))",
    )
    group.add_argument(
        "--stencil",
        type=int,
        metavar="S",
        action=Once,
        help=f"--graph lattice: neighbourhood of {', '.join(map(str, STENCILS))} directions "
        f"(default {DEFAULT_STENCIL})",
    )
    group.add_argument(
        "--resolution",
        type=int,
        metavar="M",
        action=Once,
        help=f"--graph lattice: grid points per side (default {DEFAULT_RESOLUTION}; on --dem the "
        "lattice follows the raster's cells instead unless this is given, see --cell-step"
        + (
            "; for --method geodesic's first global stage, set by the terrain's scale of variation "
            f"(at least {DEFAULT_GEODESIC_RESOLUTION}) and refined where needed"
            if geodesic
            else ""
        )
        + "); replaces --samples",
    )
    group.add_argument(
        "--cell-step",
        type=int,
        metavar="K",
        action=Once,
        help="--graph lattice on --dem: nodes on the raster's cell centres, every K-th on each "
        "axis (default: the raster's own grid, every cell up to 257 x 257 of them, else the "
        "smallest K within that); replaces --resolution",
    )
    if geodesic:
        group.add_argument(
            "--rtol",
            type=float,
            metavar="TOL",
            action=Once,
            help=f"--method geodesic: relative accuracy of the length to aim for (default {DEFAULT_RTOL:g})",
        )


def _add_run_limits(group) -> None:
    """What the run may spend and show: pruning, the memory budget, the bars."""
    group.add_argument(
        "--no-prune",
        action="store_true",
        help="rm-dijkstra on --graph complete: weigh every edge of the complete graph instead of "
        "only those that can lie on a shortest path (same result, slower)",
    )
    group.add_argument(
        "--memory-budget",
        type=float,
        metavar="MIB",
        action=Once,
        help=f"most memory the run may take, in MiB (default {DEFAULT_MEMORY_BUDGET // _MIB}): "
        "checked before any sample is drawn",
    )
    group.add_argument(
        "--no-progress",
        action="store_true",
        help="no bars (otherwise a long stage, such as the k-NN query or the weighing of a "
        "million samples' edges, shows one on a terminal)",
    )


@dataclass(frozen=True)
class Problem:
    """The surface, bounds, sample count and a name, from the arguments."""

    surface: Surface
    bounds: tuple | None
    samples: int | None
    name: str
    start: tuple | None = None
    goal: tuple | None = None


def _draws_samples(args) -> bool:
    return draws_samples(args.method, args.graph)


def _dem_problem(args) -> Problem:
    """A raster's problem: its surface, and the raster's own extent unless --bounds (in its CRS) narrows it."""
    from ..surfaces.dem import read_dem

    if args.scenario is not None or args.surface is not None:
        raise InvalidValueError(f"give --dem or {'--scenario' if args.scenario is not None else '--surface'}, not both")
    if args.mask_below is not None and not math.isfinite(args.mask_below):
        raise InvalidValueError(f"--mask-below must be a finite height, got {args.mask_below}")
    mask = None if args.mask_below is None else (lambda z, below=args.mask_below: z < below)
    options: dict[str, object] = {"fill_nodata": bool(args.fill_nodata)}
    if args.interpolation is not None:
        options["interpolation"] = args.interpolation
    if mask is not None:
        options["mask"] = mask
    try:
        surface = read_dem(args.dem, band=args.band, **options)
    except InvalidValueError as error:
        if args.mask_below is None or "no-data everywhere" not in str(error):
            raise
        raise InvalidValueError(f"--mask-below {args.mask_below:g} masks every cell of {args.dem!r}: {error}") from None
    return Problem(surface, args.bounds, args.samples, Path(args.dem).name)


def problem(args) -> Problem:
    """The problem the arguments describe: a scenario (its values overridable) or a surface with bounds."""
    dem_only = [
        flag
        for flag, value in (
            ("--band", args.band),
            ("--interpolation", args.interpolation),
            ("--mask-below", args.mask_below),
        )
        if value is not None
    ]
    if args.fill_nodata:
        dem_only.append("--fill-nodata")
    if args.dem is not None:
        return _dem_problem(args)
    if dem_only:
        raise InvalidValueError(f"{dem_only[0]} applies only to --dem FILE")
    if args.scenario is not None:
        if args.surface is not None:
            raise InvalidValueError("give --scenario or --surface, not both")
        from ..scenarios import scenario

        chosen = scenario(args.scenario)
        samples = args.samples if args.samples is not None or not _draws_samples(args) else chosen.samples
        return Problem(
            chosen.surface,
            args.bounds if args.bounds is not None else chosen.bounds,
            samples,
            chosen.name,
            tuple(chosen.start),
            tuple(chosen.goal),
        )
    missing = [flag for flag, value in (("--surface", args.surface), ("--bounds", args.bounds)) if value is None]
    if missing:
        raise InvalidValueError(f"give --scenario NAME, or {' and '.join(missing)} (missing)")
    return Problem(ExpressionSurface(args.surface), args.bounds, args.samples, args.surface)


def check_method_flags(args) -> None:
    """Refuse options the chosen method does not use, and bad values, by their flags, before any work."""
    choice(args.method, "--method", getattr(args, "methods", METHODS))
    pruned = [name for name, info in METHOD_REGISTRY.items() if "prune" in info.options]
    complete = next(graph for graph, names in GRAPH_OPTIONS.items() if "prune" in names)
    if args.no_prune and (args.method not in pruned or args.graph not in (None, complete)):
        raise InvalidValueError(
            f"--no-prune applies only to --method {' or '.join(pruned)} on --graph {complete}, "
            f"not {args.method} on {args.graph or 'its default graph'}"
        )
    if args.seed is not None and args.seed < 0:
        raise InvalidValueError(f"--seed must be an integer >= 0, got {args.seed}")
    if args.memory_budget is not None and not (math.isfinite(args.memory_budget) and args.memory_budget > 0):
        raise InvalidValueError(f"--memory-budget must be a finite number of MiB > 0, got {args.memory_budget:g}")
    if not _draws_samples(args):
        why = (
            f"--method {args.method} lays its own lattices"
            if METHOD_REGISTRY[args.method].own_lattices
            else "--graph lattice"
        )
        for flag, value in (("--seed", args.seed), ("--sampler", args.sampler)):
            if value is not None:
                raise InvalidValueError(f"{flag} {value} is not used: {why} and draws no samples")


def planner_keywords(args, chosen: Problem) -> tuple[dict, int | None]:
    """The Planner's keyword arguments from the flags, and the seed used (drawn when none was given)."""
    seed = None
    if _draws_samples(args):
        # A SeedSequence drawn without a seed has an int's entropy (a sequence only when one is given).
        seed = args.seed if args.seed is not None else int(cast(int, np.random.SeedSequence().entropy) % 2**32)
    keywords = {
        "method": args.method,
        "graph": args.graph,
        "sampler": args.sampler,
        "bounds": chosen.bounds,
        "samples": chosen.samples,
        "rng": seed,
    }
    for option in ("quadrature", "k", "radius", "stencil", "resolution", "rtol", "cell_step"):
        if getattr(args, option, None) is not None:
            keywords[option] = getattr(args, option)
    if args.no_prune:
        keywords["prune"] = False
    if args.memory_budget is not None:
        keywords["memory_budget"] = args.memory_budget * _MIB
    if args.no_progress:
        keywords["progress"] = False
    return keywords, seed


def plot_format(path: str) -> str:
    """The file format for ``path``: its extension, or PNG where it has none."""
    suffix = Path(path).suffix.lower().lstrip(".")
    return suffix or "png"


def check_plot_path(path: str) -> None:
    """Refuse a --plot file that cannot be written, before any work is done."""
    if plot_format(path) not in PLOT_FORMATS and path.strip() and path != "-":
        raise InvalidValueError(f"--plot {path!r}: unknown figure format; use one of {', '.join(PLOT_FORMATS)}")
    check_output_path(path, "--plot", "plan.png")


def check_output_path(path: str, flag: str, example: str) -> None:
    """Refuse an output file (``flag`` names it) that cannot be written, before any work is done."""
    if path == "-":
        what = "a figure is" if flag == "--plot" else "it is"
        raise InvalidValueError(
            f"{flag} -: {what} not written to standard output (it holds the summary); "
            f"give a file name such as {example}"
        )
    if not path.strip():
        raise InvalidValueError(f"{flag} '': give a file name such as {example}")
    target = Path(path)
    if target.is_dir():
        raise InvalidValueError(f"{flag} {path!r} is a folder; give a file name such as {str(target / example)!r}")
    folder = target.parent
    if folder.exists() and not folder.is_dir():
        raise InvalidValueError(f"{flag} {path!r}: {str(folder)!r} is a file, not a folder")
    if not folder.is_dir():
        raise InvalidValueError(f"{flag} {path!r}: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise InvalidValueError(f"{flag} {path!r}: folder {str(folder)!r} is not writable")
    if target.is_file() and not os.access(target, os.W_OK):
        raise InvalidValueError(f"{flag} {path!r} is read-only; give another name, or make it writable")


def _standard_output_file():
    """The file standard output is redirected to (``> out.txt``), as an ``os.stat_result``; None for a terminal,
    a pipe or a stream without a file (a test's capture)."""
    try:
        status = os.fstat(sys.stdout.fileno())
    except (AttributeError, OSError, ValueError):  # io.UnsupportedOperation is both
        return None
    return status if stat.S_ISREG(status.st_mode) else None


#: An example file name for each output flag, for the messages that ask for one.
_EXAMPLE_NAMES = {"--plot": "plan.png", "--geojson": "route.geojson", "--gpx": "route.gpx", "--profile": "route.csv"}


def _example(flag: str, path: str) -> str:
    return _EXAMPLE_NAMES.get(flag, "output" + Path(path).suffix)


def dem_inputs(path: str | None) -> list[tuple]:
    """The files ``--dem path`` reads: the raster, and a .npy's JSON georeferencing file beside it (dem.json)."""
    if path is None:
        return []
    files: list[tuple] = [("--dem", path)]
    if Path(path).suffix.lower() == ".npy":
        files.append(("--dem", str(Path(path).with_suffix(".json")), "--dem's georeferencing file"))
    return files


def _is_device(path: str) -> bool:
    """Whether ``path`` exists and is not a regular file or folder (``/dev/null``, a named pipe)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def check_files(inputs, outputs) -> None:
    """Refuse, before any work, an output file that is an input, two outputs on one file, or one that cannot be
    written (:func:`check_output_path`): each message names both flags.

    Paths are compared as the operating system does (:func:`rmdijkstra._files.same_file`: hard and symbolic
    links, ``./x`` and ``x``), and with the file standard output is redirected to, which holds the summary.

    Parameters
    ----------
    inputs : iterable of (flag, path) or (flag, path, description)
        The files read, by the flag that names each (the description, such as "--dem's georeferencing
        file", for one the flag reads beside its own); a path of None is not given.
    outputs : iterable of (flag, path)
        The files written.
    """
    inputs = [
        (entry[0], entry[1], entry[2] if len(entry) > 2 else f"the file {entry[0]} reads")
        for entry in inputs
        if entry[1] is not None
    ]
    outputs = [(flag, path) for flag, path in outputs if path is not None]
    for flag, path in outputs:
        if path == "-" or not path.strip():  # no file at all: said as such, not compared
            check_output_path(path, flag, _example(flag, path))
    for index, (flag, path) in enumerate(outputs):
        for _, read_path, what in inputs:
            if same_file(path, read_path):
                also = "" if path == read_path else f" ({read_path!r})"
                raise InvalidValueError(
                    f"{flag} {path!r} is {what}{also}: writing it would destroy the input; "
                    f"give {flag} another file name"
                )
        for other_flag, other_path in outputs[index + 1 :]:
            if same_file(path, other_path) and not _is_device(path):  # /dev/null twice is harmless
                also = "" if path == other_path else f" and {other_path!r}"
                raise InvalidValueError(
                    f"{flag} and {other_flag} name one file, {path!r}{also}: one would overwrite "
                    "the other; give each its own file name"
                )
    for flag, path in outputs:
        check_output_path(path, flag, _example(flag, path))
    redirected = _standard_output_file()
    if redirected is not None:
        for flag, path in outputs:
            with contextlib.suppress(OSError):
                if os.path.samestat(os.stat(path), redirected):
                    raise InvalidValueError(
                        f"{flag} {path!r} is the file standard output is redirected to (the "
                        f"summary): one would overwrite the other; give {flag} another file name"
                    )


@contextlib.contextmanager
def about_the_figure(path: str):
    """Errors while drawing or writing the figure say so: the results were printed already."""
    try:
        yield
    except RMDijkstraError as error:
        message = str(error)
        if message.startswith("--plot"):
            raise
        raise type(error)(f"--plot {path!r}: the results are printed, but the figure failed: {message}") from None


def save_figure(fig, path: str) -> None:
    """Write ``fig`` to exactly the file named, in the format of its extension (PNG where it has none), whole or
    not at all: drawn in memory first, then moved into place, so that a failure leaves an earlier file as it was."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format=plot_format(path), dpi=120, bbox_inches="tight")
    write_atomically(path, buffer.getvalue(), name="--plot")


def coordinates_text(point) -> str:
    """A point as ``(500500, 5199500)``: every coordinate in full, never ``5.1995e+06`` (:func:`point_text`)."""
    return point_text(point)


def length_text(value: float, unit: str | None, digits: int = 10) -> str:
    """A length with ``digits`` decimals and its unit (``"122817.4316782271 m"``), bare where there is none."""
    return f"{float(value):.{digits}f}" + ("" if unit is None else f" {unit}")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_points(path: str, flag: str) -> tuple[np.ndarray, list[str]]:
    """Points from a CSV file of ``x,y`` rows, and for each where it came from (for messages).

    The first row is a header, and skipped, only when none of its cells is a
    number (``x,y``); blank lines are skipped. Anything else that is not two
    finite numbers separated by a comma is an error naming the line.

    Returns
    -------
    points : (m, 2) float
    places : list of m str
        ``"--goals 'goals.csv' line 3"`` for each point.
    """
    try:
        with open(path, newline="") as handle:
            lines = handle.read().splitlines()
    except OSError as error:
        raise InvalidValueError(f"{flag} {path!r}: cannot read it ({error.strerror or error})") from None
    except UnicodeDecodeError:
        raise InvalidValueError(f"{flag} {path!r}: not a text file of x,y rows") from None
    points: list[list[float]] = []
    places: list[str] = []
    for number, line in enumerate(lines, start=1):  # a loop over the file's lines, as reading it is
        if not line.strip():
            continue
        cells = [cell.strip() for cell in next(csv.reader([line]))]
        place = f"{flag} {path!r} line {number}"
        other_separator = len(cells) == 1 and any(separator in line for separator in (";", "\t", " "))
        if other_separator and any(character.isdigit() for character in line):
            raise InvalidValueError(f"{place}: separate x and y by a comma, got {line.strip()!r}")
        if not points and not places and not any(_is_number(cell) for cell in cells):
            places.append("header")  # a header such as x,y: skipped
            continue
        if len(cells) != 2 or not all(_is_number(cell) for cell in cells):
            raise InvalidValueError(f"{place}: expected two numbers x,y, got {line.strip()!r}")
        values = [float(cell) for cell in cells]
        if not all(math.isfinite(v) for v in values):
            raise InvalidValueError(f"{place}: expected two finite numbers x,y, got {line.strip()!r}")
        points.append(values)
        places.append(place)
    places = [place for place in places if place != "header"]
    if not points:
        raise InvalidValueError(f"{flag} {path!r} holds no points (expected rows x,y, a header row allowed)")
    return np.asarray(points, dtype=float), places


class Once(argparse.Action):
    """An option that takes one value and may be given once: a second one is an error, not a silent override."""

    def __call__(self, parser, namespace, values, option_string=None):
        """Keep ``values``, refusing a second one for the same option."""
        given: set[str] = getattr(namespace, "_given_once", set())
        if self.dest in given:
            parser.error(f"{option_string} was given twice; give it once")
        namespace._given_once = given | {self.dest}
        setattr(namespace, self.dest, values)
