"""Validators for user input, shared by every entry point.

Each one checks a single parameter and raises an error that names the parameter
and the value received, so that the CLI can show it as one line.
"""

from __future__ import annotations

import contextlib
import contextvars
import numbers
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np

from .errors import InvalidTypeError, InvalidValueError

__all__ = [
    "shown",
    "count_word",
    "parameter_names",
    "as_bounds",
    "as_point",
    "as_points",
    "as_count",
    "as_positive_int",
    "as_positive_float",
    "check_inside",
    "choice",
    "number_text",
    "point_text",
]

#: Significant digits of a coordinate in a message: UTM's 5199500.25 in full, never 5.1995e+06.
COORDINATE_DIGITS = 12


# How parameters are named in messages: the command line names them by its flags.
# A context variable, not a module global, so that two threads never see each other's names. Its default is
# read-only: a plain dict would be one object shared by every context, so a write to it would leak everywhere.
_NO_NAMES: Mapping[str, str] = MappingProxyType({})
_NAMES: contextvars.ContextVar[Mapping[str, str]] = contextvars.ContextVar(
    "rmdijkstra_parameter_names", default=_NO_NAMES
)


def shown(name: str) -> str:
    """The name under which parameter ``name`` is shown in messages (its flag, inside the command line).

    An empty name means the parameter cannot be given there; messages then leave it out.
    """
    return _NAMES.get().get(name, name)


@contextlib.contextmanager
def parameter_names(names: dict):
    """Within the block, messages name parameters as ``names`` says (``{"k": "--k"}``), in this context only."""
    token = _NAMES.set({**_NAMES.get(), **names})
    try:
        yield
    finally:
        _NAMES.reset(token)


def typed_setting(name: str, value) -> str:
    """Parameter ``name`` set to ``value`` as the user would type it here: ``--method geodesic`` inside the
    command line, ``method='geodesic'`` in Python (for remedies in messages)."""
    flag = shown(name)
    return f"{flag} {value}" if flag.startswith("--") else f"{name}={value!r}"


def count_word(n: int, word: str) -> str:
    """``n`` and ``word``, plural where n is not 1: "1 sample", "500 samples"."""
    return f"{n:,} {word}" + ("" if n == 1 else "s")


def _bad(value) -> type:
    """The error class for a value numpy could not read as numbers: a str, bytes or None is the wrong type."""
    return InvalidTypeError if value is None or isinstance(value, (str, bytes)) else InvalidValueError


def number_text(value) -> str:
    """A coordinate for a message, in full: ``5199500`` (not ``5.1995e+06``), ``0.25``, ``-122.5``."""
    return f"{float(value):.{COORDINATE_DIGITS}g}"


def point_text(point) -> str:
    """A point for a message: ``(500500, 5199500)``, every coordinate in full (:func:`number_text`)."""
    return "(" + ", ".join(number_text(value) for value in point) + ")"


