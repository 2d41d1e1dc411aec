"""A planner's memory booking: its roadmap's estimate checked before any work, later builds booked as they come.

The estimates themselves are the roadmap's (:mod:`rmdijkstra.roadmap.budget`); this is the planner's ledger
of what it holds against the user's ``memory_budget``.
"""

from __future__ import annotations

import contextlib
import string
import threading
from typing import TYPE_CHECKING

from ._validation import shown
from .metric import quadrature_points
from .roadmap.budget import BYTES_PER_CACHED_EDGE, check_memory, explicit_edges, roadmap_bytes
from .roadmap.graphs import GRAPH_KINDS

if TYPE_CHECKING:
    from .methods.registry import PlannerOptions
    from .search.complete import EdgeCache

__all__ = ["PlannerBudget"]


class PlannerBudget:
    """A planner's memory booking: the estimate checked before any work, and later builds booked as they come.

    Mixed into :class:`~rmdijkstra.Planner`, whose ``options``, ``_lock``, ``_edge_cache`` and ``_held``
    (bytes booked) it uses.
    """

    # What the planner sets, declared for the type checker only (no class attributes are made).
    options: PlannerOptions
    _lock: threading.Lock
    _edge_cache: EdgeCache | None
    _held: int

    def _roadmap_bytes(self, options: PlannerOptions, count: int, area: float, given: bool = False) -> int:
        """The estimate of :func:`roadmap_bytes`; for ``given`` points (a user's) a k-NN graph at its bound."""
        points = quadrature_points(options.quadrature) if options.quadrature else 0
        share = {"knn_share": 1.0} if given else {}  # a user's points may not pair up as samples do
        return roadmap_bytes(
            options.graph,
            count,
            prune=bool(options.prune),
            quadrature=points,
            k=options.k,
            radius=options.radius,
            resolution=options.resolution,
            stencil=options.stencil,
            area=area,
            **share,
        )

    def _check_budget(self, options: PlannerOptions, count: int, area: float, given: bool = False) -> None:
        """Refuse, before any work, a planner whose memory estimate exceeds the budget."""
        need = self._roadmap_bytes(options, count, area, given)
        kind = GRAPH_KINDS[options.graph]
        if kind.prunable and options.prune:
            what = f"the pruned search over {count + 2:,} nodes"
            advice = f"use fewer {shown('samples') or 'samples'} or raise {shown('memory_budget')}"
        else:
            edges = explicit_edges(
                options.graph,
                count,
                k=options.k,
                radius=options.radius,
                resolution=options.resolution,
                stencil=options.stencil,
                area=area,
            )
            nodes = count + 2 if kind.counts_query_ends else count
            what = f"the {options.graph} graph on {nodes:,} nodes ({edges:,} edges)"
            advice = self._budget_advice(options.graph, options.cell_step is not None)
        check_memory(need, options.memory_budget, what, advice)
        self._held = need

    @staticmethod
    def _budget_advice(graph: str, on_cells: bool = False) -> str:
        """What to do when ``graph`` is over the budget: its kind's advice, its option names as messages show them."""
        kind = GRAPH_KINDS[graph]
        template = kind.cells_advice if on_cells and kind.cells_advice is not None else kind.advice
        fields = {field for _, field, _, _ in string.Formatter().parse(template) if field}
        return template.format_map({field: shown(field) for field in fields})

    def _booked(self) -> int:
        """Bytes the planner holds: its roadmap and later builds, and the edges its cache has kept so far."""
        cache = self._edge_cache
        return self._held + (cache.size * BYTES_PER_CACHED_EDGE if cache is not None else 0)

    @contextlib.contextmanager
    def _reserve(self, need: int, what: str, advice: str):
        """Within the block, ``need`` more bytes are booked, or refused over the budget.

        A build that fails gives them back.
        """
        with self._lock:
            check_memory(self._booked() + need, self.options.memory_budget, what, advice)
            self._held += need
        try:
            yield
        except BaseException:
            with self._lock:
                self._held -= need
            raise
