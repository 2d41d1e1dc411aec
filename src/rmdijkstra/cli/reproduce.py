"""``rmdijkstra reproduce``: rerun the paper's Section IV and write tables and figures."""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading

from .._validation import parameter_names
from ..reproduce import reproduce
from ..scenarios import SCENARIOS
from .options import Once

__all__ = ["add_parser", "run", "VALUE_OPTIONS", "FLAGS", "Terminated"]

VALUE_OPTIONS: set[str] = {"--seeds", "--jobs", "--scheduler"}

#: The flag the user typed for each parameter of :func:`rmdijkstra.reproduce.reproduce`, so that messages name flags.
FLAGS = {"out": "--out", "seeds": "--seeds", "jobs": "--jobs", "scheduler": "--scheduler", "scenarios": "--scenario", "scenario": "--scenario"}


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``reproduce`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "reproduce",
        help="rerun the paper's experiments: tables and figures",
        description="Rerun the paper's simulation section: RM-Dijkstra and its two baselines on the three "
        "scenarios over many seeds, against the true geodesic; convergence with the sample count; the "
        "paper's figures. Writes results.json, results.csv, summary.md and PNG figures.",
        epilog="Examples: rmdijkstra reproduce --out results --jobs 2; "
        "rmdijkstra reproduce --out results --scheduler tcp://10.0.0.5:8786",
    )
    parser.add_argument("--seeds", type=int, metavar="S", action=Once, help="seeds per method and scenario (default 20; 3 with --quick)")
    parser.add_argument("--out", default="results", metavar="DIR", action=Once,
                        help="output folder (default results/), not the current folder or a parent of it; "
                        "written in full or not at all")
    parser.add_argument("--scenario", action="append", metavar="NAME",
                        help=f"run only this scenario ({', '.join(SCENARIOS)}); may be repeated")
    parser.add_argument("--quick", action="store_true",
                        help="small sample counts (100, 200, 400) and 3 seeds unless --seeds is given: seconds, "
                        "for CI and a first look")
    parser.add_argument("--jobs", type=int, default=1, metavar="N", action=Once,
                        help="worker processes on this machine (default 1)")
    parser.add_argument("--scheduler", metavar="ADDRESS", action=Once,
                        help="run on the Dask cluster whose scheduler is at ADDRESS (tcp://host:8786) instead; "
                        "needs pip install \"rmdijkstra[dask]\"")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


class Terminated(BaseException):
    """SIGTERM arrived during the run (a BaseException, like KeyboardInterrupt, so that nothing swallows it)."""


@contextlib.contextmanager
def _sigterm_raises():
    """Within the block, SIGTERM raises :class:`Terminated` in the main thread, so that the run's cleanup runs.

    Signal handlers belong to the whole process, so this is done only by the command line, only from the
    main thread (elsewhere the block runs unchanged), and the previous handler is restored afterwards.
    """
    received = {"sigterm": False}
    if not hasattr(signal, "SIGTERM") or threading.current_thread() is not threading.main_thread():
        yield received
        return

    def handler(signum, frame):
        if not received["sigterm"]:  # once: a second SIGTERM must not cut the cleanup short
            received["sigterm"] = True
            raise Terminated(signum)

    previous = signal.signal(signal.SIGTERM, handler)
    # A SIGTERM to the whole group ends the workers too, and the process pool's manager thread may fail on
    # their closed pipes, before or after the signal reaches this process: its traceback would follow the
    # one-line message. Threads' exceptions are held until the block ends, and dropped if it was terminated.
    held, previous_hook = [], threading.excepthook
    threading.excepthook = held.append
    try:
        yield received
    finally:
        # None: a handler not installed from Python, which cannot be reinstated; the default is the closest.
        signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
        threading.excepthook = previous_hook
        if not received["sigterm"]:
            for exception in held:
                previous_hook(exception)


def run(args) -> int:
    """Run the reproduction as the arguments say; print where the results are."""
    received = {"sigterm": False}
    try:
        with parameter_names(FLAGS), _sigterm_raises() as received:
            document = reproduce(args.out, scenarios=args.scenario or SCENARIOS, seeds=args.seeds,
                                 quick=args.quick, jobs=args.jobs, scheduler=args.scheduler,
                                 progress=not args.no_progress)
    except BaseException:
        # A SIGTERM to the whole group can end the workers first: the pool's failure may surface
        # before the signal's own exception. Either way the run was terminated.
        if not received["sigterm"]:
            raise
        print("rmdijkstra reproduce: terminated; no partial results were kept", file=sys.stderr)
        return 128 + signal.SIGTERM
    config = document["config"]
    print(f"{len(document['runs'])} runs ({config['seeds']} seeds) written to {args.out}/: "
          "results.json, results.csv, summary.md and figures")
    for name, table in document["summary"]["paper"].items():
        cells = ", ".join(f"{method} {st['mean']:.4f} ({st['mean_relative_error']:+.2%})" for method, st in table.items())
        print(f"  {name}: geodesic {document['geodesic'][name]['length']:.6f}; mean {cells}")
    return 0