def _short(value, limit: int = 80) -> str:
    """A repr of ``value`` short enough for a one-line error."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def as_point(value, name: str) -> np.ndarray:
    """Return ``value`` as a finite plane point, a float array of shape (2,)."""
    name = shown(name)
    try:
        point = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise _bad(value)(f"{name} must be a point (x, y) of two numbers, got {_short(value)}") from None
    if point.shape != (2,):
        raise InvalidValueError(f"{name} must be a point (x, y) of two numbers, got {_short(value)}")
    if not np.all(np.isfinite(point)):
        raise InvalidValueError(f"{name} must be finite, got {_short(tuple(point.tolist()))}")
    return point


def as_points(value, name: str) -> np.ndarray:
    """Return ``value`` as finite plane points, a float array of shape (n, 2)."""
    name = shown(name)
    try:
        points = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise _bad(value)(f"{name} must be an (n, 2) array of numbers, got {_short(value)}") from None
    if points.ndim != 2 or points.shape[1] != 2:
        raise InvalidValueError(f"{name} must be an (n, 2) array, got an array of shape {points.shape}")
    bad = ~np.all(np.isfinite(points), axis=1)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise InvalidValueError(f"{name} must be finite, got {_short(tuple(points[row].tolist()))} in row {row}")
    return points


def as_bounds(value, name: str = "bounds") -> tuple[float, float, float, float]:
    """Return ``value`` as finite ``(xmin, xmax, ymin, ymax)`` with ``xmin < xmax``, ``ymin < ymax``."""
    name = shown(name)
    try:
        bounds = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise _bad(value)(f"{name} must be (xmin, xmax, ymin, ymax), got {_short(value)}") from None
    if bounds.shape != (4,):
        raise InvalidValueError(f"{name} must be (xmin, xmax, ymin, ymax), got {_short(value)}")
    if not np.all(np.isfinite(bounds)):
        raise InvalidValueError(f"{name} must be finite, got {_short(tuple(bounds.tolist()))}")
    xmin, xmax, ymin, ymax = (float(v) for v in bounds)
    if not xmin < xmax:
        raise InvalidValueError(f"{name} needs xmin < xmax, got xmin={number_text(xmin)}, xmax={number_text(xmax)}")
    if not ymin < ymax:
        raise InvalidValueError(f"{name} needs ymin < ymax, got ymin={number_text(ymin)}, ymax={number_text(ymax)}")
    return xmin, xmax, ymin, ymax


def check_inside(points: np.ndarray, bounds, name: str) -> None:
    """Raise if any point of ``points`` ((2,) or (n, 2)) lies outside the closed ``bounds``."""
    name = shown(name)
    xmin, xmax, ymin, ymax = bounds
    pts = np.atleast_2d(points)
    outside = (pts[:, 0] < xmin) | (pts[:, 0] > xmax) | (pts[:, 1] < ymin) | (pts[:, 1] > ymax)
    if outside.any():
        row = int(np.flatnonzero(outside)[0])
        where = "" if points.ndim == 1 else f" (row {row})"
        raise InvalidValueError(
            f"{name} {tuple(pts[row].tolist())}{where} is outside the bounds "
            f"x in [{xmin:.12g}, {xmax:.12g}], y in [{ymin:.12g}, {ymax:.12g}]"
        )


def as_count(value, name: str) -> int:
    """Return ``value`` as an integer >= 0 (bools and non-integral floats are refused)."""
    return _as_int(value, name, minimum=0)


def as_flag(value, name: str) -> bool:
    """Return ``value`` (True or False, numpy's too) as a bool; anything else is an error naming ``name``."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise InvalidTypeError(f"{shown(name)} must be True or False, got {_short(value)}")


def as_positive_int(value, name: str) -> int:
    """Return ``value`` as an integer >= 1."""
    return _as_int(value, name, minimum=1)


def _as_int(value, name: str, minimum: int) -> int:
    name = shown(name)
    if not isinstance(value, numbers.Real):  # a str, None, a list: the wrong type
        raise InvalidTypeError(f"{name} must be an integer >= {minimum}, got {_short(value)}")
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise InvalidValueError(f"{name} must be an integer >= {minimum}, got {_short(value)}")
    return int(value)


def as_positive_float(value, name: str) -> float:
    """Return ``value`` as a finite float > 0."""
    name = shown(name)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidTypeError(f"{name} must be a number > 0, got {_short(value)}")
    number = float(value)
    if not (np.isfinite(number) and number > 0):
        raise InvalidValueError(f"{name} must be a finite number > 0, got {_short(value)}")
    return number


def choice(value, name: str, valid) -> str:
    """Return ``value`` if it is one of ``valid``; else an error listing them."""
    name = shown(name)
    listed = ", ".join(repr(v) for v in valid)
    if not isinstance(value, str):
        raise InvalidTypeError(f"{name} must be a name, one of {listed}; got {_short(value)}")
    if value not in valid:
        raise InvalidValueError(f"unknown {name} {_short(value)}; valid: {listed}")
    return value
