"""Search: shortest paths over a roadmap, one-to-one or one-to-all.

- :mod:`.dijkstra`: csgraph's Dijkstra, one-to-one (the paper's Algorithm 3), one-to-all, and both ways
  (the geodesic's corridors); the only module that calls csgraph's searches or knows its -9999.
- :mod:`.astar`: A* with a per-node heuristic on an explicit graph.
- :mod:`.complete`: lazy A* on the implicit complete graph, exact, with a cache of weighed edges.
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_package

if TYPE_CHECKING:  # imported when first used (rmdijkstra._lazy); these imports are for readers and type checkers
    from .astar import astar
    from .complete import CompleteWeigher, EdgeCache, astar_complete, shortest_on_complete
    from .dijkstra import NO_NODE, dijkstra, dijkstra_all, dijkstra_both_ways, dijkstra_from, path_from_predecessors

__all__ = [
    "dijkstra",
    "dijkstra_all",
    "astar",
    "astar_complete",
    "shortest_on_complete",
    "EdgeCache",
    "CompleteWeigher",
    "path_from_predecessors",
    "dijkstra_from",
    "dijkstra_both_ways",
    "NO_NODE",
]

lazy_package(
    __name__,
    {
        ".astar": ("astar",),
        ".complete": ("CompleteWeigher", "EdgeCache", "astar_complete", "shortest_on_complete"),
        ".dijkstra": (
            "NO_NODE",
            "dijkstra",
            "dijkstra_all",
            "dijkstra_both_ways",
            "dijkstra_from",
            "path_from_predecessors",
        ),
    },
)
