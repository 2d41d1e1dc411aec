"""Bars for a long single run, stage by stage, on a terminal only.

A run that ends within :data:`SHOW_AFTER` seconds shows nothing (tqdm's
``delay``), and none shows where stderr is a file or a pipe (``disable=None``),
so tests, pipes and quick plans print exactly what they did before.
"""

from __future__ import annotations

from typing import Any

__all__ = ["StageBars", "SHOW_AFTER"]

#: Seconds a stage runs before its bar appears.
SHOW_AFTER = 1.0

# What a stage counts, by its name (the roadmap's stages name themselves where they run); "it" otherwise.
_UNITS = {"k-NN query": " node", "weighing edges": " edge", "search": " query"}


class StageBars:
    """``bars(stage, done, total)`` after each chunk of a stage's work: one bar per stage, the last one closed
    when the next begins (call :meth:`close` at the end).

    Parameters
    ----------
    enabled : bool
        False makes every call a no-op.
    """

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled
        self._stage: str | None = None
        self._bar: Any = None  # the stage's tqdm bar (tqdm has no annotations), None between stages

    def __call__(self, stage: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        if stage != self._stage:
            from tqdm import tqdm

            self.close()
            self._stage = stage
            self._bar = tqdm(
                total=total,
                desc=stage,
                delay=SHOW_AFTER,
                disable=None,
                leave=False,
                unit=_UNITS.get(stage, "it"),
                unit_scale=True,
                dynamic_ncols=True,
            )
        self._bar.update(done - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        self._stage, self._bar = None, None

    def __enter__(self) -> StageBars:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
