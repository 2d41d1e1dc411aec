"""The roadmap: which points (samples, lattices) and which pairs are joined, built once per planner.

- :mod:`.samples`: uniform, Halton and Sobol samples.
- :mod:`.graphs`: the connection rules (complete, k-nearest, radius, lattice) as vectorised edge lists.
- :mod:`.roadmap`: the built roadmap, and how a query's points are connected to it.
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_package

if TYPE_CHECKING:  # imported when first used (rmdijkstra._lazy); these imports are for readers and type checkers
    from .graphs import GRAPHS, STENCILS, lattice_points, prm_k, prm_radius
    from .roadmap import Connections, Roadmap, build_roadmap
    from .samples import SAMPLERS, as_rng, draw_samples

__all__ = [
    "GRAPHS",
    "STENCILS",
    "SAMPLERS",
    "Roadmap",
    "Connections",
    "build_roadmap",
    "lattice_points",
    "prm_k",
    "prm_radius",
    "as_rng",
    "draw_samples",
]

lazy_package(
    __name__,
    {
        ".graphs": ("GRAPHS", "STENCILS", "lattice_points", "prm_k", "prm_radius"),
        ".roadmap": ("Connections", "Roadmap", "build_roadmap"),
        ".samples": ("SAMPLERS", "as_rng", "draw_samples"),
    },
)
