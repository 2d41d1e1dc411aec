"""Every benchmark run on two source trees: are the lengths identical float for float, and the times side by side.

::

    python benchmarks/compare_lengths.py OLD_SRC NEW_SRC [--only NAME ...] [--quick] [--logs DIR]

Each benchmark script (``bench_*.py``, ``quadrature_order.py``, ``time_geodesic.py``, taken from
``NEW_SRC/../benchmarks`` where that exists, else from beside this file, or from ``--scripts``) runs
twice, once on each tree, back to back (the side that goes first alternates from one benchmark to the
next, so that a busy spell of the machine falls on both alike). The table has one row per benchmark:
how many lengths each side computed, how many are identical (``==`` on their ``repr``: float for
float), the first difference, and the wall time of each side's whole run. The first differences are
printed in full below the table. The exit status is 1 when any benchmark's lengths differ or a side
failed, 0 otherwise.

How "every length" is caught without editing the benchmarks: each side runs from a staging folder,
``side/benchmarks/`` (a copy of the scripts, so that a script's ``Path(__file__).parent`` is the
staging folder) beside ``side/tests`` (a link to the scripts' tree's tests, for
``exact_geodesics.py``) and ``side/src/``, which holds a link to each entry of the tree's ``src``
and a link named ``sitecustomize.py`` to this file. Python imports ``sitecustomize`` at the start
of every process whose path has it (``PYTHONPATH=side/src``, inherited by child processes, and what
``bench_planner.py`` sets for its own child from ``HERE.parent / "src"``); with
:data:`LOG_VARIABLE` set it adds an import hook that, once ``rmdijkstra`` (and ``rmdijkstra.reproduce``)
has been imported, wraps the public API: :data:`FUNCTIONS` and :data:`METHODS`. Nothing else is
touched, and nothing at all without the variable.

A wrapped call is recorded only when no frame of the library is on the stack below it: the calls a
benchmark (a user) makes, not the library's own calls of its public functions (``plan()`` calling
``Planner.query``, ``Scenario.plan`` calling ``plan()``, a pool's or a Dask worker's queries made
by the library for ``query_many``), so both trees record the same calls however their insides are
cut. Each record is one line of JSON in a file per process: the call, the benchmark's line that
made it, and per result: ``repr`` of ``length`` and ``graph_cost`` and a SHA-256 of ``vertices``
(a result's other fields, timings and options, are not compared); for a distance field, digests of
``values`` and ``target_values``; for a raised error, its type and message; floats, ints and
arrays as such. Records of all of a side's processes are merged in the order they were written (the
benchmarks run their child processes one at a time).

Peers: a benchmark whose peer package is missing is skipped with a note (:data:`BENCHMARKS`);
``bench_limits.py`` runs without its raster table (scikit-image) instead.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.abc
import importlib.util
import json
import os
import sys
import threading
import time

#: Where a recording process writes (a folder); unset, the hook does nothing.
LOG_VARIABLE = "RMDIJKSTRA_COMPARE_LOG"
#: Public functions of ``rmdijkstra`` that are wrapped (by module), where the tree has them.
FUNCTIONS = {
    "rmdijkstra": ("plan", "plan_many", "surface_length", "polyline_length", "segment_lengths"),
    "rmdijkstra.reproduce": ("reproduce",),
}
#: Public classes (names in ``rmdijkstra``) and the methods of each that are wrapped.
METHODS = {
    "Planner": ("query", "query_many", "distances"),
    "Scenario": ("plan",),
    "DistanceField": ("__call__",),
}
#: Keys of a returned dict that are left out: times differ from run to run.
_TIMED_KEYS = ("time", "second")


# ---------------------------------------------------------------- the recorder (run as sitecustomize)


def _digest(array) -> str:
    """A SHA-256 of an array's values (as float64 where it is numeric), with its shape."""
    import numpy as np  # the library has loaded it by the time a result exists

    values = np.ascontiguousarray(array)
    if values.dtype.kind in "biuf":
        values = values.astype(np.float64)
    return f"sha256:{hashlib.sha256(values.tobytes()).hexdigest()[:16]} shape {values.shape}"


