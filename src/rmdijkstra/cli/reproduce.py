"""``rmdijkstra reproduce``: rerun the paper's Section IV and write tables and figures."""

from __future__ import annotations

import argparse

from .._validation import parameter_names
from ..errors import Terminated
from .commands import HELP as COMMAND_HELP
from .commands import REPRODUCE_VALUE_OPTIONS
from .options import Once, quadrature_value

__all__ = ["add_parser", "run", "VALUE_OPTIONS", "FLAGS", "Terminated", "HELP"]

VALUE_OPTIONS: set[str] = REPRODUCE_VALUE_OPTIONS
#: The command's line in ``rmdijkstra --help``.
HELP = COMMAND_HELP["reproduce"]

#: The flag the user typed for each parameter of :func:`rmdijkstra.reproduce.reproduce`, so that messages name flags.
FLAGS = {
    "out": "--out",
    "seeds": "--seeds",
    "jobs": "--jobs",
    "scheduler": "--scheduler",
    "scenarios": "--scenario",
    "scenario": "--scenario",
    "quick": "--quick",
    "resume": "--resume",
    "quadrature": "--quadrature",
}


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``reproduce`` subcommand to ``subparsers``."""
    from ..paper.scenarios import SCENARIOS  # they import the planner: built for `reproduce` alone, not --help

    parser = subparsers.add_parser(
        "reproduce",
        help=HELP,
        description="Rerun the paper's simulation section: RM-Dijkstra and its two baselines on the three "
        "scenarios over many seeds, against the true geodesic; convergence with the sample count; the "
        "paper's figures. Writes results.json, results.csv, summary.md and PNG figures.",
        epilog="Examples: rmdijkstra reproduce --out results --jobs 2; "
        "rmdijkstra reproduce --out results --scheduler tcp://10.0.0.5:8786",
    )
    parser.add_argument(
        "--seeds", type=int, metavar="S", action=Once, help="seeds per method and scenario (default 20; 3 with --quick)"
    )
    parser.add_argument(
        "--out",
        default="results",
        metavar="DIR",
        action=Once,
        help="output folder (default results/), not the current folder or a parent of it; "
        "written in full or not at all",
    )
    parser.add_argument(
        "--scenario",
        action="append",
        metavar="NAME",
        help=f"run only this scenario ({', '.join(SCENARIOS)}); may be repeated",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="small sample counts (100, 200, 400) and 3 seeds unless --seeds is given: seconds, "
        "for CI and a first look",
    )
    parser.add_argument(
        "--jobs", type=int, default=1, metavar="N", action=Once, help="worker processes on this machine (default 1)"
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        action=Once,
        help="run on the Dask cluster whose scheduler is at ADDRESS (tcp://host:8786) instead; "
        'needs pip install "rmdijkstra[dask]"',
    )
    parser.add_argument(
        "--quadrature",
        type=quadrature_value,
        metavar="Q",
        action=Once,
        help="RM-Dijkstra's edge weights: a Gauss-Legendre order, or 'adaptive' (each edge to a "
        "tolerance; slower); default the paper's fixed order",
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="go on from the runs an interrupted reproduction into --out kept (in "
        ".OUT.checkpoint.json beside it); the other options must be the same",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def run(args) -> int:
    """Run the reproduction as the arguments say; print where the results are.

    Ctrl-C and SIGTERM (turned into an exception by the command line) leave the finished runs in the
    checkpoint, and the command line's one line says where and how to go on (``--resume``).
    """
    from ..paper.reproduce import reproduce  # here: the parser and --help need none of the experiments
    from ..paper.scenarios import SCENARIOS

    with parameter_names(FLAGS):
        document = reproduce(
            args.out,
            scenarios=args.scenario or SCENARIOS,
            seeds=args.seeds,
            quick=args.quick,
            jobs=args.jobs,
            scheduler=args.scheduler,
            progress=not args.no_progress,
            resume=args.resume,
            quadrature=args.quadrature,
        )
    config = document["config"]
    print(
        f"{len(document['runs'])} runs ({config['seeds']} seeds) written to {args.out}/: "
        "results.json, results.csv, summary.md and figures"
    )
    for name, table in document["summary"]["paper"].items():
        cells = ", ".join(
            f"{method} {st['mean']:.4f} ({st['mean_relative_error']:+.2%})" for method, st in table.items()
        )
        print(f"  {name}: geodesic {document['geodesic'][name]['length']:.6f}; mean {cells}")
    return 0
