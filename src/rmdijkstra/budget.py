"""Memory budgeting: what a run will hold, estimated before any work, and the refusal when it is too much.

Every estimate here is in bytes and is checked against the user's
``memory_budget`` before a single sample is drawn, so that an impossible
request fails at once instead of exhausting the machine.
"""

from __future__ import annotations

import numpy as np

from ._validation import shown
from .errors import GraphTooLargeError
from .metric import QUADRATURE_CHUNK_POINTS

__all__ = [
    "BYTES_PER_EDGE",
    "BYTES_PER_NODE",
    "BYTES_PER_CACHED_EDGE",
    "QUERY_BYTES_PER_EDGE",
    "explicit_edges",
    "roadmap_bytes",
    "DEFAULT_MEMORY_BUDGET",
    "check_memory",
    "lazy_search_bytes",
    "format_bytes",
]

#: Peak bytes per stored edge while a full graph is built and held: int32
#: end points (8) and a float64 weight (8) while weighing, and both directions
#: in CSR (2 x 12). Measured with tracemalloc by
#: ``benchmarks/bench_rm_dijkstra.py``: 573 MiB for the 12.5 M edges at n = 5000.
BYTES_PER_EDGE = 48

#: Bytes per roadmap edge of one query in flight: the query's copy of the CSR with its points joined (2 x 12).
QUERY_BYTES_PER_EDGE = 24

#: Bytes per node: the node array, heights, gradients and per-node search state.
BYTES_PER_NODE = 96

#: Bytes per edge the complete graph's pruned search keeps for later queries: an int64 id and a
#: float64 weight, and the same again while a query's notes are merged in.
BYTES_PER_CACHED_EDGE = 32

# Smallest area used for the radius estimate when the points span no area (all on a line).
_TINY_AREA = 1e-300

#: Default memory budget: 2 GiB, about 30 M edges of an explicit graph (and one query's copy of it).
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
    return (_LAZY_BYTES_PER_NODE * n_nodes
            + _LAZY_BYTES_PER_QUADRATURE_POINT * min(n_nodes * quadrature, QUADRATURE_CHUNK_POINTS))


def explicit_edges(graph: str, count: int, *, k=None, radius=None, resolution=None, stencil=None,
                   area: float = 1.0) -> int:
    """Edges an explicit roadmap of ``count`` nodes holds, at most (for the memory check).

    The complete graph counts a query's two points too; a radius graph's
    count is the expected number of pairs within the radius, doubled for
    clustering.
    """
    if graph == "complete":
        return (count + 2) * (count + 1) // 2
    if graph == "knn":
        return count * k
    if graph == "lattice":  # count is the grid's points
        return count * stencil // 2
    expected = count * count * np.pi * radius * radius / (2 * max(area, _TINY_AREA))
    return int(min(count * (count - 1) // 2, 2 * expected + count))


def roadmap_bytes(graph: str, count: int, *, prune: bool = False, quadrature: int = 16, **sizes) -> int:
    """Bytes a roadmap of ``count`` nodes takes to build, hold and answer one query.

    ``sizes`` are :func:`explicit_edges`' keywords. The pruned complete graph
    holds no edges: its working memory is that of the lazy search.
    """
    nodes = BYTES_PER_NODE * (count + 2)
    if graph == "complete" and prune:
        return nodes + lazy_search_bytes(count + 2, quadrature)
    return nodes + explicit_edges(graph, count, **sizes) * (BYTES_PER_EDGE + QUERY_BYTES_PER_EDGE)
