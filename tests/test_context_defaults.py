"""Context variables start from a default that no context can change for another (ruff B039).

A ``ContextVar`` default is one object shared by every context: a mutable one (a dict, a list) would carry a
write made in one thread or task into all the others that have not set the variable.
"""

import contextvars
import importlib
import pkgutil
from types import MappingProxyType

import pytest

import rmdijkstra
from rmdijkstra import _validation

#: Types whose values cannot be changed in place, so a default of one of them is safe to share.
IMMUTABLE = (type(None), bool, int, float, str, tuple, frozenset, MappingProxyType)


def _context_variables() -> list[tuple[str, contextvars.ContextVar]]:
    """Every module-level ``ContextVar`` of the package, named ``module.attribute``."""
    found = []
    for info in pkgutil.walk_packages(rmdijkstra.__path__, "rmdijkstra."):
        if info.name.endswith("__main__"):  # importing it runs the command line
            continue
        try:
            module = importlib.import_module(info.name)
        except ImportError:  # an optional dependency (rasterio, dask) is not installed
            continue
        for attribute, value in vars(module).items():
            if isinstance(value, contextvars.ContextVar):
                found.append((f"{info.name}.{attribute}", value))
    return found


def test_the_package_has_context_variables_to_check():
    names = {name for name, _ in _VARIABLES}
    assert "rmdijkstra._validation._NAMES" in names


_VARIABLES = _context_variables()


@pytest.mark.parametrize(("name", "variable"), _VARIABLES, ids=[name for name, _ in _VARIABLES])
def test_context_variable_defaults_are_immutable(name, variable):
    default = contextvars.Context().run(variable.get)
    assert isinstance(default, IMMUTABLE), f"{name} defaults to a shared {type(default).__name__}"


def test_parameter_names_default_cannot_be_written_into():
    default = contextvars.Context().run(_validation._NAMES.get)
    with pytest.raises(TypeError):
        default["k"] = "--k"  # type: ignore[index]  # the point: writing must fail
    assert contextvars.Context().run(_validation.shown, "k") == "k"


def test_parameter_names_stay_in_their_block():
    with _validation.parameter_names({"k": "--k"}):
        assert _validation.shown("k") == "--k"
        assert contextvars.Context().run(_validation.shown, "k") == "k"
    assert _validation.shown("k") == "k"
