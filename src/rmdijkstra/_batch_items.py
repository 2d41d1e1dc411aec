"""A planner's batch items: one query wherever it runs, and its result sent back without the planner's own objects.

:meth:`Planner.query_many <rmdijkstra.Planner.query_many>` runs :func:`_answer` on each
pair, here or in a worker that holds the planner; :func:`_packed` leaves out of the result
what that planner holds already, and :func:`_unpacked` puts this side's copy back.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from ._validation import _short, as_point, choice, shown
from .batch import Refused, name_index, run_batch
from .errors import InvalidTypeError, InvalidValueError, NoPathError
from .results import PlanResult

__all__ = ["_answer", "_packed", "_unpacked", "run_tasks", "run_pairs"]


def _answer(planner, item) -> PlanResult | None:
    """One query of a batch (:meth:`Planner.query_many`), wherever it runs: None where there is no path and
    ``on_no_path`` is "none"."""
    start, goal, on_no_path = item
    try:
        return planner._query(start, goal)
    except NoPathError:
        if on_no_path == "none":
            return None
        raise


class _FromPlanner:
    """Stands, in a result sent back from a worker, for what the planner here holds already."""

    def __reduce__(self):
        return "_FROM_PLANNER"  # the one instance, by name, wherever it is unpickled


_FROM_PLANNER = _FromPlanner()
# A result's fields that are its planner's own objects: a worker does not send them back.
_PLANNERS_OWN = ("points", "surface", "obstacles", "slope_limit")


def _packed(planner, result: PlanResult | None) -> PlanResult | None:
    """The result without what the planner holds (its samples, surface and limits, and the nodes made of its
    samples with start and goal): about 0.4 MB less a query at 10^4 samples, a raster's whole grid less on a DEM."""
    if result is None:
        return None
    # Any: the placeholder stands in the result's typed fields until _unpacked puts the planner's objects back.
    own: dict[str, Any] = {
        name: _FROM_PLANNER for name in _PLANNERS_OWN if getattr(result, name) is getattr(planner, name)
    }
    nodes = result.nodes
    if (
        own.get("points") is _FROM_PLANNER
        and nodes.shape == (len(planner.points) + 2, 2)
        and np.array_equal(nodes[-2:], [result.start, result.goal])
        and np.array_equal(nodes[:-2], planner.points)
    ):
        own["nodes"] = _FROM_PLANNER
    return replace(result, **own)


def _unpacked(planner, result: PlanResult | None) -> PlanResult | None:
    """The result :func:`_packed` sent, with this planner's own objects back in: the same values, float for float."""
    if result is None:
        return None
    own = {name: getattr(planner, name) for name in _PLANNERS_OWN if getattr(result, name) is _FROM_PLANNER}
    if result.nodes is _FROM_PLANNER:
        own["nodes"] = np.vstack([planner.points, result.start, result.goal])
    return replace(result, **own)


