"""The one registry of planning methods, and the validated, frozen options of a planner.

What each method weighs, how it searches, which graphs and options it
takes and what it defaults to is written here once, as data; the planner,
the command line and :class:`~rmdijkstra.Scenario` ask this module. Each
entry names its strategy (``"graph"`` or ``"geodesic"``, the classes in
:mod:`rmdijkstra.methods.graph` and :mod:`rmdijkstra.methods.geodesic`) and
the cost it weighs with: a new method made of an existing search and cost is
one more entry here, with no edit to the planner or the command line.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .._validation import as_positive_float, as_positive_int, choice, shown
from ..costs import ChordCost, SegmentCost, SurfaceLengthCost
from ..errors import InvalidTypeError, InvalidValueError
from ..geodesic.defaults import DEFAULT_GEODESIC_RESOLUTION, DEFAULT_RTOL
from ..metric import ADAPTIVE, ADAPTIVE_RTOL, DEFAULT_QUADRATURE, as_quadrature
from ..roadmap.budget import DEFAULT_MEMORY_BUDGET
from ..roadmap.graphs import GRAPH_KINDS, GRAPHS, STENCILS, TINY_AREA, prm_k, prm_radius
from ..roadmap.samples import SAMPLERS

__all__ = [
    "Method",
    "METHOD_REGISTRY",
    "METHODS",
    "GRAPHS",
    "GRAPH_OPTIONS",
    "DEFAULT_RTOL",
    "DEFAULT_RESOLUTION",
    "DEFAULT_GEODESIC_RESOLUTION",
    "DEFAULT_STENCIL",
    "DEFAULT_SAMPLES",
    "DEFAULT_CURVE_POINTS",
    "MAX_CURVE_POINTS",
    "PlannerOptions",
    "method_info",
    "draws_samples",
    "validate_options",
    "weights_description",
    "surface_length_cost",
    "chord_cost",
]

#: Lattice defaults for graph methods: grid points per side and stencil. The geodesic's own defaults
#: (DEFAULT_RTOL, DEFAULT_GEODESIC_RESOLUTION) are defined where the algorithm lives, geodesic/defaults.py.
DEFAULT_RESOLUTION = 33
DEFAULT_STENCIL = 16

#: Sample count when neither ``samples`` nor ``points`` is given (the paper's one-peak run).
DEFAULT_SAMPLES = 500

#: Samples per segment of a result's lifted curve, by default and at most (far more than a figure shows).
DEFAULT_CURVE_POINTS = 64
MAX_CURVE_POINTS = 10_000

#: Which options each graph takes.
GRAPH_OPTIONS = {name: kind.options for name, kind in GRAPH_KINDS.items()}

_CHORD_ON_COMPLETE = (
    "with 3-D chord weights every pair is joined by its chord, so the search takes the straight chord from "
    "start to goal through the terrain; use graph 'knn', 'radius' or 'lattice'"
)


def surface_length_cost(surface, quadrature, obstacles, slope_limit) -> SegmentCost:
    """Riemannian weights: each edge's surface length by Gauss-Legendre ``quadrature`` (the paper's)."""
    return SurfaceLengthCost(surface, quadrature, obstacles, slope_limit)


def chord_cost(surface, quadrature, obstacles, slope_limit) -> SegmentCost:
    """The paper's baseline weights: the 3-D chord between the lifted end points (``quadrature`` is not used)."""
    return ChordCost(surface, obstacles, slope_limit)


#: What makes a method's cost: ``(surface, quadrature, obstacles, slope_limit) -> SegmentCost``.
CostFactory = Callable[..., SegmentCost]


