"""Lazy package namespaces (PEP 562): a package's names imported from their modules when first used.

``import rmdijkstra`` used to import every module of the library, and with them scipy's interpolate,
optimize and spatial packages and matplotlib: about a second before ``rmdijkstra --help`` printed a line.
A package ``__init__`` now lists where each of its names lives and calls :func:`lazy_package`; its
``TYPE_CHECKING`` block imports the same names, for type checkers and readers (and for
``tests/test_layers.py``, which reads the imports). The first ``package.Name`` imports the module that
defines it, once; ``from package import *`` and ``dir(package)`` see every name as before.

A name that is also one of the package's submodules (``rmdijkstra.search.astar``, the function, beside the
module ``rmdijkstra/search/astar.py``) stays the name: the import system's binding of the submodule onto the
package, when it is first imported, is not kept (the module is ``sys.modules``'s, as it always was).

This module imports nothing of the package, so that every ``__init__`` may import it.
"""

from __future__ import annotations

import importlib
import sys
import types
from collections.abc import Mapping

__all__ = ["lazy_package"]

#: The attribute of a lazy package that holds its names' sources.
_EXPORTS = "_lazy_exports"


class _LazyPackage(types.ModuleType):
    """A package module whose listed names are imported on first access (its ``__class__`` is set to this)."""

    def __getattr__(self, name: str):
        exports: Mapping[str, str] = self.__dict__.get(_EXPORTS, {})
        source = exports.get(name)
        if source is not None:
            module_name, _, attribute = source.partition(":")
            value = getattr(importlib.import_module(module_name, self.__name__), attribute)
            self.__dict__[name] = value  # once: the next access finds it without this method
            return value
        if not name.startswith("__"):  # a submodule not imported yet, as an eager __init__ had it
            full = f"{self.__name__}.{name}"
            try:
                return importlib.import_module(full)
            except ModuleNotFoundError as error:
                if error.name != full:  # the submodule exists, and something it imports does not
                    raise
        raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")

    def __setattr__(self, name: str, value) -> None:
        exports: Mapping[str, str] = self.__dict__.get(_EXPORTS, {})
        if name in exports and isinstance(value, types.ModuleType) and value.__name__ == f"{self.__name__}.{name}":
            return  # the import system binding a submodule that shares an exported name: the name wins
        super().__setattr__(name, value)

    def __dir__(self) -> list[str]:
        return sorted(set(self.__dict__) | set(self.__dict__.get(_EXPORTS, {})))


def lazy_package(name: str, sources: Mapping[str, tuple[str, ...]]) -> None:
    """Make the package ``name`` (being imported: ``__name__`` in its ``__init__``) import its names lazily.

    Parameters
    ----------
    name : str
        The package's ``__name__``.
    sources : mapping of str to tuple of str
        Each module, relative to the package (``".raster"``), to the names it lends, as its ``from`` import
        in the ``TYPE_CHECKING`` block spells them (``"picklable as _picklable"`` for another name).
    """
    exports = {}
    for module_name, names in sources.items():
        for spelled in names:
            attribute, _, alias = (part.strip() for part in spelled.partition(" as "))
            exports[alias or attribute] = f"{module_name}:{attribute}"
    module = sys.modules[name]
    module.__dict__[_EXPORTS] = exports
    module.__class__ = _LazyPackage