def run_tasks(run: Callable, tasks, known: set, *, client, jobs: int, errors: str, progress: bool) -> list:
    """:func:`~rmdijkstra.plan_many`'s batch: each task checked (a dict naming only ``known`` parameters, with
    surface, start and goal), each distinct surface sent once, then ``run(surfaces, (slot, arguments))`` on every
    task with :func:`~rmdijkstra.batch.run_batch`."""
    if isinstance(tasks, (Mapping, str, bytes)) or not hasattr(tasks, "__iter__"):
        raise InvalidTypeError(
            f"{shown('tasks')} must be a sequence of dicts of plan()'s arguments, got {_short(tasks)}"
        )
    tasks = list(tasks)
    surfaces: list = []
    slot: dict[int, int] = {}  # a surface object's id: its place in surfaces
    items: list[Refused | tuple[int, dict]] = []
    generators: dict[int, int] = {}  # a numpy generator's id: the first task that gives it
    for index, task in enumerate(tasks):
        where = f"{shown('tasks')}[{index}]"
        if not isinstance(task, Mapping):
            raise InvalidTypeError(f"{where} must be a dict of plan()'s arguments, got {type(task).__name__}")
        missing = [name for name in ("surface", "start", "goal") if name not in task]
        if missing:
            raise InvalidValueError(f"{where} has no {missing[0]!r}: every task gives surface, start and goal")
        if "progress" in task:
            raise InvalidValueError(
                f"{where} gives 'progress': a batch shows one bar of its own "
                f"(plan_many(progress=...)), and no task shows its stages"
            )
        unknown = sorted(set(task) - known)
        if unknown:
            raise InvalidValueError(
                f"{where} has {unknown[0]!r}, which is not a parameter of plan(); valid: {', '.join(sorted(known))}"
            )
        try:  # the points' own shape and values, before any run: a bad one fails in its place
            for name in ("start", "goal"):
                as_point(task[name], f"tasks[{index}] {name}")
        except (InvalidValueError, InvalidTypeError) as error:
            items.append(Refused(error))
            continue
        rng = task.get("rng")
        if isinstance(rng, (np.random.Generator, np.random.RandomState)):
            # Each worker would draw from its own copy: the runs would differ from a serial one.
            if id(rng) in generators:
                raise InvalidValueError(
                    f"{where} and {shown('tasks')}[{generators[id(rng)]}] share one numpy "
                    "random generator, which every worker would copy (and a serial run "
                    "advance): give each task its own seed (rng=an int)"
                )
            generators[id(rng)] = index
        surface = task["surface"]
        if id(surface) not in slot:  # each distinct surface object once, however many tasks share it
            slot[id(surface)] = len(surfaces)
            surfaces.append(surface)
        items.append((slot[id(surface)], {name: value for name, value in task.items() if name != "surface"}))
    return run_batch(
        run, items, shared=tuple(surfaces), client=client, jobs=jobs, errors=errors, progress=progress, what="task"
    )


def run_pairs(planner, pairs, on_no_path: str, *, client, jobs: int, errors: str, progress: bool) -> list:
    """:meth:`Planner.query_many <rmdijkstra.Planner.query_many>`'s batch: the pairs checked, each in its own
    place, then answered with :func:`~rmdijkstra.batch.run_batch`, a failure's message naming its pair."""
    choice(on_no_path, "on_no_path", ("raise", "none"))
    if not isinstance(pairs, (np.ndarray, list, tuple)) and hasattr(pairs, "__iter__"):
        pairs = list(pairs)  # a generator of pairs
    try:
        array = np.asarray(pairs, dtype=float)
    except (TypeError, ValueError):
        raise InvalidValueError(f"pairs must be a (q, 2, 2) array of (start, goal) points, got {pairs!r:.80}") from None
    if array.size == 0 and array.ndim <= 1:
        array = np.empty((0, 2, 2))
    if array.ndim != 3 or array.shape[1:] != (2, 2):
        raise InvalidValueError(f"pairs must be a (q, 2, 2) array of (start, goal) points, got shape {array.shape}")
    checked = [_checked_pair(planner, start, goal, index, on_no_path) for index, (start, goal) in enumerate(array)]

    def describe(index: int, error: BaseException, failures: int) -> None:
        if isinstance(error, NoPathError):
            others = f"; {failures - 1} other pair(s) failed too" if failures > 1 else ""
            error.args = (
                f"{error.args[0]}; pair {index} of {len(checked)}{others} (pass on_no_path='none' to "
                "get None for it, or errors='return'; every pair's result is in the error's .results)",
            )
        else:
            name_index(error, f"pair {index} of {len(checked)}", failures)

    return run_batch(
        _answer,
        checked,
        shared=planner,
        client=client,
        jobs=jobs,
        errors=errors,
        progress=progress,
        what="pair",
        describe=describe,
        pack=_packed,
        unpack=_unpacked,
    )


def _checked_pair(planner, start, goal, index: int, on_no_path: str):
    """Pair ``index`` of a batch as its item, or a :class:`~rmdijkstra.batch.Refused` holding the error that
    names it (not finite, outside the bounds, in an obstacle): a bad pair fails in its own place."""
    try:
        return (
            planner._query_point(start, f"pairs[{index}] start"),
            planner._query_point(goal, f"pairs[{index}] goal"),
            on_no_path,
        )
    except (InvalidValueError, InvalidTypeError) as error:
        return Refused(error)
