"""Reproduce the paper's simulation section (Section IV): many seeds, the true geodesic as yardstick.

Two experiments per scenario:

* **paper**: RM-Dijkstra and the two baselines at the paper's sample count,
  over S seeds; a seed gives every method the same samples.
* **convergence**: the relative error against the sample count (and time) for
  RM-Dijkstra on the complete and the k-NN graph and for the baselines.

The yardstick is ``method="geodesic"`` (within about 1e-12 of the true
geodesic length). :func:`reproduce` writes ``results.json``, ``results.csv``,
``summary.md`` and the figures into a temporary folder and moves it into
place only when everything is written. As the runs finish they are kept in a
checkpoint beside the output folder (``.results.checkpoint.json`` for
``results``), written atomically; an interrupted reproduction goes on from it
with ``resume=True`` (``--resume``), and it is removed once the results are in place.

Nothing here changes process-wide state: the figures are
:class:`matplotlib.figure.Figure` objects of their own (no pyplot, no backend
switch), and no signal handler is installed in the calling process (the
command line turns SIGTERM into an exception around the call, so that the
same cleanup runs).
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from .._held_warnings import held
from .._validation import _short, as_flag, as_positive_int, choice, shown, typed_setting
from ..batch import check_client, connect, run_batch
from ..costs import COST_AGREEMENT
from ..errors import Interrupted, InvalidTypeError, InvalidValueError, RMDijkstraWarning, warning_level
from ..methods import METHOD_REGISTRY
from ..metric import ADAPTIVE, as_quadrature
from ..results.plotting import plot_comparison, plot_convergence
from .scenarios import SCENARIOS, scenario

__all__ = [
    "PAPER_METHODS",
    "CONVERGENCE_SERIES",
    "Task",
    "tasks",
    "run_task",
    "summarise",
    "reproduce",
    "checkpoint_path",
]

#: The methods of the paper's comparison.
PAPER_METHODS = ("rm-dijkstra", "dijkstra", "astar")
#: The graph each is run on in the paper's comparison: RM-Dijkstra the complete graph, the baselines k-NN.
PAPER_GRAPHS = {"rm-dijkstra": "complete", "dijkstra": "knn", "astar": "knn"}
#: The paper's method, which the baselines are compared with.
PAPER_REFERENCE = "rm-dijkstra"

#: Convergence series: label -> (method, graph).
CONVERGENCE_SERIES = {
    "rm-dijkstra, complete": ("rm-dijkstra", "complete"),
    "rm-dijkstra, k-NN": ("rm-dijkstra", "knn"),
    "dijkstra, k-NN": ("dijkstra", "knn"),
    "astar, k-NN": ("astar", "knn"),
}

FULL_COUNTS = (100, 200, 500, 1000, 2000, 5000)
QUICK_COUNTS = (100, 200, 400)
QUICK_SEEDS = 3
DEFAULT_SEEDS = 20

#: Marks a folder written by :func:`reproduce`, which a later run may replace.
MARKER = ".rmdijkstra-reproduce"

_RUN_FIELDS = (
    "experiment",
    "scenario",
    "method",
    "graph",
    "seed",
    "samples",
    "length",
    "graph_cost",
    "relative_error",
    "cost_agrees",
    "time_s",
)

#: What a checkpoint holds, so that a later format is not misread.
CHECKPOINT_FORMAT = 1
#: A checkpoint is rewritten at most this often as runs finish (and always when the reproduction stops).
CHECKPOINT_SECONDS = 1.0


@dataclass(frozen=True)
class Task:
    """One planning run: which experiment, scenario, method, graph, seed and sample count, and for
    RM-Dijkstra the quadrature of its weights (None: the paper's fixed order)."""

    experiment: str
    scenario: str
    method: str
    graph: str
    seed: int
    samples: int
    quadrature: int | str | None = None


def tasks(scenarios, seeds: int, counts, quadrature: int | str | None = None) -> list[Task]:
    """Every run of both experiments, in a fixed order."""
    out = []
    for name in scenarios:
        samples = scenario(name).samples
        for seed in range(seeds):
            for method in PAPER_METHODS:
                out.append(
                    Task("paper", name, method, PAPER_GRAPHS[method], seed, samples, _weights(method, quadrature))
                )
        for method, graph in CONVERGENCE_SERIES.values():
            for count in counts:
                for seed in range(seeds):
                    out.append(Task("convergence", name, method, graph, seed, count, _weights(method, quadrature)))
    return out


def _weighs_by_quadrature(method: str) -> bool:
    """Whether ``method`` weighs its edges by quadrature of their surface length (its registry entry takes a
    ``quadrature``): then its graph cost estimates its path's length, and the two must agree."""
    return "quadrature" in METHOD_REGISTRY[method].options


def _weights(method: str, quadrature):
    """The quadrature a task of ``method`` is given: only a method that weighs edges by quadrature takes one."""
    return quadrature if _weighs_by_quadrature(method) else None


def _series_records(records: list[dict], name: str, method: str, graph: str) -> list[dict]:
    """The convergence experiment's records of one series (``method`` on ``graph``) on scenario ``name``."""
    return [
        r
        for r in records
        if r["experiment"] == "convergence" and r["scenario"] == name and r["method"] == method and r["graph"] == graph
    ]


def run_task(task: Task) -> dict:
    """Plan one task; a record of numbers (lengths, cost, seconds), whether the graph cost agrees with the
    measured length, and the warnings the run gave (as text: they are said again where the batch runs)."""
    keywords = {} if task.quadrature is None else {"quadrature": task.quadrature}
    # Held as data (this thread's only), not by catch_warnings, which would take every thread's warnings.
    with held() as caught:
        # No stage bars: the reproduction has its own bar, and a pool's workers share the terminal.
        result = scenario(task.scenario).plan(
            task.method, graph=task.graph, samples=task.samples, rng=task.seed, progress=False, **keywords
        )
    agrees = None
    if _weighs_by_quadrature(task.method):
        agrees = bool(abs(result.graph_cost - result.length) <= COST_AGREEMENT * result.length)
    # The planner's own word on a disagreement names a remedy this command does not take; it is said anew.
    mismatch = f"{task.method}: the path's graph cost"
    return {
        "experiment": task.experiment,
        "scenario": task.scenario,
        "method": task.method,
        "graph": task.graph,
        "seed": task.seed,
        "samples": task.samples,
        "length": result.length,
        "graph_cost": result.graph_cost,
        "cost_agrees": agrees,
        "time_s": result.timings["total"],
        "warnings": [w.message for w in caught if not w.message.startswith(mismatch)],
    }


def _run_one(_shared, task: Task) -> dict:
    return run_task(task)


def _run_all(todo: list[Task], jobs: int, progress: bool, scheduler=None, on_done=None) -> list[dict]:
    """Every task's record, in order: here, on ``jobs`` local processes, or on the Dask cluster ``scheduler``;
    ``on_done(index, ok, record)`` as each finishes."""
    return run_batch(
        _run_one,
        todo,
        client=scheduler,
        jobs=jobs,
        errors="raise",
        progress=progress,
        what="run",
        client_name="scheduler",
        on_done=on_done,
    )


def checkpoint_path(out: str | os.PathLike) -> Path:
    """Where a reproduction into ``out`` keeps its finished runs until its results are in place: beside it."""
    out = Path(os.fspath(out)).resolve()
    return out.with_name(f".{out.name}.checkpoint.json")


class _Checkpoint:
    """The finished runs of a reproduction, by task index, in a JSON file rewritten atomically as they come.

    Parameters
    ----------
    path : Path
    config : dict
        The options the runs depend on; a checkpoint made with others is refused.
    """

    def __init__(self, path: Path, config: dict) -> None:
        self.path, self.config = path, config
        self.runs: dict[int, dict] = {}
        self._written = 0.0

    def exists(self) -> bool:
        return self.path.exists()

    def count(self) -> int:
        """How many runs the file holds (0 where it cannot be read)."""
        try:
            return len(json.loads(self.path.read_text()).get("runs", []))
        except (OSError, ValueError, AttributeError):
            return 0

    def load(self, total: int) -> None:
        """The file's runs, or an InvalidValueError saying why they cannot be resumed (which options differ)."""
        flag = shown("resume")
        try:
            held = json.loads(self.path.read_text())
            config, runs = held["config"], {int(index): record for index, record in held["runs"]}
            made = held["format"], held["version"]
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as error:
            raise InvalidValueError(
                f"{flag}: the checkpoint {str(self.path)!r} cannot be read "
                f"({type(error).__name__}: {error}); delete it to start again"
            ) from None
        if made != (CHECKPOINT_FORMAT, __version__):
            raise InvalidValueError(
                f"{flag}: the checkpoint {str(self.path)!r} was written by rmdijkstra {made[1]}, "
                f"this is {__version__}: its runs may differ; delete it to start again"
            )
        differ = [
            f"{shown(name)} {_said(config.get(name))}, not {_said(value)}"
            for name, value in self.config.items()
            if config.get(name) != value
        ]
        if differ:
            raise InvalidValueError(
                f"{flag}: the checkpoint {str(self.path)!r} was made with other options: "
                f"{'; '.join(differ)}; give the same options to go on, or delete it to start "
                "again"
            )
        if any(not 0 <= index < total for index in runs):
            raise InvalidValueError(
                f"{flag}: the checkpoint {str(self.path)!r} holds runs this reproduction does "
                "not have; delete it to start again"
            )
        self.runs = runs

    def add(self, index: int, record: dict) -> None:
        self.runs[index] = record
        if time.monotonic() - self._written >= CHECKPOINT_SECONDS:
            self.write()

    def write(self) -> None:
        """All the finished runs, atomically: a temporary file beside it, then os.replace."""
        document = {
            "format": CHECKPOINT_FORMAT,
            "version": __version__,
            "config": self.config,
            "runs": sorted(self.runs.items()),
        }
        handle, temporary = tempfile.mkstemp(prefix=self.path.name + ".", suffix=".tmp", dir=self.path.parent)
        try:
            with os.fdopen(handle, "w") as file:
                json.dump(document, file)
                file.flush()
                os.fsync(file.fileno())
            os.replace(temporary, self.path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise
        self._written = time.monotonic()

    def remove(self) -> None:
        self.path.unlink(missing_ok=True)


def _said(value) -> str:
    """An option's value as a message shows it."""
    if isinstance(value, list):
        return ",".join(map(str, value))
    if isinstance(value, bool):
        return "on" if value else "off"
    return "the paper's" if value is None else str(value)


def summarise(records: list[dict], truths: dict) -> dict:
    """The statistics of the runs: per scenario and method, and the convergence medians.

    Parameters
    ----------
    records : list of dict
        Runs as :func:`run_task` returns them.
    truths : dict
        ``scenario -> {"length": ..., "error_estimate": ..., "time_s": ...}`` of the geodesic.

    Returns
    -------
    dict
        ``{"paper": {scenario: {method: stats}}, "convergence": {scenario: {label: [rows]}}}``.
    """
    summary: dict[str, dict] = {"paper": {}, "convergence": {}}
    for name in truths:
        true = truths[name]["length"]
        paper = scenario(name).paper_lengths
        runs = [r for r in records if r["experiment"] == "paper" and r["scenario"] == name]
        rm = {r["seed"]: r["length"] for r in runs if r["method"] == PAPER_REFERENCE}
        table = {}
        for method in PAPER_METHODS:
            mine = [r for r in runs if r["method"] == method]
            lengths = np.array([r["length"] for r in mine])
            longer = None
            if method != PAPER_REFERENCE:
                longer = float(np.mean([r["length"] > rm[r["seed"]] for r in mine]))
            table[method] = {
                "paper_length": paper[method],
                "runs": len(mine),
                "mean": float(lengths.mean()),
                "std": float(lengths.std(ddof=1)) if len(lengths) > 1 else 0.0,
                "median": float(np.median(lengths)),
                "min": float(lengths.min()),
                "max": float(lengths.max()),
                "mean_relative_error": float(np.mean(lengths / true - 1.0)),
                "paper_relative_error": paper[method] / true - 1.0,
                "mean_time_s": float(np.mean([r["time_s"] for r in mine])),
                "longer_than_rm_dijkstra": longer,
            }
        summary["paper"][name] = table
        series = {}
        for label, (method, graph) in CONVERGENCE_SERIES.items():
            rows = []
            mine = _series_records(records, name, method, graph)
            for count in sorted({r["samples"] for r in mine}):
                at = [r for r in mine if r["samples"] == count]
                errors = np.array([r["length"] / true - 1.0 for r in at])
                rows.append(
                    {
                        "samples": count,
                        "median_relative_error": float(np.median(errors)),
                        "q25": float(np.percentile(errors, 25)),
                        "q75": float(np.percentile(errors, 75)),
                        "median_time_s": float(np.median([r["time_s"] for r in at])),
                    }
                )
            series[label] = rows
        summary["convergence"][name] = series
    return summary


def _markdown(summary: dict, truths: dict, config: dict) -> str:
    """summary.md: the tables, in the paper's terms."""
    lines = [
        "# Reproduction of the paper's Section IV",
        "",
        f"{config['seeds']} seeds per method and scenario; the same samples for every method of a seed. "
        "Lengths are surface lengths of the returned paths, integrated independently of the search; "
        'relative errors are against the true geodesic length (`method="geodesic"`). '
        "RM-Dijkstra searches the complete graph; the baselines (3-D chord weights) a k-nearest-neighbour "
        "graph with PRM*'s k.",
        "",
    ]
    names = {"rm-dijkstra": "RM-Dijkstra", "dijkstra": "Dijkstra", "astar": "A*"}
    for name, table in summary["paper"].items():
        truth = truths[name]
        lines += [
            f"## {name}",
            "",
            f"True geodesic length {truth['length']:.10f} (geodesic method, error estimate "
            f"{truth['error_estimate']:.1e}, {truth['time_s']:.3f} s).",
            "",
            "| method | paper | mean | std | median | min | max | mean rel. error | paper's rel. error "
            "| mean time [s] | longer than RM-Dijkstra |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for method, st in table.items():
            longer = "—" if st["longer_than_rm_dijkstra"] is None else f"{st['longer_than_rm_dijkstra']:.0%}"
            lines.append(
                f"| {names[method]} | {st['paper_length']:.6f} | {st['mean']:.6f} | {st['std']:.6f} | "
                f"{st['median']:.6f} | {st['min']:.6f} | {st['max']:.6f} | {st['mean_relative_error']:.2%} | "
                f"{st['paper_relative_error']:.2%} | {st['mean_time_s']:.4f} | {longer} |"
            )
        lines += ["", "Convergence (median relative error, interquartile range; median time):", ""]
        series = summary["convergence"][name]
        counts = [row["samples"] for row in next(iter(series.values()))]
        lines.append("| samples | " + " | ".join(series) + " |")
        lines.append("|---:|" + "---:|" * len(series))
        for i, count in enumerate(counts):
            cells = [
                f"{rows[i]['median_relative_error']:.2%} ({rows[i]['q25']:.2%}–{rows[i]['q75']:.2%}; "
                f"{rows[i]['median_time_s']:.3f} s)"
                for rows in series.values()
            ]
            lines.append(f"| {count} | " + " | ".join(cells) + " |")
        lines += ["", f"![{name}]({name}.png)", "", f"![{name} convergence]({name}-convergence.png)", ""]
    return "\n".join(lines) + "\n"


#: Figure sizes in pixels (inches x dpi), fixed so the files are predictable.
FIGURE_DPI = 100
COMPARISON_INCHES = (13, 11)
CONVERGENCE_INCHES = (12, 4.8)


def _figures(folder: Path, records: list, summary: dict, truths: dict, first_seed: int) -> None:
    # Figures of their own, not pyplot's: no backend is chosen or switched and no global figure list
    # grows, so a caller's interactive session (or another thread's figures) is left as it was.
    from matplotlib.figure import Figure  # matplotlib is optional: imported only to draw

    for name in summary["paper"]:
        s = scenario(name)
        runs = [s.plan(method, rng=first_seed) for method in PAPER_METHODS]
        fig = Figure(figsize=COMPARISON_INCHES)
        plot_comparison(*runs, geodesic=truths[name]["result"], fig=fig)
        fig.savefig(folder / f"{name}.png", dpi=FIGURE_DPI)

        fig = Figure(figsize=CONVERGENCE_INCHES)
        series = {}
        for label, (method, graph) in CONVERGENCE_SERIES.items():
            mine = _series_records(records, name, method, graph)
            samples = np.array(sorted({r["samples"] for r in mine}))
            # (counts, seeds) arrays; the records come seed by seed within each count.
            errors = np.array([[r["relative_error"] for r in mine if r["samples"] == c] for c in samples])
            times = np.array([[r["time_s"] for r in mine if r["samples"] == c] for c in samples])
            series[label] = (samples, errors, times)
        truth = truths[name]
        plot_convergence(
            series,
            geodesic=(truth["time_s"], truth["error_estimate"] / truth["length"]),
            axes=fig.subplots(1, 2),
            title=name,
        )
        fig.tight_layout()
        fig.savefig(folder / f"{name}-convergence.png", dpi=FIGURE_DPI)


def _output_folder(out) -> tuple[Path, str]:
    """``out`` as an absolute path (symbolic links resolved), and as the user gave it, for messages."""
    if not isinstance(out, (str, os.PathLike)):
        raise InvalidTypeError(
            f"{shown('out')} must be a path (str or os.PathLike), got {type(out).__name__} {_short(out)}"
        )
    given = os.fspath(out)
    if isinstance(given, bytes):
        raise InvalidTypeError(f"{shown('out')} must be a str path, got bytes {_short(given)}")
    return Path(given).resolve(), given


# Tries to finish a removal that a signal's exception interrupted.
_REMOVAL_TRIES = 3


def _remove(folder: Path) -> None:
    """Remove ``folder`` even if a signal's exception (SIGTERM from the CLI) interrupts the first try."""
    for _ in range(_REMOVAL_TRIES):
        try:
            shutil.rmtree(folder, ignore_errors=True)
            return
        except BaseException:  # noqa: BLE001 - interrupted mid-removal: finish it; the caller re-raises its own
            continue


def _check_out(out: Path, given: str) -> None:
    """Refuse an output folder that cannot be written, holds something else, or holds the working folder.

    ``out`` is resolved; ``given`` is what the user typed, for the messages.
    """
    flag = shown("out")
    here = Path.cwd().resolve()
    # The folder is swapped in whole: renaming the current folder, or one of its parents, away would
    # pull the ground from under the caller (and "." has no name to rename it by).
    if out == here or out in here.parents or not out.name:
        where = "the current folder" if out == here else f"a parent of the current folder {str(here)!r}"
        raise InvalidValueError(
            f"{flag} {given!r} is {where}; the results replace the whole folder, so give {flag} "
            "a folder just for them, such as 'results'"
        )
    if out.exists() and not out.is_dir():
        raise InvalidValueError(f"{flag} {given!r} is a file, not a folder")
    if out.is_dir() and any(out.iterdir()) and not (out / MARKER).exists():
        raise InvalidValueError(
            f"{flag} {given!r} holds files not written by rmdijkstra reproduce; choose another folder"
        )
    if not out.parent.is_dir():
        raise InvalidValueError(f"{flag} {given!r}: folder {str(out.parent)!r} does not exist")
    if not os.access(out.parent, os.W_OK) or (out.is_dir() and not os.access(out, os.W_OK)):
        raise InvalidValueError(f"{flag} {given!r} is not writable")


def _scenario_names(scenarios) -> list[str]:
    """``scenarios`` as a list of distinct scenario names, or an error naming the parameter."""
    flag = shown("scenarios")
    if isinstance(scenarios, (str, bytes)):
        raise InvalidTypeError(
            f"{flag} must be a list of scenario names, got the single {type(scenarios).__name__} "
            f"{_short(scenarios)}; write [{scenarios!r}]"
        )
    try:
        names = list(scenarios)
    except TypeError:
        raise InvalidTypeError(
            f"{flag} must be a list of scenario names, got {type(scenarios).__name__} {_short(scenarios)}"
        ) from None
    names = [choice(name, "scenario", SCENARIOS) for name in names]
    if not names:
        raise InvalidValueError(f"{flag} must name at least one scenario, got {_short(scenarios)}")
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise InvalidValueError(f"scenario {repeated[0]!r} is given more than once in {flag}; each is run once")
    return names


def reproduce(
    out: str | os.PathLike = "results",
    *,
    scenarios=SCENARIOS,
    seeds: int | None = None,
    quick: bool = False,
    jobs: int = 1,
    scheduler=None,
    progress: bool = True,
    resume: bool = False,
    quadrature: int | str | None = None,
) -> dict:
    """Run both experiments and write the results, the summary and the figures to ``out``.

    Parameters
    ----------
    out : path
        The output folder; replaced only if it is empty or was written by an
        earlier reproduction, and only once the new results are complete.
        Never the current folder or one of its parents (they are refused
        before any work).
    scenarios : sequence of str
        Which of :data:`~rmdijkstra.SCENARIOS` to run.
    seeds : int, optional
        Seeds 0 .. seeds - 1 per method, scenario and sample count (default
        20, or 3 with ``quick``).
    quick : bool
        Small sample counts (100, 200, 400) and, unless ``seeds`` is given, 3 seeds: seconds.
    jobs : int
        Worker processes on this machine.
    scheduler : str or dask.distributed.Client, optional
        Run the seeded runs on this Dask cluster instead (a scheduler's address, ``"tcp://host:8786"``, or a
        client); needs ``pip install "rmdijkstra[dask]"``. The results equal a local run's, times aside.
    progress : bool
        Show a progress bar on stderr.
    resume : bool
        Go on from the checkpoint an interrupted reproduction into ``out`` left (see :func:`checkpoint_path`):
        only the runs it lacks are run. A checkpoint made with other ``scenarios``, ``seeds``, ``quick`` or
        ``quadrature``, or by another version, is refused (the message says which differ). Without
        ``resume``, a checkpoint there is refused rather than overwritten.
    quadrature : int or "adaptive", optional
        The Gauss-Legendre order of RM-Dijkstra's edge weights, or ``"adaptive"`` (each edge to a tolerance:
        slower); default the paper's fixed order. Where a run's graph cost and measured length disagree,
        the run is marked ``"cost_agrees": false`` and a warning names it and this remedy.

    Returns
    -------
    dict
        What ``results.json`` holds: the configuration, the geodesics, every run and the summary.

    Raises
    ------
    Interrupted
        Ctrl-C (or the command line's SIGTERM) during the runs: the finished runs are in the checkpoint
        (its path in the message and in ``checkpoint``), and nothing else is left behind.
    """
    # Every check comes before any work, so that bad input costs nothing and leaves nothing behind.
    seeds = (QUICK_SEEDS if quick else DEFAULT_SEEDS) if seeds is None else as_positive_int(seeds, "seeds")
    jobs = as_positive_int(jobs, "jobs")
    progress = as_flag(progress, "progress")
    check_client(scheduler, jobs, "scheduler")
    resume = as_flag(resume, "resume")
    quadrature = None if quadrature is None else as_quadrature(quadrature, adaptive=True)
    scenarios = _scenario_names(scenarios)
    out, given = _output_folder(out)
    _check_out(out, given)
    checkpoint = _Checkpoint(
        checkpoint_path(out), {"scenarios": scenarios, "seeds": seeds, "quick": quick, "quadrature": quadrature}
    )
    total = len(tasks(scenarios, seeds, QUICK_COUNTS if quick else FULL_COUNTS))
    _check_checkpoint(checkpoint, resume, given, total)
    owned = connect(scheduler, "scheduler") if isinstance(scheduler, str) else None
    try:
        document = _reproduce_staged(out, given, checkpoint, jobs, progress, owned or scheduler)
    except BaseException as stop:  # noqa: BLE001 - _stopped raises it again, saying what was kept
        _stopped(stop, checkpoint, total)
    finally:
        if owned is not None:
            owned.close()
    checkpoint.remove()  # the results are in place: nothing is left to resume
    return document


def _stopped(stop: BaseException, checkpoint: _Checkpoint, total: int):
    """Raise ``stop`` saying what it kept (``kept``): the checkpoint's runs, or nothing; an interruption as an
    :class:`Interrupted` (a :class:`Terminated` for the command line's SIGTERM) naming the checkpoint."""
    kept = len(checkpoint.runs)
    if kept:
        said = (
            f"{kept} of {total} runs are kept in {str(checkpoint.path)!r}: run the same command with "
            f"{shown('resume')} to go on from them"
        )
    else:
        said = "nothing had finished, and nothing was written"
    if not isinstance(stop, KeyboardInterrupt):
        # Said by the command line. (A pool's workers ended by a SIGTERM to the group fail before the signal lands.)
        stop.kept = said  # type: ignore[attr-defined]
        raise stop
    kind = type(stop) if isinstance(stop, Interrupted) else Interrupted
    error = kind(
        f"{kind.verb}; {said}", getattr(stop, "results", None), getattr(stop, "done", ()), getattr(stop, "index", None)
    )
    error.kept, error.checkpoint = said, checkpoint.path if kept else None  # type: ignore[attr-defined]
    raise error from None


def _check_checkpoint(checkpoint: _Checkpoint, resume: bool, given: str, total: int) -> None:
    """Before any work: with ``resume``, the checkpoint's runs are loaded (or refused); without, one that
    is there is refused, so that an interrupted run's work is not overwritten unasked."""
    if resume:
        if not checkpoint.exists():
            raise InvalidValueError(
                f"{shown('resume')}: no checkpoint of an interrupted reproduction into "
                f"{shown('out')} {given!r} (looked for {str(checkpoint.path)!r}); run without "
                f"{shown('resume')}"
            )
        checkpoint.load(total)
    elif checkpoint.exists():
        raise InvalidValueError(
            f"{shown('out')} {given!r}: an interrupted reproduction left {checkpoint.count()} "
            f"finished run(s) in {str(checkpoint.path)!r}; add {shown('resume')} to go on from "
            "them, or delete that file to start again"
        )


def _reproduce_staged(out: Path, given, checkpoint: _Checkpoint, jobs, progress, scheduler) -> dict:
    try:  # the staging folder beside out: proves out can be written before any work
        staging = Path(tempfile.mkdtemp(prefix=".reproduce-", dir=out.parent))
    except OSError as error:
        raise InvalidValueError(f"{shown('out')} {given!r} is not writable: {error.strerror}") from None
    try:
        document = _reproduce_into(staging, checkpoint, jobs, progress, scheduler)
        _swap_in(staging, out)
    except BaseException:  # KeyboardInterrupt and the command line's SIGTERM too: leave nothing behind
        _remove(staging)
        raise
    return document


def _reproduce_into(staging: Path, checkpoint: _Checkpoint, jobs, progress, scheduler=None) -> dict:
    """Run everything (but the checkpoint's runs) and write it into ``staging``; return the document."""
    options = checkpoint.config
    scenarios, seeds, quick, quadrature = (options[name] for name in ("scenarios", "seeds", "quick", "quadrature"))
    counts = QUICK_COUNTS if quick else FULL_COUNTS
    config = {"scenarios": scenarios, "seeds": seeds, "quick": quick, "sample_counts": list(counts)}
    if quadrature is not None:  # (the paper's fixed order is the default; a document says only a change)
        config["quadrature"] = quadrature

    truths = {}
    for name in scenarios:
        geodesic = scenario(name).plan("geodesic")
        truths[name] = {
            "length": geodesic.length,
            "error_estimate": geodesic.error_estimate,
            "time_s": geodesic.timings["total"],
            "result": geodesic,
        }
    records = _run_kept(tasks(scenarios, seeds, counts, quadrature), checkpoint, jobs, progress, scheduler)
    for record in records:
        _warn_about(record, quadrature)
    for record in records:
        record["relative_error"] = record["length"] / truths[record["scenario"]]["length"] - 1.0
    summary = summarise(records, truths)
    document = {
        "config": config,
        "geodesic": {name: {k: v for k, v in t.items() if k != "result"} for name, t in truths.items()},
        "runs": records,
        "summary": summary,
    }

    staging.chmod(0o755)  # mkdtemp makes it private; results are for reading
    (staging / MARKER).write_text("written by rmdijkstra reproduce\n")
    (staging / "results.json").write_text(json.dumps(document, indent=1) + "\n")
    with open(staging / "results.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=_RUN_FIELDS)
        writer.writeheader()
        for record in records:
            writer.writerow({field: record[field] for field in _RUN_FIELDS})
    (staging / "summary.md").write_text(_markdown(summary, truths, config))
    _figures(staging, records, summary, truths, first_seed=0)
    return document


def _run_kept(todo: list[Task], checkpoint: _Checkpoint, jobs, progress, scheduler) -> list[dict]:
    """Every task's record, in order: the checkpoint's as they are, the others run, each kept in the
    checkpoint as it finishes. Stopped, the checkpoint is written with every finished run."""
    missing = [index for index in range(len(todo)) if index not in checkpoint.runs]

    def finished(position: int, ok: bool, record) -> None:
        if ok:
            checkpoint.add(missing[position], record)

    try:
        fresh = _run_all([todo[index] for index in missing], jobs, progress, scheduler, on_done=finished)
    except BaseException:
        if checkpoint.runs:
            checkpoint.write()
        raise
    runs = dict(checkpoint.runs)
    runs.update(zip(missing, fresh))
    checkpoint.runs = runs
    checkpoint.write()  # every run: the summary, figures and swap that follow may be interrupted too
    return [runs[index] for index in range(len(todo))]


def _warn_about(record: dict, quadrature) -> None:
    """Say again, naming the run, each warning it gave; and where its graph cost and measured length
    disagree, what that means for its numbers and the remedy this command takes."""
    where = (
        f"scenario {record['scenario']!r}, seed {record['seed']}, {record['method']} on the "
        f"{record['graph']} graph with {record['samples']} samples ({record['experiment']} experiment)"
    )
    for message in record.get("warnings", []):
        warnings.warn(f"{where}: {message}", RMDijkstraWarning, stacklevel=warning_level())
    if record["cost_agrees"] is False:
        difference = abs(record["graph_cost"] - record["length"]) / record["length"]
        if quadrature == ADAPTIVE:
            remedy = "even with adaptive quadrature (an edge's estimate did not converge); the run is kept"
        else:
            order = "the paper's Gauss-Legendre order" if quadrature is None else f"Gauss-Legendre order {quadrature}"
            typed = typed_setting("quadrature", ADAPTIVE)
            remedy = (
                f"{order} misjudges some of its edges (it sees the surface only at its nodes); the run is "
                f"kept as the method gives it; rerun with {typed} to weigh each RM-Dijkstra edge to a "
                "tolerance (slower)"
            )
        warnings.warn(
            f"{where}: its graph cost {record['graph_cost']:.10g} and measured length "
            f"{record['length']:.10g} differ by {difference:.2g} relative, so its length may be off; "
            f'it is marked "cost_agrees": false in results.json and results.csv; {remedy}',
            RMDijkstraWarning,
            stacklevel=warning_level(),
        )


def _swap_in(staging: Path, out: Path) -> None:
    """Put the complete ``staging`` folder at ``out``; an earlier ``out`` goes only once the new one is there."""
    old = None
    try:
        if out.exists():
            old = out.with_name(f".{out.name}.old-{os.getpid()}")
            out.rename(old)
        staging.rename(out)
    except BaseException:
        if old is not None and not out.exists():
            old.rename(out)  # interrupted between the two renames: the earlier results stay
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
