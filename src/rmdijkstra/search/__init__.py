"""Search: shortest paths over a roadmap, one-to-one or one-to-all.

- :mod:`.dijkstra`: csgraph's Dijkstra, one-to-one (the paper's Algorithm 3) and one-to-all.
- :mod:`.astar`: A* with a per-node heuristic on an explicit graph.
- :mod:`.complete`: lazy A* on the implicit complete graph, exact, with a cache of weighed edges.
"""

from .astar import astar
from .complete import CompleteWeigher, EdgeCache, astar_complete, shortest_on_complete
from .dijkstra import dijkstra, dijkstra_all, path_from_predecessors

__all__ = ["dijkstra", "dijkstra_all", "astar", "astar_complete", "shortest_on_complete", "EdgeCache",
           "CompleteWeigher", "path_from_predecessors"]