@dataclass(frozen=True)
class Method:
    """What a planning method is made of.

    Attributes
    ----------
    name : str
    summary : str
        One line for help texts.
    cost : {"surface length", "3-D chord"}
        How its edges are weighed.
    search : {"dijkstra", "astar", "geodesic"}
        How its roadmap is searched (``geodesic``: corridors, then refinement).
    graphs : tuple of str
        Graphs it runs on; the others are refused with ``refusals``' reason.
    default_graph : str
    options : tuple of str
        The method's own options (besides the graph's): ``quadrature``, ``prune``, ``rtol``.
    draws_samples : bool
        Whether its nodes can be random samples (False: always a lattice).
    refusals : tuple of (str, str)
        (graph name, why the method refuses it) pairs.
    strategy : {"graph", "geodesic"}
        Which strategy builds, queries and describes it (the planner maps the name to the class).
    weigh_with : callable
        Its cost: ``weigh_with(surface, quadrature, obstacles, slope_limit)`` gives the
        :class:`~rmdijkstra.costs.SegmentCost` its edges are weighed with (:func:`surface_length_cost`,
        :func:`chord_cost`).
    default_resolution : int
        Lattice points per side when ``resolution`` is not given.
    own_lattices : bool
        Whether it lays its own square lattices (the geodesic's global stage), never on a raster's cells.
    """

    name: str
    summary: str
    cost: str
    search: str
    graphs: tuple[str, ...]
    default_graph: str
    options: tuple[str, ...]
    draws_samples: bool = True
    refusals: tuple[tuple[str, str], ...] = ()
    strategy: str = "graph"
    weigh_with: CostFactory = surface_length_cost
    default_resolution: int = DEFAULT_RESOLUTION
    own_lattices: bool = False

    def refusal(self, graph: str) -> str:
        """Why the method refuses ``graph`` (empty where it does not)."""
        return dict(self.refusals).get(graph, "")


#: Every method, by name.
METHOD_REGISTRY: dict[str, Method] = {
    m.name: m
    for m in (
        Method(
            "rm-dijkstra",
            "the paper's RM-Dijkstra: surface-length weights, Dijkstra",
            "surface length",
            "dijkstra",
            GRAPHS,
            "complete",
            ("quadrature", "prune"),
        ),
        Method(
            "rm-astar",
            "surface-length weights, A* with the 3-D chord to the goal",
            "surface length",
            "astar",
            GRAPHS,
            "knn",
            ("quadrature",),
        ),
        Method(
            "dijkstra",
            "the paper's baseline: 3-D chord weights, Dijkstra",
            "3-D chord",
            "dijkstra",
            ("knn", "radius", "lattice"),
            "knn",
            (),
            refusals=(("complete", _CHORD_ON_COMPLETE),),
            weigh_with=chord_cost,
        ),
        Method(
            "astar",
            "the paper's baseline: 3-D chord weights, A* with the 3-D distance to the goal",
            "3-D chord",
            "astar",
            ("knn", "radius", "lattice"),
            "knn",
            (),
            refusals=(("complete", _CHORD_ON_COMPLETE),),
            weigh_with=chord_cost,
        ),
        Method(
            "geodesic",
            "the truly shortest path: lattice corridors refined to the smooth geodesic",
            "surface length",
            "geodesic",
            ("lattice",),
            "lattice",
            ("rtol",),
            draws_samples=False,
            refusals=tuple((g, "it finds its corridors on a lattice graph") for g in ("complete", "knn", "radius")),
            strategy="geodesic",
            default_resolution=DEFAULT_GEODESIC_RESOLUTION,
            own_lattices=True,
        ),
    )
}

#: Names of the planning methods.
METHODS = tuple(METHOD_REGISTRY)


def method_info(name) -> Method:
    """The registry entry of method ``name``, or an error listing the valid ones."""
    return METHOD_REGISTRY[choice(name, "method", tuple(METHOD_REGISTRY))]  # an entry added later counts too


