"""Figures in the paper's style: the lifted path on the 3-D surface, and the plane view.

matplotlib is imported inside the functions, so importing rmdijkstra stays
cheap; every function takes ``ax=None`` and returns what it drew.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_positive_int
from ..errors import InvalidTypeError, InvalidValueError
from ..surfaces.protocol import evaluate_height
from ._figure_args import check_axes, check_axes_pair, check_figure, check_result, check_title

__all__ = [
    "plot_result",
    "plot_comparison",
    "plot_convergence",
    "plot_surface_path",
    "plot_plane_path",
    "plot_field",
    "plot_routes",
    "plot_profile",
    "height_grid",
]

_METHOD_LABELS = {
    "rm-dijkstra": "RM-Dijkstra",
    "rm-astar": "RM-A*",
    "dijkstra": "Dijkstra (3-D chord)",
    "astar": "A* (3-D chord)",
    "geodesic": "geodesic",
}


def _extent(result) -> tuple[float, float, float, float]:
    if result.bounds is not None:
        return result.bounds
    lo, hi = result.nodes.min(axis=0), result.nodes.max(axis=0)
    pad = 0.05 * max(float(np.max(hi - lo)), 1.0)
    return lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad


def height_grid(surface, extent, resolution: int):
    """Heights on a regular grid over ``extent`` = (xmin, xmax, ymin, ymax).

    Returns
    -------
    x, y, z : (resolution, resolution) float
        ``z`` is masked where the surface is impassable (a raster's no-data): contours leave it blank.
    """
    xmin, xmax, ymin, ymax = extent
    x, y = np.meshgrid(np.linspace(xmin, xmax, resolution), np.linspace(ymin, ymax, resolution))
    passable = getattr(surface, "passable", None)
    if passable is None:
        return x, y, evaluate_height(surface, x, y)
    z = evaluate_height(surface, x, y, finite=False)
    return x, y, np.ma.masked_invalid(np.where(passable(x, y), z, np.nan))


def _check_path_plot(result, ax, resolution, title, reference, three_d: bool = False) -> None:
    """The arguments of :func:`plot_surface_path` and :func:`plot_plane_path`, checked before anything is drawn."""
    check_result(result)
    check_axes(ax, three_d=three_d)
    as_positive_int(resolution, "resolution")
    check_title(title)
    if reference is not None:
        check_result(reference, "reference")


def _title(result, letter: str) -> str:
    label = _METHOD_LABELS.get(result.method, result.method)
    return f"({letter}) {label}: length {result.length:.6f}"


#: How obstacles are filled and terrain too steep for the slope limit is hatched.
OBSTACLE_COLOUR = "0.35"
STEEP_HATCH = "////"
# Grid points per side at which a rule's or a mask's obstacles and the steep terrain are drawn.
_LIMIT_GRID = 300


def draw_limits(result, ax, extent=None) -> dict:
    """Fill ``result.obstacles`` and hatch where the straight climb is steeper than ``result.slope_limit``.

    Polygons are drawn exactly; a rule, a raster mask and the steep terrain at a grid of
    :data:`_LIMIT_GRID` points per side over ``extent`` (the plot's, by default).

    Returns
    -------
    dict
        The artists: ``"obstacles"`` and ``"steep"`` where drawn.
    """
    artists = {}
    xmin, xmax, ymin, ymax = extent if extent is not None else _extent(result)
    gx, gy = np.meshgrid(np.linspace(xmin, xmax, _LIMIT_GRID), np.linspace(ymin, ymax, _LIMIT_GRID))
    obstacles = getattr(result, "obstacles", None)
    if obstacles is not None and obstacles.kind == "polygons":
        import shapely
        from matplotlib.patches import PathPatch
        from matplotlib.path import Path

        rings = []
        for polygon in shapely.get_parts(obstacles.geometry):
            for ring in (polygon.exterior, *polygon.interiors):
                rings.append(Path(np.asarray(ring.coords)[:, :2], closed=True))
        patch = PathPatch(
            Path.make_compound_path(*rings),
            facecolor=OBSTACLE_COLOUR,
            edgecolor="black",
            lw=0.8,
            alpha=0.85,
            label=f"{obstacles.count} obstacle(s)",
            zorder=3,
        )
        artists["obstacles"] = ax.add_patch(patch)
    elif obstacles is not None:
        inside = obstacles.contains(gx, gy).astype(float)
        artists["obstacles"] = ax.contourf(
            gx, gy, inside, levels=[0.5, 1.5], colors=[OBSTACLE_COLOUR], alpha=0.85, zorder=3
        )
    limit = getattr(result, "slope_limit", None)
    if limit is not None and result.surface is not None:
        passable = getattr(result.surface, "passable", None)
        steep = (
            limit.too_steep(result.surface, gx, gy)
            if passable is None
            else np.where(
                passable(gx, gy),
                limit.too_steep(
                    result.surface, np.where(passable(gx, gy), gx, xmin), np.where(passable(gx, gy), gy, ymin)
                ),
                False,
            )
        )
        if steep.any():
            artists["steep"] = ax.contourf(
                gx, gy, steep.astype(float), levels=[0.5, 1.5], colors="none", hatches=[STEEP_HATCH], zorder=2
            )
    return artists


def plot_surface_path(result, ax=None, *, resolution: int = 80, title: str | None = None, reference=None):
    """The 3-D surface with the path's lift (the preimage of the polyline) on it.

    Parameters
    ----------
    result : PlanResult
    ax : mpl_toolkits.mplot3d.Axes3D, optional
        A 3-D axes; a new figure's when None.
    resolution : int
        Grid points per side of the surface mesh.
    reference : PlanResult, optional
        Another path (e.g. the geodesic) drawn thin for comparison.

    Returns
    -------
    dict
        The artists: ``"surface"``, ``"path"``, ``"start"``, ``"goal"`` and ``"reference"``.
    """
    _check_path_plot(result, ax, resolution, title, reference, three_d=True)
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure().add_subplot(projection="3d")
    surface = _surface_of(result)
    x, y, z = height_grid(surface, _extent(result), resolution)
    artists = {"surface": ax.plot_surface(x, y, z, cmap="terrain", alpha=0.55, linewidth=0, antialiased=True)}
    # Lift the curve a hair so that it is not hidden inside the shaded mesh.
    curve = result.curve
    lift = 0.01 * max(float(np.ptp(z)), 1.0)
    (artists["path"],) = ax.plot(curve[:, 0], curve[:, 1], curve[:, 2] + lift, color="red", lw=2.2, zorder=10)
    if reference is not None:
        ref = reference.curve
        (artists["reference"],) = ax.plot(ref[:, 0], ref[:, 1], ref[:, 2] + lift, color="navy", lw=0.9, zorder=11)
    ends = evaluate_height(
        surface, np.array([result.start[0], result.goal[0]]), np.array([result.start[1], result.goal[1]])
    )
    artists["start"] = ax.scatter(*result.start, ends[0] + lift, color="black", marker="o", s=30, zorder=11)
    artists["goal"] = ax.scatter(*result.goal, ends[1] + lift, color="black", marker="*", s=80, zorder=11)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.set_title(title if title is not None else _title(result, "a"))
    xmin, xmax, ymin, ymax = _extent(result)
    ax.set_box_aspect((xmax - xmin, ymax - ymin, max(float(np.ptp(z)), 1e-9)))
    return artists


def plot_plane_path(
    result,
    ax=None,
    *,
    resolution: int = 200,
    samples: bool = True,
    colorbar: bool = True,
    title: str | None = None,
    reference=None,
):
    """The plane: height contours, the sample points and the polyline path.

    Parameters
    ----------
    result : PlanResult
    ax : matplotlib.axes.Axes, optional
        A new figure's when None.
    resolution : int
        Grid points per side for the contours.
    samples : bool
        Draw the sample points.
    colorbar : bool
        Add a height colour bar.
    reference : PlanResult, optional
        Another path (e.g. the geodesic) drawn thin for comparison.

    Returns
    -------
    dict
        The artists: ``"filled"``, ``"contours"``, ``"samples"``, ``"path"``, ``"start"``, ``"goal"``,
        and ``"colorbar"``, ``"reference"``, ``"obstacles"`` and ``"steep"`` (:func:`draw_limits`) where drawn.
    """
    _check_path_plot(result, ax, resolution, title, reference)
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure().add_subplot()
    x, y, z = height_grid(_surface_of(result), _extent(result), resolution)
    artists = {
        "filled": ax.contourf(x, y, z, levels=20, cmap="terrain", alpha=0.8),
        "contours": ax.contour(x, y, z, levels=20, colors="k", linewidths=0.4, alpha=0.5),
    }
    if colorbar:
        artists["colorbar"] = ax.figure.colorbar(artists["filled"], ax=ax, label="height z")
    if samples and len(result.points):
        artists["samples"] = ax.scatter(
            *result.points.T, s=4, color="0.25", alpha=0.6, label=f"{len(result.points)} samples"
        )
    marker = "o" if len(result.vertices) <= 60 else None  # vertices of a polyline, not of a dense curve
    (artists["path"],) = ax.plot(
        *result.vertices.T,
        color="red",
        lw=2,
        marker=marker,
        ms=3,
        label=_METHOD_LABELS.get(result.method, result.method),
    )
    if reference is not None:
        (artists["reference"],) = ax.plot(
            *reference.vertices.T,
            color="navy",
            lw=0.9,
            label=f"{_METHOD_LABELS.get(reference.method, reference.method)} {reference.length:.6f}",
        )
    artists.update(draw_limits(result, ax))
    artists["start"] = ax.scatter(*result.start, color="black", marker="o", s=40, zorder=5, label="start")
    artists["goal"] = ax.scatter(*result.goal, color="black", marker="*", s=120, zorder=5, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(title if title is not None else _title(result, "b"))
    ax.legend(loc="lower right", fontsize="small")
    return artists


def plot_result(result, *, fig=None, resolution: int = 80):
    """The paper's figure for one run: (a) the 3-D surface with the lifted path, (b) the plane view.

    Parameters
    ----------
    result : PlanResult
    fig : matplotlib.figure.Figure, optional
        A new 12 x 5 inch figure when None.
    resolution : int
        Grid points per side of the 3-D mesh (the contours use 2.5 times as many).

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : tuple
        The 3-D and the plane axes.
    """
    check_result(result)
    check_figure(fig)
    resolution = as_positive_int(resolution, "resolution")
    if fig is None:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(12, 5))
    ax3d = fig.add_subplot(1, 2, 1, projection="3d")
    ax2d = fig.add_subplot(1, 2, 2)
    plot_surface_path(result, ax3d, resolution=resolution)
    plot_plane_path(result, ax2d, resolution=int(2.5 * resolution))
    fig.tight_layout()
    return fig, (ax3d, ax2d)


def plot_comparison(rm, dijkstra, astar, *, geodesic=None, fig=None, resolution: int = 80):
    """The paper's four-panel figure: (a) RM-Dijkstra on the 3-D surface, (b) its plane view, (c) Dijkstra, (d) A*.

    Parameters
    ----------
    rm, dijkstra, astar : PlanResult
        Runs of the three methods, on the same samples.
    geodesic : PlanResult, optional
        Drawn thin in every panel for comparison.
    fig : matplotlib.figure.Figure, optional
        A new 13 x 11 inch figure when None.

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : tuple of 4 axes
    """
    for name, result in (("rm", rm), ("dijkstra", dijkstra), ("astar", astar)):
        check_result(result, name)
    if geodesic is not None:
        check_result(geodesic, "geodesic")
    check_figure(fig)
    resolution = as_positive_int(resolution, "resolution")
    if fig is None:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(13, 11))
    ax_a = fig.add_subplot(2, 2, 1, projection="3d")
    plot_surface_path(rm, ax_a, resolution=resolution, reference=geodesic)
    axes = [ax_a]
    for position, (result, letter) in enumerate(((rm, "b"), (dijkstra, "c"), (astar, "d")), start=2):
        ax = fig.add_subplot(2, 2, position)
        plot_plane_path(result, ax, resolution=int(2.5 * resolution), title=_title(result, letter), reference=geodesic)
        axes.append(ax)
    fig.tight_layout()
    return fig, tuple(axes)


def plot_convergence(series: dict, *, geodesic=None, axes=None, title: str = ""):
    """Relative error against sample count and against time, median and interquartile band per method.

    Parameters
    ----------
    series : dict
        ``label -> (samples (k,), errors (k, s), times (k, s))``: for k sample
        counts, the relative errors and times of s seeds.
    geodesic : (float, float), optional
        ``(time, relative error estimate)`` of the geodesic, drawn for reference.
    axes : pair of matplotlib axes, optional
        A new 12 x 4.8 inch figure's when None.

    Returns
    -------
    axes : pair of axes
    """
    from matplotlib.ticker import NullFormatter

    check_axes_pair(axes)
    check_title(title)
    if axes is None:
        import matplotlib.pyplot as plt

        axes = plt.figure(figsize=(12, 4.8)).subplots(1, 2)
    by_samples, by_time = axes
    for label, (samples, errors, times) in series.items():
        median = np.median(errors, axis=1)
        low, high = np.percentile(errors, [25, 75], axis=1)
        (line,) = by_samples.loglog(samples, median, marker="o", ms=4, label=label)
        by_samples.fill_between(samples, low, high, color=line.get_color(), alpha=0.2)
        by_time.loglog(np.median(times, axis=1), median, marker="o", ms=4, color=line.get_color(), label=label)
    # The geodesic's error (about 1e-12) would squash the graph methods' curves:
    # keep the axis on those and mark the geodesic at its foot, with its figures.
    positive = [e[e > 0] for _, e, _ in series.values()]
    floor = min((float(p.min()) for p in positive if p.size), default=1e-3) / 20
    if geodesic is not None:
        seconds, error = geodesic
        label = f"geodesic: error {error:.0e} in {seconds:.3f} s (below the axis)"
        by_samples.axhline(floor, color="k", lw=1.2, ls="--", label=label)
        by_time.plot([seconds], [floor], marker="v", ms=11, color="k", ls="none", clip_on=False, label=label)
    for ax in axes:
        ax.set_ylim(bottom=floor)
        ax.xaxis.set_minor_formatter(NullFormatter())
    by_samples.set_xlabel("samples")
    by_time.set_xlabel("time [s] (median)")
    for ax in axes:
        ax.set_ylabel("relative error of the length")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small")
    by_samples.set_title(f"{title}: error against samples (median, 25-75 %)")
    by_time.set_title(f"{title}: error against time")
    return axes


def _surface_of(thing):
    surface = getattr(thing, "surface", None)
    if surface is None:
        raise InvalidValueError(
            f"this {type(thing).__name__} has no surface to draw (it was unpickled, and its surface does not "
            "pickle); plan again with a surface that pickles (an expression, GaussianPeaks or a class)"
        )
    return surface


def _field_extent(field) -> tuple[float, float, float, float]:
    if field.bounds is not None:
        return field.bounds
    points = np.vstack([field.nodes, field.source])
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = 0.05 * max(float(np.max(hi - lo)), 1e-12)
    return lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad


def plot_field(
    field, ax=None, *, levels: int = 20, resolution: int = 200, colorbar: bool = True, title: str | None = None
):
    """A distance field in the style of the paper's plane view: its contours, over the surface's contours.

    The field is drawn from its values at the roadmap's nodes (a triangulation
    of them), so nothing is searched or weighed again.

    Parameters
    ----------
    field : DistanceField
    ax : matplotlib.axes.Axes, optional
        A new figure's when None.
    levels : int
        Contour levels of the field.
    resolution : int
        Grid points per side for the surface's contours.
    colorbar : bool
        Add a distance colour bar.

    Returns
    -------
    dict
        The artists: ``"terrain"``, ``"filled"``, ``"contours"``, ``"sources"``, and ``"colorbar"`` where drawn.
    """
    from matplotlib.tri import Triangulation

    check_result(field, "field", "DistanceField")
    levels = as_positive_int(levels, "levels")
    resolution = as_positive_int(resolution, "resolution")
    check_axes(ax)
    check_title(title)
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure().add_subplot()
    extent = _field_extent(field)
    x, y, z = height_grid(_surface_of(field), extent, resolution)
    artists = {"terrain": ax.contour(x, y, z, levels=levels, colors="0.35", linewidths=0.5, alpha=0.6)}
    # The sources are nodes of the field too: distance 0.
    points = np.vstack([field.nodes, field.source])
    values = np.r_[field.values, np.zeros(len(field.source))]
    reached = np.isfinite(values)
    try:
        triangles = Triangulation(points[reached, 0], points[reached, 1])
        triangles.get_trifinder()  # fails here on fewer than 3 points or when they all lie on a line
    except (ValueError, RuntimeError):
        triangles = None
    if triangles is not None:
        artists["filled"] = ax.tricontourf(triangles, values[reached], levels=levels, cmap="viridis", alpha=0.75)
        artists["contours"] = ax.tricontour(triangles, values[reached], levels=levels, colors="k", linewidths=0.4)
    else:  # too few nodes, or all on a line, to draw contours: the nodes coloured by their distance
        artists["filled"] = ax.scatter(*points[reached].T, c=values[reached], cmap="viridis", s=25, zorder=4)
    if colorbar:
        artists["colorbar"] = ax.figure.colorbar(artists["filled"], ax=ax, label="distance from the nearest source")
    artists["sources"] = ax.scatter(*field.source.T, color="red", marker="o", s=50, zorder=5, label="source")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    label = _METHOD_LABELS.get(field.method, field.method)
    ax.set_title(
        title
        if title is not None
        else f"distance field, {label} on {field.options.get('graph')} ({len(field.nodes):,} nodes)"
    )
    ax.legend(loc="lower right", fontsize="small")
    return artists


# Colours that stand out on the terrain colour map.
_ROUTE_COLOURS = ("red", "black", "darkviolet", "darkorange", "deeppink", "saddlebrown", "white")


def plot_routes(results, ax=None, *, resolution: int = 200, title: str | None = None):
    """Several routes of one planner in the plane, over the surface's contours.

    Parameters
    ----------
    results : sequence of PlanResult
        Routes on one surface (e.g. from :meth:`rmdijkstra.Planner.query_many`).
    ax : matplotlib.axes.Axes, optional
        A new figure's when None.

    Returns
    -------
    dict
        The artists: ``"filled"``, ``"contours"``, ``"routes"`` (a list), ``"starts"``, ``"goals"``.
    """
    if isinstance(results, (str, bytes)) or not hasattr(results, "__len__"):
        raise InvalidTypeError(f"results must be a sequence of PlanResult, got {type(results).__name__}")
    if not len(results):
        raise InvalidValueError("results must hold at least one route to draw")
    for index, result in enumerate(results):
        check_result(result, f"results[{index}]")
    check_axes(ax)
    resolution = as_positive_int(resolution, "resolution")
    check_title(title)
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure().add_subplot()
    first = results[0]
    extent = _extent(first)
    x, y, z = height_grid(_surface_of(first), extent, resolution)
    artists = {
        "filled": ax.contourf(x, y, z, levels=20, cmap="terrain", alpha=0.8),
        "contours": ax.contour(x, y, z, levels=20, colors="k", linewidths=0.4, alpha=0.5),
        "routes": [],
    }
    for number, result in enumerate(results):  # a loop over the few routes drawn
        colour = _ROUTE_COLOURS[number % len(_ROUTE_COLOURS)]
        label = f"to ({result.goal[0]:g}, {result.goal[1]:g}): {result.length:.4f}"
        (line,) = ax.plot(*result.vertices.T, lw=1.8, color=colour, label=label)
        artists["routes"].append(line)
    starts, goals = np.array([r.start for r in results]), np.array([r.goal for r in results])
    artists["starts"] = ax.scatter(*starts.T, color="black", marker="o", s=40, zorder=5)
    artists["goals"] = ax.scatter(*goals.T, color="black", marker="*", s=110, zorder=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    label = _METHOD_LABELS.get(first.method, first.method)
    ax.set_title(title if title is not None else f"{len(results)} routes, {label}")
    ax.legend(loc="lower right", fontsize="small")
    return artists


def plot_profile(result, ax=None, *, n: int = 200, slope: bool = False, title: str | None = None):
    """The path's elevation profile: height against surface distance from the start.

    Parameters
    ----------
    result : PlanResult
        With its surface (not None).
    ax : matplotlib.axes.Axes, optional
        A new figure's when None.
    n : int
        Points of the profile, equally spaced in surface distance (>= 2).
    slope : bool
        Also draw the signed slope (degrees, positive uphill) on a second y axis.
    title : str, optional
        The default names the method and the elevation gain and loss.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
        The elevation's axes; where ``slope`` is true, the slope's twin axes is the one added after it
        (``fig.axes[-1]``).
    """
    check_result(result)
    check_axes(ax)
    check_title(title)
    # Measured before a figure exists: a result without a surface leaves no empty figure behind.
    profile = result.profile(n)
    statistics = result.statistics
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(8, 3.5), layout="constrained").add_subplot()
    bottom = float(profile.z.min())
    ax.fill_between(profile.distance, profile.z, bottom, color="tan", alpha=0.5, linewidth=0)
    ax.plot(profile.distance, profile.z, color="saddlebrown", lw=1.8, label="elevation")
    if profile.distance[-1] > 0.0:  # a path of length 0 (start equals goal) keeps matplotlib's limits
        ax.set_xlim(0.0, float(profile.distance[-1]))
    ax.set_xlabel("distance along the surface")
    ax.set_ylabel("elevation z")
    if slope:
        twin = ax.twinx()
        twin.plot(profile.distance, profile.slope, color="steelblue", lw=1.0, alpha=0.8, label="slope")
        twin.axhline(0.0, color="steelblue", lw=0.5, ls=":")
        twin.set_ylabel("slope [degrees], uphill > 0")
    label = _METHOD_LABELS.get(result.method, result.method)
    ax.set_title(
        title
        if title is not None
        else f"{label}: gain {statistics.elevation_gain:.4g}, loss {statistics.elevation_loss:.4g}, "
        f"max slope {statistics.max_slope:.3g} deg"
    )
    ax.grid(True, alpha=0.3)
    return ax.figure, ax


# The hillshade's light: from the north-west, 45 degrees up (cartography's convention).
_LIGHT_AZIMUTH, _LIGHT_ALTITUDE = 315.0, 45.0
# No-data cells on the map.
_NO_DATA_COLOUR = "lightsteelblue"
# Map axes spanning at least this many metres are labelled in kilometres.
_KM_AXES = 10_000.0


def plot_raster_map(result, ax=None):
    """The map view of a route on a raster: a hillshade of the terrain, its no-data, and the path.

    Parameters
    ----------
    result : PlanResult
        Planned on a :class:`~rmdijkstra.RasterSurface`.
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    fig, ax
    """
    import matplotlib
    from matplotlib.colors import LightSource, to_rgba

    check_result(result)
    check_axes(ax)
    surface = result.surface
    if surface is None or not hasattr(surface, "elevation"):
        raise InvalidValueError("plot_raster_map needs a result planned on a RasterSurface")
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(8, 6), layout="constrained").add_subplot()
    z = surface.elevation
    filled = np.where(np.isnan(z), np.nanmin(z), z)
    spacing = surface.spacing
    shade = LightSource(azdeg=_LIGHT_AZIMUTH, altdeg=_LIGHT_ALTITUDE).shade(
        filled,
        cmap=matplotlib.colormaps["terrain"],
        blend_mode="soft",
        dx=spacing[0],
        dy=spacing[1],
        vmin=float(np.nanmin(z)),
        vmax=float(np.nanmax(z)),
    )
    shade[np.isnan(z)] = to_rgba(_NO_DATA_COLOUR)
    xmin, xmax, ymin, ymax = surface.bounds
    ax.imshow(shade, origin="lower", extent=(xmin, xmax, ymin, ymax), interpolation="nearest")
    draw_limits(result, ax, (xmin, xmax, ymin, ymax))
    ax.plot(result.vertices[:, 0], result.vertices[:, 1], color="crimson", lw=2.0, label=result.method)
    ax.plot(*result.vertices[0], "o", color="white", mec="black", label="start")
    ax.plot(*result.vertices[-1], "*", color="gold", mec="black", ms=12, label="goal")
    frame = surface.frame
    plane = f", {frame.plane_crs.name}" if frame.plane_crs is not None else ""
    if frame.metres_per_unit == 1.0 and max(xmax - xmin, ymax - ymin) >= _KM_AXES:  # kilometres read better
        from matplotlib.ticker import FuncFormatter

        km = FuncFormatter(lambda value, _: f"{value / 1000:g}")
        ax.xaxis.set_major_formatter(km)
        ax.yaxis.set_major_formatter(km)
        unit = "km"
    else:
        unit = "m" if frame.metres_per_unit == 1.0 else f"x {frame.metres_per_unit:g} m"
    ax.set_xlabel(f"x [{unit}{plane}]")
    ax.set_ylabel(f"y [{unit}]")
    ax.set_aspect("equal")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{_METHOD_LABELS.get(result.method, result.method)}: {result.length:.6g} along the ground")
    return ax.figure, ax


def plot_raster_result(result, *, fig=None):
    """A route on a raster: the map on a hillshade above, its elevation profile below.

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : tuple
        The map's and the profile's axes.
    """
    check_result(result)
    check_figure(fig)
    if fig is None:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(8, 9), layout="constrained")
    top, bottom = fig.subplots(2, 1, height_ratios=(3, 1))
    plot_raster_map(result, top)
    plot_profile(result, bottom)
    return fig, (top, bottom)
