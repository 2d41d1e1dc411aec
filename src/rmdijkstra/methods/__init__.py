"""Planning methods: the registry (data) and the strategies that run them.

:mod:`~rmdijkstra.methods.registry` holds every method's entry and the
validated options of a planner; :mod:`~rmdijkstra.methods.graph` and
:mod:`~rmdijkstra.methods.geodesic` hold the strategies, which the planner
picks by an entry's ``strategy``. This package's namespace is the
registry's, as ``rmdijkstra.methods`` was before it became a package (the
strategies are imported from their own modules, so that the geodesic's
modules, which take their defaults from here, import no strategy).
"""

from . import registry as _registry
from .registry import (  # noqa: F401 - _refuse, check_sampler, CostFactory: as importable as before
    DEFAULT_CURVE_POINTS,
    DEFAULT_GEODESIC_RESOLUTION,
    DEFAULT_RESOLUTION,
    DEFAULT_RTOL,
    DEFAULT_SAMPLES,
    DEFAULT_STENCIL,
    GRAPH_OPTIONS,
    GRAPHS,
    MAX_CURVE_POINTS,
    METHOD_REGISTRY,
    METHODS,
    CostFactory,
    Method,
    PlannerOptions,
    _refuse,
    check_sampler,
    chord_cost,
    draws_samples,
    method_info,
    surface_length_cost,
    validate_options,
    weights_description,
)

# The same public names as the module it was (the registry's), and its two cost factories.
__all__ = list(_registry.__all__)