@dataclass(frozen=True)
class PlannerOptions:
    """A planner's options, validated once. ``None`` means: does not apply.

    ``k`` and ``radius`` may still be None where they apply; their defaults
    depend on the node count and are filled in by the planner
    (:meth:`resolved`).
    """

    method: str
    graph: str
    quadrature: int | str | None
    prune: bool | None
    k: int | None
    radius: float | None
    stencil: int | None
    resolution: int | None
    rtol: float | None
    memory_budget: float
    curve_points: int
    cell_step: int | None = None

    @property
    def info(self) -> Method:
        """The registry entry of :attr:`method`."""
        return METHOD_REGISTRY[self.method]

    def resolved(self, **values) -> PlannerOptions:
        """A copy with defaults filled in."""
        from dataclasses import replace

        return replace(self, **values)

    @property
    def lattice(self) -> bool:
        """Whether the nodes are a lattice's (laid, not drawn)."""
        return self.graph == "lattice"

    @property
    def pruned(self) -> bool:
        """Whether the roadmap is the implicit complete graph, searched by the pruned search (no stored edges)."""
        return self.graph == "complete" and bool(self.prune)

    def for_nodes(self, count: int, area: float, k) -> PlannerOptions:
        """A copy with the defaults that depend on the node count filled in (``count`` samples, and start and
        goal: N = count + 2); ``k`` is the user's, ``area`` the workspace's (at most :data:`TINY_AREA`: none)."""
        n = count + 2
        if self.graph == "knn":
            if k is not None and k >= count:
                raise InvalidValueError(f"{shown('k')} must be less than the number of samples, {count}, got {k}")
            return self.resolved(k=self.k if self.k is not None else prm_k(n))
        if self.graph == "radius" and self.radius is None:
            if area <= TINY_AREA:
                raise InvalidValueError(
                    f"the points span no area, so graph 'radius' has no default radius: "
                    f"give {shown('radius')} or {shown('bounds')}"
                )
            return self.resolved(radius=prm_radius(n, area))
        return self

    def as_dict(self) -> dict[str, Any]:
        """The options that apply, as a plain dict (for results and JSON)."""
        return {key: value for key, value in asdict(self).items() if value is not None}


def _refuse(name: str, value, method: Method, graph: str) -> None:
    """An option that does not apply to the method or graph is an error, not silently ignored."""
    graph_users = [g for g, names in GRAPH_OPTIONS.items() if name in names]
    method_users = [m.name for m in METHOD_REGISTRY.values() if name in m.options]
    if name in GRAPH_OPTIONS[graph] and (name != "prune" or "prune" in method.options):
        return
    if name in method.options and not graph_users:
        return
    if method_users and method.name not in method_users:
        raise InvalidValueError(
            f"{shown(name)}={value!r} does not apply to method {method.name!r}; only to {' and '.join(method_users)}"
        )
    raise InvalidValueError(
        f"{shown(name)}={value!r} does not apply to graph {graph!r}; only to {' and '.join(graph_users)}"
    )


