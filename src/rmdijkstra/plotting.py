"""Figures in the paper's style: the lifted path on the 3-D surface, and the plane view.

matplotlib is imported inside the functions, so importing rmdijkstra stays
cheap; every function takes ``ax=None`` and returns what it drew.
"""

from __future__ import annotations

import numpy as np

from .surfaces.protocol import evaluate_height

__all__ = ["plot_result", "plot_surface_path", "plot_plane_path", "height_grid"]

_METHOD_LABELS = {"rm-dijkstra": "RM-Dijkstra", "dijkstra": "Dijkstra (3-D chord)", "astar": "A* (3-D chord)"}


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
    """
    xmin, xmax, ymin, ymax = extent
    x, y = np.meshgrid(np.linspace(xmin, xmax, resolution), np.linspace(ymin, ymax, resolution))
    return x, y, evaluate_height(surface, x, y)


def _title(result, letter: str) -> str:
    label = _METHOD_LABELS.get(result.method, result.method)
    return f"({letter}) {label}: length {result.length:.6f}"


def plot_surface_path(result, ax=None, *, resolution: int = 80, title: str | None = None):
    """The 3-D surface with the path's lift (the preimage of the polyline) on it.

    Parameters
    ----------
    result : PlanResult
    ax : mpl_toolkits.mplot3d.Axes3D, optional
        A 3-D axes; a new figure's when None.
    resolution : int
        Grid points per side of the surface mesh.

    Returns
    -------
    dict
        The artists: ``"surface"``, ``"path"``, ``"start"``, ``"goal"``.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        ax = plt.figure().add_subplot(projection="3d")
    x, y, z = height_grid(result.surface, _extent(result), resolution)
    artists = {"surface": ax.plot_surface(x, y, z, cmap="terrain", alpha=0.55, linewidth=0, antialiased=True)}
    # Lift the curve a hair so that it is not hidden inside the shaded mesh.
    curve = result.curve
    lift = 0.01 * max(float(np.ptp(z)), 1.0)
    (artists["path"],) = ax.plot(curve[:, 0], curve[:, 1], curve[:, 2] + lift, color="red", lw=2.2, zorder=10)
    ends = evaluate_height(result.surface, np.array([result.start[0], result.goal[0]]), np.array([result.start[1], result.goal[1]]))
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
    result, ax=None, *, resolution: int = 200, samples: bool = True, colorbar: bool = True, title: str | None = None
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

    Returns
    -------
    dict
        The artists: ``"filled"``, ``"contours"``, ``"samples"``, ``"path"``, ``"start"``, ``"goal"``
        and ``"colorbar"`` (where drawn).
    """
    import matplotlib.pyplot as plt

    if ax is None:
        ax = plt.figure().add_subplot()
    x, y, z = height_grid(result.surface, _extent(result), resolution)
    artists = {
        "filled": ax.contourf(x, y, z, levels=20, cmap="terrain", alpha=0.8),
        "contours": ax.contour(x, y, z, levels=20, colors="k", linewidths=0.4, alpha=0.5),
    }
    if colorbar:
        artists["colorbar"] = ax.figure.colorbar(artists["filled"], ax=ax, label="height z")
    if samples and len(result.points):
        artists["samples"] = ax.scatter(*result.points.T, s=4, color="0.25", alpha=0.6, label=f"{len(result.points)} samples")
    (artists["path"],) = ax.plot(*result.vertices.T, color="red", lw=2, marker="o", ms=3, label="path")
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
    import matplotlib.pyplot as plt

    if fig is None:
        fig = plt.figure(figsize=(12, 5))
    ax3d = fig.add_subplot(1, 2, 1, projection="3d")
    ax2d = fig.add_subplot(1, 2, 2)
    plot_surface_path(result, ax3d, resolution=resolution)
    plot_plane_path(result, ax2d, resolution=int(2.5 * resolution))
    fig.tight_layout()
    return fig, (ax3d, ax2d)
