"""Memory budgeting: what a run will hold, estimated before any work, and the refusal when it is too much.

Every estimate here is in bytes and is checked against the user's
``memory_budget`` before a single sample is drawn, so that an impossible
request fails at once instead of exhausting the machine.
"""

from __future__ import annotations

import numpy as np

from .._validation import shown
from ..costs import WEIGH_CHUNK
from ..errors import GraphTooLargeError
from ..metric import QUADRATURE_CHUNK_POINTS
from .graphs import GRAPH_KINDS

__all__ = [
    "BYTES_PER_EDGE",
    "GRAPH_BYTES_PER_EDGE",
    "KNN_EDGE_SHARE",
    "WEIGHING_BYTES",
    "BYTES_PER_NODE",
    "BYTES_PER_CACHED_EDGE",
    "QUERY_BYTES_PER_EDGE",
    "explicit_edges",
    "estimated_edges",
    "roadmap_bytes",
    "DEFAULT_MEMORY_BUDGET",
    "check_memory",
    "lazy_search_bytes",
    "format_bytes",
]

#: Peak bytes per stored edge while a graph is built and held, beyond a query's
#: (:data:`QUERY_BYTES_PER_EDGE`), by graph. Building holds at its peak the pairs' int32
#: ends and float64 weights (16) and the CSR laid out beside them
#: (:func:`~rmdijkstra.roadmap.graphs.symmetric_layout`: indices 2 x 4, their slot mask
#: 2 x 1, each reverse entry's pair 4, the data 2 x 8), 46 in all; answering a query, the
#: CSR (24) and its copy. Measured on one-peak, one plan per fresh process: the larger of
#: the tracemalloc peaks of building and of the query, and of the peak RSS above the
#: interpreter's (which also sees the k-d tree's own memory and memory freed but kept by
#: malloc), less BYTES_PER_NODE a node and WEIGHING_BYTES, per edge built: 51 (RSS; 48
#: traced) for a k-NN graph of 10^6 samples (30.2 M edges, 1.55 GiB above the interpreter,
#: ``benchmarks/bench_batch.py``), 55 at 10^5; 52-57 for complete graphs of 5000 and 2000
#: nodes, 49 for a radius graph of 10^6 samples, 52-55 on lattices of 1000^2 and 500^2 (whose
#: per-node work shows as per edge at 8 edges a node).
#: Each kind's figure is its :attr:`GraphKind.bytes_per_edge <rmdijkstra.roadmap.graphs.GraphKind>`.
GRAPH_BYTES_PER_EDGE = {name: kind.bytes_per_edge for name, kind in GRAPH_KINDS.items()}

#: :data:`GRAPH_BYTES_PER_EDGE` of the complete graph, which a planner builds whole only for distance fields.
BYTES_PER_EDGE = GRAPH_BYTES_PER_EDGE["complete"]

#: Bytes per roadmap edge of one query in flight: the query's copy of the CSR with its points joined
#: (2 x 12), its slot mask and csgraph's test of the weights (2 x 1). Measured: 26-27 (the query's
#: tracemalloc peak over what the planner held) on the graphs above.
QUERY_BYTES_PER_EDGE = 27

#: The share of its bound ``N k`` that a k-NN graph's edges take in the estimate: the planner's
#: samplers (uniform, Halton, Sobol) give 0.51-0.58 from 10^2 to 10^6 samples (0.53 for uniform
#: samples at 10^5 and 10^6), clustered points up to 0.66; points on a line with gaps that grow
#: fast, whose neighbours never take them back, up to 1.
KNN_EDGE_SHARE = 0.6

#: Bytes per node: the node array, heights, gradients and per-node search state.
BYTES_PER_NODE = 96

#: Bytes per edge the complete graph's pruned search keeps for later queries: an int64 id and a
#: float64 weight, and the same again while a query's notes are merged in.
BYTES_PER_CACHED_EDGE = 32

# Bytes per pair of one chunk of the weighing: the end points and the quadrature's per-segment temporaries.
_WEIGHING_BYTES_PER_PAIR = 110

#: Working memory of weighing a graph's edges, whatever their count: one chunk of
#: :data:`~rmdijkstra.costs.WEIGH_CHUNK` pairs (measured: 30 MiB over the weights for 2^18 pairs).
WEIGHING_BYTES = _WEIGHING_BYTES_PER_PAIR * WEIGH_CHUNK