def _items(value, prefix: str = ""):
    """``(what, repr)`` pairs for the numbers in a public call's return value."""
    if value is None or isinstance(value, (bool, int, str)):
        yield prefix or "value", repr(value)
    elif hasattr(value, "length") and hasattr(value, "vertices"):  # a PlanResult
        yield f"{prefix}length", repr(float(value.length))
        if hasattr(value, "graph_cost"):
            yield f"{prefix}graph_cost", repr(float(value.graph_cost))
        yield f"{prefix}vertices", _digest(value.vertices)
    elif hasattr(value, "values") and hasattr(value, "predecessors"):  # a DistanceField
        yield f"{prefix}values", _digest(value.values)
        if getattr(value, "target_values", None) is not None:
            yield f"{prefix}target_values", _digest(value.target_values)
    elif isinstance(value, (list, tuple)):
        for item in value:
            yield from _items(item, prefix)
    elif isinstance(value, dict):
        for key in sorted(value, key=str):
            if not any(word in str(key) for word in _TIMED_KEYS):
                yield from _items(value[key], f"{prefix}{key}.")
    elif hasattr(value, "shape") and hasattr(value, "dtype"):
        if value.shape == ():
            yield prefix or "value", repr(float(value)) if value.dtype.kind == "f" else repr(value.item())
        else:
            yield prefix or "array", _digest(value)
    elif isinstance(value, float):
        yield prefix or "value", repr(value)
    else:
        yield prefix or "value", type(value).__name__


class _Recorder:
    """Writes the records of one process to its own file in ``folder``."""

    def __init__(self, folder: str) -> None:
        self.folder = folder
        self.library: tuple[str, ...] = ()
        self.lock = threading.Lock()
        self.file = None
        self.pid = None
        self.count = 0

    def from_user(self, frame) -> bool:
        """Whether no frame of the library is on the stack from ``frame`` down."""
        while frame is not None:
            if frame.f_code.co_filename.startswith(self.library):
                return False
            frame = frame.f_back
        return True

    def write(self, call: str, site: str, items) -> None:
        """Append one JSON line per item (a forked child opens a file of its own)."""
        with self.lock:
            if self.pid != os.getpid():
                self.pid = os.getpid()
                name = os.path.join(self.folder, f"{self.pid}-{time.time_ns()}.jsonl")
                self.file = open(name, "a", encoding="utf-8")  # kept open for the process's life
            for what, value in items:
                self.count += 1
                line = {
                    "t": time.time_ns(),
                    "seq": self.count,
                    "call": call,
                    "site": site,
                    "what": what,
                    "value": value,
                }
                self.file.write(json.dumps(line) + "\n")
            self.file.flush()

    def wrap(self, name: str, function):
        """``function``, recording its results (or its error) when a user calls it."""

        @functools.wraps(function)
        def recorded(*args, **kwargs):
            caller = sys._getframe(1)
            if not self.from_user(caller):
                return function(*args, **kwargs)
            site = f"{os.path.basename(caller.f_code.co_filename)}:{caller.f_lineno}"
            try:
                result = function(*args, **kwargs)
            except Exception as error:
                self.write(name, site, [("error", f"{type(error).__name__}: {error}")])
                raise
            self.write(name, site, list(_items(result)))
            return result

        recorded.__wrapped_by_compare__ = True
        return recorded

    def install(self, module) -> None:
        """Wrap the public names of a freshly imported ``rmdijkstra`` module, wherever they are bound."""
        package = sys.modules["rmdijkstra"]
        root = os.path.dirname(package.__file__)
        self.library = (root + os.sep, os.path.realpath(root) + os.sep)
        loaded = [
            m
            for n, m in list(sys.modules.items())
            if (n == "rmdijkstra" or n.startswith("rmdijkstra.")) and m is not None
        ]
        for name in FUNCTIONS.get(module.__name__, ()):
            original = getattr(module, name, None)
            if original is None or getattr(original, "__wrapped_by_compare__", False):
                continue
            wrapper = self.wrap(name, original)
            for other in loaded:  # ``from rmdijkstra.metric import polyline_length`` finds it too
                if other.__dict__.get(name) is original:
                    setattr(other, name, wrapper)
        if module.__name__ == "rmdijkstra":
            for class_name, methods in METHODS.items():
                cls = getattr(module, class_name, None)
                for method in methods if cls is not None else ():
                    original = cls.__dict__.get(method)
                    if original is not None and not getattr(original, "__wrapped_by_compare__", False):
                        setattr(cls, method, self.wrap(f"{class_name}.{method}", original))


class _PatchOnImport(importlib.abc.MetaPathFinder):
    """An import hook: runs ``rmdijkstra``'s modules of :data:`FUNCTIONS` as usual, then wraps them."""

    def __init__(self, recorder: _Recorder) -> None:
        self.recorder = recorder
        self.busy: set[str] = set()

    def find_spec(self, name, path=None, target=None):
        if name not in FUNCTIONS or name in self.busy:
            return None
        self.busy.add(name)
        try:
            spec = importlib.util.find_spec(name)  # the other finders' answer
        finally:
            self.busy.discard(name)
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        run = spec.loader.exec_module

        def exec_module(module):
            run(module)
            self.recorder.install(module)

        spec.loader.exec_module = exec_module
        return spec


