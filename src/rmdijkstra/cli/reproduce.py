"""``rmdijkstra reproduce``: rerun the paper's Section IV and write tables and figures."""

from __future__ import annotations

import argparse

from ..reproduce import reproduce
from ..scenarios import SCENARIOS

__all__ = ["add_parser", "run", "VALUE_OPTIONS"]

VALUE_OPTIONS: set[str] = {"--seeds", "--jobs"}


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``reproduce`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "reproduce",
        help="rerun the paper's experiments: tables and figures",
        description="Rerun the paper's simulation section: RM-Dijkstra and its two baselines on the three "
        "scenarios over many seeds, against the true geodesic; convergence with the sample count; the "
        "paper's figures. Writes results.json, results.csv, summary.md and PNG figures.",
        epilog="Example: rmdijkstra reproduce --out results --jobs 2",
    )
    parser.add_argument("--seeds", type=int, metavar="S", help="seeds per method and scenario (default 20; 3 with --quick)")
    parser.add_argument("--out", default="results", metavar="DIR",
                        help="output folder (default results/); written in full or not at all")
    parser.add_argument("--scenario", action="append", metavar="NAME",
                        help=f"run only this scenario ({', '.join(SCENARIOS)}); may be repeated")
    parser.add_argument("--quick", action="store_true",
                        help="small sample counts (100, 200, 400) and 3 seeds unless --seeds is given: seconds, "
                        "for CI and a first look")
    parser.add_argument("--jobs", type=int, default=1, metavar="N", help="worker processes (default 1)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def run(args) -> int:
    """Run the reproduction as the arguments say; print where the results are."""
    if args.seeds is not None and args.seeds < 1:
        raise ValueError(f"--seeds must be an integer >= 1, got {args.seeds}")
    if args.jobs < 1:
        raise ValueError(f"--jobs must be an integer >= 1, got {args.jobs}")
    document = reproduce(args.out, scenarios=args.scenario or SCENARIOS, seeds=args.seeds, quick=args.quick,
                         jobs=args.jobs, progress=not args.no_progress)
    config = document["config"]
    print(f"{len(document['runs'])} runs ({config['seeds']} seeds) written to {args.out}/: "
          "results.json, results.csv, summary.md and figures")
    for name, table in document["summary"]["paper"].items():
        cells = ", ".join(f"{method} {st['mean']:.4f} ({st['mean_relative_error']:+.2%})" for method, st in table.items())
        print(f"  {name}: geodesic {document['geodesic'][name]['length']:.6f}; mean {cells}")
    return 0