#: Default memory budget: 2 GiB, about 38 M edges of an explicit graph (and one query's copy of it): a k-NN
#: graph of 10^6 samples (30 M edges, estimated 34 M: 1.8 GiB).
DEFAULT_MEMORY_BUDGET = 2 * 1024**3

# Working memory of the lazy search: float arrays over the nodes, and per
# quadrature point of one expanded node's candidate edges, its temporaries.
_LAZY_BYTES_PER_NODE = 64
_LAZY_BYTES_PER_QUADRATURE_POINT = 80


def format_bytes(n_bytes: float) -> str:
    """A byte count for people: bytes below 1 KiB, then 3 significant digits in KiB or MiB, GiB from 1 GiB on."""
    if n_bytes >= 2**30:
        return f"{n_bytes / 2**30:,.1f} GiB"
    if n_bytes >= 2**20:
        return f"{n_bytes / 2**20:.3g} MiB"
    if n_bytes >= 2**10:
        return f"{n_bytes / 2**10:.3g} KiB"
    return f"{n_bytes:.0f} bytes"


def check_memory(need: float, memory_budget: float, what: str, advice: str) -> None:
    """Raise :class:`GraphTooLargeError` if ``need`` bytes exceed ``memory_budget`` bytes.

    The message names both in MiB or GiB and says what to do (``advice``).
    """
    if need > memory_budget:
        raise GraphTooLargeError(
            f"{what} needs about {format_bytes(need)}, over {shown('memory_budget')} = "
            f"{format_bytes(memory_budget)}; {advice}"
        )


def lazy_search_bytes(n_nodes: int, quadrature: int) -> int:
    """Working memory of the lazy A* on the implicit complete graph with Riemannian weights.

    About eight float arrays over the nodes, plus weighing the edges of one
    expanded node: up to N edges (at most one chunk of quadrature points),
    each point needing about ten float temporaries.
    """
    return _LAZY_BYTES_PER_NODE * n_nodes + _LAZY_BYTES_PER_QUADRATURE_POINT * min(
        n_nodes * quadrature, QUADRATURE_CHUNK_POINTS
    )


def explicit_edges(
    graph: str, count: int, *, k=None, radius=None, resolution=None, stencil=None, area: float = 1.0
) -> int:
    """Edges an explicit roadmap of ``count`` nodes holds, at most (for the memory check).

    The complete graph counts a query's two points too; a radius graph's
    count is the expected number of pairs within the radius, doubled for
    clustering (each kind's :attr:`GraphKind.edges <rmdijkstra.roadmap.graphs.GraphKind>`).
    """
    return GRAPH_KINDS[graph].edges(count, k=k, radius=radius, resolution=resolution, stencil=stencil, area=area)


def estimated_edges(graph: str, count: int, *, knn_share: float = KNN_EDGE_SHARE, **sizes) -> int:
    """The edges the memory estimate counts: :func:`explicit_edges`, of which a k-NN graph's ``knn_share``.

    A k-NN graph joins each node to k others, but most pairs choose each
    other, so its edges are about half its bound ``N k`` on the planner's own
    samples (:data:`KNN_EDGE_SHARE`); a user's points may take the whole bound (``knn_share=1``).
    """
    edges = explicit_edges(graph, count, **sizes)
    return int(np.ceil(knn_share * edges)) if GRAPH_KINDS[graph].shared_bound else edges


def roadmap_bytes(
    graph: str, count: int, *, prune: bool = False, quadrature: int = 16, knn_share: float = KNN_EDGE_SHARE, **sizes
) -> int:
    """Bytes a roadmap of ``count`` nodes takes to build, hold and answer one query.

    ``sizes`` are :func:`explicit_edges`' keywords; ``knn_share`` is :func:`estimated_edges`'. The pruned complete graph
    holds no edges: its working memory is that of the lazy search. Explicit
    graphs count :func:`estimated_edges` at :data:`GRAPH_BYTES_PER_EDGE` and
    :data:`QUERY_BYTES_PER_EDGE` each, and :data:`WEIGHING_BYTES`.
    """
    nodes = BYTES_PER_NODE * (count + 2)
    if GRAPH_KINDS[graph].prunable and prune:
        return nodes + lazy_search_bytes(count + 2, quadrature)
    edges = estimated_edges(graph, count, knn_share=knn_share, **sizes)
    return nodes + edges * (GRAPH_KINDS[graph].bytes_per_edge + QUERY_BYTES_PER_EDGE) + WEIGHING_BYTES
