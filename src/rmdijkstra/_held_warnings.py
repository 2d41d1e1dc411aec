"""Warnings as data: a query may hold back what it would say, per thread, without touching process-wide state.

``warnings.catch_warnings`` swaps the warning filters and ``showwarning`` of the
whole process, so a query that used it to hold its warnings back would take
those of every other thread's query with it (README: nothing in the library
changes process-wide state). Instead, code that may be held back says its
warnings through :func:`warn`; inside :func:`held` (a context variable, so
per thread and per task) they are kept as data, and the caller says them
again (:func:`say`) or drops them.
"""

from __future__ import annotations

import contextlib
import contextvars
import warnings
from collections.abc import Iterator
from dataclasses import dataclass

from .errors import RMDijkstraWarning, warning_level

__all__ = ["HeldWarning", "held", "say", "warn"]


@dataclass(frozen=True)
class HeldWarning:
    """A warning kept back: what :func:`warnings.warn` would have been given."""

    message: str
    category: type[Warning] = RMDijkstraWarning


# The warnings held by the current context's innermost :func:`held`, or None where nothing holds them.
_HELD: contextvars.ContextVar[list[HeldWarning] | None] = contextvars.ContextVar(
    "rmdijkstra_held_warnings", default=None
)


def warn(message: str, category: type[Warning] = RMDijkstraWarning) -> None:
    """Say ``message`` as :func:`warnings.warn` does, pointing at the user's line; inside :func:`held`, keep it."""
    kept = _HELD.get()
    if kept is None:
        warnings.warn(message, category, stacklevel=warning_level())
    else:
        kept.append(HeldWarning(message, category))


@contextlib.contextmanager
def held() -> Iterator[list[HeldWarning]]:
    """Within the block, :func:`warn` keeps its warnings in the list yielded instead of saying them (this
    thread and context only: a query in another thread says its own)."""
    kept: list[HeldWarning] = []
    token = _HELD.set(kept)
    try:
        yield kept
    finally:
        _HELD.reset(token)


def say(kept: list[HeldWarning]) -> None:
    """Say the ``kept`` warnings now, in order, each as :func:`warn` would (held again inside an outer :func:`held`)."""
    for warning in kept:
        warn(warning.message, warning.category)
