"""Expensive things several of the tail's test files share within one session (one pytest worker)."""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path


@cache
def parsed(path: Path) -> ast.Module:
    """The ``ast`` of the source file at ``path``, parsed once a session for every test that reads it.

    test_layers.py and test_search_layer.py both read every module of the package; callers must not change
    the tree (each reads it with ``ast.walk`` and ``ast.iter_child_nodes`` only)."""
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