def _arm() -> None:
    """Install the hook when :data:`LOG_VARIABLE` names a folder."""
    folder = os.environ.get(LOG_VARIABLE)
    if folder:
        sys.meta_path.insert(0, _PatchOnImport(_Recorder(folder)))


if __name__ == "sitecustomize":
    _arm()


# ---------------------------------------------------------------- the benchmarks and their options


class Benchmark:
    """How to run one benchmark script: its arguments in full and quick, and the peers it needs."""

    def __init__(self, full=(), quick=(), peers=(), without=None, git=False, note="") -> None:
        self.full, self.quick, self.peers = tuple(full), tuple(quick), tuple(peers)
        self.without = without  # (full, quick) arguments when a peer is missing, or None: skip it
        self.git = git  # runs git from its own folder (a worktree of a baseline commit)
        self.note = note


#: The benchmarks, in the order they run. ``--quick`` uses each script's own small options.
BENCHMARKS = {
    "bench_batch": Benchmark(
        quick=("batch",), peers=("dask", "distributed"), note="quick: the batch table only (no 10^5 / 10^6 k-NN rows)"
    ),
    "bench_dem": Benchmark(
        quick=("--rasters", "topobathy,topobathy-land", "--timeout", "30"),
        peers=("potpourri3d", "pygeodesic"),
        note="quick: the two topobathy rasters",
    ),
    "bench_geodesic": Benchmark(
        quick=("--quick", "--scenarios", "one-peak", "--cases", "sin|plane", "--timeout", "20"),
        peers=("potpourri3d", "pygeodesic"),
        note="quick: one-peak, the sine and plane cases",
    ),
    "bench_limits": Benchmark(
        full=("slopes,discs,raster,combined",),
        quick=("discs",),
        peers=("skimage",),
        without=(("slopes,discs,combined",), ("discs",)),
        note="quick: the disc table",
    ),
    "bench_planner": Benchmark(
        quick=("--queries", "10", "--repeat", "1", "--field-samples", "10000"),
        git=True,
        note="its own baseline (8b88801) runs from a git worktree on each side",
    ),
    "bench_rm_dijkstra": Benchmark(
        quick=("--sizes", "500", "--naive-max", "0"), note="quick: n = 500, without the naive Python transcription"
    ),
    "bench_steep": Benchmark(
        quick=("--amplitudes", "5", "--frequencies", "2", "--angles", "0,0.3", "--timeout", "60"),
        note="quick: 2 surfaces",
    ),
    "bench_threads": Benchmark(
        quick=("--quick", "--cases", "three-peaks|jacksboro"),
        note="starts one busy process per core for its busy phase",
    ),
    "quadrature_order": Benchmark(quick=("--seeds", "2", "--orders", "4,8"), note="quick: 2 seeds, q = 4, 8"),
    "time_geodesic": Benchmark(
        quick=(
            "--repeat",
            "2",
        )
    ),
}
#: Scripts in the benchmarks folder that are run besides ``bench_*.py``.
OTHER_SCRIPTS = ("quadrature_order", "time_geodesic")
#: How much of a failed side's standard error the report shows.
_ERROR_TAIL = 600


# ---------------------------------------------------------------- staging and running


def _stage(folder: str, src: str, scripts: str) -> str:
    """Lay out ``folder`` as a tree whose ``src`` is ``src`` (plus the recorder) and whose scripts are copies."""
    import shutil

    os.makedirs(os.path.join(folder, "src"))
    for entry in os.listdir(src):
        if entry != "sitecustomize.py":
            os.symlink(os.path.join(src, entry), os.path.join(folder, "src", entry))
    os.symlink(os.path.abspath(__file__), os.path.join(folder, "src", "sitecustomize.py"))
    os.makedirs(os.path.join(folder, "benchmarks"))
    for entry in os.listdir(scripts):
        if entry.endswith(".py"):
            shutil.copy2(os.path.join(scripts, entry), os.path.join(folder, "benchmarks", entry))
    tests = os.path.join(os.path.dirname(scripts), "tests")
    if os.path.isdir(tests):
        os.symlink(tests, os.path.join(folder, "tests"))
    return folder


