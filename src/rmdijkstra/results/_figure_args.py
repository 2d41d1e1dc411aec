"""Checks of the plotting functions' arguments: a figure, axes (2-D or 3-D), a result, a title.

Each wrong one is an :class:`~rmdijkstra.errors.InvalidTypeError` naming the
parameter, what it must be and what was given, with what to pass instead,
before anything is drawn (matplotlib's own ``AttributeError`` from deep
inside a drawing call says none of this).
"""

from __future__ import annotations

import inspect

from .._validation import _short
from ..errors import InvalidTypeError
from ._types import KINDS

__all__ = ["check_figure", "check_axes", "check_axes_pair", "check_result", "check_title", "check_keywords"]


def check_figure(fig, name: str = "fig"):
    """``fig``, where it is None or a matplotlib Figure (or SubFigure)."""
    from matplotlib.figure import FigureBase

    if fig is not None and not isinstance(fig, FigureBase):
        hint = f"; for figure number {fig}, pass plt.figure({fig})" if isinstance(fig, int) else ""
        raise InvalidTypeError(
            f"{name} must be a matplotlib Figure (or None for a new one), got {type(fig).__name__} {_short(fig)}{hint}"
        )
    return fig


def check_axes(ax, name: str = "ax", three_d: bool = False):
    """``ax``, where it is None or a matplotlib Axes (a 3-D one where ``three_d``)."""
    from matplotlib.axes import Axes

    if ax is None:
        return ax
    if not isinstance(ax, Axes):
        raise InvalidTypeError(
            f"{name} must be a matplotlib Axes (or None for a new figure's), got {type(ax).__name__} {_short(ax)}"
        )
    if three_d and getattr(ax, "name", None) != "3d":
        raise InvalidTypeError(
            f"{name} must be a 3-D Axes, got a {getattr(ax, 'name', '2-D')!r} one; make it with "
            "fig.add_subplot(projection='3d')"
        )
    return ax


def check_axes_pair(axes, name: str = "axes"):
    """``axes``, where it is None or two matplotlib Axes."""
    if axes is None:
        return axes
    try:
        pair = list(axes)
    except TypeError:
        pair = None
    if pair is None or len(pair) != 2:
        raise InvalidTypeError(
            f"{name} must be a pair of matplotlib Axes (or None for a new figure's), got {_short(axes)}"
        )
    for index, ax in enumerate(pair):
        check_axes(ax, f"{name}[{index}]")
    return axes


def check_result(result, name: str = "result", kind: str = "PlanResult"):
    """``result``, where it is a :class:`~rmdijkstra.PlanResult` (or, for ``kind="DistanceField"``, a field)."""
    if not isinstance(result, KINDS[kind]):
        raise InvalidTypeError(
            f"{name} must be a {kind} (what plan() or a Planner returns), got {type(result).__name__} {_short(result)}"
        )
    return result


def check_title(title, name: str = "title"):
    """``title``, where it is None or a str."""
    if title is not None and not isinstance(title, str):
        raise InvalidTypeError(
            f"{name} must be a str (or None for the default), got {type(title).__name__} {_short(title)}"
        )
    return title


def check_keywords(function, keywords: dict, caller: str) -> None:
    """Refuse keywords ``function`` does not take, naming those it does (``caller`` as the user wrote it)."""
    taken = [
        name
        for name, parameter in inspect.signature(function).parameters.items()
        if parameter.kind is parameter.KEYWORD_ONLY
    ]
    unknown = sorted(set(keywords) - set(taken))
    if unknown:
        raise InvalidTypeError(
            f"{caller} takes the keywords {', '.join(f'{k}=' for k in taken)}, got "
            f"{', '.join(f'{k}=' for k in unknown)}; to draw into axes of your own, use "
            "rmdijkstra.plotting.plot_plane_path(result, ax) or plot_surface_path(result, ax3d)"
        )
