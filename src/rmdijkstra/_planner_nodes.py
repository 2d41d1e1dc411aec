"""A planner's nodes: how many the roadmap will have (checked before any is drawn), then laid.

:class:`~rmdijkstra.planner.Planner` lays them with :class:`LaysNodes`'s methods: a lattice's (on a
raster's cells or a square one), random samples drawn inside the workspace, or the user's own points,
and the surface checked on them once.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable
from typing import TYPE_CHECKING, cast

import numpy as np

from ._validation import as_count, as_points, check_inside, count_word, shown
from .errors import InvalidValueError
from .methods.registry import DEFAULT_SAMPLES
from .roadmap.graphs import grid_points, lattice_points
from .roadmap.samples import as_rng
from .surfaces.check import check_gradient
from .surfaces.protocol import evaluate_gradient, evaluate_height
from .surfaces.raster import RasterSurface
from .workspace import _bounding_box, _scaled_to, check_passable, passable_samples

if TYPE_CHECKING:
    from .limits import Obstacles, SlopeLimit
    from .methods.registry import PlannerOptions
    from .surfaces.protocol import Surface

# A lattice's own coordinates on each axis, where it follows a raster's cells.
_AxisGrid = tuple[np.ndarray, np.ndarray]

__all__ = ["LaysNodes"]


class LaysNodes:
    """A mixin of :class:`~rmdijkstra.planner.Planner`: its nodes counted, then laid, on its own workspace
    (``surface``, ``bounds``, ``obstacles``, ``slope_limit``, ``options``) and its raster lattice (``_grid``,
    ``_geodesic_grid``, ``_raster_grid``)."""

    # The planner's own, which it sets before it lays its nodes.
    surface: Surface
    bounds: tuple[float, float, float, float] | None
    obstacles: Obstacles | None
    slope_limit: SlopeLimit | None
    options: PlannerOptions
    seed: int | None
    sampler: str | None
    _grid: _AxisGrid | None
    _geodesic_grid: _AxisGrid | None
    _raster_grid: Callable[[int | None], tuple[_AxisGrid | None, int | None]]

    def _count_nodes(self, options, follows_cells: bool, samples, rng, sampler, points, resolution, frame):
        """How many nodes the roadmap will have, before any is laid: the options (a raster lattice's step filled
        in), the user's points (checked, in the plane) or None, the count, and the generator to draw them.
        ``follows_cells``: the method's lattice follows a raster's cells (its strategy's ``follows_raster_cells``)."""
        generator = None
        if options.lattice:
            if samples is not None or points is not None:
                others = " or ".join(name for name in (shown("samples"), shown("points")) if name)
                raise InvalidValueError(
                    f"a lattice graph places its nodes on a grid; give {shown('resolution')}, not {others}"
                )
            self._refuse_sampling(rng=rng, sampler=sampler, why="is not used on a lattice graph (no random samples)")
            if self.bounds is None:
                raise InvalidValueError(f"{shown('bounds')} is required for a lattice graph")
            # On a raster the lattice follows its grid (unless the user chose a square one): nodes on the
            # cell centres, every cell_step-th on each axis, at the raster's own spacing. The geodesic's
            # global stage keeps its square lattices, refined by halving their spacing.
            on_cells = follows_cells and isinstance(self.surface, RasterSurface)
            if options.cell_step is not None or (resolution is None and on_cells):
                self._grid, step = self._raster_grid(options.cell_step)
                if self._grid is not None:
                    options = options.resolved(resolution=None, cell_step=step)
            grid = self._grid or self._geodesic_grid
            count = options.resolution**2 if grid is None else len(grid[0]) * len(grid[1])
        elif points is not None:
            if samples is not None:
                raise InvalidValueError(f"give {shown('samples')} or {shown('points')}, not both")
            self._refuse_sampling(rng=rng, sampler=sampler, why="is not used with your own points")
            points = as_points(points, "points")
            if frame is not None and frame.geographic:  # given in lon/lat, like start, goal and bounds
                points = np.column_stack(frame.to_plane(points[:, 0], points[:, 1])) if len(points) else points
            if self.bounds is not None:
                check_inside(points, self.bounds, "points")
            count = len(points)
        else:
            count = as_count(DEFAULT_SAMPLES if samples is None else samples, "samples")
            generator = as_rng(rng)
            if isinstance(rng, numbers.Integral):
                self.seed = int(rng)
            if count and self.bounds is None:
                raise InvalidValueError(f"{shown('bounds')} is required to draw {count_word(count, 'random sample')}")
        return options, points, count, generator

    def _lay_nodes(self, points, count: int, generator, sampler) -> np.ndarray:
        """The roadmap's nodes (a lattice's, drawn samples or the user's points), read-only, and the surface checked
        on them once."""
        self.sampler = None
        lattice = self.options.lattice
        if lattice:
            grid = self._grid or self._geodesic_grid
            # A lattice's options hold its resolution (for_nodes fills it in): int here, for the type checker.
            resolution = cast(int, self.options.resolution)
            points = grid_points(*grid) if grid is not None else lattice_points(self.bounds, resolution)
        elif generator is not None:
            self.sampler = sampler or "uniform"
            points = passable_samples(self.surface, self.obstacles, self.bounds, count, generator, self.sampler)
        else:
            check_passable(self.surface, self.obstacles, points, "points")
        points.setflags(write=False)
        self.surface = _scaled_to(self.surface, self.bounds, points)  # without bounds: the points' extent
        # Check the surface once on the nodes: a wrong shape or NaN fails here, clearly. A lattice checks its
        # own nodes as it is built, and drops those at isolated singular points of the surface.
        if not lattice:
            evaluate_height(self.surface, points[:, 0], points[:, 1])
            evaluate_gradient(self.surface, points[:, 0], points[:, 1])
        workspace = self.bounds if self.bounds is not None else _bounding_box(points)
        if workspace is not None:
            check_gradient(self.surface, workspace)  # a user's gradient against its own height
        if self.slope_limit is not None:
            self.slope_limit = self.slope_limit.checked_in(workspace, getattr(self.surface, "spacing", None))
        return points

    @staticmethod
    def _refuse_sampling(*, rng, sampler, why: str) -> None:
        for name, value in (("rng", rng), ("sampler", sampler)):
            if value is not None:
                raise InvalidValueError(f"{shown(name)}={value!r} {why}; drop it")