def _git_dir(scripts: str) -> str | None:
    """The git directory of the scripts' checkout (for a benchmark that makes worktrees), or None."""
    import subprocess

    done = subprocess.run(
        ["git", "rev-parse", "--path-format=absolute", "--git-common-dir"],
        cwd=scripts,
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        return None
    return done.stdout.strip() or None


def _run(stage: str, name: str, arguments, log: str, timeout: float | None, git_dir: str | None) -> dict:
    """Run one benchmark script from a staging folder, recording into ``log``; its exit status and wall time."""
    import signal
    import subprocess

    os.makedirs(log)
    env = {**os.environ, "PYTHONPATH": os.path.join(stage, "src"), LOG_VARIABLE: log, "MPLBACKEND": "Agg"}
    if git_dir:
        env["GIT_DIR"] = git_dir
    command = [sys.executable, os.path.join(stage, "benchmarks", f"{name}.py"), *arguments]
    with open(f"{log}.out", "w") as out, open(f"{log}.err", "w") as err:
        began = time.perf_counter()
        child = subprocess.Popen(command, cwd=stage, env=env, stdout=out, stderr=err, start_new_session=True)
        try:
            status = child.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(child.pid, signal.SIGKILL)  # its own children too
            child.wait()
            status = "timeout"
        seconds = time.perf_counter() - began
    with open(f"{log}.err") as err:
        tail = err.read()[-_ERROR_TAIL:]
    return {"status": status, "seconds": seconds, "tail": tail, "records": _read(log)}


def _read(log: str) -> list[dict]:
    """All the records a side's processes wrote, in the order they were written."""
    records = []
    for entry in os.listdir(log):
        with open(os.path.join(log, entry), encoding="utf-8") as lines:
            records += [json.loads(line) for line in lines if line.strip()]
    return sorted(records, key=lambda record: (record["t"], record["seq"]))


def compare(old: list[dict], new: list[dict]) -> dict:
    """How many values each side recorded, how many are identical pairwise, and the first that is not."""
    pairs = list(zip(old, new))
    same = sum(a["value"] == b["value"] for a, b in pairs)
    first = next((i for i, (a, b) in enumerate(pairs) if a["value"] != b["value"] or a["what"] != b["what"]), None)
    if first is None and len(old) != len(new):
        first = len(pairs)
    return {"old": len(old), "new": len(new), "same": same, "first": first}


def _tally(old: list[dict], new: list[dict]) -> str:
    """Which values differ, by kind and by the benchmark's line, and each side's count of calls where they differ."""
    from collections import Counter

    differ = [(a, b) for a, b in zip(old, new) if a["value"] != b["value"]]
    kinds = Counter(a["what"] for a, _ in differ)
    sites = Counter(f"{a['call']} at {a['site']}" for a, _ in differ)
    text = f"  {len(differ)} of {min(len(old), len(new))} paired values differ"
    if differ:
        text += ": " + ", ".join(f"{what} {count}" for what, count in kinds.most_common())
        text += "\n  where: " + "; ".join(f"{site} ({count})" for site, count in sites.most_common())
    if len(old) != len(new):
        calls = {
            side: Counter(f"{r['call']} at {r['site']}" for r in records)
            for side, records in (("old", old), ("new", new))
        }
        unequal = sorted(
            site for site in set(calls["old"]) | set(calls["new"]) if calls["old"][site] != calls["new"][site]
        )
        text += "\n  values recorded, where the sides differ: " + "; ".join(
            f"{site}: old {calls['old'][site]}, new {calls['new'][site]}" for site in unequal
        )
    return text


def _describe(record: dict | None) -> str:
    return (
        "(none: this side recorded no more)"
        if record is None
        else f"{record['call']} at {record['site']}, {record['what']} = {record['value']}"
    )


# ---------------------------------------------------------------- the table


def _scripts(folder: str) -> list[str]:
    """The benchmark scripts in ``folder``, in :data:`BENCHMARKS`'s order, unknown ones last."""
    found = sorted(
        entry[:-3]
        for entry in os.listdir(folder)
        if entry.endswith(".py") and (entry.startswith("bench_") or entry[:-3] in OTHER_SCRIPTS)
    )
    return [name for name in BENCHMARKS if name in found] + [name for name in found if name not in BENCHMARKS]


def _arguments(name: str, quick: bool) -> tuple[tuple[str, ...] | None, str]:
    """The arguments to run ``name`` with (None: skip it) and a note."""
    bench = BENCHMARKS.get(name, Benchmark(note="not in BENCHMARKS: run without arguments"))
    missing = [peer for peer in bench.peers if importlib.util.find_spec(peer) is None]
    note = bench.note if quick or not bench.note.startswith("quick") else ""
    if missing:
        if bench.without is None:
            return None, f"skipped: {', '.join(missing)} not installed"
        note = f"{', '.join(missing)} not installed: without the tables that need it; {note}"
        return bench.without[1 if quick else 0], note
    return (bench.quick if quick else bench.full), note


def _cell(result: dict) -> str:
    return f"{result['seconds']:.1f}" + ("" if result["status"] == 0 else f" (exit {result['status']})")


def main(argv=None) -> int:
    """Run the benchmarks on both trees and print the table; 1 if any length differs or a side failed."""
    import argparse
    import tempfile

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", metavar="OLD_SRC", help="the old tree's src folder")
    parser.add_argument("new", metavar="NEW_SRC", help="the new tree's src folder")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="these benchmarks only, in this order")
    parser.add_argument("--quick", action="store_true", help="each benchmark's own small options")
    parser.add_argument("--scripts", default=None, help="the benchmark scripts' folder (default NEW_SRC/../benchmarks)")
    parser.add_argument("--timeout", type=float, default=None, help="seconds before one side's run is stopped")
    parser.add_argument("--logs", default=None, help="keep each run's output and records in this new folder")
    args = parser.parse_args(argv)
    old, new = (os.path.abspath(folder) for folder in (args.old, args.new))
    for folder in (old, new):
        if not os.path.isdir(os.path.join(folder, "rmdijkstra")):
            parser.error(f"{folder} holds no rmdijkstra package")
    scripts = args.scripts or os.path.join(os.path.dirname(new), "benchmarks")
    if not os.path.isdir(scripts):
        scripts = os.path.dirname(os.path.abspath(__file__))
    scripts = os.path.abspath(scripts)
    names = _scripts(scripts)
    if args.only:
        unknown = [name for name in args.only if name.removesuffix(".py") not in names]
        if unknown:
            parser.error(f"unknown benchmark {unknown[0]!r}; choose from {', '.join(names)}")
        names = list(dict.fromkeys(name.removesuffix(".py") for name in args.only))  # in the order given
    folder = args.logs or tempfile.mkdtemp(prefix="compare-lengths-")
    os.makedirs(folder, exist_ok=True)
    stages = {
        side: _stage(os.path.join(folder, "stage", side), src, scripts) for side, src in (("old", old), ("new", new))
    }
    git_dir = _git_dir(scripts)
    print(f"old: {old}\nnew: {new}\nscripts: {scripts}{'; --quick' if args.quick else ''}; logs: {folder}\n")
    print("| benchmark | values old / new | identical | first difference at | old s | new s | new / old | note |")
    print("|---|--:|--:|---|--:|--:|--:|---|")
    began, details, failed = time.perf_counter(), [], False
    for turn, name in enumerate(names):
        arguments, note = _arguments(name, args.quick)
        if arguments is None:
            print(f"| {name} | - | - | - | - | - | - | {note} |", flush=True)
            continue
        runs = {}
        for side in ("old", "new") if turn % 2 == 0 else ("new", "old"):
            print(f"  {name} {' '.join(arguments)} on {side} ...", file=sys.stderr, flush=True)
            runs[side] = _run(
                stages[side],
                name,
                arguments,
                os.path.join(folder, name, side),
                args.timeout,
                git_dir if BENCHMARKS.get(name, Benchmark()).git else None,
            )
        result = compare(runs["old"]["records"], runs["new"]["records"])
        first = result["first"]
        where = "-" if first is None else f"#{first + 1}"
        if first is not None:
            pick = [runs[side]["records"][first] if first < len(runs[side]["records"]) else None for side in runs]
            details.append(
                f"{name}: value #{first + 1}\n  old: {_describe(pick[list(runs).index('old')])}\n"
                f"  new: {_describe(pick[list(runs).index('new')])}\n"
                + _tally(runs["old"]["records"], runs["new"]["records"])
            )
        for side in ("old", "new"):
            if runs[side]["status"] != 0:
                details.append(
                    f"{name} on {side}: exit {runs[side]['status']}; its standard error ends\n" + runs[side]["tail"]
                )
        failed |= first is not None or any(run["status"] != 0 for run in runs.values())
        ratio = runs["new"]["seconds"] / runs["old"]["seconds"]
        options = f"`{' '.join(arguments)}`; " if arguments else ""
        print(
            f"| {name} | {result['old']} / {result['new']} | {result['same']} | {where} | {_cell(runs['old'])} "
            f"| {_cell(runs['new'])} | {ratio:.2f} | {options}{note} |",
            flush=True,
        )
    print(f"\nTotal wall time {time.perf_counter() - began:.0f} s.")
    for line in details:
        print("\n" + line)
    if not args.logs:
        import shutil

        shutil.rmtree(folder, ignore_errors=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