def validate_options(
    method: str = "rm-dijkstra",
    *,
    graph: str | None = None,
    quadrature=None,
    prune=None,
    k=None,
    radius=None,
    stencil=None,
    resolution=None,
    rtol=None,
    memory_budget=None,
    curve_points=DEFAULT_CURVE_POINTS,
    cell_step=None,
) -> PlannerOptions:
    """Check every option against the method's registry entry and fill in the defaults that need no data.

    Raises
    ------
    InvalidValueError
        For an unknown method or graph, a graph the method refuses (with the
        reason), an option the method or graph does not use, or a bad value.
    """
    info = method_info(method)
    graph = info.default_graph if graph is None else choice(graph, "graph", GRAPHS)
    if graph not in info.graphs:
        raise InvalidValueError(
            f"{shown('graph')} {graph!r} does not make sense for {shown('method')} {method!r}: {info.refusal(graph)}"
        )
    given = {
        "quadrature": quadrature,
        "prune": prune,
        "k": k,
        "radius": radius,
        "stencil": stencil,
        "resolution": resolution,
        "rtol": rtol,
        "cell_step": cell_step,
    }
    for name, value in given.items():
        if value is not None:
            _refuse(name, value, info, graph)
    if "quadrature" in info.options:
        quadrature = as_quadrature(DEFAULT_QUADRATURE if quadrature is None else quadrature, adaptive=True)
    if graph == "complete" and "prune" in info.options:
        prune = True if prune is None else prune
        if not isinstance(prune, (bool, np.bool_)):
            raise InvalidTypeError(f"{shown('prune')} must be True or False, got {prune!r}")
        prune = bool(prune)
    if k is not None:
        k = as_positive_int(k, "k")
    if radius is not None:
        radius = as_positive_float(radius, "radius")
    if graph == "lattice":
        stencil = DEFAULT_STENCIL if stencil is None else stencil
        if isinstance(stencil, bool) or not isinstance(stencil, numbers.Integral) or stencil not in STENCILS:
            raise InvalidValueError(
                f"{shown('stencil')} must be one of {', '.join(map(str, STENCILS))}, got {stencil!r}"
            )
        stencil = int(stencil)
        if cell_step is not None:  # the lattice on a raster's own cells, every cell_step-th
            if info.own_lattices:  # the geodesic's global stage: square lattices it refines
                raise InvalidValueError(
                    f"{shown('cell_step')}={cell_step!r} does not apply to method "
                    f"{info.name!r}: it lays its own lattices for its global stage"
                )
            if resolution is not None:
                raise InvalidValueError(
                    f"give {shown('resolution')} (a square grid over the bounds) or "
                    f"{shown('cell_step')} (the raster's own cells), not both"
                )
            cell_step = as_positive_int(cell_step, "cell_step")
        else:
            resolution = as_positive_int(info.default_resolution if resolution is None else resolution, "resolution")
            if resolution < 2:
                raise InvalidValueError(
                    f"{shown('resolution')} must be at least 2 grid points per side, got {resolution}"
                )
    if "rtol" in info.options:
        rtol = DEFAULT_RTOL if rtol is None else as_positive_float(rtol, "rtol")
        if rtol >= 1:
            raise InvalidValueError(f"{shown('rtol')} is a relative error, below 1, got {rtol:g}")
    memory_budget = as_positive_float(
        DEFAULT_MEMORY_BUDGET if memory_budget is None else memory_budget, "memory_budget"
    )
    curve_points = as_positive_int(curve_points, "curve_points")
    if curve_points > MAX_CURVE_POINTS:
        raise InvalidValueError(
            f"{shown('curve_points')} must be at most {MAX_CURVE_POINTS:,} samples per segment, got {curve_points:,}"
        )
    return PlannerOptions(
        method, graph, quadrature, prune, k, radius, stencil, resolution, rtol, memory_budget, curve_points, cell_step
    )


def weights_description(quadrature: int | str | None) -> str:
    """How a run's edges were weighed, for summaries: ``quadrature`` as in its options (None: 3-D chords).

    Examples
    --------
    >>> weights_description(16)
    'surface-length weights (Gauss-Legendre order 16)'
    >>> weights_description("adaptive")
    'surface-length weights (adaptive Gauss-Legendre, each edge to rtol 1e-08)'
    """
    if quadrature is None:
        return "3-D chord weights"
    if quadrature == ADAPTIVE:
        return f"surface-length weights (adaptive Gauss-Legendre, each edge to rtol {ADAPTIVE_RTOL:g})"
    return f"surface-length weights (Gauss-Legendre order {quadrature})"


def draws_samples(method: str, graph: str | None) -> bool:
    """Whether ``method`` on ``graph`` (None: its default) draws random samples: not on a lattice, nor the geodesic."""
    info = method_info(method)
    return info.draws_samples and (graph or info.default_graph) != "lattice"


def check_sampler(sampler) -> str | None:
    """``sampler`` if it is one of :data:`~rmdijkstra.roadmap.samples.SAMPLERS` (or None)."""
    return None if sampler is None else choice(sampler, "sampler", SAMPLERS)
