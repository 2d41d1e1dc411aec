"""Moved to :mod:`rmdijkstra.paper.reproduce`; this name is that module itself (so that setting one of its
attributes, as a test's monkeypatch does, reaches the code that reads it)."""

import sys

from .paper import reproduce as _moved

sys.modules[__name__] = _moved
